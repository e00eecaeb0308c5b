//! A validated scenario: plant, reference, disturbance and controller, every
//! field checked with the field's name in the error.

use super::csv_ref;
use super::signal::{Disturbance, Reference};
use super::spec::{
    ControllerSpec, DisturbanceSpec, FeedthroughName, FeedthroughSpec, GammaSpec, LawName,
    ProjectionSpec, ReferenceSpec, ScenarioSpec,
};
use crate::error::{Error, Result, check_finite};
use crate::gains::{DEFAULT_SPR_MARGIN, ErrorModel, Feedthrough};
use crate::plant::{Expr, ExprPlant, Plant};
use nalgebra::DMatrix;

/// Most error taps a scenario may use.
pub const MAX_TAPS: usize = 8;
/// Most basis functions of the one-channel loop (its sizes are const
/// generics); a one-channel file with more is read as a scenario with
/// channels ([`ScenarioFamily::Channels`](super::ScenarioFamily::Channels)),
/// whose loop takes up to 64 with the same trace.
pub const MAX_BASIS: usize = 6;
pub use super::settings::MAX_STEPS;

/// The control laws (docs/scenario-format.md, `[controller]`; docs/theory.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LawKind {
    /// The paper's law as printed, made causal.
    Fel,
    /// Feedback error plus prediction error (recommended default).
    Composite {
        /// With the auxiliary `u_ad = alpha g e1(k-1)`.
        aux: bool,
    },
    /// The law the paper's Lyapunov theorem covers (needs the true theta; simulation only).
    Oracle,
    /// Goodwin & Sin's normalised gradient on `v`.
    NormalizedGradient,
    /// Causal FEL with the augmented error (Monopoli).
    AugmentedFel,
    /// The original FEL of the paper's Fig. 1 (basis on the desired trajectory).
    InverseModel,
    /// No adaptation.
    Fixed,
}

impl LawKind {
    /// The law of a scenario file's `law` (and `aux`, which only `composite` takes).
    pub fn of(name: LawName, aux: bool) -> Self {
        match name {
            LawName::Fel => LawKind::Fel,
            LawName::Composite => LawKind::Composite { aux },
            LawName::Oracle => LawKind::Oracle,
            LawName::NormalizedGradient => LawKind::NormalizedGradient,
            LawName::AugmentedFel => LawKind::AugmentedFel,
            LawName::InverseModel => LawKind::InverseModel,
            LawName::Fixed => LawKind::Fixed,
        }
    }

    /// Parses a law name (e.g. a command-line value naming `field`).
    pub fn parse(s: &str, aux: bool) -> Result<Self> {
        LawName::from_name(s).map(|l| Self::of(l, aux)).ok_or_else(|| {
            Error::invalid(
                "controller.law",
                format!(
                    "unknown law '{s}' (fel, composite, oracle, normalized-gradient, augmented-fel, inverse-model, fixed)"
                ),
            )
        })
    }

    /// The name in scenario files.
    pub fn name(&self) -> &'static str {
        match self {
            LawKind::Fel => "fel",
            LawKind::Composite { .. } => "composite",
            LawKind::Oracle => "oracle",
            LawKind::NormalizedGradient => "normalized-gradient",
            LawKind::AugmentedFel => "augmented-fel",
            LawKind::InverseModel => "inverse-model",
            LawKind::Fixed => "fixed",
        }
    }

    /// Whether the law uses the feedthrough `d`.
    pub fn uses_d(&self) -> bool {
        matches!(self, LawKind::Composite { .. } | LawKind::Oracle)
    }

    /// Whether the law uses `alpha` (in `u_ad`): `fel`, `oracle`, and
    /// `composite` with `aux = true`.
    pub fn uses_alpha(&self) -> bool {
        matches!(
            self,
            LawKind::Fel | LawKind::Oracle | LawKind::Composite { aux: true }
        )
    }

    /// Whether the law uses `mu`.
    pub fn uses_mu(&self) -> bool {
        matches!(self, LawKind::NormalizedGradient | LawKind::AugmentedFel)
    }

    /// Whether the law can learn only through the feedback error `K E`.
    pub fn needs_feedback(&self) -> bool {
        matches!(
            self,
            LawKind::Fel | LawKind::InverseModel | LawKind::AugmentedFel
        )
    }
}

