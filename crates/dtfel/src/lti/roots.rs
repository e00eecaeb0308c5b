//! Polynomial roots: closed forms for degree <= 2, otherwise the eigenvalues of
//! a balanced companion (or Chebyshev colleague) matrix by nalgebra's real
//! Schur decomposition, each root then polished by Newton's method on the
//! original polynomial.
//!
//! nalgebra's Francis iteration has no exceptional shifts, so it can stall on
//! matrices whose eigenvalues are symmetric about the origin, such as the
//! companion matrix of `z^40 + 0.5` (a scaled cyclic shift). When it does not
//! converge, the roots come from the Aberth–Ehrlich simultaneous iteration on
//! the polynomial (or Chebyshev series) itself, started from Newton-polygon
//! radii, with a backward-error stopping test; general matrices are retried
//! once after an orthogonal similarity that breaks the symmetry.

use crate::error::{Error, Result};
use nalgebra::DMatrix;
use nalgebra::linalg::Schur;
use num_complex::Complex64;

const SCHUR_MAX_ITER: usize = 10_000;

/// Roots of `sum c[i] z^(n-i)` (descending, leading zeros allowed and ignored).
pub fn poly_roots(coeffs: &[f64]) -> Result<Vec<Complex64>> {
    let Some(first) = coeffs.iter().position(|&c| c != 0.0) else {
        return Ok(Vec::new());
    };
    let c = &coeffs[first..];
    // Roots at zero: trailing zeros.
    let nz = c.iter().rev().take_while(|&&x| x == 0.0).count();
    let c_nz = &c[..c.len() - nz];
    let mut roots = vec![Complex64::new(0.0, 0.0); nz];
    let lead = c_nz[0];
    let spread = c_nz[1..]
        .iter()
        .fold(0.0_f64, |m, v| m.max((v / lead).abs()));
    if c_nz.len() > 2 && !(spread <= 1e100) {
        roots.extend(scaled_roots(c_nz)?);
    } else {
        roots.extend(nonzero_roots(c_nz)?);
    }
    Ok(roots)
}

/// Roots of a polynomial with ratios `|c_i / c_0|` beyond `1e100` (where the
/// companion matrix's arithmetic overflows: `-1e308` as a coefficient gave
/// roots of modulus 0.9 instead of 1e61): in `z = s w` with
/// `s = max_i |c_i / c_0|^(1/i)` (a bound on the root moduli), computed
/// through logarithms, so that every scaled coefficient is at most 1 in
/// modulus (tiny ones may underflow: roots far below the largest are lost
/// to zero, which their conditioning makes unavoidable anyway).
fn scaled_roots(c: &[f64]) -> Result<Vec<Complex64>> {
    let l0 = c[0].abs().ln();
    let ln_s = c
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, v)| **v != 0.0)
        .map(|(i, v)| (v.abs().ln() - l0) / i as f64)
        .fold(f64::NEG_INFINITY, f64::max);
    let scaled: Vec<f64> = c
        .iter()
        .enumerate()
        .map(|(i, &ci)| {
            if ci == 0.0 {
                0.0
            } else {
                (ci / c[0]).signum() * (ci.abs().ln() - l0 - i as f64 * ln_s).exp()
            }
        })
        .collect();
    let s = ln_s.exp();
    Ok(nonzero_roots(&scaled)?.into_iter().map(|w| w * s).collect())
}

/// Roots of `c` (descending, `c[0] != 0`, `c[n] != 0`).
fn nonzero_roots(c_nz: &[f64]) -> Result<Vec<Complex64>> {
    let mut roots = Vec::with_capacity(c_nz.len());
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
            let eig = match companion_eigenvalues(m) {
                Ok(e) => e,
                Err(Error::NotConverged(what)) => aberth_poly(c_nz).ok_or_else(|| {
                    Error::NotConverged(format!("{what}, and then the Aberth–Ehrlich iteration"))
                })?,
                Err(e) => return Err(e),
            };
            for z in eig {
                roots.push(polish(c_nz, z));
            }
        }
    }
    Ok(roots)
}

/// Most Aberth–Ehrlich sweeps.
const ABERTH_MAX_ITER: usize = 2000;

