//! src/lti/roots.rs

use dtfel::test_support::roots::*;
use num_complex::Complex64;

fn close(a: Complex64, b: Complex64, tol: f64) -> bool {
    (a - b).norm() <= tol
}

#[test]
fn roots_of_known_cubic() {
    // (z - 1)(z + 2)(z - 0.5) = z^3 + 0.5 z^2 - 2.5 z + 1
    let mut r = poly_roots(&[1.0, 0.5, -2.5, 1.0]).unwrap();
    r.sort_by(|a, b| a.re.partial_cmp(&b.re).unwrap());
    assert!(close(r[0], Complex64::new(-2.0, 0.0), 1e-13));
    assert!(close(r[1], Complex64::new(0.5, 0.0), 1e-13));
    assert!(close(r[2], Complex64::new(1.0, 0.0), 1e-13));
}

#[test]
fn aberth_matches_known_roots() {
    // (z - 1)(z + 2)(z - 0.5)(z^2 + 0.25)
    let c = [1.0, 0.5, -2.25, 1.125, -0.625, 0.25];
    let r = aberth_poly(&c).unwrap();
    assert_eq!(r.len(), 5);
    let want = [
        Complex64::new(-2.0, 0.0),
        Complex64::new(0.0, -0.5),
        Complex64::new(0.0, 0.5),
        Complex64::new(0.5, 0.0),
        Complex64::new(1.0, 0.0),
    ];
    for b in &want {
        assert!(r.iter().any(|a| close(*a, *b, 1e-12)), "{b} not in {r:?}");
    }
    // Chebyshev: T3 roots.
    let mut x = aberth_cheb(&[0.0, 0.0, 0.0, 1.0]).unwrap();
    x.sort_by(|a, b| a.re.total_cmp(&b.re));
    assert!(close(x[1], Complex64::new(0.0, 0.0), 1e-13));
}

#[test]
fn extreme_coefficients_are_scaled() {
    // z^5 - 0.9 z^4 - 1e308: one root near 1e61.6, four on a circle of
    // the same radius (the fuzzer's input gave radius 0.9 before).
    let r = poly_roots(&[1.0, -0.9, 0.0, 0.0, 0.0, -1e308]).unwrap();
    let rad = 1e308f64.powf(0.2);
    for z in &r {
        assert!((z.norm() / rad - 1.0).abs() < 1e-10, "{z}");
    }
    // A tiny leading coefficient: 1e-300 z^2 + z + 1 has roots -1 and -1e300.
    let mut r = poly_roots(&[1e-300, 1.0, 1.0]).unwrap();
    r.sort_by(|a, b| a.re.total_cmp(&b.re));
    assert!((r[0].re / -1e300 - 1.0).abs() < 1e-12, "{r:?}");
    assert!((r[1].re + 1.0).abs() < 1e-12, "{r:?}");
}

#[test]
fn stalled_schur_falls_back() {
    // z^40 + 0.5: nalgebra's Schur stalls on this companion matrix.
    let mut c = vec![0.0; 41];
    c[0] = 1.0;
    c[40] = 0.5;
    let r = poly_roots(&c).unwrap();
    assert_eq!(r.len(), 40);
    let rad = 0.5f64.powf(1.0 / 40.0);
    for z in &r {
        assert!((z.norm() - rad).abs() < 1e-12, "{z}");
        assert!((z.powi(40) + 0.5).norm() < 1e-12);
    }
}

#[test]
fn quadratic_complex_pair() {
    let r = quadratic(1.0, 2.0, 5.0);
    assert!(close(r[0], Complex64::new(-1.0, 2.0), 1e-15));
    assert!(close(r[1], Complex64::new(-1.0, -2.0), 1e-15));
}

#[test]
fn chebyshev_roots_of_t3() {
    // T3(x) = 4x^3 - 3x, roots 0, ±sqrt(3)/2.
    let mut r = chebyshev_roots(&[0.0, 0.0, 0.0, 1.0]).unwrap();
    r.sort_by(|a, b| a.re.partial_cmp(&b.re).unwrap());
    let s = 3f64.sqrt() / 2.0;
    assert!(close(r[0], Complex64::new(-s, 0.0), 1e-14));
    assert!(close(r[1], Complex64::new(0.0, 0.0), 1e-14));
    assert!(close(r[2], Complex64::new(s, 0.0), 1e-14));
}
