//! Normal-form plants with `p` channels (docs/scenario-format.md, "Channels"):
//!
//! ```text
//! y_i(k+n_i) = f0_i(k) + phi_i(k)^T theta + u_i(k) + w_i(k),    i = 1..p,
//! ```
//!
//! every channel's basis row sharing one `theta`, under the core's
//! regressor-form controller with normal-form error states
//! (`kappa_i = x_d,i(k+n_i) - f0_i`, `W = -Phi`): docs/theory.md's laws channel
//! by channel, one shared estimate. Expressions name the channel signals with
//! an explicit time index (`y1[k]`, `y2[k-1]`, `u1[k-1]`, and in the
//! controller `r2[k+1]`); a channel's state holds `y_i[k] .. y_i[k+n_i-1]`.
//!
//! The Lyapunov monitor generalises as docs/theory.md says:
//! `V = sum_i E_i^T P_i E_i + theta~^T Gamma^-1 theta~`, with `P_i` the KYP
//! certificate of channel `i`'s `(A_i, b, c_i, d_i)`.
//!
//! One-channel files with `order` a number keep their own loop (the
//! single-channel controller); this one is for `order` given as a list.

// Index loops over the channels' parallel arrays read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::Outcome;
use super::general::{
    ChannelValues, GeneralRow, GeneralSink, GeneralSummary, PerChannel, Stop, TailStatistics,
    chan_field, per_channel, reboxed, refill,
};
use super::outcome::{Behaviour, ErrorWindows, OutcomeRules, assess};
use super::scenario::{
    CsvLoader, LawKind, check_signal_over, disturbance_of, feedthrough_choice,
    gains_and_feedthrough, gamma_matrix, reference_of, safeguards_of,
};
use super::settings::{RunSettings, run_settings};
use super::signal::{Disturbance, Reference};
use super::spec::{ChannelScenarioSpec, GainsLike, GainsSpec, OneOrMany, PlantKindSpec};
use crate::error::{Error, Result, check_finite};
use crate::gains::{ErrorModel, Feedthrough};
use crate::passivity::{self, SprSettings};
use crate::plant::expr::{FUNCTIONS, MAX_LAG, split_index};
use crate::plant::{Expr, FnNames, Ring, SlotSignals, Var};
use nalgebra::{DMatrix, DVector};

/// Most channels.
pub const MAX_CHANNELS: usize = crate::plant::general::MAX_CHANNELS;
/// Most error taps per channel.
pub const MAX_TAPS: usize = super::general::MAX_TAPS;
/// Most basis functions (the regressor-form controller's capacity, the same
/// for every plant kind).
pub const MAX_BASIS: usize = super::general::MAX_REGRESSORS;
/// Highest relative degree of a channel.
pub const MAX_ORDER: usize = 16;

/// Where an expression slot's value comes from at step `k`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// `y_i[k+j]` (state for `0 <= j < n_i`, history for `j < 0`).
    Y(usize, i64),
    /// `r_i[k+j]`, `j <= n_i`.
    R(usize, i64),
    /// `u_i[k-j]`, `j >= 1`.
    U(usize, usize),
}

/// One channel of the plant.
#[derive(Debug, Clone)]
pub struct NormalFormChannel {
    /// Relative degree `n_i`.
    pub order: usize,
    /// `f0_i`.
    pub known: Expr,
    /// `phi_i` (`N` entries).
    pub basis: Vec<Expr>,
    /// `[y_i(0) .. y_i(n_i-1)]`.
    pub initial: Vec<f64>,
}

/// The controller of a multi-channel normal-form scenario, validated.
#[derive(Debug, Clone)]
pub struct ChannelController {
    /// The law.
    pub law: LawKind,
    /// `K_i` per channel, K1 on the oldest sample.
    pub gains: Vec<Vec<f64>>,
    /// How each channel's `d_i` was chosen.
    pub d_choice: Vec<Feedthrough>,
    /// `d_i` per channel (None where undefined and the law does not need it).
    pub d: Vec<Option<f64>>,
    /// `alpha`.
    pub alpha: f64,
    /// `Gamma`.
    pub gamma: DMatrix<f64>,
    /// `mu`.
    pub mu: f64,
    /// `theta^(0)`.
    pub theta0: Vec<f64>,
    /// Divide updates by `1 + trace G`.
    pub normalize: bool,
    /// sigma-modification.
    pub leakage: Option<f64>,
    /// Projection box.
    pub projection: Option<(Vec<f64>, Vec<f64>)>,
    /// Dead zone on the Euclidean norm of the law's error vector.
    pub dead_zone: Option<f64>,
    /// Saturation of every `u_i`.
    pub u_limits: Option<(f64, f64)>,
    /// `f0_i` of the controller's model.
    known: Vec<Expr>,
    /// `phi_i` of the controller's model, row-major `p x N`.
    basis: Vec<Expr>,
    n: usize,
}

impl ChannelController {
    /// Basis functions `N`.
    pub fn basis_len(&self) -> usize {
        self.n
    }
}

/// A validated normal-form scenario with `p` channels.
#[derive(Debug, Clone)]
pub struct ChannelScenario {
    /// Name.
    pub name: String,
    /// Steps.
    pub steps: u64,
    /// `|y_i|` above this is divergence.
    pub divergence_limit: f64,
    /// Write every N-th trace row.
    pub every: u64,
    /// The plant's channels.
    pub plant: Vec<NormalFormChannel>,
    /// The true `theta` (shared).
    pub theta: Vec<f64>,
    /// References, one per channel.
    pub reference: Vec<Reference>,
    /// Disturbances, one per channel (added to the output equation).
    pub disturbance: Vec<Disturbance>,
    /// Disturbance windows (for figures), of every channel.
    pub disturbance_windows: Vec<(u64, u64)>,
    /// The controller.
    pub controller: ChannelController,
    sources: Vec<Source>,
    /// Whether the controller's model is the plant's (theta~ defined).
    matched: bool,
}

/// [`per_channel`]'s `why`: a normal-form plant's channels are its orders.
const BY_ORDER: &str = "plant.order has one entry per channel";