/// The Aberth–Ehrlich iteration: `z_i -= w_i / (1 - w_i sum_{j != i} 1/(z_i - z_j))`
/// with `w_i = p(z_i)/p'(z_i)` from `ratio`, which also says whether `z_i`
/// already meets the backward-error test. `None` if it does not converge.
fn aberth(
    mut z: Vec<Complex64>,
    ratio: impl Fn(Complex64) -> (Complex64, bool),
) -> Option<Vec<Complex64>> {
    let n = z.len();
    let mut done = vec![false; n];
    for _ in 0..ABERTH_MAX_ITER {
        let mut all = true;
        for i in 0..n {
            if done[i] {
                continue;
            }
            let (w, small) = ratio(z[i]);
            if small {
                done[i] = true;
                continue;
            }
            let mut sum = Complex64::new(0.0, 0.0);
            for j in 0..n {
                if j != i {
                    sum += (z[i] - z[j]).inv();
                }
            }
            let corr = w / (Complex64::new(1.0, 0.0) - w * sum);
            if !corr.is_finite() {
                // Two iterates collided or the ratio overflowed: nudge.
                z[i] *= Complex64::new(1.0 + 1e-7, 1e-7);
                all = false;
                continue;
            }
            z[i] -= corr;
            if corr.norm() <= 4.0 * f64::EPSILON * z[i].norm() {
                done[i] = true;
            } else {
                all = false;
            }
        }
        if all {
            return z.iter().all(|v| v.is_finite()).then_some(z);
        }
    }
    None
}

/// Starting points for Aberth–Ehrlich: for each edge of the upper convex hull
/// of `(k, log|a_k|)` (ascending `a`), as many points as its width on the
/// circle of the radius it gives, at staggered angles.
fn newton_polygon_starts(asc: &[f64]) -> Vec<Complex64> {
    let n = asc.len() - 1;
    let pts: Vec<(usize, f64)> = asc
        .iter()
        .enumerate()
        .filter(|(_, a)| **a != 0.0)
        .map(|(k, a)| (k, a.abs().ln()))
        .collect();
    let mut hull: Vec<(usize, f64)> = Vec::new();
    for &p in &pts {
        while hull.len() >= 2 {
            let (a, b) = (hull[hull.len() - 2], hull[hull.len() - 1]);
            // Keep b only if it lies above the segment a-p.
            let cross =
                (b.0 as f64 - a.0 as f64) * (p.1 - a.1) - (b.1 - a.1) * (p.0 as f64 - a.0 as f64);
            if cross >= 0.0 {
                hull.pop();
            } else {
                break;
            }
        }
        hull.push(p);
    }
    let mut z = Vec::with_capacity(n);
    for w in hull.windows(2) {
        let (k0, l0) = w[0];
        let (k1, l1) = w[1];
        let m = k1 - k0;
        let r = ((l0 - l1) / m as f64).exp();
        for j in 0..m {
            let angle = 2.0 * std::f64::consts::PI * j as f64 / m as f64
                + 2.0 * std::f64::consts::PI * k0 as f64 / n as f64
                + 0.4;
            z.push(Complex64::from_polar(r, angle));
        }
    }
    z
}

/// Roots of `sum c[i] z^(n-i)` (descending, `c[0] != 0`, `c[n] != 0`) by Aberth–Ehrlich.
pub fn aberth_poly(c: &[f64]) -> Option<Vec<Complex64>> {
    let n = c.len() - 1;
    let asc: Vec<f64> = c.iter().rev().copied().collect();
    let starts = newton_polygon_starts(&asc);
    if starts.len() != n {
        return None;
    }
    let ratio = |z: Complex64| -> (Complex64, bool) {
        let zero = Complex64::new(0.0, 0.0);
        if z.norm() <= 1.0 {
            // Horner on p, p' and on the bound sum |c_i| |z|^(n-i).
            let (mut p, mut dp, mut b) = (zero, zero, 0.0);
            let az = z.norm();
            for &ci in c {
                dp = dp * z + p;
                p = p * z + ci;
                b = b * az + ci.abs();
            }
            (p / dp, p.norm() <= 4.0 * n as f64 * f64::EPSILON * b)
        } else {
            // p(z) = z^n r(1/z): p/p' = z r / (n r - w r') with w = 1/z.
            let w = z.inv();
            let aw = w.norm();
            let (mut r, mut dr, mut b) = (zero, zero, 0.0);
            for &ci in c.iter().rev() {
                dr = dr * w + r;
                r = r * w + ci;
                b = b * aw + ci.abs();
            }
            let q = z * r / (r * n as f64 - w * dr);
            (q, r.norm() <= 4.0 * n as f64 * f64::EPSILON * b)
        }
    };
    aberth(starts, ratio)
}

