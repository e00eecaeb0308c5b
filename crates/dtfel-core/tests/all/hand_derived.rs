//! Each law against the first steps of a small scenario, worked out by hand.
//!
//! Scenario (open loop: the inputs are fixed, not a plant's response):
//! `M = 2`, `N = 2`, gains `K = [K1, K2] = [0.5, 0.25]`, `Gamma = 0.5 I`.
//!
//! | k | x_n | x_d | x_d(k+1) | f0   | phi        | e(k) |
//! |---|-----|-----|----------|------|------------|------|
//! | 0 | 1.0 | 0.0 | 0.5      | 0.25 | [1, 2]     | 1.0  |
//! | 1 | 0.5 | 0.5 | 1.0      | -0.5 | [0.5, -1]  | 0.0  |
//! | 2 | 2.0 | 1.0 | 0.0      | 0.0  | [2, 1]     | 1.0  |
//! | 3 | 0.0 | 0.5 | 0.25     | 1.0  | [-1, 0.5]  | -0.5 |
//! | 4 | 0.0 | 0.0 | 0.0      | 0.0  | [1, 1]     | 0.0  |
//!
//! By hand: `E(0) = [0, 1]`, `K E(0) = 0.25`; `E(1) = [1, 0]`, `K E(1) = 0.5`;
//! `E(2) = [0, 1]`, `K E(2) = 0.25`; `E(3) = [1, -0.5]`, `K E(3) = 0.375`;
//! `v(0) = e(1) + K E(0) = 0.25`, `v(1) = 1.5`, `v(2) = -0.25`;
//! `g = 0.5 |phi|^2`: `g(0) = 2.5`, `g(1) = 0.625`, `g(2) = 2.5`, `g(3) = 0.625`.

use approx::assert_abs_diff_eq;
use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, Fel, Fixed, InverseModel, Law,
    NormalizedGradient, StepInput,
};

const TOL: f64 = 1e-12;

fn inputs() -> [StepInput<2>; 5] {
    let i = |x_n, x_d, x_d_preview, f0, p: [f64; 2]| StepInput {
        x_n,
        x_d,
        x_d_preview,
        f0,
        phi: SVector::from(p),
    };
    [
        i(1.0, 0.0, 0.5, 0.25, [1.0, 2.0]),
        i(0.5, 0.5, 1.0, -0.5, [0.5, -1.0]),
        i(2.0, 1.0, 0.0, 0.0, [2.0, 1.0]),
        i(0.0, 0.5, 0.25, 1.0, [-1.0, 0.5]),
        i(0.0, 0.0, 0.0, 0.0, [1.0, 1.0]),
    ]
}

fn controller<L: Law<2, 2>>(law: L) -> Controller<L, 2, 2> {
    Controller::new([0.5, 0.25], AdaptationGain::scalar(0.5).unwrap(), law).unwrap()
}

/// Run the first `u.len()` steps and compare `u(k)` and `theta^(k)`.
fn check<L: Law<2, 2>>(ctl: &mut Controller<L, 2, 2>, u: &[f64], theta: &[[f64; 2]]) {
    let inp = inputs();
    for k in 0..u.len() {
        let got = ctl.step(&inp[k]);
        let r = ctl.report();
        assert_eq!(r.k, k as u64);
        assert_abs_diff_eq!(r.theta_hat[0], theta[k][0], epsilon = TOL);
        assert_abs_diff_eq!(r.theta_hat[1], theta[k][1], epsilon = TOL);
        assert_abs_diff_eq!(got, u[k], epsilon = TOL);
        assert_eq!(got, r.u);
    }
}

const KE: [f64; 4] = [0.25, 0.5, 0.25, 0.375];
const G: [f64; 4] = [2.5, 0.625, 2.5, 0.625];

