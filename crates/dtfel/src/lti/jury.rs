//! Jury's stability test (the Schur–Cohn–Jury recursion on coefficients; no roots).

use crate::lti::Poly;

/// Whether every root of `p` lies strictly inside the unit circle (`p` is Schur
/// stable), decided by Jury's test in its Schur–Cohn recursion form: with
/// `k = a_n / a_0`, `p` is Schur iff `|k| < 1` and the degree-`(n-1)` polynomial
/// `a_i - k a_(n-i)` is Schur. Constants are stable (no roots).
pub fn is_schur(p: &Poly) -> bool {
    jury_reflection_coefficients(p).is_some_and(|ks| ks.iter().all(|k| k.abs() < 1.0))
}

/// The reflection coefficients `k_n, k_(n-1), ..., k_1` of Jury's recursion,
/// or `None` where the recursion breaks down (a leading coefficient vanishes,
/// which happens only after some `|k| >= 1`).
pub fn jury_reflection_coefficients(p: &Poly) -> Option<Vec<f64>> {
    let mut a: Vec<f64> = p.coeffs().to_vec();
    let mut ks = Vec::with_capacity(a.len());
    while a.len() > 1 {
        let n = a.len() - 1;
        if a[0] == 0.0 || !a[0].is_finite() {
            return None;
        }
        let k = a[n] / a[0];
        ks.push(k);
        if k.abs() >= 1.0 {
            // Later coefficients are meaningless for the verdict.
            return Some(ks);
        }
        let b: Vec<f64> = (0..n).map(|i| a[i] - k * a[n - i]).collect();
        a = b;
    }
    Some(ks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn simple_cases() {
        assert!(is_schur(&Poly::new(vec![1.0, -0.5]).unwrap()));
        assert!(!is_schur(&Poly::new(vec![1.0, -1.0]).unwrap()));
        assert!(!is_schur(&Poly::new(vec![1.0, 2.0, 3.0]).unwrap()));
        // z^2 + z + 0.8: poles |z| = 0.894
        assert!(is_schur(&Poly::new(vec![1.0, 1.0, 0.8]).unwrap()));
        assert!(is_schur(&Poly::constant(2.0)));
    }
}
