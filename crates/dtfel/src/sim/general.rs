//! Scenarios and runs of `discrete` and `continuous` plants under the
//! regressor-form controller (docs/plants.md):
//!
//! ```text
//! u(k) = kappa(k) + W(k) theta^(k) - u_fb(k) + u_ad(k),    u_fb,i(k) = K_i E_i(k),
//! E_i(k) = [e_i(k-m_i+1) .. e_i(k)],                        e_i = y_i - r_i,
//! ```
//!
//! `fel`: `theta^(k+1) = theta^(k) - Gamma W(k)^T u_fb(k)` (Kawato's rule: the
//! feedback command is the error signal of the feedforward model) and
//! `u_ad = alpha G u_fb` with `G = W Gamma W^T`; `inverse-model`: the same
//! update, `u_ad = 0`; `fixed`: no update. The laws that need the normal
//! form's one-step model error (`composite`, `oracle`, `normalized-gradient`,
//! `augmented-fel`) are refused for these plants.
//!
//! The controller is the core's regressor-form controller with
//! measured-output error states; nothing is allocated per step.

use super::Outcome;
use super::outcome::{Behaviour, ErrorWindows, OutcomeRules, assess};
use super::scenario::{CsvLoader, gamma_matrix};
use super::signal::{Disturbance, Reference};
use super::spec::{
    DisturbanceSpec, GainsLike, GainsSpec, GeneralScenarioSpec, IntegratorSpec, LawName, OneOrMany,
    PlantKindSpec, ReferenceSpec,
};
use crate::error::{Error, Result, check_finite};
use crate::plant::expr::{FUNCTIONS, split_index};
use crate::plant::general::{GeneralKind, GeneralPlant, GeneralPlantText, Integrator, check_name};
use crate::plant::{Expr, FnNames, Ring, SlotSignals, Var};
use nalgebra::DMatrix;
use serde::Serialize;

/// Most basis functions (columns of `W`) a regressor may have.
pub const MAX_REGRESSORS: usize = 64;
/// Most error taps per channel.
pub const MAX_TAPS: usize = 8;

/// The laws a regressor-form controller takes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RegressorLaw {
    /// `theta^ += -Gamma W^T u_fb`, `u_ad = alpha G u_fb`.
    Fel {
        /// `alpha`.
        alpha: f64,
    },
    /// `theta^ += -Gamma W^T u_fb`, `u_ad = 0`.
    InverseModel,
    /// No update.
    Fixed,
}

impl RegressorLaw {
    /// The name in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            RegressorLaw::Fel { .. } => "fel",
            RegressorLaw::InverseModel => "inverse-model",
            RegressorLaw::Fixed => "fixed",
        }
    }
}

/// A reference or disturbance of one channel: a signal of docs/scenario-format.md in `k`, or an
/// expression that may also name `t = k dt`.
#[derive(Debug, Clone)]
pub enum ChannelSignal {
    /// A reference of docs/scenario-format.md (an expression in `k` alone included).
    Std(Reference),
    /// A disturbance of docs/scenario-format.md.
    Dist(Disturbance),
    /// An expression in `k` and `t` (slot 0 is `t`).
    Timed(Expr, f64),
}

impl ChannelSignal {
    /// The value at step `k` (0 before `k = 0`).
    #[inline]
    pub fn at(&self, k: i64) -> f64 {
        if k < 0 {
            return 0.0;
        }
        match self {
            ChannelSignal::Std(r) => r.at(k),
            ChannelSignal::Dist(d) => d.at(k as u64),
            ChannelSignal::Timed(e, dt) => e.eval(&SlotSignals {
                slots: &[k as f64 * dt],
                k: k as f64,
            }),
        }
    }
}

/// Where a controller slot's value comes from at each step.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Source {
    /// `y_i[k-j]`.
    Y(usize, usize),
    /// `r_i[k+j]`.
    R(usize, i64),
    /// `u_i[k-j]`, `j >= 1`.
    U(usize, usize),
    /// A plant state at `k`.
    State(usize),
    /// `t = k dt`.
    T,
    /// `dt`.
    Dt,
    /// A `let` binding (evaluated in order).
    Let,
}

/// The regressor-form controller's configuration, validated.
#[derive(Debug, Clone)]
pub struct RegressorController {
    /// The law.
    pub law: RegressorLaw,
    /// `K_i` per channel, K1 on the oldest sample.
    pub gains: Vec<Vec<f64>>,
    /// `n_i` per channel.
    pub relative_degree: Vec<usize>,
    /// `Gamma`.
    pub gamma: DMatrix<f64>,
    /// `theta^(0)`.
    pub theta0: Vec<f64>,
    sources: Vec<Source>,
    lets: Vec<(usize, Expr)>,
    kappa: Vec<Expr>,
    /// Row-major `p x N`.
    regressor: Vec<Expr>,
    n: usize,
    /// Divide updates by `1 + trace G`.
    pub normalize: bool,
    /// sigma-modification.
    pub leakage: Option<f64>,
    /// Projection box.
    pub projection: Option<(Vec<f64>, Vec<f64>)>,
    /// Dead zone on `|u_fb|`.
    pub dead_zone: Option<f64>,
    /// Saturation of every `u_i`.
    pub u_limits: Option<(f64, f64)>,
}

impl RegressorController {
    /// Basis functions `N` (columns of `W`).
    pub fn basis_len(&self) -> usize {
        self.n
    }
}

/// A validated scenario with a `discrete` or `continuous` plant.
#[derive(Debug, Clone)]
pub struct GeneralScenario {
    /// Name.
    pub name: String,
    /// Samples.
    pub steps: u64,
    /// `|y_i|` above this is divergence.
    pub divergence_limit: f64,
    /// The plant.
    pub plant: GeneralPlant,
    /// `x(0)`.
    pub initial: Vec<f64>,
    /// References, one per channel.
    pub reference: Vec<ChannelSignal>,
    /// Input disturbances, one per channel.
    pub disturbance: Vec<ChannelSignal>,
    /// Disturbance windows (for figures), per channel.
    pub disturbance_windows: Vec<(u64, u64)>,
    /// The controller.
    pub controller: RegressorController,
    /// Write every N-th trace row.
    pub every: u64,
    /// Sample time, if the plant has one.
    pub dt: Option<f64>,
}

