//! Proven design margins (docs/analysis.md, "Design margins").
//!
//! Each margin is the largest radius `c` that an **exact** test accepts: the
//! test is a polynomial inequality in `x = cos(theta)` on `[-1, 1]` with
//! integer coefficients (the gains are dyadic rationals), decided by a Sturm
//! sequence in big integers (`passivity::exact`). A floating-point estimate
//! on a grid only says where to look; the reported number is always one the
//! exact test accepted.
//!
//! With `a = (K1, .., Km, 1)` the coefficients of `D(z) = z^m + Km z^(m-1) +
//! .. + K1` (ascending) and `z = e^{j theta}`:
//!
//! - **Schur distance.** The gain vectors with a root at `e^{jw}` form an
//!   affine set (two linear equations for `0 < w < pi`, one at `w = 0, pi`);
//!   the squared distance from `K` to it is
//!   `f = 2 (m |D|^2 - Re(E conj(D)^2)) / (m^2 - |E|^2)`, `E = sum_{l<m} z^{2l}`,
//!   a ratio of polynomials in `x` that both vanish at `x = +-1`; after
//!   dividing both by `1 - x^2`, `f > c` on `[-1, 1]` is one polynomial
//!   inequality, and `p(+-1)^2 / m > c` covers the real points. The test is
//!   exact in both directions, so bisection brackets the distance itself.
//! - **Fixed `d`.** `Re H = S / |D|^2`, `S = (d + 1) |D|^2 - Re(z^m conj D)`,
//!   a quadratic function of `K` at each `x` whose quadratic part
//!   `(d + 1) |Delta|^2` is nonnegative (`d > 0`). So for `||delta|| <= r`,
//!   `S(K + delta) >= S(K) - ||g(x)|| r` with `g = grad_K S`, and the ball
//!   keeps `Re H > 0` while `S^2 > r^2 ||g||^2` and `S > 0` on `[-1, 1]`.
//!   That also keeps every root inside (a root on the circle makes `S = 0`).
//! - **`d` by eq. 20** (re-chosen for every gain vector): `Re H = S / (E D(-1)
//!   |D|^2)`-like with `S = |D|^2 - E Re(z^m conj D)`, `E = (-1)^m D(-1)`
//!   (positive for Schur `D`): a quadratic form `a^T W(x) a` that vanishes at
//!   `x = -1` for every `a`, so `W = (1 + x) V` with `V` polynomial and
//!   `T = a^T V a` decides PR. `T(K + delta) >= T(K) - ||grad_K T|| r -
//!   gamma r^2` with `gamma >= max_x ||V_KK(x)||_F` proven once per `m`; the
//!   ball is PR (and Schur, by the Schur distance) while
//!   `(T - gamma r^2)^2 > r^2 ||grad T||^2` and `T - gamma r^2 > 0`.

use crate::passivity::exact::{
    Budget, Dyadic, IntPoly, SignOnInterval, dyadic_ints, sign_on_unit_interval,
};
use num_bigint::{BigInt, Sign};
use num_traits::{ToPrimitive, Zero};
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Relative width of the bracket around the exact squared Schur distance.
const SCHUR_TOL: f64 = 1e-9;
/// Relative step at which the search for the largest accepted radius stops
/// (fixed `d`, eq. 20: the bound, not the true radius, is what is bracketed).
const BOUND_TOL: f64 = 1e-6;
/// Angles of the floating-point estimate's grid on `[0, pi]`.
const GRID: usize = 512;
/// Sturm evaluations one exact check may spend (a check that runs out
/// rejects the radius: never a guess).
const CHECK_BUDGET: usize = 4000;

/// `T_0 .. T_n` in powers of `x`.
fn chebyshev(n: usize) -> Vec<IntPoly> {
    let mut t = vec![IntPoly::new(vec![BigInt::from(1)])];
    if n >= 1 {
        t.push(IntPoly::new(vec![BigInt::zero(), BigInt::from(1)]));
    }
    for k in 2..=n {
        let two_x = IntPoly::new(vec![BigInt::zero(), BigInt::from(2)]);
        let next = two_x.mul(&t[k - 1]).sub(&t[k - 2]);
        t.push(next);
    }
    t
}

