//! src/plant/ode.rs

use dtfel::plant::ode::lu_solve;
use dtfel::test_support::ode::{larger, lu_in_place};

/// `larger` is `f64::max` where the scale uses it (a running maximum of
/// absolute values, NaN entries ignored).
#[test]
fn larger_is_max_on_absolute_values() {
    let vals = [
        0.0,
        -0.0,
        1.0,
        -2.5,
        f64::NAN,
        f64::INFINITY,
        f64::MIN_POSITIVE,
        3e300,
    ];
    for &a in &vals {
        for &v in &vals {
            let a = a.abs();
            if a.is_nan() {
                continue;
            }
            let (got, want) = (larger(a, v.abs()), a.max(v.abs()));
            assert_eq!(got.to_bits(), want.to_bits(), "{a} {v}");
        }
    }
}

/// The fixed-size solve gives the general one's bits (solution, factors
/// and verdict), on random, structured and singular matrices.
#[test]
fn fixed_size_lu_equals_the_general_one_bit_for_bit() {
    let mut seed = 0x1234_5678_9abc_def0_u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64) * 4.0 - 2.0
    };
    for n in 1..=6 {
        for case in 0..400 {
            let mut m: Vec<f64> = (0..n * n).map(|_| next()).collect();
            let b: Vec<f64> = (0..n).map(|_| next()).collect();
            match case % 5 {
                // An identity block (a mass matrix's kinematic rows).
                1 => {
                    for i in 0..n / 2 {
                        for j in 0..n {
                            m[i * n + j] = if i == j { 1.0 } else { 0.0 };
                            m[j * n + i] = if i == j { 1.0 } else { 0.0 };
                        }
                    }
                }
                // Singular: two equal rows.
                2 if n > 1 => {
                    for j in 0..n {
                        m[n + j] = m[j];
                    }
                }
                // Non-finite entries and zeros.
                3 => m[case % (n * n)] = [f64::NAN, f64::INFINITY, 0.0][case % 3],
                _ => {}
            }
            let (mut m1, mut b1) = (m.clone(), b.clone());
            let (mut m2, mut b2) = (m.clone(), b.clone());
            let ok1 = lu_solve(&mut m1, &mut b1);
            let ok2 = lu_in_place(&mut m2, &mut b2, n);
            assert_eq!(ok1, ok2, "n = {n}, case {case}");
            let bits = |v: &[f64]| {
                v.iter()
                    .map(|x| if x.is_nan() { 1 } else { x.to_bits() })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&b1), bits(&b2), "n = {n}, case {case}");
            assert_eq!(bits(&m1), bits(&m2), "n = {n}, case {case}");
        }
    }
}
