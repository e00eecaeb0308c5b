//! The exact minimum of `Re H(e^{j theta})` over the unit circle.
//!
//! `Re H = R(x) / Q(x)` with `x = cos(theta)`, `R = Re[N(z) D(1/z)]` and
//! `Q = |D|^2` both Chebyshev series in `x` (docs/theory.md: the self-reciprocal
//! polynomial `z^deg [N(z) D(1/z) + N(1/z) D(z)]` is `2 R` written in `z`). Its
//! critical points on `(-1, 1)` are the real roots of the Chebyshev series
//! `R' Q - R Q'`, found as eigenvalues of the colleague matrix; `theta = 0` and
//! `theta = pi` are critical in `theta` always.
//!
//! Usually these roots can be proven to enclose every critical point, one in
//! each of a set of tiny intervals (Gerschgorin discs with the rounding of
//! the whole computation bounded, see `certify`): then `Re H` is evaluated
//! once at each, and only those that can hold the minimum are refined by
//! Newton's method. When the proof fails (clustered or lightly damped poles,
//! near-multiple critical points), every candidate, plus the pole angles as
//! safety seeds for lightly damped poles (and, from order 3 on, the local
//! minima of a uniform sampling, against clustered poles), is polished by a
//! safeguarded Newton descent on `Re H(theta)` itself. Either way the
//! reported minimum is a value the function takes, evaluated from the
//! complex polynomials.

use crate::error::Result;
use crate::lti::{Poly, chebyshev, roots, unit};
use num_complex::Complex64;
use std::f64::consts::PI;

/// The extrema of `Re H(e^{j theta})` over `theta` in `[0, pi]` (by symmetry, all of the circle).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RealPartExtrema {
    /// `min_theta Re H(e^{j theta})`.
    pub min: f64,
    /// An angle in `[0, pi]` where the minimum is attained.
    pub theta_at_min: f64,
    /// `max_theta Re H(e^{j theta})` over the critical points (a scale for tolerances).
    pub max: f64,
    /// Whether every critical point was enclosed (the minimum is then at one
    /// of the candidates evaluated); otherwise the seeded search, which may
    /// miss a narrow dip.
    pub enclosed: bool,
}

/// Uniform samples of `Re H` per degree of `H` used as extra seeds (order >= 3).
const SAMPLES_PER_DEGREE: usize = 16;

/// `Re H`, `d/dtheta Re H`, `d^2/dtheta^2 Re H` at `theta`.
pub fn re_h_derivatives(num: &Poly, den: &Poly, theta: f64) -> (f64, f64, f64) {
    let z = unit(theta);
    let [n0, n1, n2] = num.eval_with_derivatives(z);
    let [d0, d1, d2] = den.eval_with_derivatives(z);
    let h = n0 / d0;
    let h1 = (n1 * d0 - n0 * d1) / (d0 * d0);
    let h2 = (n2 * d0 - n0 * d2) / (d0 * d0) - h1 * d1 * 2.0 / d0;
    let j = Complex64::new(0.0, 1.0);
    let f1 = (j * z * h1).re;
    let f2 = -(z * h1 + z * z * h2).re;
    (h.re, f1, f2)
}

/// `Re H(e^{j theta})`, in floating point.
pub fn re_h(num: &Poly, den: &Poly, theta: f64) -> f64 {
    let z = unit(theta);
    (num.eval_complex(z) / den.eval_complex(z)).re
}

fn fold_angle(theta: f64) -> f64 {
    let t = theta.rem_euclid(2.0 * PI);
    if t > PI { 2.0 * PI - t } else { t }
}