/// `p` rows (a single row is one channel's).
fn rows<T: Clone>(field: &str, v: &GainsLike<T>, p: usize, what: &str) -> Result<Vec<Vec<T>>> {
    match v {
        GainsLike::Row(r) if p == 1 => Ok(vec![r.clone()]),
        GainsLike::Row(_) => Err(Error::invalid(
            field,
            format!("one row for {p} channels: give one row of {what} per channel"),
        )),
        GainsLike::Rows(r) if r.len() == p => Ok(r.clone()),
        GainsLike::Rows(r) if p == 1 && r.is_empty() => Ok(vec![Vec::new()]),
        GainsLike::Rows(r) => Err(Error::invalid(
            field,
            format!(
                "{} rows for {p} channels (plant.order has one entry per channel)",
                r.len()
            ),
        )),
    }
}

/// A basis given per channel, each row expanded (families) to its functions.
fn expand_rows(
    field: &str,
    v: &GainsLike<super::spec::BasisEntry>,
    p: usize,
) -> Result<Vec<Vec<String>>> {
    let rows = rows(field, v, p, "basis entries")?;
    let out = rows
        .iter()
        .enumerate()
        .map(|(i, r)| crate::plant::basis::expand(&chan_field(field, i, p), r))
        .collect::<Result<Vec<_>>>()?;
    let n = out[0].len();
    if let Some(i) = out.iter().position(|r| r.len() != n) {
        return Err(Error::invalid(
            chan_field(field, i, p),
            format!(
                "{} functions, row 1 has {n}: every row must expand to the same N (one shared theta)",
                out[i].len()
            ),
        ));
    }
    if n > MAX_BASIS {
        return Err(Error::invalid(
            field,
            format!("{n} basis functions: at most {MAX_BASIS}"),
        ));
    }
    Ok(out)
}

/// How a name in an expression is read.
#[derive(Clone, Copy, PartialEq)]
enum Role {
    /// The plant's `known` and `basis`.
    Plant,
    /// The controller's, on the measured signals.
    Controller,
    /// The controller's for `inverse-model`: `y_i[k+j] -> r_i[k+j]`.
    Desired,
}

struct Namer<'a> {
    orders: &'a [usize],
    sources: std::cell::RefCell<Vec<Source>>,
}

impl Namer<'_> {
    fn slot(&self, src: Source) -> Var {
        let mut s = self.sources.borrow_mut();
        let i = match s.iter().position(|x| *x == src) {
            Some(i) => i,
            None => {
                s.push(src);
                s.len() - 1
            }
        };
        Var::Slot(i as u16)
    }

    fn resolve(&self, name: &str, role: Role) -> Option<Var> {
        let p = self.orders.len();
        if name == "k" {
            return Some(Var::K);
        }
        let y = |i: usize, j: i64| -> Option<Var> {
            let n = self.orders[i] as i64;
            if j > n - 1 || j < -(MAX_LAG as i64) {
                return None;
            }
            Some(match role {
                Role::Desired => self.slot(Source::R(i, j)),
                _ => self.slot(Source::Y(i, j)),
            })
        };
        if let Some((base, j)) = split_index(name) {
            let (sig, ch) = base.split_at(1.min(base.len()));
            if ch.is_empty() || ch.starts_with('0') || !ch.chars().all(|c| c.is_ascii_digit()) {
                return None;
            }
            let i = ch.parse::<usize>().ok()?.checked_sub(1)?;
            if i >= p {
                return None;
            }
            return match sig {
                "y" => y(i, j),
                "u" if (1..=MAX_LAG as i64).contains(&-j) => {
                    Some(self.slot(Source::U(i, (-j) as usize)))
                }
                "r" if role != Role::Plant
                    && j <= self.orders[i] as i64
                    && j >= -(MAX_LAG as i64) =>
                {
                    Some(self.slot(Source::R(i, j)))
                }
                _ => None,
            };
        }
        if p == 1 {
            // The bare names of a one-channel file: x_i = y(k+i-1), y_j = y(k-j), u_j = u(k-j).
            let (head, tail) = name.split_at(1.min(name.len()));
            if tail.is_empty() || tail.starts_with('0') || !tail.chars().all(|c| c.is_ascii_digit())
            {
                return None;
            }
            let i: i64 = tail.parse().ok()?;
            return match head {
                "x" if i >= 1 => y(0, i - 1),
                "y" if i >= 1 => y(0, -i),
                "u" if (1..=MAX_LAG as i64).contains(&i) => {
                    Some(self.slot(Source::U(0, i as usize)))
                }
                _ => None,
            };
        }
        None
    }

    fn allowed(&self, role: Role) -> String {
        let p = self.orders.len();
        let top = |i: usize| self.orders[i] as i64 - 1;
        let chans: Vec<String> = (0..p)
            .map(|i| {
                let r = if role == Role::Plant {
                    String::new()
                } else {
                    format!(", r{}[k+j] (j <= {})", i + 1, top(i) + 1)
                };
                format!("y{0}[k+j] (j <= {1}), u{0}[k-j] (j >= 1){r}", i + 1, top(i))
            })
            .collect();
        format!(
            "{}{}, k, pi, and the functions {}",
            if p == 1 { "x1.., y1.., u1.., " } else { "" },
            chans.join(", "),
            FUNCTIONS.join(" ")
        )
    }

    fn compile(&self, field: &str, text: &str, role: Role) -> Result<Expr> {
        Expr::compile_with(
            field,
            text,
            &FnNames {
                resolve: |s: &str| self.resolve(s, role),
                allowed: self.allowed(role),
            },
        )
    }
}

