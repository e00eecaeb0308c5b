//! The scenario file's data model (docs/scenario-format.md), as plain serde types.
//!
//! Every section rejects unknown fields. Parsing text (TOML) is the binary's
//! job; [`Scenario::from_spec`](super::Scenario::from_spec) validates the
//! values and names the field of the first problem.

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
    /// Relative degree `n`.
    pub order: usize,
    /// The known part `f0` (default `"0"`).
    #[serde(default)]
    pub known: Option<String>,
    /// The plant's basis functions `phi_p`.
    #[serde(default)]
    pub basis: Vec<String>,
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
    Name(String),
    /// A number.
    Value(f64),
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
    pub law: String,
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
    /// The controller's basis (default: the plant's).
    #[serde(default)]
    pub basis: Option<Vec<String>>,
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
