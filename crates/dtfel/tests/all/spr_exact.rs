//! The exact PR/SPR decision against dense sampling, lightly damped poles,
//! and the boundary cases of Definition 1.

use crate::common;

use common::{
    PoleKind, Rng, eval_error, golden_min, h_at, random_cluster_tf, random_tf, re_h, refined_min,
    sample_re, sample_re_on,
};
use dtfel::lti::{Poly, TransferFunction};
use dtfel::passivity::{SprSettings, Verdict, analyse, min_real_part};
use num_complex::Complex64;
use proptest::prelude::*;
use std::f64::consts::PI;

const DENSE: usize = 20_000;

fn settings() -> SprSettings {
    SprSettings {
        certificate: false,
        ..SprSettings::default()
    }
}

fn verdict(h: &TransferFunction) -> Verdict {
    analyse(h, &settings()).unwrap()
}

fn tf(num: &[f64], den: &[f64]) -> TransferFunction {
    TransferFunction::new(num, den).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// Orders 1..8, stable and unstable, biproper and strictly proper: the
    /// exact minimum is a lower bound of 20k samples (up to rounding) and
    /// equals the golden-section refinement of the best sample to 1e-8.
    #[test]
    fn min_re_below_dense_sampling_and_equal_to_refined(
        seed in any::<u64>(), n in 1usize..=8, stable in any::<bool>()
    ) {
        let mut rng = Rng::new(seed);
        let kind = if stable { PoleKind::Stable } else { PoleKind::Unstable };
        let h = random_tf(&mut rng, n, kind, 0.01);
        let v = verdict(&h);
        prop_assert_eq!(v.stable, stable);
        let min = v.min_re.expect("no unit-circle poles: min_re is defined");
        let theta = v.theta_at_min.unwrap();
        prop_assert!((0.0..=PI).contains(&theta));
        let s = sample_re(&h, DENSE);
        let scale = s.scale;
        let slack = 1e-12 * scale + eval_error(&h, s.argmin) + eval_error(&h, theta);
        prop_assert!(min <= s.min + slack,
            "exact min {min} above sampled min {} (scale {scale}, slack {slack}) for {:?}", s.min, h);
        let (t_ref, v_ref) = refined_min(&h, &s);
        let tol = 1e-8 * scale + eval_error(&h, t_ref) + eval_error(&h, theta);
        prop_assert!((min - v_ref).abs() <= tol,
            "exact min {min} at {theta} vs refined {v_ref} at {t_ref} (scale {scale}) for {:?}", h);
        // The reported angle attains the reported minimum.
        let at = re_h(&h, theta);
        prop_assert!((at - min).abs() <= 1e-10 * scale + 2.0 * eval_error(&h, theta),
            "Re H(theta_at_min = {theta}) = {at}, min_re = {min}, bound {} (scale {scale}) for {:?}", eval_error(&h, theta), h);
    }

    /// Stable systems shifted so that about half are SPR: the verdict agrees
    /// with the sign of the sampled minimum wherever |min| > 1e-6 (relative to
    /// the scale of H). Unstable systems are never PR nor SPR.
    #[test]
    fn spr_verdict_agrees_with_sampling(
        seed in any::<u64>(), n in 1usize..=8, stable in any::<bool>()
    ) {
        let mut rng = Rng::new(seed);
        let kind = if stable { PoleKind::Stable } else { PoleKind::Unstable };
        let g = random_tf(&mut rng, n, kind, 0.01);
        let sg = sample_re(&g, 2_000);
        // Shift so the minimum lands in [-0.3, 0.3] * scale.
        let h = g.shifted(-sg.min + rng.uniform(-0.3, 0.3) * sg.scale);
        let v = verdict(&h);
        let s = sample_re(&h, DENSE);
        if !stable {
            prop_assert!(!v.positive_real && !v.strictly_positive_real);
        } else if s.min.abs() > 1e-6 * s.scale {
            let sampled_spr = s.min > 0.0;
            prop_assert_eq!(v.strictly_positive_real, sampled_spr,
                "sampled min {} (scale {}), exact {:?}, for {:?}", s.min, s.scale, v.min_re, h);
            prop_assert_eq!(v.positive_real, sampled_spr);
        }
    }

}

