//! A varied field that is not a gain, set in place on a worker's validated
//! one-channel scenario: a typed setter per kind of field, each value
//! checked by the rule the scenario file's reading applies to that field
//! (the same functions), so that a point is defined exactly where the
//! scenario read again with this value is, and runs the same scenario.
//!
//! A field of any other kind (or of another plant family) is set in the
//! scenario's table and the scenario read again at every point.

use crate::error::{Result, check_finite};
use crate::gains::Feedthrough;
use crate::sim::Scenario;
use crate::sim::scenario::{
    check_gamma_scalar, check_initial, check_mu, check_reference_bound, check_within_projection,
    dead_zone_of, leakage_of,
};
use crate::sim::signal::{Disturbance, Reference};

use super::vary::{Step, parse_path};

/// A number of a reference or disturbance section.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum SignalField {
    /// `value` of a constant reference (`amplitude` is the same field).
    Value,
    /// `amplitude`.
    Amplitude,
    /// `period`.
    Period,
    /// `phase`.
    Phase,
    /// `offset`.
    Offset,
    /// `initial` of a step.
    Initial,
}

/// A field of a one-channel normal-form scenario a study sets in place.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Field {
    /// `plant.theta[i]`.
    PlantTheta(usize),
    /// `plant.initial[i]`.
    PlantInitial(usize),
    /// `controller.gamma` as a number (`Gamma = gamma I`).
    GammaScalar,
    /// `controller.alpha`.
    Alpha,
    /// `controller.mu`.
    Mu,
    /// `controller.leakage`.
    Leakage,
    /// `controller.dead_zone`.
    DeadZone,
    /// `controller.theta0[i]`.
    Theta0(usize),
    /// `controller.d` as a number.
    D,
    /// A number of `[reference]`.
    Reference(SignalField),
    /// A number of `[disturbance]`.
    Disturbance(SignalField),
}

/// A typed field and how its table holds it: `whole` when the table's value
/// is an integer (the table path then takes whole values only).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct TypedField {
    pub field: Field,
    pub whole: bool,
}

/// The groups of checks a point's fields call for once all are set (a
/// check reads several fields: the reference's bound its amplitude and
/// offset).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct Touched {
    initial: bool,
    reference: bool,
    disturbance: bool,
    theta0: bool,
    /// The feedthrough choice changed: `d` is derived again with the gains.
    pub d: bool,
}

/// The typed field `path` names in a one-channel normal-form `table`, if it
/// is one of [`Field`]'s kinds (None: set through the table).
pub(super) fn typed_field(table: &toml::Table, path: &str) -> Option<TypedField> {
    let steps = parse_path(path).ok()?;
    // The value at the path: Some(None) for a missing key (the table path
    // then inserts a float), None for anything that is not a number.
    let number = |v: Option<&toml::Value>| match v {
        None => Some(false),
        Some(toml::Value::Float(_)) => Some(false),
        Some(toml::Value::Integer(_)) => Some(true),
        Some(_) => None,
    };
    let section = |k: &str| table.get(k).and_then(toml::Value::as_table);
    let listed = |t: Option<&toml::Table>, k: &str, i: usize| match t?.get(k)?.as_array()?.get(i)? {
        toml::Value::Float(_) => Some(false),
        toml::Value::Integer(_) => Some(true),
        _ => None,
    };
    let (field, whole) = match steps.as_slice() {
        [Step::Key("plant"), Step::Key("theta"), Step::Index(i)] => (
            Field::PlantTheta(*i),
            listed(section("plant"), "theta", *i)?,
        ),
        [Step::Key("plant"), Step::Key("initial"), Step::Index(i)] => (
            Field::PlantInitial(*i),
            listed(section("plant"), "initial", *i)?,
        ),
        [Step::Key("controller"), Step::Key("theta0"), Step::Index(i)] => (
            Field::Theta0(*i),
            listed(section("controller"), "theta0", *i)?,
        ),
        [Step::Key("controller"), Step::Key(k)] => {
            let field = match *k {
                "gamma" => Field::GammaScalar,
                "alpha" => Field::Alpha,
                "mu" => Field::Mu,
                "leakage" => Field::Leakage,
                "dead_zone" => Field::DeadZone,
                "d" => Field::D,
                _ => return None,
            };
            (field, number(section("controller")?.get(*k))?)
        }
        [Step::Key(s @ ("reference" | "disturbance")), Step::Key(k)] => {
            let t = section(s)?;
            let kind = t.get("kind")?.as_str()?;
            let f = match (*s, kind, *k) {
                ("reference", "constant", "value" | "amplitude") => SignalField::Value,
                ("reference", "step", "initial") => SignalField::Initial,
                ("reference", "sine", "phase") => SignalField::Phase,
                ("reference", "sine" | "square", "offset") => SignalField::Offset,
                ("reference", "sine" | "square", "period") => SignalField::Period,
                ("reference", "step" | "sine" | "square", "amplitude") => SignalField::Amplitude,
                ("disturbance", "constant", "amplitude" | "value") => SignalField::Amplitude,
                ("disturbance", "pulse" | "sine" | "noise", "amplitude") => SignalField::Amplitude,
                ("disturbance", "sine", "period") => SignalField::Period,
                _ => return None,
            };
            let field = if *s == "reference" {
                Field::Reference(f)
            } else {
                Field::Disturbance(f)
            };
            (field, number(t.get(*k))?)
        }
        _ => return None,
    };
    Some(TypedField { field, whole })
}

