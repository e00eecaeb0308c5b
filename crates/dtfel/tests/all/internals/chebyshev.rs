//! src/lti/chebyshev.rs

use dtfel::test_support::chebyshev::*;

#[test]
fn derivative_of_t3() {
    // T3 = 4x^3 - 3x, T3' = 12 x^2 - 3 = 6 T2 + 3 T0
    let d = derivative(&[0.0, 0.0, 0.0, 1.0]);
    assert_eq!(d, vec![3.0, 0.0, 6.0]);
}

#[test]
fn product_matches_values() {
    let a = [0.3, -1.0, 0.5];
    let b = [1.0, 2.0, 0.0, -0.25];
    let p = mul(&a, &b);
    for &x in &[-1.0, -0.3, 0.2, 0.9] {
        assert!((eval(&p, x) - eval(&a, x) * eval(&b, x)).abs() < 1e-13);
    }
}

#[test]
fn cosine_series_matches_direct_evaluation() {
    let p = [0.5, -1.0, 2.0];
    let q = [1.0, 0.3, 0.0, -0.7];
    let r = cross_cosine_series(&p, &q);
    for &t in &[0.0, 0.4, 1.7, 3.0] {
        let z = num_complex::Complex64::from_polar(1.0, t);
        let pz: num_complex::Complex64 = p
            .iter()
            .enumerate()
            .map(|(i, &c)| c * z.powi(i as i32))
            .sum();
        let qz: num_complex::Complex64 = q
            .iter()
            .enumerate()
            .map(|(i, &c)| c * z.conj().powi(i as i32))
            .sum();
        assert!(((pz * qz).re - eval(&r, t.cos())).abs() < 1e-12);
    }
}