impl ChannelScenario {
    /// Validates a scenario file's data (every field checked once, here).
    /// `load_csv` reads a `csv` reference (the library never touches files).
    pub fn from_spec(spec: &ChannelScenarioSpec, load_csv: &CsvLoader<'_>) -> Result<Self> {
        let RunSettings {
            name,
            steps,
            divergence_limit,
            every,
        } = run_settings(spec)?;
        let ps = &spec.plant;
        if matches!(
            ps.kind,
            Some(PlantKindSpec::Discrete | PlantKindSpec::Continuous)
        ) {
            return Err(Error::invalid(
                "plant.kind",
                "a discrete or continuous plant takes states, inputs and outputs, not order",
            ));
        }
        let orders = ps.order.to_vec();
        let p = orders.len();
        if p == 0 {
            return Err(Error::invalid("plant.order", "at least one channel"));
        }
        if p > MAX_CHANNELS {
            return Err(Error::invalid(
                "plant.order",
                format!("{p} channels: at most {MAX_CHANNELS}"),
            ));
        }
        for (i, &n) in orders.iter().enumerate() {
            if !(1..=MAX_ORDER).contains(&n) {
                return Err(Error::invalid(
                    chan_field("plant.order", i, p),
                    format!("{n} is outside 1..{MAX_ORDER}"),
                ));
            }
        }
        let namer = Namer {
            orders: &orders,
            sources: std::cell::RefCell::new(Vec::new()),
        };
        let known_texts = match &ps.known {
            None => vec!["0".to_string(); p],
            Some(k) => per_channel("plant.known", k, p, BY_ORDER)?,
        };
        let basis_texts = match &ps.basis {
            None => vec![Vec::new(); p],
            Some(b) => expand_rows("plant.basis", b, p)?,
        };
        let np = basis_texts[0].len();
        if ps.theta.len() != np {
            return Err(Error::invalid(
                "plant.theta",
                format!("has {} values for {np} basis functions", ps.theta.len()),
            ));
        }
        check_finite("plant.theta", &ps.theta)?;
        let initial = match &ps.initial {
            None => orders.iter().map(|&n| vec![0.0; n]).collect(),
            Some(v) => rows("plant.initial", v, p, "initial outputs")?,
        };
        let mut plant = Vec::with_capacity(p);
        for i in 0..p {
            let f = chan_field("plant.initial", i, p);
            let v = &initial[i];
            if v.len() != orders[i] {
                return Err(Error::invalid(
                    f,
                    format!(
                        "has {} values; the channel has order {} (y(0) .. y(n-1))",
                        v.len(),
                        orders[i]
                    ),
                ));
            }
            check_finite(&f, v)?;
            if let Some(y) = v.iter().find(|y| y.abs() > divergence_limit) {
                return Err(Error::invalid(
                    f,
                    format!("{y} is beyond the divergence limit {divergence_limit}"),
                ));
            }
            let known = namer.compile(
                &chan_field("plant.known", i, p),
                &known_texts[i],
                Role::Plant,
            )?;
            let basis = basis_texts[i]
                .iter()
                .enumerate()
                .map(|(j, t)| {
                    let f = if p == 1 {
                        format!("plant.basis[{j}]")
                    } else {
                        format!("plant.basis[{i}][{j}]")
                    };
                    namer.compile(&f, t, Role::Plant)
                })
                .collect::<Result<Vec<_>>>()?;
            plant.push(NormalFormChannel {
                order: orders[i],
                known,
                basis,
                initial: v.clone(),
            });
        }
        let reference = match &spec.reference {
            None => vec![Reference::Constant { value: 0.0 }; p],
            Some(r) => per_channel("reference", r, p, BY_ORDER)?
                .iter()
                .enumerate()
                .map(|(i, r)| {
                    let f = chan_field("reference", i, p);
                    let one = reference_of(r, &f, load_csv)?;
                    one.validate(&f)?;
                    Ok(one)
                })
                .collect::<Result<Vec<_>>>()?,
        };
        for (i, r) in reference.iter().enumerate() {
            let f = chan_field("reference", i, p);
            let n = orders[i];
            match r {
                Reference::Samples(v) if v.len() < steps as usize + n => {
                    return Err(Error::invalid(
                        format!("{f}.file"),
                        format!(
                            "has {} values; {} are needed ({steps} steps plus the preview of {n})",
                            v.len(),
                            steps as usize + n
                        ),
                    ));
                }
                Reference::Expr(e) => check_signal_over(
                    &format!("{f}.expr"),
                    0..steps as i64 + n as i64 + 1,
                    Some(divergence_limit),
                    |k| e.eval_at(k as f64),
                )?,
                _ => {}
            }
        }
        let disturbance = match &spec.disturbance {
            None => vec![Disturbance::None; p],
            Some(d) => per_channel("disturbance", d, p, BY_ORDER)?
                .iter()
                .enumerate()
                .map(|(i, d)| {
                    let f = chan_field("disturbance", i, p);
                    let one = disturbance_of(d, &f)?;
                    one.validate(&f)?;
                    if let Disturbance::Expr(e) = &one {
                        check_signal_over(&format!("{f}.expr"), 0..steps as i64, None, |k| {
                            e.eval_at(k as f64)
                        })?;
                    }
                    Ok(one)
                })
                .collect::<Result<Vec<_>>>()?,
        };
        let disturbance_windows = disturbance.iter().flat_map(|d| d.windows(steps)).collect();
        let (controller, matched) = channel_controller(spec, &namer, &known_texts, &basis_texts)?;
        Ok(Self {
            name,
            steps,
            divergence_limit,
            every,
            plant,
            theta: ps.theta.clone(),
            reference,
            disturbance,
            disturbance_windows,
            controller,
            sources: namer.sources.into_inner(),
            matched,
        })
    }

    /// Channels `p`.
    pub fn channels(&self) -> usize {
        self.plant.len()
    }

    /// Whether the controller's model (known parts and basis) is the plant's,
    /// so that `theta~ = theta^ - theta` is defined.
    pub fn matched(&self) -> bool {
        self.matched
    }

