//! Plants of SPEC §2: `y(k+n) = f0 + theta^T phi_p + u(k) + w(k)`.

pub mod expr;

pub use expr::{Expr, Signals, Var};
