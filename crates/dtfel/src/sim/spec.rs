//! The scenario file's data model (docs/scenario-format.md), as plain serde types.
//!
//! Every section rejects unknown fields. Parsing text (TOML) is the binary's
//! job; [`Scenario::from_spec`](super::Scenario::from_spec) validates the
//! values and names the field of the first problem.

pub use crate::plant::basis::{BasisEntry, PolyFamily, RbfFamily};
use serde::{Deserialize, Serialize};

/// A whole scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Name (used for output folders and titles).
    #[serde(default)]
    pub name: Option<String>,
    /// Number of time steps.
    pub steps: u64,
    /// `|y|` above this ends the run as diverged (default 1e6).
    #[serde(default)]
    pub divergence_limit: Option<f64>,
    /// The plant.
    pub plant: PlantSpec,
    /// The reference `x_d` (default: constant 0).
    #[serde(default)]
    pub reference: Option<ReferenceSpec>,
    /// The disturbance `w` (default: none).
    #[serde(default)]
    pub disturbance: Option<DisturbanceSpec>,
    /// The controller.
    pub controller: ControllerSpec,
    /// Trace output options.
    #[serde(default)]
    pub output: Option<OutputSpec>,
}

/// `[plant]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// `normal-form` (the default; `discrete` and `continuous` plants are
    /// [`GeneralScenarioSpec`]s).
    #[serde(default)]
    pub kind: Option<PlantKindSpec>,
    /// Relative degree `n`.
    pub order: usize,
    /// The known part `f0` (default `"0"`).
    #[serde(default)]
    pub known: Option<String>,
    /// The plant's basis functions `phi_p` (expressions or families).
    #[serde(default)]
    pub basis: Vec<BasisEntry>,
    /// The true parameters (one per basis function).
    #[serde(default)]
    pub theta: Vec<f64>,
    /// `x(0) = [y(0) .. y(n-1)]` (default zeros).
    #[serde(default)]
    pub initial: Option<Vec<f64>>,
}

/// `[reference]`, by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// `value` (default 0; `amplitude` is accepted as the same field, as a
    /// constant disturbance spells it).
    Constant {
        /// The value.
        #[serde(default, alias = "amplitude")]
        value: f64,
    },
    /// `initial` before `start`, `initial + amplitude` after.
    Step {
        /// Height (default 1).
        #[serde(default = "one")]
        amplitude: f64,
        /// Step time (default 0).
        #[serde(default)]
        start: u64,
        /// Value before the step (default 0).
        #[serde(default)]
        initial: f64,
    },
    /// `offset + amplitude sin(2 pi k / period + phase)`.
    Sine {
        /// Amplitude (default 1).
        #[serde(default = "one")]
        amplitude: f64,
        /// Period in steps.
        period: f64,
        /// Phase (rad, default 0).
        #[serde(default)]
        phase: f64,
        /// Offset (default 0).
        #[serde(default)]
        offset: f64,
    },
    /// Square wave.
    Square {
        /// Amplitude (default 1).
        #[serde(default = "one")]
        amplitude: f64,
        /// Period in steps.
        period: f64,
        /// Offset (default 0).
        #[serde(default)]
        offset: f64,
    },
    /// An expression in `k`.
    Expr {
        /// The expression.
        expr: String,
    },
    /// Values from a CSV file (one number per row, or the named column).
    Csv {
        /// Path (relative to the scenario file).
        file: String,
        /// Column name (default: the first column).
        #[serde(default)]
        column: Option<String>,
        /// Whether the first row is a header (default: when every cell of
        /// it is non-numeric).
        #[serde(default)]
        header: Option<bool>,
    },
}

