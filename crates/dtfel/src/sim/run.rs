//! The simulation loop: the core's [`Controller`] on a plant, with traces,
//! an online summary and the Lyapunov monitor of docs/theory.md.

use super::laws::AnyLaw;
use super::outcome::{Behaviour, ErrorWindows, OutcomeRules, assess};
use super::scenario::{LawKind, Scenario, finite_signal};
use super::signal::{Disturbance, Reference, SineReference};
use crate::error::{Error, Result};
use crate::gains::ErrorModel;
use crate::passivity::{self, SprSettings};
use crate::plant::{DesiredSignals, Expr, History, Plant, Signals, Var, expr};
use dtfel_core::nalgebra::{SMatrix, SVector};
use dtfel_core::{AdaptationGain, Controller, Law, Safeguards, StepInput};
use nalgebra::DMatrix;
use serde::Serialize;

/// One row of the trace (docs/scenario-format.md `trace.csv`), for time `k`.
#[derive(Debug, Clone, Copy)]
pub struct TraceRow<'a> {
    /// Time step.
    pub k: u64,
    /// `x_d(k)`.
    pub xd: f64,
    /// `y(k)`.
    pub y: f64,
    /// `e(k) = y(k) - x_d(k)`.
    pub e: f64,
    /// `u(k)` (as applied).
    pub u: f64,
    /// `u_ff(k) = -f0 - phi^T theta^`.
    pub u_ff: f64,
    /// `u_fb(k) = K E(k)` (subtracted in `u`).
    pub u_fb: f64,
    /// `u_ad(k)`.
    pub u_ad: f64,
    /// `e1` used for `theta^(k+1)` (None where the law has none).
    pub e1: Option<f64>,
    /// `v(k)` used for `theta^(k+1)` (None where the law does not use it).
    pub v: Option<f64>,
    /// `theta^(k)`, the estimate that produced `u(k)`.
    pub theta_hat: &'a [f64],
    /// `V(k)` of the Lyapunov monitor (None where unavailable).
    pub lyapunov: Option<f64>,
    /// `dV(k) = V(k+1) - V(k)`.
    pub lyapunov_change: Option<f64>,
    /// `g(k) = phi^T Gamma phi`.
    pub g: f64,
    /// `E(k)`, oldest first (not written to the CSV).
    pub error_state: &'a [f64],
}