proptest! {
    // Each case samples 20k + 20k points: fewer cases.
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// A lightly damped pair (radius 1 - 1e-6) adds a dip of depth ~10 and
    /// width ~1e-6 to a comfortably SPR background: a 1000-point grid, and even
    /// the 20k-point one, see SPR; the exact test finds the dip, and its
    /// minimum agrees with a dense local sampling around the pole angle.
    #[test]
    fn lightly_damped_pair_dip_found(seed in any::<u64>(), bg_order in 0usize..=3) {
        let mut rng = Rng::new(seed);
        let h = lightly_damped(&mut rng, bg_order, 1.0);
        let (angle, delta) = (h.1, h.2);
        let h = h.0;
        let coarse = sample_re(&h, 1_000);
        prop_assume!(coarse.min > 0.0);
        let dense = sample_re(&h, DENSE);
        let v = verdict(&h);
        prop_assert!(v.stable);
        let min = v.min_re.unwrap();
        prop_assert!(min < 0.0, "dip missed: exact min {min}, coarse {}, pole angle {angle}", coarse.min);
        prop_assert!(!v.positive_real && !v.strictly_positive_real);
        // Local dense sampling over +-50 widths around the pole angle.
        let local = sample_re_on(&h, angle - 50.0 * delta, angle + 50.0 * delta, 20_001);
        let (t_ref, local_ref) = golden_min(|t| re_h(&h, t), local.argmin - local.step, local.argmin + local.step);
        let scale = local.scale;
        prop_assert!(local.min < 0.0);
        let slack = 1e-12 * scale + eval_error(&h, local.argmin) + eval_error(&h, v.theta_at_min.unwrap());
        prop_assert!(min <= local.min + slack, "exact {min} above local sampling {} at {} for {:?}", local.min, local.argmin, h);
        let tol = 1e-8 * scale + eval_error(&h, t_ref) + eval_error(&h, v.theta_at_min.unwrap());
        prop_assert!((min - local_ref).abs() <= tol, "exact {min} at {:?} vs refined {local_ref} near {} for {:?}", v.theta_at_min, local.argmin, h);
        prop_assert!((v.theta_at_min.unwrap() - angle).abs() <= 20.0 * delta);
        // A global grid sees the dip only if a sample falls within a few
        // widths of the pole angle: its minimum is no better than the exact one.
        prop_assert!(dense.min >= min - slack);
    }

    /// The same lightly damped pair with the residue turned around makes a
    /// narrow peak, not a dip: the minimum is the background's, SPR holds.
    #[test]
    fn lightly_damped_peak_keeps_spr(seed in any::<u64>(), bg_order in 0usize..=3) {
        let mut rng = Rng::new(seed);
        let (h, _, _) = lightly_damped(&mut rng, bg_order, -1.0);
        let v = verdict(&h);
        let s = sample_re(&h, DENSE);
        let (_, r) = refined_min(&h, &s);
        prop_assert!(v.strictly_positive_real);
        prop_assert!((v.min_re.unwrap() - r).abs() <= 1e-8 * s.scale.max(1.0));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(100))]

    /// Poles clustered at about the same angle (3..8 of them, radii within a
    /// band of 0.15): the critical points of Re H are then badly conditioned
    /// (groups of them come out complex or move by 0.1), yet the minimum must
    /// still match dense sampling.
    #[test]
    fn clustered_poles_minimum_found(seed in any::<u64>()) {
        let mut rng = Rng::new(seed);
        let h = random_cluster_tf(&mut rng);
        check_min_against_sampling(&h)?;
    }
}

/// The exact minimum against 20k samples refined by golden section.
fn check_min_against_sampling(h: &TransferFunction) -> Result<(), TestCaseError> {
    let v = verdict(h);
    let min = v.min_re.unwrap();
    let theta = v.theta_at_min.unwrap();
    let s = sample_re(h, DENSE);
    let (t_ref, v_ref) = refined_min(h, &s);
    let slack = 1e-12 * s.scale + eval_error(h, s.argmin) + eval_error(h, theta);
    prop_assert!(
        min <= s.min + slack,
        "exact {min} above sampled {} for {:?}",
        s.min,
        h
    );
    let tol = 1e-8 * s.scale + eval_error(h, t_ref) + eval_error(h, theta);
    prop_assert!(
        (min - v_ref).abs() <= tol,
        "exact {min} at {theta} vs refined {v_ref} at {t_ref} (scale {}) for {:?}",
        s.scale,
        h
    );
    if v.stable && s.min.abs() > 1e-6 * s.scale {
        prop_assert_eq!(v.strictly_positive_real, s.min > 0.0);
    }
    Ok(())
}

