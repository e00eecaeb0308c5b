//! `dtfel sweep SCENARIO.toml --kp LO:HI:N --kd LO:HI:N [--channel I] [--tol X] [--shard I/N]
//! [--threads N] [--out DIR] [--json]`: the full simulation at every grid point, beside the
//! exact regions; a front over the study engine (`dtfel::study`).

use super::fmt_num;
use crate::cli::SweepArgs;
use crate::exit::{from_lib, usage};
use crate::figures::{self, RegionFigure, RegionLayer};
use crate::limits;
use crate::output;
use crate::progress;
use crate::scenario_file;
use anyhow::Result;
use dtfel::gains::{Feedthrough, GridAxis};
use dtfel::sim::sweep::{exact_regions, sweep_target};
use dtfel::sim::{Behaviour, OutcomeRules, PointOutcome, SweepMap, SweepPoint};
use dtfel::study::{Shard, Target};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Runs the command.
pub fn run_cmd(args: &SweepArgs) -> Result<()> {
    let run = &args.run;
    let target = match scenario_file::load_any(&args.scenario)? {
        scenario_file::Loaded::Normal(s) => Target::Normal(s),
        scenario_file::Loaded::General(s) => Target::General(s),
        scenario_file::Loaded::Channels(s) => Target::Channels(s),
    };
    let kp = GridAxis::parse("--kp", &args.kp).map_err(from_lib)?;
    let kd = GridAxis::parse("--kd", &args.kd).map_err(from_lib)?;
    let tol = run.tol;
    if !tol.is_finite() || tol <= 0.0 || tol > 10.0 {
        return Err(usage(
            "--tol: must be a positive number at most 10 (the bounded multiple)",
        ));
    }
    let rules = rules_for(tol);
    // --channel's own errors name the flag and the file whose channels it
    // picks from; a channel without two taps is an error of the file's gains.
    let ch = target
        .sweep_channel("--channel", args.channel)
        .map_err(|e| match &e {
            dtfel::Error::Invalid { field, reason } if field == "--channel" => {
                usage(format!("--channel: {}: {reason}", args.scenario.display()))
            }
            _ => usage(format!("{}: {e}", args.scenario.display())),
        })?;
    let channel = args.channel;
    let threads = limits::threads(run.threads, run.threads_unchecked)?;
    limits::grid_points(kp.n, kd.n, limits::MAX_SWEEP_POINTS, args.points_unchecked)?;
    let tx = output::OutputDir::begin(
        run.out.as_deref(),
        run.force,
        &format!("{}-sweep", target.name()),
    )?;
    let dir: PathBuf = tx.dir().to_path_buf();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {threads} threads: {e}"))?;
    let meta = SweepMeta {
        name: target.name().to_string(),
        law: target.law_name().to_string(),
        kp: args.kp.clone(),
        kd: args.kd.clone(),
        tol,
        d: match &target {
            Target::Normal(s) => Some(feedthrough_text(s.controller.d_choice)),
            Target::Channels(s) => Some(feedthrough_text(s.controller.d_choice[ch])),
            Target::General(_) => None,
        },
        channel,
    };
    let shard = match &run.shard {
        Some(s) => Shard::parse("--shard", s).map_err(from_lib)?,
        None => Shard::ALL,
    };
    let total = (kp.n * kd.n) as u64;
    let pb = progress::bar((total - shard.index).div_ceil(shard.count), "sweeping");
    let (map, points) = pool
        .install(|| {
            sweep_target(target, ch, &kp, &kd, &rules, shard, &|n| {
                pb.set_position(n as u64)
            })
        })
        .map_err(from_lib)?;
    pb.finish_and_clear();
    if shard != Shard::ALL {
        return write_shard(&meta, shard, &kp, &points, tx, run.json);
    }
    // The files on the same pool: their writing is the command's one-thread
    // tail, cut by writing map.csv and the figure's two files side by side.
    pool.install(|| write_outputs(&dir, &meta, &map))?;
    let dir = tx.commit()?;
    print_outputs(&dir, &meta, &map, run.json)
}

/// What a sweep's outputs are made from (kept in a shard folder).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepMeta {
    /// The scenario's name.
    pub name: String,
    /// The controller law.
    pub law: String,
    /// `--kp`.
    pub kp: String,
    /// `--kd`.
    pub kd: String,
    /// `--tol`: the converged tolerance, relative to the reference.
    pub tol: f64,
    /// The scenario's feedthrough choice (`paper`, `spr:MARGIN` or a number;
    /// None for a plant without the normal form's error model).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub d: Option<String>,
    /// `--channel` (1-based), for a scenario with several channels.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub channel: Option<usize>,
}

impl SweepMeta {
    /// The two grid axes.
    pub fn axes(&self) -> Result<(GridAxis, GridAxis)> {
        Ok((
            GridAxis::parse("--kp", &self.kp).map_err(from_lib)?,
            GridAxis::parse("--kd", &self.kd).map_err(from_lib)?,
        ))
    }
}