/// `[disturbance]`, by `kind`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase", deny_unknown_fields)]
pub enum DisturbanceSpec {
    /// No disturbance.
    None {},
    /// Constant (`value` is accepted as the same field, as a constant
    /// reference spells it).
    Constant {
        /// The value.
        #[serde(alias = "value")]
        amplitude: f64,
    },
    /// `amplitude` for `start <= k < end`.
    Pulse {
        /// Height.
        amplitude: f64,
        /// First step.
        start: u64,
        /// First step after.
        end: u64,
    },
    /// `amplitude sin(2 pi k / period)`.
    Sine {
        /// Amplitude.
        amplitude: f64,
        /// Period in steps.
        period: f64,
    },
    /// Seeded uniform noise on `[-amplitude, amplitude]`.
    Noise {
        /// Half-width.
        amplitude: f64,
        /// Seed (default 0).
        #[serde(default)]
        seed: u64,
    },
    /// An expression in `k`.
    Expr {
        /// The expression.
        expr: String,
    },
}

/// The adaptation gain `Gamma`: a number, a list (diagonal) or a matrix.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GammaSpec {
    /// `gamma I`.
    Scalar(f64),
    /// `diag(list)`.
    Diagonal(Vec<f64>),
    /// A full symmetric matrix (rows).
    Full(Vec<Vec<f64>>),
}

/// The feedthrough `d`: `"paper"`, `"spr"` or a number.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum FeedthroughSpec {
    /// `"paper"` or `"spr"`.
    Name(FeedthroughName),
    /// A number.
    Value(f64),
}

/// The named feedthrough choices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum FeedthroughName {
    /// The paper's eq. (20), `d = c (A + I)^-1 b`.
    Paper,
    /// `d = d* + spr_margin`.
    Spr,
}

/// Box bounds for projection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProjectionSpec {
    /// Lower bounds, one per basis function.
    pub min: Vec<f64>,
    /// Upper bounds.
    pub max: Vec<f64>,
}

/// `[controller]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// `fel | composite | oracle | normalized-gradient | augmented-fel | inverse-model | fixed`.
    pub law: LawName,
    /// `K1 .. Km`, K1 on the oldest error sample.
    pub gains: Vec<f64>,
    /// Feedthrough (default `"paper"`).
    #[serde(default)]
    pub d: Option<FeedthroughSpec>,
    /// `alpha` (default -1).
    #[serde(default)]
    pub alpha: Option<f64>,
    /// `Gamma` (default 0.1).
    #[serde(default)]
    pub gamma: Option<GammaSpec>,
    /// Step size of `normalized-gradient` and `augmented-fel` (default 0.5).
    #[serde(default)]
    pub mu: Option<f64>,
    /// The margin of `d = "spr"` (default 0.1).
    #[serde(default)]
    pub spr_margin: Option<f64>,
    /// `composite` with the auxiliary `u_ad = alpha g e1(k-1)`.
    #[serde(default)]
    pub aux: Option<bool>,
    /// The controller's basis (default: the plant's): expressions, or
    /// `{ rbf = .. }` / `{ poly = .. }` families expanded at load.
    #[serde(default)]
    pub basis: Option<Vec<BasisEntry>>,
    /// The controller's known part (default: the plant's).
    #[serde(default)]
    pub known: Option<String>,
    /// `theta^(0)` (default zeros).
    #[serde(default)]
    pub theta0: Option<Vec<f64>>,
    /// Divide updates by `1 + g`.
    #[serde(default)]
    pub normalize: Option<bool>,
    /// sigma-modification towards `theta0`.
    #[serde(default)]
    pub leakage: Option<f64>,
    /// Projection onto a box.
    #[serde(default)]
    pub projection: Option<ProjectionSpec>,
    /// Dead zone on the update's error signal.
    #[serde(default)]
    pub dead_zone: Option<f64>,
    /// Saturation `[lo, hi]` of `u`.
    #[serde(default)]
    pub u_limits: Option<Vec<f64>>,
}

/// `[output]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write every N-th trace row (default 1).
    #[serde(default)]
    pub every: Option<u64>,
}

fn one() -> f64 {
    1.0
}

/// The control laws' names in scenario files (docs/scenario-format.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LawName {
    /// `fel`.
    Fel,
    /// `composite`.
    Composite,
    /// `oracle`.
    Oracle,
    /// `normalized-gradient`.
    NormalizedGradient,
    /// `augmented-fel`.
    AugmentedFel,
    /// `inverse-model`.
    InverseModel,
    /// `fixed`.
    Fixed,
}