/// Safeguarded Newton descent on `Re H(theta)` from `theta0`; with
/// `leave_maxima`, a start at a point of zero slope that is a maximum (the
/// ends 0 and pi have zero slope by symmetry) steps off it instead of stopping.
fn polish_min(num: &Poly, den: &Poly, theta0: f64, leave_maxima: bool) -> (f64, f64) {
    let mut theta = fold_angle(theta0);
    let (mut f, mut g, mut h) = re_h_derivatives(num, den, theta);
    if !f.is_finite() {
        return (theta, f);
    }
    for _ in 0..80 {
        // (fold_angle reflects a step past either end back into [0, pi].)
        if g == 0.0 && !(leave_maxima && h < 0.0) {
            break;
        }
        let mut step = if h > 0.0 { -g / h } else { -g.signum() * 1e-3 };
        if step.abs() > 0.5 {
            step = 0.5 * step.signum();
        }
        if step.abs() <= 1e-15 * (1.0 + theta) {
            break;
        }
        // Converged: the quadratic model promises a fall below the rounding
        // of `f` itself, which no step (nor the 40 halvings below) can show.
        // (Not near underflow, where `g^2` and `eps f` vanish.)
        if h > 0.0 && f.abs() > 1e-280 && 0.5 * (g * (g / h)).abs() <= 1e-3 * f64::EPSILON * f.abs()
        {
            break;
        }
        let mut accepted = false;
        let mut t = 1.0;
        for _ in 0..40 {
            let cand = fold_angle(theta + t * step);
            let fc = re_h(num, den, cand);
            if fc < f {
                theta = cand;
                accepted = true;
                break;
            }
            t *= 0.5;
        }
        if !accepted {
            break;
        }
        let (fn_, gn, hn) = re_h_derivatives(num, den, theta);
        f = fn_;
        g = gn;
        h = hn;
        if (t * step).abs() <= 1e-15 * (1.0 + theta) {
            break;
        }
    }
    (theta, f)
}

/// The exact extrema of `Re N/D` on the unit circle. `D` must have no roots on
/// the unit circle (the caller checks); `pole_angles` are extra seeds.
///
/// First the enclosure of [`certify`]: when every root of the critical-point
/// series `s` is enclosed in a disc that provably holds exactly one root of
/// the series the exact coefficients of `N`, `D` define (rounding in forming
/// `s` included), every critical point of `Re H` on `(0, pi)` lies in a known
/// tiny interval, and only those that can hold the minimum are refined
/// ([`extrema_certified`]): no seeds, no descents from maxima. Otherwise
/// (clustered or repeated poles, near-multiple critical points, poles very
/// close to the circle) the seeded search of [`extrema_seeded`].
pub fn real_part_extrema(
    num: &Poly,
    den: &Poly,
    pole_seeds: &[(f64, f64)],
) -> Result<RealPartExtrema> {
    let n_asc = num.ascending();
    let d_asc = den.ascending();
    let (s, a, b) = critical_series(&n_asc, &d_asc);
    let roots = roots::chebyshev_roots(&s)?;
    if let Some(crit) = certify(&n_asc, &d_asc, a, b, &s, &roots) {
        return Ok(extrema_certified(num, den, &crit));
    }
    Ok(extrema_seeded(num, den, &roots, pole_seeds))
}

/// The Chebyshev series `R' Q - R Q'` in `cos theta` whose roots on `(0, pi)`
/// are the critical points of `Re H = R / Q` (`R`, `Q` the cross-cosine series
/// of the numerator and denominator given ascending), with `a`, `b` the
/// lengths of `R`, `Q` less one.
pub fn critical_series(n_asc: &[f64], d_asc: &[f64]) -> (Vec<f64>, usize, usize) {
    let r = chebyshev::cross_cosine_series(n_asc, d_asc);
    let q = chebyshev::cross_cosine_series(d_asc, d_asc);
    let mut s = chebyshev::sub(
        &chebyshev::mul(&chebyshev::derivative(&r), &q),
        &chebyshev::mul(&r, &chebyshev::derivative(&q)),
    );
    // The top coefficient of `R' Q - R Q'` is `(a - b) r_a q_b`: zero when
    // a = b, whatever the rounding left.
    let (a, b) = (r.len() - 1, q.len() - 1);
    if a == b && a >= 1 && s.len() == a + b {
        s[a + b - 1] = 0.0;
    }
    (s, a, b)
}