    /// Sets the gains of `channel` (0-based) in place, re-deriving its `d`
    /// from its choice, with the scenario file's checks (the same length as
    /// before, fewer than the order, `d` undefined for a law that needs it,
    /// every channel zero for a law that learns from `K E` only). On an
    /// error the scenario is unchanged.
    pub fn set_gains(&mut self, channel: usize, gains: &[f64]) -> Result<()> {
        let p = self.channels();
        let c = &mut self.controller;
        let Some(now) = c.gains.get(channel) else {
            return Err(Error::invalid(
                "controller.gains",
                format!("channel {} is not one of the scenario's {p}", channel + 1),
            ));
        };
        if gains.len() != now.len() {
            return Err(Error::invalid(
                chan_field("controller.gains", channel, p),
                format!(
                    "{} gains given, channel {} has {}",
                    gains.len(),
                    channel + 1,
                    now.len()
                ),
            ));
        }
        let d = channel_gains(
            c.law,
            gains,
            self.plant[channel].order,
            c.d_choice[channel],
            channel,
            p,
        )?;
        let others_zero = c
            .gains
            .iter()
            .enumerate()
            .all(|(i, g)| i == channel || g.iter().all(|&k| k == 0.0));
        feedback_gains(c.law, others_zero && gains.iter().all(|&k| k == 0.0))?;
        c.gains[channel].copy_from_slice(gains);
        c.d[channel] = d;
        Ok(())
    }

    /// The trace's column names: `k`, per channel
    /// `xd_i,y_i,e_i,u_i,u_ff_i,u_fb_i,u_ad_i,e1_i,v_i` (docs/scenario-format.md's
    /// one-channel names when `p = 1`), `theta_hat_1..N`, `V`, `dV`.
    pub fn columns(&self) -> Vec<String> {
        super::general::channel_columns(self.channels(), self.controller.n, &[])
    }
}

fn channel_controller(
    spec: &ChannelScenarioSpec,
    namer: &Namer<'_>,
    plant_known: &[String],
    plant_basis: &[Vec<String>],
) -> Result<(ChannelController, bool)> {
    let c = &spec.controller;
    let p = namer.orders.len();
    let law = LawKind::of(c.law, c.aux.unwrap_or(false));
    if c.aux.is_some() && !matches!(law, LawKind::Composite { .. }) {
        return Err(Error::invalid(
            "controller.aux",
            "only the composite law takes aux",
        ));
    }
    if law == LawKind::AugmentedFel && p > 1 {
        return Err(Error::invalid(
            "controller.law",
            format!("augmented-fel takes one channel only; this plant has {p}"),
        ));
    }
    let gains: Vec<Vec<f64>> = match (&c.gains, p) {
        (GainsSpec::Flat(g), 1) => vec![g.clone()],
        (GainsSpec::Flat(_), _) => {
            return Err(Error::invalid(
                "controller.gains",
                format!("one list for {p} channels: give one gain list per channel"),
            ));
        }
        (GainsSpec::PerChannel(rows), _) => {
            if rows.len() < p {
                return Err(Error::invalid(
                    "controller.gains",
                    format!(
                        "{} gain lists for {p} channels: channel {} has no gains",
                        rows.len(),
                        rows.len() + 1
                    ),
                ));
            }
            if rows.len() > p {
                return Err(Error::invalid(
                    "controller.gains",
                    format!("{} gain lists for {p} channels", rows.len()),
                ));
            }
            rows.clone()
        }
    };
    let d_specs = match &c.d {
        None => vec![None; p],
        Some(OneOrMany::One(d)) => vec![Some(d.clone()); p],
        Some(many) => per_channel("controller.d", many, p, BY_ORDER)?
            .into_iter()
            .map(Some)
            .collect(),
    };
    let mut d_choice = Vec::with_capacity(p);
    let mut d = Vec::with_capacity(p);
    for i in 0..p {
        let gf = chan_field("controller.gains", i, p);
        let df = chan_field("controller.d", i, p);
        if gains[i].is_empty() {
            return Err(Error::invalid(
                gf,
                "no gains: every channel needs its gains",
            ));
        }
        let choice = feedthrough_choice(d_specs[i].as_ref(), c.spr_margin, &df)?;
        d.push(channel_gains(
            law,
            &gains[i],
            namer.orders[i],
            choice,
            i,
            p,
        )?);
        d_choice.push(choice);
    }
    feedback_gains(law, gains.iter().all(|g| g.iter().all(|&k| k == 0.0)))?;
    let alpha = c.alpha.unwrap_or(-1.0);
    check_finite("controller.alpha", &[alpha])?;
    if c.alpha.is_some() && !law.uses_alpha() {
        return Err(Error::invalid(
            "controller.alpha",
            "has no effect: only fel, oracle and composite with aux = true use alpha (u_ad = alpha G e1); remove it",
        ));
    }
    let mu = c.mu.unwrap_or(0.5);
    if c.mu.is_some() && !law.uses_mu() {
        return Err(Error::invalid(
            "controller.mu",
            "only normalized-gradient and augmented-fel take mu",
        ));
    }
    if !(mu > 0.0 && mu < 2.0) {
        return Err(Error::invalid(
            "controller.mu",
            format!("{mu} is outside (0, 2)"),
        ));
    }
    let known_texts = match &c.known {
        None => plant_known.to_vec(),
        Some(k) => per_channel("controller.known", k, p, BY_ORDER)?,
    };
    let basis_texts = match &c.basis {
        None => plant_basis.to_vec(),
        Some(b) => expand_rows("controller.basis", b, p)?,
    };
    let n = basis_texts[0].len();
    let same = |a: &str, b: &str| a.trim() == b.trim();
    let matched = known_texts.iter().zip(plant_known).all(|(a, b)| same(a, b))
        && basis_texts
            .iter()
            .zip(plant_basis)
            .all(|(a, b)| a.len() == b.len() && a.iter().zip(b).all(|(x, y)| same(x, y)));
    if law == LawKind::Oracle && !matched {
        return Err(Error::invalid(
            if c.basis.is_some() {
                "controller.basis"
            } else {
                "controller.known"
            },
            "the oracle law needs the plant's model (it uses the true theta)",
        ));
    }
    let role = if law == LawKind::InverseModel {
        Role::Desired
    } else {
        Role::Controller
    };
    let known = known_texts
        .iter()
        .enumerate()
        .map(|(i, t)| namer.compile(&chan_field("controller.known", i, p), t, role))
        .collect::<Result<Vec<_>>>()?;
    let mut basis = Vec::with_capacity(p * n);
    for (i, r) in basis_texts.iter().enumerate() {
        for (j, t) in r.iter().enumerate() {
            let f = if p == 1 {
                format!("controller.basis[{j}]")
            } else {
                format!("controller.basis[{i}][{j}]")
            };
            basis.push(namer.compile(&f, t, role)?);
        }
    }
    let gamma = gamma_matrix(c.gamma.as_ref(), n)?;
    let theta0 = match &c.theta0 {
        None => vec![0.0; n],
        Some(t) => {
            if t.len() != n {
                return Err(Error::invalid(
                    "controller.theta0",
                    format!("has {} values for {n} basis functions", t.len()),
                ));
            }
            check_finite("controller.theta0", t)?;
            t.clone()
        }
    };
    let sg = safeguards_of(
        c.leakage,
        c.dead_zone,
        c.projection.as_ref(),
        c.u_limits.as_deref(),
        &theta0,
    )?;
    Ok((
        ChannelController {
            law,
            gains,
            d_choice,
            d,
            alpha,
            gamma,
            mu,
            theta0,
            normalize: c.normalize.unwrap_or(false),
            leakage: sg.leakage,
            projection: sg.projection,
            dead_zone: sg.dead_zone,
            u_limits: sg.u_limits,
            known,
            basis,
            n,
        },
        matched,
    ))
}

