//! `dtfel study SCENARIO.toml --vary FIELD=LO:HI:N ... [--samples N --seed S]
//! [--tol X] [--shard I/N] [--threads N] [--out DIR] [--json]`: a scenario
//! simulated over a grid or random samples of any of its numeric fields.

use crate::cli::StudyArgs;
use crate::exit::{from_lib, usage};
use crate::figures::{self, RegionFigure, RegionLayer, Rgb, StudyFigure};
use crate::output;
use crate::progress;
use crate::scenario_file;
use anyhow::Result;
use dtfel::sim::{PointOutcome, parse_toml_table};
use dtfel::study::{OUTCOMES, Shard, Study, StudyPoint, Vary, VaryKind, summarize};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// What a study's outputs are made from: written into a shard folder so that
/// `dtfel merge` writes exactly what the unsharded run writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyMeta {
    /// The scenario's name.
    pub name: String,
    /// The controller law.
    pub law: String,
    /// The `--vary` arguments, in order.
    pub vary: Vec<String>,
    /// `--samples`.
    pub samples: Option<u64>,
    /// `--seed`.
    pub seed: u64,
    /// `--tol`.
    pub tol: f64,
    /// Length of the final estimate.
    pub n_theta: usize,
    /// Number of points of the whole study.
    pub points: u64,
}

/// Colour of each outcome in the figures.
pub fn outcome_color(o: PointOutcome) -> Rgb {
    match o {
        PointOutcome::Converged => (60, 170, 90),
        PointOutcome::Bounded => (240, 190, 60),
        PointOutcome::Growing => (235, 120, 40),
        PointOutcome::Diverged => (200, 60, 60),
        PointOutcome::Undefined => (150, 150, 150),
    }
}

/// Parses the `--vary` arguments.
pub fn parse_vary(args: &[String]) -> Result<Vec<Vary>> {
    args.iter()
        .map(|v| Vary::parse("--vary", v).map_err(from_lib))
        .collect()
}

/// A library error of a study's set-up, with the CLI's flag names.
fn flag_error(shown: &str, e: dtfel::Error) -> anyhow::Error {
    match e {
        dtfel::Error::Invalid { field, reason } => match field.to_string().as_str() {
            "vary" | "samples" | "tol" => usage(format!("--{field}: {reason}")),
            _ => usage(format!("{shown}: --vary {field}: {reason}")),
        },
        other => usage(format!("{shown}: --vary: {other}")),
    }
}

/// Runs the command.
pub fn run_cmd(args: &StudyArgs) -> Result<()> {
    let run = &args.run;
    let shown = args.scenario.display().to_string();
    let text = scenario_file::read_text(&args.scenario)?;
    let loaded = scenario_file::load_any(&args.scenario)?;
    let loader = scenario_file::csv_loader(&args.scenario);
    let (name, law) = match &loaded {
        scenario_file::Loaded::Normal(s) => (s.name.clone(), s.controller.law.name()),
        scenario_file::Loaded::General(s) => (s.name.clone(), s.controller.law.name()),
        scenario_file::Loaded::Channels(s) => (s.name.clone(), s.controller.law.name()),
    };
    let table = parse_toml_table(&text).map_err(|e| usage(format!("{shown}: {e}")))?;
    let vary = parse_vary(&args.vary)?;
    let shard = match &run.shard {
        Some(s) => Some(Shard::parse("--shard", s).map_err(from_lib)?),
        None => None,
    };
    let study = Study::new(table, vary, args.samples, args.seed, run.tol)
        .map_err(|e| flag_error(&shown, e))?;
    let threads = crate::limits::threads(run.threads, run.threads_unchecked)?;
    let meta = StudyMeta {
        name: name.clone(),
        law: law.to_string(),
        vary: args.vary.clone(),
        samples: args.samples,
        seed: args.seed,
        tol: run.tol,
        n_theta: study.n_theta,
        points: study.points(),
    };
    let tx = output::OutputDir::begin(run.out.as_deref(), run.force, &format!("{name}-study"))?;
    let dir: PathBuf = tx.dir().to_path_buf();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {threads} threads: {e}"))?;
    let sh = shard.unwrap_or(Shard::ALL);
    let todo = (study.points() - sh.index).div_ceil(sh.count);
    let pb = progress::bar(todo, "studying");
    let points = pool
        .install(|| study.run(sh, &loader, &|n| pb.set_position(n), &|| false))
        .map_err(from_lib)?;
    pb.finish_and_clear();
    if let Some(sh) = shard {
        pool.install(|| {
            crate::cmd::merge::write_shard(&dir, "study", sh, &meta, |w| {
                write_rows(w, &study.vary, meta.n_theta, &points, true)
            })
        })?;
        let dir = tx.commit()?;
        if run.json {
            println!(
                "{}",
                serde_json::json!({"shard": sh.index, "of": sh.count, "points": points.len()})
            );
        } else {
            println!(
                "{}: shard {}/{} of the study, {} of {} points; wrote {}/{{shard.json, shard.csv}}",
                meta.name,
                sh.index,
                sh.count,
                points.len(),
                meta.points,
                dir.display()
            );
        }
        return Ok(());
    }
    // The files on the same pool (see write_outputs).
    let summary = pool.install(|| write_outputs(&dir, &meta, &study.vary, &points))?;
    let dir = tx.commit()?;
    print_summary(run.json, &meta, &summary, &dir)
}