/// A critical point of `Re H` enclosed: `theta` its estimate, the exact one
/// in `[lo, hi]` (angles in `[0, pi]`).
#[derive(Debug, Clone, Copy)]
pub struct Enclosed {
    theta: f64,
    /// The enclosure's lower end.
    pub lo: f64,
    /// The enclosure's upper end.
    pub hi: f64,
}

/// Widest enclosure (radians) [`certify`] accepts: wider ones mean a badly
/// conditioned critical point, left to the seeded search.
const MAX_ENCLOSURE: f64 = 1e-2;

/// Encloses every critical point of `Re H(theta)` in `(0, pi)`, or `None`.
///
/// `Re H = R(x) / Q(x)` with `x = cos(theta)`, and `d/dtheta Re H =
/// -sin(theta) s(x) / Q(x)^2` with `s = R' Q - R Q'`, so the critical points
/// in `(0, pi)` are the real roots of `s` in `(-1, 1)`. The argument:
///
/// 1. The computed `s` (`p` below) differs from the exact one, `s*` (from the
///    exact coefficients of `N`, `D`), by at most `E_k` in coefficient `k`
///    ([`coefficient_error_bound`]); the top coefficient (structurally
///    `(a - b) r_a q_b`) is exactly zero when `a = b`, and `p` has it zero.
/// 2. For `x = (w + 1/w) / 2` with `|w| = omega >= 1`, `|T_k(x)| <= omega^k`,
///    so `|s*(x) - p(x)| <= sum_k E_k omega^k`; Clenshaw's rounding at `x` has
///    a running error bound (`clenshaw_bound`). Hence `|s*(z_i)|` has an
///    upper bound at each computed root `z_i` of `p`; and `s*` has degree `K`
///    exactly (`E_k = 0` above `K`, `|p_K| > 2 E_K`), with leading
///    coefficient at least `2^(K-1) (|p_K| - E_K)` in modulus.
/// 3. Gerschgorin on the Durand–Kerner matrix `diag(z) - W 1^T`, whose
///    characteristic polynomial is `s*` (normalised) when `W_i = s*(z_i) /
///    (lead prod_{j != i} (z_i - z_j))`: every root of `s*` lies in one of
///    the discs `|z - z_i| <= K |W_i|`, and a disc that meets no other holds
///    exactly one. With the upper bounds of step 2 in place of `|W_i|` the
///    (larger) discs hold for `s*` whatever the rounding.
/// 4. Every disc meeting the segment `[-1, 1]` must meet no other disc, and
///    neither may its mirror image: then its one root is real (the conjugate
///    root lies in the mirror disc, hence in this one). The real points of
///    the disc, mapped by `acos`, enclose the critical point. Any other
///    outcome (discs that touch near the segment, a wide enclosure) fails.
///
/// So every critical point in `(0, pi)` is in one of the returned intervals,
/// each holding exactly one, a simple root of `s*`: a strict local extremum.
pub fn certify(
    n_asc: &[f64],
    d_asc: &[f64],
    a: usize,
    b: usize,
    s: &[f64],
    roots: &[Complex64],
) -> Option<Vec<Enclosed>> {
    let eps = f64::EPSILON;
    // The bounds below are relative ones: they need products of up to four
    // coefficients to stay clear of underflow and overflow (a denominator
    // led by 1e308, normalised, has subnormal coefficients).
    if n_asc
        .iter()
        .chain(d_asc)
        .any(|&c| c != 0.0 && !(1e-70..=1e70).contains(&c.abs()))
    {
        return None;
    }
    let err = coefficient_error_bound(n_asc, d_asc, a, b);
    if err.iter().any(|e| !e.is_finite()) {
        return None;
    }
    let Some(k) = s.iter().rposition(|&c| c != 0.0) else {
        // s = 0 in floating point: only a constant `Re H` (a = b = 0) is certain.
        return (a == 0 && b == 0).then(Vec::new);
    };
    // Above `k` the exact coefficients must be zero too, and the top one
    // certainly nonzero: then `s*` has degree `k` exactly.
    if err[k + 1..].iter().any(|&e| e != 0.0) || s[k].abs() <= 2.0 * err[k] {
        return None;
    }
    let p = &s[..=k];
    let delta = err[k];
    if k == 0 {
        // s* is a nonzero constant: no critical points.
        return Some(Vec::new());
    }
    if roots.len() != k {
        return None;
    }
    // |lead of s*| >= 2^(K-1) (|p_K| - delta).
    let lead = (k as f64 - 1.0).exp2() * (p[k].abs() - delta);
    let kf = k as f64;
    let mut radius = Vec::with_capacity(k);
    for (i, &zi) in roots.iter().enumerate() {
        if !zi.is_finite() {
            return None;
        }
        let (val, eval_err) = clenshaw_bound(p, zi);
        let omega = joukowski_modulus(zi);
        let mut coef_err = 0.0;
        let mut wj = 1.0;
        for &e in &err[..=k] {
            coef_err += e * wj;
            wj *= omega;
        }
        let mut prod = 1.0;
        for (j, &zj) in roots.iter().enumerate() {
            if j != i {
                prod *= (zi - zj).norm_sqr().sqrt();
            }
        }
        if !(prod.is_finite() && prod > 0.0) {
            return None;
        }
        // (The factor covers the rounding of the product and the quotient.)
        let w = (val.norm() + eval_err + coef_err) / (lead * prod) * (1.0 + 4.0 * (kf + 2.0) * eps);
        let rho = kf * w;
        if !rho.is_finite() {
            return None;
        }
        radius.push(rho);
    }
    // Gerschgorin: every root of `s*` is in the union of the discs, and a
    // disc that meets no other holds exactly one. Only discs meeting the
    // segment [-1, 1] matter; each must be isolated, and so must its mirror
    // image (then its root is real: the conjugate root is in the mirror disc,
    // which meets no disc but this one).
    let mut out = Vec::new();
    let apart = |z: Complex64, r: f64, j: usize| {
        (z - roots[j]).norm_sqr() > ((r + radius[j]) * (1.0 + 4.0 * eps)).powi(2)
    };
    for (i, (&zi, &ri)) in roots.iter().zip(&radius).enumerate() {
        // Distance from the disc centre to the segment [-1, 1].
        let dx = (zi.re.abs() - 1.0).max(0.0);
        if dx.hypot(zi.im) > ri {
            continue;
        }
        if !(0..k).all(|j| j == i || (apart(zi, ri, j) && apart(zi.conj(), ri, j))) {
            return None;
        }
        // Real points of the disc: |x - Re z| <= sqrt(r^2 - Im^2) <= r.
        let lo = (zi.re - ri).max(-1.0);
        let hi = (zi.re + ri).min(1.0);
        if lo > hi {
            continue;
        }
        let x = zi.re.clamp(lo, hi);
        let (t_lo, t_hi) = (hi.acos(), lo.acos());
        if t_hi - t_lo > MAX_ENCLOSURE || t_hi.is_nan() || t_lo.is_nan() {
            return None;
        }
        out.push(Enclosed {
            theta: x.acos().clamp(t_lo, t_hi),
            lo: t_lo,
            hi: t_hi,
        });
    }
    Some(out)
}

