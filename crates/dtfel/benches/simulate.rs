//! Simulation benchmarks (issue 3, 5): steps per second of `dtfel::sim::run`
//! on the paper's S1 (docs/theory.md, section 8) with a `NoTrace` sink, beside baselines of the
//! same run:
//!
//! - `plain`: a hand-written Rust loop of the same plant and law (no
//!   expressions, no `dtfel-core`, no general driver): the floor;
//! - `core+hand plant`: the `dtfel-core` controller step with `f0`, `phi` and
//!   the plant written in Rust (what an embedded loop costs);
//! - `run`: the library's driver (expressions, history, summary, monitor set-up).
//!
//! `expr_eval/*` times one expression evaluation against the same formula in Rust.
//!
//! Each at 1000 steps (the scenario as the paper runs it, fixed set-up cost
//! included) and `run` also at 10^5 steps (the per-step rate alone).
//! Throughput is in steps ("elements") per second.
//!
//! Run: `cargo bench -p dtfel --bench simulate -- --warm-up-time 1 --measurement-time 3`.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use dtfel::paper;
use dtfel::plant::{Expr, History, Signals};
use dtfel::sim::{NoTrace, Scenario, run};
use dtfel_core::nalgebra::SVector;
use dtfel_core::{AdaptationGain, Composite, Controller, Fel, Law, StepInput};
use std::f64::consts::PI;
use std::hint::black_box;

/// S1's constants (docs/theory.md, section 8).
const K1: f64 = 0.8;
const K2: f64 = 1.0;
const GAMMA: f64 = 0.1;
const ALPHA: f64 = -1.0;
/// `d = c (A + I)^-1 b` for gains `[0.8, 1.0]`.
const D_PAPER: f64 = 0.25;

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Fel,
    Composite,
}

/// What the loops return to compare with `run`'s summary.
#[derive(Debug, Clone, Copy)]
struct Out {
    theta: f64,
    rms: f64,
    max_abs: f64,
}

#[inline(always)]
fn xd(k: u64) -> f64 {
    (2.0 * PI * k as f64 / 100.0).sin()
}

#[inline(always)]
fn w(k: u64) -> f64 {
    if (400..450).contains(&k) { 0.5 } else { 0.0 }
}

/// S1 by hand: `y(k+1) = -0.5 y(k) + 0.1 sin(u(k-1)) + u(k) + w(k)`, the
/// controller with known part `-0.5 y(k)`, basis `sin(u(k-1))`, gains
/// `[0.8, 1.0]` on `[e(k-1), e(k)]`, `Gamma = 0.1`, `alpha = -1`, `d = 0.25`.
#[inline(never)]
fn plain(kind: Kind, steps: u64) -> Out {
    let (mut y, mut u_prev, mut e_prev, mut theta) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let (mut phi_prev, mut ke_prev) = (0.0f64, 0.0f64);
    let (mut sum_sq, mut max_abs) = (0.0f64, 0.0f64);
    let mut xd_next = xd(0);
    for k in 0..steps {
        let xd_k = xd_next;
        xd_next = xd(k + 1);
        let e = y - xd_k;
        if k > 0 {
            // The update for k-1, now that v(k-1) = e(k) + K E(k-1) is known.
            let e1 = match kind {
                Kind::Fel => ke_prev,
                Kind::Composite => ke_prev + D_PAPER * (e + ke_prev),
            };
            theta += GAMMA * phi_prev * e1;
        }
        let ke = K1 * e_prev + K2 * e;
        let phi = u_prev.sin();
        let f0 = -0.5 * y;
        let u_ad = match kind {
            Kind::Fel => ALPHA * (phi * GAMMA * phi) * ke,
            Kind::Composite => 0.0,
        };
        let u = xd_next - f0 - phi * theta - ke + u_ad;
        let y_next = -0.5 * y + 0.1 * phi + u + w(k);
        sum_sq += e * e;
        max_abs = max_abs.max(e.abs());
        if !u.is_finite() || !y_next.is_finite() || y_next.abs() > 1e6 {
            break;
        }
        (y, u_prev, e_prev, phi_prev, ke_prev) = (y_next, u, e, phi, ke);
    }
    // The last step's update, as `run` does it.
    let e_new = y - xd(steps);
    let e1 = match kind {
        Kind::Fel => ke_prev,
        Kind::Composite => ke_prev + D_PAPER * (e_new + ke_prev),
    };
    theta += GAMMA * phi_prev * e1;
    Out {
        theta,
        rms: (sum_sq / steps as f64).sqrt(),
        max_abs,
    }
}

