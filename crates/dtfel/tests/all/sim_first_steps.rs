//! Each law against its first steps worked out from docs/theory.md's formulas, on a
//! small scenario: `n = 1`, `y(k+1) = a y(k) + theta sin(u(k-1)) + u(k) + w`,
//! a sine reference with phase and offset (so `x_d(0) != 0`), `y(0) != 0`,
//! `theta^(0) != 0`.
//!
//! The trace row `k` holds `x_d(k)`, `y(k)`, `e(k)`, `u(k)`, `u_ff(k)`,
//! `u_fb(k)`, `u_ad(k)`, `theta^(k)` (the estimate that produced `u(k)`), and
//! `e1(k)`, `v(k)`: the ones used for `theta^(k+1)`.

use dtfel::sim::spec::{
    ControllerSpec, DisturbanceSpec, FeedthroughSpec, GammaSpec, PlantSpec, ReferenceSpec,
    ScenarioSpec,
};
use dtfel::sim::{Outcome, OwnedRow, Scenario, VecTrace, run};
use std::f64::consts::PI;

const A: f64 = 0.6; // y(k+1) = A y(k) + THETA sin(u(k-1)) + u(k) + W
const THETA: f64 = 0.4;
const W: f64 = 0.05;
const Y0: f64 = 0.3;
const K: [f64; 2] = [0.25, 0.7]; // K1 (oldest) .. K2
const GAMMA: f64 = 0.5;
const ALPHA: f64 = -1.0;
const D: f64 = 0.35;
const MU: f64 = 0.8;
const THETA0: f64 = 0.15;
const STEPS: usize = 6;

fn xd(k: i64) -> f64 {
    if k < 0 {
        return 0.0;
    }
    0.1 + 1.5 * (2.0 * PI * k as f64 / 8.0 + 0.5).sin()
}

fn spec(law: &str) -> ScenarioSpec {
    ScenarioSpec {
        name: Some("first-steps".into()),
        steps: STEPS as u64,
        divergence_limit: None,
        plant: PlantSpec {
            kind: None,
            order: 1,
            known: Some(format!("{A}*x1")),
            basis: vec!["sin(u1)".into()],
            theta: vec![THETA],
            initial: Some(vec![Y0]),
        },
        reference: Some(ReferenceSpec::Sine {
            amplitude: 1.5,
            period: 8.0,
            phase: 0.5,
            offset: 0.1,
        }),
        disturbance: Some(DisturbanceSpec::Constant { amplitude: W }),
        controller: ControllerSpec {
            law: dtfel::sim::spec::LawName::from_name(law).unwrap(),
            gains: K.to_vec(),
            d: Some(FeedthroughSpec::Value(D)),
            // Only the laws with a u_ad term take alpha (it is refused elsewhere).
            alpha: matches!(law, "fel" | "oracle").then_some(ALPHA),
            gamma: Some(GammaSpec::Scalar(GAMMA)),
            mu: None,
            spr_margin: None,
            aux: None,
            basis: None,
            known: None,
            theta0: Some(vec![THETA0]),
            normalize: None,
            leakage: None,
            projection: None,
            dead_zone: None,
            u_limits: None,
        },
        output: None,
    }
}

fn simulate(spec: &ScenarioSpec) -> Vec<OwnedRow> {
    let sc = Scenario::from_spec(spec, &|_, _, _| unreachable!()).expect("valid scenario");
    let mut trace = VecTrace::default();
    let r = run(&sc, &mut trace).expect("run");
    assert_eq!(r.summary.outcome, Outcome::Completed);
    assert_eq!(r.info.d, Some(D));
    trace.0
}

#[derive(Clone, Copy, PartialEq, Eq, Debug)]
enum Law {
    Fel,
    Composite,
    CompositeAux,
    Oracle,
    NormalizedGradient,
    InverseModel,
    AugmentedFel,
    Fixed,
}

/// One expected row.
#[derive(Debug, Default, Clone)]
struct Row {
    xd: f64,
    y: f64,
    e: f64,
    u: f64,
    u_ff: f64,
    u_fb: f64,
    u_ad: f64,
    e1: Option<f64>,
    v: Option<f64>,
    theta_hat: f64,
}