/// Found by `spr_verdict_agrees_with_sampling`: four real poles at 0.81..0.92
/// and a pair at 0.907, all near z = -1. The roots of the critical-point
/// polynomial near x = -1 came out as complex pairs off by 0.05, and no seed
/// reached the dip at theta ~ 3.06 (Re H ~ -762 there, against +30940 at the
/// best candidate): the system was reported SPR.
#[test]
fn clustered_poles_near_minus_one_dip_found() {
    let h = tf(
        &[
            -43308.40644842631,
            -221850.23094563032,
            -479965.7301262953,
            -561631.0014874717,
            -374969.510413112,
            -135529.7069804152,
            -20856.48584280804,
            -83.11898365874937,
        ],
        &[
            -1.3682422259384397,
            -7.00891301958851,
            -15.163554441658139,
            -17.743604871408895,
            -11.846409500142805,
            -4.28178922215703,
            -0.6589188325088827,
            -0.002760629349912554,
        ],
    );
    let s = sample_re(&h, DENSE);
    assert!(s.min < 0.0);
    let v = verdict(&h);
    assert!(v.stable);
    assert!(!v.strictly_positive_real && !v.positive_real, "{v:?}");
    check_min_against_sampling(&h).unwrap();
}

/// Found by `clustered_poles_minimum_found`: eight poles at 0.79..0.87 near
/// z = 1. Re H has a local maximum at theta = 0 and its minimum at theta ~
/// 0.0035; the critical point there was clamped to theta = 0, where the slope
/// is zero by symmetry, and the descent stopped at the maximum (2.4 too high).
#[test]
fn minimum_beside_a_maximum_at_theta_zero_found() {
    let h = tf(
        &[
            0.23247354705300882,
            -0.6939013942397789,
            -0.06594679889215116,
            0.12182306192326964,
            -0.3839836898584261,
            0.5591955106159945,
            0.11968480913526336,
            0.02630998554422792,
        ],
        &[
            1.0,
            -6.610237868620725,
            19.117645583927686,
            -31.596217491036633,
            32.638963559184916,
            -21.5792922071984,
            8.917365949615583,
            -2.105791287914333,
            0.2175646189965071,
        ],
    );
    let s = sample_re(&h, DENSE);
    let (t_ref, _) = refined_min(&h, &s);
    assert!(t_ref > 0.0, "the minimum is not at the end");
    assert!(re_h(&h, t_ref) < re_h(&h, 0.0));
    check_min_against_sampling(&h).unwrap();
}

/// `H = B(z) + T(z)`: `B` a comfortably SPR background (`1 +` a small random
/// stable part of order `bg_order`), `T` a lightly damped pair at radius
/// `r = 1 - 1e-6` and a random angle, whose residue `c = -sign kappa e^{j a}`
/// gives `Re T ~ -sign kappa (1-r) / ((1-r)^2 + (theta-a)^2)` near `theta = a`:
/// a dip (`sign = 1`) or a peak (`sign = -1`) of height `kappa / (1-r) = 10`.
/// Returns `(H, angle, 1 - r)`.
fn lightly_damped(rng: &mut Rng, bg_order: usize, sign: f64) -> (TransferFunction, f64, f64) {
    let delta = 1e-6;
    let r = 1.0 - delta;
    let angle = rng.uniform(0.05, PI - 0.05);
    let kappa = 10.0 * delta;
    let p = Complex64::from_polar(r, angle);
    let c = -Complex64::from_polar(sign * kappa, angle);
    // c/(z-p) + conj: [2 Re(c) z - 2 Re(c conj(p))] / (z^2 - 2 r cos(a) z + r^2)
    let t_num = Poly::new(vec![2.0 * c.re, -2.0 * (c * p.conj()).re]).unwrap();
    let t_den = Poly::from_roots(&[p, p.conj()], 1.0);
    // Background: 1 + 0.2 * (random stable, |.| <= 1 on the circle after scaling).
    let (b_num, b_den) = if bg_order == 0 {
        (Poly::constant(1.0), Poly::constant(1.0))
    } else {
        let g = random_tf(rng, bg_order, PoleKind::Stable, 0.3);
        let s = sample_re(&g, 2_000).scale;
        let g = TransferFunction::from_polys(g.num().scale(0.2 / s), g.den().clone()).unwrap();
        let b = g.shifted(1.0);
        (b.num().clone(), b.den().clone())
    };
    let num = b_num.mul(&t_den).lin_comb(1.0, &t_num.mul(&b_den), 1.0);
    let den = b_den.mul(&t_den);
    (
        TransferFunction::from_polys(num, den).unwrap(),
        angle,
        delta,
    )
}

