//! `dtfel sweep SCENARIO.toml --kp LO:HI:N --kd LO:HI:N [--tol X] [--threads N] [--out DIR] [--json]`:
//! the full simulation at every grid point, beside the exact regions.

use super::fmt_num;
use crate::cli::SweepArgs;
use crate::exit::{from_lib, usage};
use crate::figures::{self, RegionFigure, RegionLayer};
use crate::limits;
use crate::output;
use crate::progress;
use crate::scenario_file;
use anyhow::Result;
use dtfel::gains::{Feedthrough, GridAxis, classify_grid};
use dtfel::passivity::SprSettings;
use dtfel::sim::sweep::sweep_point;
use dtfel::sim::{Behaviour, OutcomeRules, PointOutcome, SweepMap, SweepPoint, sweep};
use dtfel::study::Shard;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Runs the command.
pub fn run_cmd(args: &SweepArgs) -> Result<()> {
    let scenario = scenario_file::load(&args.scenario)?;
    let kp = GridAxis::parse("--kp", &args.kp).map_err(from_lib)?;
    let kd = GridAxis::parse("--kd", &args.kd).map_err(from_lib)?;
    let tol = args.tol;
    if !tol.is_finite() || tol <= 0.0 || tol > 10.0 {
        return Err(usage(
            "--tol: must be a positive number at most 10 (the bounded multiple)",
        ));
    }
    let rules = rules_for(tol);
    if scenario.controller.gains.len() != 2 {
        return Err(usage(format!(
            "{}: controller.gains: a sweep needs exactly two taps (Kp = K1, Kd = K2); the scenario has {}",
            args.scenario.display(),
            scenario.controller.gains.len()
        )));
    }
    let threads = limits::threads(args.threads, args.threads_unchecked)?;
    limits::grid_points(kp.n, kd.n, limits::MAX_SWEEP_POINTS, args.points_unchecked)?;
    let tx = output::OutputDir::begin(
        args.out.as_deref(),
        args.force,
        &format!("{}-sweep", scenario.name),
    )?;
    let dir: PathBuf = tx.dir().to_path_buf();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {threads} threads: {e}"))?;
    let meta = SweepMeta {
        name: scenario.name.clone(),
        law: scenario.controller.law.name().to_string(),
        kp: args.kp.clone(),
        kd: args.kd.clone(),
        tol,
        d: feedthrough_text(scenario.controller.d_choice),
    };
    if let Some(s) = &args.shard {
        let sh = Shard::parse("--shard", s).map_err(from_lib)?;
        return run_shard(&scenario, &meta, sh, &pool, tx, args.json);
    }
    let pb = progress::bar(kd.n as u64, "sweeping");
    let map = pool
        .install(|| sweep(&scenario, &kp, &kd, &rules, &|n| pb.set_position(n as u64)))
        .map_err(from_lib)?;
    pb.finish_and_clear();
    write_outputs(&dir, &meta, &map)?;
    let dir = tx.commit()?;
    print_outputs(&dir, &meta, &map, args.json)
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
    /// The scenario's feedthrough choice (`paper`, `spr:MARGIN` or a number).
    pub d: String,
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

/// Computes the shard's points (index `I` mod `N`) and writes a shard folder.
fn run_shard(
    scenario: &dtfel::sim::Scenario,
    meta: &SweepMeta,
    sh: Shard,
    pool: &rayon::ThreadPool,
    tx: output::OutputDir,
    json: bool,
) -> Result<()> {
    let dir = tx.dir().to_path_buf();
    use rayon::prelude::*;
    let (kp, kd) = meta.axes()?;
    let total = (kp.n * kd.n) as u64;
    let idx: Vec<u64> = (sh.index..total).step_by(sh.count as usize).collect();
    let pb = progress::bar(idx.len() as u64, "sweeping");
    let done = std::sync::atomic::AtomicU64::new(0);
    let points: Vec<(u64, SweepPoint)> = pool.install(|| {
        idx.par_iter()
            .map(|&i| {
                let (p, d) = (kp.value(i as usize % kp.n), kd.value(i as usize / kp.n));
                let r = sweep_point(scenario, p, d, &rules_for(meta.tol));
                pb.set_position(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                (i, r)
            })
            .collect()
    });
    pb.finish_and_clear();
    crate::cmd::merge::write_shard(&dir, "sweep", sh, meta, |w| {
        writeln!(w, "index,kp,kd,outcome,rms_tail,diverged_at,growth_rate")?;
        for (i, p) in &points {
            let i = *i as usize;
            writeln!(
                w,
                "{i},{}",
                map_row(kp.value(i % kp.n), kd.value(i / kp.n), p)
            )?;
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
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let regions = classify_grid(&kp, &kd, feedthrough_of(&meta.d)?, &settings, &|_| {});
    let map = SweepMap {
        kp: kp.values(),
        kd: kd.values(),
        points,
        regions,
    };
    write_outputs(dir, meta, &map)?;
    Ok(map)
}

/// Writes `map.csv`, the map figure and `summary.json`.
fn write_outputs(dir: &Path, meta: &SweepMeta, map: &SweepMap) -> Result<()> {
    write_map_csv(&dir.join("map.csv"), map)?;
    figures::region_figure(
        &dir.join("map"),
        &map_figure(map, &crate::exit::echo(&meta.name), &meta.law),
    )?;
    output::write_json(&dir.join("summary.json"), &map.counts())
}

/// Prints a sweep's summary (text or `--json`); `dir` is where its files are.
pub fn print_outputs(dir: &Path, meta: &SweepMeta, map: &SweepMap, json: bool) -> Result<()> {
    let c = map.counts();
    if json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        println!(
            "{}: {} law, {} x {} = {} points; converged: RMS error of the last quarter <= {} x the reference's (rules: dtfel sweep --help)",
            crate::exit::echo(&meta.name),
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
        println!(
            "converged outside the exact PR region  {}",
            c.converged_outside_pr
        );
        println!(
            "diverged inside the exact PR region    {}",
            c.diverged_inside_pr
        );
        println!(
            "wrote {}/{{map.csv, map.svg, map.png, summary.json}}",
            dir.display()
        );
    }
    Ok(())
}

/// One `map.csv` row after its index: `kp,kd,outcome,rms_tail,diverged_at,growth_rate`.
fn map_row(kp: f64, kd: f64, p: &SweepPoint) -> String {
    let rms = p.rms_tail.map(|x| format!("{x:?}")).unwrap_or_default();
    let div = p.diverged_at.map(|k| k.to_string()).unwrap_or_default();
    let rate = p.growth_rate.map(|x| format!("{x:?}")).unwrap_or_default();
    format!(
        "{},{},{},{rms},{div},{rate}",
        super::coordinate(kp),
        super::coordinate(kd),
        p.outcome.name()
    )
}

/// `kp,kd,outcome,rms_tail,diverged_at,growth_rate`.
pub fn write_map_csv(path: &Path, map: &SweepMap) -> Result<()> {
    output::write_atomic_with(path, |w| {
        writeln!(w, "kp,kd,outcome,rms_tail,diverged_at,growth_rate")?;
        let n = map.kp.len();
        for (i, p) in map.points.iter().enumerate() {
            writeln!(w, "{}", map_row(map.kp[i % n], map.kd[i / n], p))?;
        }
        Ok(())
    })
}

/// The empirical map with the Schur and exact PR regions drawn over it.
pub fn map_figure(map: &SweepMap, name: &str, law: &str) -> RegionFigure {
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
            .chain([
                RegionLayer {
                    outline_only: true,
                    name: "Schur (exact)".into(),
                    inside: map.regions.cells.iter().map(|c| c.schur).collect(),
                    color: (40, 80, 200),
                },
                RegionLayer {
                    outline_only: true,
                    name: format!("PR (exact, d = {})", map.regions.feedthrough.label()),
                    inside: map.regions.cells.iter().map(|c| c.pr).collect(),
                    color: (20, 20, 20),
                },
            ])
            .collect(),
        markers: Vec::new(),
        title: format!("{name}: {law} law over the (Kp, Kd) plane"),
        x_label: "Kp = K1 (oldest error sample)".into(),
        y_label: "Kd = K2".into(),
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
