//! `dtfel reproduce`'s arm section: the two-link arm of
//! `scenarios/two-link-arm.toml` under inverse-model FEL against the same PD
//! with the model never learnt (`two-link-arm-fixed.toml`), and the richer
//! reference of `two-link-arm-rich.toml` (docs/plants.md).

use crate::figures::{LineStyle, Panel, Series, TimeSeriesFigure, YScale};
use anyhow::{Result, anyhow};
use dtfel::sim::spec::GeneralScenarioSpec;
use dtfel::sim::{GeneralScenario, GeneralSummary, GeneralVecTrace, run_general};
use serde_json::{Value, json};
use std::fmt::Write as _;

const LEARN: &str = include_str!("../../../../../scenarios/two-link-arm.toml");
const FIXED: &str = include_str!("../../../../../scenarios/two-link-arm-fixed.toml");
const RICH: &str = include_str!("../../../../../scenarios/two-link-arm-rich.toml");

/// The true parameters `a` (Slotine & Li), the order of the regressor's columns.
const A_NAMES: [&str; 4] = ["a1", "a2", "a3", "a4"];

/// One arm run.
pub struct ArmRun {
    /// Scenario name.
    pub name: String,
    /// Summary.
    pub summary: GeneralSummary,
    /// Rows.
    pub trace: GeneralVecTrace,
    /// Sample time.
    pub dt: f64,
    /// RMS of `|e|` over the last 2 s.
    pub tail_rms: f64,
}

/// The arm section's runs and the true parameters.
pub struct ArmResult {
    /// Learning (inverse-model).
    pub learn: ArmRun,
    /// The same PD, fixed model.
    pub fixed: ArmRun,
    /// Learning on the richer reference.
    pub rich: ArmRun,
    /// `a`, from the plant's params.
    pub truth: Vec<f64>,
}

impl ArmResult {
    /// Tracking error ratio fixed / learning over the last 2 s.
    pub fn ratio(&self) -> f64 {
        self.fixed.tail_rms / self.learn.tail_rms
    }
}

fn run_one(text: &str, what: &str) -> Result<(ArmRun, GeneralScenario)> {
    let spec = GeneralScenarioSpec::from_toml_str(text)
        .map_err(|e| anyhow!("internal: embedded {what}: {e}"))?;
    let s = GeneralScenario::from_spec(&spec, &|_, _, _| {
        Err(dtfel::Error::invalid("reference", "the arm reads no files"))
    })
    .map_err(|e| anyhow!("internal: embedded {what}: {e}"))?;
    let mut trace = GeneralVecTrace::default();
    let r = run_general(&s, &mut trace).map_err(|e| anyhow!("internal: {what}: {e}"))?;
    let dt = s.dt.unwrap_or(1.0);
    let from = s.steps.saturating_sub((2.0 / dt).round() as u64);
    let tail: Vec<f64> = trace
        .0
        .iter()
        .filter(|r| r.0 >= from)
        .map(|r| r.1.iter().map(|c| c.e * c.e).sum::<f64>())
        .collect();
    let tail_rms = (tail.iter().sum::<f64>() / tail.len().max(1) as f64).sqrt();
    Ok((
        ArmRun {
            name: s.name.clone(),
            summary: r.summary,
            trace,
            dt,
            tail_rms,
        },
        s,
    ))
}

