//! `dtfel simulate SCENARIO.toml [--out DIR] [--json]`.

use super::fmt_num;
use crate::cli::SimulateArgs;
use crate::exit::{from_lib, usage};
use crate::figures::{self, LineStyle, Panel, Series, TimeSeriesFigure, YScale};
use crate::output;
use crate::progress;
use crate::scenario_file;
use anyhow::Result;
use dtfel::sim::{Run, Scenario, TraceRow, TraceSink, run};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// Runs the command.
pub fn run_cmd(args: &SimulateArgs) -> Result<()> {
    let scenario = match scenario_file::load_any(&args.scenario)? {
        scenario_file::Loaded::Normal(s) => *s,
        scenario_file::Loaded::General(s) => {
            let tx = output::OutputDir::begin(args.out.as_deref(), args.force, &s.name)?;
            return super::simulate_general::run_cmd((&*s).into(), tx, args.json);
        }
        scenario_file::Loaded::Channels(s) => {
            let tx = output::OutputDir::begin(args.out.as_deref(), args.force, &s.name)?;
            return super::simulate_general::run_cmd((&*s).into(), tx, args.json);
        }
    };
    let tx = output::OutputDir::begin(args.out.as_deref(), args.force, &scenario.name)?;
    check_trace_space(&scenario, tx.dir(), &args.scenario)?;
    let pb = progress::Delayed::new(scenario.steps, "simulating", Duration::from_secs(1));
    let (result, plot) = simulate_with_progress(&scenario, tx.dir(), &pb)?;
    pb.finish_and_clear();
    let summary = result.summary.to_json();
    output::write_json(&tx.dir().join("summary.json"), &summary)?;
    crate::exit::panic_point("simulate:before-plot");
    figures::time_series_figure(&tx.dir().join("plot"), &plot.figure(&scenario, &result))?;
    let dir = tx.commit()?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        print_summary(&scenario, &result, &dir);
    }
    Ok(())
}

/// Widest trace cell in bytes: `-1.2345678901234567e-308` has 24 characters,
/// plus the separator.
const MAX_CELL: u64 = 25;

/// The largest size `trace.csv` can reach: rows times the widest row.
pub fn trace_bound(s: &Scenario) -> u64 {
    let columns = 12 + s.controller.basis.len() as u64;
    let rows = s.steps.div_ceil(s.every.max(1)) + 1;
    rows.saturating_mul(columns * MAX_CELL)
}

/// Traces above this size are announced on stderr before the run.
const ANNOUNCE_TRACE: u64 = 1 << 30;

/// Refuses a run whose trace cannot fit in the free space of the output's
/// file system (exit 2, before anything is computed); announces a large one.
fn check_trace_space(s: &Scenario, dir: &Path, file: &Path) -> Result<()> {
    let bound = trace_bound(s);
    if let Some(free) = output::free_space(dir) {
        if bound > free {
            return Err(usage(format!(
                "{}: steps: trace.csv would take up to {} ({} rows; output.every = {}), more than the {} free where it is written; raise output.every or free some space",
                crate::exit::shown_path(file),
                output::bytes(bound),
                s.steps.div_ceil(s.every.max(1)),
                s.every,
                output::bytes(free)
            )));
        }
    }
    if bound > ANNOUNCE_TRACE {
        eprintln!(
            "dtfel: note: trace.csv will take up to {} ({} steps)",
            output::bytes(bound),
            s.steps
        );
    }
    Ok(())
}