/// The one check of channel `i`'s gains and `d_i` (as for one channel:
/// at least `n_i` and at most the core's taps, `d_i` defined for a law that
/// needs it); errors name the channel's own fields. All-zero gains are
/// refused by [`feedback_gains`] for every channel together, since a law
/// learns from every channel's `K E`.
fn channel_gains(
    law: LawKind,
    gains: &[f64],
    order: usize,
    choice: Feedthrough,
    i: usize,
    p: usize,
) -> Result<Option<f64>> {
    let probe = if law.uses_d() {
        LawKind::Composite { aux: false }
    } else {
        LawKind::Fixed
    };
    gains_and_feedthrough(probe, gains, order, choice).map_err(|e| {
        rename(
            e,
            &chan_field("controller.gains", i, p),
            &chan_field("controller.d", i, p),
        )
    })
}

/// Refuses gains that are all zero in every channel for a law that learns
/// only from the feedback error `K E`.
fn feedback_gains(law: LawKind, all_zero: bool) -> Result<()> {
    if law.needs_feedback() && all_zero {
        return Err(Error::invalid(
            "controller.gains",
            format!(
                "all zero: the {} law learns only from the feedback error K E, which is then always 0",
                law.name()
            ),
        ));
    }
    Ok(())
}

/// A one-channel check's error about a channel's own field.
fn rename(e: Error, gains_field: &str, d_field: &str) -> Error {
    match e {
        Error::Invalid { field, reason } if field == "controller.gains" => Error::Invalid {
            field: gains_field.into(),
            reason,
        },
        Error::Invalid { field, reason } if field == "controller.d" => Error::Invalid {
            field: d_field.into(),
            reason,
        },
        other => other,
    }
}

type Core = dtfel_core::RegressorController<MAX_CHANNELS, MAX_TAPS, MAX_BASIS>;
type CoreInput = dtfel_core::RegressorInput<MAX_CHANNELS, MAX_BASIS>;

/// The core controller of `s` into `slot` (the box of an earlier run of the
/// worker reused); `flat` is scratch for `Gamma`'s entries.
fn core_controller(
    s: &ChannelScenario,
    flat: &mut Vec<f64>,
    slot: &mut Option<Box<Core>>,
) -> Result<()> {
    use dtfel_core::nalgebra::SVector;
    use dtfel_core::{ErrorStructure, RegressorGain, RegressorLaw as CoreLaw, Safeguards};
    let c = &s.controller;
    let internal = |field: &str, e: dtfel_core::CoreError| Error::invalid(field, e.to_string());
    let n = c.n;
    flat.clear();
    flat.extend((0..n * n).map(|i| c.gamma[(i / n, i % n)]));
    let gamma =
        RegressorGain::<MAX_BASIS>::full(n, flat).map_err(|e| internal("controller.gamma", e))?;
    let mut d = [0.0; MAX_CHANNELS];
    for (i, v) in c.d.iter().enumerate() {
        d[i] = v.unwrap_or(0.0);
    }
    let mut truth = [0.0; MAX_BASIS];
    if s.matched {
        truth[..n].copy_from_slice(&s.theta);
    }
    let law = match c.law {
        LawKind::Fel => CoreLaw::Fel { alpha: c.alpha },
        LawKind::InverseModel => CoreLaw::InverseModel,
        LawKind::Fixed => CoreLaw::Fixed,
        LawKind::Composite { aux } => CoreLaw::Composite {
            d,
            aux: aux.then_some(c.alpha),
        },
        LawKind::Oracle => CoreLaw::Oracle {
            alpha: c.alpha,
            d,
            theta: truth,
        },
        LawKind::NormalizedGradient => CoreLaw::NormalizedGradient { mu: c.mu },
        LawKind::AugmentedFel => CoreLaw::AugmentedFel { mu: c.mu },
    };
    let mut gains: [&[f64]; MAX_CHANNELS] = [&[]; MAX_CHANNELS];
    for (g, k) in gains.iter_mut().zip(&c.gains) {
        *g = k.as_slice();
    }
    let gains = &gains[..c.gains.len().min(MAX_CHANNELS)];
    let mut sg = Safeguards::<MAX_BASIS>::new().with_normalization(c.normalize);
    if let Some(sigma) = c.leakage {
        sg = sg
            .with_leakage(sigma)
            .map_err(|e| internal("controller.leakage", e))?;
    }
    if let Some((lo, hi)) = &c.projection {
        let pad = |v: &[f64], fill: f64| {
            SVector::<f64, MAX_BASIS>::from_fn(|i, _| v.get(i).copied().unwrap_or(fill))
        };
        sg = sg
            .with_projection(pad(lo, f64::NEG_INFINITY), pad(hi, f64::INFINITY))
            .map_err(|e| internal("controller.projection", e))?;
    }
    if let Some(dz) = c.dead_zone {
        sg = sg
            .with_dead_zone(dz)
            .map_err(|e| internal("controller.dead_zone", e))?;
    }
    if let Some((lo, hi)) = c.u_limits {
        sg = sg
            .with_saturation(lo, hi)
            .map_err(|e| internal("controller.u_limits", e))?;
    }
    let mut ctl = Core::new(ErrorStructure::NormalForm, gains, gamma, law)
        .map_err(|e| internal("controller", e))?
        .with_theta0(&c.theta0)
        .map_err(|e| internal("controller.theta0", e))?
        .with_safeguards(sg)
        .map_err(|e| internal("controller", e))?;
    // E_i(0) holds e_i(0..n_i-1) from the initial state: the older n_i - 1
    // are given here, e_i(n_i-1) is formed by step 0 itself.
    for (i, ch) in s.plant.iter().enumerate() {
        let mut init = [0.0; MAX_ORDER];
        let len = ch.order - 1;
        for (j, e) in init[..len].iter_mut().enumerate() {
            *e = ch.initial[j] - s.reference[i].at(j as i64);
        }
        let keep = len.min(c.gains[i].len() - 1);
        ctl.set_initial_errors(i, &init[len - keep..len])
            .map_err(|e| internal(&chan_field("plant.initial", i, s.channels()), e))?;
    }
    match slot {
        Some(b) => **b = ctl,
        None => *slot = Some(Box::new(ctl)),
    }
    Ok(())
}