/// docs/theory.md, step by step, scalar arithmetic, nothing shared with the code under test.
fn hand(law: Law) -> Vec<Row> {
    let mut rows: Vec<Row> = Vec::new();
    let mut y = vec![Y0]; // y(0), y(1), ..
    let mut u: Vec<f64> = Vec::new(); // u(0), u(1), ..
    let mut theta = THETA0; // theta^(k)
    let mut e_prev = 0.0; // e(k-1); errors before time 0 are zero
    let mut e1_prev = 0.0; // e1(k-1) for composite + aux (e1(-1) = 0)
    // augmented-fel filter states (start at zero): X(k) for phi, Z(k) for phi theta^.
    let (mut x_f, mut z_f) = ([0.0f64; 2], [0.0f64; 2]);
    for k in 0..STEPS {
        let ki = k as i64;
        let ek = y[k] - xd(ki);
        // E(k) = [e(k-1), e(k)], K1 on the older sample.
        let ke = K[0] * e_prev + K[1] * ek;
        let u1 = if k == 0 { 0.0 } else { u[k - 1] };
        let phi = u1.sin();
        // inverse-model: f0 on the desired trajectory, x1 -> x_d(k); u1 stays actual.
        let f0 = if law == Law::InverseModel {
            A * xd(ki)
        } else {
            A * y[k]
        };
        let g = phi * GAMMA * phi;
        let u_ff = -f0 - phi * theta;
        // The oracle's e1(k) = (K E - d phi theta~) / (1 - alpha d g) is known at k.
        let e1_oracle = (ke - D * phi * (theta - THETA)) / (1.0 - ALPHA * D * g);
        // augmented-fel: psi = K X(k), zeta = K Z(k), eps = K E - psi theta^ + zeta.
        let psi = K[0] * x_f[0] + K[1] * x_f[1];
        let zeta = K[0] * z_f[0] + K[1] * z_f[1];
        let eps = ke - psi * theta + zeta;
        let u_ad = match law {
            Law::Fel => ALPHA * g * ke,
            Law::CompositeAux => ALPHA * g * e1_prev,
            Law::Oracle => ALPHA * g * e1_oracle,
            _ => 0.0,
        };
        let uk = xd(ki + 1) + u_ff - ke + u_ad;
        u.push(uk);
        y.push(A * y[k] + THETA * u1.sin() + uk + W);
        // At k+1: v(k) = e(k+1) + K E(k).
        let v = (y[k + 1] - xd(ki + 1)) + ke;
        let (e1, vcol, next) = match law {
            Law::Fel => (Some(ke), None, theta + GAMMA * phi * ke),
            Law::InverseModel => (Some(ke), None, theta + GAMMA * phi * ke),
            Law::Composite | Law::CompositeAux => {
                let e1 = ke + D * v;
                (Some(e1), Some(v), theta + GAMMA * phi * e1)
            }
            Law::Oracle => (Some(e1_oracle), Some(v), theta + GAMMA * phi * e1_oracle),
            Law::NormalizedGradient => (None, Some(v), theta + MU * phi * v / (1.0 + phi * phi)),
            Law::AugmentedFel => (
                Some(eps),
                None,
                theta + MU * GAMMA * psi * eps / (1.0 + psi * GAMMA * psi),
            ),
            Law::Fixed => (None, None, theta),
        };
        rows.push(Row {
            xd: xd(ki),
            y: y[k],
            e: ek,
            u: uk,
            u_ff,
            u_fb: ke,
            u_ad,
            e1,
            v: vcol,
            theta_hat: theta,
        });
        if let Some(e1) = e1 {
            e1_prev = e1;
        }
        // X(k+1) = A_c X(k) + b phi(k): shift, last entry = phi - K X(k).
        x_f = [x_f[1], phi - psi];
        z_f = [z_f[1], phi * theta - zeta];
        theta = next;
        e_prev = ek;
    }
    rows
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-13 * a.abs().max(b.abs()).max(1.0)
}