impl std::fmt::Display for LawName {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl LawName {
    /// Every law, in the order of docs/scenario-format.md.
    pub const ALL: [LawName; 7] = [
        LawName::Fel,
        LawName::Composite,
        LawName::Oracle,
        LawName::NormalizedGradient,
        LawName::AugmentedFel,
        LawName::InverseModel,
        LawName::Fixed,
    ];

    /// The law of a scenario-file name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.as_str() == s)
    }

    /// The name in scenario files.
    pub fn as_str(&self) -> &'static str {
        match self {
            LawName::Fel => "fel",
            LawName::Composite => "composite",
            LawName::Oracle => "oracle",
            LawName::NormalizedGradient => "normalized-gradient",
            LawName::AugmentedFel => "augmented-fel",
            LawName::InverseModel => "inverse-model",
            LawName::Fixed => "fixed",
        }
    }
}

/// `[plant] kind`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKindSpec {
    /// The normal form of docs/theory.md (the default).
    NormalForm,
    /// `x(k+1) = F(x, u, k)`, `y = h(x)`.
    Discrete,
    /// `M(x) dx/dt = F(x, u, t)`, `y = h(x)`, under a zero-order hold.
    Continuous,
}

/// One value, or one per channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum OneOrMany<T> {
    /// One (a one-channel plant).
    One(T),
    /// One per channel, in channel order.
    Many(Vec<T>),
}

impl<T: Clone> OneOrMany<T> {
    /// As a list.
    pub fn to_vec(&self) -> Vec<T> {
        match self {
            OneOrMany::One(t) => vec![t.clone()],
            OneOrMany::Many(v) => v.clone(),
        }
    }
}

/// `[plant] integrator` of a continuous plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "method", rename_all = "lowercase", deny_unknown_fields)]
pub enum IntegratorSpec {
    /// Classical Runge–Kutta with `substeps` per sample (default 10).
    Rk4 {
        /// Steps per sample.
        #[serde(default)]
        substeps: Option<u32>,
    },
    /// Adaptive Dormand–Prince 5(4) (defaults `rtol = 1e-9`, `atol = 1e-12`).
    Dopri5 {
        /// Relative tolerance.
        #[serde(default)]
        rtol: Option<f64>,
        /// Absolute tolerance.
        #[serde(default)]
        atol: Option<f64>,
    },
}

/// `[plant]` of a `discrete` or `continuous` plant (docs/plants.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneralPlantSpec {
    /// `discrete` or `continuous`.
    pub kind: PlantKindSpec,
    /// Sample time (required for continuous plants).
    #[serde(default)]
    pub dt: Option<f64>,
    /// State names.
    pub states: Vec<String>,
    /// Input names (`p`).
    pub inputs: Vec<String>,
    /// Output expressions (`p`; states, params and the clock).
    pub outputs: Vec<String>,
    /// `x(0)` (default zeros).
    #[serde(default)]
    pub initial: Option<Vec<f64>>,
    /// True parameter values (unknown to the controller).
    #[serde(default)]
    pub params: std::collections::BTreeMap<String, f64>,
    /// `[name, expression]` bindings, evaluated in order.
    #[serde(default, rename = "let")]
    pub lets: Vec<(String, String)>,
    /// The mass matrix (continuous; default identity).
    #[serde(default)]
    pub mass: Option<Vec<Vec<String>>>,
    /// `F(x, u, t)`, one per state (continuous).
    #[serde(default)]
    pub rates: Option<Vec<String>>,
    /// `x(k+1)`, one per state (discrete).
    #[serde(default)]
    pub next: Option<Vec<String>>,
    /// The integrator (continuous; default rk4 with 10 substeps).
    #[serde(default)]
    pub integrator: Option<IntegratorSpec>,
}

/// Gains: one list (one channel) or one list per channel.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GainsSpec {
    /// `K1 .. Km` of a one-channel plant.
    Flat(Vec<f64>),
    /// One gain vector per channel.
    PerChannel(Vec<Vec<f64>>),
}

