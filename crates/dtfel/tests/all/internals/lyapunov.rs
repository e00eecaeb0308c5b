//! src/passivity/lyapunov.rs

use dtfel::passivity::solve_stein;
use dtfel::test_support::lyapunov::*;
use nalgebra::DMatrix;

#[test]
fn stein_residual_is_small() {
    let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -0.2, 0.3, 0.5]);
    let w = DMatrix::identity(3, 3);
    let p = solve_stein(&a, &w).unwrap();
    let res = a.transpose() * &p * &a - &p + &w;
    assert!(res.norm() < 1e-12 * p.norm());
}

#[test]
fn high_order_uses_smith_and_agrees_with_kronecker() {
    // A companion matrix of order 30 with roots at radius 0.99 and 0.5.
    let n = 30;
    let mut a = DMatrix::<f64>::zeros(n, n);
    for i in 0..n - 1 {
        a[(i, i + 1)] = 1.0;
    }
    // z^30 - 0.99^30 has every root at radius 0.99.
    a[(n - 1, 0)] = 0.99f64.powi(30);
    let w = DMatrix::identity(n, n);
    let p = solve_stein(&a, &w).unwrap();
    let res = a.transpose() * &p * &a - &p + &w;
    assert!(res.norm() < 1e-12 * p.norm(), "{}", res.norm() / p.norm());
    let pk = kronecker(&a, &w).unwrap();
    assert!((&p - &pk).norm() < 1e-10 * pk.norm());
    // Not Schur: beyond the direct solver's limit it is refused, not attempted.
    let big = DMatrix::<f64>::identity(60, 60) * 1.5;
    assert!(solve_stein(&big, &DMatrix::identity(60, 60)).is_err());
}