fn cst(v: BigInt) -> IntPoly {
    IntPoly::new(vec![v])
}

fn times(p: &IntPoly, c: &BigInt) -> IntPoly {
    IntPoly::new(p.0.iter().map(|v| v * c).collect())
}

/// `p 2^pe - q 2^qe`, times `2^-min(pe, qe)` (a positive factor).
fn sub_scaled(p: &IntPoly, pe: i64, q: &IntPoly, qe: i64) -> IntPoly {
    let k = pe.min(qe);
    let sh = |r: &IntPoly, s: i64| IntPoly::new(r.0.iter().map(|v| v << (s as usize)).collect());
    sh(p, pe - k).sub(&sh(q, qe - k))
}

/// `l 2^le < r 2^re`.
fn lt_scaled(l: &BigInt, le: i64, r: &BigInt, re: i64) -> bool {
    let k = le.min(re);
    (l << ((le - k) as usize)) < (r << ((re - k) as usize))
}

/// `p / (x - root)` when it divides exactly (`root = +-1`).
pub fn div_linear(p: &IntPoly, root: i64) -> Option<IntPoly> {
    if p.is_zero() {
        return Some(p.clone());
    }
    let n = p.degree();
    let mut q = vec![BigInt::zero(); n];
    let mut carry = BigInt::zero();
    for i in (0..=n).rev() {
        let v = &p.0[i] + &carry * root;
        if i == 0 {
            return v.is_zero().then(|| IntPoly::new(q));
        }
        q[i - 1] = v.clone();
        carry = v;
    }
    None
}

/// `p > 0` everywhere on `[-1, 1]`, proven (false when it is not, or when
/// the budget runs out).
fn positive(p: &IntPoly) -> bool {
    let mut budget = Budget {
        evaluations: CHECK_BUDGET,
    };
    sign_on_unit_interval(p, &mut budget) == Some(SignOnInterval::Positive)
}

/// `(mantissa, exponent)` of a positive finite `f64`: `c = cm 2^ce`.
fn parts(c: f64) -> (BigInt, i64) {
    let (v, e) = dyadic_ints(&[c]);
    (v[0].clone(), e)
}

/// The integer coefficients `A` with `a = A 2^e`, `a = (K1, .., Km, 1, extra..)`.
fn scaled(gains: &[f64], extra: &[f64]) -> (Vec<BigInt>, i64) {
    let mut v = gains.to_vec();
    v.push(1.0);
    v.extend_from_slice(extra);
    dyadic_ints(&v)
}

