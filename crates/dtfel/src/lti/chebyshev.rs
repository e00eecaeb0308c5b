//! Chebyshev series `sum_k a[k] T_k(x)` (ascending in `k`).
//!
//! A real trigonometric polynomial `sum_k r_k cos(k theta)` is the Chebyshev
//! series `sum_k r_k T_k(x)` in `x = cos(theta)`; the exact frequency-domain
//! tests work in this basis, which stays well conditioned on `[-1, 1]` where a
//! monomial basis in `x` would not.

/// Derivative `d/dx` of a Chebyshev series.
pub fn derivative(a: &[f64]) -> Vec<f64> {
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
pub fn mul(a: &[f64], b: &[f64]) -> Vec<f64> {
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
pub fn sub(a: &[f64], b: &[f64]) -> Vec<f64> {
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
pub fn eval(a: &[f64], x: f64) -> f64 {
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
pub fn cross_cosine_series(p: &[f64], q: &[f64]) -> Vec<f64> {
    let len = p.len().max(q.len());
    let mut r = vec![0.0; len];
    for (i, &pi) in p.iter().enumerate() {
        for (j, &qj) in q.iter().enumerate() {
            r[i.abs_diff(j)] += pi * qj;
        }
    }
    r
}