/// Prints a study's summary (text or `--json`).
pub fn print_summary(
    json: bool,
    meta: &StudyMeta,
    summary: &dtfel::study::StudySummary,
    dir: &Path,
) -> Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(summary)?);
        return Ok(());
    }
    println!(
        "{}: {} law, {} points ({})",
        meta.name,
        meta.law,
        summary.points,
        if meta.samples.is_some() {
            format!("random samples, seed {}", meta.seed)
        } else {
            "full grid".to_string()
        }
    );
    for (name, n) in &summary.outcomes.0 {
        println!("{name:<10} {n}");
    }
    let q = &summary.rms_tail_quantiles;
    let f = |x: Option<f64>| x.map(super::fmt_num).unwrap_or_else(|| "-".into());
    println!(
        "tail RMS   median {}, 90% {}, 99% {}, max {}",
        f(q.q50),
        f(q.q90),
        f(q.q99),
        f(q.q100)
    );
    println!(
        "wrote {}/{{study.csv, summary.json, study.svg, study.png}}",
        dir.display()
    );
    Ok(())
}

/// Writes `study.csv`, `summary.json` and the figure of a whole study, side
/// by side on the current rayon pool (they are the command's one-thread
/// tail; the files do not depend on the number of threads).
pub fn write_outputs(
    dir: &Path,
    meta: &StudyMeta,
    vary: &[Vary],
    points: &[StudyPoint],
) -> Result<dtfel::study::StudySummary> {
    let (csv, (summary, figure)) = rayon::join(
        || {
            output::write_atomic_with(&dir.join("study.csv"), |w| {
                write_rows(w, vary, meta.n_theta, points, false)
            })
        },
        || {
            rayon::join(
                || {
                    let summary = summarize(vary, points);
                    output::write_json(&dir.join("summary.json"), &summary).map(|()| summary)
                },
                || write_figure(&dir.join("study"), meta, vary, points),
            )
        },
    );
    csv?;
    let summary = summary?;
    figure?;
    Ok(summary)
}

/// The rows of `study.csv` (with a leading `index` column in a shard).
pub fn write_rows(
    w: &mut dyn std::io::Write,
    vary: &[Vary],
    n_theta: usize,
    points: &[StudyPoint],
    index: bool,
) -> Result<()> {
    let mut head: Vec<String> = Vec::new();
    if index {
        head.push("index".into());
    }
    head.extend(vary.iter().map(|v| v.path.clone()));
    head.extend(
        ["outcome", "rms_tail", "max_abs_error", "diverged_at"]
            .iter()
            .map(|s| s.to_string()),
    );
    head.extend((1..=n_theta).map(|i| format!("theta_hat_{i}")));
    writeln!(w, "{}", head.join(","))?;
    // The rows formatted in parallel (on the current rayon pool), a block of
    // points at a time, then written in order.
    let blocks: Vec<String> = points
        .par_chunks(256)
        .map(|ps| {
            let mut s = String::with_capacity(ps.len() * 32 * (6 + n_theta));
            for p in ps {
                push_row(&mut s, p, n_theta, index);
            }
            s
        })
        .collect();
    for b in &blocks {
        w.write_all(b.as_bytes())?;
    }
    Ok(())
}

/// Appends one row of `study.csv`, newline included: `[index,]` the values,
/// the outcome, `rms_tail`, `max_abs_error`, `diverged_at`, the final
/// estimates (an undefined number is an empty cell).
fn push_row(s: &mut String, p: &StudyPoint, n_theta: usize, index: bool) {
    use std::fmt::Write as _;
    let num = |s: &mut String, x: Option<f64>| {
        s.push(',');
        if let Some(x) = x {
            let _ = write!(s, "{x:?}");
        }
    };
    if index {
        let _ = write!(s, "{},", p.index);
    }
    for x in &p.values {
        let _ = write!(s, "{x:?},");
    }
    s.push_str(p.outcome.name());
    num(s, p.rms_tail);
    num(s, p.max_abs_error);
    s.push(',');
    if let Some(k) = p.diverged_at {
        let _ = write!(s, "{k}");
    }
    for i in 0..n_theta {
        num(
            s,
            p.theta_hat_final.get(i).copied().filter(|x| x.is_finite()),
        );
    }
    s.push('\n');
}

/// A map for a two-field grid (the first field up, the last across), else a
/// histogram of the tail RMS and the outcome counts.
fn write_figure(base: &Path, meta: &StudyMeta, vary: &[Vary], points: &[StudyPoint]) -> Result<()> {
    let title = format!("{}: {} law, {} points", meta.name, meta.law, points.len());
    if let [a, b] = vary {
        if let (
            VaryKind::Grid {
                lo: alo,
                hi: ahi,
                n: an,
            },
            VaryKind::Grid {
                lo: blo,
                hi: bhi,
                n: bn,
            },
        ) = (a.kind, b.kind)
        {
            if alo < ahi && blo < bhi && an >= 2 && bn >= 2 {
                let axis = |lo, hi, n| dtfel::gains::GridAxis { lo, hi, n }.values();
                let layers = OUTCOMES
                    .iter()
                    .map(|&o| RegionLayer {
                        outline_only: false,
                        name: o.name().into(),
                        inside: points.iter().map(|p| p.outcome == o).collect(),
                        color: outcome_color(o),
                    })
                    .collect();
                let fig = RegionFigure {
                    kp: axis(blo, bhi, bn),
                    kd: axis(alo, ahi, an),
                    layers,
                    markers: Vec::new(),
                    title,
                    x_label: b.path.clone(),
                    y_label: a.path.clone(),
                };
                return figures::region_figure(base, &fig);
            }
        }
    }
    let fig = StudyFigure {
        title,
        rms: points.iter().filter_map(|p| p.rms_tail).collect(),
        outcomes: OUTCOMES
            .iter()
            .map(|&o| {
                (
                    o.name().to_string(),
                    points.iter().filter(|p| p.outcome == o).count() as u64,
                    outcome_color(o),
                )
            })
            .collect(),
    };
    figures::study_figure(base, &fig)
}
