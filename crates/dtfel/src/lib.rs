//! # dtfel
//!
//! Discrete-time feedback error learning (Wongsura & Kongprawechnon, 2007):
//! the analysis that decides when the adaptive controller is stable.
//!
//! - [`lti`]: polynomials, transfer functions, state space, Jury's test;
//! - [`passivity`]: exact PR/SPR decisions, KYP certificates, Theorem 2;
//! - [`gains`]: the error model of a gain vector, feedthrough choices, gain regions;
//! - [`report`]: the JSON objects of the analysis interfaces;
//! - [`text`]: the guard every front end puts on a message line.
//!
//! Pure computation: this crate never prints and never touches files.
#![warn(missing_docs)]
// `!(x > 0.0)` is deliberate: it is true for NaN as well.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

mod error;
pub mod gains;
pub mod lti;
pub mod paper;
pub mod passivity;
pub mod plant;
pub mod report;
pub mod sim;
pub mod study;
#[doc(hidden)]
pub mod test_support;
pub mod text;

pub use error::{Error, FieldPath, Result, Segment, check_finite};
