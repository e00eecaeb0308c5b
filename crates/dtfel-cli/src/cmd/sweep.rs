//! `dtfel sweep SCENARIO.toml --kp LO:HI:N --kd LO:HI:N [--tol X] [--threads N] [--out DIR] [--json]`:
//! the full simulation at every grid point, beside the exact regions.

use super::fmt_num;
use crate::cli::SweepArgs;
use crate::exit::{from_lib, usage};
use crate::figures::{self, RegionFigure, RegionLayer};
use crate::output;
use crate::progress;
use crate::scenario_file;
use anyhow::Result;
use dtfel::gains::GridAxis;
use dtfel::sim::{Behaviour, OutcomeRules, PointOutcome, SweepMap, sweep};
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
    let rules = OutcomeRules {
        converged_tol: tol,
        ..OutcomeRules::default()
    };
    if scenario.controller.gains.len() != 2 {
        return Err(usage(format!(
            "{}: controller.gains: a sweep needs exactly two taps (Kp = K1, Kd = K2); the scenario has {}",
            args.scenario.display(),
            scenario.controller.gains.len()
        )));
    }
    let threads = match args.threads {
        Some(0) => return Err(usage("--threads: must be at least 1")),
        Some(n) => n,
        None => std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1),
    };
    let points = kp.n as u64 * kd.n as u64;
    if points > 4_000_000 {
        return Err(usage(format!(
            "--kp/--kd: {points} points is too many for a sweep (at most 4000000)"
        )));
    }
    let dir: PathBuf = match &args.out {
        Some(d) => d.clone(),
        None => output::fresh_out_dir(&format!("{}-sweep", scenario.name)),
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {threads} threads: {e}"))?;
    let pb = progress::bar(kd.n as u64, "sweeping");
    let map = pool
        .install(|| sweep(&scenario, &kp, &kd, &rules, &|n| pb.set_position(n as u64)))
        .map_err(from_lib)?;
    pb.finish_and_clear();
    output::prepare_out_dir(&dir)?;
    write_map_csv(&dir.join("map.csv"), &map)?;
    figures::region_figure(
        &dir.join("map"),
        &map_figure(&map, &scenario.name, scenario.controller.law.name()),
    )?;
    let c = map.counts();
    output::write_json(&dir.join("summary.json"), &c)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        println!(
            "{}: {} law, {} x {} = {} points; converged: RMS error of the last quarter <= {} x the reference's (rules: dtfel sweep --help)",
            scenario.name,
            scenario.controller.law.name(),
            kp.n,
            kd.n,
            c.points,
            fmt_num(tol)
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

/// `kp,kd,outcome,rms_tail,diverged_at,growth_rate`.
pub fn write_map_csv(path: &Path, map: &SweepMap) -> Result<()> {
    output::write_atomic_with(path, |w| {
        writeln!(w, "kp,kd,outcome,rms_tail,diverged_at,growth_rate")?;
        let n = map.kp.len();
        for (i, p) in map.points.iter().enumerate() {
            let rms = p.rms_tail.map(|x| format!("{x:?}")).unwrap_or_default();
            let div = p.diverged_at.map(|k| k.to_string()).unwrap_or_default();
            let rate = p.growth_rate.map(|x| format!("{x:?}")).unwrap_or_default();
            writeln!(
                w,
                "{:?},{:?},{},{rms},{div},{rate}",
                map.kp[i % n],
                map.kd[i / n],
                p.outcome.name()
            )?;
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
