//! LTI toolkit: Jury's test against roots, realisations both ways, validation.

use crate::common;

use common::{PoleKind, Rng, coeff_distance, h_at, random_coeffs, random_tf};
use dtfel::Error;
use dtfel::lti::{Poly, StateSpace, TransferFunction, characteristic_polynomial, is_schur};
use nalgebra::{DMatrix, DVector, RowDVector};
use num_complex::Complex64;
use proptest::prelude::*;
use std::f64::consts::PI;

fn max_modulus(roots: &[Complex64]) -> f64 {
    roots.iter().map(|r| r.norm()).fold(0.0, f64::max)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    /// Polynomials built from known roots, many of them near the unit circle:
    /// Jury's verdict is `max |root| < 1`, except within 1e-9 of the boundary.
    #[test]
    fn jury_agrees_with_known_roots(seed in any::<u64>(), n in 1usize..=8) {
        let mut rng = Rng::new(seed);
        // Radii spread over [0.5, 1.5], with a good share right at the circle.
        let radius = |rng: &mut Rng| {
            if rng.coin(0.15) { 1.0 + rng.uniform(-1e-3, 1e-3) } else if rng.coin(0.2) { 1.0 + rng.uniform(-1e-7, 1e-7) } else { rng.uniform(0.5, 1.5) }
        };
        let mut roots = Vec::new();
        while roots.len() < n {
            let r = radius(&mut rng);
            if n - roots.len() >= 2 && rng.coin(0.5) {
                let p = Complex64::from_polar(r, rng.uniform(0.01, 3.13));
                roots.push(p);
                roots.push(p.conj());
            } else {
                roots.push(Complex64::new(rng.sign() * r, 0.0));
            }
        }
        let lead = rng.sign() * rng.uniform(0.2, 3.0);
        let p = Poly::from_roots(&roots, lead);
        let rmax = max_modulus(&roots);
        // Rounding the coefficients moves a root r by about
        // eps * sum |c_i| |r|^(n-i) / |p'(r)| (much more than eps near a
        // multiple root): roots closer to the circle than that, or than 1e-9,
        // are on the boundary as far as the coefficients can tell.
        let dp = p.derivative();
        let blur = |r: &Complex64| {
            let s: f64 = p.coeffs().iter().enumerate().map(|(i, c)| c.abs() * r.norm().powi((n - i) as i32)).sum();
            4.0 * f64::EPSILON * s / dp.eval_complex(*r).norm()
        };
        prop_assume!(roots.iter().all(|r| (r.norm() - 1.0).abs() > blur(r).max(1e-9)));
        prop_assert_eq!(is_schur(&p), rmax < 1.0, "roots {:?}, max |r| = {}", roots, rmax);
    }

    /// Random coefficients (roots unknown): Jury agrees with the computed roots.
    #[test]
    fn jury_agrees_with_computed_roots(seed in any::<u64>(), n in 1usize..=8) {
        let mut rng = Rng::new(seed);
        let mut c = random_coeffs(&mut rng, n);
        // Shrink toward stability half the time, so both verdicts occur.
        if rng.coin(0.5) {
            let s = rng.uniform(0.3, 1.2);
            for (k, v) in c.iter_mut().enumerate() {
                *v *= s.powi(k as i32);
            }
        }
        let p = Poly::new(c).unwrap();
        let roots = p.roots().unwrap();
        prop_assert_eq!(roots.len(), n);
        // Every computed root is a root (small backward residual).
        for r in &roots {
            let scale: f64 = p.coeffs().iter().enumerate().map(|(i, c)| c.abs() * r.norm().powi((n - i) as i32)).sum();
            prop_assert!(p.eval_complex(*r).norm() <= 1e-10 * scale, "root {} residual {}", r, p.eval_complex(*r).norm());
        }
        let rmax = max_modulus(&roots);
        prop_assume!((rmax - 1.0).abs() > 1e-9);
        prop_assert_eq!(is_schur(&p), rmax < 1.0, "coeffs {:?}, max |r| = {}", p.coeffs(), rmax);
    }

    /// tf -> ss -> tf gives back the normalised coefficients (relative 1e-8),
    /// and both realisations evaluate to H(z) at random points.
    #[test]
    fn tf_ss_tf_round_trip(seed in any::<u64>(), n in 1usize..=8, stable in any::<bool>()) {
        let mut rng = Rng::new(seed);
        let kind = if stable { PoleKind::Stable } else { PoleKind::Unstable };
        let h = random_tf(&mut rng, n, kind, 0.01);
        let ss = h.to_state_space();
        prop_assert_eq!(ss.order(), n);
        let back = ss.to_tf().unwrap().normalized();
        let hn = h.normalized();
        let dn = coeff_distance(back.num().coeffs(), hn.num().coeffs());
        let dd = coeff_distance(back.den().coeffs(), hn.den().coeffs());
        // The numerator is compared relative to the larger of its own scale and
        // the denominator's (N - dD is formed from both).
        let amax = |c: &[f64]| c.iter().map(|x| x.abs()).fold(0.0, f64::max);
        let nscale = amax(hn.num().coeffs()).max(amax(back.num().coeffs()));
        let dscale = amax(hn.den().coeffs());
        let dn_abs = dn * nscale;
        prop_assert!(dd <= 1e-8, "den distance {dd}: {:?} vs {:?}", back.den().coeffs(), hn.den().coeffs());
        prop_assert!(dn_abs <= 1e-8 * nscale.max(dscale), "num distance {dn}: {:?} vs {:?}", back.num().coeffs(), hn.num().coeffs());
        for _ in 0..5 {
            let z = Complex64::from_polar(rng.uniform(0.3, 2.0), rng.uniform(-PI, PI));
            let poles = h.poles().unwrap();
            let dist = poles.iter().map(|p| (p - z).norm()).fold(f64::INFINITY, f64::min);
            if dist < 0.05 { continue; }
            let want = h_at(&h, z);
            let got_ss = ss.eval(z).unwrap();
            let got_tf = h.eval(z);
            let tol = 1e-9 * (1.0 + want.norm());
            prop_assert!((got_ss - want).norm() <= tol, "ss.eval {} vs {}", got_ss, want);
            prop_assert!((got_tf - want).norm() <= tol, "tf.eval {} vs {}", got_tf, want);
        }
    }

    /// A random state-space model (dense A) and its transfer function agree
    /// at random points: ss.eval(z) == ss.to_tf().eval(z); its poles are the
    /// roots of the characteristic polynomial.
    #[test]
    fn ss_eval_equals_tf_eval(seed in any::<u64>(), n in 1usize..=8) {
        let mut rng = Rng::new(seed);
        let s = rng.uniform(0.2, 1.0) / (n as f64).sqrt();
        let a = DMatrix::from_fn(n, n, |_, _| rng.uniform(-1.0, 1.0) * s * 1.5);
        let b = DVector::from_fn(n, |_, _| rng.uniform(-1.0, 1.0));
        let c = RowDVector::from_fn(n, |_, _| rng.uniform(-1.0, 1.0));
        let d = if rng.coin(0.5) { 0.0 } else { rng.uniform(-2.0, 2.0) };
        let ss = StateSpace::new(a.clone(), b, c, d).unwrap();
        let tf = ss.to_tf().unwrap();
        prop_assert_eq!(tf.order(), n);
        prop_assert!((tf.feedthrough() - d).abs() <= 1e-12 * (1.0 + d.abs()));
        let eig = characteristic_polynomial(&a).unwrap();
        for _ in 0..5 {
            let z = Complex64::from_polar(rng.uniform(0.3, 2.0), rng.uniform(-PI, PI));
            let dist = ss.poles().unwrap().iter().map(|p| (p - z).norm()).fold(f64::INFINITY, f64::min);
            if dist < 0.05 { continue; }
            let x = ss.eval(z).unwrap();
            let y = tf.eval(z);
            prop_assert!((x - y).norm() <= 1e-8 * (1.0 + x.norm()), "ss {} vs tf {} at {}", x, y, z);
            // det(zI - A) from the characteristic polynomial vs nalgebra's determinant.
            let zi_a = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                let v = Complex64::new(a[(i, j)], 0.0);
                if i == j { z - v } else { -v }
            });
            let det = zi_a.determinant();
            prop_assert!((eig.eval_complex(z) - det).norm() <= 1e-9 * (1.0 + det.norm()));
        }
    }
}