/// Runs the three arm scenarios.
pub fn run_all(mut progress: impl FnMut(&str)) -> Result<ArmResult> {
    let (learn, s) = run_one(LEARN, "two-link-arm")?;
    progress("arm: inverse-model");
    let (fixed, _) = run_one(FIXED, "two-link-arm-fixed")?;
    progress("arm: fixed");
    let (rich, _) = run_one(RICH, "two-link-arm-rich")?;
    progress("arm: richer reference");
    let truth = A_NAMES
        .iter()
        .map(|n| {
            s.plant
                .params()
                .iter()
                .find(|(p, _)| p == n)
                .map(|(_, v)| *v)
                .ok_or_else(|| anyhow!("internal: the arm has no parameter {n}"))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(ArmResult {
        learn,
        fixed,
        rich,
        truth,
    })
}

/// Joint angles against the reference, torques, estimates against `a`,
/// and `|e|` with learning against fixed.
pub fn figure(r: &ArmResult) -> TimeSeriesFigure {
    let t = |run: &ArmRun| -> Vec<f64> {
        run.trace
            .0
            .iter()
            .map(|row| row.0 as f64 * run.dt)
            .collect()
    };
    let col = |run: &ArmRun,
               f: &dyn Fn(&dtfel::sim::general::OwnedGeneralRow) -> f64|
     -> Vec<f64> { run.trace.0.iter().map(f).collect() };
    let ser = |name: &str, x: Vec<f64>, y: Vec<f64>, style: LineStyle, color| Series {
        name: name.into(),
        x,
        y,
        style,
        color: Some(color),
    };
    let grey = (90, 90, 90);
    let blue = (31, 119, 180);
    let red = (214, 39, 40);
    let green = (44, 160, 44);
    let purple = (148, 103, 189);
    let l = &r.learn;
    let tl = t(l);
    let mut angles = Vec::new();
    for (i, c) in [blue, green].into_iter().enumerate() {
        angles.push(ser(
            &format!("q_d{}", i + 1),
            tl.clone(),
            col(l, &|row| row.1[i].xd),
            LineStyle::Dashed,
            grey,
        ));
        angles.push(ser(
            &format!("q{} (learning)", i + 1),
            tl.clone(),
            col(l, &|row| row.1[i].y),
            LineStyle::Solid,
            c,
        ));
    }
    let torques = (0..2)
        .map(|i| {
            ser(
                &format!("tau{}", i + 1),
                tl.clone(),
                col(l, &|row| row.1[i].u),
                LineStyle::Solid,
                [blue, green][i],
            )
        })
        .collect();
    let mut est = Vec::new();
    let colors = [blue, green, red, purple];
    for (j, &a) in r.truth.iter().enumerate() {
        est.push(ser(
            &format!("a^{} (learning)", j + 1),
            tl.clone(),
            col(l, &|row| row.2[j]),
            LineStyle::Solid,
            colors[j],
        ));
        est.push(ser(
            &format!("a{} = {a}", j + 1),
            vec![0.0, *tl.last().unwrap_or(&0.0)],
            vec![a, a],
            LineStyle::Dashed,
            colors[j],
        ));
    }
    let norm = |run: &ArmRun| {
        col(run, &|row| {
            row.1.iter().map(|c| c.e * c.e).sum::<f64>().sqrt()
        })
    };
    let errors = vec![
        ser(
            "|e| fixed",
            t(&r.fixed),
            norm(&r.fixed),
            LineStyle::Solid,
            red,
        ),
        ser("|e| learning", tl.clone(), norm(l), LineStyle::Solid, blue),
    ];
    TimeSeriesFigure {
        title: format!(
            "Two-link arm, 200 Hz: FEL + PD against the PD with a fixed model (RMS |e| over the last 2 s: {:.3} vs {:.3} rad, {:.1}x)",
            l.tail_rms,
            r.fixed.tail_rms,
            r.ratio()
        ),
        panels: vec![
            Panel {
                y_label: "joint angles (rad)".into(),
                series: angles,
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "torques".into(),
                series: torques,
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "estimates".into(),
                series: est,
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "|e| (rad)".into(),
                series: errors,
                y_scale: YScale::Log,
            },
        ],
        x_label: "t (s)".into(),
        // Taller than the default: the estimates' legend has eight entries.
        height: 1000,
        ..TimeSeriesFigure::default()
    }
}

fn list(v: &[f64]) -> String {
    v.iter()
        .map(|x| format!("{x:.3}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The `arm` entry of `summary.json`.
pub fn summary_json(r: &ArmResult) -> Value {
    json!({
        "learning": r.learn.summary,
        "fixed": r.fixed.summary,
        "rich": r.rich.summary,
        "tail_rms_learning": r.learn.tail_rms,
        "tail_rms_fixed": r.fixed.tail_rms,
        "ratio": r.ratio(),
        "true_parameters": r.truth,
    })
}

fn rows(r: &ArmResult) -> Vec<[String; 4]> {
    [&r.fixed, &r.learn, &r.rich]
        .iter()
        .map(|run| {
            [
                run.name.clone(),
                format!("{:.1} s", run.trace.0.len() as f64 * run.dt),
                format!("{:.4}", run.tail_rms),
                format!("[{}]", list(&run.summary.theta_hat_final)),
            ]
        })
        .collect()
}

const HEAD: [&str; 4] = [
    "scenario",
    "length",
    "RMS |e| last 2 s (rad)",
    "theta^ final",
];

fn intro(r: &ArmResult) -> String {
    format!(
        "Slotine & Li's two-link arm (a continuous plant with a mass matrix, RK4 with 10 substeps, zero-order hold at 200 Hz) under a discrete PD (Kp = 400, Kd = 40) with an inverse-dynamics model learnt by inverse-model FEL (Gamma = 3e-6, theta0 = 0). Learning makes the RMS tracking error over the last 2 s {:.1} times smaller than the same PD with the model fixed at 0. The estimates do not converge to a = [{}] on this one-frequency trajectory (one direction is barely excited); the richer reference gets them to [{}] in 60 s. docs/plants.md derives the model and explains both.",
        r.ratio(),
        list(&r.truth),
        list(&r.rich.summary.theta_hat_final)
    )
}

/// The report's arm section (Markdown).
pub fn report_md(r: &ArmResult) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "## The two-link arm (a physical plant under a computer)\n"
    );
    let _ = writeln!(s, "{}\n", intro(r));
    let _ = writeln!(s, "| {} |", HEAD.join(" | "));
    let _ = writeln!(s, "|{}", "---|".repeat(HEAD.len()));
    for row in rows(r) {
        let _ = writeln!(s, "| {} |", row.join(" | "));
    }
    let _ = writeln!(s, "\n![arm](arm.svg)\n");
    s
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The report's arm section (HTML), with the figure inlined.
pub fn report_html(r: &ArmResult, svg: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<h2>The two-link arm (a physical plant under a computer)</h2><p>{}</p><table><tr>",
        esc(&intro(r))
    );
    for h in HEAD {
        let _ = write!(s, "<th>{}</th>", esc(h));
    }
    let _ = writeln!(s, "</tr>");
    for row in rows(r) {
        let _ = write!(s, "<tr>");
        for c in row {
            let _ = write!(s, "<td>{}</td>", esc(&c));
        }
        let _ = writeln!(s, "</tr>");
    }
    let _ = writeln!(s, "</table>{svg}");
    s
}
