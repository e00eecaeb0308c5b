//! The facts of docs/theory.md (section 6) and the errata (section 9) that concern the analysis, each
//! computed here (nothing pasted but the claims being checked).

use crate::common;

use common::{PoleKind, Rng, eval_error, random_schur_gains, random_tf, refined_min, sample_re};
use dtfel::Error;
use dtfel::gains::{ErrorModel, Feedthrough, PaperConditions};
use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, analyse, theorem2};
use nalgebra::{DMatrix, DVector, RowDVector};
use num_complex::Complex64;
use std::f64::consts::PI;

fn no_cert() -> SprSettings {
    SprSettings {
        certificate: false,
        ..SprSettings::default()
    }
}

/// `(A, b, c)` of model (19) written out here, and `c (A + I)^-1 b`.
fn model19(kp: f64, kd: f64) -> (DMatrix<f64>, DVector<f64>, RowDVector<f64>) {
    (
        DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -kp, -kd]),
        DVector::from_vec(vec![0.0, 1.0]),
        RowDVector::from_vec(vec![kp, kd]),
    )
}

/// Theorem 2's three matrix expressions for model (19), computed here:
/// `(d, c (A+I)^-2 b, 2 c (A+I)^-1 (A-I) (A+I)^-2 b)`.
fn theorem2_by_hand(kp: f64, kd: f64) -> (f64, f64, f64) {
    let (a, b, c) = model19(kp, kd);
    let i = DMatrix::<f64>::identity(2, 2);
    let inv = (&a + &i).try_inverse().unwrap();
    let d = (&c * &inv * &b)[(0, 0)];
    let ii = (&c * &inv * &inv * &b)[(0, 0)];
    let iii = 2.0 * (&c * &inv * (&a - &i) * &inv * &inv * &b)[(0, 0)];
    (d, ii, iii)
}

/// The paper's (23) and (24), as printed, evaluated here.
fn paper_23(kp: f64, kd: f64) -> f64 {
    -(2.0 * kp - kd) / (-kd + 1.0 + kp).powi(2)
}
fn paper_24(kp: f64, kd: f64) -> f64 {
    -2.0 * (-3.0 * kd * kp - 4.0 * kp + 4.0 * kp * kp + kd * kd + kd) / (-kd + 1.0 + kp).powi(3)
}

/// Schur stability of `z^2 + Kd z + Kp` from its roots (not Jury's test).
fn schur_by_roots(kp: f64, kd: f64) -> (bool, f64) {
    let disc = Complex64::new(kd * kd - 4.0 * kp, 0.0).sqrt();
    let r1 = (-kd + disc) / 2.0;
    let r2 = (-kd - disc) / 2.0;
    let rmax = r1.norm().max(r2.norm());
    (rmax < 1.0, rmax)
}

#[test]
fn paper_d_makes_h_minus_one_zero() {
    // Random Schur gains, m = 1..6: H(-1) = G(-1) + d = 0, so H is at best PR.
    let mut rng = Rng::new(11);
    for _ in 0..120 {
        let m = rng.int(1, 6);
        let (gains, _) = random_schur_gains(&mut rng, m, 0.98);
        let model = ErrorModel::new(&gains).unwrap();
        let d = model.paper_feedthrough().unwrap();
        // d = c (A + I)^-1 b by a matrix solve here.
        let ss = model.state_space(0.0);
        let api = &ss.a + DMatrix::<f64>::identity(m, m);
        let x = api.lu().solve(&ss.b).unwrap();
        let d_matrix = (&ss.c * x)[(0, 0)];
        assert!(
            (d - d_matrix).abs() <= 1e-9 * (1.0 + d.abs()),
            "d {d} vs c(A+I)^-1 b {d_matrix}"
        );
        let h = model.transfer_function(d);
        let at_minus_one = h.eval(Complex64::new(-1.0, 0.0));
        let scale = 1.0
            + d.abs()
            + model
                .strictly_proper()
                .eval(Complex64::new(-1.0, 0.0))
                .norm();
        assert!(
            at_minus_one.norm() <= 1e-10 * scale,
            "H(-1) = {at_minus_one} for gains {gains:?}"
        );
        let v = analyse(&h, &no_cert()).unwrap();
        assert!(v.stable);
        assert!(
            !v.strictly_positive_real,
            "paper's d gave SPR for {gains:?}: {v:?}"
        );
        assert!(v.min_re.unwrap() <= v.tolerance + eval_error(&h, PI));
    }
}