/// Why a value cannot be set (the point is then undefined, as when the
/// scenario read again refuses it).
#[derive(Debug)]
pub(super) struct Refused;

impl From<crate::error::Error> for Refused {
    fn from(_: crate::error::Error) -> Self {
        Refused
    }
}

/// Sets `x` on `s`, checking what concerns this field alone (the checks
/// over several fields are [`check`]'s, once every field is set).
pub(super) fn set(
    s: &mut Scenario,
    f: TypedField,
    x: f64,
    touched: &mut Touched,
) -> std::result::Result<(), Refused> {
    // The table keeps an integer an integer: a whole number only (the
    // rule of `set_number`), read back as that integer.
    let x = if f.whole {
        if x.fract() != 0.0 || x.abs() > 9.0e15 {
            return Err(Refused);
        }
        x as i64 as f64
    } else {
        x
    };
    let c = &mut s.controller;
    match f.field {
        Field::PlantTheta(i) => {
            check_finite("plant.theta", &[x])?;
            *s.plant.theta_mut().get_mut(i).ok_or(Refused)? = x;
        }
        Field::PlantInitial(i) => {
            *s.initial.get_mut(i).ok_or(Refused)? = x;
            touched.initial = true;
        }
        Field::GammaScalar => {
            check_gamma_scalar(x)?;
            // `gamma I`, as the file's reading builds it (`identity * gamma`).
            let nb = c.gamma.nrows();
            for r in 0..nb {
                for k in 0..nb {
                    c.gamma[(r, k)] = if r == k { x } else { 0.0 };
                }
            }
        }
        // A point sets the field, so the file's "has no effect" rules for
        // a given `alpha` or `mu` apply at every point.
        Field::Alpha => {
            check_finite("controller.alpha", &[x])?;
            if !c.law.uses_alpha() {
                return Err(Refused);
            }
            c.alpha = x;
        }
        Field::Mu => {
            if !c.law.uses_mu() {
                return Err(Refused);
            }
            check_mu(x)?;
            c.mu = x;
        }
        Field::Leakage => c.leakage = leakage_of(Some(x))?,
        Field::DeadZone => c.dead_zone = dead_zone_of(Some(x))?,
        Field::Theta0(i) => {
            check_finite("controller.theta0", &[x])?;
            *c.theta0.get_mut(i).ok_or(Refused)? = x;
            touched.theta0 = true;
        }
        Field::D => {
            check_finite("controller.d", &[x])?;
            c.d_choice = Feedthrough::Value(x);
            touched.d = true;
        }
        Field::Reference(g) => {
            let slot = match (&mut s.reference, g) {
                (Reference::Constant { value }, SignalField::Value) => value,
                (Reference::Step { amplitude, .. }, SignalField::Amplitude) => amplitude,
                (Reference::Step { initial, .. }, SignalField::Initial) => initial,
                (Reference::Sine { amplitude, .. }, SignalField::Amplitude) => amplitude,
                (Reference::Sine { period, .. }, SignalField::Period) => period,
                (Reference::Sine { phase, .. }, SignalField::Phase) => phase,
                (Reference::Sine { offset, .. }, SignalField::Offset) => offset,
                (Reference::Square { amplitude, .. }, SignalField::Amplitude) => amplitude,
                (Reference::Square { period, .. }, SignalField::Period) => period,
                (Reference::Square { offset, .. }, SignalField::Offset) => offset,
                _ => return Err(Refused),
            };
            *slot = x;
            touched.reference = true;
        }
        Field::Disturbance(g) => {
            let slot = match (&mut s.disturbance, g) {
                (Disturbance::Constant { amplitude }, SignalField::Amplitude) => amplitude,
                (Disturbance::Pulse { amplitude, .. }, SignalField::Amplitude) => amplitude,
                (Disturbance::Sine { amplitude, .. }, SignalField::Amplitude) => amplitude,
                (Disturbance::Sine { period, .. }, SignalField::Period) => period,
                (Disturbance::Noise { amplitude, .. }, SignalField::Amplitude) => amplitude,
                _ => return Err(Refused),
            };
            *slot = x;
            touched.disturbance = true;
        }
    }
    Ok(())
}

/// The checks of the file's reading that read several fields, on the
/// fields as set (the initial state against the divergence limit, the
/// reference's parameters and bound, the disturbance's parameters, `theta0`
/// against the projection box). The gains and `d` are checked when the
/// gains are set ([`Scenario::set_gains`]).
pub(super) fn check(s: &Scenario, touched: &Touched) -> Result<()> {
    if touched.initial {
        check_initial(&s.initial, s.divergence_limit)?;
    }
    if touched.reference {
        s.reference.validate("reference")?;
        check_reference_bound(&s.reference, s.divergence_limit)?;
    }
    if touched.disturbance {
        s.disturbance.validate("disturbance")?;
    }
    if touched.theta0 {
        if let Some((lo, hi)) = &s.controller.projection {
            for (i, t) in s.controller.theta0.iter().enumerate() {
                check_within_projection(i, *t, lo[i], hi[i])?;
            }
        }
    }
    Ok(())
}