fn channel_reference(
    field: &str,
    r: &ReferenceSpec,
    dt: Option<f64>,
    load_csv: &CsvLoader<'_>,
) -> Result<ChannelSignal> {
    if let ReferenceSpec::Expr { expr } = r {
        return timed(&format!("{field}.expr"), expr, dt);
    }
    let one = super::scenario::reference_of(r, field, load_csv)?;
    one.validate(field)?;
    Ok(ChannelSignal::Std(one))
}

fn timed(field: &str, text: &str, dt: Option<f64>) -> Result<ChannelSignal> {
    let names = FnNames {
        resolve: |s: &str| match s {
            "k" => Some(Var::K),
            "t" if dt.is_some() => Some(Var::Slot(0)),
            _ => None,
        },
        allowed: format!(
            "k{}, pi, and the functions {}",
            if dt.is_some() { ", t" } else { "" },
            FUNCTIONS.join(" ")
        ),
    };
    Ok(ChannelSignal::Timed(
        Expr::compile_with(field, text, &names)?,
        dt.unwrap_or(0.0),
    ))
}

fn channel_disturbance(field: &str, d: &DisturbanceSpec, dt: Option<f64>) -> Result<ChannelSignal> {
    if let DisturbanceSpec::Expr { expr } = d {
        return timed(&format!("{field}.expr"), expr, dt);
    }
    let one = super::scenario::disturbance_of(d, field)?;
    one.validate(field)?;
    Ok(ChannelSignal::Dist(one))
}

/// A per-channel list, which must have `p` entries; `why` says what makes
/// the count `p` (the refusal's parenthesis).
pub(super) fn per_channel<T: Clone>(
    field: &str,
    v: &OneOrMany<T>,
    p: usize,
    why: &str,
) -> Result<Vec<T>> {
    let list = v.to_vec();
    if list.len() != p {
        return Err(Error::invalid(
            field,
            format!("{} given for {p} channels ({why})", list.len()),
        ));
    }
    Ok(list)
}

/// [`per_channel`]'s `why` for a plant that lists its inputs and outputs.
const ONE_PER_CHANNEL: &str = "one per channel";

impl GeneralScenario {
    /// Validates a scenario file's data (every field checked once, here).
    pub fn from_spec(spec: &GeneralScenarioSpec, load_csv: &CsvLoader<'_>) -> Result<Self> {
        let super::settings::RunSettings {
            name,
            divergence_limit,
            every,
            ..
        } = super::settings::run_settings(spec)?;
        let ps = &spec.plant;
        let dt = match ps.dt {
            None => None,
            Some(d) if d.is_finite() && d > 0.0 => Some(d),
            Some(d) => {
                return Err(Error::invalid(
                    "plant.dt",
                    format!("{d} must be a positive number"),
                ));
            }
        };
        let (kind, dynamics, field) = match ps.kind {
            PlantKindSpec::NormalForm => {
                return Err(Error::invalid(
                    "plant.kind",
                    "a normal-form plant takes order/known/basis/theta, not states",
                ));
            }
            PlantKindSpec::Discrete => {
                for (bad, present) in [
                    ("plant.rates", ps.rates.is_some()),
                    ("plant.mass", ps.mass.is_some()),
                    ("plant.integrator", ps.integrator.is_some()),
                ] {
                    if present {
                        return Err(Error::invalid(
                            bad,
                            "only continuous plants take it (a discrete plant gives next = [...])",
                        ));
                    }
                }
                let Some(next) = &ps.next else {
                    return Err(Error::invalid(
                        "plant.next",
                        "a discrete plant needs next = [x(k+1) per state]",
                    ));
                };
                (GeneralKind::Discrete { dt }, next, "plant.next")
            }
            PlantKindSpec::Continuous => {
                if ps.next.is_some() {
                    return Err(Error::invalid(
                        "plant.next",
                        "only discrete plants take it (a continuous plant gives rates = [...])",
                    ));
                }
                let Some(dt) = dt else {
                    return Err(Error::invalid(
                        "plant.dt",
                        "a continuous plant needs the sample time dt",
                    ));
                };
                let Some(rates) = &ps.rates else {
                    return Err(Error::invalid(
                        "plant.rates",
                        "a continuous plant needs rates = [F(x, u, t) per state]",
                    ));
                };
                let integrator = match &ps.integrator {
                    None => Integrator::Rk4 { substeps: 10 },
                    Some(IntegratorSpec::Rk4 { substeps }) => {
                        let s = substeps.unwrap_or(10);
                        if !(1..=100_000).contains(&s) {
                            return Err(Error::invalid(
                                "plant.integrator.substeps",
                                format!("{s} is outside 1..100000"),
                            ));
                        }
                        Integrator::Rk4 { substeps: s }
                    }
                    Some(IntegratorSpec::Dopri5 { rtol, atol }) => {
                        let rtol = rtol.unwrap_or(1e-9);
                        let atol = atol.unwrap_or(1e-12);
                        if !(1e-15..1.0).contains(&rtol) {
                            return Err(Error::invalid(
                                "plant.integrator.rtol",
                                format!("{rtol} is outside [1e-15, 1)"),
                            ));
                        }
                        if !(atol.is_finite() && atol > 0.0) {
                            return Err(Error::invalid(
                                "plant.integrator.atol",
                                format!("{atol} must be a positive number"),
                            ));
                        }
                        Integrator::Dopri5 { rtol, atol }
                    }
                };
                (
                    GeneralKind::Continuous { dt, integrator },
                    rates,
                    "plant.rates",
                )
            }
        };
        let params: Vec<(String, f64)> = ps.params.iter().map(|(k, v)| (k.clone(), *v)).collect();
        let plant = GeneralPlant::new(
            kind,
            &GeneralPlantText {
                states: &ps.states,
                inputs: &ps.inputs,
                outputs: &ps.outputs,
                params: &params,
                lets: &ps.lets,
                mass: ps.mass.as_deref(),
                dynamics,
                dynamics_field: field,
            },
        )?;
        let ns = ps.states.len();
        let p = plant.channels();
        let initial = match &ps.initial {
            None => vec![0.0; ns],
            Some(v) => {
                if v.len() != ns {
                    return Err(Error::invalid(
                        "plant.initial",
                        format!("has {} values for {ns} states", v.len()),
                    ));
                }
                check_finite("plant.initial", v)?;
                v.clone()
            }
        };
        let reference = match &spec.reference {
            None => (0..p)
                .map(|_| ChannelSignal::Std(Reference::Constant { value: 0.0 }))
                .collect(),
            Some(r) => per_channel("reference", r, p, ONE_PER_CHANNEL)?
                .iter()
                .enumerate()
                .map(|(i, r)| channel_reference(&chan_field("reference", i, p), r, dt, load_csv))
                .collect::<Result<Vec<_>>>()?,
        };
        let (disturbance, disturbance_windows) = match &spec.disturbance {
            None => (
                (0..p)
                    .map(|_| ChannelSignal::Dist(Disturbance::None))
                    .collect(),
                Vec::new(),
            ),
            Some(d) => {
                let list = per_channel("disturbance", d, p, ONE_PER_CHANNEL)?;
                let sigs = list
                    .iter()
                    .enumerate()
                    .map(|(i, d)| channel_disturbance(&chan_field("disturbance", i, p), d, dt))
                    .collect::<Result<Vec<_>>>()?;
                let windows = sigs
                    .iter()
                    .flat_map(|s| match s {
                        ChannelSignal::Dist(d) => d.windows(spec.steps),
                        _ => Vec::new(),
                    })
                    .collect();
                (sigs, windows)
            }
        };
        let controller = regressor_controller(spec, &plant, dt)?;
        // Reference and disturbance values must be finite wherever they are read.
        let preview = *controller.relative_degree.iter().max().unwrap_or(&0) as i64;
        for (i, r) in reference.iter().enumerate() {
            let f = chan_field("reference", i, p);
            for k in 0..spec.steps as i64 + preview + 1 {
                let v = r.at(k);
                if !v.is_finite() {
                    return Err(Error::invalid(
                        f,
                        format!(
                            "evaluates to {v} at k = {k} (it must be a finite number at every step)"
                        ),
                    ));
                }
            }
        }
        for (i, d) in disturbance.iter().enumerate() {
            let f = chan_field("disturbance", i, p);
            for k in 0..spec.steps as i64 {
                let v = d.at(k);
                if !v.is_finite() {
                    return Err(Error::invalid(
                        f,
                        format!(
                            "evaluates to {v} at k = {k} (it must be a finite number at every step)"
                        ),
                    ));
                }
            }
        }
        Ok(Self {
            name,
            steps: spec.steps,
            divergence_limit,
            plant,
            initial,
            reference,
            disturbance,
            disturbance_windows,
            controller,
            every,
            dt,
        })
    }