#[test]
fn mean_of_re_h_equals_feedthrough() {
    // Trapezoidal rule on the circle (spectrally accurate for analytic
    // periodic functions): with poles at |p| <= 0.95 and 4096 points the
    // quadrature error is below 0.95^4096.
    let mut rng = Rng::new(12);
    let k = 4096;
    for _ in 0..60 {
        let n = rng.int(1, 8);
        let h = random_tf(&mut rng, n, PoleKind::Stable, 0.05);
        let mut sum = 0.0;
        let mut scale: f64 = 0.0;
        for i in 0..k {
            let z = Complex64::from_polar(1.0, 2.0 * PI * i as f64 / k as f64);
            let v = common::h_at(&h, z);
            sum += v.re;
            scale = scale.max(v.norm());
        }
        let mean = sum / k as f64;
        let d = h.num().coeff_of_power(n) / h.den().leading();
        assert_eq!(h.feedthrough(), d);
        assert!(
            (mean - d).abs() <= 1e-11 * scale.max(1.0),
            "mean {mean} vs d {d}"
        );
    }
    // For an error model: mean of Re(G + d) = d.
    let model = ErrorModel::new(&[0.8, 1.0]).unwrap();
    let d = 0.37;
    let h = model.transfer_function(d);
    let mean: f64 = (0..k)
        .map(|i| h.freq_response(2.0 * PI * i as f64 / k as f64).re)
        .sum::<f64>()
        / k as f64;
    assert!((mean - d).abs() <= 1e-12);
}

#[test]
fn strictly_proper_stable_is_never_pr() {
    // Mean of Re G is 0 (previous test), so unless Re G = 0 everywhere its
    // minimum is negative (erratum 4 (docs/theory.md, section 9)).
    let mut rng = Rng::new(13);
    for _ in 0..80 {
        let n = rng.int(1, 8);
        let g = loop {
            let g = random_tf(&mut rng, n, PoleKind::Stable, 0.01);
            if g.is_strictly_proper() {
                break g;
            }
        };
        let v = analyse(&g, &no_cert()).unwrap();
        let min = v.min_re.unwrap();
        let s = sample_re(&g, 4_000);
        assert!(s.min < 0.0);
        assert!(
            min < 0.0 && min <= s.min + eval_error(&g, s.argmin),
            "strictly proper with min Re {min}"
        );
        assert!(!v.positive_real && !v.strictly_positive_real);
    }
    // Every error model's G = c (zI - A)^-1 b as well (m = 1..6).
    for _ in 0..40 {
        let m = rng.int(1, 6);
        let (gains, _) = random_schur_gains(&mut rng, m, 0.95);
        let g = ErrorModel::new(&gains).unwrap().strictly_proper();
        assert!(g.is_strictly_proper());
        let v = analyse(&g, &no_cert()).unwrap();
        assert!(
            v.min_re.unwrap() < 0.0 && !v.positive_real,
            "gains {gains:?}"
        );
    }
}