/// Coefficientwise bounds `E_k >= |s*_k - s_k|` of the rounding in forming
/// `s = R' Q - R Q'` from `N`, `D` (ascending coefficients): every operation
/// repeated on the moduli of its inputs gives the sum of the moduli of the
/// terms summed into each coefficient, and a sum of `m` rounded products is
/// off by at most `gamma_m` of that sum. Forming `R` and `Q` (sums of at most
/// `2L` products, `L` the longer list), the derivative (at most `a` sums, by
/// a recurrence with nonnegative weights, which carries the moduli through),
/// the products (at most `2L` sums) and the difference add up to at most
/// `(7L + 3) eps` times the modulus series `|R|' |Q| + |R| |Q|'`; the bound
/// doubles that. The top coefficient of `s*` is exactly zero when `a = b`.
fn coefficient_error_bound(n_asc: &[f64], d_asc: &[f64], a: usize, b: usize) -> Vec<f64> {
    let abs = |v: &[f64]| v.iter().map(|c| c.abs()).collect::<Vec<_>>();
    let (n, d) = (abs(n_asc), abs(d_asc));
    let r = chebyshev::cross_cosine_series(&n, &d);
    let q = chebyshev::cross_cosine_series(&d, &d);
    let x = chebyshev::mul(&chebyshev::derivative(&r), &q);
    let y = chebyshev::mul(&r, &chebyshev::derivative(&q));
    let len = n_asc.len().max(d_asc.len()) as f64;
    let c = 2.0 * (7.0 * len + 3.0) * f64::EPSILON;
    let mut e = vec![0.0; x.len().max(y.len())];
    for (i, v) in x.iter().enumerate() {
        e[i] += c * v;
    }
    for (i, v) in y.iter().enumerate() {
        e[i] += c * v;
    }
    if a == b && a >= 1 && e.len() == a + b {
        e[a + b - 1] = 0.0;
    }
    e
}

