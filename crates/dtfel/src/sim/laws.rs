//! The simulator's law: every core law behind one type, plus the
//! simulation-only `oracle` law (it needs the true `theta`).

use super::scenario::{ControllerConfig, LawKind};
use crate::error::{Error, Result};
use dtfel_core::nalgebra::SVector;
use dtfel_core::{
    AugmentedFel, Composite, Fel, Fixed, InverseModel, Law, NormalizedGradient, Sample, Update,
};

/// The `oracle` law (docs/theory.md): the law the paper's Lyapunov theorem covers.
///
/// `e1(k) = (K E(k) - d phi^T theta~(k)) / (1 - alpha d g(k))`, `u_ad = alpha g e1(k)`,
/// `theta^(k+1) = theta^(k) + Gamma phi(k) e1(k)`. It needs `theta~ = theta^ - theta`,
/// so it exists only in simulation.
#[derive(Debug, Clone, Copy)]
pub struct Oracle<const N: usize> {
    alpha: f64,
    d: f64,
    theta: SVector<f64, N>,
    e1: f64,
}

impl<const N: usize> Oracle<N> {
    /// An oracle knowing the true `theta`.
    pub fn new(alpha: f64, d: f64, theta: SVector<f64, N>) -> Self {
        Self {
            alpha,
            d,
            theta,
            e1: 0.0,
        }
    }
}

impl<const M: usize, const N: usize> Law<M, N> for Oracle<N> {
    fn control(&mut self, s: &Sample<'_, M, N>) -> f64 {
        let theta_tilde = s.theta_hat - self.theta;
        let denom = 1.0 - self.alpha * self.d * s.g;
        self.e1 = (s.feedback - self.d * s.phi.dot(&theta_tilde)) / denom;
        self.alpha * s.g * self.e1
    }

    fn learn(&mut self, s: &Sample<'_, M, N>, v: f64) -> Option<Update<N>> {
        Some(Update {
            delta: s.adaptation_gain.apply(s.phi) * self.e1,
            signal: self.e1,
            e1: Some(self.e1),
            v: Some(v),
        })
    }

    fn reset(&mut self) {
        self.e1 = 0.0;
    }
}

/// Any law of docs/theory.md, for `M` taps and `N` basis functions.
#[derive(Debug, Clone, Copy)]
pub enum AnyLaw<const M: usize, const N: usize> {
    /// `fel`.
    Fel(Fel),
    /// `composite`.
    Composite(Composite),
    /// `oracle`.
    Oracle(Oracle<N>),
    /// `normalized-gradient`.
    NormalizedGradient(NormalizedGradient),
    /// `augmented-fel`.
    AugmentedFel(AugmentedFel<M, N>),
    /// `inverse-model`.
    InverseModel(InverseModel),
    /// `fixed`.
    Fixed(Fixed),
}

impl<const M: usize, const N: usize> AnyLaw<M, N> {
    /// The law of a controller configuration; `theta` is the plant's (for the oracle).
    pub fn new(c: &ControllerConfig, theta: &[f64]) -> Result<Self> {
        let core = |e: dtfel_core::CoreError| Error::invalid("controller", e.to_string());
        let need_d = || {
            c.d.ok_or_else(|| Error::invalid("controller.d", "undefined for these gains"))
        };
        Ok(match c.law {
            LawKind::Fel => AnyLaw::Fel(Fel::new(c.alpha).map_err(core)?),
            LawKind::Composite { aux: false } => {
                AnyLaw::Composite(Composite::new(need_d()?).map_err(core)?)
            }
            LawKind::Composite { aux: true } => {
                AnyLaw::Composite(Composite::with_aux(need_d()?, c.alpha).map_err(core)?)
            }
            // The scenario refuses an oracle whose basis is not the plant's,
            // so `theta` has N entries.
            LawKind::Oracle => AnyLaw::Oracle(Oracle::new(
                c.alpha,
                need_d()?,
                SVector::<f64, N>::from_fn(|i, _| theta.get(i).copied().unwrap_or(0.0)),
            )),
            LawKind::NormalizedGradient => {
                AnyLaw::NormalizedGradient(NormalizedGradient::new(c.mu).map_err(core)?)
            }
            LawKind::AugmentedFel => AnyLaw::AugmentedFel(AugmentedFel::new(c.mu).map_err(core)?),
            LawKind::InverseModel => AnyLaw::InverseModel(InverseModel::new()),
            LawKind::Fixed => AnyLaw::Fixed(Fixed),
        })
    }
}

macro_rules! each_law {
    ($self:ident, $l:ident => $e:expr) => {
        match $self {
            AnyLaw::Fel($l) => $e,
            AnyLaw::Composite($l) => $e,
            AnyLaw::Oracle($l) => $e,
            AnyLaw::NormalizedGradient($l) => $e,
            AnyLaw::AugmentedFel($l) => $e,
            AnyLaw::InverseModel($l) => $e,
            AnyLaw::Fixed($l) => $e,
        }
    };
}

impl<const M: usize, const N: usize> Law<M, N> for AnyLaw<M, N> {
    #[inline(always)]
    fn control(&mut self, s: &Sample<'_, M, N>) -> f64 {
        each_law!(self, l => Law::<M, N>::control(l, s))
    }
    #[inline(always)]
    fn learn(&mut self, s: &Sample<'_, M, N>, v: f64) -> Option<Update<N>> {
        each_law!(self, l => Law::<M, N>::learn(l, s, v))
    }
    fn reset(&mut self) {
        each_law!(self, l => Law::<M, N>::reset(l))
    }
    fn needs_feedback(&self) -> bool {
        each_law!(self, l => Law::<M, N>::needs_feedback(l))
    }
}
