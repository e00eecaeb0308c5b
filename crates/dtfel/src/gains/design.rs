//! Gain design (issue 5): gains that satisfy a requirement with the largest
//! margin, found by Nelder–Mead (argmin) and verified by the exact analysis.
//!
//! **The margin** of a gain vector `K` for a requirement (Schur, PR or SPR with
//! a feedthrough rule) is the radius of the largest ball around `K`, in gain
//! space, whose points all satisfy it: how far the gains may be perturbed (by
//! tuning error, drift, quantisation) before the property is lost. What is
//! reported is never larger than that radius (docs/analysis.md):
//!
//! - Schur, and SPR or PR with `d = d* + margin` (`d` re-chosen for every
//!   gain vector, which makes every Schur `K` SPR): the distance to the
//!   nearest `K` with a root on the unit circle ([`schur_distance`]).
//! - PR/SPR with a fixed number `d`: a proven lower bound
//!   ([`fixed_d_margin`]): with `G = 1 - z^m / D`, a change `delta` of the
//!   gains changes `D` on the circle by at most `||delta||_1 <= sqrt(m) rho`,
//!   so `Re H` falls by at most `s / (|D| (|D| - s))`, `s = sqrt(m) rho`,
//!   and `D` keeps its roots inside while `s < |D|` (Rouché); the bound is
//!   the least over the circle of the `rho` this allows, evaluated on a grid
//!   with the variation between grid points bounded.
//! - PR with `d = paper` (`d` re-chosen by eq. 20, `Re H(-1) = 0` for every
//!   `K`): no proven bound is available; the distance to the first failure
//!   along `D` rays (axes and seeded random unit vectors) is reported as an
//!   estimate, labelled as such ([`MarginKind::RayEstimate`]).
//!
//! Every point is classified by the exact tests (Jury; the root-based PR/SPR
//! decision).

use super::{ErrorModel, Feedthrough};
use crate::error::{Error, Result};
use crate::passivity::{self, SprSettings};
use crate::sim::signal::splitmix64;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;

/// What the designed gains must satisfy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requirement {
    /// `A` Schur stable.
    Schur,
    /// `H = c (zI - A)^-1 b + d` positive real.
    Pr,
    /// `H` strictly positive real.
    Spr,
}

impl Requirement {
    /// Parses `schur`, `pr`, `spr`.
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        match s {
            "schur" => Ok(Requirement::Schur),
            "pr" => Ok(Requirement::Pr),
            "spr" => Ok(Requirement::Spr),
            other => Err(Error::invalid(
                field,
                format!("'{other}' is not schur, pr or spr"),
            )),
        }
    }

    /// The name.
    pub fn name(&self) -> &'static str {
        match self {
            Requirement::Schur => "schur",
            Requirement::Pr => "pr",
            Requirement::Spr => "spr",
        }
    }
}

/// Settings of the design (kept apart from its result).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DesignSettings {
    /// Number of error taps `m`.
    pub taps: usize,
    /// The feedthrough rule.
    pub feedthrough: Feedthrough,
    /// The requirement.
    pub require: Requirement,
    /// Rays used to estimate the margin (default `max(24, 12 m)`).
    pub rays: usize,
    /// Nelder–Mead iterations per start (default 120).
    pub max_iters: u64,
    /// Seed of the random rays and starts.
    pub seed: u64,
}

impl DesignSettings {
    /// Defaults for `taps`, `feedthrough`, `require`.
    pub fn new(taps: usize, feedthrough: Feedthrough, require: Requirement) -> Self {
        Self {
            taps,
            feedthrough,
            require,
            rays: (12 * taps).max(24),
            max_iters: 120,
            seed: 1,
        }
    }
}

/// What a reported margin is (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarginKind {
    /// The distance to the boundary of the Schur region (`d` fixed or
    /// re-chosen as `d* + margin`, which keeps every Schur `K` SPR).
    SchurDistance,
    /// A proven lower bound of the radius, for the fixed `d`.
    ProvenLowerBound,
    /// The distance to the first failure along finitely many rays: an
    /// estimate, not a proven bound (PR with `d = paper`).
    RayEstimate,
}

impl MarginKind {
    /// The margin's kind for a requirement and feedthrough rule.
    pub fn of(choice: Feedthrough, req: Requirement) -> Self {
        match (req, choice) {
            (Requirement::Schur, _) => MarginKind::SchurDistance,
            (_, Feedthrough::Spr { margin }) if margin > 0.0 => MarginKind::SchurDistance,
            (_, Feedthrough::Value(_)) => MarginKind::ProvenLowerBound,
            _ => MarginKind::RayEstimate,
        }
    }

