//! `dtfel-core`'s `Controller`, driven by hand on a plant written out here,
//! produces the same `u(k)` sequence as the library's simulator (its trace's
//! `u` column), for every law: the controller that passed simulation is the
//! one that ships. The other trace columns (`theta^`, `u_ff`, `u_fb`, `u_ad`)
//! are compared too.

use dtfel::paper;
use dtfel::sim::laws::Oracle;
use dtfel::sim::spec::{
    DisturbanceSpec, FeedthroughSpec, GammaSpec, ProjectionSpec, ReferenceSpec, ScenarioSpec,
};
use dtfel::sim::{Outcome, OwnedRow, Scenario, VecTrace, run};
use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, Fel, Fixed, InverseModel, Law,
    NormalizedGradient, Safeguards, StepInput,
};
use std::f64::consts::PI;

// ---------------------------------------------------------------------------
// The hand-written loop

/// The named signals of docs/scenario-format.md at one step: `x1..xn`, `y1, y2, ..`, `u1, u2, ..`.
struct Sig {
    x: Vec<f64>,
    y: Vec<f64>,
    u: Vec<f64>,
}

impl Sig {
    fn x(&self, i: usize) -> f64 {
        self.x[i - 1]
    }
    fn y(&self, j: usize) -> f64 {
        self.y[j - 1]
    }
    fn u(&self, j: usize) -> f64 {
        self.u[j - 1]
    }
}

const LAGS: usize = 4;

/// A plant `y(k+n) = f(k) + u(k) + w(k)` and the controller's model, as closures.
struct Case<'a, const N: usize> {
    n: usize,
    steps: usize,
    initial: Vec<f64>,
    xd: &'a dyn Fn(i64) -> f64,
    w: &'a dyn Fn(u64) -> f64,
    /// `f(k) = f0 + theta^T phi_p` of the plant.
    plant: &'a dyn Fn(&Sig) -> f64,
    /// The controller's `(f0, phi)`.
    model: &'a dyn Fn(&Sig) -> (f64, [f64; N]),
    /// Evaluate the model on the desired trajectory (`inverse-model`).
    desired: bool,
}

fn at(v: &[f64], t: i64) -> f64 {
    if t < 0 { 0.0 } else { v[t as usize] }
}

/// Runs the core controller on the case; returns `[u, u_ff, u_fb, u_ad, theta^..]` per step.
fn drive<L: Law<M, N>, const M: usize, const N: usize>(
    ctrl: Controller<L, M, N>,
    case: &Case<'_, N>,
) -> Vec<Vec<f64>> {
    let n = case.n;
    let xd = case.xd;
    // E(0) = [.., e(0), .., e(n-1)]: the older n-1 errors are given, step 0 forms e(n-1).
    let init: Vec<f64> = (0..n - 1).map(|i| case.initial[i] - xd(i as i64)).collect();
    let keep = init.len().min(M - 1);
    let mut ctrl = ctrl
        .with_initial_errors(&init[init.len() - keep..])
        .unwrap();
    let mut y: Vec<f64> = case.initial.clone();
    let mut u: Vec<f64> = Vec::new();
    let mut out = Vec::new();
    for k in 0..case.steps {
        let ki = k as i64;
        let ni = n as i64;
        let actual = Sig {
            x: (1..=n).map(|i| at(&y, ki + i as i64 - 1)).collect(),
            y: (1..=LAGS).map(|j| at(&y, ki - j as i64)).collect(),
            u: (1..=LAGS).map(|j| at(&u, ki - j as i64)).collect(),
        };
        let (f0, phi) = if case.desired {
            let d = Sig {
                x: (1..=n).map(|i| xd(ki + i as i64 - 1)).collect(),
                y: (1..=LAGS).map(|j| xd(ki - j as i64)).collect(),
                u: actual.u.clone(),
            };
            (case.model)(&d)
        } else {
            (case.model)(&actual)
        };
        let input = StepInput {
            x_n: at(&y, ki + ni - 1),
            x_d: xd(ki + ni - 1),
            x_d_preview: xd(ki + ni),
            f0,
            phi: SVector::from(phi),
        };
        let uk = ctrl.step(&input);
        let rep = ctrl.report();
        let mut row = vec![uk, rep.u_ff, rep.u_fb, rep.u_ad];
        row.extend(rep.theta_hat.iter());
        out.push(row);
        let y_next = (case.plant)(&actual) + uk + (case.w)(k as u64);
        u.push(uk);
        assert_eq!(y.len(), k + n);
        y.push(y_next);
    }
    out
}

// ---------------------------------------------------------------------------
// The simulator's side