/// The outcome rules of a sweep: the defaults with `--tol` as the converged
/// tolerance.
pub fn rules_for(tol: f64) -> OutcomeRules {
    OutcomeRules {
        converged_tol: tol,
        ..OutcomeRules::default()
    }
}

/// A feedthrough choice as text that reads back to the same bits.
fn feedthrough_text(d: Feedthrough) -> String {
    match d {
        Feedthrough::Paper => "paper".into(),
        Feedthrough::Spr { margin } => format!("spr:{margin:?}"),
        Feedthrough::Value(x) => format!("{x:?}"),
    }
}

fn feedthrough_of(s: &str) -> Result<Feedthrough> {
    let bad = || usage(format!("shard.json: bad feedthrough '{s}'"));
    Ok(match s {
        "paper" => Feedthrough::Paper,
        _ => match s.strip_prefix("spr:") {
            Some(m) => Feedthrough::Spr {
                margin: m.parse().map_err(|_| bad())?,
            },
            None => Feedthrough::Value(s.parse().map_err(|_| bad())?),
        },
    })
}

/// Writes the shard folder of the shard's points (index `I` mod `N`).
fn write_shard(
    meta: &SweepMeta,
    sh: Shard,
    kp: &GridAxis,
    points: &[(u64, SweepPoint)],
    tx: output::OutputDir,
    json: bool,
) -> Result<()> {
    let dir = tx.dir().to_path_buf();
    let (_, kd) = meta.axes()?;
    let total = (kp.n * kd.n) as u64;
    crate::cmd::merge::write_shard(&dir, "sweep", sh, meta, |w| {
        writeln!(w, "index,kp,kd,outcome,rms_tail,diverged_at,growth_rate")?;
        let mut row = String::new();
        for (i, p) in points {
            let i = *i as usize;
            row.clear();
            push_row(
                &mut row,
                &super::coordinate(kp.value(i % kp.n)),
                &super::coordinate(kd.value(i / kp.n)),
                p,
            );
            write!(w, "{i},{row}")?;
        }
        Ok(())
    })?;
    let dir = tx.commit()?;
    if json {
        println!(
            "{}",
            serde_json::json!({"shard": sh.index, "of": sh.count, "points": points.len()})
        );
    } else {
        println!(
            "{}: shard {}/{} of the sweep, {} of {total} points; wrote {}/{{shard.json, shard.csv}}",
            crate::exit::echo(&meta.name),
            sh.index,
            sh.count,
            points.len(),
            dir.display()
        );
    }
    Ok(())
}

/// The outputs of a sweep from its merged points (`dtfel merge`), written
/// into `dir`; print them with [`print_outputs`] once they are in place.
pub fn finish(dir: &Path, meta: &SweepMeta, points: Vec<SweepPoint>) -> Result<SweepMap> {
    let (kp, kd) = meta.axes()?;
    let regions = match &meta.d {
        Some(d) => Some(exact_regions(&kp, &kd, feedthrough_of(d)?)),
        None => None,
    };
    let map = SweepMap {
        kp: kp.values(),
        kd: kd.values(),
        points,
        regions,
    };
    write_outputs(dir, meta, &map)?;
    Ok(map)
}

/// Writes `map.csv`, the map figure and `summary.json`, side by side on the
/// current rayon pool (the files do not depend on the number of threads).
fn write_outputs(dir: &Path, meta: &SweepMeta, map: &SweepMap) -> Result<()> {
    let (csv, (figure, summary)) = rayon::join(
        || write_map_csv(&dir.join("map.csv"), map),
        || {
            rayon::join(
                || {
                    figures::region_figure(
                        &dir.join("map"),
                        &channel_map_figure(
                            map,
                            &crate::exit::echo(&meta.name),
                            &meta.law,
                            meta.channel,
                        ),
                    )
                },
                || output::write_json(&dir.join("summary.json"), &counts_json(map)),
            )
        },
    );
    csv.and(figure).and(summary)
}

/// `summary.json`: the counts, without the two comparisons with the exact PR
/// region where the map has none.
fn counts_json(map: &SweepMap) -> serde_json::Value {
    let mut v = serde_json::to_value(map.counts()).unwrap_or_default();
    if map.regions.is_none() {
        if let Some(o) = v.as_object_mut() {
            o.remove("converged_outside_pr");
            o.remove("diverged_inside_pr");
        }
    }
    v
}

/// Prints a sweep's summary (text or `--json`); `dir` is where its files are.
pub fn print_outputs(dir: &Path, meta: &SweepMeta, map: &SweepMap, json: bool) -> Result<()> {
    let c = map.counts();
    if json {
        println!("{}", serde_json::to_string_pretty(&counts_json(map))?);
    } else {
        println!(
            "{}{}: {} law, {} x {} = {} points; converged: RMS error of the last quarter <= {} x the reference's (rules: dtfel sweep --help)",
            crate::exit::echo(&meta.name),
            meta.channel
                .map(|i| format!(", channel {i}"))
                .unwrap_or_default(),
            meta.law,
            map.kp.len(),
            map.kd.len(),
            c.points,
            fmt_num(meta.tol)
        );
        println!("converged  {}", c.converged);
        println!("bounded    {}", c.bounded);
        println!("growing    {}", c.growing);
        println!("diverged   {}", c.diverged);
        println!("undefined  {}", c.undefined);
        if map.regions.is_some() {
            println!(
                "converged outside the exact PR region  {}",
                c.converged_outside_pr
            );
            println!(
                "diverged inside the exact PR region    {}",
                c.diverged_inside_pr
            );
        }
        println!(
            "wrote {}/{{map.csv, map.svg, map.png, summary.json}}",
            dir.display()
        );
    }
    Ok(())
}

