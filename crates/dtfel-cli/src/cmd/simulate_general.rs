//! `dtfel simulate` for scenarios with channels: `discrete` and `continuous`
//! plants, and normal-form plants with `order` a list. `trace.csv` with the
//! columns the scenario names, `summary.json`, and the plot.

use super::fmt_num;
use crate::exit::from_lib;
use crate::figures::{self, LineStyle, Panel, Series, TimeSeriesFigure, YScale};
use crate::output;
use anyhow::Result;
use dtfel::sim::general::ChannelValues;
use dtfel::sim::{
    ChannelScenario, GeneralRow, GeneralScenario, GeneralSink, GeneralSummary, run_channels,
    run_general,
};
use std::io::Write;
use std::path::Path;

/// A scenario whose trace has channels.
#[derive(Clone, Copy)]
pub enum Channels<'a> {
    /// A `discrete` or `continuous` plant.
    General(&'a GeneralScenario),
    /// A normal-form plant with `p` channels.
    NormalForm(&'a ChannelScenario),
}

impl<'a> From<&'a GeneralScenario> for Channels<'a> {
    fn from(s: &'a GeneralScenario) -> Self {
        Channels::General(s)
    }
}

impl<'a> From<&'a ChannelScenario> for Channels<'a> {
    fn from(s: &'a ChannelScenario) -> Self {
        Channels::NormalForm(s)
    }
}

impl Channels<'_> {
    fn name(&self) -> &str {
        match self {
            Channels::General(s) => &s.name,
            Channels::NormalForm(s) => &s.name,
        }
    }
    fn columns(&self) -> Vec<String> {
        match self {
            Channels::General(s) => s.columns(),
            Channels::NormalForm(s) => s.columns(),
        }
    }
    fn channels(&self) -> usize {
        match self {
            Channels::General(s) => s.channels(),
            Channels::NormalForm(s) => s.channels(),
        }
    }
    fn basis_len(&self) -> usize {
        match self {
            Channels::General(s) => s.controller.basis_len(),
            Channels::NormalForm(s) => s.controller.basis_len(),
        }
    }
    fn law(&self) -> &'static str {
        match self {
            Channels::General(s) => s.controller.law.name(),
            Channels::NormalForm(s) => s.controller.law.name(),
        }
    }
    fn kind(&self) -> &'static str {
        match self {
            Channels::General(s) => match s.plant.kind() {
                dtfel::plant::GeneralKind::Discrete { .. } => "discrete",
                dtfel::plant::GeneralKind::Continuous { .. } => "continuous",
            },
            Channels::NormalForm(_) => "normal-form",
        }
    }
    /// Sample time of the plot's axis (1: the axis is `k`).
    fn dt(&self) -> f64 {
        self.sample_time().unwrap_or(1.0)
    }
    /// The plant's `dt`, when it has one (then the plot's axis is time).
    fn sample_time(&self) -> Option<f64> {
        match self {
            Channels::General(s) => s.dt,
            Channels::NormalForm(_) => None,
        }
    }
    fn disturbance_windows(&self) -> &[(u64, u64)] {
        match self {
            Channels::General(s) => &s.disturbance_windows,
            Channels::NormalForm(s) => &s.disturbance_windows,
        }
    }
    fn run(&self, sink: &mut dyn GeneralSink) -> dtfel::Result<GeneralSummary> {
        match self {
            Channels::General(s) => run_general(s, sink).map(|r| r.summary),
            Channels::NormalForm(s) => run_channels(s, sink).map(|r| r.summary),
        }
    }
}

/// Runs the command's half for scenarios with channels.
/// Everything is written into the output transaction `tx` and appears
/// only when it commits (all or nothing).
pub fn run_cmd(s: Channels<'_>, tx: output::OutputDir, json: bool) -> Result<()> {
    let (summary, plot) = simulate_to(s, tx.dir())?;
    output::write_json(&tx.dir().join("summary.json"), &summary)?;
    figures::time_series_figure(&tx.dir().join("plot"), &plot.figure(s, &summary))?;
    let dir = tx.commit()?;
    if json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_summary(s, &summary, &dir);
    }
    Ok(())
}

/// Runs a scenario with channels, streaming `trace.csv` into `dir`.
pub fn simulate_to(s: Channels<'_>, dir: &Path) -> Result<(GeneralSummary, GeneralPlot)> {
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
        result = Some(s.run(&mut sink).map_err(from_lib)?);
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

fn print_summary(s: Channels<'_>, sm: &GeneralSummary, dir: &Path) {
    let list = |v: &[f64]| v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ");
    println!(
        "{}: {} plant, {} channel(s), {} law",
        s.name(),
        s.kind(),
        s.channels(),
        s.law()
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
    println!("behaviour   {}", sm.behaviour);
    let stat = |v: &Option<dtfel::sim::general::PerChannel>| match v {
        Some(v) => format!("[{}]", list(&v.to_vec())),
        None => "none (no step before the divergence)".to_string(),
    };
    println!("rms error   {}", stat(&sm.rms_error));
    println!("max |e|     {}", stat(&sm.max_abs_error));
    if !sm.theta_hat_final.is_empty() {
        println!("theta^      [{}]", list(&sm.theta_hat_final));
    }
    if let Some(n) = sm.lyapunov_increases {
        println!("V increased {n} times");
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
    fn new(s: Channels<'_>) -> Self {
        Self {
            stride: 1,
            seen: 0,
            x: Vec::new(),
            channels: vec![Vec::new(); s.channels()],
            theta: vec![Vec::new(); s.basis_len()],
            dt: s.dt(),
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
    pub fn figure(&self, s: Channels<'_>, summary: &GeneralSummary) -> TimeSeriesFigure {
        // One colour per channel, in every panel: r_i (dashed) and y_i alike.
        let ser = |name: String, y: Vec<f64>, style: LineStyle, i: usize| Series {
            name,
            x: self.x.clone(),
            y,
            style,
            color: Some(crate::figures::palette(i)),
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
                i,
            ));
            out.push(ser(
                format!("y{}", suffix(i)),
                pick(i, |c| c.y),
                LineStyle::Solid,
                i,
            ));
            err.push(ser(
                format!("e{}", suffix(i)),
                pick(i, |c| c.e),
                LineStyle::Solid,
                i,
            ));
            inp.push(ser(
                format!("u{}", suffix(i)),
                pick(i, |c| c.u),
                LineStyle::Solid,
                i,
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
                    .map(|(i, t)| ser(format!("theta^_{}", i + 1), t.clone(), LineStyle::Solid, i))
                    .collect(),
                y_scale: YScale::Linear,
            });
        }
        let outcome = match summary.diverged_at {
            None => "completed".to_string(),
            Some(k) => format!("diverged at k = {k}"),
        };
        TimeSeriesFigure {
            title: format!("{}: {} law, {}", s.name(), s.law(), outcome),
            panels,
            shaded: s
                .disturbance_windows()
                .iter()
                .map(|&(a, b)| (a as f64 * self.dt, b as f64 * self.dt))
                .collect(),
            shaded_label: "disturbance on".into(),
            x_label: if s.sample_time().is_some() {
                "t (s)".into()
            } else {
                String::new()
            },
            ..TimeSeriesFigure::default()
        }
    }
}
