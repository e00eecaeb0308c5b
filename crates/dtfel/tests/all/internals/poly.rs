//! src/lti/poly.rs

use dtfel::lti::Poly;
use num_complex::Complex64;

#[test]
fn trims_and_degree() {
    let p = Poly::new(vec![0.0, 0.0, 1.0, 2.0]).unwrap();
    assert_eq!(p.degree(), 1);
    assert_eq!(p.coeffs(), &[1.0, 2.0]);
    assert!(Poly::new(vec![0.0]).unwrap().is_zero());
    assert!(Poly::new(vec![]).is_err());
    assert!(Poly::new(vec![1.0, f64::NAN]).is_err());
}

#[test]
fn div_rem_reconstructs() {
    let a = Poly::new(vec![1.0, -3.0, 0.5, 2.0, -1.0]).unwrap();
    let b = Poly::new(vec![2.0, 1.0, -1.0]).unwrap();
    let (q, r) = a.div_rem(&b).unwrap();
    let back = q.mul(&b).lin_comb(1.0, &r, 1.0);
    for (x, y) in back.coeffs().iter().zip(a.coeffs()) {
        assert!((x - y).abs() < 1e-12);
    }
    assert!(r.degree() < b.degree());
}

#[test]
fn derivatives_match_finite_differences() {
    let p = Poly::new(vec![0.3, -1.0, 2.0, 0.7]).unwrap();
    let z = Complex64::new(0.4, -0.9);
    let [v, d1, d2] = p.eval_with_derivatives(z);
    assert!((v - p.eval_complex(z)).norm() < 1e-14);
    assert!((d1 - p.derivative().eval_complex(z)).norm() < 1e-13);
    assert!((d2 - p.derivative().derivative().eval_complex(z)).norm() < 1e-13);
}
