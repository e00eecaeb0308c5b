//! Polynomial roots: closed forms for degree <= 2, otherwise the eigenvalues of
//! a balanced companion (or Chebyshev colleague) matrix by nalgebra's real
//! Schur decomposition, each root then polished by Newton's method on the
//! original polynomial.

use crate::error::{Error, Result};
use nalgebra::DMatrix;
use nalgebra::linalg::Schur;
use num_complex::Complex64;

const SCHUR_MAX_ITER: usize = 10_000;

/// Roots of `sum c[i] z^(n-i)` (descending, leading zeros allowed and ignored).
pub(crate) fn poly_roots(coeffs: &[f64]) -> Result<Vec<Complex64>> {
    let Some(first) = coeffs.iter().position(|&c| c != 0.0) else {
        return Ok(Vec::new());
    };
    let c = &coeffs[first..];
    // Roots at zero: trailing zeros.
    let nz = c.iter().rev().take_while(|&&x| x == 0.0).count();
    let c_nz = &c[..c.len() - nz];
    let mut roots = vec![Complex64::new(0.0, 0.0); nz];
    let n = c_nz.len() - 1;
    match n {
        0 => {}
        1 => roots.push(Complex64::new(-c_nz[1] / c_nz[0], 0.0)),
        2 => {
            let (a, b, cc) = (c_nz[0], c_nz[1], c_nz[2]);
            roots.extend(quadratic(a, b, cc));
        }
        _ => {
            let lead = c_nz[0];
            let mut m = DMatrix::<f64>::zeros(n, n);
            for j in 0..n {
                m[(0, j)] = -c_nz[j + 1] / lead;
            }
            for i in 1..n {
                m[(i, i - 1)] = 1.0;
            }
            let eig = eigenvalues(m)?;
            for z in eig {
                roots.push(polish(c_nz, z));
            }
        }
    }
    Ok(roots)
}

/// Stable quadratic formula for `a z^2 + b z + c`, `a != 0`.
pub(crate) fn quadratic(a: f64, b: f64, c: f64) -> [Complex64; 2] {
    let disc = b * b - 4.0 * a * c;
    if disc >= 0.0 {
        let s = disc.sqrt();
        let sgn = if b >= 0.0 { 1.0 } else { -1.0 };
        let q = -0.5 * (b + sgn * s);
        if q == 0.0 {
            return [Complex64::new(0.0, 0.0), Complex64::new(0.0, 0.0)];
        }
        [Complex64::new(q / a, 0.0), Complex64::new(c / q, 0.0)]
    } else {
        let re = -b / (2.0 * a);
        let im = (-disc).sqrt() / (2.0 * a.abs());
        [Complex64::new(re, im), Complex64::new(re, -im)]
    }
}

/// Eigenvalues of a real square matrix, after diagonal balancing.
pub(crate) fn eigenvalues(mut m: DMatrix<f64>) -> Result<Vec<Complex64>> {
    balance(&mut m);
    let schur = Schur::try_new(m, f64::EPSILON, SCHUR_MAX_ITER)
        .ok_or_else(|| Error::NotConverged("eigenvalue iteration (real Schur)".into()))?;
    Ok(schur.complex_eigenvalues().iter().copied().collect())
}

