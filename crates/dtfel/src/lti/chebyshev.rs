//! Chebyshev series `sum_k a[k] T_k(x)` (ascending in `k`).
//!
//! A real trigonometric polynomial `sum_k r_k cos(k theta)` is the Chebyshev
//! series `sum_k r_k T_k(x)` in `x = cos(theta)`; the exact frequency-domain
//! tests work in this basis, which stays well conditioned on `[-1, 1]` where a
//! monomial basis in `x` would not.

/// Derivative `d/dx` of a Chebyshev series.
pub(crate) fn derivative(a: &[f64]) -> Vec<f64> {
    let n = a.len().saturating_sub(1);
    if n == 0 {
        return vec![0.0];
    }
    let mut d = vec![0.0; n + 2];
    for k in (1..=n).rev() {
        d[k - 1] = d[k + 1] + 2.0 * k as f64 * a[k];
    }
    d[0] *= 0.5;
    d.truncate(n);
    d
}

/// Product of two Chebyshev series (`T_i T_j = (T_{i+j} + T_{|i-j|}) / 2`).
pub(crate) fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len() + b.len() - 1];
    for (i, &ai) in a.iter().enumerate() {
        if ai == 0.0 {
            continue;
        }
        for (j, &bj) in b.iter().enumerate() {
            let p = 0.5 * ai * bj;
            out[i + j] += p;
            out[i.abs_diff(j)] += p;
        }
    }
    out
}

/// `a - b`.
pub(crate) fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.len().max(b.len())];
    for (i, &v) in a.iter().enumerate() {
        out[i] += v;
    }
    for (i, &v) in b.iter().enumerate() {
        out[i] -= v;
    }
    out
}

/// Value at a real point (Clenshaw).
pub(crate) fn eval(a: &[f64], x: f64) -> f64 {
    if a.is_empty() {
        return 0.0;
    }
    let (mut b1, mut b2) = (0.0, 0.0);
    for &ak in a[1..].iter().rev() {
        let b0 = 2.0 * x * b1 - b2 + ak;
        b2 = b1;
        b1 = b0;
    }
    x * b1 - b2 + a[0]
}

/// Cosine coefficients `r_k` of `Re[P(e^{jt}) Q(e^{-jt})] = sum_k r_k cos(k t)`,
/// for `P`, `Q` given by ascending coefficients.
pub(crate) fn cross_cosine_series(p: &[f64], q: &[f64]) -> Vec<f64> {
    let len = p.len().max(q.len());
    let mut r = vec![0.0; len];
    for (i, &pi) in p.iter().enumerate() {
        for (j, &qj) in q.iter().enumerate() {
            r[i.abs_diff(j)] += pi * qj;
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