// ---------- boundary cases ----------

#[test]
fn paper_d_touches_zero_at_pi() {
    // First order: G = K1/(z + K1), the paper's d = -G(-1) = K1/(1 - K1); for
    // 0 < K1 < 1 the minimum of Re(G + d) is 0, at theta = pi exactly.
    let mut rng = Rng::new(1);
    for _ in 0..50 {
        let k1 = rng.uniform(0.01, 0.99);
        let d = dtfel::gains::ErrorModel::new(&[k1])
            .unwrap()
            .paper_feedthrough()
            .unwrap();
        assert!((d - k1 / (1.0 - k1)).abs() <= 1e-12 * (1.0 + d.abs()));
        // H = K1/(z + K1) + d = (d z + K1 (1 + d)) / (z + K1).
        let h_direct = tf(&[d, k1 * (1.0 + d)], &[1.0, k1]);
        assert!((h_direct.eval(Complex64::new(-1.0, 0.0))).norm() <= 1e-12 * (1.0 + d));
        let v = verdict(&h_direct);
        assert!(v.positive_real, "K1 = {k1}: {v:?}");
        assert!(!v.strictly_positive_real);
        assert!(
            (v.theta_at_min.unwrap() - PI).abs() <= 1e-6,
            "argmin {:?}",
            v.theta_at_min
        );
        assert!(v.min_re.unwrap().abs() <= 1e-12 * (1.0 + d));
        // Sampling agrees: nonnegative everywhere, smallest at pi.
        let s = sample_re(&h_direct, 2_000);
        assert!(s.min >= -1e-12 && s.argmin == PI);
    }
}

#[test]
fn touching_zero_inside_the_band_is_pr_not_spr() {
    // Re H = (cos theta - x0)^2 exactly: H = [(1/2 + x0^2) z^2 - 2 x0 z + 1/2] / z^2.
    let mut rng = Rng::new(2);
    for _ in 0..30 {
        let x0 = rng.uniform(-0.95, 0.95);
        let h = tf(&[0.5 + x0 * x0, -2.0 * x0, 0.5], &[1.0, 0.0, 0.0]);
        for t in [0.3, 1.1, 2.5] {
            assert!((re_h(&h, t) - (t.cos() - x0).powi(2)).abs() < 1e-14);
        }
        let v = verdict(&h);
        assert!(
            v.positive_real && !v.strictly_positive_real,
            "x0 = {x0}: {v:?}"
        );
        assert!(v.min_re.unwrap().abs() <= 1e-12);
        // A tangency: the argmin is only determined to ~sqrt(eps).
        assert!((v.theta_at_min.unwrap() - x0.acos()).abs() <= 1e-6);
        // Lifted by 1e-6 it is SPR, lowered by 1e-6 not PR.
        assert!(verdict(&h.shifted(1e-6)).strictly_positive_real);
        let low = verdict(&h.shifted(-1e-6));
        assert!(!low.positive_real && !low.strictly_positive_real);
    }
}