#[test]
fn controllable_canonical_form_has_the_paper_layout() {
    // H = (2 z^2 + 0.5 z - 1) / (2 z^2 - z + 0.5): monic den z^2 - 0.5 z + 0.25, d = 1.
    let h = TransferFunction::new(&[2.0, 0.5, -1.0], &[2.0, -1.0, 0.5]).unwrap();
    let ss = h.to_state_space();
    let d = 2.0 / 2.0;
    assert_eq!(ss.d, d);
    // Last row of A = -[a_n .. a_1] of the monic denominator.
    assert_eq!(ss.a[(0, 0)], 0.0);
    assert_eq!(ss.a[(0, 1)], 1.0);
    assert_eq!(ss.a[(1, 0)], -0.25);
    assert_eq!(ss.a[(1, 1)], 0.5);
    assert_eq!(ss.b.as_slice(), &[0.0, 1.0]);
    // c = N/a0 - d D/a0 in ascending powers: (0.25 z + (-0.5 - 0.25)) -> [-0.75, 0.75]
    let n_monic = [1.0, 0.25, -0.5];
    let d_monic = [1.0, -0.5, 0.25];
    let rem: Vec<f64> = n_monic
        .iter()
        .zip(&d_monic)
        .map(|(n, m)| n - d * m)
        .collect();
    assert_eq!(ss.c[0], rem[2]);
    assert_eq!(ss.c[1], rem[1]);
    assert!(ss.is_minimal());
}