/// The controller's configuration, validated.
#[derive(Debug, Clone)]
pub struct ControllerConfig {
    /// The law.
    pub law: LawKind,
    /// `K1 .. Km`.
    pub gains: Vec<f64>,
    /// How `d` was chosen.
    pub d_choice: Feedthrough,
    /// The feedthrough `d` (None where it is undefined and the law does not need it).
    pub d: Option<f64>,
    /// `alpha`.
    pub alpha: f64,
    /// `Gamma` (symmetric positive definite).
    pub gamma: DMatrix<f64>,
    /// `mu`.
    pub mu: f64,
    /// The controller's known part.
    pub known: Expr,
    /// The controller's basis.
    pub basis: Vec<Expr>,
    /// `theta^(0)`.
    pub theta0: Vec<f64>,
    /// Divide updates by `1 + g`.
    pub normalize: bool,
    /// sigma-modification.
    pub leakage: Option<f64>,
    /// Projection box.
    pub projection: Option<(Vec<f64>, Vec<f64>)>,
    /// Dead zone width.
    pub dead_zone: Option<f64>,
    /// Saturation of `u`.
    pub u_limits: Option<(f64, f64)>,
}

/// A validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Name.
    pub name: String,
    /// Steps to run.
    pub steps: u64,
    /// `|y|` above this is divergence.
    pub divergence_limit: f64,
    /// The plant.
    pub plant: ExprPlant,
    /// `x(0)`.
    pub initial: Vec<f64>,
    /// The reference.
    pub reference: Reference,
    /// The disturbance.
    pub disturbance: Disturbance,
    /// The controller.
    pub controller: ControllerConfig,
    /// Write every N-th trace row.
    pub every: u64,
}

/// Loads the samples of a `csv` reference: `(file, column, header) -> values`,
/// with the reference section's `column` and `header` (None: a header when
/// every cell of the first row is text, see [`csv_ref::column`]).
pub type CsvLoader<'a> = dyn Fn(&str, Option<&str>, Option<bool>) -> Result<Vec<f64>> + 'a;

impl Scenario {
    /// Validates a scenario file's data. `load_csv` reads a `csv` reference
    /// (the library itself never touches files).
    pub fn from_spec(spec: &ScenarioSpec, load_csv: &CsvLoader<'_>) -> Result<Self> {
        Self::from_spec_impl(spec, load_csv)
    }

    /// As [`from_spec`](Self::from_spec), reading a `csv` reference's bytes
    /// with `read(file)` and parsing them here ([`csv_ref::column`]: the
    /// section's `column` and `header`).
    pub fn from_spec_reading(
        spec: &ScenarioSpec,
        read: &dyn Fn(&str) -> Result<Vec<u8>>,
    ) -> Result<Self> {
        let load = |file: &str, column: Option<&str>, header: Option<bool>| -> Result<Vec<f64>> {
            let bytes = read(file)?;
            csv_ref::column(file, &bytes, column, header)
        };
        Self::from_spec_impl(spec, &load)
    }