/// The Lyapunov monitor of the channels: `P_i` per channel, `Gamma^-1`, the true theta.
struct Monitor {
    p: Vec<DMatrix<f64>>,
    gamma_inv: DMatrix<f64>,
    theta: Vec<f64>,
}

impl Monitor {
    /// `V`, in the one-channel monitor's order of operations (so a one-channel
    /// run reports the same bits as the one-channel loop).
    fn value(&self, errors: &[&[f64]], theta_hat: &[f64]) -> f64 {
        let mut v = 0.0;
        for (i, (p, e)) in self.p.iter().zip(errors).enumerate() {
            let e = DVector::from_column_slice(e);
            let q = (e.transpose() * p * &e)[0];
            v = if i == 0 { q } else { v + q };
        }
        let t = DVector::from_column_slice(theta_hat) - DVector::from_column_slice(&self.theta);
        v + (t.transpose() * &self.gamma_inv * &t)[0]
    }
}

/// The monitor, or why there is none.
fn monitor_for(s: &ChannelScenario) -> std::result::Result<Monitor, String> {
    let c = &s.controller;
    if !s.matched {
        return Err("the controller's model differs from the plant's (theta~ undefined)".into());
    }
    let gamma_inv = c
        .gamma
        .clone()
        .try_inverse()
        .ok_or("Gamma is not invertible")?;
    let mut p = Vec::with_capacity(s.channels());
    for (i, g) in c.gains.iter().enumerate() {
        if c.law == LawKind::AugmentedFel {
            p.push(DMatrix::zeros(g.len(), g.len()));
            continue;
        }
        let d = c.d[i].ok_or_else(|| format!("d of channel {} is undefined", i + 1))?;
        let model = ErrorModel::new(g).map_err(|e| e.to_string())?;
        let cert = passivity::analyse(&model.transfer_function(d), &SprSettings::default())
            .ok()
            .and_then(|v| v.certificate)
            .ok_or_else(|| {
                format!(
                    "channel {}'s (A, b, c, d) has no KYP certificate (not SPR)",
                    i + 1
                )
            })?;
        p.push(cert.p);
    }
    Ok(Monitor {
        p,
        gamma_inv,
        theta: s.theta.clone(),
    })
}

/// What a multi-channel run knows beyond its summary.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelRunInfo {
    /// Whether the Lyapunov monitor ran.
    pub monitor: bool,
    /// Why it did not.
    pub monitor_note: Option<String>,
}

/// A finished multi-channel normal-form run.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelRun {
    /// The summary.
    pub summary: GeneralSummary,
    /// The rest.
    pub info: ChannelRunInfo,
    /// Each channel's windowed error sums, which its label was judged on
    /// (other rules: [`assess`] on them).
    pub windows: Vec<ErrorWindows>,
}

#[derive(Default)]
struct Pending {
    k: u64,
    chans: Vec<ChannelValues>,
    theta_hat: Vec<f64>,
    v: Option<f64>,
}

#[derive(Default)]
struct Stats {
    rows: u64,
    skip: u64,
    increases: u64,
    sum_sq: Vec<f64>,
    max_abs: Vec<f64>,
    windows: Vec<ErrorWindows>,
}

fn finite(x: Option<f64>) -> Option<f64> {
    x.filter(|v| v.is_finite())
}

fn emit(
    p: &mut Pending,
    e1: Option<&[f64]>,
    v: Option<&[f64]>,
    next_v: Option<f64>,
    every: u64,
    stats: &mut Stats,
    sink: &mut dyn GeneralSink,
) {
    let dv = match (p.v, next_v) {
        (Some(a), Some(b)) => finite(Some(b - a)),
        _ => None,
    };
    if let (Some(d), Some(vk)) = (dv, p.v) {
        if d > 1e-12 * vk.max(1.0) {
            stats.increases += 1;
        }
    }
    stats.rows += 1;
    for (i, c) in p.chans.iter_mut().enumerate() {
        c.e1 = finite(e1.map(|e| e[i]));
        c.v = finite(v.map(|v| v[i]));
        stats.sum_sq[i] += c.e * c.e;
        stats.max_abs[i] = stats.max_abs[i].max(c.e.abs());
        stats.windows[i].push(p.k, c.e, c.xd);
    }
    if stats.skip > 0 {
        stats.skip -= 1;
    } else {
        stats.skip = every - 1;
        sink.record(&GeneralRow {
            k: p.k,
            channels: &p.chans,
            theta_hat: &p.theta_hat,
            states: &[],
            lyapunov: p.v,
            lyapunov_change: dv,
        });
    }
}