    /// What the margin covers, in words.
    pub fn describe(&self, choice: Feedthrough, req: Requirement) -> String {
        match self {
            MarginKind::SchurDistance if req == Requirement::Schur => {
                "every gain vector within this distance is Schur".into()
            }
            MarginKind::SchurDistance => format!(
                "every gain vector within this distance is Schur, hence {} once d is re-chosen as d* + margin for it (d moves with the gains)",
                req.name()
            ),
            MarginKind::ProvenLowerBound => format!(
                "proven: every gain vector within this distance satisfies {} with the same d = {}",
                req.name(),
                choice.label()
            ),
            MarginKind::RayEstimate => format!(
                "estimate, not a proven bound: the nearest failure of {} (d re-chosen by eq. 20) along sampled directions",
                req.name()
            ),
        }
    }
}

/// A designed gain vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// `K1 .. Km`.
    pub gains: Vec<f64>,
    /// The margin (ball radius in gain space, see the module docs).
    pub margin: f64,
    /// What the margin is.
    pub margin_kind: MarginKind,
    /// The feedthrough at these gains.
    pub d: f64,
    /// Margin evaluations spent.
    pub evaluations: usize,
}

/// Whether `gains` satisfy the requirement (exact tests).
pub fn satisfies(gains: &[f64], choice: Feedthrough, req: Requirement) -> bool {
    let Ok(model) = ErrorModel::new(gains) else {
        return false;
    };
    if !gains.iter().all(|g| g.is_finite()) || !model.is_schur() {
        return false;
    }
    if req == Requirement::Schur {
        return true;
    }
    if let Feedthrough::Spr { margin } = choice {
        // d = d* + margin with margin > 0: every Schur K is SPR (docs/theory.md).
        if margin > 0.0 {
            return true;
        }
    }
    let Ok(d) = model.feedthrough(choice) else {
        return false;
    };
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    match passivity::analyse(&model.transfer_function(d), &settings) {
        Ok(v) => match req {
            Requirement::Pr => v.positive_real,
            Requirement::Spr => v.strictly_positive_real,
            Requirement::Schur => true,
        },
        Err(_) => false,
    }
}