/// Parlett–Reinsch balancing by powers of two (in place; similarity transform).
fn balance(m: &mut DMatrix<f64>) {
    let n = m.nrows();
    let radix = 2.0_f64;
    let mut done = false;
    let mut sweeps = 0;
    while !done && sweeps < 100 {
        done = true;
        sweeps += 1;
        for i in 0..n {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..n {
                if j != i {
                    c += m[(j, i)].abs();
                    r += m[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            let mut cc = c;
            let g = r / radix;
            while cc < g {
                f *= radix;
                cc *= radix * radix;
            }
            let g = r * radix;
            while cc > g {
                f /= radix;
                cc /= radix * radix;
            }
            if (cc + r / f) < 0.95 * s * f {
                done = false;
                for j in 0..n {
                    m[(i, j)] /= f;
                }
                for j in 0..n {
                    m[(j, i)] *= f;
                }
            }
        }
    }
}

/// Newton polishing of one root of `c` (descending); keeps the better point.
fn polish(c: &[f64], mut z: Complex64) -> Complex64 {
    let eval = |z: Complex64| {
        let mut p = Complex64::new(0.0, 0.0);
        let mut dp = Complex64::new(0.0, 0.0);
        for &ci in c {
            dp = dp * z + p;
            p = p * z + ci;
        }
        (p, dp)
    };
    let (mut p, mut dp) = eval(z);
    for _ in 0..8 {
        if dp.norm() == 0.0 || !dp.is_finite() {
            break;
        }
        let step = p / dp;
        let zn = z - step;
        let (pn, dpn) = eval(zn);
        if !(pn.norm() < p.norm()) {
            break;
        }
        z = zn;
        p = pn;
        dp = dpn;
        if step.norm() <= 4.0 * f64::EPSILON * z.norm().max(1e-300) {
            break;
        }
    }
    // A real polynomial: snap tiny imaginary parts to exactly zero when the
    // real point is at least as good a root.
    if z.im != 0.0 && z.im.abs() <= 1e-14 * z.norm() {
        let zr = Complex64::new(z.re, 0.0);
        if eval(zr).0.norm() <= p.norm() {
            return zr;
        }
    }
    z
}

/// Roots of a Chebyshev series `sum_k a[k] T_k(x)` (ascending in k), from the
/// eigenvalues of its colleague matrix (Good 1961), each polished by Newton on
/// the series. Trailing coefficients below `1e-15` times the largest are dropped.
pub(crate) fn chebyshev_roots(a: &[f64]) -> Result<Vec<Complex64>> {
    let scale = a.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
    if scale == 0.0 {
        return Ok(Vec::new());
    }
    let mut n = a.len() - 1;
    while n > 0 && a[n].abs() <= 1e-15 * scale {
        n -= 1;
    }
    let a = &a[..=n];
    match n {
        0 => Ok(Vec::new()),
        1 => Ok(vec![Complex64::new(-a[0] / a[1], 0.0)]),
        2 => {
            // a0 + a1 x + a2 (2x^2 - 1)
            Ok(quadratic(2.0 * a[2], a[1], a[0] - a[2]).to_vec())
        }
        _ => {
            let mut m = DMatrix::<f64>::zeros(n, n);
            m[(0, 1)] = 1.0;
            for k in 1..n - 1 {
                m[(k, k - 1)] = 0.5;
                m[(k, k + 1)] = 0.5;
            }
            for j in 0..n {
                m[(n - 1, j)] = -a[j] / (2.0 * a[n]);
            }
            m[(n - 1, n - 2)] += 0.5;
            let eig = eigenvalues(m)?;
            Ok(eig.into_iter().map(|x| polish_cheb(a, x)).collect())
        }
    }
}

/// Value and derivative of a Chebyshev series at a complex point (Clenshaw).
fn cheb_eval(a: &[f64], x: Complex64) -> (Complex64, Complex64) {
    // Value by Clenshaw; derivative via the derivative series' Clenshaw.
    let val = clenshaw(a, x);
    let d = crate::lti::chebyshev::derivative(a);
    (val, clenshaw(&d, x))
}

pub(crate) fn clenshaw(a: &[f64], x: Complex64) -> Complex64 {
    let zero = Complex64::new(0.0, 0.0);
    if a.is_empty() {
        return zero;
    }
    let (mut b1, mut b2) = (zero, zero);
    for &ak in a[1..].iter().rev() {
        let b0 = x * b1 * 2.0 - b2 + ak;
        b2 = b1;
        b1 = b0;
    }
    x * b1 - b2 + a[0]
}

fn polish_cheb(a: &[f64], mut x: Complex64) -> Complex64 {
    let (mut p, mut dp) = cheb_eval(a, x);
    for _ in 0..6 {
        if dp.norm() == 0.0 || !dp.is_finite() {
            break;
        }
        let xn = x - p / dp;
        let (pn, dpn) = cheb_eval(a, xn);
        if !(pn.norm() < p.norm()) {
            break;
        }
        x = xn;
        p = pn;
        dp = dpn;
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: Complex64, b: Complex64, tol: f64) -> bool {
        (a - b).norm() <= tol
    }

    #[test]
    fn roots_of_known_cubic() {
        // (z - 1)(z + 2)(z - 0.5) = z^3 + 0.5 z^2 - 2.5 z + 1
        let mut r = poly_roots(&[1.0, 0.5, -2.5, 1.0]).unwrap();
        r.sort_by(|a, b| a.re.partial_cmp(&b.re).unwrap());
        assert!(close(r[0], Complex64::new(-2.0, 0.0), 1e-13));
        assert!(close(r[1], Complex64::new(0.5, 0.0), 1e-13));
        assert!(close(r[2], Complex64::new(1.0, 0.0), 1e-13));
    }

    #[test]
    fn quadratic_complex_pair() {
        let r = quadratic(1.0, 2.0, 5.0);
        assert!(close(r[0], Complex64::new(-1.0, 2.0), 1e-15));
        assert!(close(r[1], Complex64::new(-1.0, -2.0), 1e-15));
    }

    #[test]
    fn chebyshev_roots_of_t3() {
        // T3(x) = 4x^3 - 3x, roots 0, ±sqrt(3)/2.
        let mut r = chebyshev_roots(&[0.0, 0.0, 0.0, 1.0]).unwrap();
        r.sort_by(|a, b| a.re.partial_cmp(&b.re).unwrap());
        let s = 3f64.sqrt() / 2.0;
        assert!(close(r[0], Complex64::new(-s, 0.0), 1e-14));
        assert!(close(r[1], Complex64::new(0.0, 0.0), 1e-14));
        assert!(close(r[2], Complex64::new(s, 0.0), 1e-14));
    }
}
