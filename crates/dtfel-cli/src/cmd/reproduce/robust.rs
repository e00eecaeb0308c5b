//! The robust-adaptation part of `dtfel reproduce` (issue 6): each shipped
//! `scenarios/robust-*.toml` run as shipped and once more without its
//! safeguard, the figure `robust.svg`/`.png`, the `robust` entry of
//! `summary.json` and the report's section.
//!
//! The scenario files are embedded in the binary, so `reproduce` needs no files.

use crate::cmd::fmt_num;
use crate::exit::{from_lib, one_line};
use crate::figures::{LineStyle, Panel, Series, TimeSeriesFigure, YScale};
use crate::scenario_file::parse_spec;
use anyhow::{Result, anyhow};
use dtfel::sim::spec::{DisturbanceSpec, GammaSpec, ReferenceSpec};
use dtfel::sim::{Outcome, Scenario, ScenarioSpec, Summary, TraceRow, TraceSink, run};
use serde_json::{Map, Value, json};
use std::fmt::Write as _;

/// A safeguard (docs/scenario-format.md, `[controller]`) that a robust scenario turns on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Safeguard {
    /// `projection = { min, max }`.
    Projection,
    /// `dead_zone = delta`.
    DeadZone,
    /// `leakage = sigma`.
    Leakage,
}

impl Safeguard {
    /// The scenario file's key.
    pub fn key(self) -> &'static str {
        match self {
            Safeguard::Projection => "projection",
            Safeguard::DeadZone => "dead_zone",
            Safeguard::Leakage => "leakage",
        }
    }

    /// The setting in `spec`, as text (None if the scenario does not set it).
    pub fn setting(self, spec: &ScenarioSpec) -> Option<String> {
        let list = |v: &[f64]| {
            format!(
                "[{}]",
                v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ")
            )
        };
        let c = &spec.controller;
        match self {
            Safeguard::Projection => c
                .projection
                .as_ref()
                .map(|p| format!("{{ min = {}, max = {} }}", list(&p.min), list(&p.max))),
            Safeguard::DeadZone => c.dead_zone.map(fmt_num),
            Safeguard::Leakage => c.leakage.map(fmt_num),
        }
    }

    /// `spec` without the safeguard.
    pub fn remove(self, spec: &ScenarioSpec) -> ScenarioSpec {
        let mut s = spec.clone();
        match self {
            Safeguard::Projection => s.controller.projection = None,
            Safeguard::DeadZone => s.controller.dead_zone = None,
            Safeguard::Leakage => s.controller.leakage = None,
        }
        s
    }
}

/// One embedded robust scenario.
pub struct RobustCase {
    /// Key in `summary.json` (the file name without `robust-`).
    pub id: &'static str,
    /// The situation it stands for (issue 6, item 2).
    pub situation: &'static str,
    /// The safeguard the file turns on.
    pub safeguard: Safeguard,
    /// The file's text.
    pub text: &'static str,
}

/// The shipped robust scenarios, in figure order.
pub const CASES: [RobustCase; 4] = [
    RobustCase {
        id: "projection",
        situation: "unmodelled dynamics, bounded noise",
        safeguard: Safeguard::Projection,
        text: include_str!("../../../../../scenarios/robust-projection.toml"),
    },
    RobustCase {
        id: "dead-zone",
        situation: "bounded noise after a loss of excitation",
        safeguard: Safeguard::DeadZone,
        text: include_str!("../../../../../scenarios/robust-dead-zone.toml"),
    },
    RobustCase {
        id: "leakage",
        situation: "unmodelled dynamics, bounded noise",
        safeguard: Safeguard::Leakage,
        text: include_str!("../../../../../scenarios/robust-leakage.toml"),
    },
    RobustCase {
        id: "disturbance",
        situation: "persistent disturbance",
        safeguard: Safeguard::Leakage,
        text: include_str!("../../../../../scenarios/robust-disturbance.toml"),
    },
];

/// What one run of a robust scenario gives: the summary and the estimate's path.
pub struct ThetaRun {
    /// The run's summary.
    pub summary: Summary,
    /// `k` of every row.
    pub k: Vec<f64>,
    /// `theta^_1(k)` of every row.
    pub theta: Vec<f64>,
    /// `max |theta^_i(k)|` over every component, every simulated step and the final estimate.
    pub max_abs_theta: f64,
    /// Steps at which the estimate changed.
    pub updates: u64,
    /// The last `k` with `theta^(k) != theta^(k - 1)` (None if the estimate never changed).
    pub last_update: Option<u64>,
}