#[test]
fn pr_iff_schur_and_24_and_kd_nonnegative() {
    // Random (Kp, Kd), d = paper: PR <=> Schur and (24) and Kd >= 0,
    // skipping points within 1e-9 of any of these boundaries.
    let mut rng = Rng::new(14);
    let (mut checked, mut pr_count, mut skipped) = (0, 0, 0);
    for i in 0..3_000 {
        let (kp, kd) = if i % 2 == 0 {
            (rng.uniform(-1.5, 1.5), rng.uniform(-2.5, 2.5))
        } else {
            // Half the points in the Schur triangle, where PR can hold.
            let kp = rng.uniform(-1.0, 1.0);
            (kp, rng.uniform(-(1.0 + kp), 1.0 + kp))
        };
        let den = 1.0 - kd + kp;
        let num24 = -3.0 * kd * kp - 4.0 * kp + 4.0 * kp * kp + kd * kd + kd;
        let near = (kp.abs() - 1.0).abs() < 1e-9
            || (kd.abs() - (1.0 + kp)).abs() < 1e-9
            || kd.abs() < 1e-9
            || num24.abs() < 1e-9
            || den.abs() < 1e-9;
        if near {
            skipped += 1;
            continue;
        }
        let (schur, _) = schur_by_roots(kp, kd);
        let c24 = paper_24(kp, kd) <= 0.0;
        let expected = schur && c24 && kd >= 0.0;
        let model = ErrorModel::new(&[kp, kd]).unwrap();
        assert_eq!(model.is_schur(), schur, "Jury vs roots at ({kp}, {kd})");
        let d = model.paper_feedthrough().unwrap();
        let v = analyse(&model.transfer_function(d), &no_cert()).unwrap();
        assert_eq!(
            v.positive_real, expected,
            "(Kp, Kd) = ({kp}, {kd}): PR {}, Schur {schur}, (24) {c24}, min_re {:?}",
            v.positive_real, v.min_re
        );
        // The library's closed form says the same as the printed one.
        assert_eq!(PaperConditions::new(kp, kd).c24, c24);
        checked += 1;
        pr_count += expected as usize;
    }
    eprintln!(
        "PR <=> Schur & (24) & Kd >= 0: {checked} points checked ({pr_count} PR), {skipped} skipped"
    );
    assert!(pr_count > 200, "too few PR points to mean anything");
}

#[test]
fn schur_gains_with_d_above_d_star_are_spr() {
    let mut rng = Rng::new(15);
    for _ in 0..80 {
        let m = rng.int(1, 6);
        let (gains, _) = random_schur_gains(&mut rng, m, 0.97);
        let model = ErrorModel::new(&gains).unwrap();
        let d_star = model.critical_feedthrough().unwrap();
        // d* = -min Re G, against dense sampling refined.
        let g = model.strictly_proper();
        let s = sample_re(&g, 20_000);
        let (t, r) = refined_min(&g, &s);
        assert!(
            (d_star + r).abs() <= 1e-8 * s.scale + eval_error(&g, t),
            "d* {d_star} vs -min {}",
            -r
        );
        let delta = rng.log_uniform(1e-6, 1.0) * s.scale.max(1.0);
        let above = analyse(
            &model.transfer_function(d_star + delta),
            &SprSettings::default(),
        )
        .unwrap();
        assert!(
            above.strictly_positive_real,
            "d = d* + {delta} not SPR for {gains:?}: {above:?}"
        );
        let below = analyse(&model.transfer_function(d_star - delta), &no_cert()).unwrap();
        assert!(!below.positive_real, "d = d* - {delta} PR for {gains:?}");
        // The `spr` choice is d* + margin.
        let choice = Feedthrough::Spr { margin: delta };
        assert!(
            (model.feedthrough(choice).unwrap() - (d_star + delta)).abs()
                <= 1e-15 * (1.0 + d_star.abs())
        );
        let a = model.analyse(choice, &no_cert()).unwrap();
        assert!(a.verdict.strictly_positive_real && a.schur);
        assert_eq!(a.d_star, Some(d_star));
    }
}

