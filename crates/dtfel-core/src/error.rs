//! The one error type of the crate: every constructor that can receive bad
//! input returns `Result<_, CoreError>` instead of panicking.

use core::fmt;

/// Why a controller part could not be built. Each variant names the field
/// (`"gains"`, `"gamma"`, `"mu"`, ...) so a configuration front end can report it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CoreError {
    /// A value is NaN or infinite where a finite number is required.
    NonFinite {
        /// The offending field.
        field: &'static str,
    },
    /// A number lies outside its admissible range (`range` spells it, e.g. `"(0, 2)"`).
    OutOfRange {
        /// The offending field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The admissible range in interval notation.
        range: &'static str,
    },
    /// A full adaptation gain matrix is not symmetric.
    NotSymmetric {
        /// The offending field.
        field: &'static str,
    },
    /// The adaptation gain is not positive definite (its Cholesky factorisation
    /// failed); `min_eigenvalue` is its smallest eigenvalue (NaN if that could not be computed).
    NotPositiveDefinite {
        /// The offending field.
        field: &'static str,
        /// Smallest eigenvalue of the (symmetric) matrix.
        min_eigenvalue: f64,
    },
    /// A box (projection bounds or saturation limits) has `min > max` in component `index`
    /// (or a NaN bound).
    EmptyInterval {
        /// The offending field.
        field: &'static str,
        /// The component (0 for scalar limits).
        index: usize,
    },
    /// The initial estimate `theta0` lies outside the projection box in component `index`.
    InitialOutsideProjection {
        /// The component.
        index: usize,
    },
    /// More initial errors were given than the error state can hold before the
    /// first sample is pushed (`max = M - 1`).
    TooManyInitialErrors {
        /// Number of values given.
        given: usize,
        /// Maximum accepted.
        max: usize,
    },
    /// The law learns from the feedback error `K E` but all gains are zero:
    /// there is nothing to learn from.
    NoFeedback,
    /// More entries than the controller's fixed capacity holds (channels `P`, taps `M`,
    /// basis functions `N`), or none where at least one is needed.
    Capacity {
        /// What was counted (`"channels"`, `"gains"`, `"basis"`, `"channel"`).
        field: &'static str,
        /// Number given.
        given: usize,
        /// Most accepted.
        max: usize,
    },
    /// A list has the wrong length for the controller's channels or basis functions.
    Length {
        /// The offending field.
        field: &'static str,
        /// Length given.
        given: usize,
        /// Length required.
        expected: usize,
    },
    /// The law uses the model error `v` or the error model, which exist only for
    /// normal-form channels, and the controller sees measured outputs only.
    NeedsNormalForm {
        /// The law's name.
        law: &'static str,
    },
    /// The law is defined for one channel only.
    SingleChannelOnly {
        /// The law's name.
        law: &'static str,
    },
    /// Two settings that cannot both be given (the second would have no effect or contradict the first).
    Conflict {
        /// The offending field.
        field: &'static str,
        /// What it conflicts with.
        with: &'static str,
    },
}

impl fmt::Display for CoreError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            CoreError::NonFinite { field } => write!(f, "{field}: not a finite number"),
            CoreError::OutOfRange {
                field,
                value,
                range,
            } => write!(f, "{field}: {value} outside {range}"),
            CoreError::NotSymmetric { field } => write!(f, "{field}: not symmetric"),
            CoreError::NotPositiveDefinite {
                field,
                min_eigenvalue,
            } => write!(
                f,
                "{field}: not positive definite (smallest eigenvalue {min_eigenvalue})"
            ),
            CoreError::EmptyInterval { field, index } => {
                write!(f, "{field}: lower bound above upper bound at index {index}")
            }
            CoreError::InitialOutsideProjection { index } => {
                write!(f, "theta0: component {index} outside the projection bounds")
            }
            CoreError::TooManyInitialErrors { given, max } => write!(
                f,
                "initial errors: {given} given, at most {max} fit before the first sample"
            ),
            CoreError::NoFeedback => write!(
                f,
                "gains: all zero, the law learns from the feedback error K E and would never adapt"
            ),
            CoreError::Capacity { field, given, max } => {
                if given == 0 {
                    write!(f, "{field}: none given, at least 1 needed")
                } else {
                    write!(f, "{field}: {given} given, at most {max} supported")
                }
            }
            CoreError::Length {
                field,
                given,
                expected,
            } => write!(f, "{field}: {given} values given, {expected} expected"),
            CoreError::NeedsNormalForm { law } => write!(
                f,
                "law: {law} needs normal-form channels (it uses the model error v), the plant has measured outputs only"
            ),
            CoreError::SingleChannelOnly { law } => {
                write!(f, "law: {law} is defined for one channel only")
            }
            CoreError::Conflict { field, with } => {
                write!(f, "{field}: given together with {with}")
            }
        }
    }
}

impl core::error::Error for CoreError {}

/// `Ok(x)` if `x` is finite, else [`CoreError::NonFinite`].
pub(crate) fn finite(field: &'static str, x: f64) -> Result<f64, CoreError> {
    if x.is_finite() {
        Ok(x)
    } else {
        Err(CoreError::NonFinite { field })
    }
}
