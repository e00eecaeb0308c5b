//! Empirical stability maps: the full simulation at every point of a
//! `(Kp, Kd)` grid, in parallel, each point labelled by the outcome rules of
//! [`outcome`](super::outcome) (docs/scenario-format.md, "Outcomes").

use super::outcome::{Assessment, Behaviour, OutcomeRules};
use super::run::{NoTrace, run};
use super::scenario::Scenario;
use crate::error::{Error, Result};
use crate::gains::{GridAxis, RegionMap, classify_grid};
use crate::passivity::SprSettings;
use rayon::prelude::*;

/// What happened at one grid point: the shared outcome labels of
/// [`outcome`](super::outcome).
pub type PointOutcome = Behaviour;

/// One grid point's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// The outcome label.
    pub outcome: Behaviour,
    /// RMS error over the last quarter of the steps (None if undefined, or
    /// diverged before the last quarter).
    pub rms_tail: Option<f64>,
    /// Per-step growth rate of the RMS error between the last two quarters.
    pub growth_rate: Option<f64>,
    /// Where the run diverged.
    pub diverged_at: Option<u64>,
}

impl From<Assessment> for SweepPoint {
    fn from(a: Assessment) -> Self {
        Self {
            outcome: a.behaviour,
            rms_tail: a.tail_rms_error,
            growth_rate: a.growth_rate,
            diverged_at: a.diverged_at,
        }
    }
}

/// A swept grid with the exact regions for comparison; `points[i_kd * kp.len() + i_kp]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepMap {
    /// `Kp = K1` values.
    pub kp: Vec<f64>,
    /// `Kd = K2` values.
    pub kd: Vec<f64>,
    /// Row-major results.
    pub points: Vec<SweepPoint>,
    /// The exact analysis of the same grid with the scenario's `d` choice.
    pub regions: RegionMap,
}

/// Counts (`summary.json` of `dtfel sweep`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize)]
pub struct SweepCounts {
    /// Grid points.
    pub points: usize,
    /// Diverged points.
    pub diverged: usize,
    /// Converged points.
    pub converged: usize,
    /// Bounded points.
    pub bounded: usize,
    /// Growing points.
    pub growing: usize,
    /// Undefined points.
    pub undefined: usize,
    /// Converged although the exact analysis says not PR.
    pub converged_outside_pr: usize,
    /// Diverged although the exact analysis says PR.
    pub diverged_inside_pr: usize,
}

impl SweepMap {
    /// Counts per outcome and the two disagreements with the exact PR region.
    pub fn counts(&self) -> SweepCounts {
        let mut c = SweepCounts {
            points: self.points.len(),
            ..Default::default()
        };
        for (p, cell) in self.points.iter().zip(&self.regions.cells) {
            match p.outcome {
                PointOutcome::Diverged => {
                    c.diverged += 1;
                    if cell.pr {
                        c.diverged_inside_pr += 1;
                    }
                }
                PointOutcome::Converged => {
                    c.converged += 1;
                    if !cell.pr {
                        c.converged_outside_pr += 1;
                    }
                }
                PointOutcome::Bounded => c.bounded += 1,
                PointOutcome::Growing => c.growing += 1,
                PointOutcome::Undefined => c.undefined += 1,
            }
        }
        c
    }
}

/// Runs the scenario at one gain pair and labels it by `rules`.
pub fn sweep_point(base: &Scenario, kp: f64, kd: f64, rules: &OutcomeRules) -> SweepPoint {
    let Ok(mut s) = base.with_gains(&[kp, kd]) else {
        return Assessment::undefined().into();
    };
    s.every = 1;
    match run(&s, &mut NoTrace) {
        Ok(r) => super::outcome::assess(&r.summary.windows, r.summary.diverged_at, rules).into(),
        Err(_) => Assessment::undefined().into(),
    }
}

/// Sweeps a two-tap scenario over the grid (in parallel on the current rayon
/// pool; the result does not depend on the number of threads). `progress` is
/// called with the number of finished rows.
pub fn sweep(
    base: &Scenario,
    kp: &GridAxis,
    kd: &GridAxis,
    rules: &OutcomeRules,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SweepMap> {
    if base.controller.gains.len() != 2 {
        return Err(Error::invalid(
            "controller.gains",
            format!(
                "a sweep needs exactly two taps (Kp = K1, Kd = K2); the scenario has {}",
                base.controller.gains.len()
            ),
        ));
    }
    rules.check()?;
    let kps = kp.values();
    let kds = kd.values();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Vec<Vec<SweepPoint>> = kds
        .par_iter()
        .map(|&d| {
            let row = kps
                .iter()
                .map(|&p| sweep_point(base, p, d, rules))
                .collect();
            progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
            row
        })
        .collect();
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let regions = classify_grid(kp, kd, base.controller.d_choice, &settings, &|_| {});
    Ok(SweepMap {
        kp: kps,
        kd: kds,
        points: rows.into_iter().flatten().collect(),
        regions,
    })
}