/// Receives trace rows (the library never writes files; the binary's sink does).
pub trait TraceSink {
    /// One row (every `every`-th of the scenario).
    fn record(&mut self, row: &TraceRow<'_>);
    /// Whether the sink wants rows at all (a sink that drops them says no,
    /// and the loop does not build them).
    fn wants_rows(&self) -> bool {
        true
    }
    /// Whether the run should keep the Lyapunov monitor (`V`, `dV` and the
    /// summary's `lyapunov_increases`). Its set-up is a KYP analysis of the
    /// error model, dearer than a short run: a caller that writes none of
    /// them says no, and the run skips it (every other output is the same).
    fn wants_monitor(&self) -> bool {
        true
    }
    /// The vector the summary's `theta_hat_final` is written into (cleared
    /// first): a sink that lends one it got back from an earlier run saves
    /// the run its one allocation (a sweep's points, whose estimates are
    /// dropped).
    fn theta_buffer(&mut self) -> Vec<f64> {
        Vec::new()
    }
}

/// A sink that drops every row and asks for no Lyapunov monitor: the run
/// keeps only its summary, with `lyapunov_increases` None (sweep and study
/// points, which write neither `V` nor the increases).
pub struct SummaryOnly;

impl TraceSink for SummaryOnly {
    fn record(&mut self, _row: &TraceRow<'_>) {}
    fn wants_rows(&self) -> bool {
        false
    }
    fn wants_monitor(&self) -> bool {
        false
    }
}

/// A sink that drops every row.
pub struct NoTrace;

impl TraceSink for NoTrace {
    fn record(&mut self, _row: &TraceRow<'_>) {}
    fn wants_rows(&self) -> bool {
        false
    }
}

/// An owned trace row.
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedRow {
    /// Time step.
    pub k: u64,
    /// `x_d(k)`.
    pub xd: f64,
    /// `y(k)`.
    pub y: f64,
    /// `e(k)`.
    pub e: f64,
    /// `u(k)`.
    pub u: f64,
    /// `u_ff(k)`.
    pub u_ff: f64,
    /// `u_fb(k)`.
    pub u_fb: f64,
    /// `u_ad(k)`.
    pub u_ad: f64,
    /// `e1`.
    pub e1: Option<f64>,
    /// `v(k)`.
    pub v: Option<f64>,
    /// `theta^(k)`.
    pub theta_hat: Vec<f64>,
    /// `V(k)`.
    pub lyapunov: Option<f64>,
    /// `dV(k)`.
    pub lyapunov_change: Option<f64>,
    /// `g(k)`.
    pub g: f64,
    /// `E(k)`.
    pub error_state: Vec<f64>,
}

/// A sink that keeps every row in memory.
#[derive(Debug, Default, Clone)]
pub struct VecTrace(pub Vec<OwnedRow>);

impl TraceSink for VecTrace {
    fn record(&mut self, r: &TraceRow<'_>) {
        self.0.push(OwnedRow {
            k: r.k,
            xd: r.xd,
            y: r.y,
            e: r.e,
            u: r.u,
            u_ff: r.u_ff,
            u_fb: r.u_fb,
            u_ad: r.u_ad,
            e1: r.e1,
            v: r.v,
            theta_hat: r.theta_hat.to_vec(),
            lyapunov: r.lyapunov,
            lyapunov_change: r.lyapunov_change,
            g: r.g,
            error_state: r.error_state.to_vec(),
        });
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Outcome {
    /// All steps ran.
    Completed,
    /// A value became non-finite or `|y|` passed the divergence limit.
    Diverged,
}

/// The summary of a run (`summary.json`, docs/scenario-format.md), computed online.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// `completed` or `diverged`: whether the run reached its last step.
    pub outcome: Outcome,
    /// What the error did, by the default [`OutcomeRules`] (see
    /// [`outcome`](super::outcome)); other rules: [`assess`] on `windows`.
    pub behaviour: Behaviour,
    /// RMS error over the last quarter of the steps (None if the run diverged before it).
    pub tail_rms_error: Option<f64>,
    /// `ln(tail / previous) / w` per step between the last two quarters.
    pub growth_rate: Option<f64>,
    /// Steps simulated (trace rows).
    pub steps: u64,
    /// The time index of the first output that diverged (or of a non-finite input).
    pub diverged_at: Option<u64>,
    /// `sqrt(mean e(k)^2)` over the simulated steps.
    pub rms_error: f64,
    /// `max |e(k)|`.
    pub max_abs_error: f64,
    /// The last estimate `theta^`.
    pub theta_hat_final: Vec<f64>,
    /// How many steps had `dV > 1e-12 max(1, V)` (None without a monitor).
    pub lyapunov_increases: Option<u64>,
    /// The windowed error sums the behaviour was judged on.
    #[serde(skip)]
    pub windows: ErrorWindows,
}

impl Summary {
    /// `summary.json`'s object: the fields as serialised, with `rms_error`
    /// and `max_abs_error` null when no step was simulated (a run that
    /// diverged at its first step): they are statistics over the steps
    /// before the divergence, and over no step there is no error to report,
    /// not an error of 0 (docs/scenario-format.md, "summary.json"). Every
    /// front end writes this value.
    pub fn to_json(&self) -> serde_json::Value {
        let mut v = serde_json::to_value(self).unwrap_or(serde_json::Value::Null);
        if self.steps == 0 {
            if let Some(o) = v.as_object_mut() {
                o.insert("rms_error".into(), serde_json::Value::Null);
                o.insert("max_abs_error".into(), serde_json::Value::Null);
            }
        }
        v
    }
}

/// What else a run knows (kept apart from the summary).
#[derive(Debug, Clone, PartialEq)]
pub struct RunInfo {
    /// The feedthrough used (None where undefined).
    pub d: Option<f64>,
    /// Whether the Lyapunov monitor ran (a KYP certificate exists and the
    /// controller's model matches the plant's).
    pub monitor: bool,
    /// Why the monitor is off, if it is (None also when the sink asked for none).
    pub monitor_note: Option<String>,
    /// Residual of the certificate used by the monitor.
    pub certificate_residual: Option<f64>,
}

/// A finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    /// The summary.
    pub summary: Summary,
    /// The rest.
    pub info: RunInfo,
}

/// Runs a scenario, sending every `scenario.every`-th row to `sink`.
pub fn run(s: &Scenario, sink: &mut dyn TraceSink) -> Result<Run> {
    if let Some(model) = ScaledAndSine::new(s) {
        return match s.controller.gains.len() {
            1 => run_direct::<1>(s, sink, model),
            2 => run_direct::<2>(s, sink, model),
            3 => run_direct::<3>(s, sink, model),
            4 => run_direct::<4>(s, sink, model),
            _ => run_interpreted(s, sink),
        };
    }
    run_interpreted(s, sink)
}

/// Whether [`run`] takes a loop specialised to the scenario's expression
/// shapes (else every expression is interpreted).
#[doc(hidden)]
pub fn specialised(s: &Scenario) -> bool {
    ScaledAndSine::new(s).is_some() && (1..=4).contains(&s.controller.gains.len())
}

/// [`run`] with every expression interpreted, also where `run` takes a loop
/// specialised to the expressions' shapes (the tests compare the two bit
/// for bit).
#[doc(hidden)]
pub fn run_interpreted(s: &Scenario, sink: &mut dyn TraceSink) -> Result<Run> {
    let m = s.controller.gains.len();
    let nb = s.controller.basis.len();
    macro_rules! by_n {
        ($m:literal) => {
            match nb {
                0 => run_sized::<$m, 0>(s, sink),
                1 => run_sized::<$m, 1>(s, sink),
                2 => run_sized::<$m, 2>(s, sink),
                3 => run_sized::<$m, 3>(s, sink),
                4 => run_sized::<$m, 4>(s, sink),
                5 => run_sized::<$m, 5>(s, sink),
                6 => run_sized::<$m, 6>(s, sink),
                _ => Err(Error::invalid(
                    "controller.basis",
                    "too many basis functions",
                )),
            }
        };
    }
    match m {
        1 => by_n!(1),
        2 => by_n!(2),
        3 => by_n!(3),
        4 => by_n!(4),
        5 => by_n!(5),
        6 => by_n!(6),
        7 => by_n!(7),
        8 => by_n!(8),
        _ => Err(Error::invalid("controller.gains", "between 1 and 8 gains")),
    }
}

/// The Lyapunov monitor: `V = E^T P E + theta~^T Gamma^-1 theta~` (with `P = 0`
/// for `augmented-fel`, whose guarantee is on `theta~^T Gamma^-1 theta~` alone).
struct Monitor {
    p: DMatrix<f64>,
    gamma_inv: DMatrix<f64>,
    theta: Vec<f64>,
}

/// [`Monitor`] in fixed-size matrices, for the loop.
struct SizedMonitor<const M: usize, const N: usize> {
    p: SMatrix<f64, M, M>,
    gamma_inv: SMatrix<f64, N, N>,
    theta: SVector<f64, N>,
}

impl<const M: usize, const N: usize> SizedMonitor<M, N> {
    fn new(m: &Monitor) -> Self {
        Self {
            p: SMatrix::from_fn(|i, j| m.p[(i, j)]),
            gamma_inv: SMatrix::from_fn(|i, j| m.gamma_inv[(i, j)]),
            theta: SVector::from_fn(|i, _| m.theta[i]),
        }
    }