/// `max(|w|, 1/|w|)` for `x = (w + 1/w) / 2`: `|T_k(x)| <= omega^k` and
/// `|U_k(x)| <= (k + 1) omega^k` (1 on `[-1, 1]`), with a margin for rounding.
fn joukowski_modulus(x: Complex64) -> f64 {
    let one = Complex64::new(1.0, 0.0);
    let w = x + (x - one).sqrt() * (x + one).sqrt();
    let m = w.norm();
    let m = if m >= 1.0 { m } else { 1.0 / m };
    if m.is_finite() {
        m * (1.0 + 1e-12)
    } else {
        f64::INFINITY
    }
}

/// Clenshaw at a complex point with a running bound on its rounding error:
/// step `k` commits an error `e_k` of at most `c eps mu_k` (`mu_k` the sum
/// of the moduli of its terms, `c = 8` for a complex product and two sums),
/// which enters the result exactly as a change of `a_k` would, times
/// `T_k(x)`, `|T_k| <= omega^k`. The bound is doubled (first order).
fn clenshaw_bound(a: &[f64], x: Complex64) -> (Complex64, f64) {
    let zero = Complex64::new(0.0, 0.0);
    let omega = joukowski_modulus(x);
    // (|re| + |im| bounds the modulus from above, and costs no hypot.)
    let abs1 = |c: Complex64| c.re.abs() + c.im.abs();
    let ax = abs1(x);
    let (mut b1, mut b2) = (zero, zero);
    let mut bound = 0.0;
    let mut wk = omega.powi(a.len() as i32 - 1);
    for &ak in a[1..].iter().rev() {
        let b0 = x * b1 * 2.0 - b2 + ak;
        bound += (ak.abs() + 2.0 * ax * abs1(b1) + abs1(b2)) * wk;
        b2 = b1;
        b1 = b0;
        wk /= omega;
    }
    let y = x * b1 - b2 + a[0];
    bound += a[0].abs() + ax * abs1(b1) + abs1(b2);
    // (Plus a floor far above what underflow in the products could add.)
    let floor = 1e-300 * a.len() as f64 * omega.powi(a.len() as i32);
    (y, 16.0 * f64::EPSILON * bound + floor)
}