    fn from_spec_impl(spec: &ScenarioSpec, load_csv: &CsvLoader<'_>) -> Result<Self> {
        let super::settings::RunSettings {
            name,
            divergence_limit,
            every,
            ..
        } = super::settings::run_settings(spec)?;
        let p = &spec.plant;
        if matches!(
            p.kind,
            Some(super::spec::PlantKindSpec::Discrete | super::spec::PlantKindSpec::Continuous)
        ) {
            return Err(Error::invalid(
                "plant.kind",
                "a discrete or continuous plant is read as a general scenario (states, inputs, outputs)",
            ));
        }
        let known = p.known.clone().unwrap_or_else(|| "0".into());
        let plant_basis = crate::plant::basis::expand("plant.basis", &p.basis)?;
        let plant = ExprPlant::new(p.order, &known, &plant_basis, &p.theta)?;
        let n = p.order;
        let initial = match &p.initial {
            None => vec![0.0; n],
            Some(v) => {
                if v.len() != n {
                    return Err(Error::invalid(
                        "plant.initial",
                        format!("has {} values; the plant has order {n}", v.len()),
                    ));
                }
                check_initial(v, divergence_limit)?;
                v.clone()
            }
        };
        let reference = match &spec.reference {
            None => Reference::Constant { value: 0.0 },
            Some(r) => reference(r, "reference", load_csv)?,
        };
        reference.validate("reference")?;
        if let Reference::Samples(v) = &reference {
            // x_d(k + n) is read for k = 0 .. steps - 1.
            let need = spec.steps as usize + n;
            if v.len() < need {
                return Err(Error::invalid(
                    "reference.file",
                    format!(
                        "has {} values; {need} are needed ({} steps plus the preview of {n})",
                        v.len(),
                        spec.steps
                    ),
                ));
            }
        }
        let disturbance = match &spec.disturbance {
            None => Disturbance::None,
            Some(d) => disturbance(d, "disturbance")?,
        };
        disturbance.validate("disturbance")?;
        // An expression in k can leave the reals at some step (`sqrt(k - 10)`,
        // `1/(k - 3)`): that is an error in the file, found here before any
        // output is written, not a divergence of the loop. The other kinds are
        // finite by the checks above.
        // A reference beyond the divergence limit cannot be tracked without
        // "diverging" (and its error statistics overflow): refused.
        check_reference_bound(&reference, divergence_limit)?;
        if let Reference::Expr(e) = &reference {
            let steps = 0..spec.steps as i64 + n as i64 + 1;
            check_signal_over("reference.expr", steps, Some(divergence_limit), |k| {
                e.eval_at(k as f64)
            })?;
        }
        if let Disturbance::Expr(e) = &disturbance {
            check_signal_over("disturbance.expr", 0..spec.steps as i64, None, |k| {
                e.eval_at(k as f64)
            })?;
        }
        let controller = controller(&spec.controller, &plant)?;
        Ok(Self {
            name,
            steps: spec.steps,
            divergence_limit,
            plant,
            initial,
            reference,
            disturbance,
            controller,
            every,
        })
    }

    /// Whether the controller's model equals the plant's (same known part and
    /// basis), so that `theta~ = theta^ - theta` is defined.
    pub fn matched(&self) -> bool {
        let c = &self.controller;
        c.known.text().trim() == self.plant.known().text().trim()
            && c.basis.len() == self.plant.basis().len()
            && c.basis
                .iter()
                .zip(self.plant.basis())
                .all(|(a, b)| a.text().trim() == b.text().trim())
    }

    /// The order `n` of the plant.
    pub fn order(&self) -> usize {
        self.plant.order()
    }

    /// The same scenario with other gains (the feedthrough `d` re-derived from
    /// its choice). Errors as the scenario file's: gains fewer than the order,
    /// `d` undefined for a law that needs it, zero gains for a law that learns
    /// only from `K E`.
    pub fn with_gains(&self, gains: &[f64]) -> Result<Scenario> {
        let mut s = self.clone();
        s.set_gains(gains)?;
        Ok(s)
    }

    /// [`with_gains`](Self::with_gains) in place (a study point reuses one
    /// scenario per worker instead of cloning it); on an error the scenario
    /// is unchanged.
    pub fn set_gains(&mut self, gains: &[f64]) -> Result<()> {
        if gains.len() != self.controller.gains.len() {
            return Err(Error::invalid(
                "controller.gains",
                format!(
                    "{} gains given, the scenario has {}",
                    gains.len(),
                    self.controller.gains.len()
                ),
            ));
        }
        let d = gains_and_feedthrough(
            self.controller.law,
            gains,
            self.order(),
            self.controller.d_choice,
        )?;
        self.controller.gains.copy_from_slice(gains);
        self.controller.d = d;
        Ok(())
    }
}

/// `plant.initial`: finite, and not beyond the divergence limit (a start
/// beyond it would be a run that has diverged before its first step, and
/// whose error statistics overflow).
pub(crate) fn check_initial(v: &[f64], divergence_limit: f64) -> Result<()> {
    check_finite("plant.initial", v)?;
    if let Some(y) = v.iter().find(|y| y.abs() > divergence_limit) {
        return Err(Error::invalid(
            "plant.initial",
            format!("{y} is beyond the divergence limit {divergence_limit}"),
        ));
    }
    Ok(())
}

