//! Gain design (issue 5): gains that satisfy a requirement with the largest
//! margin, found by Nelder–Mead (argmin) and verified by the exact analysis.
//!
//! **The margin** of a gain vector `K` for a requirement (Schur, PR or SPR with
//! a feedthrough rule) is the radius of the largest ball around `K`, in gain
//! space, whose points all satisfy it: how far the gains may be perturbed (by
//! tuning error, drift, quantisation) before the property is lost. What is
//! reported is a proven lower bound of that radius, never larger
//! (docs/analysis.md; the proofs are in the `margin` module):
//!
//! - Schur, and SPR or PR with `d = d* + margin` (`d` re-chosen for every
//!   gain vector, which makes every Schur `K` SPR): the distance to the
//!   nearest `K` with a root on the unit circle, proven and within `1e-8`
//!   relative of the exact distance ([`schur_distance`],
//!   [`MarginKind::SchurDistance`]).
//! - PR/SPR with a fixed number `d` ([`fixed_d_margin`]) and PR with `d`
//!   re-chosen by eq. 20 for every gain vector ([`paper_margin`]): a bound
//!   that is exact to first order at the worst angle, proven by exact
//!   arithmetic ([`MarginKind::ProvenLowerBound`]).
//!
//! The optimiser maximises fast floating-point estimates of these margins
//! ([`margin_estimate`]); only the reported margin is proven ([`margin`]).
//! Every point is classified by the exact tests (Jury; the root-based PR/SPR
//! decision).

use super::{ErrorModel, Feedthrough};
use crate::error::{Error, Result};
use crate::passivity::{self, SprSettings};
use crate::sim::signal::splitmix64;
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;

pub use super::margin::{fixed_d_margin, paper_margin, schur_distance, schur_distance_estimate};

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
    /// Nelder–Mead iterations per start (default 120).
    pub max_iters: u64,
    /// Seed of the random starts.
    pub seed: u64,
}

impl DesignSettings {
    /// Defaults for `taps`, `feedthrough`, `require`.
    pub fn new(taps: usize, feedthrough: Feedthrough, require: Requirement) -> Self {
        Self {
            taps,
            feedthrough,
            require,
            max_iters: 120,
            seed: 1,
        }
    }
}

/// What a reported margin is (see the module docs). Both kinds are proven
/// lower bounds of the radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarginKind {
    /// The distance to the boundary of the Schur region, proven and within
    /// `1e-8` relative of the exact distance (`--require schur`, and `d`
    /// re-chosen as `d* + margin`, which keeps every Schur `K` SPR).
    SchurDistance,
    /// A proven lower bound of the radius of the PR/SPR region: for the
    /// fixed `d`, or for `d` re-chosen by eq. 20 (`d = paper`).
    ProvenLowerBound,
}

impl MarginKind {
    /// The margin's kind for a requirement and feedthrough rule.
    pub fn of(choice: Feedthrough, req: Requirement) -> Self {
        match (req, choice) {
            (Requirement::Schur, _) | (_, Feedthrough::Spr { .. }) => MarginKind::SchurDistance,
            (_, Feedthrough::Value(_) | Feedthrough::Paper) => MarginKind::ProvenLowerBound,
        }
    }