/// Extrema from enclosed critical points: `Re H` at `0`, `pi` and every
/// enclosed critical point, in ascending order of value. Each is a strict
/// local extremum (a simple root of `s*`), and the minimum over `[0, pi]` is
/// at one of them, so no descent from a maximum and no seed is needed.
///
/// A candidate is refined (Newton within its interval) unless a lower bound
/// of `Re H` on its interval is above the best refined value: Taylor's bound
/// `f - |g| w - |h| w^2` (`f`, `g`, `h` value, slope and curvature at the
/// estimate, `w` the distance to the farther end of the interval), which
/// allows `|Re H''|` up to twice `|h|` on the interval. It is used only for
/// intervals narrower than `NARROW` (1e-6 rad): were `Re H''` to grow beyond
/// that within so short a distance, the minimum could still be off by no
/// more than the fall of `Re H` within the interval, itself at most `|g| w +
/// max|Re H''| w^2 / 2`, far below the tolerances. On a narrow interval a
/// negative curvature marks the maximum; on a wider one a candidate whose
/// Newton refinement does not settle is also polished by the safeguarded
/// descent of the seeded search.
pub fn extrema_certified(num: &Poly, den: &Poly, crit: &[Enclosed]) -> RealPartExtrema {
    let mut cands: Vec<(Enclosed, f64, f64, f64)> = Vec::with_capacity(crit.len() + 2);
    for e in [0.0, PI]
        .iter()
        .map(|&t| Enclosed {
            theta: t,
            lo: t,
            hi: t,
        })
        .chain(crit.iter().copied())
    {
        let (f, g, h) = re_h_derivatives(num, den, e.theta);
        cands.push((e, f, g, h));
    }
    let max = cands.iter().map(|c| c.1).fold(f64::NEG_INFINITY, f64::max);
    cands.sort_by(|x, y| x.1.total_cmp(&y.1));
    let mut best = (f64::INFINITY, 0.0);
    let consider = |best: &mut (f64, f64), t: f64, v: f64| {
        if v < best.0 || (v == best.0 && t < best.1) {
            *best = (v, t);
        }
    };
    for &(e, f, g, h) in &cands {
        let w = (e.theta - e.lo).max(e.hi - e.theta);
        let narrow = w <= NARROW;
        if narrow && f - (g.abs() * w + h.abs() * w * w) > best.0 {
            continue;
        }
        let (t, v, settled) = refine_within(num, den, e, f, g, h);
        consider(&mut best, t, v);
        if !settled && !narrow {
            let (t, v) = polish_min(num, den, e.theta, true);
            consider(&mut best, t, v);
        }
    }
    RealPartExtrema {
        min: best.0,
        theta_at_min: best.1,
        max,
        enclosed: true,
    }
}

/// Intervals up to this width (radians) get the Taylor band of [`extrema_certified`].
const NARROW: f64 = 1e-6;

/// Newton's method on `d/dtheta Re H` from `e.theta`, kept in `[e.lo,
/// e.hi]`, accepting only steps that lower `Re H` (a maximum stays put).
/// Returns the angle, the value, and whether the iteration settled: the last
/// Newton step (taken or not) below `1e-7` rad, or stopped by an end of the
/// interval, or at a point of zero slope.
fn refine_within(num: &Poly, den: &Poly, e: Enclosed, f: f64, g: f64, h: f64) -> (f64, f64, bool) {
    let (mut theta, mut f, mut g, mut h) = (e.theta, f, g, h);
    for _ in 0..40 {
        if g == 0.0 {
            return (theta, f, true);
        }
        if h.is_nan() || h <= 0.0 {
            // A maximum (or a point of no curvature): settled if at it.
            return (theta, f, (g / h).abs() <= 1e-7);
        }
        let cand = (theta - g / h).clamp(e.lo, e.hi);
        let step = (cand - theta).abs();
        if cand == theta {
            return (theta, f, true);
        }
        let (fc, gc, hc) = re_h_derivatives(num, den, cand);
        if fc.is_nan() || fc >= f {
            return (theta, f, step <= 1e-7);
        }
        (theta, f, g, h) = (cand, fc, gc, hc);
        if step <= 1e-15 * (1.0 + theta) {
            return (theta, f, true);
        }
    }
    (theta, f, false)
}