/// A reference beyond the divergence limit cannot be tracked without
/// "diverging" (and its error statistics overflow): refused.
pub(crate) fn check_reference_bound(reference: &Reference, divergence_limit: f64) -> Result<()> {
    if let Some(b) = reference.bound() {
        if b > divergence_limit {
            return Err(Error::invalid(
                "reference",
                format!("|x_d| reaches {b}, beyond the divergence limit {divergence_limit}"),
            ));
        }
    }
    Ok(())
}

/// `controller.mu`, which must lie in `(0, 2)`.
pub(crate) fn check_mu(mu: f64) -> Result<()> {
    if !(mu > 0.0 && mu < 2.0) {
        return Err(Error::invalid(
            "controller.mu",
            format!("{mu} is outside (0, 2)"),
        ));
    }
    Ok(())
}

/// A scalar `Gamma = s I`: finite and positive (then `s I` is positive
/// definite, the check of [`gamma_matrix`]).
pub(crate) fn check_gamma_scalar(s: f64) -> Result<()> {
    let field = "controller.gamma";
    check_finite(field, &[s])?;
    if s <= 0.0 {
        return Err(Error::invalid(
            field,
            format!("not positive definite ({s} <= 0)"),
        ));
    }
    Ok(())
}

/// `controller.leakage`: in `[0, 1)`.
pub(crate) fn leakage_of(leakage: Option<f64>) -> Result<Option<f64>> {
    match leakage {
        None => Ok(None),
        Some(s) if (0.0..1.0).contains(&s) => Ok(Some(s)),
        Some(s) => Err(Error::invalid(
            "controller.leakage",
            format!("{s} is outside [0, 1)"),
        )),
    }
}

/// `controller.dead_zone`: a finite number `>= 0`.
pub(crate) fn dead_zone_of(dead_zone: Option<f64>) -> Result<Option<f64>> {
    match dead_zone {
        None => Ok(None),
        Some(s) if s.is_finite() && s >= 0.0 => Ok(Some(s)),
        Some(s) => Err(Error::invalid(
            "controller.dead_zone",
            format!("{s} must be a finite number >= 0"),
        )),
    }
}

/// `theta0[i]` must lie within its projection bounds `[lo, hi]`.
pub(crate) fn check_within_projection(i: usize, theta0: f64, lo: f64, hi: f64) -> Result<()> {
    if !(theta0 >= lo && theta0 <= hi) {
        return Err(Error::invalid(
            "controller.projection",
            format!("theta0[{i}] = {theta0} is outside its bounds [{lo}, {hi}]"),
        ));
    }
    Ok(())
}

/// A reference or disturbance value, which must be finite: a `NaN` from an
/// expression such as `sqrt(k - 10)` is an error in the scenario (naming the
/// field and the step), not a divergence of the loop. Used when a scenario is
/// read and, as a guard, by the simulation loop.
#[inline]
pub(crate) fn finite_signal(field: &str, v: f64, k: i64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(Error::invalid(
            field,
            format!("evaluates to {v} at k = {k} (it must be a finite number at every step)"),
        ))
    }
}

/// One pass over `steps`: the first step where `f` is not finite, or (with
/// `limit`) beyond `limit` in magnitude, as an error naming `field`.
pub(crate) fn check_signal_over(
    field: &str,
    steps: std::ops::Range<i64>,
    limit: Option<f64>,
    f: impl Fn(i64) -> f64,
) -> Result<()> {
    for k in steps {
        let v = finite_signal(field, f(k), k)?;
        if let Some(l) = limit.filter(|l| v.abs() > *l) {
            return Err(Error::invalid(
                field,
                format!("evaluates to {v} at k = {k}, beyond the divergence limit {l}"),
            ));
        }
    }
    Ok(())
}

