//! Empirical stability maps: the full simulation at every point of a
//! `(Kp, Kd)` grid, in parallel, each point labelled by the outcome rules of
//! [`outcome`](super::outcome) (docs/scenario-format.md, "Outcomes"). The
//! two-gain special case of a study ([`crate::study`]), on its engine.

use super::outcome::{Assessment, Behaviour, OutcomeRules};
use super::scenario::Scenario;
use crate::error::{Error, Result};
use crate::gains::{GridAxis, RegionMap, classify_grid};
use crate::passivity::SprSettings;
use crate::study::{Shard, Study, Target};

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

/// A swept grid, with the exact regions for comparison where the theory
/// gives them; `points[i_kd * kp.len() + i_kp]`.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepMap {
    /// `Kp = K1` values.
    pub kp: Vec<f64>,
    /// `Kd = K2` values.
    pub kd: Vec<f64>,
    /// Row-major results.
    pub points: Vec<SweepPoint>,
    /// The exact analysis of the same grid with the scenario's `d` choice
    /// (None for a `discrete` or `continuous` plant, whose measured-output
    /// error has no exact region).
    pub regions: Option<RegionMap>,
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
        let cells = self.regions.as_ref().map(|r| r.cells.as_slice());
        for (i, p) in self.points.iter().enumerate() {
            let pr = cells.map(|c| c[i].pr);
            match p.outcome {
                PointOutcome::Diverged => {
                    c.diverged += 1;
                    if pr == Some(true) {
                        c.diverged_inside_pr += 1;
                    }
                }
                PointOutcome::Converged => {
                    c.converged += 1;
                    if pr == Some(false) {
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

/// Runs the scenario at one gain pair and labels it by `rules` (one point of
/// [`sweep`]).
pub fn sweep_point(base: &Scenario, kp: f64, kd: f64, rules: &OutcomeRules) -> SweepPoint {
    let mut t = Target::Normal(Box::new(base.clone()));
    t.every_row();
    if t.set_gains(0, &[kp, kd]).is_err() {
        return Assessment::undefined().into();
    }
    t.run_point(rules, &mut Vec::new()).judged.into()
}

/// Sweeps a two-tap scenario over the grid (in parallel on the current rayon
/// pool; the result does not depend on the number of threads). `progress` is
/// called with the number of finished points. A front over the study engine:
/// [`sweep_target`] of the only channel.
pub fn sweep(
    base: &Scenario,
    kp: &GridAxis,
    kd: &GridAxis,
    rules: &OutcomeRules,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<SweepMap> {
    sweep_target(
        Target::Normal(Box::new(base.clone())),
        0,
        kp,
        kd,
        rules,
        Shard::ALL,
        progress,
    )
    .map(|(map, _)| map)
}

/// Sweeps the two gains of `channel` (0-based) of a scenario of either
/// family over the grid: the study of [`Study::gain_grid`], its points kept
/// as [`SweepPoint`]s. With a shard other than [`Shard::ALL`] only the
/// shard's points are computed: they are returned beside their indices and
/// the map is empty. Normal-form plants (one channel or several) get the
/// exact regions of the same grid, with the swept channel's `d` choice.
pub fn sweep_target(
    target: Target,
    channel: usize,
    kp: &GridAxis,
    kd: &GridAxis,
    rules: &OutcomeRules,
    shard: Shard,
    progress: &(dyn Fn(usize) + Sync),
) -> Result<(SweepMap, Vec<(u64, SweepPoint)>)> {
    // A normal-form channel's error model is the one-channel model of its
    // own gains: its exact regions apply channel by channel.
    let d_choice = match &target {
        Target::Normal(s) => Some(s.controller.d_choice),
        Target::Channels(s) => s.controller.d_choice.get(channel).copied(),
        Target::General(_) => None,
    };
    let study = Study::gain_grid(target, channel, kp, kd, rules)?;
    let no_csv = |_: &str, _: Option<&str>, _: Option<bool>| -> Result<Vec<f64>> {
        Err(Error::Infeasible("a sweep reads no files".into()))
    };
    // The axes' values as the study computed them (field 0 is Kd, 1 is Kp).
    let (kps, kds) = (study.axis_values(1).to_vec(), study.axis_values(0).to_vec());
    // The simulations and the exact regions in one join on the same pool:
    // a worker idle at the end of one takes the other's work, so there is
    // no barrier between two parallel passes (the region map's cells and
    // the diverging points are both uneven in cost).
    let (points, regions) = rayon::join(
        || {
            study.run_points(
                shard,
                &no_csv,
                &|n| progress(n as usize),
                &|| false,
                &|i, r| (i, SweepPoint::from(r.judged)),
            )
        },
        || match d_choice {
            Some(d) if shard == Shard::ALL => Some(crate::gains::classify_values(
                kps.clone(),
                kds.clone(),
                d,
                &region_settings(),
                &|_| {},
            )),
            _ => None,
        },
    );
    let points = points?;
    if shard != Shard::ALL {
        let map = SweepMap {
            kp: kps,
            kd: kds,
            points: Vec::new(),
            regions: None,
        };
        return Ok((map, points));
    }
    Ok((
        SweepMap {
            kp: kps,
            kd: kds,
            points: points.into_iter().map(|(_, p)| p).collect(),
            regions,
        },
        Vec::new(),
    ))
}

/// The exact Schur/PR/SPR regions of a sweep's grid (no certificates).
pub fn exact_regions(kp: &GridAxis, kd: &GridAxis, d: crate::gains::Feedthrough) -> RegionMap {
    classify_grid(kp, kd, d, &region_settings(), &|_| {})
}

/// The analysis settings of a sweep's exact regions (no certificates).
fn region_settings() -> SprSettings {
    SprSettings {
        certificate: false,
        ..SprSettings::default()
    }
}