    #[inline]
    fn value(&self, e: &SVector<f64, M>, theta_hat: &SVector<f64, N>) -> f64 {
        let t = theta_hat - self.theta;
        (e.transpose() * self.p * e)[0] + (t.transpose() * self.gamma_inv * t)[0]
    }
}

fn monitor_for(s: &Scenario) -> (Option<Monitor>, Option<String>, Option<f64>) {
    let c = &s.controller;
    if !s.matched() {
        return (
            None,
            Some("the controller's model differs from the plant's (theta~ undefined)".into()),
            None,
        );
    }
    if c.law == LawKind::AugmentedFel {
        // Its guarantee is on the parameter error alone: V = theta~' Gamma^-1 theta~.
        let Some(gamma_inv) = c.gamma.clone().try_inverse() else {
            return (None, Some("Gamma is not invertible".into()), None);
        };
        let m = c.gains.len();
        return (
            Some(Monitor {
                p: DMatrix::zeros(m, m),
                gamma_inv,
                theta: s.plant.theta().to_vec(),
            }),
            None,
            None,
        );
    }
    let Some(d) = c.d else {
        return (None, Some("d is undefined for these gains".into()), None);
    };
    let Ok(model) = ErrorModel::new(&c.gains) else {
        return (None, Some("invalid gains".into()), None);
    };
    let verdict = passivity::analyse(&model.transfer_function(d), &SprSettings::default());
    let cert = match verdict {
        Ok(v) => v.certificate,
        Err(_) => None,
    };
    let Some(cert) = cert else {
        return (
            None,
            Some("(A, b, c, d) has no KYP certificate (not SPR)".into()),
            None,
        );
    };
    let gamma_inv = match c.gamma.clone().try_inverse() {
        Some(g) => g,
        None => return (None, Some("Gamma is not invertible".into()), None),
    };
    let residual = cert.residual;
    (
        Some(Monitor {
            p: cert.p,
            gamma_inv,
            theta: s.plant.theta().to_vec(),
        }),
        None,
        Some(residual),
    )
}

fn finite(x: Option<f64>) -> Option<f64> {
    x.filter(|v| v.is_finite())
}

/// The columns of a row that goes to the sink, kept until the next step brings
/// its `e1`, `v` and `dV` (only rows the sink takes are kept: the statistics are
/// taken as each step ends).
struct Pending<const M: usize, const N: usize> {
    k: u64,
    xd: f64,
    y: f64,
    e: f64,
    u: f64,
    u_ff: f64,
    u_fb: f64,
    u_ad: f64,
    g: f64,
    theta_hat: SVector<f64, N>,
    error_state: SVector<f64, M>,
    lyapunov: Option<f64>,
}

struct Stats {
    rows: u64,
    sum_sq: f64,
    max_abs: f64,
    increases: u64,
    windows: ErrorWindows,
}

impl Stats {
    /// Step `k` is over (its `u` and `theta^` finite): its error enters the
    /// statistics.
    #[inline(always)]
    fn take(&mut self, k: u64, e: f64, xd: f64) {
        self.rows += 1;
        self.sum_sq += e * e;
        // `max_abs.max(|e|)` without its NaN handling: `max_abs` is never
        // NaN, and a NaN `e` leaves it as `max` does.
        let a = e.abs();
        if a > self.max_abs {
            self.max_abs = a;
        }
        self.windows.push(k, e, xd);
    }

