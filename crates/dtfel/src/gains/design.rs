//! Gain design (issue 5): gains that satisfy a requirement with the largest
//! margin, found by Nelder–Mead (argmin) and verified by the exact analysis.
//!
//! **The margin** of a gain vector `K` for a requirement (Schur, PR or SPR with
//! a feedthrough rule) is the radius of the largest ball around `K`, in gain
//! space, whose points all satisfy it: how far the gains may be perturbed (by
//! tuning error, drift, quantisation) before the property is lost.
//!
//! - For Schur (and for SPR or PR with `d = d* + margin`, which every Schur `K`
//!   satisfies) it is exact: the distance to the nearest `K` with a root on the
//!   unit circle ([`schur_distance`]).
//! - For PR/SPR with `d = paper` or a fixed `d` it is the smaller of that and
//!   the distance to the passivity boundary estimated from the first exit point
//!   along `D` rays from `K` (the axes and seeded random unit vectors), each
//!   found by geometric stepping and bisection; with finitely many rays this is
//!   an upper bound of the true radius that converges as `D` grows.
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

/// A designed gain vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Design {
    /// `K1 .. Km`.
    pub gains: Vec<f64>,
    /// The margin (ball radius in gain space, see the module docs).
    pub margin: f64,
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
        d,
        evaluations,
    })
}
