//! `discrete` and `continuous` plants: open-loop runs against independent
//! high-accuracy integrations with the same zero-order hold, the
//! integrators' orders, the two-link arm's learning, divergence reasons and
//! refusals of bad input.

use crate::common::no_csv;
use dtfel::plant::ode::{self, OdeFailure, Workspace};
use dtfel::sim::spec::GeneralScenarioSpec;
use dtfel::sim::{GeneralRun, GeneralScenario, GeneralVecTrace, Outcome, run_general};

fn load(text: &str) -> dtfel::Result<GeneralScenario> {
    let spec = GeneralScenarioSpec::from_toml_str(text)?;
    GeneralScenario::from_spec(&spec, &no_csv)
}

fn simulate(text: &str) -> (GeneralRun, GeneralVecTrace) {
    let s = load(text).unwrap();
    let mut t = GeneralVecTrace::default();
    let r = run_general(&s, &mut t).unwrap();
    (r, t)
}

fn field_of(e: dtfel::Error) -> (String, String) {
    match e {
        dtfel::Error::Invalid { field, reason } => (field.to_string(), reason),
        other => panic!("expected a field error, got {other}"),
    }
}

/// An independent reference: classical RK4 written here, on a Rust closure,
/// with `sub` steps per sample and the input held over each sample.
fn reference_solution(
    x0: &[f64],
    dt: f64,
    steps: usize,
    sub: usize,
    u_of_t: impl Fn(f64) -> Vec<f64>,
    f: impl Fn(&[f64], &[f64]) -> Vec<f64>,
    out: impl Fn(&[f64]) -> Vec<f64>,
) -> Vec<Vec<f64>> {
    let mut x = x0.to_vec();
    let mut ys = Vec::with_capacity(steps);
    let h = dt / sub as f64;
    for k in 0..steps {
        ys.push(out(&x));
        let u = u_of_t(k as f64 * dt);
        for _ in 0..sub {
            let add = |a: &[f64], b: &[f64], s: f64| -> Vec<f64> {
                a.iter().zip(b).map(|(p, q)| p + s * q).collect()
            };
            let k1 = f(&x, &u);
            let k2 = f(&add(&x, &k1, h / 2.0), &u);
            let k3 = f(&add(&x, &k2, h / 2.0), &u);
            let k4 = f(&add(&x, &k3, h), &u);
            for i in 0..x.len() {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
    }
    ys
}

const PENDULUM: &str = r#"
name = "pendulum"
steps = 1000
[plant]
kind = "continuous"
dt = 0.01
states = ["th", "w"]
inputs = ["tau"]
outputs = ["th"]
initial = [1.0, 0.0]
params = { ml2 = 0.5, mgl = 4.905, b = 0.1 }
mass = [["1", "0"], ["0", "ml2"]]
rates = ["w", "tau - mgl*sin(th) - b*w"]
INTEGRATOR
[controller]
law = "fixed"
relative_degree = 1
gains = [0.0]
feedforward = "0.3*sin(2*t)"
"#;

fn pendulum_reference() -> Vec<f64> {
    reference_solution(
        &[1.0, 0.0],
        0.01,
        1000,
        2000,
        |t| vec![0.3 * (2.0 * t).sin()],
        |x, u| vec![x[1], (u[0] - 4.905 * x[0].sin() - 0.1 * x[1]) / 0.5],
        |x| vec![x[0]],
    )
    .into_iter()
    .map(|y| y[0])
    .collect()
}

fn worst_relative(trace: &GeneralVecTrace, reference: &[Vec<f64>]) -> f64 {
    let p = reference[0].len();
    let mut worst: f64 = 0.0;
    for i in 0..p {
        let peak = reference.iter().fold(0.0_f64, |m, y| m.max(y[i].abs()));
        for (row, y) in trace.0.iter().zip(reference) {
            worst = worst.max((row.1[i].y - y[i]).abs() / peak);
        }
    }
    worst
}

#[test]
fn open_loop_pendulum_with_mass_matrix_matches_an_independent_integration() {
    let reference: Vec<Vec<f64>> = pendulum_reference().into_iter().map(|y| vec![y]).collect();
    // omega dt / substeps = 3.1 * 0.01 / 10 = 0.003 <= 0.02.
    let (run, rk4) = simulate(&PENDULUM.replace("INTEGRATOR", ""));
    assert_eq!(run.summary.outcome, Outcome::Completed);
    assert_eq!(rk4.0.len(), 1000);
    let e_rk4 = worst_relative(&rk4, &reference);
    assert!(e_rk4 <= 1e-7, "rk4: {e_rk4:e}");
    let (_, dp) = simulate(&PENDULUM.replace(
        "INTEGRATOR",
        r#"integrator = { method = "dopri5", rtol = 1e-11 }"#,
    ));
    let e_dp = worst_relative(&dp, &reference);
    assert!(e_dp <= 1e-9, "dopri5: {e_dp:e}");
}

const ARM_OPEN: &str = r#"
steps = 600
[plant]
kind = "continuous"
dt = 0.005
states = ["q1", "q2", "w1", "w2"]
inputs = ["tau1", "tau2"]
outputs = ["q1", "q2"]
initial = [0.1, -0.2, 0.0, 0.0]
params = { a1 = 3.34, a2 = 0.97, a3 = 1.04, a4 = 0.6 }
let = [["c2", "cos(q2)"], ["s2", "sin(q2)"], ["h", "a3*s2 - a4*c2"]]
mass = [["1", "0", "0", "0"], ["0", "1", "0", "0"],
        ["0", "0", "a1 + 2*a3*c2 + 2*a4*s2", "a2 + a3*c2 + a4*s2"],
        ["0", "0", "a2 + a3*c2 + a4*s2", "a2"]]
rates = ["w1", "w2", "tau1 + h*w2*w1 + h*(w1 + w2)*w2", "tau2 - h*w1*w1"]
INTEGRATOR
[controller]
law = "fixed"
relative_degree = [1, 1]
gains = [[0.0], [0.0]]
feedforward = ["2*sin(2*pi*t)", "0.8*cos(2*pi*t)"]
"#;

fn arm_reference() -> Vec<Vec<f64>> {
    let (a1, a2, a3, a4) = (3.34, 0.97, 1.04, 0.6);
    reference_solution(
        &[0.1, -0.2, 0.0, 0.0],
        0.005,
        600,
        1000,
        |t| {
            let w = 2.0 * std::f64::consts::PI * t;
            vec![2.0 * w.sin(), 0.8 * w.cos()]
        },
        |x, u| {
            let (c2, s2) = (x[1].cos(), x[1].sin());
            let h = a3 * s2 - a4 * c2;
            let (w1, w2) = (x[2], x[3]);
            let m11 = a1 + 2.0 * a3 * c2 + 2.0 * a4 * s2;
            let m12 = a2 + a3 * c2 + a4 * s2;
            let m22 = a2;
            let f1 = u[0] + h * w2 * w1 + h * (w1 + w2) * w2;
            let f2 = u[1] - h * w1 * w1;
            let det = m11 * m22 - m12 * m12;
            vec![
                w1,
                w2,
                (m22 * f1 - m12 * f2) / det,
                (m11 * f2 - m12 * f1) / det,
            ]
        },
        |x| vec![x[0], x[1]],
    )
}

#[test]
fn open_loop_arm_matches_an_independent_integration() {
    let reference = arm_reference();
    let (run, rk4) = simulate(&ARM_OPEN.replace("INTEGRATOR", ""));
    assert_eq!(run.summary.outcome, Outcome::Completed);
    let e_rk4 = worst_relative(&rk4, &reference);
    assert!(e_rk4 <= 1e-7, "rk4: {e_rk4:e}");
    let (_, dp) = simulate(&ARM_OPEN.replace(
        "INTEGRATOR",
        r#"integrator = { method = "dopri5", rtol = 1e-11 }"#,
    ));
    let e_dp = worst_relative(&dp, &reference);
    assert!(e_dp <= 1e-9, "dopri5: {e_dp:e}");
}

fn pendulum_rhs(_t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), OdeFailure> {
    dx[0] = x[1];
    dx[1] = (0.3 - 4.905 * x[0].sin() - 0.1 * x[1]) / 0.5;
    Ok(())
}

/// `y(1)` from `y(0) = [1, 0]` with `n` steps of a method.
fn solve(n: u32, dopri: bool) -> Vec<f64> {
    let mut y = vec![1.0, 0.0];
    let mut w = Workspace::new(2);
    let mut f = pendulum_rhs;
    if dopri {
        let h = 1.0 / n as f64;
        for i in 0..n {
            ode::dopri5_fixed_step(&mut f, i as f64 * h, &mut y, h, &mut w).unwrap();
        }
    } else {
        ode::rk4(&mut f, 0.0, 1.0, n, &mut y, &mut w).unwrap();
    }
    y
}

fn order(dopri: bool, n: u32) -> f64 {
    let exact = solve(4096, false);
    let err = |m: u32| {
        let y = solve(m, dopri);
        ((y[0] - exact[0]).powi(2) + (y[1] - exact[1]).powi(2)).sqrt()
    };
    (err(n) / err(2 * n)).log2()
}

#[test]
fn integrator_convergence_orders_are_four_and_five() {
    // Measured where the error is asymptotic and above rounding.
    let rk4 = order(false, 10);
    assert!((3.8..4.3).contains(&rk4), "rk4 order {rk4}");
    let dp = order(true, 20);
    assert!((4.7..5.5).contains(&dp), "dopri5 order {dp}");
}

#[test]
fn dopri5_lands_on_the_sample_instant_and_adapts() {
    let mut y = vec![1.0, 0.0];
    let mut w = Workspace::new(2);
    let mut f = pendulum_rhs;
    let s = ode::dopri5(&mut f, 0.0, 1.0, 1e-10, 1e-12, &mut y, &mut w).unwrap();
    let exact = solve(4096, false);
    assert!(s.accepted > 5, "{s:?}");
    assert!((y[0] - exact[0]).abs() < 1e-8 && (y[1] - exact[1]).abs() < 1e-8);
}

fn arm_tail_rms(text: &str) -> f64 {
    let (run, t) = simulate(text);
    assert_eq!(run.summary.outcome, Outcome::Completed);
    let tail: Vec<f64> =
        t.0.iter()
            .filter(|r| r.0 >= 1600)
            .map(|r| r.1[0].e.powi(2) + r.1[1].e.powi(2))
            .collect();
    (tail.iter().sum::<f64>() / tail.len() as f64).sqrt()
}

#[test]
fn two_link_arm_learning_beats_fixed_tenfold_over_the_last_two_seconds() {
    let learn = arm_tail_rms(include_str!("../../../../scenarios/two-link-arm.toml"));
    let fixed = arm_tail_rms(include_str!(
        "../../../../scenarios/two-link-arm-fixed.toml"
    ));
    assert!(fixed / learn >= 10.0, "fixed {fixed}, learning {learn}");
}

#[test]
fn singular_mass_matrix_is_divergence_with_its_step_and_reason() {
    let text = PENDULUM
        .replace("INTEGRATOR", "")
        .replace(r#"["0", "ml2"]"#, r#"["0", "ml2*(1 - t)"]"#);
    let (run, trace) = simulate(&text);
    assert_eq!(run.summary.outcome, Outcome::Diverged);
    let k = run.summary.diverged_at.unwrap();
    // M is singular at t = 1 (sample 100): the interval [99 dt, 100 dt) ends there.
    assert_eq!(k, 100, "{:?}", run.summary);
    assert_eq!(trace.0.last().unwrap().0, k - 1);
    assert!(
        run.summary
            .reason
            .as_deref()
            .unwrap()
            .contains("singular mass matrix"),
        "{:?}",
        run.summary.reason
    );
}

#[test]
fn non_finite_state_is_divergence_with_a_reason() {
    let text = PENDULUM
        .replace("INTEGRATOR", "")
        .replace(r#""tau - mgl*sin(th) - b*w""#, r#""tau + log(1.5 - t)""#);
    let (run, _) = simulate(&text);
    assert_eq!(run.summary.outcome, Outcome::Diverged);
    assert!(run.summary.reason.is_some());
    let k = run.summary.diverged_at.unwrap();
    assert!((149..=151).contains(&k), "{k}");
}

#[test]
fn discrete_plant_follows_its_recursion() {
    let text = r#"
steps = 50
[plant]
kind = "discrete"
states = ["a", "b"]
inputs = ["u"]
outputs = ["a"]
initial = [1.0, 0.0]
params = { r = 0.9 }
next = ["r*a - 0.1*b + u", "a"]
[controller]
law = "fixed"
relative_degree = 1
gains = [0.0]
feedforward = "0.01*k"
"#;
    let (_, t) = simulate(text);
    let (mut a, mut b) = (1.0_f64, 0.0_f64);
    for (k, row) in t.0.iter().enumerate() {
        assert_eq!(row.1[0].y, a, "k = {k}");
        assert_eq!(row.3, vec![a, b]);
        let u = 0.01 * k as f64;
        (a, b) = (0.9 * a - 0.1 * b + u, a);
    }
}

fn refused(text: &str) -> (String, String) {
    field_of(load(text).unwrap_err())
}

#[test]
fn bad_general_plants_are_refused_naming_the_field() {
    let base = PENDULUM.replace("INTEGRATOR", "");
    let (f, r) = refused(&base.replace(
        r#"mass = [["1", "0"], ["0", "ml2"]]"#,
        r#"mass = [["1", "0"], ["0"]]"#,
    ));
    assert_eq!(f, "plant.mass", "{r}");
    let (f, r) = refused(&base.replace("tau - mgl*sin(th)", "tau - mgl*sin(phi)"));
    assert!(f.starts_with("plant.rates[1]"), "{f}: {r}");
    assert!(r.contains("unknown name 'phi'"), "{r}");
    let (f, _) = refused(&base.replace(r#"outputs = ["th"]"#, r#"outputs = ["th", "w"]"#));
    assert_eq!(f, "plant.outputs");
    let arm = ARM_OPEN.replace("INTEGRATOR", "");
    let (f, r) = refused(&arm.replace("gains = [[0.0], [0.0]]", "gains = [[0.0]]"));
    assert_eq!(f, "controller.gains", "{r}");
    let (f, r) = refused(&base.replace(r#"law = "fixed""#, r#"law = "composite""#));
    assert_eq!(f, "controller.law");
    assert!(r.contains("normal form"), "{r}");
    // The controller does not know the plant's parameters.
    let (f, r) =
        refused(&base.replace(r#"feedforward = "0.3*sin(2*t)""#, r#"feedforward = "mgl""#));
    assert_eq!(f, "controller.feedforward");
    assert!(r.contains("does not know the plant's params"), "{r}");
    // Outputs may not name inputs.
    let (f, _) = refused(&base.replace(r#"outputs = ["th"]"#, r#"outputs = ["tau"]"#));
    assert_eq!(f, "plant.outputs[0]");
    // A reserved name.
    let (f, _) = refused(&base.replace(r#"states = ["th", "w"]"#, r#"states = ["th", "t"]"#));
    assert_eq!(f, "plant.states");
    // fel needs feedback and a regressor.
    let (f, _) = refused(&base.replace(r#"law = "fixed""#, r#"law = "fel""#));
    assert_eq!(f, "controller.gains");
}

/// Regression: `G = W Gamma W^T` was formed with a transposed product that
/// panicked (or was wrong) whenever `p != N`.
#[test]
fn fel_u_ad_is_alpha_w_gamma_wt_u_fb_with_two_channels() {
    let (run, t) = simulate(include_str!("../../../../scenarios/mimo-discrete.toml"));
    assert_eq!(run.summary.outcome, Outcome::Completed);
    let (alpha, gamma) = (-0.5, 0.05);
    for (k, ch, theta, _) in &t.0 {
        let (y1, y2) = (ch[0].y, ch[1].y);
        let w = [[-y1.sin(), -y2, 0.0], [0.0, 0.0, -y1 * y2]];
        let fb = [ch[0].u_fb, ch[1].u_fb];
        for i in 0..2 {
            let mut ad = 0.0;
            for (j, fbj) in fb.iter().enumerate() {
                let gij: f64 = (0..3).map(|a| w[i][a] * gamma * w[j][a]).sum();
                ad += alpha * gij * fbj;
            }
            assert!(
                (ch[i].u_ad - ad).abs() <= 1e-12 * (1.0 + ad.abs()),
                "k = {k}"
            );
            let _ = theta;
        }
        assert_eq!(fb[0], 0.5 * ch[0].e);
    }
}