fn check(law: Law, name: &str, spec: ScenarioSpec) {
    let want = hand(law);
    let got = simulate(&spec);
    assert_eq!(got.len(), want.len(), "{name}");
    for (g, w) in got.iter().zip(&want) {
        let k = g.k;
        let pairs = [
            ("xd", g.xd, w.xd),
            ("y", g.y, w.y),
            ("e", g.e, w.e),
            ("u", g.u, w.u),
            ("u_ff", g.u_ff, w.u_ff),
            ("u_fb", g.u_fb, w.u_fb),
            ("u_ad", g.u_ad, w.u_ad),
            ("theta_hat_1", g.theta_hat[0], w.theta_hat),
        ];
        for (col, a, b) in pairs {
            assert!(close(a, b), "{name}, k = {k}: {col} = {a:e}, by hand {b:e}");
        }
        for (col, a, b) in [("e1", g.e1, w.e1), ("v", g.v, w.v)] {
            match (a, b) {
                (Some(a), Some(b)) => {
                    assert!(close(a, b), "{name}, k = {k}: {col} = {a:e}, by hand {b:e}")
                }
                (None, None) => {}
                _ => panic!("{name}, k = {k}: {col} = {a:?}, by hand {b:?}"),
            }
        }
    }
    // The steps are not trivial: the estimate moved (except for fixed), u_ad acts where it should.
    let moved = want.iter().any(|r| r.theta_hat != THETA0);
    assert_eq!(moved, law != Law::Fixed, "{name}: theta^ moved = {moved}");
}

#[test]
fn fel() {
    check(Law::Fel, "fel", spec("fel"));
    assert!(hand(Law::Fel).iter().any(|r| r.u_ad != 0.0));
}

#[test]
fn composite() {
    check(Law::Composite, "composite", spec("composite"));
}

#[test]
fn composite_aux() {
    let mut s = spec("composite");
    s.controller.aux = Some(true);
    check(Law::CompositeAux, "composite + aux", s);
    assert!(hand(Law::CompositeAux).iter().any(|r| r.u_ad != 0.0));
}

#[test]
fn oracle() {
    check(Law::Oracle, "oracle", spec("oracle"));
}

#[test]
fn normalized_gradient() {
    let mut s = spec("normalized-gradient");
    s.controller.mu = Some(MU);
    check(Law::NormalizedGradient, "normalized-gradient", s);
}

#[test]
fn inverse_model() {
    check(Law::InverseModel, "inverse-model", spec("inverse-model"));
    // f0 is evaluated on x_d, not y: at k = 0, u_ff = -A x_d(0) (phi(0) = sin 0 = 0).
    let rows = simulate(&spec("inverse-model"));
    assert!(close(rows[0].u_ff, -A * xd(0)));
    assert!(!close(rows[0].u_ff, -A * Y0));
}

#[test]
fn augmented_fel() {
    let mut s = spec("augmented-fel");
    s.controller.mu = Some(MU);
    check(Law::AugmentedFel, "augmented-fel", s);
}

#[test]
fn fixed() {
    check(Law::Fixed, "fixed", spec("fixed"));
}

/// Step 0 written out in full: `E(0) = [0, e(0)]`, `phi(0) = sin(u(-1)) = 0`,
/// so `u(0) = x_d(1) - A y(0) - K2 e(0)` for every law.
#[test]
fn step_zero_by_hand() {
    let e0 = Y0 - xd(0);
    let u0 = xd(1) - A * Y0 - K[1] * e0;
    for law in ["fel", "composite", "oracle", "fixed"] {
        let rows = simulate(&spec(law));
        assert!(
            close(rows[0].u, u0),
            "{law}: u(0) = {}, by hand {u0}",
            rows[0].u
        );
        assert!(close(rows[0].u_fb, K[1] * e0));
        assert_eq!(rows[0].u_ad, 0.0);
        assert_eq!(rows[0].theta_hat, [THETA0]);
        // y(1) = A y(0) + THETA sin(0) + u(0) + W.
        assert!(close(rows[1].y, A * Y0 + u0 + W));
    }
}