/// A multi-channel run's buffers (rings, slots, the core controller, the
/// statistics, the pending row), kept by a study's worker from one point to
/// the next so that a point's run takes nothing from the heap; each run sets
/// them up as a fresh run would.
#[derive(Default)]
pub struct ChannelWork {
    yh: Vec<Ring>,
    uh: Vec<Ring>,
    slots: Vec<f64>,
    ctl: Option<Box<Core>>,
    input: Option<Box<CoreInput>>,
    flat: Vec<f64>,
    stats: Stats,
    pending: Pending,
    last_theta: Vec<f64>,
    theta: Vec<f64>,
    y_next: Vec<f64>,
}

impl std::fmt::Debug for ChannelWork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ChannelWork").finish_non_exhaustive()
    }
}

/// How a run in a [`ChannelWork`] ended (its statistics stay in the work).
struct Ended {
    diverged_at: Option<u64>,
    reason: Option<Stop>,
    monitor: bool,
    monitor_note: Option<String>,
}

/// What a study point keeps of a multi-channel run (its windows are the
/// work's, [`ChannelWork::windows`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelPoint {
    /// Where the run diverged.
    pub diverged_at: Option<u64>,
    /// `max |e|` over every channel, if some row was written.
    pub max_abs_error: Option<f64>,
}

impl ChannelWork {
    /// Each channel's windowed error sums of the last run.
    pub fn windows(&self) -> &[ErrorWindows] {
        &self.stats.windows
    }

    /// The last run's final estimate `theta^`.
    pub fn theta_hat_final(&self) -> &[f64] {
        &self.last_theta
    }
}

/// Runs a multi-channel normal-form scenario, sending every `every`-th row to `sink`.
///
/// Row `k` holds `theta^(k)`, the `e1_i`, `v_i` of the update
/// `theta^(k) -> theta^(k+1)` (made at `k+1`), `V(k)` and `dV(k) = V(k+1) - V(k)`.
pub fn run_channels(s: &ChannelScenario, sink: &mut dyn GeneralSink) -> Result<ChannelRun> {
    let mut w = ChannelWork::default();
    let end = run_in(s, sink, &mut w)?;
    let p = s.channels();
    let ChannelWork {
        stats, last_theta, ..
    } = w;
    let diverged_at = end.diverged_at;
    let rows = stats.rows.max(1) as f64;
    let assessed: Vec<_> = stats
        .windows
        .iter()
        .map(|w| assess(w, diverged_at, &OutcomeRules::default()))
        .collect();
    let judged: Vec<Behaviour> = assessed.iter().map(|a| a.behaviour).collect();
    // One channel: the one-channel loop's summary, key for key.
    let tail = match assessed.as_slice() {
        [a] => Some(TailStatistics {
            tail_rms_error: a.tail_rms_error,
            growth_rate: a.growth_rate,
        }),
        _ => None,
    };
    Ok(ChannelRun {
        summary: GeneralSummary {
            outcome: if diverged_at.is_some() {
                Outcome::Diverged
            } else {
                Outcome::Completed
            },
            behaviour: super::general::worst(&judged),
            channel_behaviour: (p > 1).then_some(judged),
            tail,
            steps: stats.rows,
            diverged_at,
            reason: end.reason.map(|s| s.reason()),
            rms_error: (stats.rows > 0)
                .then(|| PerChannel::of(stats.sum_sq.iter().map(|s| (s / rows).sqrt()).collect())),
            max_abs_error: (stats.rows > 0).then(|| PerChannel::of(stats.max_abs.clone())),
            theta_hat_final: last_theta,
            lyapunov_increases: end.monitor.then_some(stats.increases),
        },
        info: ChannelRunInfo {
            monitor: end.monitor,
            monitor_note: end.monitor_note,
        },
        windows: stats.windows,
    })
}

/// [`run_channels`] with no rows and no monitor, in `w` (a study point):
/// the statistics the study judges stay in `w` ([`ChannelWork::windows`],
/// [`ChannelWork::theta_hat_final`]); the same run bit for bit.
pub fn run_channels_point(s: &ChannelScenario, w: &mut ChannelWork) -> Result<ChannelPoint> {
    let end = run_in(s, &mut super::general::GeneralSummaryOnly, w)?;
    let max_abs_error = (w.stats.rows > 0)
        .then(|| w.stats.max_abs.iter().fold(0.0_f64, |m, &x| m.max(x)))
        .filter(|x| x.is_finite());
    Ok(ChannelPoint {
        diverged_at: end.diverged_at,
        max_abs_error,
    })
}