fn reference(r: &ReferenceSpec, field: &str, load_csv: &CsvLoader<'_>) -> Result<Reference> {
    Ok(match r {
        ReferenceSpec::Constant { value } => Reference::Constant { value: *value },
        ReferenceSpec::Step {
            amplitude,
            start,
            initial,
        } => Reference::Step {
            amplitude: *amplitude,
            start: *start,
            initial: *initial,
        },
        ReferenceSpec::Sine {
            amplitude,
            period,
            phase,
            offset,
        } => Reference::Sine {
            amplitude: *amplitude,
            period: *period,
            phase: *phase,
            offset: *offset,
        },
        ReferenceSpec::Square {
            amplitude,
            period,
            offset,
        } => Reference::Square {
            amplitude: *amplitude,
            period: *period,
            offset: *offset,
        },
        ReferenceSpec::Expr { expr } => Reference::Expr(Box::new(Expr::compile_in_k(
            &format!("{field}.expr"),
            expr,
        )?)),
        ReferenceSpec::Csv {
            file,
            column,
            header,
        } => Reference::Samples(load_csv(file, column.as_deref(), *header)?),
    })
}

fn disturbance(d: &DisturbanceSpec, field: &str) -> Result<Disturbance> {
    Ok(match d {
        DisturbanceSpec::None {} => Disturbance::None,
        DisturbanceSpec::Constant { amplitude } => Disturbance::Constant {
            amplitude: *amplitude,
        },
        DisturbanceSpec::Pulse {
            amplitude,
            start,
            end,
        } => Disturbance::Pulse {
            amplitude: *amplitude,
            start: *start,
            end: *end,
        },
        DisturbanceSpec::Sine { amplitude, period } => Disturbance::Sine {
            amplitude: *amplitude,
            period: *period,
        },
        DisturbanceSpec::Noise { amplitude, seed } => Disturbance::Noise {
            amplitude: *amplitude,
            seed: *seed,
        },
        DisturbanceSpec::Expr { expr } => Disturbance::Expr(Box::new(Expr::compile_in_k(
            &format!("{field}.expr"),
            expr,
        )?)),
    })
}

fn controller(c: &ControllerSpec, plant: &ExprPlant) -> Result<ControllerConfig> {
    let law = LawKind::of(c.law, c.aux.unwrap_or(false));
    if c.aux.is_some() && !matches!(law, LawKind::Composite { .. }) {
        return Err(Error::invalid(
            "controller.aux",
            "only the composite law takes aux",
        ));
    }
    let n = plant.order();
    let d_choice = feedthrough_choice(c.d.as_ref(), c.spr_margin, "controller.d")?;
    let d = gains_and_feedthrough(law, &c.gains, n, d_choice)?;
    let alpha = c.alpha.unwrap_or(-1.0);
    check_finite("controller.alpha", &[alpha])?;
    if c.alpha.is_some() && !law.uses_alpha() {
        return Err(Error::invalid(
            "controller.alpha",
            "has no effect: only fel, oracle and composite with aux = true use alpha (u_ad = alpha g e1); remove it",
        ));
    }
    let mu = c.mu.unwrap_or(0.5);
    if c.mu.is_some() && !law.uses_mu() {
        return Err(Error::invalid(
            "controller.mu",
            "only normalized-gradient and augmented-fel take mu",
        ));
    }
    check_mu(mu)?;
    let known_text = c
        .known
        .clone()
        .unwrap_or_else(|| plant.known().text().to_string());
    let known = Expr::compile("controller.known", &known_text, n)?;
    let basis_texts: Vec<String> = match &c.basis {
        Some(b) => crate::plant::basis::expand("controller.basis", b)?,
        None => plant.basis().iter().map(|e| e.text().to_string()).collect(),
    };
    if basis_texts.len() > MAX_BASIS {
        return Err(Error::invalid(
            "controller.basis",
            format!("{} basis functions: at most {MAX_BASIS}", basis_texts.len()),
        ));
    }
    let basis = basis_texts
        .iter()
        .enumerate()
        .map(|(i, t)| Expr::compile(&format!("controller.basis[{i}]"), t, n))
        .collect::<Result<Vec<_>>>()?;
    let nb = basis.len();
    let gamma = gamma_matrix(c.gamma.as_ref(), nb)?;
    let theta0 = match &c.theta0 {
        None => vec![0.0; nb],
        Some(t) => {
            if t.len() != nb {
                return Err(Error::invalid(
                    "controller.theta0",
                    format!("has {} values for {nb} basis functions", t.len()),
                ));
            }
            check_finite("controller.theta0", t)?;
            t.clone()
        }
    };
    if law == LawKind::Oracle && c.basis.is_some() {
        // The oracle needs theta~: it is defined only for the plant's own basis.
        let same = basis_texts.len() == plant.basis().len()
            && basis_texts
                .iter()
                .zip(plant.basis())
                .all(|(a, b)| a.trim() == b.text().trim());
        if !same {
            return Err(Error::invalid(
                "controller.basis",
                "the oracle law needs the plant's basis (it uses the true theta)",
            ));
        }
    }
    let Safeguarded {
        leakage,
        dead_zone,
        projection,
        u_limits,
    } = safeguards_of(
        c.leakage,
        c.dead_zone,
        c.projection.as_ref(),
        c.u_limits.as_deref(),
        &theta0,
    )?;
    Ok(ControllerConfig {
        law,
        gains: c.gains.clone(),
        d_choice,
        d,
        alpha,
        gamma,
        mu,
        known,
        basis,
        theta0,
        normalize: c.normalize.unwrap_or(false),
        leakage,
        projection,
        dead_zone,
        u_limits,
    })
}