#[test]
fn fel() {
    // alpha = -1. theta^(k+1) = theta^(k) + 0.5 phi(k) K E(k).
    // u0 = 0.5 - 0.25 - 0 - 0.25 + (-1)(2.5)(0.25) = -0.625
    // t1 = 0.5 [1,2] 0.25 = [0.125, 0.25]
    // u1 = 1 + 0.5 - (0.0625 - 0.25) - 0.5 - 0.625 * 0.5 = 0.875
    // t2 = t1 + 0.5 [0.5,-1] 0.5 = [0.25, 0]
    // u2 = 0 - 0 - 0.5 - 0.25 - 2.5 * 0.25 = -1.375
    // t3 = t2 + 0.5 [2,1] 0.25 = [0.5, 0.125]
    // u3 = 0.25 - 1 - (-0.5 + 0.0625) - 0.375 - 0.625 * 0.375 = -0.921875
    let mut c = controller(Fel::new(-1.0).unwrap());
    check(
        &mut c,
        &[-0.625, 0.875, -1.375, -0.921875],
        &[[0.0, 0.0], [0.125, 0.25], [0.25, 0.0], [0.5, 0.125]],
    );
    let r = c.report();
    assert_abs_diff_eq!(r.u_fb, KE[3], epsilon = TOL);
    assert_abs_diff_eq!(r.g, G[3], epsilon = TOL);
    assert_abs_diff_eq!(r.u_ad, -0.625 * 0.375, epsilon = TOL);
    assert_abs_diff_eq!(r.u_ff, -1.0 - (-0.5 + 0.0625), epsilon = TOL);
    assert_eq!(r.e1, Some(KE[2])); // the update just made used K E(2)
    assert_eq!(r.v, None);
    assert_eq!(r.e, -0.5);
}

#[test]
fn composite() {
    // d = 0.5, u_ad = 0. e1(k) = K E(k) + 0.5 v(k).
    // u0 = 0.5 - 0.25 - 0 - 0.25 = 0
    // e1(0) = 0.25 + 0.125 = 0.375, t1 = 0.5 [1,2] 0.375 = [0.1875, 0.375]
    // u1 = 1.5 - (0.09375 - 0.375) - 0.5 = 1.28125
    // e1(1) = 0.5 + 0.75 = 1.25, t2 = t1 + 0.625 [0.5,-1] = [0.5, -0.25]
    // u2 = -(1 - 0.25) - 0.25 = -1
    // e1(2) = 0.25 - 0.125 = 0.125, t3 = t2 + 0.0625 [2,1] = [0.625, -0.1875]
    // u3 = 0.25 - 1 - (-0.625 - 0.09375) - 0.375 = -0.40625
    let mut c = controller(Composite::new(0.5).unwrap());
    check(
        &mut c,
        &[0.0, 1.28125, -1.0, -0.40625],
        &[[0.0, 0.0], [0.1875, 0.375], [0.5, -0.25], [0.625, -0.1875]],
    );
    assert_eq!(c.report().e1, Some(0.125));
    assert_eq!(c.report().v, Some(-0.25));
    assert_eq!(c.report().u_ad, 0.0);
}

#[test]
fn composite_aux() {
    // As composite (the updates do not depend on u in this open-loop scenario),
    // plus u_ad(k) = alpha g(k) e1(k-1), alpha = -1, e1(-1) = 0:
    // u_ad = [0, -0.625*0.375, -2.5*1.25, -0.625*0.125] = [0, -0.234375, -3.125, -0.078125]
    let mut c = controller(Composite::with_aux(0.5, -1.0).unwrap());
    check(
        &mut c,
        &[0.0, 1.046875, -4.125, -0.484375],
        &[[0.0, 0.0], [0.1875, 0.375], [0.5, -0.25], [0.625, -0.1875]],
    );
    assert_abs_diff_eq!(c.report().u_ad, -0.078125, epsilon = TOL);
}

#[test]
fn normalized_gradient() {
    // mu = 1.5: theta^(k+1) = theta^(k) + 1.5 phi v / (1 + |phi|^2).
    // t1 = 1.5 [1,2] 0.25 / 6 = [0.0625, 0.125]
    // u1 = 1.5 - (0.03125 - 0.125) - 0.5 = 1.09375
    // t2 = t1 + 1.5 [0.5,-1] 1.5 / 2.25 = [0.5625, -0.875]
    // u2 = -(1.125 - 0.875) - 0.25 = -0.5
    // t3 = t2 + 1.5 [2,1] (-0.25) / 6 = [0.4375, -0.9375]
    // u3 = 0.25 - 1 - (-0.4375 - 0.46875) - 0.375 = -0.21875
    let mut c = controller(NormalizedGradient::new(1.5).unwrap());
    check(
        &mut c,
        &[0.0, 1.09375, -0.5, -0.21875],
        &[
            [0.0, 0.0],
            [0.0625, 0.125],
            [0.5625, -0.875],
            [0.4375, -0.9375],
        ],
    );
    assert_eq!(c.report().v, Some(-0.25));
    assert_eq!(c.report().e1, None);
}

