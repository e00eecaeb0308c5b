//! Plants of docs/theory.md: relative degree `n`, state `x(k) = [y(k) .. y(k+n-1)]`,
//!
//! ```text
//! y(k+n) = f(k) + u(k) + w(k),    f = f0 + theta^T phi_p,
//! ```
//!
//! with `f0` and the basis `phi_p` given as expressions ([`ExprPlant`]) or as a
//! Rust closure ([`FnPlant`]).

pub mod basis;
pub mod expr;
pub mod general;
mod history;
pub mod ode;
pub mod tape;

pub use expr::{Expr, FnNames, Names, OrderNames, Signals, SlotSignals, Var};
pub use general::{GeneralKind, GeneralPlant, GeneralPlantText, Integrator};
pub use history::{DesiredSignals, History, Ring};

use crate::error::{Error, Result, check_finite};

/// A plant of the docs/theory.md class.
pub trait Plant {
    /// Relative degree `n >= 1`.
    fn order(&self) -> usize;
    /// How far back the plant reads `y` and `u` (`(y_lag, u_lag)`).
    fn lags(&self) -> (usize, usize);
    /// `y(k+n) = f(k) + u(k) + w(k)` given the history at time `k`.
    fn next_output(&self, history: &History, u: f64, w: f64) -> f64;
}

/// A plant whose known part and basis are expressions (docs/scenario-format.md names).
#[derive(Debug, Clone)]
pub struct ExprPlant {
    order: usize,
    known: Expr,
    basis: Vec<Expr>,
    theta: Vec<f64>,
}

impl ExprPlant {
    /// Compiles a plant. Errors name `plant.known`, `plant.basis[i]`, `plant.theta`.
    pub fn new(order: usize, known: &str, basis: &[String], theta: &[f64]) -> Result<Self> {
        if order == 0 {
            return Err(Error::invalid("plant.order", "must be at least 1"));
        }
        if order > 16 {
            return Err(Error::invalid("plant.order", "at most 16"));
        }
        let known = Expr::compile("plant.known", known, order)?;
        let basis = basis
            .iter()
            .enumerate()
            .map(|(i, b)| Expr::compile(&format!("plant.basis[{i}]"), b, order))
            .collect::<Result<Vec<_>>>()?;
        if theta.len() != basis.len() {
            return Err(Error::invalid(
                "plant.theta",
                format!(
                    "has {} values for {} basis functions",
                    theta.len(),
                    basis.len()
                ),
            ));
        }
        check_finite("plant.theta", theta)?;
        Ok(Self {
            order,
            known,
            basis,
            theta: theta.to_vec(),
        })
    }

    /// The known part `f0`.
    pub fn known(&self) -> &Expr {
        &self.known
    }

    /// The basis `phi_p`.
    pub fn basis(&self) -> &[Expr] {
        &self.basis
    }

    /// The true parameters `theta`.
    pub fn theta(&self) -> &[f64] {
        &self.theta
    }

    /// The true parameters, to set one in place (a study point; the caller
    /// checks the value as [`new`](Self::new) does: finite).
    pub(crate) fn theta_mut(&mut self) -> &mut [f64] {
        &mut self.theta
    }
}

impl Plant for ExprPlant {
    fn order(&self) -> usize {
        self.order
    }

    fn lags(&self) -> (usize, usize) {
        let all = std::iter::once(&self.known).chain(self.basis.iter());
        all.fold((0, 0), |(y, u), e| {
            (y.max(e.max_y_lag()), u.max(e.max_u_lag()))
        })
    }

    #[inline]
    fn next_output(&self, h: &History, u: f64, w: f64) -> f64 {
        let mut f = self.known.eval(h);
        for (b, t) in self.basis.iter().zip(&self.theta) {
            f += t * b.eval(h);
        }
        f + u + w
    }
}

/// A plant given by a closure `f(history) -> f(k)` (the `f0 + theta^T phi_p` part):
/// `y(k+n) = f(history) + u + w`.
pub struct FnPlant<F: Fn(&History) -> f64> {
    order: usize,
    lags: (usize, usize),
    f: F,
}

impl<F: Fn(&History) -> f64> FnPlant<F> {
    /// A closure plant of relative degree `order` reading back `lags = (y_lag, u_lag)`.
    pub fn new(order: usize, lags: (usize, usize), f: F) -> Self {
        Self { order, lags, f }
    }
}

impl<F: Fn(&History) -> f64> Plant for FnPlant<F> {
    fn order(&self) -> usize {
        self.order
    }
    fn lags(&self) -> (usize, usize) {
        self.lags
    }
    fn next_output(&self, h: &History, u: f64, w: f64) -> f64 {
        (self.f)(h) + u + w
    }
}