impl ThetaRun {
    /// The summary's fields, `max_abs_theta_hat` and `theta_updates`.
    fn json(&self) -> Value {
        let mut m = match serde_json::to_value(&self.summary) {
            Ok(Value::Object(m)) => m,
            _ => Map::new(),
        };
        m.insert("max_abs_theta_hat".into(), json!(self.max_abs_theta));
        m.insert("theta_updates".into(), json!(self.updates));
        Value::Object(m)
    }

    fn outcome(&self) -> String {
        match self.summary.diverged_at {
            None => "completed".into(),
            Some(k) => format!("diverged at k = {k}"),
        }
    }
}

/// Keeps `theta^_1` of every row, `max |theta^|` and the number of updates.
#[derive(Default)]
pub struct ThetaSink {
    k: Vec<f64>,
    theta: Vec<f64>,
    /// `max |theta^|` over every row.
    pub max_abs: f64,
    /// How many steps changed the estimate.
    pub updates: u64,
    /// The last step that changed it.
    pub last_update: Option<u64>,
    last: Vec<f64>,
}

impl ThetaSink {
    /// `th` is `theta^(k)`.
    pub fn see(&mut self, k: u64, th: &[f64]) {
        for t in th {
            // (A NaN makes max_abs NaN, which the report shows as it is.)
            if t.is_nan() || t.abs() > self.max_abs {
                self.max_abs = t.abs();
            }
        }
        if !self.last.is_empty() && self.last.as_slice() != th {
            self.updates += 1;
            self.last_update = Some(k);
        }
        self.last.clear();
        self.last.extend_from_slice(th);
    }
}

impl TraceSink for ThetaSink {
    fn record(&mut self, r: &TraceRow<'_>) {
        self.k.push(r.k as f64);
        self.theta
            .push(r.theta_hat.first().copied().unwrap_or(f64::NAN));
        self.see(r.k, r.theta_hat);
    }
}

fn run_spec(spec: &ScenarioSpec) -> Result<ThetaRun> {
    let mut spec = spec.clone();
    // Every step is needed for max |theta^| and the update count.
    spec.output = None;
    let scenario = Scenario::from_spec(&spec, &|_, _, _| {
        Err(dtfel::Error::invalid(
            "reference",
            "the embedded scenarios read no files",
        ))
    })
    .map_err(from_lib)?;
    let mut sink = ThetaSink::default();
    let r = run(&scenario, &mut sink).map_err(from_lib)?;
    // The final estimate theta^(steps) follows the last row's theta^(steps - 1).
    sink.see(r.summary.steps, &r.summary.theta_hat_final);
    Ok(ThetaRun {
        summary: r.summary,
        k: sink.k,
        theta: sink.theta,
        max_abs_theta: sink.max_abs,
        updates: sink.updates,
        last_update: sink.last_update,
    })
}

/// One robust scenario, with and without its safeguard.
pub struct RobustResult {
    /// The case.
    pub case: &'static RobustCase,
    /// The scenario's name.
    pub name: String,
    /// The safeguard's setting in the file.
    pub setting: String,
    /// The scenario's plant, disturbance and controller in a sentence, read from the file.
    pub setup: String,
    /// The plant's true coefficient of the controller's first basis function
    /// (None if the plant does not have that function, as written).
    pub theta_true: Option<f64>,
    /// As shipped.
    pub with: ThetaRun,
    /// Without the safeguard.
    pub without: ThetaRun,
}

impl RobustResult {
    /// Whether the file shows what it is shipped for: bounded with, diverged without.
    pub fn shows_effect(&self) -> bool {
        self.with.summary.outcome == Outcome::Completed
            && self.without.summary.outcome == Outcome::Diverged
    }
}