fn simulate(spec: &ScenarioSpec) -> Vec<OwnedRow> {
    let sc = Scenario::from_spec(spec, &|_, _, _| unreachable!()).expect("valid scenario");
    let mut trace = VecTrace::default();
    let r = run(&sc, &mut trace).expect("run");
    assert_eq!(r.summary.outcome, Outcome::Completed);
    assert_eq!(trace.0.len() as u64, spec.steps);
    trace.0
}

/// Largest relative difference; 0 means bit-for-bit agreement.
fn compare(name: &str, rows: &[OwnedRow], core: &[Vec<f64>]) -> f64 {
    assert_eq!(rows.len(), core.len(), "{name}: lengths");
    let mut worst = 0.0f64;
    for (r, c) in rows.iter().zip(core) {
        let mut sim = vec![r.u, r.u_ff, r.u_fb, r.u_ad];
        sim.extend(&r.theta_hat);
        assert_eq!(sim.len(), c.len(), "{name}: number of estimates");
        let cols = [
            "u",
            "u_ff",
            "u_fb",
            "u_ad",
            "theta_hat_1",
            "theta_hat_2",
            "theta_hat_3",
        ];
        for (col, (a, b)) in cols.iter().zip(sim.iter().zip(c)) {
            let rel = (a - b).abs() / a.abs().max(b.abs()).max(1.0);
            assert!(
                rel <= 1e-12,
                "{name}: k = {}: {col} simulator {a:e}, core {b:e}",
                r.k
            );
            worst = worst.max(rel);
        }
    }
    worst
}

// ---------------------------------------------------------------------------
// S1's plant

const STEPS: usize = 600; // includes the disturbance pulse at 400..450

fn sine(k: i64) -> f64 {
    if k < 0 {
        0.0
    } else {
        (2.0 * PI * k as f64 / 100.0).sin()
    }
}

fn pulse(k: u64) -> f64 {
    if (400..450).contains(&k) { 0.5 } else { 0.0 }
}

fn s1_plant(s: &Sig) -> f64 {
    -0.5 * s.x(1) + 0.1 * s.u(1).sin()
}

fn s1_model(s: &Sig) -> (f64, [f64; 1]) {
    (-0.5 * s.x(1), [s.u(1).sin()])
}

fn s1_case() -> Case<'static, 1> {
    Case {
        n: 1,
        steps: STEPS,
        initial: vec![0.0],
        xd: &sine,
        w: &pulse,
        plant: &s1_plant,
        model: &s1_model,
        desired: false,
    }
}

fn s1_spec(law: &str) -> ScenarioSpec {
    let mut s = paper::s1(law);
    s.steps = STEPS as u64;
    s
}

const GAINS: [f64; 2] = paper::GAINS_FIG3;
const ALPHA: f64 = -1.0;

/// The paper's `d = c (A + I)^-1 b = -G(-1)` for two taps:
/// `G(-1) = (K1 - K2) / (1 - K2 + K1)`.
fn paper_d(k: [f64; 2]) -> f64 {
    -(k[0] - k[1]) / (1.0 - k[1] + k[0])
}

fn gamma1() -> AdaptationGain<1> {
    AdaptationGain::scalar(0.1).unwrap()
}

#[test]
fn fel_agrees() {
    let core = drive(
        Controller::new(GAINS, gamma1(), Fel::new(ALPHA).unwrap()).unwrap(),
        &s1_case(),
    );
    let w = compare("fel", &simulate(&s1_spec("fel")), &core);
    eprintln!("fel: worst relative difference {w:e}");
}

#[test]
fn composite_agrees() {
    assert!((paper_d(GAINS) - 0.25).abs() < 1e-15);
    let law = Composite::new(paper_d(GAINS)).unwrap();
    let core = drive(Controller::new(GAINS, gamma1(), law).unwrap(), &s1_case());
    let w = compare("composite", &simulate(&s1_spec("composite")), &core);
    eprintln!("composite: worst relative difference {w:e}");
}

#[test]
fn composite_aux_agrees() {
    let law = Composite::with_aux(paper_d(GAINS), ALPHA).unwrap();
    let core = drive(Controller::new(GAINS, gamma1(), law).unwrap(), &s1_case());
    let mut spec = s1_spec("composite");
    spec.controller.aux = Some(true);
    let w = compare("composite+aux", &simulate(&spec), &core);
    eprintln!("composite+aux: worst relative difference {w:e}");
}