    /// Channels `p`.
    pub fn channels(&self) -> usize {
        self.plant.channels()
    }

    /// The trace's column names (docs/plants.md): the normal form's for one channel,
    /// per-channel names for several, then `theta_hat_1..N`, `V`, `dV`, and
    /// `state_NAME` per state.
    pub fn columns(&self) -> Vec<String> {
        channel_columns(self.channels(), self.controller.n, self.plant.states())
    }
}

/// The trace columns of a run with `p` channels and `n` estimates
/// (docs/scenario-format.md, "Channels"): `k`, the one-channel names when
/// `p = 1` or per channel `xd_i,y_i,e_i,u_i,u_ff_i,u_fb_i,u_ad_i,e1_i,v_i`,
/// then `theta_hat_1..N`, `V`, `dV`, and `state_NAME` per plant state.
pub fn channel_columns(p: usize, n: usize, states: &[String]) -> Vec<String> {
    let mut c = vec!["k".to_string()];
    let names = ["xd", "y", "e", "u", "u_ff", "u_fb", "u_ad", "e1", "v"];
    if p == 1 {
        c.extend(names.iter().map(|s| s.to_string()));
    } else {
        for i in 1..=p {
            c.extend(names.iter().map(|s| format!("{s}_{i}")));
        }
    }
    for i in 1..=n {
        c.push(format!("theta_hat_{i}"));
    }
    c.push("V".into());
    c.push("dV".into());
    for s in states {
        c.push(format!("state_{s}"));
    }
    c
}

/// The label of a run of several channels: the worst channel's (diverged,
/// then undefined, growing, bounded, converged).
pub fn worst(labels: &[Behaviour]) -> Behaviour {
    let rank = |b: &Behaviour| match b {
        Behaviour::Converged => 0,
        Behaviour::Bounded => 1,
        Behaviour::Growing => 2,
        Behaviour::Undefined => 3,
        Behaviour::Diverged => 4,
    };
    labels
        .iter()
        .copied()
        .max_by_key(rank)
        .unwrap_or(Behaviour::Undefined)
}

/// The field of channel `i` (0-based) of `p`: `base` itself for one
/// channel, else `base[i]`: a TOML path, whose list entries count from 0 as in
/// a study's FIELD (the prose says "channel i + 1", as `y_1` is the first).
pub(super) fn chan_field(base: &str, i: usize, p: usize) -> String {
    if p == 1 {
        base.to_string()
    } else {
        format!("{base}[{i}]")
    }
}