/// S1 with the `dtfel-core` controller and the plant, `f0` and `phi` in Rust.
#[inline(never)]
fn with_core<L: Law<2, 1>>(ctl: &mut Controller<L, 2, 1>, steps: u64) -> Out {
    ctl.reset();
    let (mut y, mut u_prev) = (0.0f64, 0.0f64);
    let (mut sum_sq, mut max_abs) = (0.0f64, 0.0f64);
    let mut xd_next = xd(0);
    for k in 0..steps {
        let xd_k = xd_next;
        xd_next = xd(k + 1);
        let phi = u_prev.sin();
        let u = ctl.step(&StepInput {
            x_n: y,
            x_d: xd_k,
            x_d_preview: xd_next,
            f0: -0.5 * y,
            phi: SVector::from([phi]),
        });
        let e = y - xd_k;
        sum_sq += e * e;
        max_abs = max_abs.max(e.abs());
        let y_next = -0.5 * y + 0.1 * phi + u + w(k);
        if !u.is_finite() || !y_next.is_finite() || y_next.abs() > 1e6 {
            break;
        }
        (y, u_prev) = (y_next, u);
    }
    let e_new = y - xd(steps);
    let ke = ctl.pending_feedback().unwrap_or(0.0);
    ctl.learn(e_new + ke);
    Out {
        theta: ctl.theta_hat()[0],
        rms: (sum_sq / steps as f64).sqrt(),
        max_abs,
    }
}

fn scenario(law: &str, steps: u64) -> Scenario {
    let mut spec = paper::s1(law);
    spec.steps = steps;
    Scenario::from_spec(&spec, &|_, _, _| unreachable!()).expect("S1 is valid")
}

/// Setup check (not a timing assertion): the baselines simulate the same thing.
fn check_same(what: &str, a: Out, s: &Scenario) {
    let r = run(s, &mut NoTrace).expect("S1 runs");
    let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * (1.0 + y.abs());
    assert!(
        close(a.theta, r.summary.theta_hat_final[0])
            && close(a.rms, r.summary.rms_error)
            && close(a.max_abs, r.summary.max_abs_error),
        "{what}: baseline {a:?} differs from run: theta {:?}, rms {}, max {}",
        r.summary.theta_hat_final,
        r.summary.rms_error,
        r.summary.max_abs_error
    );
}

fn bench_law<L: Law<2, 1>>(c: &mut Criterion, law: &str, kind: Kind, mut ctl: Controller<L, 2, 1>) {
    let mut g = c.benchmark_group(format!("simulate_s1/{law}"));
    for steps in [1000u64, 100_000] {
        let s = scenario(law, steps);
        check_same(&format!("{law} plain"), plain(kind, steps), &s);
        check_same(&format!("{law} core"), with_core(&mut ctl, steps), &s);
        g.throughput(Throughput::Elements(steps));
        let id = |what: &str| BenchmarkId::new(what, format!("{steps} steps"));
        if steps == 1000 {
            g.bench_function(id("plain"), |b| {
                b.iter(|| black_box(plain(kind, black_box(steps))))
            });
            g.bench_function(id("core+hand plant"), |b| {
                b.iter(|| black_box(with_core(&mut ctl, black_box(steps))))
            });
        }
        g.bench_function(id("run"), |b| {
            b.iter(|| black_box(run(black_box(&s), &mut NoTrace).unwrap().summary.rms_error))
        });
    }
    g.finish();
}

fn simulate(c: &mut Criterion) {
    let gamma = || AdaptationGain::scalar(GAMMA).unwrap();
    bench_law(
        c,
        "composite",
        Kind::Composite,
        Controller::new([K1, K2], gamma(), Composite::new(D_PAPER).unwrap()).unwrap(),
    );
    bench_law(
        c,
        "fel",
        Kind::Fel,
        Controller::new([K1, K2], gamma(), Fel::new(ALPHA).unwrap()).unwrap(),
    );
}

/// One expression evaluation (`Expr::eval`, our compiled program) against the
/// same formula in Rust and against exmex (the evaluator used before).
fn expressions(c: &mut Criterion) {
    let mut h = History::new(1, 1, 2, &[0.0]);
    for k in 0..5 {
        h.advance(0.3 + 0.1 * k as f64, -0.2 * k as f64);
    }
    let mut g = c.benchmark_group("expr_eval");
    for (text, rust) in [
        (
            "sin(u1)",
            (|h: &History| h.u_past(1).sin()) as fn(&History) -> f64,
        ),
        ("-0.5*x1", |h: &History| -0.5 * h.x(1)),
    ] {
        let e = Expr::compile("bench", text, 1).expect("valid expression");
        assert_eq!(e.eval(&h), rust(&h), "{text}");
        g.bench_function(BenchmarkId::new("compiled", text), |b| {
            b.iter(|| black_box(e.eval(black_box(&h))))
        });
        // exmex on the same values (its variables passed as a slice).
        let flat =
            <exmex::FlatEx<f64> as exmex::Express<f64>>::parse(text).expect("exmex parses it");
        let vals = [if text.contains('u') {
            h.u_past(1)
        } else {
            h.x(1)
        }];
        assert_eq!(exmex::Express::eval(&flat, &vals).ok(), Some(rust(&h)));
        g.bench_function(BenchmarkId::new("exmex", text), |b| {
            b.iter(|| black_box(exmex::Express::eval(&flat, black_box(&vals))))
        });
        g.bench_function(BenchmarkId::new("rust", text), |b| {
            b.iter(|| black_box(rust(black_box(&h))))
        });
    }
    g.finish();
}

criterion_group!(benches, simulate, expressions);
criterion_main!(benches);