#[test]
fn paper_jury_conditions_accept_unstable_3_2() {
    // (21)-(22) at (Kp, Kd) = (3, 2), i.e. gains [3, 2]: both hold...
    let pc = PaperConditions::new(3.0, 2.0);
    assert!(pc.c21 && pc.c22 && pc.jury_as_printed());
    // ...yet z^2 + 2 z + 3 has roots -1 +- j sqrt(2), |z| = sqrt(3) > 1.
    let model = ErrorModel::new(&[3.0, 2.0]).unwrap();
    assert!(!model.is_schur());
    let poles = model.poles().unwrap();
    for p in &poles {
        assert!((p.norm() - 3f64.sqrt()).abs() < 1e-12, "pole {p}");
        assert!((p.re + 1.0).abs() < 1e-12 && (p.im.abs() - 2f64.sqrt()).abs() < 1e-12);
    }
    let (schur, rmax) = schur_by_roots(3.0, 2.0);
    assert!(!schur && rmax > 1.7);
    // And with the paper's d it is neither PR nor SPR.
    let a = model.analyse(Feedthrough::Paper, &no_cert()).unwrap();
    assert!(!a.verdict.positive_real && !a.verdict.stable);
}

#[test]
fn closed_forms_23_24_equal_theorem2_matrix_form() {
    let mut rng = Rng::new(16);
    let mut n = 0;
    while n < 500 {
        let (kp, kd) = (rng.uniform(-3.0, 3.0), rng.uniform(-4.0, 4.0));
        let den = 1.0 - kd + kp;
        if den.abs() < 0.05 {
            continue; // away from the singular line A + I singular
        }
        n += 1;
        let (d, ii, iii) = theorem2_by_hand(kp, kd);
        let t2 = theorem2(&ErrorModel::new(&[kp, kd]).unwrap().state_space(0.0)).unwrap();
        let tol = |x: f64| 1e-9 * (1.0 + x.abs());
        assert!((t2.d - d).abs() <= tol(d));
        assert!((t2.ii_value - ii).abs() <= tol(ii));
        assert!((t2.iii_value - iii).abs() <= tol(iii));
        // The closed forms (23), (24) are (ii), (iii).
        assert!(
            (paper_23(kp, kd) - ii).abs() <= tol(ii),
            "(23) {} vs (ii) {ii}",
            paper_23(kp, kd)
        );
        assert!(
            (paper_24(kp, kd) - iii).abs() <= tol(iii),
            "(24) {} vs (iii) {iii}",
            paper_24(kp, kd)
        );
        let pc = PaperConditions::new(kp, kd);
        assert!((pc.v23.unwrap() - ii).abs() <= tol(ii));
        assert!((pc.v24.unwrap() - iii).abs() <= tol(iii));
        assert_eq!(pc.c23, t2.ii);
        assert_eq!(pc.c24, t2.iii);
        // Theorem 2 (i) is Schur stability.
        assert_eq!(t2.i_schur, schur_by_roots(kp, kd).0);
        // The paper's d is c (A + I)^-1 b = -G(-1).
        let model = ErrorModel::new(&[kp, kd]).unwrap();
        assert!((model.paper_feedthrough().unwrap() - d).abs() <= tol(d));
    }
}