/// The seeded search (the fallback of [`real_part_extrema`]): every real-ish
/// root of `s`, plus the pole angles as safety seeds for lightly damped poles
/// (and, from order 3 on, the local minima of a uniform sampling, against
/// clustered poles), polished by a safeguarded Newton descent on `Re H`.
pub fn extrema_seeded(
    num: &Poly,
    den: &Poly,
    roots: &[Complex64],
    pole_seeds: &[(f64, f64)],
) -> RealPartExtrema {
    let mut candidates: Vec<f64> = vec![0.0, PI];
    for x in roots {
        if x.im.abs() <= 0.05 * (1.0 + x.re.abs()) && x.re.abs() <= 1.05 {
            candidates.push(x.re.clamp(-1.0, 1.0).acos());
        }
    }
    for &(angle, width) in pole_seeds {
        let a = fold_angle(angle);
        candidates.push(a);
        candidates.push(fold_angle(a + width));
        candidates.push(fold_angle(a - width));
    }
    // Clustered poles (several at about the same angle, even well inside the
    // circle) make the roots of `s` so ill-conditioned that whole groups of
    // real critical points come out as complex pairs, or move by 0.1 and
    // more, or past x = +-1 (then clamped to an end that may be a maximum):
    // a minimum can be left with no candidate in its basin. From order 3 on,
    // the local minima of a uniform sampling (16 points per degree) are extra
    // seeds that do not depend on root accuracy, the pole seeds reach further
    // (see `pole_seeds`), and the descent leaves maxima of zero slope. With
    // at most two poles the roots of `s` (degree <= 3) lose at most
    // `sqrt(eps)`, which the polishing recovers, so the m = 2 grids stay fast.
    let robust = den.degree() >= 3;
    if robust {
        let deg = den.degree().max(num.degree());
        let m = SAMPLES_PER_DEGREE * (deg + 1);
        let at = |i: usize| PI * i as f64 / (m - 1) as f64;
        let vals: Vec<f64> = (0..m).map(|i| re_h(num, den, at(i))).collect();
        for i in 1..m - 1 {
            if vals[i] <= vals[i - 1] && vals[i] <= vals[i + 1] {
                candidates.push(at(i));
            }
        }
    }
    // Conjugate root pairs and real poles give the same candidate twice.
    candidates.sort_by(f64::total_cmp);
    candidates.dedup();
    let mut best = (f64::INFINITY, 0.0);
    let mut max = f64::NEG_INFINITY;
    for &c in &candidates {
        let v0 = re_h(num, den, c);
        if v0 > max {
            max = v0;
        }
        let (t, v) = polish_min(num, den, c, robust);
        if v < best.0 || (v == best.0 && t < best.1) {
            best = (v, t);
        }
    }
    RealPartExtrema {
        min: best.0,
        theta_at_min: best.1,
        max,
        enclosed: false,
    }
}

/// Seeds for the polishing from pole locations: `(angle, 1 - |p|)` for poles
/// close to the unit circle, whose narrow dips in `Re H` are the ones a
/// root-conditioning error could make the critical points miss: within 0.05
/// of the circle for one or two poles, within 0.2 from three poles on (where
/// clusters of poles at about 0.8..0.95 otherwise hide dips narrower than
/// the uniform sampling of `real_part_extrema`).
pub fn pole_seeds(poles: &[Complex64]) -> Vec<(f64, f64)> {
    let band = if poles.len() >= 3 { 0.2 } else { 0.05 };
    poles
        .iter()
        .filter(|p| p.im >= 0.0 && (p.norm() - 1.0).abs() < band)
        .map(|p| (p.arg(), (1.0 - p.norm()).abs().max(1e-12)))
        .collect()
}
