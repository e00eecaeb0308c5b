//! The regressor-form controller: at `p = 1` it is the single-channel controller
//! bit for bit (every law, every gain kind, safeguards on and off); at `p = 2`
//! hand-derived first steps; decoupled channels equal independent runs; every refusal.

use dtfel_core::nalgebra::{SMatrix, SVector};
use dtfel_core::{
    AdaptationGain, AugmentedFel, Composite, Controller, CoreError, ErrorStructure, Fel, Fixed,
    InverseModel, Law, NormalizedGradient, RegressorController, RegressorGain, RegressorInput,
    RegressorLaw, Safeguards, Sample, StepInput, Update,
};

/// The single-channel `oracle` law through the open [`Law`] trait (the formula of
/// the simulator's oracle), to compare the regressor form's oracle with.
#[derive(Clone, Copy)]
struct Oracle<const N: usize> {
    alpha: f64,
    d: f64,
    theta: SVector<f64, N>,
    e1: f64,
}

impl<const M: usize, const N: usize> Law<M, N> for Oracle<N> {
    fn control(&mut self, s: &Sample<'_, M, N>) -> f64 {
        let theta_tilde = s.theta_hat - self.theta;
        let denom = 1.0 - self.alpha * self.d * s.g;
        self.e1 = (s.feedback - self.d * s.phi.dot(&theta_tilde)) / denom;
        self.alpha * s.g * self.e1
    }
    fn learn(&mut self, s: &Sample<'_, M, N>, v: f64) -> Option<Update<N>> {
        Some(Update {
            delta: s.adaptation_gain.apply(s.phi) * self.e1,
            signal: self.e1,
            e1: Some(self.e1),
            v: Some(v),
        })
    }
    fn reset(&mut self) {
        self.e1 = 0.0;
    }
}

fn xd(k: u64) -> f64 {
    (2.0 * core::f64::consts::PI * k as f64 / 100.0).sin() + 0.3 * (0.7 * k as f64).cos()
}

/// The plant's basis at time k for `N` functions: S1's `sin(u(k-1))` first, then
/// functions of `y` (so an `N > 1` loop is S1 with extra, matched, nonlinearities).
fn basis<const N: usize>(y: f64, u1: f64) -> SVector<f64, N> {
    SVector::from_fn(|j, _| match j {
        0 => u1.sin(),
        1 => (0.5 * y).cos(),
        2 => y / (1.0 + y * y),
        j => ((j as f64) * 0.3 * y).sin(),
    })
}

/// One step of the regressor form, out of line: one copy per capacity rather
/// than one per call site (the step is inlined at small capacities, and its copies
/// for every law make each inlined call large to compile). Every test steps the
/// regressor form through it.
#[inline(never)]
fn regressor_step<const PC: usize, const MC: usize, const NC: usize>(
    c: &mut RegressorController<PC, MC, NC>,
    input: &RegressorInput<PC, NC>,
) -> [f64; PC] {
    c.step(input)
}

/// Runs the S1-like loop `y(k+1) = -0.5 y(k) + theta^T phi(k) + u(k)` with both
/// controllers side by side and checks every step's `u`, `theta^` and report bit for bit.
/// The regressor form has capacities `<PC, MC, NC>` (at least `<1, M, N>`; larger
/// ones run the step's copies with run-time lengths).
#[allow(clippy::too_many_arguments)]
fn same_bits<
    L: Law<M, N>,
    const M: usize,
    const N: usize,
    const PC: usize,
    const MC: usize,
    const NC: usize,
>(
    what: &str,
    gains: [f64; M],
    gamma: AdaptationGain<N>,
    rgamma: RegressorGain<NC>,
    law: L,
    rlaw: RegressorLaw<PC, NC>,
    safeguards: Safeguards<N>,
    rsafeguards: Safeguards<NC>,
    theta0: [f64; N],
    steps: u64,
) {
    let theta: SVector<f64, N> = SVector::from_fn(|j, _| 0.1 / (1.0 + j as f64));
    let mut old = Controller::new(gains, gamma, law)
        .unwrap()
        .with_theta0(theta0)
        .unwrap()
        .with_safeguards(safeguards)
        .unwrap();
    let mut new: RegressorController<PC, MC, NC> =
        RegressorController::new(ErrorStructure::NormalForm, &[&gains], rgamma, rlaw)
            .unwrap()
            .with_theta0(&theta0)
            .unwrap()
            .with_safeguards(rsafeguards)
            .unwrap();
    let (mut y, mut u1) = (0.2_f64, 0.0_f64);
    let mut input = Box::new(RegressorInput::<PC, NC>::zeros());
    for k in 0..steps {
        let phi = basis::<N>(y, u1);
        let f0 = -0.5 * y;
        let u_old = old.step(&StepInput {
            x_n: y,
            x_d: xd(k),
            x_d_preview: xd(k + 1),
            f0,
            phi,
        });
        input.output[0] = y;
        input.target[0] = xd(k);
        input.preview[0] = xd(k + 1);
        input.known[0] = -f0;
        for j in 0..N {
            input.regressor[0][j] = -phi[j];
        }
        let u_new = regressor_step(&mut new, &input)[0];
        let (a, b) = (old.report(), new.report());
        let ctx = || format!("{what}: step {k}");
        assert_eq!(u_old.to_bits(), u_new.to_bits(), "u, {}", ctx());
        for j in 0..N {
            assert_eq!(
                old.theta_hat()[j].to_bits(),
                new.theta_hat()[j].to_bits(),
                "theta_hat[{j}], {}",
                ctx()
            );
        }
        for (name, x, z) in [
            ("u_ff", a.u_ff, b.u_ff[0]),
            ("u_fb", a.u_fb, b.u_fb[0]),
            ("u_ad", a.u_ad, b.u_ad[0]),
            ("u_unsaturated", a.u_unsaturated, b.u_unsaturated[0]),
            ("e", a.e, b.e[0]),
        ] {
            assert_eq!(x.to_bits(), z.to_bits(), "{name}, {}", ctx());
        }
        // G is computed only where the law or normalisation reads it.
        if b.g[0][0] != 0.0 || a.g == 0.0 {
            assert_eq!(a.g.to_bits(), b.g[0][0].to_bits(), "g, {}", ctx());
        }
        assert_eq!(
            a.e1.map(f64::to_bits),
            b.e1.map(|e| e[0].to_bits()),
            "e1, {}",
            ctx()
        );
        assert_eq!(
            a.v.map(f64::to_bits),
            b.v.map(|v| v[0].to_bits()),
            "v, {}",
            ctx()
        );
        assert_eq!(a.signal.map(f64::abs), b.signal, "signal, {}", ctx());
        assert_eq!(a.frozen, b.frozen, "frozen, {}", ctx());
        assert!(u_old.is_finite(), "{}", ctx());
        y = -0.5 * y + theta.dot(&phi) + u_old;
        u1 = u_old;
    }
}

