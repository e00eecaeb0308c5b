//! Robustness studies: a scenario simulated at every point of a grid over
//! any of its numeric fields, or at seeded random samples of them; every
//! point a full simulation, in parallel, the result independent of the number
//! of threads and of how the points are split into shards.

mod field;
mod target;
mod vary;

pub use target::{PointRun, Target};
pub use vary::{Vary, VaryKind, set_number};

use crate::error::{Error, Result};
use crate::gains::GridAxis;
use crate::sim::scenario::CsvLoader;
use crate::sim::{OutcomeRules, PointOutcome};
use rayon::prelude::*;

/// A CSV loader shared by the threads of a study.
pub type SyncCsvLoader<'a> =
    dyn Fn(&str, Option<&str>, Option<bool>) -> Result<Vec<f64>> + Sync + 'a;

/// The most points one study may have (grids multiply quickly).
pub const MAX_POINTS: u64 = 100_000_000;

/// A study: the base scenario and the fields it varies.
///
/// A point sets its values on the scenario. Where every varied field is a
/// gain (`controller.gains[j]`, or `controller.gains[i][j]` for channel `i`
/// of a scenario with several) or, for a one-channel normal-form plant, a
/// number of the plant, controller, reference or disturbance that has a typed
/// setter (`plant.theta[i]`, `plant.initial[i]`, `controller.gamma` as a
/// number, `alpha`, `mu`, `leakage`, `dead_zone`, `theta0[i]`, `d` as a
/// number, the reference's and disturbance's numbers), each worker keeps
/// one validated scenario and sets the values in place, checked by the
/// rules the file's reading applies to those fields (what `dtfel sweep`
/// does: the two gains of one channel); any other field is set in the
/// scenario's TOML table, which is read and validated again at every point.
/// Both give the same result.
#[derive(Debug, Clone)]
pub struct Study {
    /// The scenario's table (None: a study made from a validated scenario,
    /// whose fields are all gains).
    base: Option<toml::Table>,
    /// The validated scenario, when it is known already.
    target: Option<Target>,
    /// How each varied field is set.
    setters: Vec<Setter>,
    rules: OutcomeRules,
    /// Each grid field's values, computed once (empty for a random field).
    axes: Vec<Vec<f64>>,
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

/// Each grid field's values ([`GridAxis::values`]; empty for a random field).
fn axes_of(vary: &[Vary]) -> Vec<Vec<f64>> {
    vary.iter()
        .map(|v| match v.kind {
            VaryKind::Grid { lo, hi, n } => GridAxis { lo, hi, n }.values(),
            _ => Vec::new(),
        })
        .collect()
}

/// How a point sets one varied field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Setter {
    /// Through the scenario's TOML table.
    Path,
    /// Tap `tap` of the gains of channel `channel` (0-based), in place.
    Gain { channel: usize, tap: usize },
    /// A typed field of a one-channel normal-form scenario, in place.
    Field(field::TypedField),
}

/// How a point sets `path` of `table`: a gain, a typed field of a
/// one-channel normal-form scenario, or through the table.
fn setter_of(table: &toml::Table, path: &str) -> Setter {
    match gain_setter(table, path) {
        Setter::Path
            if crate::sim::scenario_family_of_table(table)
                == crate::sim::ScenarioFamily::NormalForm =>
        {
            field::typed_field(table, path).map_or(Setter::Path, Setter::Field)
        }
        s => s,
    }
}

