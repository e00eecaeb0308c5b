//! `dtfel simulate` for `discrete` and `continuous` plants: `trace.csv` with
//! the columns the scenario names, `summary.json`, and the plot.

use super::fmt_num;
use crate::exit::from_lib;
use crate::figures::{self, LineStyle, Panel, Series, TimeSeriesFigure, YScale};
use crate::output;
use anyhow::Result;
use dtfel::sim::general::ChannelValues;
use dtfel::sim::{GeneralRow, GeneralRun, GeneralScenario, GeneralSink, run_general};
use std::io::Write;
use std::path::Path;

/// Runs the command's general-plant half.
/// Everything is written into the output transaction `tx` and appears
/// only when it commits (all or nothing).
pub fn run_cmd(s: &GeneralScenario, tx: output::OutputDir, json: bool) -> Result<()> {
    let (result, plot) = simulate_to(s, tx.dir())?;
    output::write_json(&tx.dir().join("summary.json"), &result.summary)?;
    figures::time_series_figure(&tx.dir().join("plot"), &plot.figure(s, &result))?;
    let dir = tx.commit()?;
    if json {
        println!("{}", serde_json::to_string_pretty(&result.summary)?);
    } else {
        print_summary(s, &result, &dir);
    }
    Ok(())
}

/// Runs a general scenario, streaming `trace.csv` into `dir`.
pub fn simulate_to(s: &GeneralScenario, dir: &Path) -> Result<(GeneralRun, GeneralPlot)> {
    let mut plot = GeneralPlot::new(s);
    let mut result = None;
    output::write_atomic_with(&dir.join("trace.csv"), |w| {
        let mut header = s.columns().join(",");
        header.push('\n');
        w.write_all(header.as_bytes())?;
        let mut sink = Csv {
            w,
            error: None,
            line: String::with_capacity(512),
            plot: &mut plot,
        };
        result = Some(run_general(s, &mut sink).map_err(from_lib)?);
        if let Some(e) = sink.error.take() {
            return Err(e.into());
        }
        Ok(())
    })?;
    Ok((result.expect("run finished"), plot))
}

struct Csv<'w, 'p> {
    w: &'w mut dyn Write,
    error: Option<std::io::Error>,
    line: String,
    plot: &'p mut GeneralPlot,
}

impl GeneralSink for Csv<'_, '_> {
    fn record(&mut self, r: &GeneralRow<'_>) {
        self.plot.record(r);
        if self.error.is_some() {
            return;
        }
        use std::fmt::Write as _;
        let s = &mut self.line;
        s.clear();
        let _ = write!(s, "{}", r.k);
        r.for_each_value(|v| {
            s.push(',');
            if let Some(x) = v.filter(|x| x.is_finite()) {
                let _ = write!(s, "{x:?}");
            }
        });
        s.push('\n');
        if let Err(e) = self.w.write_all(s.as_bytes()) {
            self.error = Some(e);
        }
    }
}

fn print_summary(s: &GeneralScenario, r: &GeneralRun, dir: &Path) {
    let sm = &r.summary;
    let list = |v: &[f64]| v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ");
    println!(
        "{}: {} plant, {} channel(s), {} law",
        s.name,
        match s.plant.kind() {
            dtfel::plant::GeneralKind::Discrete { .. } => "discrete",
            dtfel::plant::GeneralKind::Continuous { .. } => "continuous",
        },
        s.channels(),
        s.controller.law.name()
    );
    match (sm.diverged_at, &sm.reason) {
        (None, _) => println!("outcome     completed {} steps", sm.steps),
        (Some(k), reason) => println!(
            "outcome     diverged at k = {k} (after {} steps){}",
            sm.steps,
            reason
                .as_ref()
                .map(|r| format!(": {r}"))
                .unwrap_or_default()
        ),
    }
    println!("rms error   [{}]", list(&sm.rms_error.to_vec()));
    println!("max |e|     [{}]", list(&sm.max_abs_error.to_vec()));
    if !sm.theta_hat_final.is_empty() {
        println!("theta^      [{}]", list(&sm.theta_hat_final));
    }
    println!(
        "wrote       {}/{{trace.csv, summary.json, plot.svg, plot.png}}",
        dir.display()
    );
}