fn guards<const N: usize>() -> Safeguards<N> {
    Safeguards::new()
        .with_normalization(true)
        .with_leakage(0.01)
        .unwrap()
        .with_projection([-0.5; N], [0.5; N])
        .unwrap()
        .with_dead_zone(1e-3)
        .unwrap()
        .with_saturation(-2.0, 2.0)
        .unwrap()
}

/// Every law at gains, Gamma kind and safeguards given.
fn every_law<const M: usize, const N: usize>(
    what: &str,
    gains: [f64; M],
    gamma: AdaptationGain<N>,
) {
    every_law_at::<M, N, 1, M, N>(
        what,
        gains,
        gamma,
        RegressorGain::from_adaptation_gain(gamma),
    );
}

/// [`every_law`] with the regressor form at capacities `<PC, MC, NC>` (`rgamma` the
/// same `Gamma` at capacity `NC`).
fn every_law_at<
    const M: usize,
    const N: usize,
    const PC: usize,
    const MC: usize,
    const NC: usize,
>(
    what: &str,
    gains: [f64; M],
    gamma: AdaptationGain<N>,
    rgamma: RegressorGain<NC>,
) {
    let d = 0.25;
    let theta_true: [f64; N] = core::array::from_fn(|j| 0.1 / (1.0 + j as f64));
    let mut truth_at = [0.0; NC];
    truth_at[..N].copy_from_slice(&theta_true);
    for (tag, sg, rsg) in [
        ("plain", Safeguards::new(), Safeguards::new()),
        ("safeguards", guards(), guards()),
    ] {
        let t0 = [0.0; N];
        let w = |law: &str| format!("{what} {tag} {law}");
        let steps = 3000;
        same_bits::<_, M, N, PC, MC, NC>(
            &w("fel"),
            gains,
            gamma,
            rgamma,
            Fel::new(-1.0).unwrap(),
            RegressorLaw::Fel { alpha: -1.0 },
            sg,
            rsg,
            t0,
            steps,
        );
        same_bits::<_, M, N, PC, MC, NC>(
            &w("composite"),
            gains,
            gamma,
            rgamma,
            Composite::new(d).unwrap(),
            RegressorLaw::Composite {
                d: [d; PC],
                aux: None,
            },
            sg,
            rsg,
            t0,
            steps,
        );
        same_bits::<_, M, N, PC, MC, NC>(
            &w("composite aux"),
            gains,
            gamma,
            rgamma,
            Composite::with_aux(d, -0.75).unwrap(),
            RegressorLaw::Composite {
                d: [d; PC],
                aux: Some(-0.75),
            },
            sg,
            rsg,
            t0,
            steps,
        );
        same_bits::<_, M, N, PC, MC, NC>(
            &w("oracle"),
            gains,
            gamma,
            rgamma,
            Oracle {
                alpha: -1.0,
                d,
                theta: SVector::from(theta_true),
                e1: 0.0,
            },
            RegressorLaw::Oracle {
                alpha: -1.0,
                d: [d; PC],
                theta: truth_at,
            },
            sg,
            rsg,
            t0,
            steps,
        );
        same_bits::<_, M, N, PC, MC, NC>(
            &w("normalized-gradient"),
            gains,
            gamma,
            rgamma,
            NormalizedGradient::new(0.7).unwrap(),
            RegressorLaw::NormalizedGradient { mu: 0.7 },
            sg,
            rsg,
            t0,
            steps,
        );
        same_bits::<_, M, N, PC, MC, NC>(
            &w("inverse-model"),
            gains,
            gamma,
            rgamma,
            InverseModel,
            RegressorLaw::InverseModel,
            sg,
            rsg,
            t0,
            steps,
        );
        same_bits::<_, M, N, PC, MC, NC>(
            &w("fixed"),
            gains,
            gamma,
            rgamma,
            Fixed,
            RegressorLaw::Fixed,
            sg,
            rsg,
            [0.05; N],
            steps,
        );
        same_bits::<_, M, N, PC, MC, NC>(
            &w("augmented-fel"),
            gains,
            gamma,
            rgamma,
            AugmentedFel::<M, N>::new(1.0).unwrap(),
            RegressorLaw::AugmentedFel { mu: 1.0 },
            sg,
            rsg,
            t0,
            steps,
        );
    }
}