#[test]
fn normalized_gradient_agrees() {
    for mu in [None, Some(1.5)] {
        let law = NormalizedGradient::new(mu.unwrap_or(0.5)).unwrap();
        let core = drive(Controller::new(GAINS, gamma1(), law).unwrap(), &s1_case());
        let mut spec = s1_spec("normalized-gradient");
        spec.controller.mu = mu;
        let w = compare("normalized-gradient", &simulate(&spec), &core);
        eprintln!("normalized-gradient mu {mu:?}: worst relative difference {w:e}");
    }
}

#[test]
fn fixed_agrees() {
    let ctrl = Controller::new(GAINS, gamma1(), Fixed)
        .unwrap()
        .with_theta0([0.05])
        .unwrap();
    let core = drive(ctrl, &s1_case());
    let mut spec = s1_spec("fixed");
    spec.controller.theta0 = Some(vec![0.05]);
    let rows = simulate(&spec);
    assert!(rows.iter().all(|r| r.theta_hat == [0.05]));
    let w = compare("fixed", &rows, &core);
    eprintln!("fixed: worst relative difference {w:e}");
}

#[test]
fn augmented_fel_agrees() {
    let law = AugmentedFel::new(0.5).unwrap();
    let core = drive(Controller::new(GAINS, gamma1(), law).unwrap(), &s1_case());
    let w = compare("augmented-fel", &simulate(&s1_spec("augmented-fel")), &core);
    eprintln!("augmented-fel: worst relative difference {w:e}");
}

#[test]
fn oracle_agrees() {
    // d = d* + 0.1 from the library's analysis (the oracle lives in the library too).
    let d = dtfel::gains::ErrorModel::new(&GAINS)
        .unwrap()
        .feedthrough(dtfel::gains::Feedthrough::Spr { margin: 0.1 })
        .unwrap();
    let law = Oracle::<1>::new(ALPHA, d, SVector::from([0.1]));
    let core = drive(Controller::new(GAINS, gamma1(), law).unwrap(), &s1_case());
    let mut spec = s1_spec("oracle");
    spec.controller.d = Some(FeedthroughSpec::Name(
        dtfel::sim::spec::FeedthroughName::Spr,
    ));
    let w = compare("oracle", &simulate(&spec), &core);
    eprintln!("oracle: worst relative difference {w:e}");
}

#[test]
fn safeguards_agree() {
    let sg = Safeguards::<1>::new()
        .with_normalization(true)
        .with_leakage(0.01)
        .unwrap()
        .with_projection([-0.05], [0.08])
        .unwrap()
        .with_dead_zone(1e-3)
        .unwrap()
        .with_saturation(-1.2, 1.1)
        .unwrap();
    let law = Composite::new(paper_d(GAINS)).unwrap();
    let ctrl = Controller::new(GAINS, AdaptationGain::scalar(2.0).unwrap(), law)
        .unwrap()
        .with_safeguards(sg)
        .unwrap();
    let core = drive(ctrl, &s1_case());
    let mut spec = s1_spec("composite");
    spec.controller.gamma = Some(GammaSpec::Scalar(2.0));
    spec.controller.normalize = Some(true);
    spec.controller.leakage = Some(0.01);
    spec.controller.projection = Some(ProjectionSpec {
        min: vec![-0.05],
        max: vec![0.08],
    });
    spec.controller.dead_zone = Some(1e-3);
    spec.controller.u_limits = Some(vec![-1.2, 1.1]);
    let rows = simulate(&spec);
    // The safeguards act: u saturates, theta^ meets the projection bound.
    assert!(
        rows.iter().any(|r| r.u == 1.1 || r.u == -1.2),
        "u never saturated"
    );
    assert!(rows.iter().all(|r| r.u <= 1.1 && r.u >= -1.2));
    assert!(
        rows.iter()
            .all(|r| r.theta_hat[0] <= 0.08 && r.theta_hat[0] >= -0.05)
    );
    let w = compare("composite with safeguards", &rows, &core);
    eprintln!("safeguards: worst relative difference {w:e}");
}

// ---------------------------------------------------------------------------
// inverse-model: the model evaluated on the desired trajectory

fn im_plant(s: &Sig) -> f64 {
    -0.5 * s.x(1) + 0.3 * s.x(1).sin() + 0.05 * s.u(1)
}

fn im_model(s: &Sig) -> (f64, [f64; 2]) {
    (-0.5 * s.x(1), [s.x(1).sin(), s.u(1)])
}

