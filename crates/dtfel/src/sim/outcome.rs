//! What a run's tracking error did: the outcome labels `converged`,
//! `bounded`, `growing`, `diverged` and `undefined`, decided by one set of
//! written rules that `simulate`, `sweep`, `reproduce` and the studies share
//! (documented for users in `docs/scenario-format.md`, "Outcomes").
//!
//! # The rules
//!
//! Let `K` be the number of steps the scenario asks for and `w = floor(K / 4)`.
//! The **last window** is the steps `K - w <= k < K`, the **previous window**
//! `K - 2w <= k < K - w`. `tail` is the RMS of `e(k) = y(k) - x_d(k)` over the
//! last window, `prev` the RMS over the previous one, and the **reference
//! scale** `r` the RMS of `x_d` over the last window (`r = 1` when that is
//! zero, so a regulation run is judged on absolute error). With the rules'
//! numbers `tol` (default `1e-2`), `B` (default `10`) and `G` (default `1.2`):
//!
//! 1. `diverged`: the run stopped before step `K` (`|y|` passed the divergence
//!    limit, or a value became non-finite); the step is reported.
//! 2. `undefined`: the run could not be judged: the scenario is undefined at
//!    these gains (a sweep point where `d = "paper"` needs `A + I` invertible),
//!    or `K < 8`, too short for two windows of two steps.
//! 3. The error is **growing between the windows** when
//!    `tail > G * prev` and `tail > 1e-12 * r` (the floor keeps rounding noise
//!    of a converged run from counting as growth).
//! 4. `converged`: not growing, and `tail <= tol * r`.
//! 5. `bounded`: not growing, and `tail <= B * r`.
//! 6. `growing`: neither (growing between the windows, or a tail error beyond
//!    `B` times the reference). The growth rate `ln(tail / prev) / w` per step
//!    is reported; it is small or negative only in the second case.
//!
//! # Why these numbers
//!
//! - An exponentially growing error (an unstable error model, a drifting
//!   estimate) multiplies its RMS by `exp(rate * w)` between the windows: at
//!   1000 steps any rate above `ln(1.2) / 250 = 7.3e-4` per step is caught, so
//!   a run that reaches `|e| = 10^5` at step 1000 and diverges shortly after is
//!   `growing`, never `bounded`. A slower growth is not resolved by a run of
//!   that length: run longer (the windows scale with `K`).
//! - `G = 1.2` leaves room for a periodic error whose period does not divide
//!   `w` (the RMS of a sinusoid over `w` steps varies by at most about
//!   `period / (2 pi w)` of itself) and for noise.
//! - `B = 10`: an error that stays within ten times the reference and does
//!   not grow is bounded in the plain sense; `bounded` claims nothing about
//!   tracking quality beyond that.
//! - `tol = 1e-2`: the tail error is below 1 % of the reference.

use crate::error::{Error, Result};
use serde::Serialize;

/// The numbers of the outcome rules (see the [module documentation](self)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutcomeRules {
    /// `converged` needs the tail RMS error at most `converged_tol` times the
    /// reference scale.
    pub converged_tol: f64,
    /// `bounded` needs the tail RMS error at most `bounded_multiple` times the
    /// reference scale.
    pub bounded_multiple: f64,
    /// The error is growing when the last window's RMS exceeds
    /// `growth_factor` times the previous window's.
    pub growth_factor: f64,
}

impl Default for OutcomeRules {
    fn default() -> Self {
        Self {
            converged_tol: 1e-2,
            bounded_multiple: 10.0,
            growth_factor: 1.2,
        }
    }
}

impl OutcomeRules {
    /// Refuses numbers that make a rule meaningless: every number must be
    /// finite, `converged_tol > 0`, `bounded_multiple >= converged_tol` and
    /// `growth_factor >= 1`.
    pub fn check(&self) -> Result<()> {
        let ok = |x: f64| x.is_finite() && x > 0.0;
        if !ok(self.converged_tol) {
            return Err(Error::invalid("converged_tol", "must be a positive number"));
        }
        if !ok(self.bounded_multiple) || self.bounded_multiple < self.converged_tol {
            return Err(Error::invalid(
                "bounded_multiple",
                "must be a number at least converged_tol",
            ));
        }
        if !self.growth_factor.is_finite() || self.growth_factor < 1.0 {
            return Err(Error::invalid(
                "growth_factor",
                "must be a number at least 1",
            ));
        }
        Ok(())
    }
}

/// Below `GROWTH_FLOOR * r` a window's RMS never counts as growth (rounding).
pub const GROWTH_FLOOR: f64 = 1e-12;

/// Runs shorter than this are `undefined` (two windows of two steps).
pub const MIN_STEPS: u64 = 8;

/// The outcome label of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Behaviour {
    /// Tail RMS error at most `converged_tol` times the reference, not growing.
    Converged,
    /// Tail RMS error at most `bounded_multiple` times the reference, not growing.
    Bounded,
    /// Completed, but neither converged nor bounded.
    Growing,
    /// Stopped at the divergence limit or on a non-finite value.
    Diverged,
    /// Not defined at these gains, or too short to judge.
    Undefined,
}