/// Runs every case twice; `progress` is told about each case.
pub fn run_all(mut progress: impl FnMut(&str)) -> Result<Vec<RobustResult>> {
    let mut out = Vec::new();
    for case in &CASES {
        let shown = format!("embedded scenario robust-{}", case.id);
        let spec =
            parse_spec(&shown, case.text).map_err(|e| anyhow!("internal: {}", one_line(&e)))?;
        let setting = case
            .safeguard
            .setting(&spec)
            .ok_or_else(|| anyhow!("internal: {shown} does not set {}", case.safeguard.key()))?;
        let with = run_spec(&spec)?;
        let without = run_spec(&case.safeguard.remove(&spec))?;
        progress(&format!(
            "robust {}: with {} {}, without {}",
            case.id,
            case.safeguard.key(),
            with.outcome(),
            without.outcome()
        ));
        out.push(RobustResult {
            case,
            name: spec.name.clone().unwrap_or_else(|| case.id.into()),
            setting,
            setup: describe(&spec),
            theta_true: theta_true(&spec),
            with,
            without,
        });
    }
    Ok(out)
}

fn theta_true(spec: &ScenarioSpec) -> Option<f64> {
    let p = &spec.plant;
    let first = spec.controller.basis.as_ref().unwrap_or(&p.basis).first()?;
    let i = p.basis.iter().position(|b| b == first)?;
    p.theta.get(i).copied()
}

fn list(v: &[String]) -> String {
    format!("[{}]", v.join(", "))
}

/// What the file sets up, read from it: law, basis (plant and controller), reference, disturbance.
fn describe(spec: &ScenarioSpec) -> String {
    let c = &spec.controller;
    let p = &spec.plant;
    let gamma = match &c.gamma {
        None => "0.1".into(),
        Some(GammaSpec::Scalar(g)) => fmt_num(*g),
        Some(_) => "a matrix".into(),
    };
    let names = |v: &[dtfel::sim::spec::BasisEntry]| -> Vec<String> {
        v.iter().map(|e| e.describe()).collect()
    };
    let basis = match &c.basis {
        Some(b) if b != &p.basis => format!(
            "controller basis {} against the plant's {} (unmodelled dynamics)",
            list(&names(b)),
            list(&names(&p.basis))
        ),
        _ => format!("basis {} as the plant's", list(&names(&p.basis))),
    };
    let reference = match &spec.reference {
        None => "x_d = 0".into(),
        Some(ReferenceSpec::Constant { value }) => format!("x_d = {}", fmt_num(*value)),
        Some(ReferenceSpec::Sine {
            amplitude, period, ..
        }) => format!(
            "x_d = {} sin(2πk/{})",
            fmt_num(*amplitude),
            fmt_num(*period)
        ),
        Some(ReferenceSpec::Step {
            amplitude,
            start,
            initial,
        }) => format!(
            "x_d = {} for k < {start}, then {}",
            fmt_num(*initial),
            fmt_num(initial + amplitude)
        ),
        Some(_) => "a reference".into(),
    };
    let w = match &spec.disturbance {
        None | Some(DisturbanceSpec::None {}) => "no disturbance".into(),
        Some(DisturbanceSpec::Constant { amplitude }) => {
            format!("a constant w = {} for the whole run", fmt_num(*amplitude))
        }
        Some(DisturbanceSpec::Noise { amplitude, seed }) => format!(
            "uniform noise w on [-{a}, {a}] (seed {seed}) in the output equation",
            a = fmt_num(*amplitude)
        ),
        Some(DisturbanceSpec::Pulse {
            amplitude,
            start,
            end,
        }) => format!("w = {} for {start} <= k < {end}", fmt_num(*amplitude)),
        Some(DisturbanceSpec::Sine { amplitude, period }) => {
            format!("w = {} sin(2πk/{})", fmt_num(*amplitude), fmt_num(*period))
        }
        Some(DisturbanceSpec::Expr { expr }) => format!("w = {expr}"),
    };
    format!(
        "law `{}`, gains {}, Γ = {gamma}; {basis}; {reference}; {w}; {} steps",
        c.law,
        list(&c.gains.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>()),
        spec.steps
    )
}

/// The `robust` entry of `summary.json`.
pub fn summary_json(results: &[RobustResult]) -> Value {
    let mut top = Map::new();
    for r in results {
        top.insert(
            r.case.id.into(),
            json!({
                "scenario": r.name,
                "situation": r.case.situation,
                "safeguard": r.case.safeguard.key(),
                "setting": r.setting,
                "with": r.with.json(),
                "without": r.without.json(),
            }),
        );
    }
    Value::Object(top)
}