#[test]
fn p1_equals_single_channel_controller_bit_for_bit_s1() {
    every_law::<2, 1>("S1", [0.8, 1.0], AdaptationGain::scalar(0.1).unwrap());
}

#[test]
fn p1_equals_single_channel_controller_bit_for_bit_sizes_and_gains() {
    // The inner products change order at 2, 3, 4 and 8 entries (nalgebra's special cases).
    every_law::<1, 2>(
        "N=2 diagonal",
        [0.3],
        AdaptationGain::diagonal([0.1, 0.05]).unwrap(),
    );
    every_law::<3, 3>(
        "N=3 scalar",
        [0.1, 0.2, 0.5],
        AdaptationGain::scalar(0.05).unwrap(),
    );
    let full = SMatrix::<f64, 4, 4>::from_fn(|i, j| {
        if i == j {
            0.1
        } else {
            0.01 / (1.0 + (i + j) as f64)
        }
    });
    every_law::<4, 4>(
        "N=4 full",
        [0.05, 0.1, 0.2, 0.4],
        AdaptationGain::full(full).unwrap(),
    );
    let full = SMatrix::<f64, 9, 9>::from_fn(|i, j| if i == j { 0.05 } else { 0.002 });
    every_law::<2, 9>("N=9 full", [0.8, 1.0], AdaptationGain::full(full).unwrap());
}

/// The step's copies with run-time lengths (the full capacity of the C library and
/// the simulator, and a sized type used below its capacity) compute what the
/// constant-length ones do: the single-channel controller's bits, every law, both
/// safeguard sets.
#[test]
fn p1_at_larger_capacity_equals_single_channel_controller_bit_for_bit() {
    // The C library's and the simulator's type.
    every_law_at::<2, 1, 8, 8, 64>(
        "S1 at 8x8x64",
        [0.8, 1.0],
        AdaptationGain::scalar(0.1).unwrap(),
        RegressorGain::scalar(1, 0.1).unwrap(),
    );
    every_law_at::<1, 2, 8, 8, 64>(
        "N=2 diagonal at 8x8x64",
        [0.3],
        AdaptationGain::diagonal([0.1, 0.05]).unwrap(),
        RegressorGain::diagonal(&[0.1, 0.05]).unwrap(),
    );
    let rows: Vec<f64> = (0..16)
        .map(|k| {
            let (i, j) = (k / 4, k % 4);
            if i == j {
                0.1
            } else {
                0.01 / (1.0 + (i + j) as f64)
            }
        })
        .collect();
    let full = SMatrix::<f64, 4, 4>::from_row_slice(&rows);
    every_law_at::<4, 4, 8, 8, 64>(
        "N=4 full at 8x8x64",
        [0.05, 0.1, 0.2, 0.4],
        AdaptationGain::full(full).unwrap(),
        RegressorGain::full(4, &rows).unwrap(),
    );
    // A sized type with room to spare: one tap and one basis function fewer than
    // its capacities, so the copy with run-time lengths runs at a small size.
    every_law_at::<1, 1, 1, 2, 2>(
        "S1 with one tap at 1x2x2",
        [0.9],
        AdaptationGain::scalar(0.1).unwrap(),
        RegressorGain::scalar(1, 0.1).unwrap(),
    );
}

fn two_channel_input(k: u64) -> RegressorInput<2, 2> {
    let mut input = RegressorInput::zeros();
    if k == 0 {
        input.output = [1.0, 2.0];
        input.known = [0.25, 0.0];
        input.regressor = [[1.0, 0.0], [0.0, 2.0]];
    } else {
        input.output = [0.5, 0.0];
        input.regressor = [[1.0, 1.0], [1.0, 0.0]];
    }
    input
}

fn two_channel(law: RegressorLaw<2, 2>, sg: Safeguards<2>) -> RegressorController<2, 1, 2> {
    RegressorController::new(
        ErrorStructure::NormalForm,
        &[&[1.0], &[0.5]],
        RegressorGain::scalar(2, 0.5).unwrap(),
        law,
    )
    .unwrap()
    .with_safeguards(sg)
    .unwrap()
}

fn close(a: &[f64], b: &[f64]) {
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(b) {
        assert!((x - y).abs() <= 1e-14 * (1.0 + y.abs()), "{a:?} vs {b:?}");
    }
}

// Hand derivation shared by the p = 2 tests. Gamma = 0.5 I, K_1 = [1], K_2 = [0.5].
// Step 0: e = [1, 2], u_fb = [1, 1], W0 = [[1, 0], [0, 2]], kappa = [0.25, 0], theta = 0,
//         G0 = 0.5 W0 W0^T = [[0.5, 0], [0, 2]].
// Step 1: e = [0.5, 0], u_fb = [0.5, 0], W1 = [[1, 1], [1, 0]], kappa = 0,
//         G1 = 0.5 W1 W1^T = [[1, 0.5], [0.5, 0.5]].

