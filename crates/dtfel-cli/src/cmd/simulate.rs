//! `dtfel simulate SCENARIO.toml [--out DIR] [--json]`.

use super::fmt_num;
use crate::cli::SimulateArgs;
use crate::exit::from_lib;
use crate::figures::{self, LineStyle, Panel, Series, TimeSeriesFigure, YScale};
use crate::output;
use crate::scenario_file;
use anyhow::Result;
use dtfel::sim::{Run, Scenario, TraceRow, TraceSink, run};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Runs the command.
pub fn run_cmd(args: &SimulateArgs) -> Result<()> {
    let scenario = scenario_file::load(&args.scenario)?;
    let dir: PathBuf = match &args.out {
        Some(d) => d.clone(),
        None => output::fresh_out_dir(&scenario.name),
    };
    output::prepare_out_dir(&dir)?;
    let (result, plot) = simulate_to(&scenario, &dir)?;
    let summary = &result.summary;
    output::write_json(&dir.join("summary.json"), summary)?;
    figures::time_series_figure(&dir.join("plot"), &plot.figure(&scenario, &result))?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(summary)?);
    } else {
        print_summary(&scenario, &result, &dir);
    }
    Ok(())
}

/// Runs a scenario, streaming `trace.csv` into `dir`; returns the run and the plot data.
pub fn simulate_to(scenario: &Scenario, dir: &Path) -> Result<(Run, PlotData)> {
    let nb = scenario.controller.basis.len();
    let mut plot = PlotData::new(nb);
    let mut result = None;
    output::write_atomic_with(&dir.join("trace.csv"), |w| {
        let mut sink = CsvSink::new(w, nb)?;
        let mut both = Both {
            a: &mut sink,
            b: &mut plot,
        };
        result = Some(run(scenario, &mut both).map_err(from_lib)?);
        if let Some(e) = sink.error.take() {
            return Err(e.into());
        }
        Ok(())
    })?;
    Ok((result.expect("run finished"), plot))
}

fn print_summary(s: &Scenario, r: &Run, dir: &Path) {
    let sm = &r.summary;
    let c = &s.controller;
    let list = |v: &[f64]| v.iter().map(|x| fmt_num(*x)).collect::<Vec<_>>().join(", ");
    println!(
        "{}: {} law, gains [{}], d = {}",
        s.name,
        c.law.name(),
        list(&c.gains),
        r.info.d.map(fmt_num).unwrap_or_else(|| "undefined".into())
    );
    match sm.diverged_at {
        None => println!("outcome     completed {} steps", sm.steps),
        Some(k) => println!("outcome     diverged at k = {k} (after {} steps)", sm.steps),
    }
    let tail = sm.tail_rms_error.map(fmt_num).unwrap_or_else(|| "-".into());
    let rate = sm
        .growth_rate
        .map(|g| format!(", growth rate {} per step", fmt_num(g)))
        .unwrap_or_default();
    println!(
        "behaviour   {} (RMS e over the last quarter {tail}{rate}; rules: dtfel simulate --help)",
        sm.behaviour
    );
    println!("rms error   {}", fmt_num(sm.rms_error));
    println!("max |e|     {}", fmt_num(sm.max_abs_error));
    if s.matched() {
        println!(
            "theta^      [{}] (true [{}])",
            list(&sm.theta_hat_final),
            list(s.plant.theta())
        );
    } else {
        println!("theta^      [{}]", list(&sm.theta_hat_final));
    }
    match (sm.lyapunov_increases, &r.info.monitor_note) {
        (Some(n), _) => println!(
            "Lyapunov    V = E'PE + theta~'Gamma^-1 theta~ increased at {n} of {} steps",
            sm.steps
        ),
        (None, Some(note)) => println!("Lyapunov    monitor off: {note}"),
        (None, None) => println!("Lyapunov    monitor off"),
    }
    println!(
        "wrote       {}/{{trace.csv, summary.json, plot.svg, plot.png}}",
        dir.display()
    );
}

struct Both<'a> {
    a: &'a mut dyn TraceSink,
    b: &'a mut dyn TraceSink,
}

impl TraceSink for Both<'_> {
    fn record(&mut self, row: &TraceRow<'_>) {
        self.a.record(row);
        self.b.record(row);
    }
}

/// Streams rows as CSV; keeps the first I/O error.
struct CsvSink<'w> {
    w: &'w mut dyn Write,
    error: Option<std::io::Error>,
    line: String,
}

impl<'w> CsvSink<'w> {
    fn new(w: &'w mut dyn Write, nb: usize) -> Result<Self> {
        let mut header = String::from("k,xd,y,e,u,u_ff,u_fb,u_ad,e1,v");
        for i in 1..=nb {
            header.push_str(&format!(",theta_hat_{i}"));
        }
        header.push_str(",V,dV\n");
        w.write_all(header.as_bytes())?;
        Ok(Self {
            w,
            error: None,
            line: String::with_capacity(256),
        })
    }
}

fn push_num(s: &mut String, x: f64) {
    use std::fmt::Write as _;
    if x.is_finite() {
        let _ = write!(s, "{x:?}");
    }
}

fn push_opt(s: &mut String, x: Option<f64>) {
    if let Some(v) = x {
        push_num(s, v);
    }
}

