//! `dtfel gains`: one gain vector (`--gains`), or a `(Kp, Kd)` grid (`--kp --kd`).

use super::{fmt_complex, fmt_num, print_table, verdict_lines, yn};
use crate::cli::GainsArgs;
use crate::exit::{from_lib, usage};
use crate::figures::{self, Marker, RegionFigure, RegionLayer};
use crate::limits;
use crate::output;
use crate::parse::number_list;
use crate::progress;
use anyhow::Result;
use dtfel::gains::{ErrorModel, Feedthrough, GainAnalysis, GridAxis, RegionMap, classify_grid};
use dtfel::passivity::SprSettings;
use dtfel::report::analysis_json;
use serde_json::json;
use std::path::Path;

/// Runs the command.
pub fn run(args: &GainsArgs) -> Result<()> {
    let choice = Feedthrough::parse("--d", &args.d).map_err(from_lib)?;
    match (&args.gains, &args.kp, &args.kd) {
        (Some(g), None, None) => {
            if args.out.is_some() {
                return Err(usage("--out: only with the grid form (--kp, --kd)"));
            }
            if args.force {
                return Err(usage(
                    "--force: only with the grid form (--kp, --kd) and --out",
                ));
            }
            if args.points_unchecked {
                return Err(usage(
                    "--points-unchecked: only with the grid form (--kp, --kd)",
                ));
            }
            single(g, choice, args.json)
        }
        (None, Some(kp), Some(kd)) => {
            let kp = grid_axis("--kp", kp)?;
            let kd = grid_axis("--kd", kd)?;
            grid(&kp, &kd, choice, args)
        }
        _ => Err(usage(
            "give either --gains \"K1 .. Km\" or both --kp LO:HI:N and --kd LO:HI:N",
        )),
    }
}

/// Parses `LO:HI:N` and checks what the figure needs: bounds small enough that
/// the padded plot extent stays finite, and N distinct (strictly increasing) values.
fn grid_axis(arg: &str, s: &str) -> Result<GridAxis> {
    let a = GridAxis::parse(arg, s).map_err(from_lib)?;
    if a.lo.abs() > 1e300 || a.hi.abs() > 1e300 {
        return Err(usage(format!(
            "{arg}: LO and HI must lie within -1e300..1e300"
        )));
    }
    if a.values().windows(2).any(|p| p[1] <= p[0]) {
        return Err(usage(format!(
            "{arg}: the {} points from {} to {} are not distinct; use fewer points or a wider range",
            a.n,
            fmt_num(a.lo),
            fmt_num(a.hi)
        )));
    }
    Ok(a)
}

fn single(gains: &str, choice: Feedthrough, json_out: bool) -> Result<()> {
    let k = number_list("--gains", gains)?;
    let model = ErrorModel::with_name(&k, "--gains").map_err(from_lib)?;
    let a = model
        .analyse(choice, &SprSettings::default())
        .map_err(|e| {
            let gains = k.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ");
            // With a pole at z = -1 both choices are undefined: only a number is left.
            let singular = matches!(e, dtfel::Error::UnitCirclePoles { .. })
                && matches!(
                    model.feedthrough(Feedthrough::Paper),
                    Err(dtfel::Error::SingularFeedthrough)
                );
            let hint = if singular {
                Some(
                    "use a number for --d (--d paper is undefined too: A + I is singular, a pole at z = -1)"
                        .to_string(),
                )
            } else {
                super::d_undefined_hint(&e, "--d", "--d paper", "--d spr")
            };
            match (&e, hint) {
                (dtfel::Error::SingularFeedthrough, Some(h)) => usage(format!(
                    "--d: paper's d = c (A + I)^-1 b is undefined for gains [{gains}]: A + I is singular (pole at z = -1); {h}"
                )),
                (dtfel::Error::UnitCirclePoles { .. }, Some(h)) => usage(format!(
                    "--d: d* is undefined for gains [{gains}]: poles on the unit circle; {h}"
                )),
                _ => from_lib(e),
            }
        })?;
    if json_out {
        println!("{}", serde_json::to_string_pretty(&analysis_json(&a))?);
    } else {
        print_table(&analysis_rows(&a));
    }
    Ok(())
}