#[test]
fn p2_fel_first_steps_by_hand() {
    let mut c = two_channel(RegressorLaw::Fel { alpha: -1.0 }, Safeguards::new());
    // u_ad = -G0 u_fb = [-0.5, -2]; u = kappa - u_fb + u_ad = [-1.25, -3].
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), [-1.25, -3.0]);
    assert_eq!(c.report().g, [[0.5, 0.0], [0.0, 2.0]]);
    // theta(1) = -Gamma W0^T u_fb = -0.5 [1, 2] = [-0.5, -1].
    // u_ff = W1 theta = [-1.5, -0.5]; u_ad = -G1 [0.5, 0] = [-0.5, -0.25]; u = [-2.5, -0.75].
    assert_eq!(regressor_step(&mut c, &two_channel_input(1)), [-2.5, -0.75]);
    assert_eq!(c.theta_hat(), &[-0.5, -1.0]);
    let r = c.report();
    assert_eq!(r.e1, Some([1.0, 1.0]));
    assert_eq!(r.v, None);
    assert_eq!(r.signal, Some(2f64.sqrt()));
    assert_eq!(r.u_ff, [-1.5, -0.5]);
    assert_eq!(r.u_ad, [-0.5, -0.25]);
}

#[test]
fn p2_inverse_model_and_fixed_first_steps_by_hand() {
    let mut c = two_channel(RegressorLaw::InverseModel, Safeguards::new());
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), [-0.75, -1.0]);
    // fel's update; u = W1 theta - u_fb = [-1.5 - 0.5, -0.5].
    assert_eq!(regressor_step(&mut c, &two_channel_input(1)), [-2.0, -0.5]);
    let mut c = two_channel(RegressorLaw::Fixed, Safeguards::new());
    regressor_step(&mut c, &two_channel_input(0));
    assert_eq!(regressor_step(&mut c, &two_channel_input(1)), [-0.5, 0.0]);
    assert_eq!(c.theta_hat(), &[0.0, 0.0]);
    assert_eq!(c.report().signal, None);
}

#[test]
fn p2_composite_first_steps_by_hand() {
    let d = [0.5, 0.25];
    let mut c = two_channel(RegressorLaw::Composite { d, aux: None }, Safeguards::new());
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), [-0.75, -1.0]);
    // v = e(1) + u_fb(0) = [1.5, 1]; e1 = u_fb + D v = [1.75, 1.25];
    // theta(1) = -0.5 W0^T e1 = [-0.875, -1.25]; u = W1 theta - u_fb = [-2.625, -0.875].
    assert_eq!(
        regressor_step(&mut c, &two_channel_input(1)),
        [-2.625, -0.875]
    );
    assert_eq!(c.report().v, Some([1.5, 1.0]));
    assert_eq!(c.report().e1, Some([1.75, 1.25]));
    // With the auxiliary term (alpha = -1): step 1 adds -G1 e1(0) = -[2.375, 1.5].
    let mut c = two_channel(
        RegressorLaw::Composite { d, aux: Some(-1.0) },
        Safeguards::new(),
    );
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), [-0.75, -1.0]);
    assert_eq!(
        regressor_step(&mut c, &two_channel_input(1)),
        [-5.0, -2.375]
    );
}

#[test]
fn p2_normalized_gradient_first_steps_by_hand() {
    let mut c = two_channel(
        RegressorLaw::NormalizedGradient { mu: 1.0 },
        Safeguards::new(),
    );
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), [-0.75, -1.0]);
    // |W0|_F^2 = 5: theta(1) = -W0^T v / 6 = -[1.5, 2] / 6 = [-1/4, -1/3];
    // u = W1 theta - u_fb = [-7/12 - 1/2, -1/4].
    let u = regressor_step(&mut c, &two_channel_input(1));
    close(c.theta_hat(), &[-0.25, -1.0 / 3.0]);
    close(&u, &[-13.0 / 12.0, -0.25]);
}

#[test]
fn p2_oracle_first_steps_by_hand() {
    let d = [0.5, 0.25];
    let law = RegressorLaw::Oracle {
        alpha: -1.0,
        d,
        theta: [1.0, 0.0],
    };
    let mut c = two_channel(law, Safeguards::new());
    // theta~ = [-1, 0]; D W0 theta~ = [-0.5, 0]; rhs = u_fb + D W theta~ = [0.5, 1];
    // I - alpha D G0 = diag(1.25, 1.5); e1 = [0.4, 2/3]; u_ad = -G0 e1 = [-0.2, -4/3].
    let u = regressor_step(&mut c, &two_channel_input(0));
    close(&u, &[0.25 - 1.0 - 0.2, -1.0 - 4.0 / 3.0]);
    // theta(1) = -0.5 W0^T e1 = [-0.2, -2/3]; theta~ = [-1.2, -2/3];
    // rhs = [0.5, 0] + D W1 theta~ = [0.5 - 14/15, -0.3]... with W = [[1,1],[1,0]]:
    // D W1 theta~ = [0.5 (-1.2 - 2/3), 0.25 (-1.2)] = [-14/15, -0.3], rhs = [0.5 - 14/15, -0.3].
    // I - alpha D G1 = [[1.5, 0.25], [0.125, 1.125]], det = 1.65625.
    let rhs = [0.5 - 14.0 / 15.0, -0.3];
    let det = 1.5 * 1.125 - 0.25 * 0.125;
    let e1 = [
        (1.125 * rhs[0] - 0.25 * rhs[1]) / det,
        (1.5 * rhs[1] - 0.125 * rhs[0]) / det,
    ];
    let u_ad = [-(e1[0] + 0.5 * e1[1]), -(0.5 * e1[0] + 0.5 * e1[1])];
    let u = regressor_step(&mut c, &two_channel_input(1));
    close(c.theta_hat(), &[-0.2, -2.0 / 3.0]);
    close(&u, &[-0.2 - 2.0 / 3.0 - 0.5 + u_ad[0], -0.2 + u_ad[1]]);
    close(&c.report().e1.unwrap(), &[0.4, 2.0 / 3.0]);
}