fn regressor_controller(
    spec: &GeneralScenarioSpec,
    plant: &GeneralPlant,
    dt: Option<f64>,
) -> Result<RegressorController> {
    let c = &spec.controller;
    let p = plant.channels();
    let law = match c.law {
        LawName::Fel => RegressorLaw::Fel {
            alpha: c.alpha.unwrap_or(-1.0),
        },
        LawName::InverseModel => RegressorLaw::InverseModel,
        LawName::Fixed => RegressorLaw::Fixed,
        other => {
            return Err(Error::invalid(
                "controller.law",
                format!(
                    "{} needs the normal form's one-step model error; a {} plant takes fel, inverse-model or fixed",
                    other.as_str(),
                    match plant.kind() {
                        GeneralKind::Discrete { .. } => "discrete",
                        GeneralKind::Continuous { .. } => "continuous",
                    }
                ),
            ));
        }
    };
    if let Some(a) = c.alpha {
        if !matches!(law, RegressorLaw::Fel { .. }) {
            return Err(Error::invalid(
                "controller.alpha",
                "only the fel law takes alpha",
            ));
        }
        check_finite("controller.alpha", &[a])?;
    }
    let relative_degree = per_channel(
        "controller.relative_degree",
        &c.relative_degree,
        p,
        ONE_PER_CHANNEL,
    )?;
    for (i, &n) in relative_degree.iter().enumerate() {
        if !(1..=16).contains(&n) {
            return Err(Error::invalid(
                chan_field("controller.relative_degree", i, p),
                format!("{n} is outside 1..16"),
            ));
        }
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
            if rows.len() != p {
                return Err(Error::invalid(
                    "controller.gains",
                    format!(
                        "{} gain lists for {p} channels: every channel needs its gains",
                        rows.len()
                    ),
                ));
            }
            rows.clone()
        }
    };
    for (i, g) in gains.iter().enumerate() {
        let f = chan_field("controller.gains", i, p);
        if g.is_empty() || g.len() > MAX_TAPS {
            return Err(Error::invalid(
                f,
                format!("{} gains: between 1 and {MAX_TAPS}", g.len()),
            ));
        }
        check_finite(&f, g)?;
    }
    let learns = !matches!(law, RegressorLaw::Fixed);
    if learns && gains.iter().all(|g| g.iter().all(|&k| k == 0.0)) {
        return Err(Error::invalid(
            "controller.gains",
            format!(
                "all zero: the {} law learns only from the feedback command u_fb, which is then always 0",
                law.name()
            ),
        ));
    }
    // Names a controller expression may use.
    let inverse = matches!(law, RegressorLaw::InverseModel);
    let states = plant.states().to_vec();
    let params: Vec<String> = plant.params().iter().map(|(n, _)| n.clone()).collect();
    let mut let_names: Vec<String> = Vec::new();
    for (i, (n, _)) in c.lets.iter().enumerate() {
        let f = format!("controller.let[{i}]");
        check_name(&f, n)?;
        if states.contains(n) || let_names.contains(n) || plant.inputs().contains(n) {
            return Err(Error::invalid(f, format!("'{n}' is already a name")));
        }
        let_names.push(n.clone());
    }
    let sources = std::cell::RefCell::new(Vec::<Source>::new());
    let slot_of = |src: Source| -> Var {
        let mut s = sources.borrow_mut();
        let i = match s.iter().position(|x| *x == src && src != Source::Let) {
            Some(i) => i,
            None => {
                s.push(src);
                s.len() - 1
            }
        };
        Var::Slot(i as u16)
    };
    let let_slots = std::cell::RefCell::new(Vec::<(String, usize)>::new());
    let resolve = |s: &str| -> Option<Var> {
        match s {
            "k" => return Some(Var::K),
            "t" if dt.is_some() => return Some(slot_of(Source::T)),
            "dt" if dt.is_some() => return Some(slot_of(Source::Dt)),
            _ => {}
        }
        if let Some((_, i)) = let_slots.borrow().iter().find(|(n, _)| n == s) {
            return Some(Var::Slot(*i as u16));
        }
        if let Some((base, j)) = split_index(s) {
            let (sig, ch) = base.split_at(1);
            let ch: usize = ch.parse().ok()?;
            if ch == 0 || ch > p || ch.to_string() != base[1..] {
                return None;
            }
            let i = ch - 1;
            return match sig {
                "y" if !inverse && (-64..=0).contains(&j) => {
                    Some(slot_of(Source::Y(i, (-j) as usize)))
                }
                "r" if j <= relative_degree[i] as i64 && j >= -64 => Some(slot_of(Source::R(i, j))),
                "u" if (-64..=-1).contains(&j) => Some(slot_of(Source::U(i, (-j) as usize))),
                _ => None,
            };
        }
        if !inverse {
            if let Some(i) = states.iter().position(|n| n == s) {
                return Some(slot_of(Source::State(i)));
            }
        }
        None
    };
    let allowed = format!(
        "{}r_i[k+j] (j <= n_i), u_i[k-j] (j >= 1), {}k{}, earlier let names, pi, and the functions {}",
        if inverse { "" } else { "y_i[k-j] (j >= 0), " },
        if inverse {
            String::new()
        } else {
            format!("the states ({}), ", states.join(", "))
        },
        if dt.is_some() { ", t, dt" } else { "" },
        FUNCTIONS.join(" ")
    );
    let compile = |field: &str, text: &str| -> Result<Expr> {
        Expr::compile_with(
            field,
            text,
            &FnNames {
                resolve: &resolve,
                allowed: allowed.clone(),
            },
        )
        .map_err(|e| match e {
            // A plant parameter is the one name users most often try: say why.
            Error::Invalid { field, reason }
                if params
                    .iter()
                    .any(|n| reason.contains(&format!("unknown name '{n}'"))) =>
            {
                Error::Invalid {
                    field,
                    reason: format!("{reason}; the controller does not know the plant's params"),
                }
            }
            other => other,
        })
    };
    let mut lets = Vec::new();
    for (i, (n, text)) in c.lets.iter().enumerate() {
        let e = compile(&format!("controller.let[{i}]"), text)?;
        let slot = match slot_of(Source::Let) {
            Var::Slot(s) => s as usize,
            _ => unreachable!("slot_of returns a slot"),
        };
        let_slots.borrow_mut().push((n.clone(), slot));
        lets.push((slot, e));
    }
    let kappa = match &c.feedforward {
        None => (0..p)
            .map(|_| Expr::compile("controller.feedforward", "0", 0))
            .collect::<Result<Vec<_>>>()?,
        Some(f) => per_channel("controller.feedforward", f, p, ONE_PER_CHANNEL)?
            .iter()
            .enumerate()
            .map(|(i, t)| compile(&chan_field("controller.feedforward", i, p), t))
            .collect::<Result<Vec<_>>>()?,
    };
    let rows: Vec<Vec<String>> = match (&c.regressor, p) {
        (None, _) => vec![Vec::new(); p],
        (Some(GainsLike::Row(r)), 1) => vec![r.clone()],
        (Some(GainsLike::Row(_)), _) => {
            return Err(Error::invalid(
                "controller.regressor",
                format!("one row for {p} channels: give one row of N expressions per channel"),
            ));
        }
        (Some(GainsLike::Rows(r)), _) => {
            if r.len() != p {
                return Err(Error::invalid(
                    "controller.regressor",
                    format!("{} rows for {p} channels (one row per channel)", r.len()),
                ));
            }
            r.clone()
        }
    };
    let n = rows[0].len();
    if rows.iter().any(|r| r.len() != n) {
        return Err(Error::invalid(
            "controller.regressor",
            "every row must have the same number N of expressions",
        ));
    }
    if n > MAX_REGRESSORS {
        return Err(Error::invalid(
            "controller.regressor",
            format!("{n} columns: at most {MAX_REGRESSORS}"),
        ));
    }
    if n == 0 && learns {
        return Err(Error::invalid(
            "controller.regressor",
            format!(
                "the {} law needs a regressor W (N >= 1 columns)",
                law.name()
            ),
        ));
    }
    let mut regressor = Vec::with_capacity(p * n);
    for (i, r) in rows.iter().enumerate() {
        for (j, t) in r.iter().enumerate() {
            let f = if p == 1 {
                format!("controller.regressor[{j}]")
            } else {
                format!("controller.regressor[{i}][{j}]")
            };
            regressor.push(compile(&f, t)?);
        }
    }
    let gamma = gamma_matrix(c.gamma.as_ref(), n)?;
    let theta0 = match &c.theta0 {
        None => vec![0.0; n],
        Some(t) => {
            if t.len() != n {
                return Err(Error::invalid(
                    "controller.theta0",
                    format!("has {} values for {n} regressor columns", t.len()),
                ));
            }
            check_finite("controller.theta0", t)?;
            t.clone()
        }
    };
    let safeguards = super::scenario::safeguards_of(
        c.leakage,
        c.dead_zone,
        c.projection.as_ref(),
        c.u_limits.as_deref(),
        &theta0,
    )?;
    Ok(RegressorController {
        law,
        gains,
        relative_degree,
        gamma,
        theta0,
        sources: sources.into_inner(),
        lets,
        kappa,
        regressor,
        n,
        normalize: c.normalize.unwrap_or(false),
        leakage: safeguards.leakage,
        projection: safeguards.projection,
        dead_zone: safeguards.dead_zone,
        u_limits: safeguards.u_limits,
    })
}