/// The feedthrough choice of `d` (`field`; default `"paper"`), with the
/// margin of `d = "spr"` (`controller.spr_margin`, default 0.1).
pub(crate) fn feedthrough_choice(
    d: Option<&FeedthroughSpec>,
    spr_margin: Option<f64>,
    field: &str,
) -> Result<Feedthrough> {
    let spr_margin = spr_margin.unwrap_or(DEFAULT_SPR_MARGIN);
    if !spr_margin.is_finite() || spr_margin <= 0.0 {
        return Err(Error::invalid(
            "controller.spr_margin",
            "must be a positive number",
        ));
    }
    Ok(match d {
        None => Feedthrough::Paper,
        Some(FeedthroughSpec::Value(v)) => {
            check_finite(field, &[*v])?;
            Feedthrough::Value(*v)
        }
        Some(FeedthroughSpec::Name(FeedthroughName::Paper)) => Feedthrough::Paper,
        Some(FeedthroughSpec::Name(FeedthroughName::Spr)) => {
            Feedthrough::Spr { margin: spr_margin }
        }
    })
}

/// `Gamma` from a number, a list or a matrix; symmetric positive definite.
pub fn gamma_matrix(g: Option<&GammaSpec>, nb: usize) -> Result<DMatrix<f64>> {
    let field = "controller.gamma";
    let m = match g {
        None => DMatrix::identity(nb, nb) * 0.1,
        Some(GammaSpec::Scalar(s)) => {
            check_gamma_scalar(*s)?;
            DMatrix::identity(nb, nb) * *s
        }
        Some(GammaSpec::Diagonal(v)) => {
            if v.len() != nb {
                return Err(Error::invalid(
                    field,
                    format!("has {} values for {nb} basis functions", v.len()),
                ));
            }
            check_finite(field, v)?;
            DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(v))
        }
        Some(GammaSpec::Full(rows)) => {
            if rows.len() != nb || rows.iter().any(|r| r.len() != nb) {
                return Err(Error::invalid(
                    field,
                    format!("must be a {nb} x {nb} matrix"),
                ));
            }
            let flat: Vec<f64> = rows.iter().flatten().copied().collect();
            check_finite(field, &flat)?;
            let m = DMatrix::from_row_slice(nb, nb, &flat);
            if (&m - m.transpose()).amax() > 1e-12 * m.amax().max(1.0) {
                return Err(Error::invalid(field, "not symmetric"));
            }
            m
        }
    };
    if nb > 0 {
        let min_eig = m
            .clone()
            .symmetric_eigenvalues()
            .iter()
            .fold(f64::INFINITY, |a, &b| a.min(b));
        if !(min_eig > 0.0) {
            return Err(Error::invalid(
                field,
                format!("not positive definite (smallest eigenvalue {min_eig})"),
            ));
        }
    }
    Ok(m)
}

/// The safeguard options, validated (one check for every plant kind).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Safeguarded {
    pub leakage: Option<f64>,
    pub dead_zone: Option<f64>,
    pub projection: Option<(Vec<f64>, Vec<f64>)>,
    pub u_limits: Option<(f64, f64)>,
}