/// Appends one `map.csv` row after its index, newline included:
/// `kp,kd,outcome,rms_tail,diverged_at,growth_rate` (the coordinates given
/// as text: a grid's axis values are formatted once, not once a row).
fn push_row(s: &mut String, kp: &str, kd: &str, p: &SweepPoint) {
    use std::fmt::Write as _;
    s.push_str(kp);
    s.push(',');
    s.push_str(kd);
    s.push(',');
    s.push_str(p.outcome.name());
    s.push(',');
    if let Some(x) = p.rms_tail {
        let _ = write!(s, "{x:?}");
    }
    s.push(',');
    if let Some(k) = p.diverged_at {
        let _ = write!(s, "{k}");
    }
    s.push(',');
    if let Some(x) = p.growth_rate {
        let _ = write!(s, "{x:?}");
    }
    s.push('\n');
}

/// `kp,kd,outcome,rms_tail,diverged_at,growth_rate`: the rows formatted in
/// parallel (on the current rayon pool), a grid row at a time, then written
/// in order.
pub fn write_map_csv(path: &Path, map: &SweepMap) -> Result<()> {
    let kp: Vec<String> = map.kp.iter().map(|&x| super::coordinate(x)).collect();
    let kd: Vec<String> = map.kd.iter().map(|&x| super::coordinate(x)).collect();
    anyhow::ensure!(
        map.points.len() == kp.len() * kd.len(),
        "a map of {} points on a {} x {} grid",
        map.points.len(),
        kp.len(),
        kd.len()
    );
    let rows: Vec<String> = map
        .points
        .par_chunks(kp.len().max(1))
        .zip(kd.par_iter())
        .with_max_len(1)
        .map(|(row, kd)| {
            let mut s = String::with_capacity(64 * row.len());
            for (kp, p) in kp.iter().zip(row) {
                push_row(&mut s, kp, kd, p);
            }
            s
        })
        .collect();
    output::write_atomic_with(path, |w| {
        writeln!(w, "kp,kd,outcome,rms_tail,diverged_at,growth_rate")?;
        for r in &rows {
            w.write_all(r.as_bytes())?;
        }
        Ok(())
    })
}

/// The empirical map with the Schur and exact PR regions drawn over it.
pub fn map_figure(map: &SweepMap, name: &str, law: &str) -> RegionFigure {
    channel_map_figure(map, name, law, None)
}

/// [`map_figure`] of the gains of one channel (1-based) of several.
fn channel_map_figure(
    map: &SweepMap,
    name: &str,
    law: &str,
    channel: Option<usize>,
) -> RegionFigure {
    let of = |o: PointOutcome| {
        map.points
            .iter()
            .map(|p| p.outcome == o)
            .collect::<Vec<_>>()
    };
    RegionFigure {
        kp: map.kp.clone(),
        kd: map.kd.clone(),
        layers: Behaviour::ALL
            .iter()
            .map(|&b| RegionLayer {
                outline_only: false,
                name: b.name().into(),
                inside: of(b),
                color: outcome_color(b),
            })
            .chain(map.regions.iter().flat_map(|r| {
                [
                    RegionLayer {
                        outline_only: true,
                        name: "Schur (exact)".into(),
                        inside: r.cells.iter().map(|c| c.schur).collect(),
                        color: (40, 80, 200),
                    },
                    RegionLayer {
                        outline_only: true,
                        name: format!("PR (exact, d = {})", r.feedthrough.label()),
                        inside: r.cells.iter().map(|c| c.pr).collect(),
                        color: (20, 20, 20),
                    },
                ]
            }))
            .collect(),
        markers: Vec::new(),
        title: match channel {
            None => format!("{name}: {law} law over the (Kp, Kd) plane"),
            Some(i) => format!("{name}: {law} law over channel {i}'s (Kp, Kd) plane"),
        },
        x_label: match channel {
            None => "Kp = K1 (oldest error sample)".into(),
            Some(i) => format!("Kp = K1 of channel {i} (oldest error sample)"),
        },
        y_label: match channel {
            None => "Kd = K2".into(),
            Some(i) => format!("Kd = K2 of channel {i}"),
        },
    }
}

/// The colour of each outcome label in the maps.
pub fn outcome_color(b: Behaviour) -> (u8, u8, u8) {
    match b {
        Behaviour::Converged => (60, 170, 90),
        Behaviour::Bounded => (240, 190, 60),
        Behaviour::Growing => (235, 120, 40),
        Behaviour::Diverged => (200, 60, 60),
        Behaviour::Undefined => (150, 150, 150),
    }
}