/// One channel's values in a trace row.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ChannelValues {
    /// `r_i(k)`.
    pub xd: f64,
    /// `y_i(k)`.
    pub y: f64,
    /// `e_i(k)`.
    pub e: f64,
    /// `u_i(k)` as applied (before the disturbance).
    pub u: f64,
    /// `kappa_i + W_i theta^`.
    pub u_ff: f64,
    /// `K_i E_i`.
    pub u_fb: f64,
    /// `u_ad,i`.
    pub u_ad: f64,
    /// `e1_i` of the update `theta^(k) -> theta^(k+1)` (normal-form channels;
    /// None where the law has none, and for discrete and continuous plants).
    pub e1: Option<f64>,
    /// `v_i(k)`, the one-step model error (normal-form channels only).
    pub v: Option<f64>,
}

/// One row of a general plant's trace.
#[derive(Debug, Clone, Copy)]
pub struct GeneralRow<'a> {
    /// Step.
    pub k: u64,
    /// Per channel.
    pub channels: &'a [ChannelValues],
    /// `theta^(k)`.
    pub theta_hat: &'a [f64],
    /// The plant's state at `k` (empty for normal-form channels).
    pub states: &'a [f64],
    /// `V(k)` of the Lyapunov monitor (normal-form channels with a monitor).
    pub lyapunov: Option<f64>,
    /// `dV(k) = V(k+1) - V(k)`.
    pub lyapunov_change: Option<f64>,
}

impl GeneralRow<'_> {
    /// The row's values in the order of [`channel_columns`] after `k` (None
    /// for an empty cell: `e1`, `v`, `V`, `dV` are not defined for discrete
    /// and continuous plants).
    pub fn for_each_value(&self, mut f: impl FnMut(Option<f64>)) {
        for c in self.channels {
            for v in [c.xd, c.y, c.e, c.u, c.u_ff, c.u_fb, c.u_ad] {
                f(Some(v));
            }
            f(c.e1);
            f(c.v);
        }
        for &t in self.theta_hat {
            f(Some(t));
        }
        f(self.lyapunov);
        f(self.lyapunov_change);
        for &x in self.states {
            f(Some(x));
        }
    }
}

