//! src/gains/margin.rs

use dtfel::test_support::exact::IntPoly;
use dtfel::test_support::margin::*;
use num_bigint::BigInt;
use num_traits::{ToPrimitive, Zero};

/// The exact ratio `f = N1 / M1` agrees with the least-norm distance of
/// the estimate at a few angles (the two derivations of the same formula).
#[test]
fn schur_ratio_matches_least_norm_distance() {
    let gains = [0.12, -0.3, 0.25, 0.4];
    let test = SchurTest::new(&gains);
    let (n1, d1) = test.ratio.clone().unwrap();
    let f = |p: &IntPoly, x: f64| {
        p.0.iter()
            .rev()
            .fold(0.0, |acc, c| acc * x + c.to_f64().unwrap())
    };
    for w in [0.3, 1.1, 2.0, 2.9] {
        let x: f64 = f64::cos(w);
        let scale = 2f64.powi(2 * test.e as i32);
        let exact = scale * f(&n1, x) / f(&d1, x);
        // The estimate's least-norm correction to a root at e^{jw}.
        let direct = least_norm_distance_sq(&gains, w);
        assert!(
            (exact - direct).abs() <= 1e-9 * direct,
            "{w}: {exact} vs {direct}"
        );
    }
}

#[test]
fn div_linear_examples() {
    let p = IntPoly::new(vec![BigInt::from(-1), BigInt::zero(), BigInt::from(1)]);
    let q = div_linear(&p, 1).unwrap();
    assert_eq!(q, IntPoly::new(vec![BigInt::from(1), BigInt::from(1)]));
    assert!(div_linear(&q, 1).is_none());
}