    /// What the margin covers, in words.
    pub fn describe(&self, choice: Feedthrough, req: Requirement) -> String {
        match (self, choice) {
            (MarginKind::SchurDistance, _) if req == Requirement::Schur => {
                "proven: every gain vector within this distance is Schur (the distance to the nearest gain vector with a characteristic root on the unit circle, to 1e-8 relative)".into()
            }
            (MarginKind::SchurDistance, _) => format!(
                "proven: every gain vector within this distance is Schur, hence {} once d is re-chosen as d* + margin for it (d moves with the gains; with d held at this design's value the ball can be smaller)",
                req.name()
            ),
            (MarginKind::ProvenLowerBound, Feedthrough::Paper) => format!(
                "proven lower bound: every gain vector within this distance is Schur and {} with d re-chosen by eq. 20 for it (d moves with the gains); the true radius can be larger",
                req.name()
            ),
            (MarginKind::ProvenLowerBound, _) => format!(
                "proven lower bound: every gain vector within this distance is Schur and satisfies {} with the same d = {}; the true radius can be larger",
                req.name(),
                choice.label()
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
    // The paper's d as the exact rational it is (its rounding would put
    // Re H(-1) = 0 on either side of zero).
    let exact = matches!(choice, Feedthrough::Paper).then(|| model.exact_paper_model());
    match passivity::analyse_with(&model.transfer_function(d), &settings, exact.as_ref()) {
        Ok(v) => match req {
            Requirement::Pr => v.positive_real,
            Requirement::Spr => v.strictly_positive_real,
            Requirement::Schur => true,
        },
        Err(_) => false,
    }
}

/// The margin of `gains` (0 when they do not satisfy the requirement): a
/// proven lower bound of the radius of the ball around them whose points all
/// satisfy it (module docs).
pub fn margin(gains: &[f64], choice: Feedthrough, req: Requirement) -> f64 {
    if !satisfies(gains, choice, req) {
        return 0.0;
    }
    match (req, choice) {
        (Requirement::Schur, _) => schur_distance(gains),
        (_, Feedthrough::Spr { margin }) if margin > 0.0 => schur_distance(gains),
        (_, Feedthrough::Value(d)) => fixed_d_margin(gains, d, req),
        (Requirement::Pr, Feedthrough::Paper) => paper_margin(gains),
        _ => 0.0,
    }
}

/// A fast floating-point estimate of [`margin`], what the design's optimiser
/// maximises (not a proven bound: between grid points it can exceed the
/// truth). Signed, so that the optimiser is steered back: minus the distance
/// to the Schur region for gains that are not Schur, and negative where the
/// PR/SPR bound finds `Re H < 0`.
pub fn margin_estimate(gains: &[f64], choice: Feedthrough, req: Requirement) -> f64 {
    let Ok(model) = ErrorModel::new(gains) else {
        return f64::NEG_INFINITY;
    };
    let schur = schur_distance_estimate(gains);
    if !model.is_schur() {
        return -schur;
    }
    match (req, choice) {
        (Requirement::Schur, _) => schur,
        (_, Feedthrough::Spr { margin }) if margin > 0.0 => schur,
        (_, Feedthrough::Value(d)) => schur.min(super::margin::fixed_d_estimate(gains, d)),
        (Requirement::Pr, Feedthrough::Paper) => schur.min(super::margin::paper_estimate(gains)),
        _ => f64::NEG_INFINITY,
    }
}

struct NegMargin {
    choice: Feedthrough,
    req: Requirement,
    evals: std::sync::atomic::AtomicUsize,
}

impl CostFunction for NegMargin {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
        self.evals
            .fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        Ok(-margin_estimate(p, self.choice, self.req))
    }
}

/// Designs gains (see the module docs for the margin). Infeasible requests
/// are refused with the reason.
pub fn design(s: &DesignSettings) -> Result<Design> {
    let m = s.taps;
    if m == 0 || m > 8 {
        return Err(Error::invalid("taps", "between 1 and 8"));
    }
    match (s.require, s.feedthrough) {
        (Requirement::Spr, Feedthrough::Paper) => {
            return Err(Error::Infeasible(
                "requiring spr with d = paper is impossible: d = c (A+I)^-1 b makes H(-1) = 0, so Re H touches zero at θ = π (docs/theory.md)".into(),
            ));
        }
        (Requirement::Spr | Requirement::Pr, Feedthrough::Value(d)) if d <= 0.0 => {
            return Err(Error::Infeasible(format!(
                "requiring {} with d = {d} is impossible: the mean of Re H(e^jθ) over θ equals d <= 0, so Re H < 0 somewhere unless H = 0",
                s.require.name()
            )));
        }
        (_, Feedthrough::Spr { margin }) if !(margin > 0.0) => {
            return Err(Error::invalid(
                "d",
                "the margin added to d* must be positive for a design",
            ));
        }
        _ => {}
    }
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
        .map(|k| (margin_estimate(&k, s.feedthrough, s.require), k))
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0));
    let mut evaluations = scored.len();
    let best_estimate = scored[0].0;
    // The optimiser's results and the best start; only these get the
    // (slower) proven margin.
    let mut finalists = vec![scored[0].1.clone()];
    for (_, start) in scored.iter().take(3) {
        let step = (best_estimate * 0.5).max(0.02);
        let mut simplex = vec![start.clone()];
        for i in 0..m {
            let mut v = start.clone();
            v[i] += step;
            simplex.push(v);
        }
        let problem = NegMargin {
            choice: s.feedthrough,
            req: s.require,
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
            finalists.push(p.clone());
        }
    }
    let (mgn, gains) = finalists
        .into_par_iter()
        .map(|k| (margin(&k, s.feedthrough, s.require), k))
        .collect::<Vec<_>>()
        .into_iter()
        .fold(
            (0.0, vec![0.0; m]),
            |best, c| if c.0 > best.0 { c } else { best },
        );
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
