//! Robustness studies: a scenario simulated at every point of a grid over
//! any of its numeric fields, or at seeded random samples of them; every
//! point a full simulation, in parallel, the result independent of the number
//! of threads and of how the points are split into shards.

mod vary;

pub use vary::{Vary, VaryKind, set_number};

use crate::error::{Error, Result};
use crate::sim::scenario::CsvLoader;
use crate::sim::{NoTrace, OutcomeRules, PointOutcome, Scenario, ScenarioSpec, assess, run};
use rayon::prelude::*;

/// A CSV loader shared by the threads of a study.
pub type SyncCsvLoader<'a> = dyn Fn(&str, Option<&str>) -> Result<Vec<f64>> + Sync + 'a;

/// The most points one study may have (grids multiply quickly).
pub const MAX_POINTS: u64 = 100_000_000;

/// A study: the base scenario and the fields it varies.
#[derive(Debug, Clone)]
pub struct Study {
    base: toml::Table,
    /// The varied fields, in the order given (the last varies fastest in a grid).
    pub vary: Vec<Vary>,
    /// Random samples (`None`: a full grid).
    pub samples: Option<u64>,
    /// Seed of the random samples.
    pub seed: u64,
    /// Tolerance on the tail RMS error for `converged`.
    pub tol: f64,
    /// Length of the final estimate `theta_hat` (the controller's basis).
    pub n_theta: usize,
    points: u64,
}

/// One point's result.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyPoint {
    /// The point's index in the study's order.
    pub index: u64,
    /// The varied fields' values, in the order of [`Study::vary`].
    pub values: Vec<f64>,
    /// What happened.
    pub outcome: PointOutcome,
    /// RMS error over the last quarter of the steps that ran.
    pub rms_tail: Option<f64>,
    /// `max |e|` over the run.
    pub max_abs_error: Option<f64>,
    /// Where the run diverged.
    pub diverged_at: Option<u64>,
    /// The final estimate (empty if the point is undefined).
    pub theta_hat_final: Vec<f64>,
}

/// Which of `n` interleaved slices to compute: the points whose index is `index` mod `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `I`, `0 <= I < N`.
    pub index: u64,
    /// `N`.
    pub count: u64,
}

impl Shard {
    /// The whole run (`0/1`).
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Parses `I/N`; `field` names the argument in errors.
    pub fn parse(field: &str, s: &str) -> Result<Shard> {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| Error::invalid(field, format!("'{s}' is not I/N")))?;
        let whole = |t: &str| t.trim().parse::<u64>().ok();
        match (whole(i), whole(n)) {
            (Some(index), Some(count)) if count >= 1 && index < count => Ok(Shard { index, count }),
            (Some(_), Some(_)) => Err(Error::invalid(
                field,
                format!("'{s}': need 0 <= I < N and N >= 1"),
            )),
            _ => Err(Error::invalid(
                field,
                format!("'{s}' is not I/N (two whole numbers)"),
            )),
        }
    }

    /// Whether point `i` belongs to this shard.
    pub fn contains(&self, i: u64) -> bool {
        i % self.count == self.index
    }
}

impl Study {
    /// A study of `base` (the scenario's TOML table, already known to be a
    /// valid scenario). Refuses a field path that is not a number of the
    /// scenario, a grid with samples, random fields without samples.
    pub fn new(
        base: toml::Table,
        vary: Vec<Vary>,
        samples: Option<u64>,
        seed: u64,
        tol: f64,
    ) -> Result<Study> {
        if vary.is_empty() {
            return Err(Error::invalid("vary", "at least one field to vary"));
        }
        if !tol.is_finite() || tol <= 0.0 {
            return Err(Error::invalid("tol", "must be a positive number"));
        }
        for (i, v) in vary.iter().enumerate() {
            if v.path == "output" || v.path.starts_with("output.") {
                return Err(Error::invalid(
                    v.path.clone(),
                    "has no effect on a study (every point keeps only its summary)",
                ));
            }
            if vary[..i].iter().any(|w| w.path == v.path) {
                return Err(Error::invalid(
                    "vary",
                    format!("{} is varied twice", v.path),
                ));
            }
        }
        let grid = vary
            .iter()
            .filter(|v| matches!(v.kind, VaryKind::Grid { .. }))
            .count();
        let points = match samples {
            Some(_) if grid > 0 => {
                let v = vary
                    .iter()
                    .find(|v| matches!(v.kind, VaryKind::Grid { .. }))
                    .unwrap();
                return Err(Error::invalid(
                    "vary",
                    format!(
                        "{}: a grid (LO:HI:N) cannot be combined with samples; use {}~U(LO,HI)",
                        v.path, v.path
                    ),
                ));
            }
            Some(0) => return Err(Error::invalid("samples", "must be at least 1")),
            Some(n) => n,
            None if grid < vary.len() => {
                let v = vary
                    .iter()
                    .find(|v| !matches!(v.kind, VaryKind::Grid { .. }))
                    .unwrap();
                return Err(Error::invalid(
                    "samples",
                    format!("{}: a random field needs a number of samples", v.path),
                ));
            }
            None => {
                let mut p: u64 = 1;
                for v in &vary {
                    if let VaryKind::Grid { n, .. } = v.kind {
                        p = p.saturating_mul(n as u64);
                    }
                }
                p
            }
        };
        if points > MAX_POINTS {
            return Err(Error::invalid(
                "vary",
                format!("{points} points is too many for a study (at most {MAX_POINTS})"),
            ));
        }
        // Every path must name a number the scenario has (or may have):
        // set it to its first value and read the scenario back.
        let mut probe = base.clone();
        for v in &vary {
            let x = match v.kind {
                VaryKind::Grid { lo, .. } => lo,
                VaryKind::Uniform { lo, .. } => lo,
                VaryKind::Normal { mu, .. } => mu,
            };
            vary::set_number(&mut probe, &v.path, x)?;
        }
        let spec = ScenarioSpec::from_toml_table(probe)?;
        let n_theta = spec
            .controller
            .basis
            .as_ref()
            .map(Vec::len)
            .unwrap_or(spec.plant.basis.len());
        Ok(Study {
            base,
            vary,
            samples,
            seed,
            tol,
            n_theta,
            points,
        })
    }