#[test]
fn inverse_model() {
    // fel's estimates, u_ad = 0:
    // u0 = 0; u1 = 1.5 + 0.1875 - 0.5 = 1.1875; u2 = -0.5 - 0.25 = -0.75;
    // u3 = 0.25 - 1 + 0.4375 - 0.375 = -0.6875
    let mut c = controller(InverseModel::new());
    check(
        &mut c,
        &[0.0, 1.1875, -0.75, -0.6875],
        &[[0.0, 0.0], [0.125, 0.25], [0.25, 0.0], [0.5, 0.125]],
    );
}

#[test]
fn fixed() {
    // theta0 = [0.5, -0.5] forever.
    // u0 = 0.5 - 0.25 - (0.5 - 1) - 0.25 = 0.5
    // u1 = 1.5 - (0.25 + 0.5) - 0.5 = 0.25
    // u2 = -(1 - 0.5) - 0.25 = -0.75
    // u3 = 0.25 - 1 - (-0.5 - 0.25) - 0.375 = -0.375
    let mut c = controller(Fixed).with_theta0([0.5, -0.5]).unwrap();
    let t = [0.5, -0.5];
    check(&mut c, &[0.5, 0.25, -0.75, -0.375], &[t, t, t, t]);
    assert_eq!(c.report().e1, None);
    assert_eq!(c.report().signal, None);
}

#[test]
fn augmented_fel() {
    // mu = 1, Gamma = 0.5. Filter rows X (2 x 2), Z (2); A shifts up, last row -K.
    // k=0: psi0 = 0, zeta0 = 0, eps0 = K E(0) = 0.25, u0 = 0.5 - 0.25 - 0.25 = 0.
    //      X1 = [[0,0],[1,2]], Z1 = [0, 0]. theta1 = 0 (psi0 = 0).
    // k=1: psi1 = 0.5 [0,0] + 0.25 [1,2] = [0.25, 0.5], zeta1 = 0, eps1 = 0.5,
    //      u1 = 1.5 - 0 - 0.5 = 1. X2 = [[1,2],[0.5-0.25, -1-0.5]] = [[1,2],[0.25,-1.5]], Z2 = 0.
    //      theta2 = 0.5 psi1 eps1 / (1 + 0.5 |psi1|^2) = [0.0625, 0.125] / 1.15625 = [2/37, 4/37].
    // k=2: psi2 = 0.5 [1,2] + 0.25 [0.25,-1.5] = [0.5625, 0.625], zeta2 = 0,
    //      eps2 = 0.25 - (0.5625*2 + 0.625*4)/37 = 0.25 - 3.625/37,
    //      u2 = -(2*2 + 4)/37 - 0.25 = -8/37 - 0.25.
    //      X3 = [[0.25,-1.5],[2-0.5625, 1-0.625]] = [[0.25,-1.5],[1.4375,0.375]], Z3 = [0, 8/37].
    //      theta3 = theta2 + 0.5 psi2 eps2 / (1 + 0.5 (0.5625^2 + 0.625^2)).
    // k=3: psi3 = 0.5 [0.25,-1.5] + 0.25 [1.4375,0.375] = [0.484375, -0.65625],
    //      zeta3 = 0.25 * 8/37 = 2/37, eps3 = 0.375 - psi3 . theta3 + 2/37,
    //      u3 = 0.25 - 1 - phi3 . theta3 - 0.375.
    // k=4: theta4 = theta3 + 0.5 psi3 eps3 / (1 + 0.5 |psi3|^2).
    let t2 = [2.0 / 37.0, 4.0 / 37.0];
    let eps2 = 0.25 - 3.625 / 37.0;
    let den2 = 1.0 + 0.5 * (0.5625 * 0.5625 + 0.625 * 0.625);
    let t3 = [
        t2[0] + 0.5 * 0.5625 * eps2 / den2,
        t2[1] + 0.5 * 0.625 * eps2 / den2,
    ];
    let psi3 = [0.484375, -0.65625];
    let eps3 = 0.375 - (psi3[0] * t3[0] + psi3[1] * t3[1]) + 2.0 / 37.0;
    let u3 = 0.25 - 1.0 - (-t3[0] + 0.5 * t3[1]) - 0.375;
    let den3 = 1.0 + 0.5 * (psi3[0] * psi3[0] + psi3[1] * psi3[1]);
    let t4 = [
        t3[0] + 0.5 * psi3[0] * eps3 / den3,
        t3[1] + 0.5 * psi3[1] * eps3 / den3,
    ];
    // u4 = 0 - 0 - (t4[0] + t4[1]) - K E(4), E(4) = [-0.5, 0], K E(4) = -0.25
    let u4 = -(t4[0] + t4[1]) + 0.25;

    let mut c = controller(AugmentedFel::<2, 2>::new(1.0).unwrap());
    check(
        &mut c,
        &[0.0, 1.0, -8.0 / 37.0 - 0.25, u3, u4],
        &[[0.0, 0.0], [0.0, 0.0], t2, t3, t4],
    );
    assert_abs_diff_eq!(c.report().e1.unwrap(), eps3, epsilon = TOL);
    assert_abs_diff_eq!(c.report().signal.unwrap(), eps3, epsilon = TOL);
}

