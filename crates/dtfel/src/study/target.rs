//! The validated scenario a study point runs, of either plant family, and
//! what one point's run gives the study.

use crate::error::{Error, Result, check_finite};
use crate::sim::channels::{ChannelWork, run_channels_point};
use crate::sim::general::{
    GeneralRow, GeneralScenario, GeneralSink, GeneralWork, RegressorLaw, run_general_in,
};
use crate::sim::outcome::{Assessment, Behaviour, ErrorWindows, OutcomeRules, assess};
use crate::sim::scenario::CsvLoader;
use crate::sim::spec::{BasisEntry, ChannelScenarioSpec, GainsLike, GeneralScenarioSpec};
use crate::sim::{
    ChannelScenario, Scenario, ScenarioFamily, ScenarioSpec, run, scenario_family_of_table,
};

/// A validated scenario a study can run.
#[derive(Debug, Clone)]
pub enum Target {
    /// A one-channel normal-form plant.
    Normal(Box<Scenario>),
    /// A `discrete` or `continuous` plant, with one or more channels.
    General(Box<GeneralScenario>),
    /// A normal-form plant with `order` a list (one entry per channel).
    Channels(Box<ChannelScenario>),
}

/// The general scenario spec of a table (through its text: one parser, one
/// set of messages for files and studies).
fn general_spec(t: &toml::Table) -> Result<GeneralScenarioSpec> {
    GeneralScenarioSpec::from_toml_str(&t.to_string())
}

/// Checks that a scenario table reads as a scenario of its family (values
/// not yet validated) and returns the length of its estimate `theta^`
/// (basis families counted by the functions they expand to).
pub(crate) fn probe(t: toml::Table) -> Result<usize> {
    // A family that does not expand is refused when the scenario is validated;
    // here it counts as one entry.
    let count = |field: &str, entries: &[BasisEntry]| {
        crate::plant::basis::expand(field, entries).map_or(entries.len(), |v| v.len())
    };
    let first_row = |field: &str, b: &GainsLike<BasisEntry>| match b {
        GainsLike::Row(r) => count(field, r),
        GainsLike::Rows(r) => r.first().map_or(0, |r| count(field, r)),
    };
    match scenario_family_of_table(&t) {
        ScenarioFamily::General => {
            let spec = general_spec(&t)?;
            Ok(match &spec.controller.regressor {
                None => 0,
                Some(GainsLike::Row(r)) => r.len(),
                Some(GainsLike::Rows(r)) => r.first().map_or(0, Vec::len),
            })
        }
        ScenarioFamily::Channels => {
            let spec = ChannelScenarioSpec::from_toml_table(t)?;
            Ok(match (&spec.controller.basis, &spec.plant.basis) {
                (Some(b), _) => first_row("controller.basis", b),
                (None, Some(b)) => first_row("plant.basis", b),
                (None, None) => 0,
            })
        }
        ScenarioFamily::NormalForm => {
            let spec = ScenarioSpec::from_toml_table(t)?;
            Ok(match &spec.controller.basis {
                Some(b) => count("controller.basis", b),
                None => count("plant.basis", &spec.plant.basis),
            })
        }
    }
}

/// What one point's run gives a study.
#[derive(Debug, Clone, PartialEq)]
pub struct PointRun {
    /// The outcome label and the error statistics it was judged on (of the
    /// worst channel when there are several).
    pub judged: Assessment,
    /// `max |e|` over the run (over every channel), if finite.
    pub max_abs_error: Option<f64>,
    /// The final estimate (empty if the point is undefined).
    pub theta_hat_final: Vec<f64>,
}

impl PointRun {
    /// A point whose scenario is undefined at its values.
    pub fn undefined() -> Self {
        Self {
            judged: Assessment::undefined(),
            max_abs_error: None,
            theta_hat_final: Vec::new(),
        }
    }
}

/// How bad an outcome is, for the label of a run with several channels:
/// converged < bounded < growing < undefined < diverged.
fn rank(b: Behaviour) -> u8 {
    match b {
        Behaviour::Converged => 0,
        Behaviour::Bounded => 1,
        Behaviour::Growing => 2,
        Behaviour::Undefined => 3,
        Behaviour::Diverged => 4,
    }
}

/// The judgement of a run with several channels: the worst channel's label
/// (the first such channel), with its tail RMS and growth rate.
fn worst_channel(
    windows: &[ErrorWindows],
    diverged_at: Option<u64>,
    rules: &OutcomeRules,
) -> Assessment {
    let mut judged: Option<Assessment> = None;
    for w in windows {
        let a = assess(w, diverged_at, rules);
        if judged.is_none_or(|j| rank(a.behaviour) > rank(j.behaviour)) {
            judged = Some(a);
        }
    }
    judged.unwrap_or_else(Assessment::undefined)
}

/// A worker's buffers for its points' runs: a general plant's channels'
/// error windows, a vector for the next point's final estimate, and the
/// runs' own buffers ([`ChannelWork`], [`GeneralWork`]).
#[derive(Debug, Default)]
pub(crate) struct RunWork {
    pub windows: Vec<ErrorWindows>,
    /// A vector for the next point's final estimate (one a kept run gave back).
    pub spare: Vec<f64>,
    pub channels: ChannelWork,
    pub general: GeneralWork,
}