impl TraceSink for CsvSink<'_> {
    fn record(&mut self, r: &TraceRow<'_>) {
        if self.error.is_some() {
            return;
        }
        use std::fmt::Write as _;
        let s = &mut self.line;
        s.clear();
        let _ = write!(s, "{}", r.k);
        for x in [r.xd, r.y, r.e, r.u, r.u_ff, r.u_fb, r.u_ad] {
            s.push(',');
            push_num(s, x);
        }
        s.push(',');
        push_opt(s, r.e1);
        s.push(',');
        push_opt(s, r.v);
        for &t in r.theta_hat {
            s.push(',');
            push_num(s, t);
        }
        s.push(',');
        push_opt(s, r.lyapunov);
        s.push(',');
        push_opt(s, r.lyapunov_change);
        s.push('\n');
        if let Err(e) = self.w.write_all(s.as_bytes()) {
            self.error = Some(e);
        }
    }
}

/// The rows kept for the plot: every row, thinned by doubling the stride
/// whenever more than `MAX_POINTS` are held (memory stays bounded).
pub struct PlotData {
    stride: u64,
    /// `k`.
    pub k: Vec<f64>,
    /// `x_d`.
    pub xd: Vec<f64>,
    /// `y`.
    pub y: Vec<f64>,
    /// `e`.
    pub e: Vec<f64>,
    /// `u`.
    pub u: Vec<f64>,
    /// `theta^`, one vector per basis function.
    pub theta: Vec<Vec<f64>>,
    /// `V`.
    pub v: Vec<f64>,
    seen: u64,
}

const MAX_POINTS: usize = 20_000;

impl PlotData {
    fn new(nb: usize) -> Self {
        Self {
            stride: 1,
            k: Vec::new(),
            xd: Vec::new(),
            y: Vec::new(),
            e: Vec::new(),
            u: Vec::new(),
            theta: vec![Vec::new(); nb],
            v: Vec::new(),
            seen: 0,
        }
    }

    fn thin(&mut self) {
        fn half(v: &mut Vec<f64>) {
            let kept: Vec<f64> = v.iter().step_by(2).copied().collect();
            *v = kept;
        }
        half(&mut self.k);
        half(&mut self.xd);
        half(&mut self.y);
        half(&mut self.e);
        half(&mut self.u);
        half(&mut self.v);
        for t in &mut self.theta {
            half(t);
        }
        self.stride *= 2;
    }

    /// The figure: output and reference, error, input, estimates, `V`.
    pub fn figure(&self, s: &Scenario, r: &Run) -> TimeSeriesFigure {
        let series =
            |name: &str, y: &[f64], style: LineStyle, color: Option<(u8, u8, u8)>| Series {
                name: name.into(),
                x: self.k.clone(),
                y: y.to_vec(),
                style,
                color,
            };
        let mut panels = vec![
            Panel {
                y_label: "output".into(),
                series: vec![
                    series(
                        "reference x_d",
                        &self.xd,
                        LineStyle::Dashed,
                        Some((90, 90, 90)),
                    ),
                    series("output y", &self.y, LineStyle::Solid, Some((31, 119, 180))),
                ],
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "error e".into(),
                series: vec![series(
                    "e = y - x_d",
                    &self.e,
                    LineStyle::Solid,
                    Some((214, 39, 40)),
                )],
                y_scale: YScale::Linear,
            },
            Panel {
                y_label: "input u".into(),
                series: vec![series("u", &self.u, LineStyle::Solid, Some((44, 160, 44)))],
                y_scale: YScale::Linear,
            },
        ];
        let mut est = Vec::new();
        for (i, t) in self.theta.iter().enumerate() {
            est.push(series(
                &format!("theta^_{}", i + 1),
                t,
                LineStyle::Solid,
                None,
            ));
        }
        if s.matched() {
            for (i, &t) in s.plant.theta().iter().enumerate() {
                est.push(Series {
                    name: format!("theta_{} (true)", i + 1),
                    x: vec![
                        self.k.first().copied().unwrap_or(0.0),
                        self.k.last().copied().unwrap_or(0.0),
                    ],
                    y: vec![t, t],
                    style: LineStyle::Dashed,
                    color: Some((90, 90, 90)),
                });
            }
        }
        if !est.is_empty() {
            panels.push(Panel {
                y_label: "estimates".into(),
                series: est,
                y_scale: YScale::Linear,
            });
        }
        if r.info.monitor && !self.v.is_empty() {
            panels.push(Panel {
                y_label: "Lyapunov V".into(),
                series: vec![series(
                    "V(k)",
                    &self.v,
                    LineStyle::Solid,
                    Some((148, 103, 189)),
                )],
                y_scale: YScale::Log,
            });
        }
        let outcome = match r.summary.diverged_at {
            None => "completed".to_string(),
            Some(k) => format!("diverged at k = {k}"),
        };
        TimeSeriesFigure {
            title: format!(
                "{}: {} law, gains [{}], {}",
                s.name,
                s.controller.law.name(),
                s.controller
                    .gains
                    .iter()
                    .map(|x| fmt_num(*x))
                    .collect::<Vec<_>>()
                    .join(", "),
                outcome
            ),
            panels,
            shaded: s
                .disturbance
                .windows(s.steps)
                .iter()
                .map(|&(a, b)| (a as f64, b as f64))
                .collect(),
            ..TimeSeriesFigure::default()
        }
    }
}

impl TraceSink for PlotData {
    fn record(&mut self, r: &TraceRow<'_>) {
        self.seen += 1;
        if (self.seen - 1) % self.stride != 0 {
            return;
        }
        self.k.push(r.k as f64);
        self.xd.push(r.xd);
        self.y.push(r.y);
        self.e.push(r.e);
        self.u.push(r.u);
        for (t, &v) in self.theta.iter_mut().zip(r.theta_hat) {
            t.push(v);
        }
        self.v.push(r.lyapunov.unwrap_or(f64::NAN));
        if self.k.len() > MAX_POINTS {
            self.thin();
        }
    }
}
