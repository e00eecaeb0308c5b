//! src/lti/jury.rs

use dtfel::lti::{Poly, is_schur};

#[test]
fn simple_cases() {
    assert!(is_schur(&Poly::new(vec![1.0, -0.5]).unwrap()));
    assert!(!is_schur(&Poly::new(vec![1.0, -1.0]).unwrap()));
    assert!(!is_schur(&Poly::new(vec![1.0, 2.0, 3.0]).unwrap()));
    // z^2 + z + 0.8: poles |z| = 0.894
    assert!(is_schur(&Poly::new(vec![1.0, 1.0, 0.8]).unwrap()));
    assert!(is_schur(&Poly::constant(2.0)));
}

#[test]
fn clustered_roots_near_minus_one() {
    // Roots -1 + 5.5e-8, -1 + 9.9e-8, 1 - 6.9e-8 (all inside); in plain f64
    // the last reflection coefficient rounds to 1 (exactly: 1 - 8.8e-15).
    let p = Poly::new(vec![
        1.0,
        0.9999999153096667,
        -0.9999998615694766,
        -0.9999997768791542,
    ])
    .unwrap();
    assert!(is_schur(&p));
    // One of the pair just outside: not Schur; both just inside: Schur.
    let re = |x: f64| num_complex::Complex64::new(x, 0.0);
    let q = Poly::from_roots(&[re(-1.0 - 1e-7), re(-1.0 + 2e-7)], 1.0);
    assert!(!is_schur(&q));
    let q = Poly::from_roots(&[re(-1.0 + 1e-7), re(-1.0 + 2e-7)], 1.0);
    assert!(is_schur(&q));
}
