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
use dtfel::gains::GridAxis;
use dtfel::sim::{PointOutcome, SweepMap, sweep};
use std::path::Path;

/// Runs the command.
pub fn run_cmd(args: &SweepArgs) -> Result<()> {
    let scenario = scenario_file::load(&args.scenario)?;
    let kp = GridAxis::parse("--kp", &args.kp).map_err(from_lib)?;
    let kd = GridAxis::parse("--kd", &args.kd).map_err(from_lib)?;
    let tol = args.tol;
    if !tol.is_finite() || tol <= 0.0 {
        return Err(usage("--tol: must be a positive number"));
    }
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
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start {threads} threads: {e}"))?;
    let pb = progress::bar(kd.n as u64, "sweeping");
    let map = pool
        .install(|| sweep(&scenario, &kp, &kd, tol, &|n| pb.set_position(n as u64)))
        .map_err(from_lib)?;
    pb.finish_and_clear();
    write_map_csv(&tx.dir().join("map.csv"), &map)?;
    figures::region_figure(
        &tx.dir().join("map"),
        &map_figure(
            &map,
            &crate::exit::echo(&scenario.name),
            scenario.controller.law.name(),
        ),
    )?;
    let c = map.counts();
    output::write_json(&tx.dir().join("summary.json"), &c)?;
    let dir = tx.commit()?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&c)?);
    } else {
        println!(
            "{}: {} law, {} x {} = {} points, tol {} on the RMS error of the last quarter",
            crate::exit::echo(&scenario.name),
            scenario.controller.law.name(),
            kp.n,
            kd.n,
            c.points,
            fmt_num(tol)
        );
        println!("converged  {}", c.converged);
        println!("bounded    {}", c.bounded);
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

/// `kp,kd,outcome,rms_tail,diverged_at`.
pub fn write_map_csv(path: &Path, map: &SweepMap) -> Result<()> {
    output::write_atomic_with(path, |w| {
        writeln!(w, "kp,kd,outcome,rms_tail,diverged_at")?;
        let n = map.kp.len();
        for (i, p) in map.points.iter().enumerate() {
            let rms = p.rms_tail.map(|x| format!("{x:?}")).unwrap_or_default();
            let div = p.diverged_at.map(|k| k.to_string()).unwrap_or_default();
            writeln!(
                w,
                "{:?},{:?},{},{rms},{div}",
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
        layers: vec![
            RegionLayer {
                outline_only: false,
                name: "converged".into(),
                inside: of(PointOutcome::Converged),
                color: (60, 170, 90),
            },
            RegionLayer {
                outline_only: false,
                name: "bounded".into(),
                inside: of(PointOutcome::Bounded),
                color: (240, 190, 60),
            },
            RegionLayer {
                outline_only: false,
                name: "diverged".into(),
                inside: of(PointOutcome::Diverged),
                color: (200, 60, 60),
            },
            RegionLayer {
                outline_only: false,
                name: "undefined".into(),
                inside: of(PointOutcome::Undefined),
                color: (150, 150, 150),
            },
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
        ],
        markers: Vec::new(),
        title: format!("{name}: {law} law over the (Kp, Kd) plane"),
        x_label: "Kp = K1 (oldest error sample)".into(),
        y_label: "Kd = K2".into(),
    }
}