#[test]
fn p2_safeguards_by_hand() {
    let fel = RegressorLaw::Fel { alpha: 0.0 };
    // Dead zone on |e1| = |[1, 1]| = sqrt 2 ~ 1.414: a width of 1.5 freezes, 1.4 does not.
    let mut c = two_channel(fel, Safeguards::new().with_dead_zone(1.5).unwrap());
    regressor_step(&mut c, &two_channel_input(0));
    regressor_step(&mut c, &two_channel_input(1));
    assert!(c.report().frozen);
    assert_eq!(c.theta_hat(), &[0.0, 0.0]);
    let mut c = two_channel(fel, Safeguards::new().with_dead_zone(1.4).unwrap());
    regressor_step(&mut c, &two_channel_input(0));
    regressor_step(&mut c, &two_channel_input(1));
    assert!(!c.report().frozen);
    assert_eq!(c.theta_hat(), &[-0.5, -1.0]);
    // Normalisation by 1 + trace G0 = 3.5.
    let mut c = two_channel(fel, Safeguards::new().with_normalization(true));
    regressor_step(&mut c, &two_channel_input(0));
    regressor_step(&mut c, &two_channel_input(1));
    close(c.theta_hat(), &[-0.5 / 3.5, -1.0 / 3.5]);
    // Input limits per channel: u(0) = [-0.75, -1] without u_ad.
    let mut c = two_channel(fel, Safeguards::new())
        .with_input_limits(&[-0.5, -2.0], &[1.0, 2.0])
        .unwrap();
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), [-0.5, -1.0]);
    assert_eq!(c.report().u_unsaturated, [-0.75, -1.0]);
    // The safeguards' one saturation clamps every channel.
    let mut c = two_channel(fel, Safeguards::new().with_saturation(-0.8, 0.0).unwrap());
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), [-0.75, -0.8]);
}

/// Two channels that share nothing (block-diagonal regressor, separate parameters)
/// give the two single-channel runs (equal values; signed zeros may differ).
#[test]
fn p2_decoupled_channels_equal_two_p1_runs() {
    for (name, law2, law1) in [
        (
            "fel",
            RegressorLaw::Fel { alpha: -1.0 },
            RegressorLaw::Fel { alpha: -1.0 },
        ),
        (
            "composite",
            RegressorLaw::Composite {
                d: [0.25, 0.25],
                aux: Some(-0.5),
            },
            RegressorLaw::Composite {
                d: [0.25],
                aux: Some(-0.5),
            },
        ),
        (
            "inverse-model",
            RegressorLaw::InverseModel,
            RegressorLaw::InverseModel,
        ),
    ] {
        let gains = [0.8, 1.0];
        let gamma2 = RegressorGain::<2>::diagonal(&[0.1, 0.2]).unwrap();
        let mut two: RegressorController<2, 2, 2> =
            RegressorController::new(ErrorStructure::NormalForm, &[&gains, &gains], gamma2, law2)
                .unwrap();
        let mut ones: Vec<RegressorController<1, 2, 1>> = [0.1, 0.2]
            .iter()
            .map(|g| {
                RegressorController::new(
                    ErrorStructure::NormalForm,
                    &[&gains],
                    RegressorGain::diagonal(&[*g]).unwrap(),
                    law1,
                )
                .unwrap()
            })
            .collect();
        let theta = [0.1, -0.2];
        let (mut y, mut u1) = ([0.2_f64, -0.1], [0.0_f64, 0.0]);
        for k in 0..2000u64 {
            let mut in2 = RegressorInput::<2, 2>::zeros();
            let mut u_single = [0.0; 2];
            for i in 0..2 {
                let r = xd(k + 13 * i as u64);
                let rp = xd(k + 1 + 13 * i as u64);
                let phi = u1[i].sin();
                in2.output[i] = y[i];
                in2.target[i] = r;
                in2.preview[i] = rp;
                in2.known[i] = 0.5 * y[i];
                in2.regressor[i][i] = -phi;
                let mut in1 = RegressorInput::<1, 1>::zeros();
                in1.output[0] = y[i];
                in1.target[0] = r;
                in1.preview[0] = rp;
                in1.known[0] = 0.5 * y[i];
                in1.regressor[0][0] = -phi;
                u_single[i] = regressor_step(&mut ones[i], &in1)[0];
            }
            let u = regressor_step(&mut two, &in2);
            for i in 0..2 {
                assert_eq!(u[i], u_single[i], "{name}: step {k} channel {i}");
                assert_eq!(
                    two.theta_hat()[i],
                    ones[i].theta_hat()[0],
                    "{name}: step {k}"
                );
                y[i] = -0.5 * y[i] + theta[i] * u1[i].sin() + u[i];
                u1[i] = u[i];
            }
        }
        assert!(
            (two.theta_hat()[0] - 0.1).abs() < 1e-3,
            "{name}: {:?}",
            two.theta_hat()
        );
    }
}

