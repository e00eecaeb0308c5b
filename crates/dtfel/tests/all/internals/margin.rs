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
    let m = gains.len();
    for w in [0.3, 1.1, 2.0, 2.9] {
        let x: f64 = f64::cos(w);
        let scale = 2f64.powi(2 * test.e as i32);
        let exact = scale * f(&n1, x) / f(&d1, x);
        // Least-norm correction to a root at e^{jw}, directly.
        let (mut s_cc, mut s_ss, mut s_cs) = (0.0, 0.0, 0.0);
        let (mut rc, mut rs) = ((m as f64 * w).cos(), (m as f64 * w).sin());
        for (i, k) in gains.iter().enumerate() {
            let (c, s) = ((i as f64 * w).cos(), (i as f64 * w).sin());
            s_cc += c * c;
            s_ss += s * s;
            s_cs += c * s;
            rc += k * c;
            rs += k * s;
        }
        let det = s_cc * s_ss - s_cs * s_cs;
        let direct = (s_ss * rc * rc - 2.0 * s_cs * rc * rs + s_cc * rs * rs) / det;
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
