//! The library's one error type.

use thiserror::Error;

/// Everything the library can refuse or fail at.
///
/// Every variant that comes from user input names the argument or field it is
/// about, so a caller can print one line that tells the user what to fix.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// An input value is not acceptable (`field: reason`).
    #[error("{field}: {reason}")]
    Invalid {
        /// The argument or field the problem is in (e.g. `den`, `controller.gamma`).
        field: String,
        /// What is wrong with it, in a few words.
        reason: String,
    },
    /// Text that could not be read as the expected format (e.g. TOML syntax),
    /// with the line where it can be named.
    #[error("{0}")]
    Syntax(String),
    /// A transfer function whose numerator degree exceeds its denominator degree.
    #[error("transfer function is improper: numerator degree {num} > denominator degree {den}")]
    Improper {
        /// Degree of the numerator.
        num: usize,
        /// Degree of the denominator.
        den: usize,
    },
    /// The paper's feedthrough `d = c (A + I)^-1 b` (eq. 20) is undefined because `A + I` is singular.
    #[error("d = c (A + I)^-1 b is undefined: A + I is singular (a pole at z = -1)")]
    SingularFeedthrough,
    /// A quantity is unbounded or undefined because of poles on the unit circle.
    #[error("{what} is undefined: the system has poles on the unit circle")]
    UnitCirclePoles {
        /// The quantity that could not be computed.
        what: String,
    },
    /// A numerical routine did not converge.
    #[error("{0} did not converge")]
    NotConverged(String),
    /// The problem is too ill-conditioned for a trustworthy answer.
    #[error("ill-conditioned: {0}")]
    IllConditioned(String),
    /// The request cannot be satisfied (with the reason).
    #[error("infeasible: {0}")]
    Infeasible(String),
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = core::result::Result<T, E>;

/// Checks that every value is finite, naming the field and the index of the first bad one.
pub fn check_finite(field: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::invalid(
            field,
            format!("value {} at position {} is not finite", values[i], i + 1),
        )),
    }
}