/// The loop of [`run_channels`] on the buffers of `w`.
fn run_in(s: &ChannelScenario, sink: &mut dyn GeneralSink, w: &mut ChannelWork) -> Result<Ended> {
    let c = &s.controller;
    let p = s.channels();
    let n = c.n;
    let lag = MAX_LAG + MAX_ORDER + 2;
    let ChannelWork {
        yh,
        uh,
        slots,
        ctl,
        input,
        flat,
        stats,
        pending,
        last_theta,
        theta: theta_buf,
        y_next,
    } = w;
    refill(yh, p, Ring::new(lag));
    refill(uh, p, Ring::new(lag));
    for (i, ch) in s.plant.iter().enumerate() {
        for (t, &y) in ch.initial.iter().enumerate() {
            yh[i].set(t as i64, y);
        }
    }
    refill(slots, s.sources.len().max(1), 0.0);
    core_controller(s, flat, ctl)?;
    let ctl: &mut Core = ctl.as_mut().expect("set up above");
    let input = reboxed(input, CoreInput::zeros());
    let (monitor, monitor_note) = if !sink.wants_monitor() {
        (None, None)
    } else {
        match monitor_for(s) {
            Ok(m) => (Some(m), None),
            Err(why) => (None, Some(why)),
        }
    };
    stats.rows = 0;
    stats.skip = 0;
    stats.increases = 0;
    refill(&mut stats.sum_sq, p, 0.0);
    refill(&mut stats.max_abs, p, 0.0);
    refill(&mut stats.windows, p, ErrorWindows::new(s.steps));
    pending.k = 0;
    refill(&mut pending.chans, p, ChannelValues::default());
    pending.theta_hat.clear();
    pending.theta_hat.extend_from_slice(&c.theta0);
    pending.v = None;
    let mut have_pending = false;
    let mut diverged_at: Option<u64> = None;
    let mut reason: Option<Stop> = None;
    last_theta.clear();
    last_theta.extend_from_slice(&c.theta0);
    refill(y_next, p, 0.0);
    let v_of = |ctl: &Core| -> Option<f64> {
        monitor.as_ref().and_then(|m| {
            let errs: Vec<&[f64]> = (0..p).map(|i| ctl.error_state(i)).collect();
            finite(Some(m.value(&errs, ctl.theta_hat())))
        })
    };
    for k in 0..s.steps {
        let ki = k as i64;
        for (slot, src) in slots.iter_mut().zip(&s.sources) {
            *slot = match *src {
                Source::Y(i, j) => yh[i].get(ki + j),
                Source::R(i, j) => s.reference[i].at(ki + j),
                Source::U(i, j) => uh[i].get(ki - j as i64),
            };
        }
        let sig = SlotSignals { slots, k: k as f64 };
        for i in 0..p {
            let ni = s.plant[i].order as i64;
            input.output[i] = yh[i].get(ki + ni - 1);
            input.target[i] = s.reference[i].at(ki + ni - 1);
            input.preview[i] = s.reference[i].at(ki + ni);
            input.known[i] = -c.known[i].eval(&sig);
            for j in 0..n {
                input.regressor[i][j] = -c.basis[i * n + j].eval(&sig);
            }
        }
        let u = ctl.step(input);
        let v_now = v_of(ctl);
        {
            let rep = ctl.report();
            if have_pending {
                let (e1, v) = (rep.e1, rep.v);
                emit(
                    pending,
                    e1.as_ref().map(|e| &e[..p]),
                    v.as_ref().map(|v| &v[..p]),
                    v_now,
                    s.every,
                    stats,
                    sink,
                );
                have_pending = false;
            }
        }
        let theta = ctl.theta_hat();
        if u[..p].iter().any(|x| !x.is_finite()) || theta.iter().any(|t| !t.is_finite()) {
            diverged_at = Some(k);
            reason = Some(if theta.iter().any(|t| !t.is_finite()) {
                Stop::Estimate(k)
            } else {
                Stop::Input(k)
            });
            break;
        }
        last_theta.copy_from_slice(theta);
        // The plant: y_i(k+n_i) = f0_i + theta^T phi_i + u_i + w_i, on the
        // same signals (the order of docs/theory.md's one-channel plant).
        for i in 0..p {
            let ch = &s.plant[i];
            let mut f = ch.known.eval(&sig);
            for (b, t) in ch.basis.iter().zip(&s.theta) {
                f += t * b.eval(&sig);
            }
            y_next[i] = f + u[i] + s.disturbance[i].at(k);
        }
        let rep = ctl.report();
        pending.k = k;
        for i in 0..p {
            let ch = &mut pending.chans[i];
            ch.xd = s.reference[i].at(ki);
            ch.y = yh[i].get(ki);
            ch.e = ch.y - ch.xd;
            ch.u = u[i];
            ch.u_ff = rep.u_ff[i];
            ch.u_fb = rep.u_fb[i];
            ch.u_ad = rep.u_ad[i];
        }
        pending.theta_hat.copy_from_slice(theta);
        pending.v = v_now;
        have_pending = true;
        let mut bad: Option<(usize, u64)> = None;
        for i in 0..p {
            let ni = s.plant[i].order as i64;
            uh[i].set(ki, u[i]);
            yh[i].set(ki + ni, y_next[i]);
            if !y_next[i].is_finite() || y_next[i].abs() > s.divergence_limit {
                let at = k + ni as u64;
                if bad.is_none_or(|(_, b)| at < b) {
                    bad = Some((i, at));
                }
            }
        }
        if let Some((i, at)) = bad {
            diverged_at = Some(at);
            reason = Some(Stop::output(i, y_next[i], s.divergence_limit));
            break;
        }
    }
    if have_pending {
        if diverged_at.is_none() {
            // The last row's update from the following sample, and V(K).
            let kk = s.steps as i64;
            let mut out = [0.0; MAX_CHANNELS];
            let mut tgt = [0.0; MAX_CHANNELS];
            for i in 0..p {
                let ni = s.plant[i].order as i64;
                out[i] = yh[i].get(kk + ni - 1);
                tgt[i] = s.reference[i].at(kk + ni - 1);
            }
            ctl.finish(&out[..p], &tgt[..p]);
            theta_buf.clear();
            theta_buf.extend_from_slice(ctl.theta_hat());
            let theta = &theta_buf[..];
            let v_next = monitor.as_ref().and_then(|m| {
                let errs: Vec<Vec<f64>> = (0..p)
                    .map(|i| {
                        let mut e = ctl.error_state(i).to_vec();
                        e.rotate_left(1);
                        let last = e.len() - 1;
                        e[last] = out[i] - tgt[i];
                        e
                    })
                    .collect();
                let refs: Vec<&[f64]> = errs.iter().map(|e| e.as_slice()).collect();
                finite(Some(m.value(&refs, theta)))
            });
            if theta.iter().all(|t| t.is_finite()) {
                last_theta.copy_from_slice(theta);
            }
            let rep = ctl.report();
            let (e1, v) = (rep.e1, rep.v);
            emit(
                pending,
                e1.as_ref().map(|e| &e[..p]),
                v.as_ref().map(|v| &v[..p]),
                v_next,
                s.every,
                stats,
                sink,
            );
        } else {
            emit(pending, None, None, None, s.every, stats, sink);
        }
    }
    Ok(Ended {
        diverged_at,
        reason,
        monitor: monitor.is_some(),
        monitor_note,
    })
}