/// A measured-output PD loop (the discrete and continuous plants' error states):
/// `E(k) = [e(k-1), e(k)]`, fel learns the plant's gain on a first-order lag.
#[test]
fn measured_output_pd_learns() {
    // y(k+1) = 0.9 y(k) + 0.1 (u(k) - a y(k)): the inverse dynamics u = (r(k+1) - 0.9 r(k))/0.1 + a r(k).
    let a = 2.0;
    let dt = 0.1;
    let (kp, kd) = (2.0, 0.5);
    let mut c: RegressorController<1, 2, 1> = RegressorController::new(
        ErrorStructure::MeasuredOutput,
        &[&[-kd / dt, kp + kd / dt]],
        RegressorGain::scalar(1, 0.01).unwrap(),
        RegressorLaw::InverseModel,
    )
    .unwrap();
    let r = |k: u64| (0.05 * k as f64).sin();
    let mut y = 0.0;
    let mut input = RegressorInput::<1, 1>::zeros();
    let mut late = 0.0f64;
    for k in 0..20_000u64 {
        input.output[0] = y;
        input.target[0] = r(k);
        input.known[0] = (r(k + 1) - 0.9 * r(k)) / 0.1;
        input.regressor[0][0] = r(k);
        let u = regressor_step(&mut c, &input)[0];
        if k > 19_000 {
            late = late.max((y - r(k)).abs());
        }
        y = 0.9 * y + 0.1 * (u - a * y);
    }
    assert!((c.theta_hat()[0] - a).abs() < 1e-2, "{:?}", c.theta_hat());
    assert!(late < 1e-2, "{late}");
}

#[test]
fn every_refusal_is_named() {
    type C = RegressorController<2, 2, 2>;
    let g = || RegressorGain::<2>::scalar(2, 0.1).unwrap();
    let nf = ErrorStructure::NormalForm;
    let mo = ErrorStructure::MeasuredOutput;
    let fel = RegressorLaw::Fel { alpha: -1.0 };
    let err = |r: Result<C, CoreError>| r.expect_err("refused");
    assert_eq!(
        err(C::new(nf, &[], g(), fel)),
        CoreError::Capacity {
            field: "channels",
            given: 0,
            max: 2
        }
    );
    assert_eq!(
        err(C::new(nf, &[&[1.0][..]; 3], g(), fel)),
        CoreError::Capacity {
            field: "channels",
            given: 3,
            max: 2
        }
    );
    assert_eq!(
        err(C::new(nf, &[&[]], g(), fel)),
        CoreError::Length {
            field: "gains",
            given: 0,
            expected: 1
        }
    );
    assert_eq!(
        err(C::new(nf, &[&[1.0; 3]], g(), fel)),
        CoreError::Capacity {
            field: "gains",
            given: 3,
            max: 2
        }
    );
    assert_eq!(
        err(C::new(nf, &[&[f64::NAN]], g(), fel)),
        CoreError::NonFinite { field: "gains" }
    );
    assert_eq!(
        err(C::new(nf, &[&[0.0], &[0.0, 0.0]], g(), fel)),
        CoreError::NoFeedback
    );
    assert_eq!(
        err(C::new(nf, &[&[0.0]], g(), RegressorLaw::InverseModel)),
        CoreError::NoFeedback
    );
    assert!(C::new(nf, &[&[0.0]], g(), RegressorLaw::Fixed).is_ok());
    let d = [0.25, 0.25];
    for law in [
        RegressorLaw::Composite { d, aux: None },
        RegressorLaw::Oracle {
            alpha: -1.0,
            d,
            theta: [0.0; 2],
        },
        RegressorLaw::NormalizedGradient { mu: 1.0 },
        RegressorLaw::AugmentedFel { mu: 1.0 },
    ] {
        assert_eq!(
            err(C::new(mo, &[&[1.0]], g(), law)),
            CoreError::NeedsNormalForm { law: law.name() }
        );
    }
    for law in [fel, RegressorLaw::InverseModel, RegressorLaw::Fixed] {
        assert!(
            C::new(mo, &[&[1.0], &[1.0]], g(), law).is_ok(),
            "{}",
            law.name()
        );
    }
    let aug = RegressorLaw::AugmentedFel { mu: 1.0 };
    assert_eq!(
        err(C::new(nf, &[&[1.0], &[1.0]], g(), aug)),
        CoreError::SingleChannelOnly {
            law: "augmented-fel"
        }
    );
    assert!(C::new(nf, &[&[1.0]], g(), aug).is_ok());
    assert_eq!(
        err(C::new(
            nf,
            &[&[1.0]],
            g(),
            RegressorLaw::NormalizedGradient { mu: 2.0 }
        )),
        CoreError::OutOfRange {
            field: "mu",
            value: 2.0,
            range: "(0, 2)"
        }
    );
    assert_eq!(
        err(C::new(
            nf,
            &[&[1.0]],
            g(),
            RegressorLaw::AugmentedFel { mu: 0.0 }
        ))
        .to_string(),
        "mu: 0 outside (0, 2)"
    );
    assert_eq!(
        err(C::new(
            nf,
            &[&[1.0]],
            g(),
            RegressorLaw::Fel {
                alpha: f64::INFINITY
            }
        )),
        CoreError::NonFinite { field: "alpha" }
    );
    assert_eq!(
        err(C::new(
            nf,
            &[&[1.0]],
            g(),
            RegressorLaw::Composite {
                d: [f64::NAN, 0.0],
                aux: None
            }
        )),
        CoreError::NonFinite { field: "d" }
    );
    // d beyond p is not read.
    assert!(
        C::new(
            nf,
            &[&[1.0]],
            g(),
            RegressorLaw::Composite {
                d: [0.0, f64::NAN],
                aux: None
            }
        )
        .is_ok()
    );
    assert_eq!(
        err(C::new(
            nf,
            &[&[1.0]],
            g(),
            RegressorLaw::Composite {
                d,
                aux: Some(f64::NAN)
            }
        )),
        CoreError::NonFinite { field: "alpha" }
    );
    assert_eq!(
        err(C::new(
            nf,
            &[&[1.0]],
            g(),
            RegressorLaw::Oracle {
                alpha: -1.0,
                d,
                theta: [0.0, f64::NAN]
            }
        )),
        CoreError::NonFinite { field: "theta" }
    );
    // Gamma.
    assert_eq!(
        RegressorGain::<2>::scalar(3, 0.1).unwrap_err(),
        CoreError::Capacity {
            field: "basis",
            given: 3,
            max: 2
        }
    );
    assert!(matches!(
        RegressorGain::<2>::scalar(2, 0.0).unwrap_err(),
        CoreError::NotPositiveDefinite { .. }
    ));
    assert!(matches!(
        RegressorGain::<2>::diagonal(&[1.0, -1.0]).unwrap_err(),
        CoreError::NotPositiveDefinite { .. }
    ));
    assert_eq!(
        RegressorGain::<2>::full(2, &[1.0; 3]).unwrap_err(),
        CoreError::Length {
            field: "gamma",
            given: 3,
            expected: 4
        }
    );
    assert_eq!(
        RegressorGain::<2>::full(2, &[1.0, 0.5, 0.0, 1.0]).unwrap_err(),
        CoreError::NotSymmetric { field: "gamma" }
    );
    assert!(matches!(
        RegressorGain::<3>::full(2, &[1.0, 2.0, 2.0, 1.0]).unwrap_err(),
        CoreError::NotPositiveDefinite { .. }
    ));
    // Settings.
    let c = || C::new(nf, &[&[1.0], &[0.5, 0.5]], g(), fel).unwrap();
    assert_eq!(
        c().with_theta0(&[0.0]).unwrap_err(),
        CoreError::Length {
            field: "theta0",
            given: 1,
            expected: 2
        }
    );
    assert_eq!(
        c().with_theta0(&[0.0, f64::NAN]).unwrap_err(),
        CoreError::NonFinite { field: "theta0" }
    );
    let boxed = Safeguards::new()
        .with_projection([-1.0, -1.0], [1.0, 1.0])
        .unwrap();
    assert_eq!(
        c().with_theta0(&[0.0, 2.0])
            .unwrap()
            .with_safeguards(boxed)
            .unwrap_err(),
        CoreError::InitialOutsideProjection { index: 1 }
    );
    assert_eq!(
        c().with_input_limits(&[0.0], &[1.0]).unwrap_err(),
        CoreError::Length {
            field: "u_limits",
            given: 1,
            expected: 2
        }
    );
    assert_eq!(
        c().with_input_limits(&[0.0, 1.0], &[1.0, 0.0]).unwrap_err(),
        CoreError::EmptyInterval {
            field: "u_limits",
            index: 1
        }
    );
    let sat = Safeguards::new().with_saturation(-1.0, 1.0).unwrap();
    assert!(matches!(
        c().with_safeguards(sat)
            .unwrap()
            .with_input_limits(&[0.0; 2], &[1.0; 2])
            .unwrap_err(),
        CoreError::Conflict {
            field: "u_limits",
            ..
        }
    ));
    assert!(matches!(
        c().with_input_limits(&[0.0; 2], &[1.0; 2])
            .unwrap()
            .with_safeguards(sat)
            .unwrap_err(),
        CoreError::Conflict {
            field: "u_limits",
            ..
        }
    ));
    assert_eq!(
        c().with_initial_errors(0, &[1.0]).unwrap_err(),
        CoreError::TooManyInitialErrors { given: 1, max: 0 }
    );
    assert!(c().with_initial_errors(1, &[1.0]).is_ok());
    assert_eq!(
        c().with_initial_errors(2, &[]).unwrap_err(),
        CoreError::Capacity {
            field: "channel",
            given: 3,
            max: 2
        }
    );
    assert_eq!(
        c().with_initial_errors(1, &[f64::NAN]).unwrap_err(),
        CoreError::NonFinite {
            field: "initial errors"
        }
    );
}

