//! Linear time-invariant tools: polynomials, transfer functions, state space,
//! Jury's test (docs/theory.md).

pub(crate) mod chebyshev;
mod jury;
mod poly;
pub(crate) mod roots;
mod ss;
mod tf;

pub use jury::{is_schur, jury_reflection_coefficients};
pub use poly::Poly;
pub use ss::{StateSpace, characteristic_polynomial};
pub use tf::{TransferFunction, unit};

/// Complex numbers (re-exported from `num-complex`).
pub use num_complex::Complex64;