    /// `dV = V(k+1) - V(k)` of a finished step, counted when it increases.
    #[inline(always)]
    fn change(&mut self, v: Option<f64>, next_v: Option<f64>) -> Option<f64> {
        let dv = match (v, next_v) {
            (Some(a), Some(b)) => finite(Some(b - a)),
            _ => None,
        };
        if let (Some(d), Some(vk)) = (dv, v) {
            if d > 1e-12 * vk.max(1.0) {
                self.increases += 1;
            }
        }
        dv
    }
}

/// Whether `u` and every entry of `theta` are finite: `x * 0` is `±0` for a
/// finite `x` and NaN otherwise, so one comparison tests them all.
#[inline(always)]
fn all_finite<const N: usize>(u: f64, theta: &SVector<f64, N>) -> bool {
    let mut z = u * 0.0;
    for t in theta.iter() {
        z += t * 0.0;
    }
    z == 0.0
}

/// Sends a kept row, completed by the next step's `e1`, `v` and `dV`.
#[inline(never)]
fn emit<const M: usize, const N: usize>(
    p: &Pending<M, N>,
    e1: Option<f64>,
    v: Option<f64>,
    dv: Option<f64>,
    sink: &mut dyn TraceSink,
) {
    sink.record(&TraceRow {
        k: p.k,
        xd: p.xd,
        y: p.y,
        e: p.e,
        u: p.u,
        u_ff: p.u_ff,
        u_fb: p.u_fb,
        u_ad: p.u_ad,
        e1: finite(e1),
        v: finite(v),
        theta_hat: p.theta_hat.as_slice(),
        lyapunov: p.lyapunov,
        lyapunov_change: dv,
        g: p.g,
        error_state: p.error_state.as_slice(),
    });
}

/// Keeps the columns of row `k` (out of line: with a sparse trace most steps
/// keep nothing).
/// The step's values come by value, `[u, u_ff, u_fb, u_ad, g]`, so that the
/// loop does not keep its whole report in memory for the call.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn keep_row<const M: usize, const N: usize>(
    p: &mut Pending<M, N>,
    k: u64,
    xd: f64,
    y: f64,
    [u, u_ff, u_fb, u_ad, g]: [f64; 5],
    theta_hat: SVector<f64, N>,
    error_state: SVector<f64, M>,
    v: Option<f64>,
) {
    p.k = k;
    p.xd = xd;
    p.y = y;
    p.e = y - xd;
    p.u = u;
    p.u_ff = u_ff;
    p.u_fb = u_fb;
    p.u_ad = u_ad;
    p.g = g;
    p.theta_hat = theta_hat;
    p.error_state = error_state;
    p.lyapunov = v;
}

/// Values of the disturbance evaluated at a time ([`Disturbance::fill`]).
const W_BLOCK: usize = 64;

/// `w(k .. k + W_BLOCK)` (as far as the run goes) into `out`.
#[inline(never)]
fn fill_disturbance(d: &Disturbance, k: u64, steps: u64, out: &mut [f64; W_BLOCK]) {
    let len = (steps - k).min(W_BLOCK as u64) as usize;
    d.fill(k, &mut out[..len]);
}

/// `x_d(t)` for the times the loop reads (`k ..= k + n`), in a ring whose
/// indices are masked to its length (no bounds checks): evaluated a block at a
/// time ([`Reference::fill`]: the kind dispatched once a block), or, for a
/// sine, one value a step by the loop ([`Ahead::put`]), so that its `sin`
/// runs beside the step's own rather than in a run of 64 that nothing else
/// overlaps (the step waits on its `sin(u(k-1))`; the reference's is free
/// beside it).
struct Ahead {
    buf: [f64; Self::CAP],
    /// `x_d(t)` is held for `filled - CAP <= t < filled` (filled a block at a
    /// time; for a sine, `end`: the loop puts each value itself).
    filled: i64,
    /// One past the last time the run reads.
    end: i64,
}

impl Ahead {
    const CAP: usize = 128;
    /// Values per refill; the window `k ..= k + n` (`n <= 16`) stays inside
    /// the ring across a refill.
    const BLOCK: i64 = 64;

    /// The window for a run that reads up to `end - 1`; with `sine` (the
    /// reference's), `x_d(0 .. n)` now and the rest by the loop's [`put`](Self::put).
    fn new(r: &Reference, end: i64, sine: Option<SineReference>, n: i64) -> Self {
        let mut a = Self {
            buf: [0.0; Self::CAP],
            filled: 0,
            end,
        };
        match sine {
            Some(sn) => {
                for t in 0..n {
                    a.put(t, sn.at(t));
                }
                // Never refilled.
                a.filled = end;
            }
            None => a.refill(r),
        }
        a
    }

    /// `x_d(t) = v`, for `t` at most `CAP - n - 1` after the oldest time still read.
    #[inline(always)]
    fn put(&mut self, t: i64, v: f64) {
        self.buf[(t as usize) & (Self::CAP - 1)] = v;
    }

    /// The next block (`filled` is a multiple of `BLOCK` before the last one,
    /// so a block never wraps around the ring).
    #[inline(never)]
    fn refill(&mut self, r: &Reference) {
        let from = self.filled;
        let to = (from + Self::BLOCK).min(self.end.max(from + 1));
        let i = (from as usize) & (Self::CAP - 1);
        r.fill(from, &mut self.buf[i..i + (to - from) as usize]);
        self.filled = to;
    }

