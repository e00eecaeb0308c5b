//! `discrete` and `continuous` plants (docs/plants.md): the paper's class
//! (2)–(3) as printed, `x(k+1) = F(x(k), u(k), k)`, `y = h(x)`, and a physical
//! plant under a computer, `M(x) dx/dt = F(x, u, t)`, `y = h(x)`, sampled
//! every `dt` with the input held constant in between (zero-order hold).
//!
//! States, inputs, parameters and `let` bindings are named; every expression
//! reads them from one slot table (states, inputs, parameters, lets, then
//! `t`), so a model reads like its equations and evaluates without
//! allocating.

use super::expr::{Expr, FUNCTIONS, FnNames, SlotSignals, Var};
use super::ode::{self, OdeFailure, Workspace};
use super::tape::{REGISTERS, Registers, Tape, TapeBuilder};
use crate::error::{Error, Result, check_finite};

/// Most states a plant may have.
pub const MAX_STATES: usize = 32;
/// Most inputs (channels).
pub const MAX_CHANNELS: usize = 8;

/// Names no state, input, parameter or binding may take.
pub fn reserved(name: &str) -> bool {
    matches!(name, "k" | "t" | "dt" | "pi") || FUNCTIONS.contains(&name)
}

/// Checks that `name` is a plain identifier and not reserved.
pub fn check_name(field: &str, name: &str) -> Result<()> {
    let ok = name
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !ok {
        return Err(Error::invalid(
            field,
            format!("'{name}' is not a name (letters, digits and _, not starting with a digit)"),
        ));
    }
    if reserved(name) {
        return Err(Error::invalid(
            field,
            format!("'{name}' is reserved (k, t, dt, pi and the function names)"),
        ));
    }
    Ok(())
}

/// How a `continuous` plant is integrated over one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Classical Runge–Kutta, `substeps` fixed steps per sample.
    Rk4 {
        /// Steps per sample (default 10).
        substeps: u32,
    },
    /// Dormand–Prince 5(4), adaptive, steps ending on the sample instants.
    Dopri5 {
        /// Relative tolerance (default 1e-9).
        rtol: f64,
        /// Absolute tolerance (default 1e-12).
        atol: f64,
    },
}

/// The kind of a general plant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GeneralKind {
    /// `x(k+1) = F(x, u, k)`; `dt` optional (then `t = k dt` exists).
    Discrete {
        /// Sample time, if given.
        dt: Option<f64>,
    },
    /// `M(x) x' = F(x, u, t)` under a zero-order hold.
    Continuous {
        /// Sample time.
        dt: f64,
        /// The integrator.
        integrator: Integrator,
    },
}

/// The text of a general plant, as the scenario gives it.
#[derive(Debug, Clone, Default)]
pub struct GeneralPlantText<'a> {
    /// State names.
    pub states: &'a [String],
    /// Input names (`p`).
    pub inputs: &'a [String],
    /// Output expressions (`p`).
    pub outputs: &'a [String],
    /// Parameters (name, true value).
    pub params: &'a [(String, f64)],
    /// `let` bindings (name, expression), in order.
    pub lets: &'a [(String, String)],
    /// Mass matrix rows (continuous only).
    pub mass: Option<&'a [Vec<String>]>,
    /// `rates` (continuous) or `next` (discrete), one per state.
    pub dynamics: &'a [String],
    /// The field holding `dynamics` (`plant.rates` or `plant.next`).
    pub dynamics_field: &'static str,
}

/// A compiled `discrete` or `continuous` plant.
#[derive(Debug, Clone)]
pub struct GeneralPlant {
    kind: GeneralKind,
    states: Vec<String>,
    inputs: Vec<String>,
    params: Vec<(String, f64)>,
    lets: Vec<Expr>,
    /// Row-major `ns x ns`, or None for the identity.
    mass: Option<Vec<Expr>>,
    dynamics: Vec<Expr>,
    outputs: Vec<Expr>,
    /// The bindings, dynamics and mass matrix as one program (None if they
    /// do not fit in a tape's registers: then each expression is evaluated
    /// on its own, with the same result).
    compiled: Option<Compiled>,
}