/// `theta` into the vector `spare` (taken: one an earlier point gave back).
fn into_spare(spare: &mut Vec<f64>, theta: &[f64]) -> Vec<f64> {
    let mut v = std::mem::take(spare);
    v.clear();
    v.extend_from_slice(theta);
    v
}

/// The sink of a one-channel study point: no rows, no Lyapunov monitor
/// (as [`SummaryOnly`](crate::sim::SummaryOnly)), and `theta_hat_final` written into a vector the
/// worker got back from an earlier point, if any.
struct PointSink<'a>(&'a mut Vec<f64>);

impl crate::sim::TraceSink for PointSink<'_> {
    fn record(&mut self, _row: &crate::sim::TraceRow<'_>) {}
    fn wants_rows(&self) -> bool {
        false
    }
    fn wants_monitor(&self) -> bool {
        false
    }
    fn theta_buffer(&mut self) -> Vec<f64> {
        std::mem::take(self.0)
    }
}

/// Collects every channel's error windows from a general run's rows.
struct WindowSink<'a>(&'a mut [ErrorWindows]);

impl GeneralSink for WindowSink<'_> {
    fn record(&mut self, row: &GeneralRow<'_>) {
        for (w, c) in self.0.iter_mut().zip(row.channels) {
            w.push(row.k, c.e, c.xd);
        }
    }
}

impl Target {
    /// Validates a scenario table of either family; `load_csv` reads a `csv` reference.
    pub fn from_table(table: toml::Table, load_csv: &CsvLoader<'_>) -> Result<Target> {
        match scenario_family_of_table(&table) {
            ScenarioFamily::General => {
                let spec = general_spec(&table)?;
                Ok(Target::General(Box::new(GeneralScenario::from_spec(
                    &spec, load_csv,
                )?)))
            }
            ScenarioFamily::Channels => {
                let spec = ChannelScenarioSpec::from_toml_table(table)?;
                Ok(Target::Channels(Box::new(ChannelScenario::from_spec(
                    &spec, load_csv,
                )?)))
            }
            ScenarioFamily::NormalForm => {
                let spec = ScenarioSpec::from_toml_table(table)?;
                Ok(Target::Normal(Box::new(Scenario::from_spec(
                    &spec, load_csv,
                )?)))
            }
        }
    }

    /// Channels `p`.
    pub fn channels(&self) -> usize {
        match self {
            Target::Normal(_) => 1,
            Target::General(s) => s.channels(),
            Target::Channels(s) => s.channels(),
        }
    }

    /// Length of the estimate `theta^`.
    pub fn basis_len(&self) -> usize {
        match self {
            Target::Normal(s) => s.controller.basis.len(),
            Target::General(s) => s.controller.basis_len(),
            Target::Channels(s) => s.controller.basis_len(),
        }
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        match self {
            Target::Normal(s) => &s.name,
            Target::General(s) => &s.name,
            Target::Channels(s) => &s.name,
        }
    }