#[test]
fn finish_completes_the_last_update_and_reset_restarts() {
    let mut c = two_channel(RegressorLaw::Fel { alpha: -1.0 }, Safeguards::new());
    let u0 = regressor_step(&mut c, &two_channel_input(0));
    assert_eq!(c.pending_feedback(), Some(&[1.0, 1.0][..]));
    c.finish(&[0.5, 0.0], &[0.0, 0.0]);
    assert_eq!(c.theta_hat(), &[-0.5, -1.0]);
    assert_eq!(c.pending_feedback(), None);
    c.finish(&[0.5, 0.0], &[0.0, 0.0]); // nothing pending: no second update
    assert_eq!(c.theta_hat(), &[-0.5, -1.0]);
    c.reset();
    assert_eq!(c.theta_hat(), &[0.0, 0.0]);
    assert_eq!(regressor_step(&mut c, &two_channel_input(0)), u0);
}

/// Two coupled channels at the full capacity `<8, 8, 64>` (the simulator's and the C
/// library's type: the copies with run-time lengths) equal the sized `<2, 2, 2>`
/// controller (constant lengths) bit for bit: every law that takes two channels,
/// without safeguards, with all of them, and with per-channel input limits.
#[test]
fn p2_at_full_capacity_equals_sized_controller_bit_for_bit() {
    let truth = [0.1, -0.2];
    let mut truth_at = [0.0; 64];
    truth_at[..2].copy_from_slice(&truth);
    let laws: [(&str, RegressorLaw<2, 2>, RegressorLaw<8, 64>); 6] = [
        (
            "fel",
            RegressorLaw::Fel { alpha: -1.0 },
            RegressorLaw::Fel { alpha: -1.0 },
        ),
        (
            "composite aux",
            RegressorLaw::Composite {
                d: [0.25, 0.4],
                aux: Some(-0.5),
            },
            RegressorLaw::Composite {
                d: [0.25, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                aux: Some(-0.5),
            },
        ),
        (
            "inverse-model",
            RegressorLaw::InverseModel,
            RegressorLaw::InverseModel,
        ),
        ("fixed", RegressorLaw::Fixed, RegressorLaw::Fixed),
        (
            "normalized-gradient",
            RegressorLaw::NormalizedGradient { mu: 0.7 },
            RegressorLaw::NormalizedGradient { mu: 0.7 },
        ),
        (
            "oracle",
            RegressorLaw::Oracle {
                alpha: -1.0,
                d: [0.25, 0.4],
                theta: truth,
            },
            RegressorLaw::Oracle {
                alpha: -1.0,
                d: [0.25, 0.4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                theta: truth_at,
            },
        ),
    ];
    let gains: [&[f64]; 2] = [&[0.8, 1.0], &[0.5, 0.9]];
    for (name, law_s, law_c) in laws {
        for set in ["plain", "safeguards", "input limits"] {
            let mut s: RegressorController<2, 2, 2> = RegressorController::new(
                ErrorStructure::NormalForm,
                &gains,
                RegressorGain::diagonal(&[0.1, 0.2]).unwrap(),
                law_s,
            )
            .unwrap();
            let mut c: Box<RegressorController<8, 8, 64>> = Box::new(
                RegressorController::new(
                    ErrorStructure::NormalForm,
                    &gains,
                    RegressorGain::diagonal(&[0.1, 0.2]).unwrap(),
                    law_c,
                )
                .unwrap(),
            );
            match set {
                "safeguards" => {
                    s.set_safeguards(guards()).unwrap();
                    c.set_safeguards(guards()).unwrap();
                }
                "input limits" => {
                    s.set_input_limits(&[-0.5, -2.0], &[1.0, 0.8]).unwrap();
                    c.set_input_limits(&[-0.5, -2.0], &[1.0, 0.8]).unwrap();
                }
                _ => {}
            }
            let mut in_s = RegressorInput::<2, 2>::zeros();
            let mut in_c = Box::new(RegressorInput::<8, 64>::zeros());
            let (mut y, mut u1) = ([0.2_f64, -0.1], [0.0_f64, 0.0]);
            for k in 0..1500u64 {
                let phi = [[u1[0].sin(), 0.3 * y[1]], [0.2 * y[0], u1[1].sin()]];
                for i in 0..2 {
                    let (r, rp) = (xd(k + 13 * i as u64), xd(k + 1 + 13 * i as u64));
                    in_s.output[i] = y[i];
                    in_s.target[i] = r;
                    in_s.preview[i] = rp;
                    in_s.known[i] = 0.5 * y[i];
                    in_c.output[i] = y[i];
                    in_c.target[i] = r;
                    in_c.preview[i] = rp;
                    in_c.known[i] = 0.5 * y[i];
                    for (j, x) in phi[i].iter().enumerate() {
                        in_s.regressor[i][j] = -x;
                        in_c.regressor[i][j] = -x;
                    }
                }
                let us = regressor_step(&mut s, &in_s);
                let uc = regressor_step(&mut c, &in_c);
                let ctx = || format!("{name} {set}: step {k}");
                let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&us), bits(&uc[..2]), "u, {}", ctx());
                assert_eq!(bits(s.theta_hat()), bits(c.theta_hat()), "theta, {}", ctx());
                let (a, b) = (s.report(), c.report());
                for (field, x, z) in [
                    ("e", &a.e, &b.e),
                    ("u", &a.u, &b.u),
                    ("u_unsaturated", &a.u_unsaturated, &b.u_unsaturated),
                    ("u_ff", &a.u_ff, &b.u_ff),
                    ("u_fb", &a.u_fb, &b.u_fb),
                    ("u_ad", &a.u_ad, &b.u_ad),
                ] {
                    assert_eq!(bits(x), bits(&z[..2]), "{field}, {}", ctx());
                }
                for i in 0..2 {
                    assert_eq!(bits(&a.g[i]), bits(&b.g[i][..2]), "g, {}", ctx());
                }
                assert_eq!(
                    a.e1.map(|e| bits(&e)),
                    b.e1.map(|e| bits(&e[..2])),
                    "e1, {}",
                    ctx()
                );
                assert_eq!(
                    a.v.map(|v| bits(&v)),
                    b.v.map(|v| bits(&v[..2])),
                    "v, {}",
                    ctx()
                );
                assert_eq!(
                    a.signal.map(f64::to_bits),
                    b.signal.map(f64::to_bits),
                    "signal, {}",
                    ctx()
                );
                assert_eq!(a.frozen, b.frozen, "frozen, {}", ctx());
                assert!(s.theta_hat().iter().all(|t| t.is_finite()), "{}", ctx());
                for i in 0..2 {
                    assert!(us[i].is_finite(), "{}", ctx());
                    y[i] = -0.5 * y[i] + truth[0] * phi[i][0] + truth[1] * phi[i][1] + us[i];
                }
                u1 = us;
            }
        }
    }
}