fn analysis_rows(a: &GainAnalysis) -> Vec<(String, String)> {
    let mut rows = vec![
        (
            "gains K1..Km".to_string(),
            format!(
                "[{}] (K1 on the oldest error sample)",
                a.gains
                    .iter()
                    .map(|x| fmt_num(*x))
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        ),
        ("A Schur".into(), yn(a.schur).into()),
        (
            "poles".into(),
            a.poles
                .iter()
                .map(|p| format!("{} (|z| = {})", fmt_complex(p), fmt_num(p.norm())))
                .collect::<Vec<_>>()
                .join(", "),
        ),
        (
            "d".into(),
            format!("{} ({})", fmt_num(a.d), a.choice.label()),
        ),
        (
            "d* (SPR iff d > d*)".into(),
            a.d_star.map(fmt_num).unwrap_or_else(|| "undefined".into()),
        ),
    ];
    rows.extend(verdict_lines(&a.verdict));
    if let Some(p) = &a.paper {
        let v = |x: Option<f64>| x.map(fmt_num).unwrap_or_else(|| "undefined".into());
        rows.push(("paper (21) Kp+Kd > -1".into(), yn(p.c21).into()));
        rows.push(("paper (22) Kp-Kd > -1".into(), yn(p.c22).into()));
        rows.push((
            "paper (23) > 0".into(),
            format!("{} (value {})", yn(p.c23), v(p.v23)),
        ));
        rows.push((
            "paper (24) <= 0".into(),
            format!("{} (value {})", yn(p.c24), v(p.v24)),
        ));
        rows.push(("paper (21)-(24) all".into(), yn(p.all()).into()));
    }
    match &a.theorem2 {
        Some(t) => rows.push((
            "Theorem 2 (i)-(iii)".into(),
            format!(
                "{} ({} / {} [{}] / {} [{}])",
                yn(t.holds()),
                yn(t.i_schur),
                yn(t.ii),
                fmt_num(t.ii_value),
                yn(t.iii),
                fmt_num(t.iii_value)
            ),
        )),
        None => rows.push((
            "Theorem 2 (i)-(iii)".into(),
            "undefined (A + I singular)".into(),
        )),
    }
    rows
}

fn grid(kp: &GridAxis, kd: &GridAxis, choice: Feedthrough, args: &GainsArgs) -> Result<()> {
    let json_out = args.json;
    limits::grid_points(kp.n, kd.n, limits::MAX_GRID_POINTS, args.points_unchecked)?;
    let tx = output::OutputDir::begin(args.out.as_deref(), args.force, "regions")?;
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let pb = progress::bar(kd.n as u64, "classifying");
    let map = classify_grid(kp, kd, choice, &settings, &|n| pb.set_position(n as u64));
    pb.finish_and_clear();
    write_regions_csv(&tx.dir().join("regions.csv"), &map)?;
    figures::region_figure(&tx.dir().join("regions"), &region_figure(&map, &[]))?;
    let c = map.counts();
    let summary = json!({
        "points": c.points, "schur": c.schur, "paper": c.paper, "pr": c.pr, "spr": c.spr,
        "undecided": c.undecided,
    });
    output::write_json(&tx.dir().join("summary.json"), &summary)?;
    let dir = tx.commit()?;
    if json_out {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        let area = |n: usize| fmt_num(map.area(n));
        println!(
            "grid {} x {} = {} points (Kp {}..{}, Kd {}..{}), d = {}",
            kp.n,
            kd.n,
            c.points,
            fmt_num(kp.lo),
            fmt_num(kp.hi),
            fmt_num(kd.lo),
            fmt_num(kd.hi),
            choice.label()
        );
        print_table(&[
            ("region".into(), "points      area".into()),
            (
                "Schur".into(),
                format!("{:<10}  {}", c.schur, area(c.schur)),
            ),
            (
                "paper (21)-(24)".into(),
                format!("{:<10}  {}", c.paper, area(c.paper)),
            ),
            ("PR (exact)".into(), format!("{:<10}  {}", c.pr, area(c.pr))),
            (
                "SPR (exact)".into(),
                format!("{:<10}  {}", c.spr, area(c.spr)),
            ),
        ]);
        println!(
            "wrote {}/{{regions.csv, regions.svg, regions.png, summary.json}}",
            dir.display()
        );
    }
    Ok(())
}

/// `kp,kd,schur,paper,pr,spr` with 0/1 flags (rows formatted in parallel).
pub fn write_regions_csv(path: &Path, map: &RegionMap) -> Result<()> {
    use rayon::prelude::*;
    use std::fmt::Write as _;
    let nkp = map.kp.len();
    let rows: Vec<String> = map
        .kd
        .par_iter()
        .enumerate()
        .map(|(ikd, kd)| {
            if ikd == 0 {
                crate::exit::panic_point("gains:regions-csv-worker");
            }
            let mut s = String::with_capacity(nkp * 32);
            for (ikp, kp) in map.kp.iter().enumerate() {
                let c = map.cells[ikd * nkp + ikp];
                let _ = writeln!(
                    s,
                    "{},{},{},{},{},{}",
                    super::coordinate(*kp),
                    super::coordinate(*kd),
                    c.schur as u8,
                    c.paper as u8,
                    c.pr as u8,
                    c.spr as u8
                );
            }
            s
        })
        .collect();
    output::write_atomic_with(path, |w| {
        w.write_all(b"kp,kd,schur,paper,pr,spr\n")?;
        for r in &rows {
            w.write_all(r.as_bytes())?;
        }
        Ok(())
    })
}

/// The region figure of a classified grid, with optional markers.
pub fn region_figure(map: &RegionMap, markers: &[Marker]) -> RegionFigure {
    let layer =
        |name: &str, f: fn(&dtfel::gains::RegionCell) -> bool, color: (u8, u8, u8)| RegionLayer {
            outline_only: false,
            name: name.into(),
            inside: map.cells.iter().map(f).collect(),
            color,
        };
    RegionFigure {
        kp: map.kp.clone(),
        kd: map.kd.clone(),
        layers: vec![
            layer("Schur stable", |c| c.schur, (120, 160, 220)),
            layer("paper (21)-(24)", |c| c.paper, (240, 170, 60)),
            layer("PR (exact)", |c| c.pr, (60, 170, 90)),
            layer(
                &format!("SPR (exact, d = {})", map.feedthrough.label()),
                |c| c.spr,
                (200, 60, 60),
            ),
        ],
        markers: markers.to_vec(),
        title: format!(
            "Gain regions of the error model, d = {}",
            map.feedthrough.label()
        ),
        x_label: "Kp = K1 (oldest error sample)".into(),
        y_label: "Kd = K2".into(),
    }
}