    #[inline(always)]
    fn get(&self, t: i64) -> f64 {
        self.buf[(t as usize) & (Self::CAP - 1)]
    }
}

/// The controller's model on the desired trajectory (`inverse-model`), out of
/// the loop's common path.
#[inline(never)]
fn eval_on_reference<const N: usize>(
    c: &super::scenario::ControllerConfig,
    hist: &History,
    reference: &Reference,
) -> (f64, SVector<f64, N>) {
    eval_model::<N>(
        &c.known,
        &c.basis,
        &DesiredSignals {
            history: hist,
            reference: |t: i64| reference.at(t),
        },
    )
}

/// The plant's own model, where it differs from the controller's.
#[inline(never)]
fn plant_output(plant: &crate::plant::ExprPlant, hist: &History, u: f64, w: f64) -> f64 {
    plant.next_output(hist, u, w)
}

#[inline(always)]
fn eval_model<const N: usize>(
    known: &Expr,
    basis: &[Expr],
    sig: &impl Signals,
) -> (f64, SVector<f64, N>) {
    let f0 = known.eval(sig);
    let mut phi = SVector::<f64, N>::zeros();
    for (i, b) in basis.iter().enumerate() {
        phi[i] = b.eval(sig);
    }
    (f0, phi)
}

/// `y(k+n) = f0 + theta^T phi + u + w` from values already computed, in the
/// order of [`ExprPlant::next_output`](crate::plant::ExprPlant).
#[inline]
fn model_output<const N: usize>(
    f0: f64,
    phi: &SVector<f64, N>,
    theta: &SVector<f64, N>,
    u: f64,
    w: f64,
) -> f64 {
    let mut f = f0;
    for i in 0..N {
        f += theta[i] * phi[i];
    }
    f + u + w
}

/// How the loop computes the model each step: `f0(k)` and `phi(k)` for the
/// controller, and the plant's next output.
trait LoopModel<const N: usize> {
    /// `(f0(k), phi(k))` of the controller's model; `newest` holds the
    /// history's newest values ([`Newest`]).
    fn regressors(&self, s: &Scenario, hist: &History, newest: Newest) -> (f64, SVector<f64, N>);
    /// `y(k+n)` from `u(k)`, `w(k)` and the step's `f0`, `phi`.
    fn next_output(
        &self,
        s: &Scenario,
        hist: &History,
        f0: f64,
        phi: &SVector<f64, N>,
        u: f64,
        w: f64,
    ) -> f64;
}

/// Any scenario: the expressions interpreted ([`Expr::eval`]).
struct Interpreted<const N: usize> {
    inverse: bool,
    /// The plant's known part and basis are the controller's and are read on
    /// the same signals: they are evaluated once a step (the same arithmetic
    /// as `Plant::next_output`, so the result is bit for bit the same).
    shared: bool,
    /// The plant's `theta` (used only when shared; the plant may have fewer
    /// basis functions than the controller otherwise).
    theta: SVector<f64, N>,
}

impl<const N: usize> Interpreted<N> {
    fn new(s: &Scenario) -> Self {
        let inverse = s.controller.law == LawKind::InverseModel;
        Self {
            inverse,
            shared: !inverse && s.matched(),
            theta: SVector::from_fn(|i, _| s.plant.theta().get(i).copied().unwrap_or(0.0)),
        }
    }
}

impl<const N: usize> LoopModel<N> for Interpreted<N> {
    #[inline(always)]
    fn regressors(&self, s: &Scenario, hist: &History, _: Newest) -> (f64, SVector<f64, N>) {
        if self.inverse {
            eval_on_reference::<N>(&s.controller, hist, &s.reference)
        } else {
            eval_model::<N>(&s.controller.known, &s.controller.basis, hist)
        }
    }

    #[inline(always)]
    fn next_output(
        &self,
        s: &Scenario,
        hist: &History,
        f0: f64,
        phi: &SVector<f64, N>,
        u: f64,
        w: f64,
    ) -> f64 {
        if self.shared {
            model_output(f0, phi, &self.theta, u, w)
        } else {
            plant_output(&s.plant, hist, u, w)
        }
    }
}

/// The history's newest values, `y(k+n-1)` and `u(k-1)`, kept by the loop as
/// locals from the step that made them: a model reading them takes them from
/// there rather than from the history's ring (a store, index arithmetic and a
/// dependent reload on the step's critical path, `u(k-1) -> sin -> u(k)`).
#[derive(Debug, Clone, Copy)]
struct Newest {
    y: f64,
    u: f64,
}

/// A variable of the history read directly: `y(k + offset)` or `u(k + offset)`
/// (what [`Signals`] for [`History`] reads for `x_i`, `y_j`, `u_j`).
#[derive(Debug, Clone, Copy)]
struct Tap {
    input: bool,
    offset: i64,
}

impl Tap {
    fn of(v: Var) -> Option<Self> {
        match v {
            Var::X(i) => Some(Self {
                input: false,
                offset: i as i64 - 1,
            }),
            Var::Y(j) => Some(Self {
                input: false,
                offset: -(j as i64),
            }),
            Var::U(j) => Some(Self {
                input: true,
                offset: -(j as i64),
            }),
            Var::K | Var::Slot(_) => None,
        }
    }