    /// Number of points.
    pub fn points(&self) -> u64 {
        self.points
    }

    /// Whether the study draws random samples (rather than a grid).
    pub fn is_random(&self) -> bool {
        self.samples.is_some()
    }

    /// The varied values of point `i`: row-major over the grid (the last
    /// field fastest), or the `i`-th seeded sample (a function of
    /// `(seed, i, field)` only, so any point can be computed alone).
    pub fn values(&self, i: u64) -> Vec<f64> {
        match self.samples {
            None => {
                let mut rest = i;
                let mut out = vec![0.0; self.vary.len()];
                for (j, v) in self.vary.iter().enumerate().rev() {
                    if let VaryKind::Grid { lo, hi, n } = v.kind {
                        let axis = crate::gains::GridAxis { lo, hi, n };
                        out[j] = axis.value((rest % n as u64) as usize);
                        rest /= n as u64;
                    }
                }
                out
            }
            Some(_) => self
                .vary
                .iter()
                .enumerate()
                .map(|(j, v)| v.sample(self.seed, i, j as u64))
                .collect(),
        }
    }

    /// The scenario at point `i` (an error if these values make it invalid).
    pub fn scenario(&self, i: u64, load_csv: &CsvLoader<'_>) -> Result<Scenario> {
        let mut t = self.base.clone();
        for (v, x) in self.vary.iter().zip(self.values(i)) {
            vary::set_number(&mut t, &v.path, x)?;
        }
        let spec = ScenarioSpec::from_toml_table(t)?;
        Scenario::from_spec(&spec, load_csv)
    }

    /// Simulates point `i`.
    pub fn point(&self, i: u64, load_csv: &CsvLoader<'_>) -> StudyPoint {
        let values = self.values(i);
        let undefined = |values: Vec<f64>| StudyPoint {
            index: i,
            values,
            outcome: PointOutcome::Undefined,
            rms_tail: None,
            max_abs_error: None,
            diverged_at: None,
            theta_hat_final: Vec::new(),
        };
        let Ok(mut s) = self.scenario(i, load_csv) else {
            return undefined(values);
        };
        s.every = 1;
        let Ok(r) = run(&s, &mut NoTrace) else {
            return undefined(values);
        };
        // The shared outcome rules, with `tol` as the converged tolerance.
        let rules = OutcomeRules {
            converged_tol: self.tol,
            ..OutcomeRules::default()
        };
        let judged = assess(&r.summary.windows, r.summary.diverged_at, &rules);
        let outcome = judged.behaviour;
        let rms = judged.tail_rms_error;
        let finite = |x: f64| Some(x).filter(|x| x.is_finite());
        StudyPoint {
            index: i,
            values,
            outcome,
            rms_tail: rms.and_then(finite),
            max_abs_error: finite(r.summary.max_abs_error),
            diverged_at: r.summary.diverged_at,
            theta_hat_final: r.summary.theta_hat_final.clone(),
        }
    }