/// The largest value (to relative `tol`) that `accepts` accepts, searched
/// from `estimate`; 0 when none is. With `tight`, also an upper end that it
/// rejects is found (for an exact test: a bracket of the true value).
fn largest_accepted(estimate: f64, tol: f64, tight: bool, accepts: impl Fn(f64) -> bool) -> f64 {
    if !(estimate > 0.0) || !estimate.is_finite() {
        return 0.0;
    }
    let c0 = estimate * (1.0 - tol);
    let (mut lo, mut hi);
    if accepts(c0) {
        if !tight {
            return c0;
        }
        lo = c0;
        hi = estimate * (1.0 + tol);
        let mut grow = 0;
        while accepts(hi) {
            lo = hi;
            hi *= 2.0;
            grow += 1;
            if grow > 64 || !hi.is_finite() {
                return lo;
            }
        }
    } else {
        hi = c0;
        lo = c0 * 0.5;
        while !accepts(lo) {
            hi = lo;
            lo *= 0.5;
            if !(lo > 1e-300) {
                return 0.0;
            }
        }
    }
    let mut steps = 0;
    while hi > lo * (1.0 + 2.5 * tol) && steps < 100 {
        let mid = 0.5 * (lo + hi);
        if accepts(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
        steps += 1;
    }
    lo
}

/// The largest `f64` at most `sqrt(c)`.
fn sqrt_down(c: f64) -> f64 {
    if c > 0.0 {
        c.sqrt() * (1.0 - 4.0 * f64::EPSILON)
    } else {
        0.0
    }
}

/// The exact test `c < (distance to the Schur boundary)^2` of `gains`.
pub struct SchurTest {
    m: usize,
    /// The exponent of the scaled coefficients (`a = A 2^e`, `A` integers).
    pub e: i64,
    /// `D(1)` and `D(-1)` in units of `2^e`.
    at_plus: BigInt,
    at_minus: BigInt,
    /// `f = 2^(2e) n1 / m1` on `[-1, 1]` (`m1 > 0`); none for `m = 1`.
    pub ratio: Option<(IntPoly, IntPoly)>,
}

impl SchurTest {
    /// The test of `gains`, its exact parts computed once.
    pub fn new(gains: &[f64]) -> Self {
        let m = gains.len();
        let (a, e) = scaled(gains, &[]);
        let at_plus: BigInt = a.iter().sum();
        let at_minus: BigInt = a
            .iter()
            .enumerate()
            .map(|(i, v)| if i % 2 == 0 { v.clone() } else { -v })
            .sum();
        let ratio = (m >= 2).then(|| {
            let t = chebyshev(2 * m);
            // Weights of T_n in m |D|^2 - Re(E conj(D)^2), times 2.
            let mut w = vec![BigInt::zero(); 2 * m + 1];
            for i in 0..=m {
                for k in 0..=m {
                    let p = &a[i] * &a[k];
                    w[i.abs_diff(k)] += &p * BigInt::from(m);
                    for l in 0..m {
                        w[(2 * l).abs_diff(i + k)] -= &p;
                    }
                }
            }
            let mut num = IntPoly::new(Vec::new());
            for (n, wn) in w.iter().enumerate() {
                if !wn.is_zero() {
                    num = num.add(&times(&t[n], &(wn * BigInt::from(2))));
                }
            }
            let mut den = cst(BigInt::from(m * m));
            for l in 0..m {
                for k in 0..m {
                    den = den.sub(&t[2 * l.abs_diff(k)]);
                }
            }
            // Both vanish at x = +-1 (a polynomial identity).
            let strip = |p: &IntPoly| div_linear(p, 1).and_then(|q| div_linear(&q, -1));
            match (strip(&num), strip(&den)) {
                (Some(n1), Some(d1)) => {
                    if d1.sign_at(&Dyadic::int(0)) == Sign::Minus {
                        (times(&n1, &BigInt::from(-1)), times(&d1, &BigInt::from(-1)))
                    } else {
                        (n1, d1)
                    }
                }
                // Cannot happen; reject every radius rather than guess.
                _ => (IntPoly::new(vec![BigInt::from(-1)]), cst(BigInt::from(1))),
            }
        });
        SchurTest {
            m,
            e,
            at_plus,
            at_minus,
            ratio,
        }
    }

    /// Whether `c` is below the squared distance, exactly.
    fn below(&self, c: f64) -> bool {
        let (cm, ce) = parts(c);
        let cmm = &cm * BigInt::from(self.m);
        for p in [&self.at_plus, &self.at_minus] {
            if !lt_scaled(&cmm, ce, &(p * p), 2 * self.e) {
                return false;
            }
        }
        match &self.ratio {
            None => true,
            Some((n1, d1)) => positive(&sub_scaled(n1, 2 * self.e, &times(d1, &cm), ce)),
        }
    }
}

/// A proven lower bound of the distance, in gain space, from `gains` to the
/// nearest gain vector whose characteristic polynomial `z^m + Km z^(m-1) + ..
/// + K1` has a root on the unit circle (the boundary of the Schur region):
/// the exact distance lies between the result and the result times
/// `1 + 1e-8` (module docs). 0 for gains that are not Schur.
pub fn schur_distance(gains: &[f64]) -> f64 {
    if gains.is_empty() || !gains.iter().all(|g| g.is_finite()) {
        return 0.0;
    }
    let Ok(model) = super::ErrorModel::new(gains) else {
        return 0.0;
    };
    if !model.is_schur() {
        return 0.0;
    }
    let est = schur_distance_estimate(gains);
    let test = SchurTest::new(gains);
    sqrt_down(largest_accepted(est * est, SCHUR_TOL, true, |c| {
        test.below(c)
    }))
}

/// The squared norm of the least change of the gains that puts a root of
/// `z^m + K_m z^(m-1) + ... + K_1` at `e^{jw}` (`r^T (B B^T)^-1 r`, `B`'s rows
/// `cos(i w)` and `sin(i w)`, `r` the polynomial's real and imaginary parts
/// there), in floating point; infinite where `B B^T` is singular (`w` near 0
/// or pi).
pub fn least_norm_distance_sq(gains: &[f64], w: f64) -> f64 {
    let m = gains.len();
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
    if det <= 1e-12 {
        return f64::INFINITY;
    }
    // B B^T = [[s_cc, s_cs], [s_cs, s_ss]].
    (s_ss * rc * rc - 2.0 * s_cs * rc * rs + s_cc * rs * rs) / det
}

/// The distance of [`schur_distance`] estimated in floating point: the
/// least-norm correction to a root at `e^{jw}` on a grid of 720 angles,
/// refined by golden-section search. Fast (what the design's optimiser
/// maximises), but between grid points it can exceed the true distance.
pub fn schur_distance_estimate(gains: &[f64]) -> f64 {
    let m = gains.len();
    let p_at = |z: f64| -> f64 {
        let mut v = z.powi(m as i32);
        for (i, k) in gains.iter().enumerate() {
            v += k * z.powi(i as i32);
        }
        v
    };
    let sq_m = (m as f64).sqrt();
    let mut best = (p_at(1.0).abs() / sq_m).min(p_at(-1.0).abs() / sq_m);
    if m < 2 {
        return best;
    }
    let dist = |w: f64| -> f64 { least_norm_distance_sq(gains, w).max(0.0).sqrt() };
    let n = 720;
    let h = std::f64::consts::PI / n as f64;
    let mut grid: Vec<(f64, f64)> = (1..n).map(|i| (dist(h * i as f64), h * i as f64)).collect();
    grid.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let Some(&(d, _)) = grid.first() {
        best = best.min(d);
    }
    let g = 0.618_033_988_749_894_9;
    for &(_, w0) in grid.iter().take(4) {
        let (mut a, mut b) = (
            (w0 - h).max(1e-9),
            (w0 + h).min(std::f64::consts::PI - 1e-9),
        );
        for _ in 0..60 {
            let (x1, x2) = (b - g * (b - a), a + g * (b - a));
            if dist(x1) < dist(x2) {
                b = x2;
            } else {
                a = x1;
            }
        }
        best = best.min(dist(0.5 * (a + b)));
    }
    best
}

/// `(cos(i theta), sin(i theta))` for `i = 0..=n`.
fn powers(theta: f64, n: usize) -> Vec<(f64, f64)> {
    (0..=n)
        .map(|i| ((i as f64 * theta).cos(), (i as f64 * theta).sin()))
        .collect()
}

/// The floating-point estimate of the fixed-`d` bound: the least over a grid
/// of `S / ||grad_K S||` (module docs); negative where `Re H < 0` somewhere.
pub(crate) fn fixed_d_estimate(gains: &[f64], d: f64) -> f64 {
    let m = gains.len();
    let mut a = gains.to_vec();
    a.push(1.0);
    let mut best = f64::INFINITY;
    for j in 0..=GRID {
        let theta = std::f64::consts::PI * j as f64 / GRID as f64;
        let zp = powers(theta, m);
        let (mut dr, mut di) = (0.0, 0.0);
        for (ai, (c, s)) in a.iter().zip(&zp) {
            dr += ai * c;
            di += ai * s;
        }
        // Re(z^i conj D) = cos(i) dr + sin(i) di.
        let re = |i: usize| zp[i].0 * dr + zp[i].1 * di;
        let s_val = (d + 1.0) * (dr * dr + di * di) - re(m);
        let g2: f64 = (0..m)
            .map(|i| {
                let g = 2.0 * (d + 1.0) * re(i) - zp[m - i].0;
                g * g
            })
            .sum();
        let r = if g2 > 0.0 {
            s_val / g2.sqrt()
        } else if s_val > 0.0 {
            f64::INFINITY
        } else {
            s_val
        };
        best = best.min(r);
    }
    best
}

/// The exact test of the fixed-`d` bound at radius `r`.
struct FixedTest {
    e: i64,
    /// `S = 2^(3e) s`.
    s: IntPoly,
    /// `||grad S||^2 = 2^(4e) g`.
    g: IntPoly,
}

impl FixedTest {
    fn new(gains: &[f64], d: f64) -> Self {
        let m = gains.len();
        let (v, e) = scaled(gains, &[d]);
        let a = &v[..=m];
        let u = &v[m]; // 1 = u 2^e
        let dp1 = &v[m + 1] + u; // d + 1 = dp1 2^e
        let u2 = u * u;
        let t = chebyshev(m);
        // (M A)_i = sum_k T_|i-k| A_k.
        let ma: Vec<IntPoly> = (0..=m)
            .map(|i| {
                (0..=m).fold(IntPoly::new(Vec::new()), |acc, k| {
                    acc.add(&times(&t[i.abs_diff(k)], &a[k]))
                })
            })
            .collect();
        let q = (0..=m).fold(IntPoly::new(Vec::new()), |acc, i| {
            acc.add(&times(&ma[i], &a[i]))
        });
        let c = (0..=m).fold(IntPoly::new(Vec::new()), |acc, i| {
            acc.add(&times(&t[m - i], &a[i]))
        });
        // S = 2^(3e) [(dp1) A^T M A - u^2 c.A].
        let s = times(&q, &dp1).sub(&times(&c, &u2));
        // g_i = 2^(2e) [2 dp1 (M A)_i - u^2 T_(m-i)].
        let g = (0..m).fold(IntPoly::new(Vec::new()), |acc, i| {
            let gi = times(&ma[i], &(&dp1 * BigInt::from(2))).sub(&times(&t[m - i], &u2));
            acc.add(&gi.mul(&gi))
        });
        FixedTest { e, s, g }
    }

    fn accepts(&self, r: f64) -> bool {
        let (rm, re) = parts(r);
        if self.s.sign_at(&Dyadic::int(0)) != Sign::Plus {
            return false;
        }
        // S^2 > r^2 ||g||^2: 2^(6e) s^2 > rm^2 2^(2 re) 2^(4e) g.
        let lhs = self.s.mul(&self.s);
        positive(&sub_scaled(
            &lhs,
            6 * self.e,
            &times(&self.g, &(&rm * &rm)),
            2 * re + 4 * self.e,
        ))
    }
}

/// A proven lower bound of the radius of the ball of gain vectors around
/// `gains` that are PR (or SPR: the bound shows `Re H > 0` strictly) with
/// the fixed feedthrough `d`, and Schur (module docs: first-order exact at
/// the worst angle, never larger than the true radius). 0 when `d <= 0`,
/// when the gains do not satisfy the requirement, or when nothing can be
/// shown.
pub fn fixed_d_margin(gains: &[f64], d: f64, req: super::design::Requirement) -> f64 {
    let _ = req; // PR and SPR: the same strict ball condition.
    if !(d > 0.0) || !d.is_finite() || gains.is_empty() || !gains.iter().all(|g| g.is_finite()) {
        return 0.0;
    }
    let Ok(model) = super::ErrorModel::new(gains) else {
        return 0.0;
    };
    if !model.is_schur() {
        return 0.0;
    }
    let est = fixed_d_estimate(gains, d);
    let test = FixedTest::new(gains, d);
    largest_accepted(est, BOUND_TOL, false, |r| test.accepts(r))
}

/// What the eq. 20 bound needs for one `m`: `2 V` (integer polynomial
/// entries, `(m + 1)^2`, row-major), `gamma` (a proven bound of
/// `max_x ||V_KK(x)||_F`) and `2 V` on the estimate's grid.
struct PaperBasis {
    v2: Vec<IntPoly>,
    gamma: f64,
    grid: Vec<Vec<f64>>,
}

fn paper_basis(m: usize) -> Arc<PaperBasis> {
    static CACHE: OnceLock<Mutex<HashMap<usize, Arc<PaperBasis>>>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(b) = cache.lock().ok().and_then(|c| c.get(&m).cloned()) {
        return b;
    }
    let b = Arc::new(build_paper_basis(m));
    if let Ok(mut c) = cache.lock() {
        c.insert(m, b.clone());
    }
    b
}

fn build_paper_basis(m: usize) -> PaperBasis {
    let t = chebyshev(m);
    let n = m + 1;
    let sign = |i: usize| -> BigInt { BigInt::from(if (m - i) % 2 == 0 { 1 } else { -1 }) };
    let mut v2 = Vec::with_capacity(n * n);
    for i in 0..n {
        for k in 0..n {
            // 2 W_ik = 2 T_|i-k| - (e_i T_(m-k) + e_k T_(m-i)).
            let w2 = times(&t[i.abs_diff(k)], &BigInt::from(2))
                .sub(&times(&t[m - k], &sign(i)))
                .sub(&times(&t[m - i], &sign(k)));
            // W vanishes at x = -1 for every a (Re H(-1) = 0 by eq. 20).
            v2.push(div_linear(&w2, -1).unwrap_or_else(|| IntPoly::new(Vec::new())));
        }
    }
    let to_f =
        |p: &IntPoly| -> Vec<f64> { p.0.iter().map(|c| c.to_f64().unwrap_or(0.0)).collect() };
    let horner = |c: &[f64], x: f64| c.iter().rev().fold(0.0, |acc, v| acc * x + v);
    let fv: Vec<Vec<f64>> = v2.iter().map(to_f).collect();
    let grid: Vec<Vec<f64>> = (0..=GRID)
        .map(|j| {
            let x = (std::f64::consts::PI * j as f64 / GRID as f64).cos();
            fv.iter().map(|c| horner(c, x)).collect()
        })
        .collect();
    // Frobenius norm of (2V)_KK squared, and gamma with 4 gamma^2 > it.
    let fro = (0..m).fold(IntPoly::new(Vec::new()), |acc, i| {
        (0..m).fold(acc, |acc, k| acc.add(&v2[i * n + k].mul(&v2[i * n + k])))
    });
    let fro_f = to_f(&fro);
    let peak = (0..=4 * GRID)
        .map(|j| {
            horner(
                &fro_f,
                (std::f64::consts::PI * j as f64 / (4 * GRID) as f64).cos(),
            )
        })
        .fold(0.0, f64::max);
    let mut gamma = (0.5 * peak.sqrt()).max(1e-300) * (1.0 + 1e-6);
    let mut proven = false;
    for _ in 0..200 {
        let (gm, ge) = parts(gamma);
        let four_g2 = cst(&gm * &gm * BigInt::from(4));
        if positive(&sub_scaled(&four_g2, 2 * ge, &fro, 0)) {
            proven = true;
            break;
        }
        gamma *= 1.05;
    }
    PaperBasis {
        v2,
        gamma: if proven { gamma } else { f64::INFINITY },
        grid,
    }
}

/// The floating-point estimate of the eq. 20 bound: the least over a grid of
/// the radius `r` solving `T = ||grad T|| r + gamma r^2` (module docs).
pub(crate) fn paper_estimate(gains: &[f64]) -> f64 {
    let m = gains.len();
    let n = m + 1;
    let basis = paper_basis(m);
    let mut a = gains.to_vec();
    a.push(1.0);
    let gamma = basis.gamma;
    let mut best = f64::INFINITY;
    for row in &basis.grid {
        let va: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|k| row[i * n + k] * a[k]).sum())
            .collect();
        let t = 0.5 * a.iter().zip(&va).map(|(x, y)| x * y).sum::<f64>();
        let g = va[..m].iter().map(|x| x * x).sum::<f64>().sqrt();
        let r = if t <= 0.0 {
            if g > 0.0 { t / g } else { t }
        } else {
            2.0 * t / (g + (g * g + 4.0 * gamma * t).sqrt())
        };
        best = best.min(r);
    }
    best
}