#[test]
fn integrator_with_zero_at_minus_one_is_pr_not_spr() {
    // (z+1)/(z-1) = -j cot(theta/2) on the circle: lossless; residue 2 at z = 1.
    let h = tf(&[1.0, 1.0], &[1.0, -1.0]);
    let v = verdict(&h);
    assert!(!v.stable);
    assert_eq!(v.unit_circle_poles.len(), 1);
    assert!(v.positive_real, "{v:?}");
    assert!(!v.strictly_positive_real);
    assert!(v.min_re.unwrap().abs() <= 1e-12);
    // Lossless: Re H = 0 wherever defined.
    for t in [0.1, 1.0, 2.0, 3.0] {
        let z = Complex64::from_polar(1.0, t);
        assert!(re_h(&h, t).abs() < 1e-14 * h_at(&h, z).norm().max(1.0));
    }
    // Plus an SPR part it is still only PR (a pole on the circle).
    let h2 = h.shifted(0.5);
    let v2 = verdict(&h2);
    assert!(v2.positive_real && !v2.strictly_positive_real);
    assert!((v2.min_re.unwrap() - 0.5).abs() <= 1e-10);
}

#[test]
fn pure_integrator_is_not_pr() {
    // 1/(z-1): positive residue, but Re H = -1/2 on the circle.
    let h = tf(&[1.0], &[1.0, -1.0]);
    for t in [0.2, 1.0, 3.0] {
        assert!((re_h(&h, t) + 0.5).abs() < 1e-14);
    }
    let v = verdict(&h);
    assert!(!v.positive_real && !v.strictly_positive_real, "{v:?}");
    assert!((v.min_re.unwrap() + 0.5).abs() <= 1e-10);
    // z/(z-1) = 1/(1 - 1/z): Re = 1/2: PR (residue 1 at z = 1), not SPR.
    let h = tf(&[1.0, 0.0], &[1.0, -1.0]);
    let v = verdict(&h);
    assert!(v.positive_real && !v.strictly_positive_real, "{v:?}");
    assert!((v.min_re.unwrap() - 0.5).abs() <= 1e-10);
}

#[test]
fn unit_circle_pole_with_negative_residue_is_not_pr() {
    // -(z+1)/(z-1): Re H = 0 but the residue at z = 1 is -2.
    let v = verdict(&tf(&[-1.0, -1.0], &[1.0, -1.0]));
    assert!(!v.positive_real && !v.strictly_positive_real, "{v:?}");
    // (z-1)/(z+1) = j tan(theta/2): residue at -1 is -2, Res/p = 2 > 0: PR.
    let v = verdict(&tf(&[1.0, -1.0], &[1.0, 1.0]));
    assert!(v.positive_real && !v.strictly_positive_real, "{v:?}");
    // -(z-1)/(z+1): Res/p = -2: not PR.
    let v = verdict(&tf(&[-1.0, 1.0], &[1.0, 1.0]));
    assert!(!v.positive_real, "{v:?}");
    // A pair on the circle with the wrong sign: -(z^2 - 1)/(z^2 + 1).
    let v = verdict(&tf(&[-1.0, 0.0, 1.0], &[1.0, 0.0, 1.0]));
    assert!(!v.positive_real, "{v:?}");
}