    /// `y(k + n - 1)`, the history's newest output, for a plant of order `n`.
    fn is_newest_output(self, n: usize) -> bool {
        !self.input && self.offset == n as i64 - 1
    }

    /// `u(k - 1)`, the history's newest input.
    fn is_newest_input(self) -> bool {
        self.input && self.offset == -1
    }

    /// The variable at the history's time (no test for a time before 0: the
    /// offset is within the lags the history was made for, see
    /// [`History::y_recent`]).
    #[inline(always)]
    fn read(self, h: &History) -> f64 {
        let t = h.time() + self.offset;
        if self.input {
            h.u_recent(t)
        } else {
            h.y_recent(t)
        }
    }
}

/// The commonest model, compiled to direct code: known part `c * v`, one
/// basis function `sin(v')` (S1 and its variants: `-0.5*x1`, `sin(u1)`), the
/// controller's model the plant's, a law other than `inverse-model`. The loop
/// that takes it has no dispatch on the expressions' shapes or variables.
#[derive(Debug, Clone, Copy)]
struct ScaledAndSine {
    c: f64,
    known: Tap,
    basis: Tap,
    /// The known part reads `y(k+n-1)` ([`Newest`]), as S1's `-0.5*x1`.
    known_newest: bool,
    /// The basis function reads `u(k-1)` ([`Newest`]), as S1's `sin(u1)`.
    basis_newest: bool,
    theta: f64,
}

impl ScaledAndSine {
    fn new(s: &Scenario) -> Option<Self> {
        let c = &s.controller;
        if c.law == LawKind::InverseModel || c.basis.len() != 1 || !s.matched() {
            return None;
        }
        let (k, v) = c.known.scaled_var()?;
        let known = Tap::of(v)?;
        let basis = Tap::of(c.basis[0].sin_of_var()?)?;
        Some(Self {
            c: k,
            known,
            basis,
            known_newest: known.is_newest_output(s.order()),
            basis_newest: basis.is_newest_input(),
            theta: *s.plant.theta().first()?,
        })
    }
}

impl LoopModel<1> for ScaledAndSine {
    #[inline(always)]
    fn regressors(&self, _: &Scenario, hist: &History, newest: Newest) -> (f64, SVector<f64, 1>) {
        // One test each (the other variables' of their kind come from the ring).
        let known = if self.known_newest {
            newest.y
        } else {
            self.known.read(hist)
        };
        let basis = if self.basis_newest {
            newest.u
        } else {
            self.basis.read(hist)
        };
        (self.c * known, SVector::from([expr::sin(basis)]))
    }