#[test]
fn inverse_model_agrees() {
    let case = Case {
        n: 1,
        steps: STEPS,
        initial: vec![0.2],
        xd: &sine,
        w: &pulse,
        plant: &im_plant,
        model: &im_model,
        desired: true,
    };
    let ctrl = Controller::new(
        [0.3, 0.6],
        AdaptationGain::diagonal([0.2, 0.1]).unwrap(),
        InverseModel::new(),
    )
    .unwrap();
    let core = drive(ctrl, &case);
    let mut spec = s1_spec("inverse-model");
    spec.plant.basis = vec!["sin(x1)".into(), "u1".into()];
    spec.plant.theta = vec![0.3, 0.05];
    spec.plant.initial = Some(vec![0.2]);
    spec.controller.gains = vec![0.3, 0.6];
    spec.controller.gamma = Some(GammaSpec::Diagonal(vec![0.2, 0.1]));
    let rows = simulate(&spec);
    let w = compare("inverse-model", &rows, &core);
    eprintln!("inverse-model: worst relative difference {w:e}");
    // u_ff uses x_d, not y: at k = 0, y(0) = 0.2 but x_d(0) = 0, so f0_d = 0
    // and phi_d = [sin 0, u(-1)] = 0.
    assert_eq!(rows[0].u_ff, 0.0);
}

// ---------------------------------------------------------------------------
// A second-order plant (n = 2, m = 3), square reference, initial state

fn square(k: i64) -> f64 {
    if k < 0 {
        return 0.0;
    }
    let frac = (k as f64 / 200.0).fract();
    if frac < 0.5 { 0.8 } else { -0.8 }
}

fn none(_: u64) -> f64 {
    0.0
}

fn o2_plant(s: &Sig) -> f64 {
    0.2 * s.x(2) - 0.1 * s.x(1) + 0.3 * s.x(2).sin()
        - 0.2 * (s.x(1) * s.x(2) / (1.0 + s.x(1) * s.x(1)))
        + 0.05 * s.y(1)
}

fn o2_model(s: &Sig) -> (f64, [f64; 2]) {
    (
        0.2 * s.x(2) - 0.1 * s.x(1) + 0.05 * s.y(1),
        [s.x(2).sin(), s.x(1) * s.x(2) / (1.0 + s.x(1) * s.x(1))],
    )
}

fn o2_spec(law: &str) -> ScenarioSpec {
    let mut s = paper::s1(law);
    s.steps = 500;
    s.plant.order = 2;
    s.plant.known = Some("0.2*x2 - 0.1*x1 + 0.05*y1".into());
    s.plant.basis = vec!["sin(x2)".into(), "x1*x2/(1 + x1^2)".into()];
    s.plant.theta = vec![0.3, -0.2];
    s.plant.initial = Some(vec![0.1, -0.3]);
    s.reference = Some(ReferenceSpec::Square {
        amplitude: 0.8,
        period: 200.0,
        offset: 0.0,
    });
    s.disturbance = Some(DisturbanceSpec::None {});
    s.controller.gains = vec![0.05, 0.2, 0.5];
    s.controller.gamma = Some(GammaSpec::Full(vec![vec![0.3, 0.05], vec![0.05, 0.2]]));
    s.controller.d = Some(FeedthroughSpec::Value(0.4));
    s
}

fn o2_case() -> Case<'static, 2> {
    Case {
        n: 2,
        steps: 500,
        initial: vec![0.1, -0.3],
        xd: &square,
        w: &none,
        plant: &o2_plant,
        model: &o2_model,
        desired: false,
    }
}

fn gamma2() -> AdaptationGain<2> {
    AdaptationGain::full(dtfel_core::nalgebra::SMatrix::<f64, 2, 2>::new(
        0.3, 0.05, 0.05, 0.2,
    ))
    .unwrap()
}

#[test]
fn second_order_plant_agrees() {
    let g = [0.05, 0.2, 0.5];
    let core = drive(
        Controller::new(g, gamma2(), NormalizedGradient::new(0.5).unwrap()).unwrap(),
        &o2_case(),
    );
    let w = compare(
        "order 2, normalized-gradient",
        &simulate(&o2_spec("normalized-gradient")),
        &core,
    );
    eprintln!("order 2 normalized-gradient: {w:e}");
    let core = drive(
        Controller::new(g, gamma2(), Composite::new(0.4).unwrap()).unwrap(),
        &o2_case(),
    );
    let w = compare(
        "order 2, composite",
        &simulate(&o2_spec("composite")),
        &core,
    );
    eprintln!("order 2 composite: {w:e}");
    let core = drive(
        Controller::new(g, gamma2(), Fel::new(-0.7).unwrap()).unwrap(),
        &o2_case(),
    );
    let mut spec = o2_spec("fel");
    spec.controller.alpha = Some(-0.7);
    let w = compare("order 2, fel", &simulate(&spec), &core);
    eprintln!("order 2 fel: {w:e}");
}