#[test]
fn double_unit_circle_pole_is_not_pr() {
    // (z+1)^2/(z-1)^2 = -cot^2(theta/2) <= 0, a double pole at z = 1.
    let v = verdict(&tf(&[1.0, 2.0, 1.0], &[1.0, -2.0, 1.0]));
    assert!(!v.positive_real && !v.strictly_positive_real, "{v:?}");
    // A double pole plus a large constant is still not PR (Definition 1: simple poles).
    let v = verdict(&tf(&[1.0, 2.0, 1.0], &[1.0, -2.0, 1.0]).shifted(100.0));
    assert!(!v.positive_real, "{v:?}");
    // A double pair at +-j: z^4 / (z^2 + 1)^2.
    let den = Poly::new(vec![1.0, 0.0, 1.0]).unwrap();
    let den2 = den.mul(&den);
    let num = Poly::new(vec![1.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    let v = verdict(&TransferFunction::from_polys(num, den2).unwrap());
    assert!(!v.positive_real, "{v:?}");
}

#[test]
fn lossless_pair_is_pr_not_spr() {
    // (z^2 - 1)/(z^2 + 1) = j tan(theta) on the circle; residues at +-j give
    // Res/p = 1 > 0.
    let h = tf(&[1.0, 0.0, -1.0], &[1.0, 0.0, 1.0]);
    for t in [0.2, 1.0, 2.0, 2.9] {
        let z = Complex64::from_polar(1.0, t);
        assert!(re_h(&h, t).abs() < 1e-14 * h_at(&h, z).norm().max(1.0));
    }
    let v = verdict(&h);
    assert_eq!(v.unit_circle_poles.len(), 2);
    assert!(v.positive_real && !v.strictly_positive_real, "{v:?}");
    // (z^2 + 1)/(z^2 - 1) = -j cot(theta): poles at +-1, Res/p = 1.
    let v = verdict(&tf(&[1.0, 0.0, 1.0], &[1.0, 0.0, -1.0]));
    assert!(v.positive_real && !v.strictly_positive_real, "{v:?}");
    // A lossless pair at a random angle: (z^2 - 1)/(z^2 - 2 cos(a) z + 1).
    let mut rng = Rng::new(3);
    for _ in 0..10 {
        let a = rng.uniform(0.2, PI - 0.2);
        let h = tf(&[1.0, 0.0, -1.0], &[1.0, -2.0 * a.cos(), 1.0]);
        assert!(re_h(&h, 0.5 * a).abs() < 1e-12);
        let v = verdict(&h);
        assert!(
            v.positive_real && !v.strictly_positive_real,
            "a = {a}: {v:?}"
        );
    }
}

#[test]
fn z_over_z2_plus_1_is_not_pr() {
    // z/(z^2+1) = 1/(2 cos theta) on the circle: negative on (pi/2, pi);
    // Res/p at z = j is -j/2, not real.
    let h = tf(&[1.0, 0.0], &[1.0, 0.0, 1.0]);
    assert!(re_h(&h, 2.0) < 0.0);
    let v = verdict(&h);
    assert!(!v.positive_real && !v.strictly_positive_real, "{v:?}");
    // Nor is any shift of it: the pole at j keeps a non-real Res/p.
    assert!(!verdict(&h.shifted(10.0)).positive_real);
}

#[test]
fn constants_and_static_gains() {
    let v = verdict(&tf(&[2.0], &[1.0]));
    assert!(v.stable && v.strictly_positive_real);
    assert_eq!(v.min_re, Some(2.0));
    let v = verdict(&tf(&[0.0], &[1.0, 0.5]));
    assert!(v.positive_real && !v.strictly_positive_real);
    let v = verdict(&tf(&[-1.0], &[3.0]));
    assert!(!v.positive_real);
}

#[test]
fn min_real_part_refuses_unit_circle_poles() {
    assert!(min_real_part(&tf(&[1.0, 1.0], &[1.0, -1.0])).is_err());
    let ext = min_real_part(&tf(&[1.0, 0.0], &[1.0, -0.5])).unwrap();
    // z/(z - 0.5) = 1/(1 - 0.5/z): Re min at theta = pi: 1/1.5.
    assert!((ext.min - 1.0 / 1.5).abs() <= 1e-14);
    assert!((ext.theta_at_min - PI).abs() <= 1e-9);
}

#[test]
fn normalisation_does_not_change_the_verdict() {
    let mut rng = Rng::new(4);
    for _ in 0..40 {
        let n = rng.int(1, 6);
        let h = random_tf(&mut rng, n, PoleKind::Stable, 0.05);
        let s = rng.sign() * rng.log_uniform(1e-3, 1e3);
        let scaled = TransferFunction::from_polys(h.num().scale(s), h.den().scale(s)).unwrap();
        let (a, b) = (verdict(&h), verdict(&scaled));
        assert_eq!(a.strictly_positive_real, b.strictly_positive_real);
        assert!(
            (a.min_re.unwrap() - b.min_re.unwrap()).abs()
                <= 1e-12 * (1.0 + a.min_re.unwrap().abs())
        );
        let z = Complex64::from_polar(1.3, 0.4);
        assert!((h_at(&h, z) - h_at(&scaled, z)).norm() < 1e-12 * (1.0 + h_at(&h, z).norm()));
    }
}