#[test]
fn full_gamma_fel() {
    // Gamma = [[1, 0.5], [0.5, 1]]: g(0) = [1,2] Gamma [1,2]^T = 1 + 2 + 4 = 7,
    // u0 = 0.5 - 0.25 - 0.25 - 7 * 0.25 = -1.75; Gamma phi0 = [2, 2.5], t1 = [0.5, 0.625].
    // g(1) = [0.5,-1] . [0.5 - 0.5, 0.25 - 1] = 0.75, u1 = 1.5 - (0.25 - 0.625) - 0.5 - 0.75*0.5 = 1.0
    let gamma =
        AdaptationGain::full(dtfel_core::nalgebra::Matrix2::new(1.0, 0.5, 0.5, 1.0)).unwrap();
    let mut c: Controller<Fel, 2, 2> =
        Controller::new([0.5, 0.25], gamma, Fel::new(-1.0).unwrap()).unwrap();
    let inp = inputs();
    assert_abs_diff_eq!(c.step(&inp[0]), -1.75, epsilon = TOL);
    assert_abs_diff_eq!(c.report().g, 7.0, epsilon = TOL);
    assert_abs_diff_eq!(c.step(&inp[1]), 1.0, epsilon = TOL);
    assert_abs_diff_eq!(c.report().theta_hat[0], 0.5, epsilon = TOL);
    assert_abs_diff_eq!(c.report().theta_hat[1], 0.625, epsilon = TOL);
}

#[test]
fn separate_moments_equal_step() {
    let inp = inputs();
    let mut a = controller(Composite::with_aux(0.5, -1.0).unwrap());
    let mut b = a.clone();
    for x in &inp {
        let ua = a.step(x);
        let learned = match b.pending_feedback() {
            Some(ke) => b.learn(x.error() + ke),
            None => b.learn(0.0), // nothing pending at k = 0: no update, nothing reported
        };
        let ub = b.control(x);
        assert_eq!(ua, ub);
        assert_eq!(a.report(), b.report());
        let r = b.report();
        assert_eq!(
            (learned.e1, learned.v, learned.signal),
            (r.e1, r.v, r.signal)
        );
        assert_eq!(learned.signal.is_none(), r.k == 0);
    }
}

#[test]
fn initial_errors_for_relative_degree_two() {
    // M = 3, n = 2: E(0) = [e(-1), e(0), e(1)] = [0, e(0), e(1)]; e(0) = 0.5 given,
    // e(1) = x_2(0) - x_d(1) = 1.0 formed by step 0. K = [0.1, 0.2, 0.3]:
    // K E(0) = 0.2*0.5 + 0.3*1.0 = 0.4, u0 = x_d(2) - f0 - K E(0) = 2 - 0 - 0.4 = 1.6 (fixed law).
    let mut c: Controller<Fixed, 3, 1> =
        Controller::new([0.1, 0.2, 0.3], AdaptationGain::scalar(1.0).unwrap(), Fixed)
            .unwrap()
            .with_initial_errors(&[0.5])
            .unwrap();
    let input = StepInput {
        x_n: 1.0,
        x_d: 0.0,
        x_d_preview: 2.0,
        f0: 0.0,
        phi: SVector::from([0.0]),
    };
    assert_abs_diff_eq!(c.step(&input), 1.6, epsilon = TOL);
    assert_eq!(c.error_state().as_slice(), &[0.0, 0.5, 1.0]);
    // reset restores the initial errors
    c.reset();
    assert_eq!(c.error_state().as_slice(), &[0.0, 0.0, 0.5]);
    assert_eq!(c.time(), 0);
}