#[test]
fn erratum2_counterexample_passes_theorem2_but_is_not_pr() {
    let (kp, kd) = (-0.4, -0.3);
    let model = ErrorModel::new(&[kp, kd]).unwrap();
    // Schur: z^2 - 0.3 z - 0.4 = (z - 0.8)(z + 0.5).
    let (schur, rmax) = schur_by_roots(kp, kd);
    assert!(schur && (rmax - 0.8).abs() < 1e-12);
    let t2 = theorem2(&model.state_space(0.0)).unwrap();
    assert!(t2.i_schur && t2.ii && t2.iii && t2.holds(), "{t2:?}");
    assert!(PaperConditions::new(kp, kd).all());
    // H(1) = G(1) + d with G(1) = (Kd + Kp)/(1 + Kd + Kp), d = -G(-1).
    let d = model.paper_feedthrough().unwrap();
    let g1 = (kd + kp) / (1.0 + kd + kp);
    let g_minus1 = (-kd + kp) / (1.0 - kd + kp);
    assert!((d + g_minus1).abs() < 1e-15);
    let h1_by_hand = g1 + d;
    let h = model.transfer_function(d);
    let h1 = h.eval(Complex64::new(1.0, 0.0));
    assert!(h1.im.abs() < 1e-15 && (h1.re - h1_by_hand).abs() < 1e-12);
    // erratum 2 (docs/theory.md, section 9) says H(1) = -2.22: confirm the claim, to its 2 decimals.
    assert!((h1.re - (-2.22)).abs() < 0.005, "H(1) = {}", h1.re);
    let v = analyse(&h, &no_cert()).unwrap();
    assert!(v.stable && !v.positive_real && !v.strictly_positive_real);
    assert!(v.min_re.unwrap() <= h1.re + 1e-12);
    // The missing condition: H(1) >= 0, i.e. Kd >= 0.
    assert!(kd < 0.0);
}

#[test]
fn erratum1_paper_conditions_imply_kp_below_one() {
    // On a grid over a box well beyond the Schur triangle: (21)-(24) together
    // never hold with |Kp| >= 1; (21)-(22) alone do.
    let (mut paper_pts, mut jury_outside) = (0, 0);
    for i in 0..=600 {
        for j in 0..=600 {
            let kp = -3.0 + 6.0 * i as f64 / 600.0;
            let kd = -5.0 + 10.0 * j as f64 / 600.0;
            let pc = PaperConditions::new(kp, kd);
            if pc.all() {
                paper_pts += 1;
                assert!(kp.abs() < 1.0, "(21)-(24) hold at Kp = {kp}, Kd = {kd}");
            }
            if pc.jury_as_printed() && kp.abs() >= 1.0 {
                jury_outside += 1;
            }
        }
    }
    assert!(
        paper_pts > 1000 && jury_outside > 1000,
        "{paper_pts} {jury_outside}"
    );
}

#[test]
fn erratum11_paper_gains_fail_23_24_in_either_order() {
    // K = [1 0.8] read as (Kp, Kd) = (1, 0.8) and as (0.8, 1).
    for (kp, kd) in [(1.0, 0.8), (0.8, 1.0)] {
        let pc = PaperConditions::new(kp, kd);
        assert!(!pc.c23 && !pc.c24, "({kp}, {kd}): {pc:?}");
    }
    // Literally (Kp, Kd) = (1, 0.8): poles on the unit circle.
    let model = ErrorModel::new(&[1.0, 0.8]).unwrap();
    for p in model.poles().unwrap() {
        assert!((p.norm() - 1.0).abs() < 1e-12);
    }
    assert!(!model.is_schur());
    assert!(matches!(
        model.critical_feedthrough(),
        Err(Error::UnitCirclePoles { .. })
    ));
    // The reading used by the scenarios, gains [0.8, 1.0]: |z| = sqrt(0.8).
    let model = ErrorModel::new(&[0.8, 1.0]).unwrap();
    assert!(model.is_schur());
    for p in model.poles().unwrap() {
        assert!((p.norm() - 0.8f64.sqrt()).abs() < 1e-12);
    }
    // K = [2 3] literally: z^2 + 3z + 2 = (z + 1)(z + 2), A + I singular.
    let model = ErrorModel::new(&[2.0, 3.0]).unwrap();
    assert_eq!(model.paper_feedthrough(), Err(Error::SingularFeedthrough));
}

