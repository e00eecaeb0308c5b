//! Empirical stability maps: the full simulation at every point of a
//! `(Kp, Kd)` grid, in parallel (SPEC §4, issue 5).

use super::run::{Outcome, TraceRow, TraceSink, run};
use super::scenario::Scenario;
use crate::error::{Error, Result};
use crate::gains::{GridAxis, RegionMap, classify_grid};
use crate::passivity::SprSettings;
use rayon::prelude::*;

/// What happened at one grid point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PointOutcome {
    /// The run diverged.
    Diverged,
    /// RMS error over the last quarter of the run below the tolerance.
    Converged,
    /// Completed, but not converged.
    Bounded,
    /// The scenario is undefined at these gains (e.g. `d = "paper"` with `A + I` singular).
    Undefined,
}

impl PointOutcome {
    /// The name in `map.csv`.
    pub fn name(&self) -> &'static str {
        match self {
            PointOutcome::Diverged => "diverged",
            PointOutcome::Converged => "converged",
            PointOutcome::Bounded => "bounded",
            PointOutcome::Undefined => "undefined",
        }
    }
}

/// One grid point's result.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SweepPoint {
    /// The outcome.
    pub outcome: PointOutcome,
    /// RMS error over the last quarter of the steps that ran (None if undefined).
    pub rms_tail: Option<f64>,
    /// Where the run diverged.
    pub diverged_at: Option<u64>,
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
                PointOutcome::Undefined => c.undefined += 1,
            }
        }
        c
    }
}

/// The tail RMS of `e` over the last quarter of the scenario's steps.
struct Tail {
    from: u64,
    sum: f64,
    n: u64,
}

impl TraceSink for Tail {
    fn record(&mut self, r: &TraceRow<'_>) {
        if r.k >= self.from {
            self.sum += r.e * r.e;
            self.n += 1;
        }
    }
}

/// Runs the scenario at one gain pair.
pub fn sweep_point(base: &Scenario, kp: f64, kd: f64, tol: f64) -> SweepPoint {
    let Ok(mut s) = base.with_gains(&[kp, kd]) else {
        return SweepPoint {
            outcome: PointOutcome::Undefined,
            rms_tail: None,
            diverged_at: None,
        };
    };
    s.every = 1;
    let mut tail = Tail {
        from: s.steps - s.steps / 4,
        sum: 0.0,
        n: 0,
    };
    let r = match run(&s, &mut tail) {
        Ok(r) => r,
        Err(_) => {
            return SweepPoint {
                outcome: PointOutcome::Undefined,
                rms_tail: None,
                diverged_at: None,
            };
        }
    };
    let rms = if tail.n > 0 {
        Some((tail.sum / tail.n as f64).sqrt())
    } else {
        None
    };
    let outcome = match r.summary.outcome {
        Outcome::Diverged => PointOutcome::Diverged,
        Outcome::Completed if rms.is_some_and(|x| x < tol) => PointOutcome::Converged,
        Outcome::Completed => PointOutcome::Bounded,
    };
    SweepPoint {
        outcome,
        rms_tail: rms.filter(|x| x.is_finite()),
        diverged_at: r.summary.diverged_at,
    }
}

/// Sweeps a two-tap scenario over the grid (in parallel on the current rayon
/// pool; the result does not depend on the number of threads). `progress` is
/// called with the number of finished rows.
pub fn sweep(
    base: &Scenario,
    kp: &GridAxis,
    kd: &GridAxis,
    tol: f64,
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
    if !tol.is_finite() || tol <= 0.0 {
        return Err(Error::invalid("--tol", "must be a positive number"));
    }
    let kps = kp.values();
    let kds = kd.values();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Vec<Vec<SweepPoint>> = kds
        .par_iter()
        .map(|&d| {
            let row = kps.iter().map(|&p| sweep_point(base, p, d, tol)).collect();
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