/// A number in at most about 8 characters, for legends.
pub fn short(x: f64) -> String {
    if x == 0.0 || (x.abs() >= 1e-3 && x.abs() < 1e4) {
        let t = format!("{x:.3}");
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        format!("{x:.2e}")
    }
}

/// Largest `|theta^|` drawn in a panel: a diverged run's blow-up would squash
/// the bounded one to a flat line, so its curve stops at this level.
fn display_cap(r: &RobustResult) -> f64 {
    let m = if r.with.max_abs_theta.is_finite() {
        r.with.max_abs_theta
    } else {
        0.0
    };
    (3.0 * m)
        .max(1.5 * r.theta_true.unwrap_or(0.0).abs())
        .max(1.0)
}

/// `robust.svg`/`.png`: one panel per case, `theta^_1(k)` with and without the
/// safeguard, the step where the run without it diverged, the true value.
pub fn figure(results: &[RobustResult]) -> TimeSeriesFigure {
    let blue = (31, 119, 180);
    let red = (214, 39, 40);
    let grey = (90, 90, 90);
    let last = results
        .iter()
        .flat_map(|r| [r.with.k.last(), r.without.k.last()])
        .flatten()
        .fold(0.0, |a: f64, &b| a.max(b));
    let mut panels = Vec::new();
    for r in results {
        let cap = display_cap(r);
        let key = r.case.safeguard.key();
        let mut series = vec![Series {
            name: format!("with {key}: {}", r.with.outcome()),
            x: r.with.k.clone(),
            y: r.with.theta.clone(),
            style: LineStyle::Solid,
            color: Some(blue),
        }];
        let clipped: Vec<f64> = r
            .without
            .theta
            .iter()
            .map(|&t| if t.abs() <= cap { t } else { f64::NAN })
            .collect();
        series.push(Series {
            name: format!(
                "without: max |theta^| {}{}",
                short(r.without.max_abs_theta),
                if r.without.max_abs_theta > cap {
                    format!(" (cut at {})", short(cap))
                } else {
                    String::new()
                }
            ),
            x: r.without.k.clone(),
            y: clipped.clone(),
            style: LineStyle::Solid,
            color: Some(red),
        });
        if let Some(t) = r.theta_true {
            series.push(Series {
                name: format!("theta_1 = {} (true)", short(t)),
                x: vec![0.0, last],
                y: vec![t, t],
                style: LineStyle::Dashed,
                color: Some(grey),
            });
        }
        if let Some(k) = r.without.summary.diverged_at {
            // A vertical line over the range of what is drawn.
            let (lo, hi) = r
                .with
                .theta
                .iter()
                .chain(&clipped)
                .chain(r.theta_true.iter())
                .filter(|t| t.is_finite())
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &t| {
                    (a.min(t), b.max(t))
                });
            let (lo, hi) = if lo < hi { (lo, hi) } else { (-cap, cap) };
            series.push(Series {
                name: format!("without: diverged at k = {k}"),
                x: vec![k as f64, k as f64],
                y: vec![lo, hi],
                style: LineStyle::Dashed,
                color: Some(red),
            });
        }
        panels.push(Panel {
            y_label: format!("theta^_1, {}", r.case.id),
            series,
            y_scale: YScale::Linear,
        });
    }
    TimeSeriesFigure {
        title: "Robust adaptation: theta^(k) with and without each safeguard".into(),
        panels,
        width: 1200,
        height: 250 * results.len().max(1) as u32 + 100,
        ..TimeSeriesFigure::default()
    }
}

/// Table rows: scenario, situation, safeguard, run, outcome, final theta^, max |theta^|, updates.
fn rows(results: &[RobustResult]) -> Vec<[String; 8]> {
    let mut out = Vec::new();
    for r in results {
        for (run, t) in [("with", &r.with), ("without", &r.without)] {
            out.push([
                r.name.clone(),
                r.case.situation.into(),
                format!("{} = {}", r.case.safeguard.key(), r.setting),
                run.into(),
                t.outcome(),
                t.summary
                    .theta_hat_final
                    .iter()
                    .map(|x| fmt_num(*x))
                    .collect::<Vec<_>>()
                    .join(", "),
                fmt_num(t.max_abs_theta),
                format!("{} of {}", t.updates, t.summary.steps),
            ]);
        }
    }
    out
}

const HEAD: [&str; 8] = [
    "scenario",
    "situation",
    "safeguard",
    "run",
    "outcome",
    "final θ^",
    "max |θ^|",
    "steps with an update",
];