#[test]
fn non_minimal_realisation_is_detected() {
    // (z - 0.5) / ((z - 0.5)(z + 0.3)): the canonical form is controllable, not observable.
    let den = Poly::from_roots(&[Complex64::new(0.5, 0.0), Complex64::new(-0.3, 0.0)], 1.0);
    let h = TransferFunction::new(&[1.0, -0.5], den.coeffs()).unwrap();
    let ss = h.to_state_space();
    assert!(ss.is_controllable());
    assert!(!ss.is_observable());
    assert!(!ss.is_minimal());
}

fn invalid_field(e: Error) -> String {
    match e {
        Error::Invalid { field, .. } => field.to_string(),
        other => panic!("expected Error::Invalid, got {other:?}"),
    }
}

#[test]
fn tf_new_rejects_empty_coefficients_naming_the_field() {
    assert_eq!(
        invalid_field(TransferFunction::new(&[], &[1.0, 0.5]).unwrap_err()),
        "num"
    );
    assert_eq!(
        invalid_field(TransferFunction::new(&[1.0], &[]).unwrap_err()),
        "den"
    );
}

#[test]
fn tf_new_rejects_non_finite_coefficients_naming_the_field() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = TransferFunction::new(&[1.0, bad], &[1.0, 0.5]).unwrap_err();
        assert!(e.to_string().starts_with("num"), "{e}");
        assert_eq!(invalid_field(e), "num");
        let e = TransferFunction::new(&[1.0], &[1.0, bad]).unwrap_err();
        assert!(e.to_string().starts_with("den"), "{e}");
        assert_eq!(invalid_field(e), "den");
    }
}

#[test]
fn tf_new_rejects_zero_leading_denominator() {
    assert_eq!(
        invalid_field(TransferFunction::new(&[1.0], &[0.0, 1.0, 0.5]).unwrap_err()),
        "den"
    );
    assert_eq!(
        invalid_field(TransferFunction::new(&[1.0], &[0.0]).unwrap_err()),
        "den"
    );
}

#[test]
fn tf_new_rejects_improper() {
    let e = TransferFunction::new(&[1.0, 0.0, 0.0], &[1.0, 0.5]).unwrap_err();
    assert_eq!(e, Error::Improper { num: 2, den: 1 });
    // Leading zeros in the numerator do not make it improper.
    let h = TransferFunction::new(&[0.0, 0.0, 1.0, 0.3], &[1.0, 0.5]).unwrap();
    assert_eq!(h.num().degree(), 1);
}

#[test]
fn tf_with_names_names_the_given_fields() {
    let e = TransferFunction::with_names(&[f64::NAN], &[1.0], "--num", "--den").unwrap_err();
    assert_eq!(invalid_field(e), "--num");
    let e = TransferFunction::with_names(&[1.0], &[0.0, 1.0], "--num", "--den").unwrap_err();
    assert_eq!(invalid_field(e), "--den");
}

#[test]
fn state_space_new_rejects_bad_dimensions_and_values() {
    let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -0.5, 0.1]);
    let b = DVector::from_vec(vec![0.0, 1.0]);
    let c = RowDVector::from_vec(vec![1.0, 0.0]);
    assert!(StateSpace::new(a.clone(), b.clone(), c.clone(), 0.0).is_ok());
    assert_eq!(
        invalid_field(
            StateSpace::new(a.clone(), DVector::from_vec(vec![1.0]), c.clone(), 0.0).unwrap_err()
        ),
        "b"
    );
    assert_eq!(
        invalid_field(
            StateSpace::new(a.clone(), b.clone(), RowDVector::from_vec(vec![1.0]), 0.0)
                .unwrap_err()
        ),
        "c"
    );
    assert_eq!(
        invalid_field(StateSpace::new(a.clone(), b.clone(), c.clone(), f64::NAN).unwrap_err()),
        "d"
    );
    let mut a_bad = a;
    a_bad[(1, 0)] = f64::INFINITY;
    assert_eq!(
        invalid_field(StateSpace::new(a_bad, b, c, 0.0).unwrap_err()),
        "A"
    );
}

/// Found by `jury_agrees_with_known_roots`: roots -1 + 5.5e-8, -1 + 9.9e-8 and
/// 1 - 6.9e-8 (all inside, well separated for their distance to the circle:
/// rounding the coefficients moves them by ~5e-9). The last reflection
/// coefficient is 1 - 8.8e-15 exactly, which plain f64 arithmetic in the
/// recursion rounded to 1: "not Schur".
#[test]
fn jury_resolves_clustered_roots_near_the_circle() {
    let re = |x: f64| Complex64::new(x, 0.0);
    let inside = [
        re(-0.9999999454150078),
        re(-0.9999999006793946),
        re(0.9999999307847357),
    ];
    for lead in [1.0, 0.37, -2.1] {
        let p = Poly::from_roots(&inside, lead);
        assert!(is_schur(&p), "lead {lead}: {:?}", p.coeffs());
        let computed = max_modulus(&p.roots().unwrap());
        assert!(computed < 1.0);
    }
    // Move one of the pair just outside: not Schur.
    let outside = [
        re(-1.0 - 5.5e-8),
        re(-0.9999999006793946),
        re(0.9999999307847357),
    ];
    assert!(!is_schur(&Poly::from_roots(&outside, 1.0)));
}