#[test]
fn paper_feedthrough_undefined_when_a_plus_i_singular() {
    let model = ErrorModel::new(&[2.0, 3.0]).unwrap();
    let api = model.companion() + DMatrix::<f64>::identity(2, 2);
    assert!(api.determinant().abs() < 1e-15);
    assert_eq!(model.paper_feedthrough(), Err(Error::SingularFeedthrough));
    assert_eq!(
        model.feedthrough(Feedthrough::Paper),
        Err(Error::SingularFeedthrough)
    );
    assert!(matches!(
        model.analyse(Feedthrough::Paper, &no_cert()),
        Err(Error::SingularFeedthrough)
    ));
    assert!(theorem2(&model.state_space(0.0)).is_none());
    // m = 1, K1 = 1: A = [-1].
    assert_eq!(
        ErrorModel::new(&[1.0]).unwrap().paper_feedthrough(),
        Err(Error::SingularFeedthrough)
    );
    // Numbers and `spr` still work there (when no pole is on the circle).
    let model = ErrorModel::new(&[0.5, 1.5]).unwrap(); // z^2 + 1.5 z + 0.5 = (z + 1)(z + 0.5)
    assert_eq!(model.paper_feedthrough(), Err(Error::SingularFeedthrough));
    assert_eq!(model.feedthrough(Feedthrough::Value(0.3)), Ok(0.3));
}

#[test]
fn gains_and_feedthrough_inputs_are_validated() {
    let field = |e: Error| match e {
        Error::Invalid { field, .. } => field.to_string(),
        other => panic!("expected Invalid, got {other:?}"),
    };
    assert_eq!(field(ErrorModel::new(&[]).unwrap_err()), "gains");
    assert_eq!(
        field(ErrorModel::new(&[0.5, f64::NAN]).unwrap_err()),
        "gains"
    );
    assert_eq!(
        field(ErrorModel::with_name(&[f64::INFINITY], "controller.gains").unwrap_err()),
        "controller.gains"
    );
    assert_eq!(Feedthrough::parse("d", "paper"), Ok(Feedthrough::Paper));
    assert!(
        matches!(Feedthrough::parse("d", " spr "), Ok(Feedthrough::Spr { margin }) if margin == 0.1)
    );
    assert_eq!(
        Feedthrough::parse("d", "-0.25"),
        Ok(Feedthrough::Value(-0.25))
    );
    for bad in ["", "papr", "1e", "nan", "inf", "-inf"] {
        assert_eq!(
            field(Feedthrough::parse("--d", bad).unwrap_err()),
            "--d",
            "'{bad}'"
        );
    }
}

#[test]
fn gains_transfer_function_is_the_error_model() {
    // G(z) = (Km z^(m-1) + .. + K1) / (z^m + Km z^(m-1) + .. + K1) equals
    // c (zI - A)^-1 b of the companion form, and K1 multiplies the oldest sample.
    let mut rng = Rng::new(17);
    for _ in 0..30 {
        let m = rng.int(1, 6);
        let gains: Vec<f64> = (0..m).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let model = ErrorModel::new(&gains).unwrap();
        let a = model.companion();
        assert_eq!(a[(m - 1, 0)], -gains[0]);
        assert_eq!(a[(m - 1, m - 1)], -gains[m - 1]);
        let ss = model.state_space(0.4);
        let h: TransferFunction = model.transfer_function(0.4);
        for _ in 0..3 {
            let z = Complex64::from_polar(rng.uniform(1.2, 2.0), rng.uniform(-3.0, 3.0));
            let (x, y) = (ss.eval(z).unwrap(), h.eval(z));
            assert!((x - y).norm() <= 1e-10 * (1.0 + y.norm()));
        }
        // Recursion e(k+m) = -K E(k) + v: impulse response of A from the last state.
        let mut e = vec![0.0; m];
        e[m - 1] = 1.0; // e(k+n-1) = 1 after a unit v
        let next: f64 = -gains.iter().zip(&e).map(|(k, x)| k * x).sum::<f64>();
        let ae = &a * DVector::from_vec(e.clone());
        assert!((ae[m - 1] - next).abs() < 1e-15);
    }
}