/// [`GeneralPlant`]'s right-hand side compiled into one [`Tape`].
#[derive(Debug, Clone)]
struct Compiled {
    tape: Tape,
    /// Register of each state's rate (or next value).
    dynamics: Vec<u8>,
    /// Registers of the mass matrix's entries, row-major (empty: identity).
    mass: Vec<u8>,
    /// The slot (and register) of `t`.
    slot_t: usize,
}

impl Compiled {
    /// The tape of the bindings (slots `n_par..`), then the dynamics, then the
    /// mass matrix: the order in which the expressions are evaluated one by one.
    fn new(
        slots: usize,
        fixed: &[(usize, f64)],
        n_par: usize,
        lets: &[Expr],
        dynamics: &[Expr],
        mass: Option<&[Expr]>,
    ) -> Option<Self> {
        let mut b = TapeBuilder::new(slots, fixed)?;
        for (i, e) in lets.iter().enumerate() {
            b.bind(n_par + i, e)?;
        }
        let dynamics = dynamics
            .iter()
            .map(|e| b.output(e))
            .collect::<Option<Vec<_>>>()?;
        let mass = match mass {
            Some(m) => m.iter().map(|e| b.output(e)).collect::<Option<Vec<_>>>()?,
            None => Vec::new(),
        };
        Some(Self {
            tape: b.finish(),
            dynamics,
            mass,
            slot_t: slots - 1,
        })
    }

    /// Runs the tape on `x`, `u`, `t` and `k` (the parameters are in the
    /// registers already).
    #[inline]
    fn run(&self, r: &mut Registers, t: f64, k: f64, x: &[f64], u: &[f64]) {
        // Element by element (a few values: a call to memcpy costs more);
        // the indices masked to the registers (in range by construction).
        let ns = x.len();
        for (i, v) in x.iter().enumerate() {
            r[i & (REGISTERS - 1)] = *v;
        }
        for (i, v) in u.iter().enumerate() {
            r[(ns + i) & (REGISTERS - 1)] = *v;
        }
        r[self.slot_t] = t;
        self.tape.set_k(r, k);
        self.tape.run(r);
    }
}

/// Scratch for one run of a [`GeneralPlant`] (made once; no allocation per step).
#[derive(Debug, Clone)]
pub struct PlantWork {
    eval: EvalWork,
    next: Vec<f64>,
    ode: Workspace,
}

#[derive(Debug, Clone)]
struct EvalWork {
    slots: Vec<f64>,
    /// The compiled tape's registers (when the plant has one).
    regs: Option<Box<Registers>>,
    mass: Vec<f64>,
    evaluations: u64,
}

impl PlantWork {
    /// Right-hand-side evaluations so far (for benchmarks).
    pub fn evaluations(&self) -> u64 {
        self.eval.evaluations
    }
}