/// Receives general trace rows.
pub trait GeneralSink {
    /// One row.
    fn record(&mut self, row: &GeneralRow<'_>);
    /// Whether the run should keep the Lyapunov monitor of normal-form
    /// channels (`V`, `dV` and the summary's `lyapunov_increases`). Its
    /// set-up is a KYP analysis per channel, dearer than a short run: a
    /// caller that writes none of them says no, and the run skips it (every
    /// other output is the same). Discrete and continuous plants have none.
    fn wants_monitor(&self) -> bool {
        true
    }
}

/// A sink that drops every row and asks for no Lyapunov monitor: the run
/// keeps only its summary, with `lyapunov_increases` None (sweep and study
/// points, which write neither `V` nor the increases).
pub struct GeneralSummaryOnly;

impl GeneralSink for GeneralSummaryOnly {
    fn record(&mut self, _row: &GeneralRow<'_>) {}
    fn wants_monitor(&self) -> bool {
        false
    }
}

/// An owned general row: `(k, channels, theta_hat, states)`.
pub type OwnedGeneralRow = (u64, Vec<ChannelValues>, Vec<f64>, Vec<f64>);

/// A sink that keeps owned rows.
#[derive(Debug, Default, Clone)]
pub struct GeneralVecTrace(pub Vec<OwnedGeneralRow>);

impl GeneralSink for GeneralVecTrace {
    fn record(&mut self, r: &GeneralRow<'_>) {
        self.0.push((
            r.k,
            r.channels.to_vec(),
            r.theta_hat.to_vec(),
            r.states.to_vec(),
        ));
    }
}

/// A sink that drops rows.
pub struct NoGeneralTrace;

impl GeneralSink for NoGeneralTrace {
    fn record(&mut self, _row: &GeneralRow<'_>) {}
}

/// A number per channel (a bare number for one channel, as for the normal form).
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum PerChannel {
    /// One channel.
    One(f64),
    /// Several.
    Many(Vec<f64>),
}

impl PerChannel {
    /// One number for one channel, else the list.
    pub fn of(v: Vec<f64>) -> Self {
        if v.len() == 1 {
            PerChannel::One(v[0])
        } else {
            PerChannel::Many(v)
        }
    }

    /// As a list.
    pub fn to_vec(&self) -> Vec<f64> {
        match self {
            PerChannel::One(x) => vec![*x],
            PerChannel::Many(v) => v.clone(),
        }
    }
}

/// The one-channel summary's `tail_rms_error` and `growth_rate` (see
/// [`Assessment`](super::Assessment), whose fields they are).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TailStatistics {
    /// RMS error over the last quarter of the steps (None if the run diverged before it).
    pub tail_rms_error: Option<f64>,
    /// `ln(tail / previous) / w` per step between the last two quarters.
    pub growth_rate: Option<f64>,
}

/// The summary of a general plant's run (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GeneralSummary {
    /// `completed` or `diverged`.
    pub outcome: Outcome,
    /// What the error did, by the outcome rules of docs/scenario-format.md
    /// applied to each channel (its error and its reference scale); with
    /// several channels, the worst channel's label ([`worst`]).
    pub behaviour: Behaviour,
    /// Each channel's label (`p > 1` only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub channel_behaviour: Option<Vec<Behaviour>>,
    /// The error statistics the label was judged on, for a one-channel
    /// normal-form run (`order = [n]`, or a file with more basis functions
    /// than the one-channel loop takes): its summary then has every key of
    /// the one-channel loop's [`Summary`](super::Summary), by the same rules.
    #[serde(flatten)]
    pub tail: Option<TailStatistics>,
    /// Trace rows.
    pub steps: u64,
    /// The sample at which the run diverged.
    pub diverged_at: Option<u64>,
    /// Why it diverged.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// `sqrt(mean e_i^2)` per channel, over the steps before a divergence
    /// (None, `null` in summary.json, when there is none: a run that
    /// diverged at its first step has no error to report, not an error of 0).
    pub rms_error: Option<PerChannel>,
    /// `max |e_i|` per channel (None as `rms_error`).
    pub max_abs_error: Option<PerChannel>,
    /// The last `theta^`.
    pub theta_hat_final: Vec<f64>,
    /// How many steps had `dV > 1e-12 max(1, V)` (null without a monitor:
    /// always for discrete and continuous plants).
    pub lyapunov_increases: Option<u64>,
}

/// A finished general run.
#[derive(Debug, Clone, PartialEq)]
pub struct GeneralRun {
    /// The summary.
    pub summary: GeneralSummary,
    /// Right-hand-side evaluations of a continuous plant.
    pub evaluations: u64,
}

/// The core's regressor-form controller at the simulator's capacity.
type Core = dtfel_core::RegressorController<
    { crate::plant::general::MAX_CHANNELS },
    MAX_TAPS,
    MAX_REGRESSORS,
>;
type CoreInput =
    dtfel_core::RegressorInput<{ crate::plant::general::MAX_CHANNELS }, MAX_REGRESSORS>;

/// The core controller for a validated configuration (measured-output error states).
/// The core controller of `c` into `slot` (the box of an earlier run of
/// the worker reused); `flat` is scratch for `Gamma`'s entries.
fn core_controller(
    c: &RegressorController,
    flat: &mut Vec<f64>,
    slot: &mut Option<Box<Core>>,
) -> Result<()> {
    use dtfel_core::nalgebra::SVector;
    use dtfel_core::{ErrorStructure, RegressorGain, RegressorLaw as CoreLaw, Safeguards};
    let internal = |e: dtfel_core::CoreError| Error::invalid("controller", e.to_string());
    let n = c.n;
    flat.clear();
    flat.extend((0..n * n).map(|i| c.gamma[(i / n, i % n)]));
    let gamma = RegressorGain::<MAX_REGRESSORS>::full(n, flat).map_err(internal)?;
    let law = match c.law {
        RegressorLaw::Fel { alpha } => CoreLaw::Fel { alpha },
        RegressorLaw::InverseModel => CoreLaw::InverseModel,
        RegressorLaw::Fixed => CoreLaw::Fixed,
    };
    const P: usize = crate::plant::general::MAX_CHANNELS;
    let mut gains: [&[f64]; P] = [&[]; P];
    for (g, k) in gains.iter_mut().zip(&c.gains) {
        *g = k.as_slice();
    }
    let gains = &gains[..c.gains.len().min(P)];
    let mut sg = Safeguards::<MAX_REGRESSORS>::new().with_normalization(c.normalize);
    if let Some(sigma) = c.leakage {
        sg = sg.with_leakage(sigma).map_err(internal)?;
    }
    if let Some((lo, hi)) = &c.projection {
        let pad = |v: &[f64], fill: f64| {
            SVector::<f64, MAX_REGRESSORS>::from_fn(|i, _| v.get(i).copied().unwrap_or(fill))
        };
        sg = sg
            .with_projection(pad(lo, f64::NEG_INFINITY), pad(hi, f64::INFINITY))
            .map_err(internal)?;
    }
    if let Some(dz) = c.dead_zone {
        sg = sg.with_dead_zone(dz).map_err(internal)?;
    }
    if let Some((lo, hi)) = c.u_limits {
        sg = sg.with_saturation(lo, hi).map_err(internal)?;
    }
    let ctl = Core::new(ErrorStructure::MeasuredOutput, gains, gamma, law)
        .map_err(internal)?
        .with_theta0(&c.theta0)
        .map_err(internal)?
        .with_safeguards(sg)
        .map_err(internal)?;
    match slot {
        Some(b) => **b = ctl,
        None => *slot = Some(Box::new(ctl)),
    }
    Ok(())
}

/// A general run's buffers (the plant's scratch, states, rings, slots, the
/// core controller, the statistics), kept by a study's worker from one
/// point to the next so that a point's run takes nothing from the heap;
/// each run sets them up as a fresh run would.
#[derive(Default)]
pub struct GeneralWork {
    plant: Option<crate::plant::general::PlantWork>,
    x: Vec<f64>,
    y: Vec<f64>,
    yh: Vec<Ring>,
    uh: Vec<Ring>,
    slots: Vec<f64>,
    ctl: Option<Box<Core>>,
    input: Option<Box<CoreInput>>,
    flat: Vec<f64>,
    chans: Vec<ChannelValues>,
    u_in: Vec<f64>,
    sum_sq: Vec<f64>,
    max_abs: Vec<f64>,
    windows: Vec<ErrorWindows>,
    last_theta: Vec<f64>,
    rows: u64,
}

impl std::fmt::Debug for GeneralWork {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GeneralWork").finish_non_exhaustive()
    }
}