/// `[controller]` of a `discrete` or `continuous` plant: the regressor form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneralControllerSpec {
    /// `fel`, `inverse-model` or `fixed` (the others need the normal form).
    pub law: LawName,
    /// `n_i` per channel: bounds the reference preview `r_i[k+n_i]`.
    pub relative_degree: OneOrMany<usize>,
    /// Gains per channel, K1 on the oldest measured error.
    pub gains: GainsSpec,
    /// `alpha` of `fel` (default -1).
    #[serde(default)]
    pub alpha: Option<f64>,
    /// `Gamma` (default 0.1).
    #[serde(default)]
    pub gamma: Option<GammaSpec>,
    /// `kappa`, one expression per channel (default zeros).
    #[serde(default)]
    pub feedforward: Option<OneOrMany<String>>,
    /// `W`: one row of `N` expressions per channel (a single row when `p = 1`).
    #[serde(default)]
    pub regressor: Option<GainsLike<String>>,
    /// `theta^(0)` (default zeros).
    #[serde(default)]
    pub theta0: Option<Vec<f64>>,
    /// `[name, expression]` bindings, evaluated in order before `kappa` and `W`.
    #[serde(default, rename = "let")]
    pub lets: Vec<(String, String)>,
    /// Divide updates by `1 + trace G`.
    #[serde(default)]
    pub normalize: Option<bool>,
    /// sigma-modification towards `theta0`.
    #[serde(default)]
    pub leakage: Option<f64>,
    /// Projection onto a box.
    #[serde(default)]
    pub projection: Option<ProjectionSpec>,
    /// Dead zone on the Euclidean norm of `u_fb`.
    #[serde(default)]
    pub dead_zone: Option<f64>,
    /// Saturation `[lo, hi]` of every `u_i`.
    #[serde(default)]
    pub u_limits: Option<Vec<f64>>,
}

/// A row (one channel) or rows (one per channel).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum GainsLike<T> {
    /// One row.
    Row(Vec<T>),
    /// One row per channel.
    Rows(Vec<Vec<T>>),
}

/// A scenario file with a `discrete` or `continuous` plant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneralScenarioSpec {
    /// Name.
    #[serde(default)]
    pub name: Option<String>,
    /// Number of samples.
    pub steps: u64,
    /// `|y_i|` above this ends the run as diverged (default 1e6).
    #[serde(default)]
    pub divergence_limit: Option<f64>,
    /// The plant.
    pub plant: GeneralPlantSpec,
    /// One reference per channel (`[[reference]]`; a single table when `p = 1`).
    #[serde(default)]
    pub reference: Option<OneOrMany<ReferenceSpec>>,
    /// One disturbance per channel, added to the input.
    #[serde(default)]
    pub disturbance: Option<OneOrMany<DisturbanceSpec>>,
    /// The controller.
    pub controller: GeneralControllerSpec,
    /// Trace output options.
    #[serde(default)]
    pub output: Option<OutputSpec>,
}

/// `[plant]` of a normal-form plant with `p` channels (docs/scenario-format.md,
/// "Channels"): `y_i(k+n_i) = f0_i(k) + phi_i(k)^T theta + u_i(k) + w_i(k)`,
/// every channel's basis row sharing one `theta`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelPlantSpec {
    /// `normal-form` (the default).
    #[serde(default)]
    pub kind: Option<PlantKindSpec>,
    /// `n_i` per channel (a list: its length is `p`).
    pub order: OneOrMany<usize>,
    /// `f0_i`, one expression per channel (default `"0"` each).
    #[serde(default)]
    pub known: Option<OneOrMany<String>>,
    /// `phi_i^T`, one row of `N` entries (expressions or families) per channel.
    #[serde(default)]
    pub basis: Option<GainsLike<BasisEntry>>,
    /// The true parameters (`N`, shared by every channel).
    #[serde(default)]
    pub theta: Vec<f64>,
    /// `[y_i(0) .. y_i(n_i-1)]` per channel (default zeros).
    #[serde(default)]
    pub initial: Option<GainsLike<f64>>,
}