/// Runs a scenario, streaming `trace.csv` into `dir` and advancing `pb` by
/// the step; returns the run and the plot data.
///
/// A write error on `trace.csv` (a full disk) ends the process at once
/// (exit 1, the output removed): the run would otherwise go on to its last step.
fn simulate_with_progress(
    scenario: &Scenario,
    dir: &Path,
    pb: &progress::Delayed,
) -> Result<(Run, PlotData)> {
    let nb = scenario.controller.basis.len();
    let mut plot = PlotData::new(nb);
    let mut result = None;
    let trace = dir.join("trace.csv");
    output::write_atomic_with(&trace, |w| {
        let mut sink = CsvSink::new(w, nb, &trace, pb)?;
        let mut both = Both {
            a: &mut sink,
            b: &mut plot,
        };
        result = Some(run(scenario, &mut both).map_err(from_lib)?);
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
        crate::exit::echo(&s.name),
        c.law.name(),
        list(&c.gains),
        r.info.d.map(fmt_num).unwrap_or_else(|| "undefined".into())
    );
    // The feedback alone: unstable gains make any learning irrelevant.
    if let Ok(model) = dtfel::gains::ErrorModel::new(&c.gains) {
        let rho = model.characteristic_polynomial().spectral_radius();
        let rho = rho.map(fmt_num).unwrap_or_else(|_| "undefined".into());
        if model.is_schur() {
            println!("gains       spectral radius {rho} (Schur)");
        } else {
            println!(
                "gains       spectral radius {rho}: warning: not Schur, the error model is unstable before any learning"
            );
        }
    }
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
    match sm.diverged_at {
        // A diverged run's error statistics cover the steps before the
        // divergence only: say so (a bare "0" read as perfect tracking).
        Some(_) if sm.steps == 0 => {
            println!("rms error   undefined (no step before the divergence)");
            println!("max |e|     undefined (no step before the divergence)");
        }
        Some(_) => {
            println!(
                "rms error   {} over the {} steps before the divergence",
                fmt_num(sm.rms_error),
                sm.steps
            );
            println!(
                "max |e|     {} over the {} steps before the divergence",
                fmt_num(sm.max_abs_error),
                sm.steps
            );
        }
        None => {
            println!("rms error   {}", fmt_num(sm.rms_error));
            println!("max |e|     {}", fmt_num(sm.max_abs_error));
        }
    }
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

/// Streams rows as CSV; the first write error ends the process (see
/// [`simulate_with_progress`]).
struct CsvSink<'w> {
    w: &'w mut dyn Write,
    path: PathBuf,
    line: String,
    pb: &'w progress::Delayed,
    rows: u64,
}

impl<'w> CsvSink<'w> {
    fn new(
        w: &'w mut dyn Write,
        nb: usize,
        path: &Path,
        pb: &'w progress::Delayed,
    ) -> Result<Self> {
        let mut header = String::from("k,xd,y,e,u,u_ff,u_fb,u_ad,e1,v");
        for i in 1..=nb {
            header.push_str(&format!(",theta_hat_{i}"));
        }
        header.push_str(",V,dV\n");
        w.write_all(header.as_bytes())?;
        Ok(Self {
            w,
            path: path.to_path_buf(),
            line: String::with_capacity(256),
            pb,
            rows: 0,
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
            crate::exit::fail(anyhow::Error::new(output::OutputError::new(
                "write", &self.path, e,
            )));
        }
        self.rows += 1;
        if self.rows % 1024 == 0 {
            self.pb.set_position(r.k);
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
    pub fn new(nb: usize) -> Self {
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
        // Each estimate and its true value share a colour of their own
        // (solid: the estimate, dashed: the true value), each with a legend entry.
        let mut est = Vec::new();
        for (i, t) in self.theta.iter().enumerate() {
            est.push(series(
                &format!("theta^_{}", i + 1),
                t,
                LineStyle::Solid,
                Some(figures::palette(i)),
            ));
        }
        if s.matched() {
            for (i, &t) in s.plant.theta().iter().enumerate() {
                est.push(Series {
                    name: format!("theta_{} = {} (true)", i + 1, fmt_num(t)),
                    x: vec![
                        self.k.first().copied().unwrap_or(0.0),
                        self.k.last().copied().unwrap_or(0.0),
                    ],
                    y: vec![t, t],
                    style: LineStyle::Dashed,
                    color: Some(figures::palette(i)),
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
                crate::exit::echo(&s.name),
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
            shaded_label: "disturbance on".into(),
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