/// The exact test of the eq. 20 bound at radius `r`.
struct PaperTest {
    e: i64,
    gamma: f64,
    /// `T = 2^(2e - 1) t`.
    t: IntPoly,
    /// `||grad T||^2 = 2^(2e) g`.
    g: IntPoly,
}

impl PaperTest {
    fn new(gains: &[f64]) -> Self {
        let m = gains.len();
        let n = m + 1;
        let basis = paper_basis(m);
        let (a, e) = scaled(gains, &[]);
        let va: Vec<IntPoly> = (0..n)
            .map(|i| {
                (0..n).fold(IntPoly::new(Vec::new()), |acc, k| {
                    acc.add(&times(&basis.v2[i * n + k], &a[k]))
                })
            })
            .collect();
        let t = (0..n).fold(IntPoly::new(Vec::new()), |acc, i| {
            acc.add(&times(&va[i], &a[i]))
        });
        let g = va[..m]
            .iter()
            .fold(IntPoly::new(Vec::new()), |acc, p| acc.add(&p.mul(p)));
        PaperTest {
            e,
            gamma: basis.gamma,
            t,
            g,
        }
    }

    fn accepts(&self, r: f64) -> bool {
        if !self.gamma.is_finite() {
            return false;
        }
        let (rm, re) = parts(r);
        let (gm, ge) = parts(self.gamma);
        // A = T - gamma r^2 = 2^k0 a.
        let (te, ce) = (2 * self.e - 1, ge + 2 * re);
        let k0 = te.min(ce);
        let a = sub_scaled(&self.t, te, &cst(&gm * &rm * &rm), ce);
        if a.sign_at(&Dyadic::int(0)) != Sign::Plus {
            return false;
        }
        // A^2 > r^2 ||grad T||^2: 2^(2 k0) a^2 > rm^2 2^(2 re) 2^(2e) g.
        positive(&sub_scaled(
            &a.mul(&a),
            2 * k0,
            &times(&self.g, &(&rm * &rm)),
            2 * re + 2 * self.e,
        ))
    }
}

/// A proven lower bound of the radius of the ball of gain vectors around
/// `gains` that are Schur and PR with `d` re-chosen for each of them by the
/// paper's eq. 20 (`d = c (A + I)^-1 b`, so `Re H(-1) = 0`): the smaller of
/// [`schur_distance`] and the eq. 20 bound of the module docs. 0 when the
/// gains are not PR that way or nothing can be shown.
pub fn paper_margin(gains: &[f64]) -> f64 {
    if gains.is_empty() || !gains.iter().all(|g| g.is_finite()) {
        return 0.0;
    }
    let schur = schur_distance(gains);
    if !(schur > 0.0) {
        return 0.0;
    }
    let est = paper_estimate(gains);
    let test = PaperTest::new(gains);
    let r = largest_accepted(est.min(schur), BOUND_TOL, false, |r| test.accepts(r));
    r.min(schur)
}