    #[inline(always)]
    fn next_output(
        &self,
        _: &Scenario,
        _: &History,
        f0: f64,
        phi: &SVector<f64, 1>,
        u: f64,
        w: f64,
    ) -> f64 {
        model_output(f0, phi, &SVector::from([self.theta]), u, w)
    }
}

/// [`run_sized`] for the [`ScaledAndSine`] model.
fn run_direct<const M: usize>(
    s: &Scenario,
    sink: &mut dyn TraceSink,
    model: ScaledAndSine,
) -> Result<Run> {
    match AnyLaw::<M, 1>::new(&s.controller, s.plant.theta())? {
        AnyLaw::Fel(l) => drive::<M, 1, _, _>(s, sink, l, model),
        AnyLaw::Composite(l) => drive::<M, 1, _, _>(s, sink, l, model),
        other => drive::<M, 1, _, _>(s, sink, other, model),
    }
}

fn run_sized<const M: usize, const N: usize>(
    s: &Scenario,
    sink: &mut dyn TraceSink,
) -> Result<Run> {
    // The laws of the paper's figures (`fel`, `composite`) get a loop of
    // their own, with the law's arithmetic inlined; the others share one
    // that dispatches on the law each step.
    let model = Interpreted::<N>::new(s);
    match AnyLaw::<M, N>::new(&s.controller, s.plant.theta())? {
        AnyLaw::Fel(l) => drive::<M, N, _, _>(s, sink, l, model),
        AnyLaw::Composite(l) => drive::<M, N, _, _>(s, sink, l, model),
        other => drive::<M, N, _, _>(s, sink, other, model),
    }
}

/// The simulation loop for law `L` and model `Mo`.
fn drive<const M: usize, const N: usize, L: Law<M, N> + Clone, Mo: LoopModel<N>>(
    s: &Scenario,
    sink: &mut dyn TraceSink,
    law: L,
    model: Mo,
) -> Result<Run> {
    let c = &s.controller;
    let n = s.order();
    let core = |field: &str, e: dtfel_core::CoreError| Error::invalid(field, e.to_string());
    let mut gains = [0.0; M];
    gains.copy_from_slice(&c.gains);
    let gamma_m = SMatrix::<f64, N, N>::from_fn(|i, j| c.gamma[(i, j)]);
    // One basis function: `Gamma = [g]` as a diagonal, whose `phi^T Gamma phi`
    // is `(g phi) phi` as the full matrix's, without the full product's
    // `+ 0` (the same bits: `(g phi) phi` is never `-0` for `g > 0`).
    let gamma = if N == 1 && gamma_m[(0, 0)] > 0.0 && gamma_m[(0, 0)].is_finite() {
        AdaptationGain::<N>::diagonal(gamma_m.diagonal())
    } else {
        AdaptationGain::<N>::full(gamma_m)
    }
    .map_err(|e| core("controller.gamma", e))?;
    let mut sg = Safeguards::<N>::new().with_normalization(c.normalize);
    if let Some(sigma) = c.leakage {
        sg = sg
            .with_leakage(sigma)
            .map_err(|e| core("controller.leakage", e))?;
    }
    if let Some((lo, hi)) = &c.projection {
        sg = sg
            .with_projection(
                SVector::<f64, N>::from_column_slice(lo),
                SVector::<f64, N>::from_column_slice(hi),
            )
            .map_err(|e| core("controller.projection", e))?;
    }
    if let Some(dz) = c.dead_zone {
        sg = sg
            .with_dead_zone(dz)
            .map_err(|e| core("controller.dead_zone", e))?;
    }
    if let Some((lo, hi)) = c.u_limits {
        sg = sg
            .with_saturation(lo, hi)
            .map_err(|e| core("controller.u_limits", e))?;
    }
    // E(0) holds e(0..n-1) from x(0): the older n-1 are given here, e(n-1) is
    // formed by step 0 itself. Errors before time 0 are zero.
    // (In an array: a run's set-up allocates nothing; n <= M.)
    let mut init_buf = [0.0; M];
    let older = n.saturating_sub(1).min(M);
    for (i, e) in init_buf[..older].iter_mut().enumerate() {
        *e = s.initial[i] - s.reference.at(i as i64);
    }
    let init_errors = &init_buf[..older];
    let keep = init_errors.len().min(M - 1);
    let ctrl = Controller::new(gains, gamma, law)
        .map_err(|e| core("controller.gains", e))?
        .with_theta0(SVector::<f64, N>::from_column_slice(&c.theta0))
        .map_err(|e| core("controller.theta0", e))?
        .with_safeguards(sg)
        .map_err(|e| core("controller", e))?
        .with_initial_errors(&init_errors[init_errors.len() - keep..])
        .map_err(|e| core("plant.initial", e))?;
    // The loop's controller is a copy that only inlined code touches (the
    // built one went through calls that return it by address): the compiler
    // then keeps its state (E(k), theta^, the pending sample) in registers and
    // spill slots across the steps, not in the struct.
    let mut ctrl = ctrl.clone();

    let (py, pu) = s.plant.lags();
    let cy = std::iter::once(&c.known)
        .chain(&c.basis)
        .map(|e| e.max_y_lag())
        .max()
        .unwrap_or(0);
    let cu = std::iter::once(&c.known)
        .chain(&c.basis)
        .map(|e| e.max_u_lag())
        .max()
        .unwrap_or(0);
    let mut hist = History::new(n, py.max(cy), pu.max(cu), &s.initial);
    let (monitor, monitor_note, certificate_residual) = if sink.wants_monitor() {
        monitor_for(s)
    } else {
        (None, None, None)
    };
    let monitor = monitor.as_ref().map(SizedMonitor::<M, N>::new);
    let xd = |t: i64| s.reference.at(t);
    let ni = n as i64;
    // x_d(k .. k+n), each evaluated once: x_d(t) lives at `t & mask`. The
    // reference and the disturbance were checked finite over the whole run
    // when the scenario was read (`Scenario::from_spec`), so the loop does not
    // check them again; in a scenario built by hand, a non-finite value shows
    // as a divergence (it reaches `u` or `y`).
    for t in 0..ni {
        finite_signal("reference.expr", xd(t), t)?;
    }
    let xd_sine = s.reference.as_sine();
    let mut xd_win = Ahead::new(&s.reference, s.steps as i64 + ni, xd_sine, ni);
    // Every `|y| <= limit` is finite; an infinite (or NaN) limit stops no
    // finite output, as `|y| > divergence_limit` does.
    let limit = s.divergence_limit.min(f64::MAX);
    let mut w_block = [0.0; W_BLOCK];

    let mut stats = Stats {
        rows: 0,
        sum_sq: 0.0,
        max_abs: 0.0,
        increases: 0,
        windows: ErrorWindows::new(s.steps),
    };
    // The next step whose row goes to the sink (every `every`-th from 0).
    let mut next_row = if sink.wants_rows() { 0 } else { u64::MAX };
    // The next step that refills the reference's window or the disturbance's
    // block (one test a step for both).
    let mut next_fill = 0;
    // The row of step k waits for step k+1 (its e1, v and dV); updated in
    // place, and only for rows that go to the sink.
    let mut pending = Pending::<M, N> {
        k: 0,
        xd: 0.0,
        y: 0.0,
        e: 0.0,
        u: 0.0,
        u_ff: 0.0,
        u_fb: 0.0,
        u_ad: 0.0,
        g: 0.0,
        theta_hat: SVector::zeros(),
        error_state: SVector::zeros(),
        lyapunov: None,
    };
    let mut have_pending = false;
    // V(k-1) of the step before (None without a monitor or before step 0).
    let mut v_prev: Option<f64> = None;
    let mut diverged_at = None;
    let mut last_theta: SVector<f64, N> = SVector::from_column_slice(&c.theta0);
    // u(-1) is zero, as the history holds it.
    let mut newest = Newest {
        y: hist.x_n(),
        u: 0.0,
    };
    for k in 0..s.steps {
        let ki = k as i64;
        if k == next_fill {
            if ki + ni >= xd_win.filled {
                xd_win.refill(&s.reference);
            }
            if k % W_BLOCK as u64 == 0 {
                fill_disturbance(&s.disturbance, k, s.steps, &mut w_block);
            }
            // The window needs the next block when `k + n` reaches `filled`
            // (`filled > k + n` after the refill: `end = steps + n`).
            let next_w = (k / W_BLOCK as u64 + 1) * W_BLOCK as u64;
            next_fill = next_w.min((xd_win.filled - ni) as u64);
        }
        let (f0, phi) = model.regressors(s, &hist, newest);
        let input = StepInput {
            x_n: newest.y,
            x_d: xd_win.get(ki + ni - 1),
            x_d_preview: match xd_sine {
                Some(sn) => {
                    let v = sn.at(ki + ni);
                    xd_win.put(ki + ni, v);
                    v
                }
                None => xd_win.get(ki + ni),
            },
            f0,
            phi,
        };
        let rep = ctrl.step_report(&input);
        let u = rep.u;
        // Step k-1 is complete: its dV (with a monitor), and its row if the
        // sink takes it.
        let (v_now, dv) = match &monitor {
            Some(mo) => {
                // On copies: the quadratic forms index their vectors in
                // loops, and an address of the controller's (or the report's)
                // own fields taken there would keep them in memory.
                let (e_state, theta) = (*ctrl.error_state(), rep.theta_hat);
                let v = Some(mo.value(&e_state, &theta)).filter(|v| v.is_finite());
                let dv = if k > 0 { stats.change(v_prev, v) } else { None };
                v_prev = v;
                (v, dv)
            }
            None => (None, None),
        };
        if have_pending {
            emit(&pending, rep.e1, rep.v, dv, sink);
            have_pending = false;
        }
        if !all_finite(u, &rep.theta_hat) {
            diverged_at = Some(k);
            break;
        }
        last_theta = rep.theta_hat;
        let w = w_block[(k % W_BLOCK as u64) as usize];
        let y_next = model.next_output(s, &hist, f0, &phi, u, w);
        let yk = hist.y_recent(ki);
        let xdk = xd_win.get(ki);
        stats.take(k, yk - xdk, xdk);
        if k == next_row {
            next_row = k.saturating_add(s.every);
            let cols = [u, rep.u_ff, rep.u_fb, rep.u_ad, rep.g];
            keep_row(
                &mut pending,
                k,
                xdk,
                yk,
                cols,
                rep.theta_hat,
                *ctrl.error_state(),
                v_now,
            );
            have_pending = true;
        }
        hist.advance(u, y_next);
        newest = Newest { y: y_next, u };
        // `!y_next.is_finite() || |y_next| > divergence_limit` in one test.
        if !(y_next.abs() <= limit) {
            diverged_at = Some(k + n as u64);
            break;
        }
    }
    if diverged_at.is_none() {
        // The last step's update: v(K-1) = e(K-1+n) + K E(K-1), and V(K).
        let kk = s.steps as i64 - 1;
        let e_new = hist.y(kk + ni) - xd(kk + ni);
        let ke = ctrl.pending_feedback().unwrap_or(0.0);
        let report = ctrl.learn(e_new + ke);
        let theta = *ctrl.theta_hat();
        let mut e_next = *ctrl.error_state();
        e_next.as_mut_slice().rotate_left(1);
        e_next[M - 1] = e_new;
        let v_next = monitor
            .as_ref()
            .map(|mo| mo.value(&e_next, &theta))
            .filter(|v| v.is_finite());
        if theta.iter().all(|t| t.is_finite()) {
            last_theta = theta;
        }
        let dv = stats.change(v_prev, v_next);
        if have_pending {
            emit(&pending, report.e1, report.v, dv, sink);
        }
    } else if have_pending {
        emit(&pending, None, None, None, sink);
    }
    let rows = stats.rows.max(1) as f64;
    // (A copy: a reference into `stats` would keep the loop's statistics in
    // memory rather than in registers.)
    let windows = stats.windows;
    let judged = assess(&windows, diverged_at, &OutcomeRules::default());
    Ok(Run {
        summary: Summary {
            behaviour: judged.behaviour,
            tail_rms_error: judged.tail_rms_error,
            growth_rate: judged.growth_rate,
            windows,
            outcome: if diverged_at.is_some() {
                Outcome::Diverged
            } else {
                Outcome::Completed
            },
            steps: stats.rows,
            diverged_at,
            rms_error: (stats.sum_sq / rows).sqrt(),
            max_abs_error: stats.max_abs,
            theta_hat_final: {
                let mut t = sink.theta_buffer();
                t.clear();
                t.extend(last_theta.iter().copied());
                t
            },
            lyapunov_increases: monitor.as_ref().map(|_| stats.increases),
        },
        info: RunInfo {
            d: c.d,
            monitor: monitor.is_some(),
            monitor_note,
            certificate_residual,
        },
    })
}