    /// Simulates the shard's points in parallel (on the current rayon pool),
    /// in index order. `progress` is called with the number of finished points.
    pub fn run(
        &self,
        shard: Shard,
        load_csv: &SyncCsvLoader<'_>,
        progress: &(dyn Fn(u64) + Sync),
        cancelled: &(dyn Fn() -> bool + Sync),
    ) -> Result<Vec<StudyPoint>> {
        let done = std::sync::atomic::AtomicU64::new(0);
        let idx: Vec<u64> = (shard.index..self.points)
            .step_by(shard.count as usize)
            .collect();
        let out: Vec<Option<StudyPoint>> = idx
            .par_iter()
            .map(|&i| {
                if cancelled() {
                    return None;
                }
                let p = self.point(i, load_csv);
                progress(done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1);
                Some(p)
            })
            .collect();
        out.into_iter()
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| Error::Infeasible("the study was interrupted".into()))
    }
}

/// `summary.json` of a study.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StudySummary {
    /// Number of points.
    pub points: u64,
    /// Count of each outcome (every label, zeros included).
    pub outcomes: Pairs<&'static str, u64>,
    /// Nearest-rank quantiles of the tail RMS over the points that have one.
    pub rms_tail_quantiles: Quantiles,
    /// The worst point: the earliest divergence, else the largest tail RMS.
    pub worst: Option<Worst>,
}

/// Quantiles `0.5, 0.9, 0.99, 1` (null when no point has a tail RMS).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Quantiles {
    /// Median.
    #[serde(rename = "0.5")]
    pub q50: Option<f64>,
    /// 90 %.
    #[serde(rename = "0.9")]
    pub q90: Option<f64>,
    /// 99 %.
    #[serde(rename = "0.99")]
    pub q99: Option<f64>,
    /// The maximum.
    #[serde(rename = "1")]
    pub q100: Option<f64>,
}

/// The worst point of a study.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Worst {
    /// Its index.
    pub index: u64,
    /// The varied values by field path.
    pub values: Pairs<String, f64>,
    /// Its outcome.
    pub outcome: &'static str,
    /// Its tail RMS.
    pub rms_tail: Option<f64>,
    /// Where it diverged.
    pub diverged_at: Option<u64>,
}

/// A JSON object with its keys in a fixed order.
#[derive(Debug, Clone, PartialEq)]
pub struct Pairs<K, V>(pub Vec<(K, V)>);

impl<K: serde::Serialize, V: serde::Serialize> serde::Serialize for Pairs<K, V> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

/// Every outcome label, in the order counts are written.
pub const OUTCOMES: [PointOutcome; 5] = crate::sim::Behaviour::ALL;

/// The nearest-rank `q`-quantile of sorted values: the smallest value with at
/// least a fraction `q` of the values at or below it.
pub fn quantile(sorted: &[f64], q: f64) -> Option<f64> {
    if sorted.is_empty() {
        return None;
    }
    let n = sorted.len();
    let rank = ((q * n as f64).ceil() as usize).clamp(1, n);
    Some(sorted[rank - 1])
}

impl Study {
    /// The summary of all points (in index order).
    pub fn summary(&self, points: &[StudyPoint]) -> StudySummary {
        summarize(&self.vary, points)
    }
}

/// The summary of a study's points (all of them, in index order).
pub fn summarize(vary: &[Vary], points: &[StudyPoint]) -> StudySummary {
    {
        let counts = OUTCOMES
            .iter()
            .map(|o| {
                (
                    o.name(),
                    points.iter().filter(|p| p.outcome == *o).count() as u64,
                )
            })
            .collect();
        let mut rms: Vec<f64> = points.iter().filter_map(|p| p.rms_tail).collect();
        rms.sort_by(f64::total_cmp);
        let q = |x| quantile(&rms, x);
        // Earliest divergence first (ties: lowest index), else the largest tail RMS.
        let worst = points
            .iter()
            .filter(|p| p.outcome == PointOutcome::Diverged)
            .min_by_key(|p| (p.diverged_at.unwrap_or(u64::MAX), p.index))
            .or_else(|| {
                points
                    .iter()
                    .filter(|p| p.rms_tail.is_some())
                    .max_by(|a, b| {
                        a.rms_tail
                            .unwrap()
                            .total_cmp(&b.rms_tail.unwrap())
                            .then(b.index.cmp(&a.index))
                    })
            })
            .map(|p| Worst {
                index: p.index,
                values: Pairs(
                    vary.iter()
                        .map(|v| v.path.clone())
                        .zip(p.values.iter().copied())
                        .collect(),
                ),
                outcome: p.outcome.name(),
                rms_tail: p.rms_tail,
                diverged_at: p.diverged_at,
            });
        StudySummary {
            points: points.len() as u64,
            outcomes: Pairs(counts),
            rms_tail_quantiles: Quantiles {
                q50: q(0.5),
                q90: q(0.9),
                q99: q(0.99),
                q100: q(1.0),
            },
            worst,
        }
    }
}