impl GeneralWork {
    /// The last run's final estimate `theta^`.
    pub fn theta_hat_final(&self) -> &[f64] {
        &self.last_theta
    }

    /// `max |e|` over every channel of the last run, if some row was
    /// written and it is finite.
    pub fn max_abs_error(&self) -> Option<f64> {
        (self.rows > 0)
            .then(|| self.max_abs.iter().fold(0.0_f64, |m, &x| m.max(x)))
            .filter(|x| x.is_finite())
    }
}

/// Why a run stopped before its last step, written out as `summary.json`'s
/// `reason` only where a summary is made (a study point keeps no reason,
/// and formats none).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Stop {
    /// A non-finite estimate `theta^` at step `k`.
    Estimate(u64),
    /// A non-finite input `u` at step `k`.
    Input(u64),
    /// The integrator (or the discrete map) failed.
    Plant(crate::plant::ode::OdeFailure),
    /// `|y_i|` (0-based `channel`) beyond the divergence limit.
    Limit { channel: usize, y: f64, limit: f64 },
    /// `y_i` not finite.
    NotFinite { channel: usize },
}

impl Stop {
    /// The one-line reason.
    pub(crate) fn reason(&self) -> String {
        match *self {
            Stop::Estimate(k) => format!("non-finite estimate theta^ at k = {k}"),
            Stop::Input(k) => format!("non-finite input u at k = {k}"),
            Stop::Plant(f) => f.reason(),
            Stop::Limit { channel, y, limit } => format!(
                "|y_{}| = {:e} is beyond the divergence limit {:e}",
                channel + 1,
                y,
                limit
            ),
            Stop::NotFinite { channel } => format!("output y_{} is not finite", channel + 1),
        }
    }

    /// The stop for output `y` of channel `channel` (0-based), which is not
    /// finite or beyond `limit`.
    pub(crate) fn output(channel: usize, y: f64, limit: f64) -> Stop {
        if y.is_finite() {
            Stop::Limit {
                channel,
                y: y.abs(),
                limit,
            }
        } else {
            Stop::NotFinite { channel }
        }
    }
}

/// Sets `v` to `len` copies of `x`, keeping its allocation.
pub(crate) fn refill<T: Clone>(v: &mut Vec<T>, len: usize, x: T) {
    v.clear();
    v.resize(len, x);
}

/// The value boxed in `slot`, set to `x`: boxed at a run's first set-up, the
/// box reused by every later one (a worker's runs allocate it once).
pub(crate) fn reboxed<T>(slot: &mut Option<Box<T>>, x: T) -> &mut T {
    match slot {
        Some(b) => **b = x,
        None => *slot = Some(Box::new(x)),
    }
    slot.as_deref_mut().expect("set just above")
}

/// Runs a general scenario, sending every `every`-th row to `sink`.
///
/// The controller is the core's [`RegressorController`](dtfel_core::RegressorController)
/// with measured-output error states; this loop evaluates `kappa` and `W`,
/// moves the plant and keeps the trace.
pub fn run_general(s: &GeneralScenario, sink: &mut dyn GeneralSink) -> Result<GeneralRun> {
    let mut w = GeneralWork::default();
    let (diverged_at, stop) = run_general_in(s, sink, &mut w)?;
    let reason = stop.map(|s| s.reason());
    let p = s.channels();
    let GeneralWork {
        plant,
        sum_sq,
        max_abs,
        windows,
        last_theta,
        rows,
        ..
    } = w;
    let evaluations = plant.as_ref().map_or(0, |w| w.evaluations());
    let r = rows.max(1) as f64;
    let judged: Vec<Behaviour> = windows
        .iter()
        .map(|w| assess(w, diverged_at, &OutcomeRules::default()).behaviour)
        .collect();
    Ok(GeneralRun {
        summary: GeneralSummary {
            outcome: if diverged_at.is_some() {
                Outcome::Diverged
            } else {
                Outcome::Completed
            },
            behaviour: worst(&judged),
            channel_behaviour: (p > 1).then_some(judged),
            tail: None,
            steps: rows,
            diverged_at,
            reason,
            rms_error: (rows > 0)
                .then(|| PerChannel::of(sum_sq.iter().map(|s| (s / r).sqrt()).collect())),
            max_abs_error: (rows > 0).then(|| PerChannel::of(max_abs)),
            theta_hat_final: last_theta,
            lyapunov_increases: None,
        },
        evaluations,
    })
}