fn rays(m: usize, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut out = Vec::with_capacity(count.max(2 * m));
    for i in 0..m {
        for s in [1.0, -1.0] {
            let mut v = vec![0.0; m];
            v[i] = s;
            out.push(v);
        }
    }
    let mut state = seed;
    let mut gauss = || {
        // Box–Muller from two uniforms.
        state = splitmix64(state);
        let u1 = ((state >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
        state = splitmix64(state);
        let u2 = (state >> 11) as f64 / (1u64 << 53) as f64;
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    };
    while out.len() < count {
        let v: Vec<f64> = (0..m).map(|_| gauss()).collect();
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 1e-9 {
            out.push(v.iter().map(|x| x / n).collect());
        }
    }
    out
}

/// The exact distance, in gain space, from `gains` to the nearest gain vector
/// whose characteristic polynomial `z^m + Km z^(m-1) + .. + K1` has a root on the
/// unit circle (the boundary of the Schur region). For a root at `e^{jw}` the
/// condition is linear in `K` (two equations; one at `w = 0, pi`), so the
/// distance to it is a least-norm correction; it is minimised over `w` on a
/// grid of 720 angles refined by golden-section search.
pub fn schur_distance(gains: &[f64]) -> f64 {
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
    let dist = |w: f64| -> f64 {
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
        // r^T (B B^T)^-1 r with B B^T = [[s_cc, s_cs], [s_cs, s_ss]].
        ((s_ss * rc * rc - 2.0 * s_cs * rc * rs + s_cc * rs * rs) / det)
            .max(0.0)
            .sqrt()
    };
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

/// The margin of `gains` (0 when they do not satisfy the requirement): the
/// exact Schur distance, and for PR/SPR with `d = paper` or a fixed `d` the
/// smaller of it and the ray estimate of the distance to the passivity boundary.
pub fn margin(
    gains: &[f64],
    choice: Feedthrough,
    req: Requirement,
    directions: &[Vec<f64>],
) -> f64 {
    if !satisfies(gains, choice, req) {
        return 0.0;
    }
    let schur = schur_distance(gains);
    let passivity_is_schur = matches!(choice, Feedthrough::Spr { margin } if margin > 0.0);
    if req == Requirement::Schur || passivity_is_schur {
        return schur;
    }
    if let Feedthrough::Value(d) = choice {
        return fixed_d_margin(gains, d, req);
    }
    const FAR: f64 = 4.0;
    let at =
        |u: &[f64], t: f64| -> Vec<f64> { gains.iter().zip(u).map(|(k, x)| k + t * x).collect() };
    directions
        .par_iter()
        .map(|u| {
            // Step out geometrically to the first failure, then bisect.
            let (mut lo, mut hi) = (0.0, 1e-3);
            while hi < FAR && satisfies(&at(u, hi), choice, req) {
                lo = hi;
                hi *= 1.6;
            }
            if hi >= FAR {
                return FAR;
            }
            for _ in 0..24 {
                let mid = 0.5 * (lo + hi);
                if satisfies(&at(u, mid), choice, req) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            lo
        })
        .reduce(|| FAR, f64::min)
        .min(schur)
}

/// Angles of [`fixed_d_margin`]'s grid on `[0, pi]`.
const MARGIN_GRID: usize = 2048;

/// A proven lower bound of the radius of the ball of gain vectors around
/// `gains` that are PR (or SPR) with the fixed feedthrough `d`, and Schur.
///
/// `H = d + 1 - z^m / D(z)`, `D = z^m + Km z^(m-1) + .. + K1`. A change
/// `delta` with `||delta||_2 <= rho` changes `D` on the circle by at most
/// `s = sqrt(m) rho`; where `s < |D|` everywhere, `D + Delta` keeps all its
/// roots inside (Rouché) and `|Re H' - Re H| <= s / (|D| (|D| - s))`. So
/// the ball is inside the region while `s < r a^2 / (1 + r a)` at every
/// angle (`r = Re H`, `a = |D|`, `r > 0`; the right side is below `a`). On
/// each cell of a grid of [`MARGIN_GRID`] angles, `a` and `r` are bounded
/// below from their values at the cell's centre and bounds of their slopes
/// (`|dD/dtheta| <= sum i |c_i|`, `|d Re H/dtheta| <= (m a + |D'|) / a^2`).
/// The rounding of the evaluations is covered by a relative margin of
/// `1e-9`. 0 when the bound cannot show any ball (e.g. `min Re H = 0`).
pub fn fixed_d_margin(gains: &[f64], d: f64, req: Requirement) -> f64 {
    let _ = req; // PR and SPR: the same ball condition (strict inequalities).
    let m = gains.len();
    let mut c = vec![1.0];
    c.extend(gains.iter().rev());
    let den = crate::lti::Poly::from_vec_unchecked(c.clone());
    // |D'(z)| on the circle <= sum i |c_i| (descending: power m - k).
    let ld: f64 = c
        .iter()
        .enumerate()
        .map(|(k, ci)| (m - k) as f64 * ci.abs())
        .sum();
    let h = std::f64::consts::PI / MARGIN_GRID as f64;
    let mut s_min = f64::INFINITY;
    let mut a_min = f64::INFINITY;
    for i in 0..MARGIN_GRID {
        let theta = (i as f64 + 0.5) * h;
        let z = crate::lti::unit(theta);
        let dv = den.eval_complex(z);
        // Horner's rounding must stay far inside the 1e-9 allowed for it.
        if 8.0 * (m as f64 + 1.0) * f64::EPSILON * den.norm1() > 1e-10 * dv.norm() {
            return 0.0;
        }
        let a0 = dv.norm() * (1.0 - 1e-9);
        let a = a0 - ld * h / 2.0;
        if !(a > 0.0) {
            return 0.0;
        }
        let zm = z.powi(m as i32);
        let r0 = d + 1.0 - (zm / dv).re;
        let r0 =
            r0 - 64.0 * (m as f64 + 2.0) * f64::EPSILON * (2.0 + d.abs() + den.norm1() / a0) / a0;
        let slope = (m as f64 * a + ld) / (a * a);
        let r = r0 - slope * h / 2.0;
        a_min = a_min.min(a);
        s_min = s_min.min(if r > 0.0 {
            r * a * a / (1.0 + r * a)
        } else {
            0.0
        });
    }
    // The same condition with the least |D| and a proven lower bound of
    // min Re H (exactly: Re H > c everywhere, c just below the minimum),
    // which wins where Re H is flat (a constant H, a tiny d).
    let model = ErrorModel {
        gains: gains.to_vec(),
    };
    if let Ok(v) = passivity::analyse(
        &model.transfer_function(d),
        &SprSettings {
            certificate: false,
            ..SprSettings::default()
        },
    ) {
        if let Some(m_re) = v.min_re.filter(|x| *x > 0.0 && v.stable) {
            let c = m_re * (1.0 - 1e-6);
            if model.exact_model(d).re_exceeds(c) == Some(true) {
                s_min = s_min.max(c * a_min * a_min / (1.0 + c * a_min));
            }
        }
    }
    let rho = s_min / (m as f64).sqrt() * (1.0 - 1e-9);
    if rho.is_finite() { rho.max(0.0) } else { 0.0 }
}

struct NegMargin<'a> {
    choice: Feedthrough,
    req: Requirement,
    dirs: &'a [Vec<f64>],
    evals: std::sync::atomic::AtomicUsize,
}

impl CostFunction for NegMargin<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        self.evals
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(-margin(p, self.choice, self.req, self.dirs))
    }
}

/// Designs gains (see the module docs for the margin). Infeasible requests
/// are refused with the reason.
pub fn design(s: &DesignSettings) -> Result<Design> {
    let m = s.taps;
    if m == 0 || m > 8 {
        return Err(Error::invalid("--taps", "between 1 and 8"));
    }
    match (s.require, s.feedthrough) {
        (Requirement::Spr, Feedthrough::Paper) => {
            return Err(Error::Infeasible(
                "--require spr with --d paper is impossible: d = c (A+I)^-1 b makes H(-1) = 0, so Re H touches zero at θ = π (docs/theory.md)".into(),
            ));
        }
        (Requirement::Spr | Requirement::Pr, Feedthrough::Value(d)) if d <= 0.0 => {
            return Err(Error::Infeasible(format!(
                "--require {} with d = {d} is impossible: the mean of Re H(e^jθ) over θ equals d <= 0, so Re H < 0 somewhere unless H = 0",
                s.require.name()
            )));
        }
        _ => {}
    }
    let dirs = rays(m, s.rays, s.seed);
    // Starts: random Schur gains (roots inside radius 0.8), the best few by margin.
    let mut state = s.seed ^ 0x5EED;
    let mut unit = || {
        state = splitmix64(state);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut candidates: Vec<Vec<f64>> = vec![vec![0.0; m]];
    for _ in 0..300 {
        let mut roots = Vec::new();
        while roots.len() < m {
            if m - roots.len() >= 2 && unit() < 0.5 {
                let z =
                    num_complex::Complex64::from_polar(0.8 * unit(), std::f64::consts::PI * unit());
                roots.push(z);
                roots.push(z.conj());
            } else {
                roots.push(num_complex::Complex64::new(1.6 * unit() - 0.8, 0.0));
            }
        }
        let p = crate::lti::Poly::from_roots(&roots, 1.0);
        candidates.push(p.coeffs()[1..].iter().rev().copied().collect());
    }
    let feasible: Vec<Vec<f64>> = candidates
        .into_iter()
        .filter(|k| satisfies(k, s.feedthrough, s.require))
        .collect();
    if feasible.is_empty() {
        return Err(Error::Infeasible(format!(
            "no {m}-tap gain vector satisfying {} with d = {} was found",
            s.require.name(),
            s.feedthrough.label()
        )));
    }
    let mut scored: Vec<(f64, Vec<f64>)> = feasible
        .into_iter()
        .take(120)
        .map(|k| (margin(&k, s.feedthrough, s.require, &dirs), k))
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut evaluations = scored.len();
    let mut best = scored[0].clone();
    for (_, start) in scored.iter().take(3) {
        let step = (best.0 * 0.5).max(0.02);
        let mut simplex = vec![start.clone()];
        for i in 0..m {
            let mut v = start.clone();
            v[i] += step;
            simplex.push(v);
        }
        let problem = NegMargin {
            choice: s.feedthrough,
            req: s.require,
            dirs: &dirs,
            evals: std::sync::atomic::AtomicUsize::new(0),
        };
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-7)
            .map_err(|e| Error::NotConverged(format!("Nelder-Mead setup: {e}")))?;
        let res = Executor::new(problem, solver)
            .configure(|st| st.max_iters(s.max_iters))
            .run()
            .map_err(|e| Error::NotConverged(format!("Nelder-Mead: {e}")))?;
        evaluations += res
            .problem
            .problem
            .as_ref()
            .map_or(0, |p| p.evals.load(std::sync::atomic::Ordering::Relaxed));
        if let Some(p) = res.state.get_best_param() {
            let mgn = margin(p, s.feedthrough, s.require, &dirs);
            if mgn > best.0 {
                best = (mgn, p.clone());
            }
        }
    }
    let (mgn, gains) = best;
    if !(mgn > 0.0) || !satisfies(&gains, s.feedthrough, s.require) {
        return Err(Error::Infeasible(format!(
            "no gains satisfy {} with d = {} with a positive margin",
            s.require.name(),
            s.feedthrough.label()
        )));
    }
    let d = ErrorModel::new(&gains)?.feedthrough(s.feedthrough)?;
    Ok(Design {
        gains,
        margin: mgn,
        margin_kind: MarginKind::of(s.feedthrough, s.require),
        d,
        evaluations,
    })
}