/// Validates the safeguards against `theta0` (its length is the number of
/// basis functions).
pub(crate) fn safeguards_of(
    leakage: Option<f64>,
    dead_zone: Option<f64>,
    projection: Option<&ProjectionSpec>,
    u_limits: Option<&[f64]>,
    theta0: &[f64],
) -> Result<Safeguarded> {
    let nb = theta0.len();
    let leakage = leakage_of(leakage)?;
    let dead_zone = dead_zone_of(dead_zone)?;
    let projection = match projection {
        None => None,
        Some(p) => {
            if p.min.len() != nb || p.max.len() != nb {
                return Err(Error::invalid(
                    "controller.projection",
                    format!("min and max need {nb} values each (one per basis function)"),
                ));
            }
            for (i, (lo, hi)) in p.min.iter().zip(&p.max).enumerate() {
                let bad = lo.is_nan()
                    || hi.is_nan()
                    || lo > hi
                    || *lo == f64::INFINITY
                    || *hi == f64::NEG_INFINITY;
                if bad {
                    return Err(Error::invalid(
                        "controller.projection",
                        format!("min[{i}], max[{i}] = {lo}, {hi} are empty or not numbers"),
                    ));
                }
                check_within_projection(i, theta0[i], *lo, *hi)?;
            }
            Some((p.min.clone(), p.max.clone()))
        }
    };
    let u_limits = match u_limits {
        None => None,
        Some(v) => {
            if v.len() != 2 {
                return Err(Error::invalid("controller.u_limits", "needs [lo, hi]"));
            }
            if v[0].is_nan() || v[1].is_nan() || v[0] >= v[1] {
                return Err(Error::invalid(
                    "controller.u_limits",
                    format!("[{}, {}] is empty", v[0], v[1]),
                ));
            }
            Some((v[0], v[1]))
        }
    };
    Ok(Safeguarded {
        leakage,
        dead_zone,
        projection,
        u_limits,
    })
}

/// A reference of docs/scenario-format.md for one channel (`field` names it
/// in errors of its own, e.g. `reference[2]`).
pub(crate) fn reference_of(
    r: &ReferenceSpec,
    field: &str,
    load_csv: &CsvLoader<'_>,
) -> Result<Reference> {
    reference(r, field, load_csv)
}

/// A disturbance of docs/scenario-format.md for one channel.
pub(crate) fn disturbance_of(d: &DisturbanceSpec, field: &str) -> Result<Disturbance> {
    disturbance(d, field)
}

/// The one check of a gain vector for a law (at least `n` and at most
/// [`MAX_TAPS`] gains, not all zero for a law that learns only from `K E`)
/// and its feedthrough `d` (None where undefined and the law does not need
/// it); used when a scenario is read and when a sweep replaces its gains.
pub(crate) fn gains_and_feedthrough(
    law: LawKind,
    gains: &[f64],
    n: usize,
    d_choice: Feedthrough,
) -> Result<Option<f64>> {
    // (The model itself only for `d = spr`: a sweep point's gains and `d`
    // are checked without the heap.)
    crate::gains::check_gains(gains, "controller.gains")?;
    if gains.len() < n {
        return Err(Error::invalid(
            "controller.gains",
            format!(
                "{} gains for a plant of order {n}: at least {n} are needed",
                gains.len()
            ),
        ));
    }
    if gains.len() > MAX_TAPS {
        return Err(Error::invalid(
            "controller.gains",
            format!("at most {MAX_TAPS} gains"),
        ));
    }
    if law.needs_feedback() && gains.iter().all(|&k| k == 0.0) {
        return Err(Error::invalid(
            "controller.gains",
            format!(
                "all zero: the {} law learns only from the feedback error K E, which is then always 0",
                law.name()
            ),
        ));
    }
    let d = match d_choice {
        Feedthrough::Paper => crate::gains::paper_feedthrough_of(gains),
        Feedthrough::Value(v) => Ok(v),
        Feedthrough::Spr { .. } => ErrorModel::new(gains)?.feedthrough(d_choice),
    };
    match d {
        Ok(d) => Ok(Some(d)),
        Err(e) if law.uses_d() => Err(Error::invalid("controller.d", e.to_string())),
        Err(_) => Ok(None),
    }
}