impl Behaviour {
    /// The label as written in `summary.json`, `map.csv` and the legends.
    pub fn name(&self) -> &'static str {
        match self {
            Behaviour::Converged => "converged",
            Behaviour::Bounded => "bounded",
            Behaviour::Growing => "growing",
            Behaviour::Diverged => "diverged",
            Behaviour::Undefined => "undefined",
        }
    }

    /// Every label, in the order the legends and counts list them.
    pub const ALL: [Behaviour; 5] = [
        Behaviour::Converged,
        Behaviour::Bounded,
        Behaviour::Growing,
        Behaviour::Diverged,
        Behaviour::Undefined,
    ];
}

impl std::fmt::Display for Behaviour {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The sums the rules need, accumulated while a run goes (constant memory).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ErrorWindows {
    /// Steps the scenario asks for (`K`).
    pub planned: u64,
    /// Window length `w = floor(K / 4)`.
    pub window: u64,
    /// Sum of `e^2` over the previous window.
    pub prev_sum_sq: f64,
    /// Sum of `e^2` over the last window.
    pub last_sum_sq: f64,
    /// Sum of `x_d^2` over the last window.
    pub reference_sum_sq: f64,
    /// Steps seen in the previous window.
    pub prev_steps: u64,
    /// Steps seen in the last window.
    pub last_steps: u64,
}

impl ErrorWindows {
    /// Empty windows for a run of `planned` steps.
    pub fn new(planned: u64) -> Self {
        Self {
            planned,
            window: planned / 4,
            ..Self::default()
        }
    }

    /// Records step `k`'s error `e = y - x_d` and reference `x_d`.
    #[inline]
    pub fn push(&mut self, k: u64, e: f64, xd: f64) {
        // `k + w >= K` as `k >= K - w` (saturating: the same test for every
        // `w`): the bounds do not depend on `k`, and a loop computes them once.
        let w = self.window;
        if k >= self.planned.saturating_sub(w) {
            self.last_sum_sq += e * e;
            self.reference_sum_sq += xd * xd;
            self.last_steps += 1;
        } else if k >= self.planned.saturating_sub(2 * w) {
            self.prev_sum_sq += e * e;
            self.prev_steps += 1;
        }
    }

    /// Whether both windows are complete and long enough to judge.
    pub fn complete(&self) -> bool {
        self.planned >= MIN_STEPS
            && self.prev_steps == self.window
            && self.last_steps == self.window
    }

    /// RMS error over the last window (None before any of it ran).
    pub fn tail_rms(&self) -> Option<f64> {
        (self.last_steps > 0).then(|| (self.last_sum_sq / self.last_steps as f64).sqrt())
    }

    /// RMS error over the previous window.
    pub fn prev_rms(&self) -> Option<f64> {
        (self.prev_steps > 0).then(|| (self.prev_sum_sq / self.prev_steps as f64).sqrt())
    }

    /// The reference scale `r`: RMS of `x_d` over the last window, 1 where that is 0.
    pub fn reference_scale(&self) -> Option<f64> {
        (self.last_steps > 0).then(|| {
            let r = (self.reference_sum_sq / self.last_steps as f64).sqrt();
            if r > 0.0 { r } else { 1.0 }
        })
    }
}

/// A run judged by the rules.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Assessment {
    /// The label.
    pub behaviour: Behaviour,
    /// RMS error over the last window (None when undefined or diverged before it).
    pub tail_rms_error: Option<f64>,
    /// The reference scale `r` the tolerances were applied to.
    pub reference_scale: Option<f64>,
    /// `ln(tail / prev) / w` per step (None unless both windows ran and are
    /// positive).
    pub growth_rate: Option<f64>,
    /// The step of divergence.
    pub diverged_at: Option<u64>,
}

impl Assessment {
    /// The assessment of a run that could not be made (scenario undefined).
    pub fn undefined() -> Self {
        Self {
            behaviour: Behaviour::Undefined,
            tail_rms_error: None,
            reference_scale: None,
            growth_rate: None,
            diverged_at: None,
        }
    }
}

/// Judges a run from its windows and where it diverged, by the rules of the
/// [module documentation](self). The only place the labels are decided.
pub fn assess(
    windows: &ErrorWindows,
    diverged_at: Option<u64>,
    rules: &OutcomeRules,
) -> Assessment {
    let fin = |x: Option<f64>| x.filter(|v| v.is_finite());
    let tail = fin(windows.tail_rms());
    let prev = fin(windows.prev_rms());
    let r = windows.reference_scale();
    let growth_rate = match (tail, prev) {
        (Some(t), Some(p)) if t > 0.0 && p > 0.0 && windows.window > 0 => {
            fin(Some((t / p).ln() / windows.window as f64))
        }
        _ => None,
    };
    let base = Assessment {
        behaviour: Behaviour::Undefined,
        tail_rms_error: tail,
        reference_scale: r,
        growth_rate,
        diverged_at,
    };
    if diverged_at.is_some() {
        return Assessment {
            behaviour: Behaviour::Diverged,
            ..base
        };
    }
    if !windows.complete() {
        return base;
    }
    let (Some(t), Some(p), Some(r)) = (tail, prev, r) else {
        return base;
    };
    let growing = t > rules.growth_factor * p && t > GROWTH_FLOOR * r;
    let behaviour = if growing {
        Behaviour::Growing
    } else if t <= rules.converged_tol * r {
        Behaviour::Converged
    } else if t <= rules.bounded_multiple * r {
        Behaviour::Bounded
    } else {
        Behaviour::Growing
    };
    Assessment { behaviour, ..base }
}