impl GeneralPlant {
    /// Compiles a plant; errors name `plant.<field>`.
    pub fn new(kind: GeneralKind, text: &GeneralPlantText<'_>) -> Result<Self> {
        let ns = text.states.len();
        let p = text.inputs.len();
        if ns == 0 {
            return Err(Error::invalid(
                "plant.states",
                "at least one state is needed",
            ));
        }
        if ns > MAX_STATES {
            return Err(Error::invalid(
                "plant.states",
                format!("{ns} states: at most {MAX_STATES}"),
            ));
        }
        if p == 0 {
            return Err(Error::invalid(
                "plant.inputs",
                "at least one input is needed",
            ));
        }
        if p > MAX_CHANNELS {
            return Err(Error::invalid(
                "plant.inputs",
                format!("{p} inputs: at most {MAX_CHANNELS}"),
            ));
        }
        if text.outputs.len() != p {
            return Err(Error::invalid(
                "plant.outputs",
                format!(
                    "{} outputs for {p} inputs: a plant has as many outputs as inputs (one per channel)",
                    text.outputs.len()
                ),
            ));
        }
        let mut seen: Vec<(&str, &str)> = Vec::new();
        let mut names: Vec<String> = Vec::new();
        for (field, list) in [
            ("plant.states", text.states.iter().collect::<Vec<_>>()),
            ("plant.inputs", text.inputs.iter().collect()),
            ("plant.params", text.params.iter().map(|(n, _)| n).collect()),
            ("plant.let", text.lets.iter().map(|(n, _)| n).collect()),
        ] {
            for n in list {
                check_name(field, n)?;
                if let Some((f, _)) = seen.iter().find(|(_, s)| *s == n.as_str()) {
                    return Err(Error::invalid(
                        field,
                        format!("'{n}' is already a name (in {f})"),
                    ));
                }
                seen.push((field, n.as_str()));
                names.push(n.clone());
            }
        }
        for (n, v) in text.params {
            check_finite(&format!("plant.params.{n}"), &[*v])?;
        }
        let discrete = matches!(kind, GeneralKind::Discrete { .. });
        let has_t = !matches!(kind, GeneralKind::Discrete { dt: None });
        let slot_t = names.len();
        let n_in = ns + p;
        let n_par = n_in + text.params.len();
        // Names visible to an expression: the first `visible` slots (states,
        // inputs, params, lets declared so far), `t`, and `k` for discrete plants.
        let resolver = |visible: usize, inputs: bool| {
            let names = &names;
            move |s: &str| -> Option<Var> {
                if s == "t" && has_t {
                    return Some(Var::Slot(slot_t as u16));
                }
                if s == "k" && discrete {
                    return Some(Var::K);
                }
                let i = names[..visible].iter().position(|n| n == s)?;
                if !inputs && (ns..n_in).contains(&i) {
                    return None;
                }
                Some(Var::Slot(i as u16))
            }
        };
        let clock = if discrete {
            if has_t { "k, t" } else { "k" }
        } else {
            "t"
        };
        let describe = |visible: usize, inputs: bool| -> String {
            let shown: Vec<&str> = names[..visible]
                .iter()
                .enumerate()
                .filter(|(i, _)| inputs || !(ns..n_in).contains(i))
                .map(|(_, n)| n.as_str())
                .collect();
            format!(
                "{}{clock}, pi, and the functions {}",
                if shown.is_empty() {
                    String::new()
                } else {
                    format!("{}, ", shown.join(", "))
                },
                FUNCTIONS.join(" ")
            )
        };
        let compile = |field: &str, src: &str, visible: usize, inputs: bool| {
            Expr::compile_with(
                field,
                src,
                &FnNames {
                    resolve: resolver(visible, inputs),
                    allowed: describe(visible, inputs),
                },
            )
        };
        let mut lets = Vec::with_capacity(text.lets.len());
        for (i, (_, src)) in text.lets.iter().enumerate() {
            lets.push(compile(&format!("plant.let[{i}]"), src, n_par + i, true)?);
        }
        let all = names.len();
        if text.dynamics.len() != ns {
            return Err(Error::invalid(
                text.dynamics_field,
                format!(
                    "{} expressions for {ns} states (one per state, in the order of plant.states)",
                    text.dynamics.len()
                ),
            ));
        }
        let dynamics = text
            .dynamics
            .iter()
            .enumerate()
            .map(|(i, s)| compile(&format!("{}[{i}]", text.dynamics_field), s, all, true))
            .collect::<Result<Vec<_>>>()?;
        let mass = match text.mass {
            None => None,
            Some(rows) => {
                if rows.len() != ns || rows.iter().any(|r| r.len() != ns) {
                    return Err(Error::invalid(
                        "plant.mass",
                        format!(
                            "must be {ns} x {ns} (one row of {ns} expressions per state); got {} rows of lengths [{}]",
                            rows.len(),
                            rows.iter()
                                .map(|r| r.len().to_string())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    ));
                }
                let mut m = Vec::with_capacity(ns * ns);
                for (i, r) in rows.iter().enumerate() {
                    for (j, s) in r.iter().enumerate() {
                        m.push(compile(&format!("plant.mass[{i}][{j}]"), s, all, true)?);
                    }
                }
                Some(m)
            }
        };
        // Outputs: states, params and the clock; not inputs or lets.
        let outputs = text
            .outputs
            .iter()
            .enumerate()
            .map(|(i, s)| compile(&format!("plant.outputs[{i}]"), s, n_par, false))
            .collect::<Result<Vec<_>>>()?;
        let fixed: Vec<(usize, f64)> = text
            .params
            .iter()
            .enumerate()
            .map(|(i, (_, v))| (n_in + i, *v))
            .collect();
        let compiled = Compiled::new(slot_t + 1, &fixed, n_par, &lets, &dynamics, mass.as_deref());
        Ok(Self {
            kind,
            states: text.states.to_vec(),
            inputs: text.inputs.to_vec(),
            params: text.params.to_vec(),
            lets,
            mass,
            dynamics,
            outputs,
            compiled,
        })
    }

    /// The kind.
    pub fn kind(&self) -> GeneralKind {
        self.kind
    }

    /// State names.
    pub fn states(&self) -> &[String] {
        &self.states
    }

    /// Input names.
    pub fn inputs(&self) -> &[String] {
        &self.inputs
    }

    /// Parameters (name, true value).
    pub fn params(&self) -> &[(String, f64)] {
        &self.params
    }

    /// Channels `p`.
    pub fn channels(&self) -> usize {
        self.inputs.len()
    }

    /// Whether a mass matrix is given.
    pub fn has_mass(&self) -> bool {
        self.mass.is_some()
    }

    /// Scratch for a run.
    pub fn work(&self) -> PlantWork {
        let ns = self.states.len();
        let mut slots = vec![0.0; ns + self.inputs.len() + self.params.len() + self.lets.len() + 1];
        for (i, (_, v)) in self.params.iter().enumerate() {
            slots[ns + self.inputs.len() + i] = *v;
        }
        PlantWork {
            eval: EvalWork {
                slots,
                regs: self.compiled.as_ref().map(|c| c.tape.registers()),
                mass: vec![0.0; ns * ns],
                evaluations: 0,
            },
            next: vec![0.0; ns],
            ode: Workspace::new(ns),
        }
    }

    /// Sets `w` (made by [`work`](Self::work) of this plant) back to what
    /// `work` makes, without the heap: a study's worker reuses it for its
    /// points' runs.
    pub fn reset_work(&self, w: &mut PlantWork) {
        let ns = self.states.len();
        let slots = ns + self.inputs.len() + self.params.len() + self.lets.len() + 1;
        if w.eval.slots.len() != slots || w.next.len() != ns || w.eval.mass.len() != ns * ns {
            // Another plant's scratch.
            *w = self.work();
            return;
        }
        let e = &mut w.eval;
        e.slots.fill(0.0);
        for (i, (_, v)) in self.params.iter().enumerate() {
            e.slots[ns + self.inputs.len() + i] = *v;
        }
        match (&mut e.regs, &self.compiled) {
            (Some(r), Some(c)) => c.tape.reset_registers(r),
            (r, c) => *r = c.as_ref().map(|c| c.tape.registers()),
        }
        e.mass.fill(0.0);
        e.evaluations = 0;
        w.next.fill(0.0);
        w.ode.clear();
    }

    fn load(&self, w: &mut EvalWork, t: f64, x: &[f64], u: &[f64]) {
        let ns = x.len();
        w.slots[..ns].copy_from_slice(x);
        w.slots[ns..ns + u.len()].copy_from_slice(u);
        let last = w.slots.len() - 1;
        w.slots[last] = t;
    }

    fn eval_lets(&self, w: &mut EvalWork, k: f64) {
        let base = self.states.len() + self.inputs.len() + self.params.len();
        for (i, e) in self.lets.iter().enumerate() {
            let v = e.eval(&SlotSignals { slots: &w.slots, k });
            w.slots[base + i] = v;
        }
    }

    /// The outputs `y = h(x)` at time `t` (step `k`).
    pub fn outputs(&self, w: &mut PlantWork, k: u64, t: f64, x: &[f64], y: &mut [f64]) {
        let w = &mut w.eval;
        let ns = x.len();
        w.slots[..ns].copy_from_slice(x);
        let last = w.slots.len() - 1;
        w.slots[last] = t;
        for (o, e) in y.iter_mut().zip(&self.outputs) {
            *o = e.eval(&SlotSignals {
                slots: &w.slots,
                k: k as f64,
            });
        }
    }

    /// `dx/dt = M^-1 F(x, u, t)` into `dx`.
    fn derivative(
        &self,
        w: &mut EvalWork,
        t: f64,
        x: &[f64],
        u: &[f64],
        dx: &mut [f64],
    ) -> core::result::Result<(), OdeFailure> {
        w.evaluations += 1;
        if let (Some(c), Some(r)) = (&self.compiled, &mut w.regs) {
            c.run(r, t, 0.0, x, u);
            for (d, &i) in dx.iter_mut().zip(&c.dynamics) {
                *d = r[i as usize];
            }
            for (v, &i) in w.mass.iter_mut().zip(&c.mass) {
                *v = r[i as usize];
            }
        } else {
            self.load(w, t, x, u);
            self.eval_lets(w, 0.0);
            let sig = SlotSignals {
                slots: &w.slots,
                k: 0.0,
            };
            for (d, e) in dx.iter_mut().zip(&self.dynamics) {
                *d = e.eval(&sig);
            }
            if let Some(m) = &self.mass {
                for (v, e) in w.mass.iter_mut().zip(m) {
                    *v = e.eval(&sig);
                }
            }
        }
        if self.mass.is_some() {
            if !ode::lu_solve(&mut w.mass, dx) {
                // (lu_solve overwrote M: a non-finite entry shows as a
                // non-finite right-hand side or scale, a singular M as a pivot.)
                return Err(if dx.iter().all(|v| v.is_finite()) {
                    OdeFailure::SingularMass { t }
                } else {
                    OdeFailure::NonFinite { t }
                });
            }
        } else if !dx.iter().all(|v| v.is_finite()) {
            return Err(OdeFailure::NonFinite { t });
        }
        Ok(())
    }

    /// Moves the state from sample `k` to `k+1` with the inputs `u` held
    /// (zero-order hold for continuous plants).
    pub fn advance(
        &self,
        w: &mut PlantWork,
        k: u64,
        x: &mut [f64],
        u: &[f64],
    ) -> core::result::Result<(), OdeFailure> {
        match self.kind {
            GeneralKind::Discrete { dt } => {
                let t = dt.map_or(0.0, |dt| k as f64 * dt);
                let PlantWork { eval, next, .. } = w;
                if let (Some(c), Some(r)) = (&self.compiled, &mut eval.regs) {
                    c.run(r, t, k as f64, x, u);
                    for (n, &i) in next.iter_mut().zip(&c.dynamics) {
                        *n = r[i as usize];
                    }
                } else {
                    self.load(eval, t, x, u);
                    self.eval_lets(eval, k as f64);
                    let sig = SlotSignals {
                        slots: &eval.slots,
                        k: k as f64,
                    };
                    for (n, e) in next.iter_mut().zip(&self.dynamics) {
                        *n = e.eval(&sig);
                    }
                }
                if !w.next.iter().all(|v| v.is_finite()) {
                    return Err(OdeFailure::NonFinite {
                        t: (k + 1) as f64 * dt.unwrap_or(1.0),
                    });
                }
                x.copy_from_slice(&w.next);
                Ok(())
            }
            GeneralKind::Continuous { dt, integrator } => {
                let t0 = k as f64 * dt;
                let t1 = (k + 1) as f64 * dt;
                let PlantWork { eval, ode: ow, .. } = w;
                let mut f =
                    |t: f64, xs: &[f64], dx: &mut [f64]| self.derivative(eval, t, xs, u, dx);
                match integrator {
                    Integrator::Rk4 { substeps } => ode::rk4(&mut f, t0, t1, substeps, x, ow),
                    Integrator::Dopri5 { rtol, atol } => {
                        ode::dopri5(&mut f, t0, t1, rtol, atol, x, ow).map(|_| ())
                    }
                }
            }
        }
    }
}