const MAX_POINTS: usize = 20_000;

/// Rows kept for the plot (thinned by doubling the stride).
pub struct GeneralPlot {
    stride: u64,
    seen: u64,
    /// Time (`t` if the plant has `dt`, else `k`).
    pub x: Vec<f64>,
    /// Per channel, per row.
    pub channels: Vec<Vec<ChannelValues>>,
    /// Per estimate, per row.
    pub theta: Vec<Vec<f64>>,
    dt: f64,
}

impl GeneralPlot {
    fn new(s: &GeneralScenario) -> Self {
        Self {
            stride: 1,
            seen: 0,
            x: Vec::new(),
            channels: vec![Vec::new(); s.channels()],
            theta: vec![Vec::new(); s.controller.basis_len()],
            dt: s.dt.unwrap_or(1.0),
        }
    }

    fn record(&mut self, r: &GeneralRow<'_>) {
        self.seen += 1;
        if (self.seen - 1) % self.stride != 0 {
            return;
        }
        self.x.push(r.k as f64 * self.dt);
        for (c, v) in self.channels.iter_mut().zip(r.channels) {
            c.push(*v);
        }
        for (t, v) in self.theta.iter_mut().zip(r.theta_hat) {
            t.push(*v);
        }
        if self.x.len() > MAX_POINTS {
            fn half<T: Copy>(v: &mut Vec<T>) {
                *v = v.iter().step_by(2).copied().collect();
            }
            half(&mut self.x);
            self.channels.iter_mut().for_each(half);
            self.theta.iter_mut().for_each(half);
            self.stride *= 2;
        }
    }

    /// Outputs and references, errors, inputs, estimates.
    pub fn figure(&self, s: &GeneralScenario, r: &GeneralRun) -> TimeSeriesFigure {
        let ser = |name: String, y: Vec<f64>, style: LineStyle| Series {
            name,
            x: self.x.clone(),
            y,
            style,
            color: None,
        };
        let p = self.channels.len();
        let suffix = |i: usize| {
            if p == 1 {
                String::new()
            } else {
                format!("_{}", i + 1)
            }
        };
        let pick =
            |i: usize, f: fn(&ChannelValues) -> f64| self.channels[i].iter().map(f).collect();
        let mut out = Vec::new();
        let mut err = Vec::new();
        let mut inp = Vec::new();
        for i in 0..p {
            out.push(ser(
                format!("r{}", suffix(i)),
                pick(i, |c| c.xd),
                LineStyle::Dashed,
            ));
            out.push(ser(
                format!("y{}", suffix(i)),
                pick(i, |c| c.y),
                LineStyle::Solid,
            ));
            err.push(ser(
                format!("e{}", suffix(i)),
                pick(i, |c| c.e),
                LineStyle::Solid,
            ));
            inp.push(ser(
                format!("u{}", suffix(i)),
                pick(i, |c| c.u),
                LineStyle::Solid,
            ));
        }
        let mut panels = vec![
            Panel {
                y_label: "output".into(),
                series: out,
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "error e".into(),
                series: err,
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "input u".into(),
                series: inp,
                y_scale: YScale::Linear,
            },
        ];
        if !self.theta.is_empty() {
            panels.push(Panel {
                y_label: "estimates".into(),
                series: self
                    .theta
                    .iter()
                    .enumerate()
                    .map(|(i, t)| ser(format!("theta^_{}", i + 1), t.clone(), LineStyle::Solid))
                    .collect(),
                y_scale: YScale::Linear,
            });
        }
        let outcome = match r.summary.diverged_at {
            None => "completed".to_string(),
            Some(k) => format!("diverged at k = {k}"),
        };
        TimeSeriesFigure {
            title: format!("{}: {} law, {}", s.name, s.controller.law.name(), outcome),
            panels,
            shaded: s
                .disturbance_windows
                .iter()
                .map(|&(a, b)| (a as f64 * self.dt, b as f64 * self.dt))
                .collect(),
            ..TimeSeriesFigure::default()
        }
    }
}