const INTRO: &str = "The shipped scenario files `scenarios/robust-*.toml` (embedded in the binary), each run as shipped and once more with its safeguard removed, everything else equal. \
In the figure a diverged run's curve stops where |θ^| leaves the drawn range; the dashed vertical line marks the step it diverged.";

/// Sentences computed from the runs (e.g. when a dead zone let the estimate move).
fn notes(results: &[RobustResult]) -> Vec<String> {
    let mut out = Vec::new();
    for r in results {
        let key = r.case.safeguard.key();
        if !r.shows_effect() {
            out.push(format!(
                "{}: NOT shown: with {key} the run {}, without it {}.",
                r.name,
                r.with.outcome(),
                r.without.outcome()
            ));
        }
        if r.with.updates == 0 {
            out.push(format!(
                "{}: with {key} = {} the estimate never moved from θ^(0): every error stayed inside the safeguard's threshold, \
                 so here it bounds the estimate by switching adaptation off.",
                r.name, r.setting
            ));
        }
        if let (Safeguard::DeadZone, Some(last)) = (r.case.safeguard, r.with.last_update) {
            let steps = r.with.summary.steps;
            let from = r.with.theta.first().copied().unwrap_or(f64::NAN);
            let to = r
                .with
                .summary
                .theta_hat_final
                .first()
                .copied()
                .unwrap_or(f64::NAN);
            out.push(format!(
                "{}: with {key} = {} the estimate changed at {} of {steps} steps, the last time at k = {last} \
                 (none in the last {} steps); θ^_1 went from {} to {}{}.",
                r.name,
                r.setting,
                r.with.updates,
                steps.saturating_sub(last),
                fmt_num(from),
                fmt_num(to),
                r.theta_true
                    .map(|t| format!(" (true value {})", fmt_num(t)))
                    .unwrap_or_default()
            ));
        }
    }
    let shown = results.iter().filter(|r| r.shows_effect()).count();
    out.push(format!(
        "{shown} of {} scenarios: bounded (completed) with the safeguard, diverged without it.",
        results.len()
    ));
    out
}

/// The report's markdown section.
pub fn report_md(results: &[RobustResult]) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "## Robust adaptation: each safeguard on and off\n");
    let _ = writeln!(s, "{INTRO}\n");
    let head: Vec<String> = HEAD.iter().map(|c| c.replace('|', "\\|")).collect();
    let _ = writeln!(s, "| {} |", head.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(HEAD.len()));
    for row in rows(results) {
        let cells: Vec<String> = row.iter().map(|c| c.replace('|', "\\|")).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    let _ = writeln!(s);
    for r in results {
        let _ = writeln!(s, "- {}: {}.", r.name, r.setup);
    }
    for n in notes(results) {
        let _ = writeln!(s, "- {n}");
    }
    let _ = writeln!(s, "\n![robust](robust.svg)\n");
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The report's HTML section; `svg` is the figure's inline SVG.
pub fn report_html(results: &[RobustResult], svg: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<h2>Robust adaptation: each safeguard on and off</h2><p>{}</p><table><tr>",
        esc(INTRO).replace('`', "")
    );
    for h in HEAD {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    let _ = writeln!(s, "</tr>");
    for row in rows(results) {
        let _ = writeln!(
            s,
            "<tr>{}</tr>",
            row.iter()
                .map(|c| format!("<td>{}</td>", esc(c)))
                .collect::<String>()
        );
    }
    let _ = writeln!(s, "</table><ul>");
    for r in results {
        let _ = writeln!(
            s,
            "<li>{}: {}.</li>",
            esc(&r.name),
            esc(&r.setup).replace('`', "")
        );
    }
    for n in notes(results) {
        let _ = writeln!(s, "<li>{}</li>", esc(&n));
    }
    let _ = writeln!(s, "</ul><figure>{svg}</figure>");
    s
}

/// Lines for the terminal.
pub fn print_table(results: &[RobustResult]) {
    for r in results {
        println!(
            "robust {:<12} {:<11} with: {:<20} without: {:<22} max |theta^| {} vs {}",
            r.case.id,
            r.case.safeguard.key(),
            r.with.outcome(),
            r.without.outcome(),
            fmt_num(r.with.max_abs_theta),
            fmt_num(r.without.max_abs_theta)
        );
    }
}
