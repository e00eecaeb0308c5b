//! The exact minimum of `Re H(e^{j theta})` over the unit circle.
//!
//! `Re H = R(x) / Q(x)` with `x = cos(theta)`, `R = Re[N(z) D(1/z)]` and
//! `Q = |D|^2` both Chebyshev series in `x` (SPEC §4: the self-reciprocal
//! polynomial `z^deg [N(z) D(1/z) + N(1/z) D(z)]` is `2 R` written in `z`). Its
//! critical points on `(-1, 1)` are the real roots of the Chebyshev series
//! `R' Q - R Q'`, found as eigenvalues of the colleague matrix; `theta = 0` and
//! `theta = pi` are critical in `theta` always. Every candidate, plus the pole
//! angles as safety seeds for lightly damped poles (and, from order 3 on, the
//! local minima of a uniform sampling, against clustered poles), is then polished by a
//! safeguarded Newton iteration on `Re H(theta)` itself, evaluated from the
//! complex polynomials, so the reported minimum is a value the function takes.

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
}

/// Uniform samples of `Re H` per degree of `H` used as extra seeds (order >= 3).
const SAMPLES_PER_DEGREE: usize = 16;

/// `Re H`, `d/dtheta Re H`, `d^2/dtheta^2 Re H` at `theta`.
pub(crate) fn re_h_derivatives(num: &Poly, den: &Poly, theta: f64) -> (f64, f64, f64) {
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

fn re_h(num: &Poly, den: &Poly, theta: f64) -> f64 {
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
pub(crate) fn real_part_extrema(
    num: &Poly,
    den: &Poly,
    pole_seeds: &[(f64, f64)],
) -> Result<RealPartExtrema> {
    let n_asc = num.ascending();
    let d_asc = den.ascending();
    let r = chebyshev::cross_cosine_series(&n_asc, &d_asc);
    let q = chebyshev::cross_cosine_series(&d_asc, &d_asc);
    let s = chebyshev::sub(
        &chebyshev::mul(&chebyshev::derivative(&r), &q),
        &chebyshev::mul(&r, &chebyshev::derivative(&q)),
    );
    let mut candidates: Vec<f64> = vec![0.0, PI];
    for x in roots::chebyshev_roots(&s)? {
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
    Ok(RealPartExtrema {
        min: best.0,
        theta_at_min: best.1,
        max,
    })
}

/// Seeds for the polishing from pole locations: `(angle, 1 - |p|)` for poles
/// close to the unit circle, whose narrow dips in `Re H` are the ones a
/// root-conditioning error could make the critical points miss: within 0.05
/// of the circle for one or two poles, within 0.2 from three poles on (where
/// clusters of poles at about 0.8..0.95 otherwise hide dips narrower than
/// the uniform sampling of `real_part_extrema`).
pub(crate) fn pole_seeds(poles: &[Complex64]) -> Vec<(f64, f64)> {
    let band = if poles.len() >= 3 { 0.2 } else { 0.05 };
    poles
        .iter()
        .filter(|p| p.im >= 0.0 && (p.norm() - 1.0).abs() < band)
        .map(|p| (p.arg(), (1.0 - p.norm()).abs().max(1e-12)))
        .collect()
}