/// Roots of a Chebyshev series (ascending, `a[n] != 0`) by Aberth–Ehrlich,
/// started near the Chebyshev points (slightly off the real axis).
pub fn aberth_cheb(a: &[f64]) -> Option<Vec<Complex64>> {
    let n = a.len() - 1;
    let d = crate::lti::chebyshev::derivative(a);
    let abs_a: Vec<f64> = a.iter().map(|v| v.abs()).collect();
    let starts: Vec<Complex64> = (0..n)
        .map(|k| {
            let t = std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
            Complex64::new(1.05 * t.cos(), 0.1 + 0.05 * t.sin())
        })
        .collect();
    let ratio = |x: Complex64| -> (Complex64, bool) {
        let p = clenshaw(a, x);
        let dp = clenshaw(&d, x);
        // |T_k(x)| <= rho^k with rho = |x| + sqrt(|x|^2 + 1).
        let ax = x.norm();
        let rho = ax + (ax * ax + 1.0).sqrt();
        let bound = abs_a.iter().rev().fold(0.0, |acc, &v| acc * rho + v);
        (p / dp, p.norm() <= 4.0 * n as f64 * f64::EPSILON * bound)
    };
    aberth(starts, ratio)
}

/// Stable quadratic formula for `a z^2 + b z + c`, `a != 0`.
pub fn quadratic(a: f64, b: f64, c: f64) -> [Complex64; 2] {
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

/// Eigenvalues of a companion or colleague matrix, after balancing, with an
/// iteration budget scaled to its size (`30 n`, at least 300; Francis
/// iterations need about `3 n` when they converge), so that a stall falls
/// back to Aberth–Ehrlich quickly.
fn companion_eigenvalues(mut m: DMatrix<f64>) -> Result<Vec<Complex64>> {
    balance(&mut m);
    let budget = (30 * m.nrows()).clamp(300, SCHUR_MAX_ITER);
    Schur::try_new(m, f64::EPSILON, budget)
        .map(|s| s.complex_eigenvalues().iter().copied().collect())
        .ok_or_else(|| Error::NotConverged("eigenvalue iteration (real Schur)".into()))
}

/// Eigenvalues of a real square matrix, after diagonal balancing; if the
/// real Schur iteration stalls, once more after an orthogonal similarity
/// `Q M Q` (`Q` a fixed Householder reflection), which moves the iteration
/// off the symmetric configurations where unshifted-looking stalls happen.
pub(crate) fn eigenvalues(mut m: DMatrix<f64>) -> Result<Vec<Complex64>> {
    balance(&mut m);
    if let Some(schur) = Schur::try_new(m.clone(), f64::EPSILON, SCHUR_MAX_ITER) {
        return Ok(schur.complex_eigenvalues().iter().copied().collect());
    }
    let n = m.nrows();
    let v = nalgebra::DVector::<f64>::from_fn(n, |i, _| 1.0 + ((i * 7919) % 13) as f64 / 13.0);
    let q = DMatrix::<f64>::identity(n, n) - (&v * v.transpose()) * (2.0 / v.norm_squared());
    let rotated = &q * &m * &q;
    let schur = Schur::try_new(rotated, f64::EPSILON, SCHUR_MAX_ITER)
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
            // (Non-finite sums would make the scaling loops below endless.)
            if c == 0.0 || r == 0.0 || !c.is_finite() || !r.is_finite() {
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
pub fn chebyshev_roots(a: &[f64]) -> Result<Vec<Complex64>> {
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
            let eig = match companion_eigenvalues(m) {
                Ok(e) => e,
                Err(Error::NotConverged(what)) => aberth_cheb(a).ok_or_else(|| {
                    Error::NotConverged(format!("{what}, and then the Aberth–Ehrlich iteration"))
                })?,
                Err(e) => return Err(e),
            };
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