/// `[controller]` of a normal-form plant with `p` channels: one gain vector and
/// one feedthrough per channel, `known` and `basis` per channel (default the
/// plant's), the rest shared.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelControllerSpec {
    /// `fel | composite | oracle | normalized-gradient | inverse-model | fixed`
    /// (`augmented-fel` takes one channel only).
    pub law: LawName,
    /// `K_i` per channel, K1 on the oldest error sample.
    pub gains: GainsSpec,
    /// `d` for every channel, or one per channel (default `"paper"`).
    #[serde(default)]
    pub d: Option<OneOrMany<FeedthroughSpec>>,
    /// `alpha` (default -1).
    #[serde(default)]
    pub alpha: Option<f64>,
    /// `Gamma` (default 0.1).
    #[serde(default)]
    pub gamma: Option<GammaSpec>,
    /// Step size of `normalized-gradient` (default 0.5).
    #[serde(default)]
    pub mu: Option<f64>,
    /// The margin of `d = "spr"` (default 0.1).
    #[serde(default)]
    pub spr_margin: Option<f64>,
    /// `composite` with the auxiliary `u_ad = alpha G e1(k-1)`.
    #[serde(default)]
    pub aux: Option<bool>,
    /// The controller's basis rows (default: the plant's).
    #[serde(default)]
    pub basis: Option<GainsLike<BasisEntry>>,
    /// The controller's known parts (default: the plant's).
    #[serde(default)]
    pub known: Option<OneOrMany<String>>,
    /// `theta^(0)` (default zeros).
    #[serde(default)]
    pub theta0: Option<Vec<f64>>,
    /// Divide updates by `1 + trace G`.
    #[serde(default)]
    pub normalize: Option<bool>,
    /// sigma-modification towards `theta0`.
    #[serde(default)]
    pub leakage: Option<f64>,
    /// Projection onto a box.
    #[serde(default)]
    pub projection: Option<ProjectionSpec>,
    /// Dead zone on the Euclidean norm of the law's error vector.
    #[serde(default)]
    pub dead_zone: Option<f64>,
    /// Saturation `[lo, hi]` of every `u_i`.
    #[serde(default)]
    pub u_limits: Option<Vec<f64>>,
}

/// A scenario file with a normal-form plant of `p` channels (`order` a list).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelScenarioSpec {
    /// Name.
    #[serde(default)]
    pub name: Option<String>,
    /// Number of time steps.
    pub steps: u64,
    /// `|y_i|` above this ends the run as diverged (default 1e6).
    #[serde(default)]
    pub divergence_limit: Option<f64>,
    /// The plant.
    pub plant: ChannelPlantSpec,
    /// One reference per channel (`[[reference]]`).
    #[serde(default)]
    pub reference: Option<OneOrMany<ReferenceSpec>>,
    /// One disturbance per channel, added to the channel's output equation.
    #[serde(default)]
    pub disturbance: Option<OneOrMany<DisturbanceSpec>>,
    /// The controller.
    pub controller: ChannelControllerSpec,
    /// Trace output options.
    #[serde(default)]
    pub output: Option<OutputSpec>,
}

/// The run-level settings every scenario file has (`name`, `steps`,
/// `divergence_limit`, `output`), whatever its plant.
pub trait RunSettingsSpec {
    /// `name`.
    fn name(&self) -> Option<&str>;
    /// `steps`.
    fn steps(&self) -> u64;
    /// `divergence_limit`.
    fn divergence_limit(&self) -> Option<f64>;
    /// `[output]`.
    fn output(&self) -> Option<&OutputSpec>;
}

macro_rules! run_settings_spec {
    ($($t:ty),*) => {$(
        impl RunSettingsSpec for $t {
            fn name(&self) -> Option<&str> {
                self.name.as_deref()
            }
            fn steps(&self) -> u64 {
                self.steps
            }
            fn divergence_limit(&self) -> Option<f64> {
                self.divergence_limit
            }
            fn output(&self) -> Option<&OutputSpec> {
                self.output.as_ref()
            }
        }
    )*};
}
run_settings_spec!(ScenarioSpec, GeneralScenarioSpec, ChannelScenarioSpec);
