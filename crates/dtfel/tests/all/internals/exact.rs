//! src/passivity/exact.rs

use dtfel::test_support::exact::*;
use num_bigint::{BigInt, Sign};

fn ip(c: &[i64]) -> IntPoly {
    IntPoly::new(c.iter().map(|&v| BigInt::from(v)).collect())
}

#[test]
fn dyadic_round_trip() {
    for x in [0.1, -3.5, 1e-300, 5e-324, 1e300, 0.0, -1.0] {
        assert_eq!(Dyadic::from_f64(x).to_f64(), x);
    }
    let (c, e) = dyadic_ints(&[0.5, 0.25, 3.0]);
    assert_eq!(e, -2);
    assert_eq!(c, vec![BigInt::from(2), BigInt::from(1), BigInt::from(12)]);
}

#[test]
fn schur_cohn_examples() {
    // z^2 - 0.25 (roots +-0.5), z - 1 (on the circle), 2z + 1, z + 2.
    assert!(schur(&ip(&[-1, 0, 4])));
    assert!(!schur(&ip(&[-1, 1])));
    assert!(schur(&ip(&[1, 2])));
    assert!(!schur(&ip(&[2, 1])));
    // (z - 1)(z + 7/8)(z + 5/8), times 64: on the circle, not Schur.
    let p = ip(&[-1, 1]).mul(&ip(&[7, 8])).mul(&ip(&[5, 8]));
    assert!(!schur(&p));
    assert!(has_reciprocal_roots(&p));
}

#[test]
fn positivity_examples() {
    let mut b = Budget {
        evaluations: 10_000,
    };
    let pos = |p: &IntPoly, b: &mut Budget| positive_on_unit_interval(p, b, None).unwrap();
    // 2 + x, 1 + x^2 / 4: positive; 1 + x: zero at -1.
    assert_eq!(pos(&ip(&[2, 1]), &mut b), Positivity::Positive);
    assert_eq!(pos(&ip(&[4, 0, 1]), &mut b), Positivity::Positive);
    assert_eq!(
        pos(&ip(&[1, 1]), &mut b),
        Positivity::NotAt(Dyadic::int(-1))
    );
    // (2x - 1)^2 + 2^-40: a complex pair 2^-21 from the segment.
    let p = ip(&[1, -4, 4])
        .mul(&ip(&[1 << 20]))
        .mul(&ip(&[1 << 20]))
        .add(&ip(&[1]));
    assert_eq!(pos(&p, &mut b), Positivity::Positive);
    // (2x - 1)^2 - 2^-40: negative near 1/2, found.
    let p = ip(&[1, -4, 4])
        .mul(&ip(&[1 << 20]))
        .mul(&ip(&[1 << 20]))
        .sub(&ip(&[1]));
    let Positivity::NotAt(w) = pos(&p, &mut b) else {
        panic!("negative near 1/2")
    };
    assert_ne!(p.sign_at(&w), Sign::Plus);
    // (3x - 1)^2: zero at 1/3 (not dyadic); the subdivision cannot end
    // (every dyadic point is positive): the budget says so.
    let p = ip(&[1, -6, 9]);
    let mut small = Budget { evaluations: 200 };
    assert_eq!(positive_on_unit_interval(&p, &mut small, None), None);
}

/// The two exact minima (critical points isolated by Sturm sequences,
/// and the bound proven by positivity) agree on random integer systems
/// with all poles inside the circle.
#[test]
fn infimum_within_agrees_with_the_sturm_infimum() {
    let mut seed = 5u64;
    let mut next = |m: i64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 33) as i64 % (2 * m + 1)) - m
    };
    let mut checked = 0;
    for case in 0..60 {
        let n = 1 + case % 6;
        // D = c z^n + lower terms with sum |d_i| < c: Schur (Rouché).
        let mut d: Vec<BigInt> = (0..n).map(|_| BigInt::from(next(7))).collect();
        d.push(BigInt::from(8 * n as i64 + 8));
        let num: Vec<BigInt> = (0..=n).map(|_| BigInt::from(next(50))).collect();
        let den = IntPoly::new(d);
        if !schur(&den) {
            continue;
        }
        let tf = ExactTf {
            num: IntPoly::new(num),
            den,
            exp: 0,
        };
        let (r, q) = (tf.re_numerator(), tf.re_denominator());
        let mut b = Budget {
            evaluations: 20_000,
        };
        let Some(Infimum::Finite { value: v0, .. }) = infimum(&r, &q, 0, &mut b) else {
            panic!("case {case}: Sturm infimum")
        };
        let acc = Accuracy {
            rel: 1e-10,
            floor: 1e-20,
            deadline: None,
        };
        let w = infimum_within(&r, &q, 0, &[0.3], true, acc, &mut b);
        let Within::Proven(Infimum::Finite { value: v1, .. }) = w else {
            panic!("case {case}: {w:?}")
        };
        assert!(
            (v0 - v1).abs() <= 1e-10 * v0.abs().max(1e-10),
            "case {case}: {v0} vs {v1}"
        );
        checked += 1;
    }
    assert!(checked >= 30, "{checked}");
}

#[test]
fn sign_examples() {
    let mut b = Budget {
        evaluations: 10_000,
    };
    // 1 + x: zero at -1 only.
    assert_eq!(
        sign_on_unit_interval(&ip(&[1, 1]), &mut b),
        Some(SignOnInterval::Touches)
    );
    // (x - 1/2)^2: touches inside.
    assert_eq!(
        sign_on_unit_interval(&ip(&[1, -4, 4]), &mut b),
        Some(SignOnInterval::Touches)
    );
    // 2 + x: positive.
    assert_eq!(
        sign_on_unit_interval(&ip(&[2, 1]), &mut b),
        Some(SignOnInterval::Positive)
    );
    // (2x - 1)^4 - 1: negative at 1/2.
    let p = ip(&[1, -4, 4]).mul(&ip(&[1, -4, 4])).sub(&ip(&[1]));
    assert!(matches!(
        sign_on_unit_interval(&p, &mut b),
        Some(SignOnInterval::Negative { .. })
    ));
    // (4x^2 - 1)^2: double roots at +-1/2.
    let p = ip(&[-1, 0, 4]).mul(&ip(&[-1, 0, 4]));
    assert_eq!(
        sign_on_unit_interval(&p, &mut b),
        Some(SignOnInterval::Touches)
    );
}