/// [`run_general`]'s loop on the buffers of `w` (the statistics stay in
/// `w`): where it diverged and why. The same run bit for bit.
pub(crate) fn run_general_in(
    s: &GeneralScenario,
    sink: &mut dyn GeneralSink,
    w: &mut GeneralWork,
) -> Result<(Option<u64>, Option<Stop>)> {
    let c = &s.controller;
    let p = s.channels();
    let n = c.n;
    let dt = s.dt.unwrap_or(0.0);
    let GeneralWork {
        plant,
        x,
        y,
        yh,
        uh,
        slots,
        ctl,
        input,
        flat,
        chans,
        u_in,
        sum_sq,
        max_abs,
        windows,
        last_theta,
        rows: rows_out,
    } = w;
    match plant {
        Some(pw) => s.plant.reset_work(pw),
        None => *plant = Some(s.plant.work()),
    }
    let work = plant.as_mut().expect("set up above");
    x.clear();
    x.extend_from_slice(&s.initial);
    refill(y, p, 0.0);
    let lag = 66;
    refill(yh, p, Ring::new(lag));
    refill(uh, p, Ring::new(lag));
    refill(slots, c.sources.len().max(1), 0.0);
    core_controller(c, flat, ctl)?;
    let ctl: &mut Core = ctl.as_mut().expect("set up above");
    let input = reboxed(input, CoreInput::zeros());
    refill(chans, p, ChannelValues::default());
    refill(u_in, p, 0.0);
    refill(sum_sq, p, 0.0);
    refill(max_abs, p, 0.0);
    refill(windows, p, ErrorWindows::new(s.steps));
    let mut rows = 0u64;
    let mut skip = 0u64;
    let mut diverged_at = None;
    let mut reason = None;
    last_theta.clear();
    last_theta.extend_from_slice(&c.theta0);
    s.plant.outputs(work, 0, 0.0, x, y);
    for k in 0..s.steps {
        let ki = k as i64;
        let t = k as f64 * dt;
        for i in 0..p {
            yh[i].set(ki, y[i]);
            let r = s.reference[i].at(ki);
            input.output[i] = y[i];
            input.target[i] = r;
            chans[i].xd = r;
            chans[i].y = y[i];
            chans[i].e = y[i] - r;
        }
        // The controller's named values at k.
        for (slot, src) in slots.iter_mut().zip(&c.sources) {
            *slot = match *src {
                Source::Y(i, j) => yh[i].get(ki - j as i64),
                Source::R(i, j) => s.reference[i].at(ki + j),
                Source::U(i, j) => uh[i].get(ki - j as i64),
                Source::State(i) => x[i],
                Source::T => t,
                Source::Dt => dt,
                Source::Let => *slot,
            };
        }
        for (slot, e) in &c.lets {
            let v = e.eval(&SlotSignals { slots, k: k as f64 });
            slots[*slot] = v;
        }
        let sig = SlotSignals { slots, k: k as f64 };
        for i in 0..p {
            input.known[i] = c.kappa[i].eval(&sig);
            for j in 0..n {
                input.regressor[i][j] = c.regressor[i * n + j].eval(&sig);
            }
        }
        let u = ctl.step(input);
        let rep = ctl.report();
        let mut finite = true;
        for i in 0..p {
            chans[i].u = u[i];
            chans[i].u_ff = rep.u_ff[i];
            chans[i].u_fb = rep.u_fb[i];
            chans[i].u_ad = rep.u_ad[i];
            finite &= u[i].is_finite();
            sum_sq[i] += chans[i].e * chans[i].e;
            max_abs[i] = max_abs[i].max(chans[i].e.abs());
            windows[i].push(k, chans[i].e, chans[i].xd);
        }
        let theta = ctl.theta_hat();
        if theta.iter().any(|v| !v.is_finite()) {
            diverged_at = Some(k);
            reason = Some(Stop::Estimate(k));
            break;
        }
        last_theta.copy_from_slice(theta);
        // The row of step k (theta^(k)).
        rows += 1;
        if skip > 0 {
            skip -= 1;
        } else {
            skip = s.every - 1;
            sink.record(&GeneralRow {
                k,
                channels: chans,
                theta_hat: theta,
                states: x,
                lyapunov: None,
                lyapunov_change: None,
            });
        }
        if !finite {
            diverged_at = Some(k);
            reason = Some(Stop::Input(k));
            break;
        }
        for i in 0..p {
            uh[i].set(ki, u[i]);
            u_in[i] = u[i] + s.disturbance[i].at(ki);
        }
        if let Err(f) = s.plant.advance(work, k, x, u_in) {
            diverged_at = Some(k + 1);
            reason = Some(Stop::Plant(f));
            break;
        }
        s.plant.outputs(work, k + 1, (k + 1) as f64 * dt, x, y);
        if let Some(i) = (0..p).find(|&i| !y[i].is_finite() || y[i].abs() > s.divergence_limit) {
            diverged_at = Some(k + 1);
            reason = Some(Stop::output(i, y[i], s.divergence_limit));
            break;
        }
    }
    if diverged_at.is_none() {
        // The last step's update, from the following sample (theta_hat_final).
        let mut target = [0.0; crate::plant::general::MAX_CHANNELS];
        for (i, t) in target[..p].iter_mut().enumerate() {
            *t = s.reference[i].at(s.steps as i64);
        }
        ctl.finish(y, &target[..p]);
        if ctl.theta_hat().iter().all(|v| v.is_finite()) {
            last_theta.copy_from_slice(ctl.theta_hat());
        }
    }
    *rows_out = rows;
    Ok((diverged_at, reason))
}
