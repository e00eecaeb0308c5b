//! `dtfel reproduce [--out DIR]`: the paper's Figs. 3–5, the gain-region
//! figure, `summary.json`, and the errata report (`report.md`, `report.html`)
//! with every verdict computed during the run, and the robust-adaptation
//! scenarios with and without their safeguards ([`robust`]).

pub mod arm;
pub mod robust;

use super::fmt_num;
use crate::cli::ReproduceArgs;
use crate::cmd::gains::region_figure;
use crate::cmd::sweep::map_figure;
use crate::exit::from_lib;
use crate::figures::{self, LineStyle, Marker, Panel, Series, TimeSeriesFigure, YScale};
use crate::output;
use anyhow::Result;
use dtfel::gains::{Feedthrough, GridAxis, RegionMap};
use dtfel::paper::{self, errata};
use dtfel::sim::{OutcomeRules, SweepCounts, sweep};
use dtfel::sim::{OwnedRow, Run, Scenario, ScenarioSpec, VecTrace, run};
use serde_json::{Map, Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The outcome rules in one sentence, for the reports (the same rules as
/// `dtfel::sim::outcome` with its default numbers).
pub const OUTCOME_SENTENCE: &str = "with tail the RMS error over the last quarter of the run, prev the RMS over the quarter before and r the RMS of the reference over the last quarter, \
    a run is *diverged* if it crossed the divergence limit, *growing* if tail > 1.2 prev or tail > 10 r, \
    *converged* if otherwise tail <= 0.01 r, *bounded* if otherwise tail <= 10 r; \
    *undefined* where d = c (A+I)^-1 b does not exist (docs/scenario-format.md, \"Outcomes\").";

/// Points per axis of the empirical maps.
const SWEEP_POINTS: usize = 61;

type Sweeps = [(&'static str, String, SweepCounts)];

fn sweep_rows(sweeps: &Sweeps) -> Vec<[String; 8]> {
    sweeps
        .iter()
        .map(|(law, _, c)| {
            [
                law.to_string(),
                c.converged.to_string(),
                c.bounded.to_string(),
                c.growing.to_string(),
                c.diverged.to_string(),
                c.undefined.to_string(),
                c.converged_outside_pr.to_string(),
                c.diverged_inside_pr.to_string(),
            ]
        })
        .collect()
}

const SWEEP_HEAD: [&str; 8] = [
    "law",
    "converged",
    "bounded",
    "growing",
    "diverged",
    "undefined",
    "converged outside exact PR",
    "diverged inside exact PR",
];

/// The laws run for every figure: the paper's law as printed (made causal),
/// the recommended one, and causal feedback error learning with a guarantee.
pub const LAWS: [&str; 3] = ["fel", "composite", "augmented-fel"];

struct Figure {
    id: &'static str,
    title: &'static str,
    spec: fn(&str) -> ScenarioSpec,
    scale: YScale,
}

const FIGURES: [Figure; 3] = [
    Figure {
        id: "fig3",
        title: "Fig. 3 (S1): P(z) = 1/(z + 0.5) + 0.1 sin(u(k-1)), gains [0.8, 1.0]",
        spec: paper::s1,
        scale: YScale::Linear,
    },
    Figure {
        id: "fig4",
        title: "Fig. 4 (S2): the same plant, gains [3, 2] (|z| = 1.73), symlog y axes",
        spec: paper::s2,
        scale: YScale::SymLog,
    },
    Figure {
        id: "fig5",
        title: "Fig. 5 (S3): P2(z), third order, biproper, gains [0.8, 1.0]",
        spec: paper::s3,
        scale: YScale::Linear,
    },
];

/// One simulated figure and law.
pub struct LawRun {
    /// The law.
    pub law: &'static str,
    /// The scenario.
    pub scenario: Scenario,
    /// The result.
    pub run: Run,
    /// All rows.
    pub rows: Vec<OwnedRow>,
}

impl LawRun {
    /// RMS of `e` over `[from, to)` (None if no rows there).
    pub fn rms(&self, from: u64, to: u64) -> Option<f64> {
        let sel: Vec<f64> = self
            .rows
            .iter()
            .filter(|r| r.k >= from && r.k < to)
            .map(|r| r.e)
            .collect();
        if sel.is_empty() {
            None
        } else {
            Some((sel.iter().map(|e| e * e).sum::<f64>() / sel.len() as f64).sqrt())
        }
    }

    /// `theta^` in the row of step `k`, if simulated.
    pub fn theta_at(&self, k: u64) -> Option<f64> {
        self.rows
            .iter()
            .find(|r| r.k == k)
            .and_then(|r| r.theta_hat.first().copied())
    }
}

/// Runs the command.
pub fn run_cmd(args: &ReproduceArgs) -> Result<()> {
    let t0 = Instant::now();
    let tx = output::OutputDir::begin(args.out.as_deref(), args.force, "reproduce")?;
    let dir: PathBuf = tx.dir().to_path_buf();
    let total = FIGURES.len() * LAWS.len() + 3 + LAWS.len() + robust::CASES.len() + 3;
    let mut step = 0;
    let mut progress = |what: &str| {
        step += 1;
        eprintln!(
            "[{step}/{total}] {what} ({:.1} s)",
            t0.elapsed().as_secs_f64()
        );
    };

    let mut results: Vec<(&Figure, Vec<LawRun>)> = Vec::new();
    for fig in &FIGURES {
        let mut runs = Vec::new();
        for law in LAWS {
            let scenario = Scenario::from_spec(&(fig.spec)(law), &|_, _, _| {
                Err(dtfel::Error::invalid(
                    "reference",
                    "the paper's scenarios read no files",
                ))
            })
            .map_err(from_lib)?;
            let mut trace = VecTrace::default();
            let r = run(&scenario, &mut trace).map_err(from_lib)?;
            progress(&format!(
                "{} {law}: {}",
                fig.id,
                match r.summary.diverged_at {
                    None => "completed".to_string(),
                    Some(k) => format!("diverged at k = {k}"),
                }
            ));
            runs.push(LawRun {
                law,
                scenario,
                run: r,
                rows: trace.0,
            });
        }
        figures::time_series_figure(&dir.join(fig.id), &figure_of(fig, &runs))?;
        results.push((fig, runs));
    }
    crate::exit::panic_point("reproduce:after-figures");

    let map = errata::region_map_in(401, (-1.5, 3.5), (-2.5, 3.5), Feedthrough::Paper)
        .map_err(from_lib)?;
    let markers = vec![
        Marker {
            kp: 0.8,
            kd: 1.0,
            label: "K=[1 0.8] as gains [0.8, 1]".into(),
        },
        Marker {
            kp: 1.0,
            kd: 0.8,
            label: "K=[1 0.8] literal (Kp, Kd)".into(),
        },
        Marker {
            kp: 3.0,
            kd: 2.0,
            label: "K=[2 3] as gains [3, 2]".into(),
        },
        Marker {
            kp: 2.0,
            kd: 3.0,
            label: "K=[2 3] literal".into(),
        },
    ];
    let mut rf = region_figure(&map, &markers);
    rf.title =
        "Gain regions (d = paper): Schur, the paper's (21)–(24), exact PR; the paper's gains"
            .into();
    figures::region_figure(&dir.join("regions"), &rf)?;
    progress("regions");

    // Empirical stability maps of the three laws on S1's plant, side by side.
    let mut sweeps = Vec::new();
    for law in LAWS {
        let base = Scenario::from_spec(&paper::s1(law), &|_, _, _| {
            Err(dtfel::Error::invalid(
                "reference",
                "the paper's scenarios read no files",
            ))
        })
        .map_err(from_lib)?;
        let kp = GridAxis::new("kp", -1.2, 1.2, SWEEP_POINTS).map_err(from_lib)?;
        let kd = GridAxis::new("kd", -2.2, 2.2, SWEEP_POINTS).map_err(from_lib)?;
        let m = sweep(&base, &kp, &kd, &OutcomeRules::default(), &|_| {}).map_err(from_lib)?;
        let id = format!("sweep-{law}");
        figures::region_figure(&dir.join(&id), &map_figure(&m, "S1", law))?;
        progress(&format!("sweep {law}"));
        sweeps.push((law, id, m.counts()));
    }

    // The robust-adaptation scenarios, each with and without its safeguard.
    let robust = robust::run_all(&mut progress)?;
    figures::time_series_figure(&dir.join("robust"), &robust::figure(&robust))?;
    // The two-link arm: a continuous plant under FEL, learning against fixed.
    let arm = arm::run_all(&mut progress)?;
    figures::time_series_figure(&dir.join("arm"), &arm::figure(&arm))?;

    let inputs = errata::ErrataInputs::default();
    let all = errata::all(&inputs, &map).map_err(from_lib)?;
    progress("errata");

    let mut summary = summary_json(&results);
    if let Value::Object(m) = &mut summary {
        m.insert("robust".into(), robust::summary_json(&robust));
        m.insert("arm".into(), arm::summary_json(&arm));
        m.insert("regions".into(), regions_json(&map));
        m.insert("sweeps".into(), sweeps_json(&sweeps));
        m.insert("errata".into(), errata_json(&all));
    }
    output::write_json(&dir.join("summary.json"), &summary)?;
    let mut md = report_md(&results, &map, &all, &sweeps, &robust);
    md.push_str(&arm::report_md(&arm));
    output::write_atomic(&dir.join("report.md"), md.as_bytes())?;
    let html = report_html(&results, &map, &all, &sweeps, &robust, &dir)?;
    let html = match html.rfind("</body>") {
        Some(i) => format!(
            "{}{}{}",
            &html[..i],
            arm::report_html(&arm, &inline_svg(&dir, "arm")?),
            &html[i..]
        ),
        None => html + &arm::report_html(&arm, &inline_svg(&dir, "arm")?),
    };
    output::write_atomic(&dir.join("report.html"), html.as_bytes())?;
    let dir = tx.commit()?;
    progress("report");

    print_table(&results, &all);
    robust::print_table(&robust);
    println!(
        "wrote {} (fig3/4/5, regions, sweep-*, robust, arm: .svg and .png; summary.json, report.md, report.html) in {:.1} s",
        dir.display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(())
}

fn figure_of(fig: &Figure, runs: &[LawRun]) -> TimeSeriesFigure {
    let colors = [(214, 39, 40), (31, 119, 180), (44, 160, 44)];
    let k = |r: &LawRun| r.rows.iter().map(|x| x.k as f64).collect::<Vec<_>>();
    let mut out = vec![Series {
        name: "reference x_d".into(),
        x: k(&runs[0]),
        y: runs[0].rows.iter().map(|r| r.xd).collect(),
        style: LineStyle::Dashed,
        color: Some((90, 90, 90)),
    }];
    let mut err = Vec::new();
    let mut est = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        out.push(Series {
            name: format!("y ({})", r.law),
            x: k(r),
            y: r.rows.iter().map(|x| x.y).collect(),
            style: LineStyle::Solid,
            color: Some(colors[i % 3]),
        });
        err.push(Series {
            name: format!("e ({})", r.law),
            x: k(r),
            y: r.rows.iter().map(|x| x.e).collect(),
            style: LineStyle::Solid,
            color: Some(colors[i % 3]),
        });
        est.push(Series {
            name: format!("theta^ ({})", r.law),
            x: k(r),
            y: r.rows.iter().map(|x| x.theta_hat[0]).collect(),
            style: LineStyle::Solid,
            color: Some(colors[i % 3]),
        });
    }
    // The x range is what was simulated (a diverged run ends early).
    let last = runs
        .iter()
        .filter_map(|r| r.rows.last().map(|x| x.k as f64))
        .fold(0.0, f64::max);
    let theta = runs[0].scenario.plant.theta()[0];
    est.push(Series {
        name: format!("theta = {} (true)", fmt_num(theta)),
        x: vec![0.0, last],
        y: vec![theta, theta],
        style: LineStyle::Dashed,
        color: Some((90, 90, 90)),
    });
    TimeSeriesFigure {
        title: fig.title.into(),
        panels: vec![
            Panel {
                y_label: "x_d and y".into(),
                series: out,
                y_scale: fig.scale,
            },
            Panel {
                y_label: "error e".into(),
                series: err,
                y_scale: fig.scale,
            },
            Panel {
                y_label: "estimate".into(),
                series: est,
                y_scale: fig.scale,
            },
        ],
        shaded: runs[0]
            .scenario
            .disturbance
            .windows(runs[0].scenario.steps)
            .iter()
            .filter(|&&(a, _)| (a as f64) < last)
            .map(|&(a, b)| (a as f64, (b as f64).min(last)))
            .collect(),
        shaded_label: "disturbance on".into(),
        ..TimeSeriesFigure::default()
    }
}

fn summary_json(results: &[(&Figure, Vec<LawRun>)]) -> Value {
    let mut top = Map::new();
    for (fig, runs) in results {
        let mut laws = Map::new();
        for r in runs {
            laws.insert(r.law.into(), r.run.summary.to_json());
        }
        // The figure's own summary is the paper's law (fel); every law is under "laws".
        let mut first = match runs[0].run.summary.to_json() {
            Value::Object(m) => m,
            _ => Map::new(),
        };
        first.insert("law".into(), json!(runs[0].law));
        first.insert("laws".into(), Value::Object(laws));
        top.insert(fig.id.into(), Value::Object(first));
    }
    Value::Object(top)
}

/// The region counts of the region figure's grid, for `summary.json`.
fn regions_json(map: &RegionMap) -> Value {
    let c = map.counts();
    json!({
        "grid": {"kp": [map.kp[0], map.kp.last()], "kd": [map.kd[0], map.kd.last()],
                 "points_per_axis": [map.kp.len(), map.kd.len()]},
        "d": map.feedthrough.label(),
        "points": c.points,
        "schur": c.schur,
        "paper": c.paper,
        "pr": c.pr,
        "spr": c.spr,
    })
}

/// Each law's map counts, for `summary.json`.
fn sweeps_json(sweeps: &Sweeps) -> Value {
    let mut m = Map::new();
    for (law, _, c) in sweeps {
        m.insert(
            law.to_string(),
            serde_json::to_value(c).unwrap_or(Value::Null),
        );
    }
    Value::Object(m)
}

/// Every erratum with its verdict and findings, for `summary.json` (a script
/// can check the report without reading markdown).
fn errata_json(all: &[errata::Erratum]) -> Value {
    Value::Array(
        all.iter()
            .map(|e| {
                json!({
                    "number": e.number,
                    "title": e.title,
                    "verdict": if e.confirmed { "confirmed" } else { "not confirmed" },
                    "findings": e.findings.iter().map(|f| json!({"label": f.label, "value": f.value})).collect::<Vec<_>>(),
                })
            })
            .collect(),
    )
}

fn opt(x: Option<f64>) -> String {
    x.map(fmt_num).unwrap_or_else(|| "—".into())
}

struct Row {
    fig: &'static str,
    law: &'static str,
    outcome: String,
    before: String,
    after: String,
    theta: String,
}

fn rows(results: &[(&Figure, Vec<LawRun>)]) -> Vec<Row> {
    let mut out = Vec::new();
    for (fig, runs) in results {
        for r in runs {
            let s = &r.run.summary;
            out.push(Row {
                fig: fig.id,
                law: r.law,
                outcome: match s.diverged_at {
                    None => format!("completed, {}", s.behaviour),
                    Some(k) => format!("diverged at k = {k}"),
                },
                before: opt(r.rms(100, 400)),
                after: opt(r.rms(600, 1000)),
                theta: s
                    .theta_hat_final
                    .first()
                    .map(|t| fmt_num(*t))
                    .unwrap_or_default(),
            });
        }
    }
    out
}

fn print_table(results: &[(&Figure, Vec<LawRun>)], all: &[errata::Erratum]) {
    let rows = rows(results);
    println!(
        "{:<6} {:<14} {:<22} {:>16} {:>16} {:>14}",
        "figure", "law", "outcome", "RMS [100,400)", "RMS [600,1000)", "final theta^"
    );
    for r in &rows {
        println!(
            "{:<6} {:<14} {:<22} {:>16} {:>16} {:>14}",
            r.fig, r.law, r.outcome, r.before, r.after, r.theta
        );
    }
    let confirmed = all.iter().filter(|e| e.confirmed).count();
    println!(
        "errata: {confirmed} of {} confirmed by computation (report.md)",
        all.len()
    );
}

/// `theta^` at `k = 399` (just before the disturbance) for each law.
fn estimates_at_399(runs: &[LawRun]) -> String {
    runs.iter()
        .map(|r| format!("{} ({})", opt(r.theta_at(399)), r.law))
        .collect::<Vec<_>>()
        .join(", ")
}

fn region_lines(map: &RegionMap) -> Vec<(String, usize, f64)> {
    let c = map.counts();
    vec![
        ("Schur stable".into(), c.schur, map.area(c.schur)),
        ("the paper's (21)–(24)".into(), c.paper, map.area(c.paper)),
        ("exact PR (d = paper)".into(), c.pr, map.area(c.pr)),
        ("exact SPR (d = paper)".into(), c.spr, map.area(c.spr)),
    ]
}

fn report_md(
    results: &[(&Figure, Vec<LawRun>)],
    map: &RegionMap,
    all: &[errata::Erratum],
    sweeps: &Sweeps,
    robust: &[robust::RobustResult],
) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# dtfel: the paper reproduced, and its errata computed\n"
    );
    let _ = writeln!(
        s,
        "Wongsura & Kongprawechnon, \"Discrete-Time Feedback Error Learning and Nonlinear Adaptive Controller\" (ECTI 2007). \
         Generated by `dtfel reproduce` (dtfel {}). Every number below was computed during this run.\n",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        s,
        "## Simulations (the paper's scenarios: docs/theory.md, section 8)\n"
    );
    let _ = writeln!(
        s,
        "All: α = -1, Γ = 0.1, θ^(0) = 0, x_d(k) = sin(2πk/100), 1000 steps, w = 0.5 for 400 <= k < 450, d = c (A+I)^-1 b. \
         `fel` is the paper's law as printed, made causal; `composite` is the recommended law.\n"
    );
    let _ = writeln!(
        s,
        "| figure | law | outcome | RMS e on [100, 400) | RMS e on [600, 1000) | final θ^ |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|");
    for r in rows(results) {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            r.fig, r.law, r.outcome, r.before, r.after, r.theta
        );
    }
    let _ = writeln!(s);
    for (fig, runs) in results {
        let _ = writeln!(s, "### {}\n\n![{}]({}.svg)\n", fig.title, fig.id, fig.id);
        let _ = writeln!(s, "θ^ at k = 399: {}.\n", estimates_at_399(runs));
    }
    let _ = writeln!(s, "## Gain regions in the (Kp, Kd) plane\n");
    let _ = writeln!(
        s,
        "Grid {} x {} over Kp in [{}, {}], Kd in [{}, {}] (Kp = K1 on the oldest error sample).\n",
        map.kp.len(),
        map.kd.len(),
        fmt_num(map.kp[0]),
        fmt_num(*map.kp.last().unwrap_or(&0.0)),
        fmt_num(map.kd[0]),
        fmt_num(*map.kd.last().unwrap_or(&0.0))
    );
    let _ = writeln!(s, "| region | grid points | area |");
    let _ = writeln!(s, "|---|---|---|");
    for (name, n, a) in region_lines(map) {
        let _ = writeln!(s, "| {name} | {n} | {} |", fmt_num(a));
    }
    let _ = writeln!(s, "\n![regions](regions.svg)\n");
    let _ = writeln!(
        s,
        "## Empirical stability maps of the three laws (S1's plant)\n"
    );
    let _ = writeln!(
        s,
        "The full simulation at each of {n} x {n} gain pairs (Kp in [-1.2, 1.2], Kd in [-2.2, 2.2]), each labelled by the outcome rules: {}\n",
        OUTCOME_SENTENCE,
        n = SWEEP_POINTS
    );
    let _ = writeln!(s, "| {} |", SWEEP_HEAD.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(SWEEP_HEAD.len()));
    for r in sweep_rows(sweeps) {
        let _ = writeln!(s, "| {} |", r.join(" | "));
    }
    let _ = writeln!(s);
    for (law, id, _) in sweeps {
        let _ = writeln!(s, "![{law}]({id}.svg)");
    }
    let _ = writeln!(s);
    s.push_str(&robust::report_md(robust));
    let _ = writeln!(s, "## Errata (docs/theory.md, section 9)\n");
    for e in all {
        let _ = writeln!(s, "### {}. {}\n", e.number, e.title);
        let _ = writeln!(s, "- **The paper:** {}", e.claim);
        let _ = writeln!(s, "- **Correct:** {}", e.correction);
        let _ = writeln!(s, "- **Computed:**\n");
        let _ = writeln!(s, "| quantity | value |");
        let _ = writeln!(s, "|---|---|");
        for f in &e.findings {
            let _ = writeln!(
                s,
                "| {} | {} |",
                f.label.replace('|', "\\|"),
                f.value.replace('|', "\\|")
            );
        }
        let _ = writeln!(
            s,
            "\n**Verdict:** {}\n",
            if e.confirmed {
                "confirmed by the computation above."
            } else {
                "NOT confirmed by this computation."
            }
        );
    }
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn inline_svg(dir: &Path, id: &str) -> Result<String> {
    let path = dir.join(format!("{id}.svg"));
    let text = std::fs::read_to_string(&path)
        .map_err(|e| output::OutputError::wrap("read", &path, e.into()))?;
    // Drop an XML declaration if present; the SVG element can be embedded as is.
    Ok(match text.find("<svg") {
        Some(i) => text[i..].to_string(),
        None => text,
    })
}

fn report_html(
    results: &[(&Figure, Vec<LawRun>)],
    map: &RegionMap,
    all: &[errata::Erratum],
    sweeps: &Sweeps,
    robust: &[robust::RobustResult],
    dir: &Path,
) -> Result<String> {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>dtfel: the paper reproduced</title>\n<style>\
         body{{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;line-height:1.45}}\
         table{{border-collapse:collapse;margin:0.5em 0}}td,th{{border:1px solid #bbb;padding:0.25em 0.6em;text-align:left}}\
         th{{background:#f0f0f0}}.ok{{color:#176317;font-weight:bold}}.no{{color:#a11;font-weight:bold}}\
         figure{{margin:1em 0}}svg{{max-width:100%;height:auto}}</style></head><body>"
    );
    let _ = writeln!(
        s,
        "<h1>dtfel: the paper reproduced, and its errata computed</h1>"
    );
    let _ = writeln!(
        s,
        "<p>Wongsura &amp; Kongprawechnon, “Discrete-Time Feedback Error Learning and Nonlinear Adaptive Controller” (ECTI 2007). \
         Generated by <code>dtfel reproduce</code> (dtfel {}). Every number was computed during this run.</p>",
        env!("CARGO_PKG_VERSION")
    );
    let _ = writeln!(
        s,
        "<h2>Simulations</h2><p>All: α = -1, Γ = 0.1, θ^(0) = 0, x_d(k) = sin(2πk/100), 1000 steps, w = 0.5 for 400 &lt;= k &lt; 450, d = c (A+I)^-1 b. \
         <code>fel</code> is the paper's law as printed, made causal; <code>composite</code> is the recommended law. Outcome labels: {}</p>",
        esc(OUTCOME_SENTENCE)
    );
    let _ = writeln!(
        s,
        "<table><tr><th>figure</th><th>law</th><th>outcome</th><th>RMS e on [100, 400)</th><th>RMS e on [600, 1000)</th><th>final θ^</th></tr>"
    );
    for r in rows(results) {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            r.fig,
            r.law,
            esc(&r.outcome),
            r.before,
            r.after,
            r.theta
        );
    }
    let _ = writeln!(s, "</table>");
    for (fig, runs) in results {
        let _ = writeln!(
            s,
            "<h3>{}</h3><figure>{}</figure><p>θ^ at k = 399: {}.</p>",
            esc(fig.title),
            inline_svg(dir, fig.id)?,
            esc(&estimates_at_399(runs))
        );
    }
    let _ = writeln!(
        s,
        "<h2>Gain regions</h2><table><tr><th>region</th><th>grid points</th><th>area</th></tr>"
    );
    for (name, n, a) in region_lines(map) {
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{n}</td><td>{}</td></tr>",
            esc(&name),
            fmt_num(a)
        );
    }
    let _ = writeln!(
        s,
        "</table><figure>{}</figure>",
        inline_svg(dir, "regions")?
    );
    let _ = writeln!(
        s,
        "<h2>Empirical stability maps of the three laws (S1's plant)</h2><p>The full simulation at each of {n} x {n} gain pairs (Kp in [-1.2, 1.2], Kd in [-2.2, 2.2]), each labelled by the outcome rules: {}</p><table><tr>",
        esc(OUTCOME_SENTENCE),
        n = SWEEP_POINTS
    );
    for h in SWEEP_HEAD {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    let _ = writeln!(s, "</tr>");
    for r in sweep_rows(sweeps) {
        let _ = writeln!(
            s,
            "<tr>{}</tr>",
            r.iter()
                .map(|c| format!("<td>{}</td>", esc(c)))
                .collect::<String>()
        );
    }
    let _ = writeln!(s, "</table>");
    // One map per row, at the page's full width (side by side they were a
    // third of it, too small to read).
    for (law, id, _) in sweeps {
        let _ = writeln!(
            s,
            "<figure><figcaption>{}</figcaption>{}</figure>",
            esc(law),
            inline_svg(dir, id)?
        );
    }
    s.push_str(&robust::report_html(robust, &inline_svg(dir, "robust")?));
    let _ = writeln!(s, "<h2>Errata</h2>");
    for e in all {
        let _ = writeln!(s, "<h3>{}. {}</h3>", e.number, esc(&e.title));
        let _ = writeln!(
            s,
            "<p><b>The paper:</b> {}<br><b>Correct:</b> {}</p>",
            esc(&e.claim),
            esc(&e.correction)
        );
        let _ = writeln!(s, "<table><tr><th>quantity</th><th>value</th></tr>");
        for f in &e.findings {
            let _ = writeln!(
                s,
                "<tr><td>{}</td><td>{}</td></tr>",
                esc(&f.label),
                esc(&f.value)
            );
        }
        let _ = writeln!(
            s,
            "</table><p>Verdict: {}</p>",
            if e.confirmed {
                "<span class=\"ok\">confirmed</span> by the computation above."
            } else {
                "<span class=\"no\">not confirmed</span> by this computation."
            }
        );
    }
    let _ = writeln!(s, "</body></html>");
    Ok(s)
}