    /// The controller law's name.
    pub fn law_name(&self) -> &'static str {
        match self {
            Target::Normal(s) => s.controller.law.name(),
            Target::General(s) => s.controller.law.name(),
            Target::Channels(s) => s.controller.law.name(),
        }
    }

    /// The gains `K1..Km` of `channel` (0-based).
    pub fn gains(&self, channel: usize) -> Option<&[f64]> {
        match self {
            Target::Normal(s) => (channel == 0).then_some(s.controller.gains.as_slice()),
            Target::General(s) => s.controller.gains.get(channel).map(Vec::as_slice),
            Target::Channels(s) => s.controller.gains.get(channel).map(Vec::as_slice),
        }
    }

    /// Sets the gains of `channel` (0-based), refusing what the scenario
    /// file would refuse with these gains (fewer than the order, `d`
    /// undefined for a law that needs it, all zero for a law that learns
    /// from the feedback only); on an error the scenario is unchanged.
    pub fn set_gains(&mut self, channel: usize, gains: &[f64]) -> Result<()> {
        match self {
            Target::Normal(s) if channel == 0 => s.set_gains(gains),
            Target::Channels(s) => s.set_gains(channel, gains),
            Target::General(s) if channel < s.controller.gains.len() => {
                let field = "controller.gains";
                let c = &mut s.controller;
                if gains.len() != c.gains[channel].len() {
                    return Err(Error::invalid(
                        field,
                        format!(
                            "{} gains given, channel {} has {}",
                            gains.len(),
                            channel + 1,
                            c.gains[channel].len()
                        ),
                    ));
                }
                check_finite(field, gains)?;
                // As the scenario file's check: a learning law needs some
                // nonzero gain to learn from u_fb.
                let learns = !matches!(c.law, RegressorLaw::Fixed);
                let others_zero = c
                    .gains
                    .iter()
                    .enumerate()
                    .all(|(i, g)| i == channel || g.iter().all(|&k| k == 0.0));
                if learns && others_zero && gains.iter().all(|&k| k == 0.0) {
                    return Err(Error::invalid(
                        field,
                        format!(
                            "all zero: the {} law learns only from the feedback command u_fb, which is then always 0",
                            c.law.name()
                        ),
                    ));
                }
                c.gains[channel].copy_from_slice(gains);
                Ok(())
            }
            _ => Err(Error::invalid(
                "controller.gains",
                format!(
                    "channel {} is not one of the scenario's {}",
                    channel + 1,
                    self.channels()
                ),
            )),
        }
    }

    /// Writes every row to the run's sinks (a study keeps none, but the
    /// outcome rules read every step's error).
    pub fn every_row(&mut self) {
        match self {
            Target::Normal(s) => s.every = 1,
            Target::General(s) => s.every = 1,
            Target::Channels(s) => s.every = 1,
        }
    }

    /// Runs the scenario (no trace, no Lyapunov monitor) and judges it by
    /// `rules`; `windows` is scratch space for a general plant's channels.
    /// With several channels the label is the worst channel's (converged <
    /// bounded < growing < undefined < diverged; the first such channel),
    /// and so are the tail RMS and growth rate.
    pub fn run_point(&self, rules: &OutcomeRules, windows: &mut Vec<ErrorWindows>) -> PointRun {
        let mut work = RunWork {
            windows: std::mem::take(windows),
            ..RunWork::default()
        };
        let r = self.run_point_with(rules, &mut work);
        *windows = work.windows;
        r
    }

    /// [`run_point`](Self::run_point) on a worker's buffers `work`, the
    /// final estimate written into `work.spare` (taken: a vector an earlier
    /// point gave back), so that a worker's points allocate nothing.
    pub(crate) fn run_point_with(&self, rules: &OutcomeRules, work: &mut RunWork) -> PointRun {
        let RunWork {
            windows,
            spare,
            channels,
            general,
        } = work;
        let finite = |x: f64| Some(x).filter(|x| x.is_finite());
        match self {
            Target::Normal(s) => match run(s, &mut PointSink(spare)) {
                Ok(r) => PointRun {
                    judged: assess(&r.summary.windows, r.summary.diverged_at, rules),
                    // Statistics cover the steps before a divergence: none at step 0.
                    max_abs_error: finite(r.summary.max_abs_error).filter(|_| r.summary.steps > 0),
                    theta_hat_final: r.summary.theta_hat_final,
                },
                Err(_) => PointRun::undefined(),
            },
            Target::General(s) => {
                let p = s.channels();
                windows.clear();
                windows.resize(p, ErrorWindows::new(s.steps));
                let Ok((diverged_at, _)) = run_general_in(s, &mut WindowSink(windows), general)
                else {
                    return PointRun::undefined();
                };
                PointRun {
                    judged: worst_channel(windows, diverged_at, rules),
                    max_abs_error: general.max_abs_error(),
                    theta_hat_final: into_spare(spare, general.theta_hat_final()),
                }
            }
            Target::Channels(s) => match run_channels_point(s, channels) {
                Ok(r) => PointRun {
                    judged: worst_channel(channels.windows(), r.diverged_at, rules),
                    max_abs_error: r.max_abs_error,
                    theta_hat_final: into_spare(spare, channels.theta_hat_final()),
                },
                Err(_) => PointRun::undefined(),
            },
        }
    }
}

impl Target {
    /// The channel (0-based) whose gains `Kp = K1`, `Kd = K2` a sweep varies,
    /// from the caller's choice `channel` (1-based): required when the
    /// scenario has several channels, refused when it has one, and the
    /// channel must have exactly two taps. `field` is what the caller calls
    /// the choice (its errors name it); a channel without two taps is an
    /// error of `controller.gains` (`controller.gains[i]` with several).
    pub fn sweep_channel(&self, field: &str, channel: Option<usize>) -> Result<usize> {
        let p = self.channels();
        let ch = match (channel, p) {
            (Some(_), 1) => {
                return Err(Error::invalid(
                    field,
                    format!("the scenario has one channel; {field} picks one of several"),
                ));
            }
            (Some(i), _) if i == 0 || i > p => {
                return Err(Error::invalid(
                    field,
                    format!("{i} is not a channel of the scenario (1..{p})"),
                ));
            }
            (Some(i), _) => i - 1,
            (None, 1) => 0,
            (None, _) => {
                return Err(Error::invalid(
                    field,
                    format!(
                        "the scenario has {p} channels; say whose gains to sweep ({field} 1..{p})"
                    ),
                ));
            }
        };
        let taps = self.gains(ch).map_or(0, <[f64]>::len);
        if taps != 2 {
            let two = "a sweep needs exactly two taps (Kp = K1, Kd = K2)";
            return Err(match channel {
                None => Error::invalid(
                    "controller.gains",
                    format!("{two}; the scenario has {taps}"),
                ),
                Some(i) => Error::invalid(
                    format!("controller.gains[{}]", i - 1),
                    format!("{two}; channel {i} has {taps}"),
                ),
            });
        }
        Ok(ch)
    }
}
