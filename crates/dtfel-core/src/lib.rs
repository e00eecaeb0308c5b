//! # dtfel-core
//!
//! The discrete-time feedback error learning (DTFEL) controller step of
//! Wongsura & Kongprawechnon, "Discrete-Time Feedback Error Learning and
//! Nonlinear Adaptive Controller" (ECTI 2007), as corrected by the project's
//! specification: `#![no_std]`, no allocation, fixed sizes through const
//! generics (`M` error taps, `N` basis functions).
//!
//! The plant (relative degree `n`) is `y(k+n) = f0(k) + theta^T phi(k) + u(k) + w(k)`.
//! The controller (eq. 7) applies
//!
//! `u(k) = x_d(k+n) - f0(k) - phi(k)^T theta^(k) - K E(k) + u_ad(k)`
//!
//! with `u_ff = -f0 - phi^T theta^` (eq. 9, 11), `u_fb = K E` (eq. 10, 14) and the
//! law's `u_ad`; the error state `E(k) = [e(k+n-m), ..., e(k+n-1)]` (newest last,
//! `K1` on the oldest sample) obeys the error model of eq. (12, 13),
//! `E(k+1) = A E(k) + b v(k)`, `v(k) = e(k+n) + K E(k)`.
//!
//! * [`ErrorFilter`]: gains and error state; [`AdaptationGain`]: `Gamma`;
//! * [`Law`]: the two moments of a step (`control` at `k`, `learn` when `v(k)`
//!   arrives at `k+1`); laws [`Fel`], [`Composite`], [`NormalizedGradient`],
//!   [`InverseModel`], [`AugmentedFel`], [`Fixed`];
//! * [`Safeguards`]: normalisation, leakage, projection, dead zone, saturation,
//!   applied in one place for every law;
//! * [`Controller`]: owns them all; [`Controller::step`] takes what a real loop has
//!   at time `k` ([`StepInput`]) and returns `u(k)`; [`Controller::report`] gives
//!   the trace values.
//!
//! ## A minimal real-time loop
//!
//! The plant here is simulated inline (it would be the sensor and actuator on a
//! target): `y(k+1) = -0.5 y(k) + 0.1 sin(u(k-1)) + u(k)` (`n = 1`), known part
//! `f0 = -0.5 y(k)`, one basis function `sin(u(k-1))` with unknown weight `0.1`.
//!
//! ```
//! use dtfel_core::{AdaptationGain, Composite, Controller, StepInput};
//! use nalgebra::SVector;
//!
//! # fn main() -> Result<(), dtfel_core::CoreError> {
//! // Gains K = [K1, K2], K1 on the oldest error sample: e(k+1) = -1.0 e(k) - 0.8 e(k-1) + v.
//! let mut ctl: Controller<Composite, 2, 1> = Controller::new(
//!     [0.8, 1.0],
//!     AdaptationGain::scalar(0.1)?,
//!     Composite::new(0.25)?, // feedthrough d = c (A + I)^-1 b = 0.25 (eq. 20)
//! )?;
//! let reference = |k: u64| (2.0 * core::f64::consts::PI * k as f64 / 100.0).sin();
//! let (mut y, mut u_prev) = (0.0_f64, 0.0_f64);
//! for k in 0..2000u64 {
//!     // At time k: measure y(k), evaluate the known part and the basis.
//!     let input = StepInput {
//!         x_n: y,
//!         x_d: reference(k),
//!         x_d_preview: reference(k + 1),
//!         f0: -0.5 * y,
//!         phi: SVector::from([u_prev.sin()]),
//!     };
//!     let u = ctl.step(&input); // allocation-free
//!     // Apply u (the plant moves to y(k+1)).
//!     y = -0.5 * y + 0.1 * u_prev.sin() + u;
//!     u_prev = u;
//! }
//! assert!((ctl.theta_hat()[0] - 0.1).abs() < 0.01);
//! assert!((y - reference(2000)).abs() < 1e-3);
//! # Ok(())
//! # }
//! ```
//!
//! The step order (what traces are compared against) is documented on
//! [`Controller`]; the laws' update equations on their types.

#![no_std]
#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod controller;
mod error;
mod filter;
mod gain;
mod law;
mod regressor;
mod safeguards;

pub use controller::{Controller, LearnReport, StepInput, StepReport};
pub use error::CoreError;
pub use filter::ErrorFilter;
pub use gain::AdaptationGain;
pub use law::{
    AugmentedFel, Composite, Fel, Fixed, InverseModel, Law, NormalizedGradient, Sample, Update,
};
pub use nalgebra;
pub use regressor::{
    ErrorStructure, MAX_BASIS, MAX_CHANNELS, MAX_TAPS, RegressorController, RegressorGain,
    RegressorInput, RegressorLaw, RegressorReport,
};
pub use safeguards::Safeguards;