/// The gain a path names in `table`: `controller.gains[j]` (a flat list)
/// or `controller.gains[i][j]` (one list per channel).
fn gain_setter(table: &toml::Table, path: &str) -> Setter {
    let Some(rest) = path.strip_prefix("controller.gains[") else {
        return Setter::Path;
    };
    let idx: Vec<Option<usize>> = rest
        .strip_suffix(']')
        .map(|r| r.split("][").map(|t| t.trim().parse().ok()).collect())
        .unwrap_or_default();
    let gains = table
        .get("controller")
        .and_then(|c| c.get("gains"))
        .and_then(|g| g.as_array());
    let Some(gains) = gains else {
        return Setter::Path;
    };
    let number = |v: Option<&toml::Value>| v.is_some_and(|v| v.is_float() || v.is_integer());
    match idx.as_slice() {
        [Some(j)] if number(gains.get(*j)) => Setter::Gain {
            channel: 0,
            tap: *j,
        },
        [Some(i), Some(j)] => {
            let row = gains.get(*i).and_then(|r| r.as_array());
            if number(row.and_then(|r| r.get(*j))) {
                Setter::Gain {
                    channel: *i,
                    tap: *j,
                }
            } else {
                Setter::Path
            }
        }
        _ => Setter::Path,
    }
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
        let n_theta = target::probe(probe)?;
        let setters = vary.iter().map(|v| setter_of(&base, &v.path)).collect();
        Ok(Study {
            axes: axes_of(&vary),
            base: Some(base),
            target: None,
            setters,
            rules: OutcomeRules {
                converged_tol: tol,
                ..OutcomeRules::default()
            },
            vary,
            samples,
            seed,
            tol,
            n_theta,
            points,
        })
    }

    /// The (Kp, Kd) grid of the two gains of `channel` (0-based) of a
    /// validated scenario: `dtfel sweep`. Point `i` is `(kp[i % kp.n],
    /// kd[i / kp.n])` (Kp fastest), labelled by `rules`. The fields are
    /// named `controller.gains[0]`, `[1]` for one channel and
    /// `controller.gains[i][0]`, `[i][1]` for several.
    pub fn gain_grid(
        target: Target,
        channel: usize,
        kp: &GridAxis,
        kd: &GridAxis,
        rules: &OutcomeRules,
    ) -> Result<Study> {
        rules.check()?;
        let taps = target.gains(channel).map(<[f64]>::len);
        if taps != Some(2) {
            return Err(Error::invalid(
                "controller.gains",
                match taps {
                    Some(m) => format!(
                        "a sweep needs exactly two taps (Kp = K1, Kd = K2); the scenario has {m}"
                    ),
                    None => format!(
                        "channel {} is not one of the scenario's {}",
                        channel + 1,
                        target.channels()
                    ),
                },
            ));
        }
        let path = |tap: usize| {
            if target.channels() == 1 {
                format!("controller.gains[{tap}]")
            } else {
                format!("controller.gains[{channel}][{tap}]")
            }
        };
        let grid = |a: &GridAxis| VaryKind::Grid {
            lo: a.lo,
            hi: a.hi,
            n: a.n,
        };
        let vary = vec![
            Vary {
                path: path(1),
                kind: grid(kd),
            },
            Vary {
                path: path(0),
                kind: grid(kp),
            },
        ];
        let points = kp.n as u64 * kd.n as u64;
        let n_theta = target.basis_len();
        Ok(Study {
            axes: axes_of(&vary),
            base: None,
            target: Some(target),
            setters: vec![
                Setter::Gain { channel, tap: 1 },
                Setter::Gain { channel, tap: 0 },
            ],
            rules: *rules,
            vary,
            samples: None,
            seed: 0,
            tol: rules.converged_tol,
            n_theta,
            points,
        })
    }

    /// The values of grid field `j` (in the order of [`Study::vary`];
    /// empty for a random field), computed once when the study was made.
    pub fn axis_values(&self, j: usize) -> &[f64] {
        self.axes.get(j).map_or(&[], Vec::as_slice)
    }

    /// Whether every varied field is set in place on a worker's validated
    /// scenario (a gain, or a typed field of a one-channel normal-form
    /// scenario; see [`Study`]) rather than through the scenario's table.
    pub fn sets_in_place(&self) -> bool {
        self.setters.iter().all(|s| *s != Setter::Path)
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
        let mut out = Vec::with_capacity(self.vary.len());
        self.values_into(i, &mut out);
        out
    }

    /// The normal-form scenario at point `i` (an error if these values make
    /// it invalid, or if the plant is `discrete` or `continuous`).
    pub fn scenario(&self, i: u64, load_csv: &CsvLoader<'_>) -> Result<crate::sim::Scenario> {
        match self.target_at(i, load_csv)? {
            Target::Normal(s) => Ok(*s),
            Target::General(_) => Err(Error::invalid(
                "plant.kind",
                "a discrete or continuous plant is read as a general scenario",
            )),
            Target::Channels(_) => Err(Error::invalid(
                "plant.order",
                "a normal-form plant with order a list is read as a scenario with channels",
            )),
        }
    }

    /// The scenario at point `i`, of either family, through the TOML table
    /// (an error if these values make it invalid).
    pub fn target_at(&self, i: u64, load_csv: &CsvLoader<'_>) -> Result<Target> {
        let mut t = self
            .base
            .clone()
            .ok_or_else(|| Error::Infeasible("a study of gains has no scenario table".into()))?;
        for (v, x) in self.vary.iter().zip(self.values(i)) {
            vary::set_number(&mut t, &v.path, x)?;
        }
        let mut s = Target::from_table(t, load_csv)?;
        s.every_row();
        Ok(s)
    }

    /// Runs point `i`: in place on `scratch` (a copy of the validated
    /// scenario) when every field is a gain, else from the TOML table.
    fn run_at(&self, i: u64, scratch: &mut Scratch, load_csv: &CsvLoader<'_>) -> PointRun {
        let Scratch {
            target,
            values,
            gains,
            work,
        } = scratch;
        match target {
            Some(t) => {
                self.values_into(i, values);
                // Start from the scenario's gains (the base's, except for the
                // varied taps, which every point sets), then set the varied
                // ones. Every varied field is set at every point, so what an
                // earlier point set (or left half set, refused) is overwritten.
                gains.clear();
                let mut touched = field::Touched::default();
                for (s, &x) in self.setters.iter().zip(values.iter()) {
                    let (channel, tap) = match *s {
                        Setter::Gain { channel, tap } => (channel, tap),
                        Setter::Field(f) => {
                            let Target::Normal(sc) = t else {
                                unreachable!("typed fields are set on a one-channel scenario")
                            };
                            if field::set(sc, f, x, &mut touched).is_err() {
                                return PointRun::undefined();
                            }
                            continue;
                        }
                        Setter::Path => unreachable!("a typed study has no table path"),
                    };
                    match gains.iter_mut().find(|(c, _, _)| *c == channel) {
                        Some((_, m, g)) if tap < *m => g[tap] = x,
                        Some(_) => return PointRun::undefined(),
                        None => {
                            let mut g = [0.0; crate::sim::general::MAX_TAPS];
                            let now = t.gains(channel).unwrap_or(&[]);
                            if tap >= now.len() || now.len() > g.len() {
                                return PointRun::undefined();
                            }
                            g[..now.len()].copy_from_slice(now);
                            g[tap] = x;
                            gains.push((channel, now.len(), g));
                        }
                    }
                }
                if let Target::Normal(sc) = t {
                    if field::check(sc, &touched).is_err() {
                        return PointRun::undefined();
                    }
                    if touched.d && gains.is_empty() {
                        // `d` is derived again from its new choice and the gains.
                        let now = &sc.controller.gains;
                        let mut g = [0.0; crate::sim::general::MAX_TAPS];
                        if now.len() > g.len() {
                            return PointRun::undefined();
                        }
                        g[..now.len()].copy_from_slice(now);
                        gains.push((0, now.len(), g));
                    }
                }
                for (channel, m, g) in gains.iter() {
                    if t.set_gains(*channel, &g[..*m]).is_err() {
                        return PointRun::undefined();
                    }
                }
                t.run_point_with(&self.rules, work)
            }
            None => match self.target_at(i, load_csv) {
                Ok(t) => t.run_point_with(&self.rules, work),
                Err(_) => PointRun::undefined(),
            },
        }
    }

    /// The varied values of point `i` into `out` (no allocation once `out`
    /// has room).
    fn values_into(&self, i: u64, out: &mut Vec<f64>) {
        out.clear();
        out.resize(self.vary.len(), 0.0);
        match self.samples {
            None => {
                let mut rest = i;
                for (j, axis) in self.axes.iter().enumerate().rev() {
                    let n = axis.len() as u64;
                    if n > 0 {
                        out[j] = axis[(rest % n) as usize];
                        rest /= n;
                    }
                }
            }
            Some(_) => {
                for (j, v) in self.vary.iter().enumerate() {
                    out[j] = v.sample(self.seed, i, j as u64);
                }
            }
        }
    }

    /// Simulates point `i`.
    pub fn point(&self, i: u64, load_csv: &CsvLoader<'_>) -> StudyPoint {
        let mut scratch = self.scratch(load_csv);
        self.study_point(i, &mut scratch, load_csv)
    }

    fn study_point(&self, i: u64, scratch: &mut Scratch, load_csv: &CsvLoader<'_>) -> StudyPoint {
        let r = self.run_at(i, scratch, load_csv);
        let outcome = r.judged.behaviour;
        StudyPoint {
            index: i,
            values: self.values(i),
            outcome,
            rms_tail: r.judged.tail_rms_error.filter(|x| x.is_finite()),
            max_abs_error: r.max_abs_error,
            diverged_at: r.judged.diverged_at,
            theta_hat_final: if outcome == PointOutcome::Undefined {
                Vec::new()
            } else {
                r.theta_hat_final
            },
        }
    }

    /// A worker's scratch space: a copy of the validated scenario when every
    /// field is a gain (built from the table once if the study has none).
    fn scratch(&self, load_csv: &CsvLoader<'_>) -> Scratch {
        let typed = self.sets_in_place();
        let fields = self.setters.iter().any(|s| matches!(s, Setter::Field(_)));
        let target = if !typed {
            None
        } else if let Some(t) = &self.target {
            Some(t.clone())
        } else {
            self.base
                .clone()
                .and_then(|b| Target::from_table(b, load_csv).ok())
        };
        // Typed fields are set on a one-channel scenario only (a table of
        // that family read otherwise runs every point through the table).
        let target = target
            .filter(|t| !fields || matches!(t, Target::Normal(_)))
            .map(|mut t| {
                t.every_row();
                t
            });
        Scratch {
            target,
            values: Vec::with_capacity(self.vary.len()),
            gains: Vec::new(),
            work: target::RunWork::default(),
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
        self.run_with(shard, load_csv, progress, cancelled, &|i, s| {
            self.study_point(i, s, load_csv)
        })
    }

    /// Runs the shard's points and keeps what `keep` makes of each run
    /// (`dtfel sweep` keeps a [`SweepPoint`](crate::sim::SweepPoint)); the
    /// run's vectors go back to the worker for its next point.
    pub fn run_points<T: Send>(
        &self,
        shard: Shard,
        load_csv: &SyncCsvLoader<'_>,
        progress: &(dyn Fn(u64) + Sync),
        cancelled: &(dyn Fn() -> bool + Sync),
        keep: &(dyn Fn(u64, &PointRun) -> T + Sync),
    ) -> Result<Vec<T>> {
        self.run_with(shard, load_csv, progress, cancelled, &|i, s| {
            let r = self.run_at(i, s, load_csv);
            let kept = keep(i, &r);
            s.work.spare = r.theta_hat_final;
            kept
        })
    }

    /// The parallel loop: the shard's points in chunks of consecutive
    /// indices, each worker with its own scratch scenario and buffers, built
    /// at its first chunk and reused for all its points (no allocation per
    /// point on the typed path), progress counted once a chunk. The result
    /// is in index order and does not depend on the number of threads.
    fn run_with<T: Send>(
        &self,
        shard: Shard,
        load_csv: &SyncCsvLoader<'_>,
        progress: &(dyn Fn(u64) + Sync),
        cancelled: &(dyn Fn() -> bool + Sync),
        point: &(dyn Fn(u64, &mut Scratch) -> T + Sync),
    ) -> Result<Vec<T>> {
        let todo = if shard.index >= self.points {
            0
        } else {
            (self.points - shard.index).div_ceil(shard.count)
        } as usize;
        // Enough chunks to balance the threads' loads (a chunk's points can
        // differ a lot in cost: a diverging run stops early), few enough that
        // the per-chunk work (progress, scratch) does not show.
        let threads = rayon::current_num_threads().max(1);
        let chunk = (todo / (threads * 32)).clamp(1, 64);
        let done = std::sync::atomic::AtomicU64::new(0);
        let mut out: Vec<Option<T>> = Vec::with_capacity(todo);
        out.resize_with(todo, || None);
        let stopped = std::sync::atomic::AtomicBool::new(false);
        // One scratch per worker of the pool (rayon may split the chunks
        // into many more jobs than workers: a scratch per job would be set
        // up again and again). Only its own worker locks a slot, so the lock
        // is never waited on; a job run where the slot is taken (off the
        // pool, or re-entered) builds a scratch of its own.
        let workers: Vec<std::sync::Mutex<Option<Scratch>>> =
            (0..threads).map(|_| std::sync::Mutex::new(None)).collect();
        // Every chunk a job of its own (`with_max_len(1)`): rayon's adaptive
        // split otherwise cuts the run into a few pieces per thread and
        // splits a piece again only when it is stolen, so the last piece a
        // thread runs (up to a quarter of the points) cannot be shared, and
        // the other thread waits for it.
        out.par_chunks_mut(chunk)
            .with_max_len(1)
            .enumerate()
            .for_each(|(c, slots)| {
                if cancelled() {
                    stopped.store(true, std::sync::atomic::Ordering::Relaxed);
                    return;
                }
                let mut guard = rayon::current_thread_index()
                    .and_then(|w| workers.get(w))
                    .and_then(|m| match m.try_lock() {
                        Ok(g) => Some(g),
                        Err(std::sync::TryLockError::Poisoned(p)) => Some(p.into_inner()),
                        Err(std::sync::TryLockError::WouldBlock) => None,
                    });
                let mut own = None;
                let scratch = match guard.as_deref_mut() {
                    Some(slot) => slot.get_or_insert_with(|| self.scratch(load_csv)),
                    None => own.insert(self.scratch(load_csv)),
                };
                for (j, slot) in slots.iter_mut().enumerate() {
                    let i = shard.index + (c * chunk + j) as u64 * shard.count;
                    *slot = Some(point(i, scratch));
                }
                let n = slots.len() as u64;
                progress(done.fetch_add(n, std::sync::atomic::Ordering::Relaxed) + n);
            });
        if stopped.into_inner() {
            return Err(Error::Infeasible("the study was interrupted".into()));
        }
        out.into_iter()
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| Error::Infeasible("the study was interrupted".into()))
    }
}

/// A worker's scratch space (see [`Study::run`]).
struct Scratch {
    target: Option<Target>,
    values: Vec<f64>,
    /// The gains being set, per channel: (channel, taps, gains).
    gains: Vec<(usize, usize, [f64; crate::sim::general::MAX_TAPS])>,
    /// The runs' buffers.
    work: target::RunWork,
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
