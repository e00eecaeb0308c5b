//! The adaptation laws: the [`Law`] trait (the two moments of a time step) and
//! one type per law of docs/theory.md.

use nalgebra::{SMatrix, SVector};

use crate::error::{CoreError, finite};
use crate::gain::AdaptationGain;

/// What the controller knows about time `k` when a law is asked for `u_ad(k)`
/// ([`Law::control`]) and, one step later, when `v(k)` arrives ([`Law::learn`]).
///
/// In `learn`, every field still refers to time `k` (the sample being learned
/// from), in particular `theta_hat` is `theta^(k)`, the estimate that produced `u(k)`.
#[derive(Clone, Copy, Debug)]
pub struct Sample<'a, const M: usize, const N: usize> {
    /// The time index `k`.
    pub k: u64,
    /// The error state `E(k) = [e(k+n-m), ..., e(k+n-1)]`, newest last.
    pub error_state: &'a SVector<f64, M>,
    /// The feedback gains `K = [K1 .. Km]`, `K1` on the oldest sample.
    pub gains: &'a SVector<f64, M>,
    /// The feedback error `K E(k)` (`u_fb`, eq. 10).
    pub feedback: f64,
    /// The basis vector `phi(k)` as evaluated by the caller.
    pub phi: &'a SVector<f64, N>,
    /// `g(k) = phi(k)^T Gamma phi(k)`.
    pub g: f64,
    /// The estimate `theta^(k)` used in `u(k)`.
    pub theta_hat: &'a SVector<f64, N>,
    /// The adaptation gain `Gamma`.
    pub adaptation_gain: &'a AdaptationGain<N>,
}

/// A proposed parameter step, before the [`Safeguards`](crate::Safeguards):
/// `theta^(k+1) = theta^(k) + delta` (then normalisation, leakage, projection,
/// dead zone act on it in one place, the controller).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Update<const N: usize> {
    /// The raw increment `theta^(k+1) - theta^(k)` the law asks for.
    pub delta: SVector<f64, N>,
    /// The scalar error that drives the update; the dead zone compares `|signal|` with its width.
    pub signal: f64,
    /// The error `e1` used (eq. 12), if the law has one.
    pub e1: Option<f64>,
    /// The model error `v(k)` used, if the law uses it.
    pub v: Option<f64>,
}

/// An adaptation law, split into the two moments of a time step:
///
/// * [`control`](Law::control) at time `k`, with `E(k)`, `phi(k)`, `theta^(k)`
///   known, returns `u_ad(k)`;
/// * [`learn`](Law::learn) at time `k+1`, when `v(k) = e(k+n) + K E(k)` is known,
///   returns the step towards `theta^(k+1)` (or `None` for no update).
///
/// The trait is open: a law that needs information the controller does not have
/// (e.g. the simulation-only `oracle` law, which needs the true `theta`) holds it
/// itself. Every call to `learn` refers to the sample of the latest `control`.
pub trait Law<const M: usize, const N: usize> {
    /// `u_ad(k)` (the adaptive part of eq. 7, 8, without the reference `x_d(k+n)`).
    fn control(&mut self, sample: &Sample<'_, M, N>) -> f64;

    /// The parameter step for `theta^(k+1)` once `v(k)` is known.
    fn learn(&mut self, sample: &Sample<'_, M, N>, v: f64) -> Option<Update<N>>;

    /// Return to the state before the first step (filters and memories to zero).
    fn reset(&mut self) {}

    /// `true` if the law learns only through the feedback error `K E`, so that
    /// `K = 0` means it can never adapt (the controller then refuses the gains).
    fn needs_feedback(&self) -> bool {
        false
    }
}

fn check_alpha(alpha: f64) -> Result<f64, CoreError> {
    finite("alpha", alpha)
}

fn check_mu(mu: f64) -> Result<f64, CoreError> {
    finite("mu", mu)?;
    if mu > 0.0 && mu < 2.0 {
        Ok(mu)
    } else {
        Err(CoreError::OutOfRange {
            field: "mu",
            value: mu,
            range: "(0, 2)",
        })
    }
}

/// `fel`: the paper's law as printed, made causal (eq. 8, 15 with `e1 := K E`):
///
/// `u_ad(k) = alpha g(k) K E(k)`,  `theta^(k+1) = theta^(k) + Gamma phi(k) K E(k)`.
///
/// The update needs no `v`, but is applied at the same moment as the others
/// (when step `k+1` begins), so `theta^(k+1)` is first used in `u(k+1)`.
/// Nothing is proven for it (erratum 7, docs/theory.md, section 9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fel {
    alpha: f64,
}

impl Fel {
    /// `alpha` must be finite (the paper takes `alpha < -1/2`).
    pub fn new(alpha: f64) -> Result<Self, CoreError> {
        Ok(Self {
            alpha: check_alpha(alpha)?,
        })
    }

    /// The coefficient `alpha` of `u_ad` (eq. 8).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
}

impl<const M: usize, const N: usize> Law<M, N> for Fel {
    #[inline]
    fn control(&mut self, s: &Sample<'_, M, N>) -> f64 {
        self.alpha * s.g * s.feedback
    }

    #[inline]
    fn learn(&mut self, s: &Sample<'_, M, N>, _v: f64) -> Option<Update<N>> {
        Some(Update {
            delta: s.adaptation_gain.apply(s.phi) * s.feedback,
            signal: s.feedback,
            e1: Some(s.feedback),
            v: None,
        })
    }

    fn needs_feedback(&self) -> bool {
        true
    }
}

/// `composite`: feedback error learning plus a prediction-error term. At `k+1`,
///
/// `e1(k) = K E(k) + d v(k)` (eq. 12 with the now known `v(k)`),
/// `theta^(k+1) = theta^(k) + Gamma phi(k) e1(k)`,
///
/// and `u_ad(k) = 0`, or `u_ad(k) = alpha g(k) e1(k-1)` with the auxiliary term
/// (the causal version of eq. 8; `e1(-1) = 0`). `d` is the feedthrough of
/// `H(z) = K (zI - A)^-1 b + d`, a number chosen by the caller (e.g. eq. 20).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Composite {
    feedthrough: f64,
    alpha: f64,
    aux: bool,
    last_e1: f64,
}

impl Composite {
    /// Without the auxiliary term (`u_ad = 0`); `feedthrough` (`d`) finite.
    pub fn new(feedthrough: f64) -> Result<Self, CoreError> {
        Ok(Self {
            feedthrough: finite("d", feedthrough)?,
            alpha: 0.0,
            aux: false,
            last_e1: 0.0,
        })
    }

    /// With the auxiliary term `u_ad(k) = alpha g(k) e1(k-1)`; both numbers finite.
    pub fn with_aux(feedthrough: f64, alpha: f64) -> Result<Self, CoreError> {
        Ok(Self {
            feedthrough: finite("d", feedthrough)?,
            alpha: check_alpha(alpha)?,
            aux: true,
            last_e1: 0.0,
        })
    }

    /// The feedthrough `d` (eq. 12, 20).
    pub fn feedthrough(&self) -> f64 {
        self.feedthrough
    }

    /// The coefficient `alpha` of the auxiliary term (0 without it).
    pub fn alpha(&self) -> f64 {
        self.alpha
    }

    /// Whether the auxiliary term `alpha g e1(k-1)` is on.
    pub fn aux(&self) -> bool {
        self.aux
    }
}

impl<const M: usize, const N: usize> Law<M, N> for Composite {
    #[inline]
    fn control(&mut self, s: &Sample<'_, M, N>) -> f64 {
        if self.aux {
            self.alpha * s.g * self.last_e1
        } else {
            0.0
        }
    }

    #[inline]
    fn learn(&mut self, s: &Sample<'_, M, N>, v: f64) -> Option<Update<N>> {
        let e1 = s.feedback + self.feedthrough * v;
        self.last_e1 = e1;
        Some(Update {
            delta: s.adaptation_gain.apply(s.phi) * e1,
            signal: e1,
            e1: Some(e1),
            v: Some(v),
        })
    }

    fn reset(&mut self) {
        self.last_e1 = 0.0;
    }
}

/// `normalized-gradient` (Goodwin & Sin, "Adaptive Filtering, Prediction and
/// Control", the projection/normalised gradient algorithm): `u_ad = 0`,
///
/// `theta^(k+1) = theta^(k) + mu phi(k) v(k) / (1 + phi(k)^T phi(k))`, `0 < mu < 2`.
///
/// With no disturbance `|theta~|` is nonincreasing. `Gamma` is not used.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NormalizedGradient {
    mu: f64,
}

impl NormalizedGradient {
    /// Step size `mu` in `(0, 2)`.
    pub fn new(mu: f64) -> Result<Self, CoreError> {
        Ok(Self { mu: check_mu(mu)? })
    }

    /// The step size `mu`.
    pub fn mu(&self) -> f64 {
        self.mu
    }
}

impl<const M: usize, const N: usize> Law<M, N> for NormalizedGradient {
    #[inline]
    fn control(&mut self, _s: &Sample<'_, M, N>) -> f64 {
        0.0
    }

    #[inline]
    fn learn(&mut self, s: &Sample<'_, M, N>, v: f64) -> Option<Update<N>> {
        let scale = self.mu * v / (1.0 + s.phi.norm_squared());
        Some(Update {
            delta: s.phi * scale,
            signal: v,
            e1: None,
            v: Some(v),
        })
    }
}

/// `inverse-model`: the original feedback error learning of the paper's Fig. 1.
/// `u_ad = 0`; `theta^(k+1) = theta^(k) + Gamma phi_d(k) K E(k)`.
///
/// The law itself is the `fel` update without `u_ad`; what makes it an inverse
/// model is that **the caller evaluates `phi` and `f0` on the desired trajectory**
/// (`x_i -> x_d(k+i-1)`, `y_i -> x_d(k-i)`, past inputs stay the actual ones) and
/// passes those as `phi(k)` and `f0(k)` to the controller.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InverseModel;

impl InverseModel {
    /// The law (no parameters).
    pub fn new() -> Self {
        Self
    }
}

impl<const M: usize, const N: usize> Law<M, N> for InverseModel {
    #[inline]
    fn control(&mut self, _s: &Sample<'_, M, N>) -> f64 {
        0.0
    }

    #[inline]
    fn learn(&mut self, s: &Sample<'_, M, N>, _v: f64) -> Option<Update<N>> {
        Some(Update {
            delta: s.adaptation_gain.apply(s.phi) * s.feedback,
            signal: s.feedback,
            e1: Some(s.feedback),
            v: None,
        })
    }

    fn needs_feedback(&self) -> bool {
        true
    }
}

/// `fixed`: no adaptation, `theta^ = theta0`, `u_ad = 0` (feedback plus a fixed model).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Fixed;

impl<const M: usize, const N: usize> Law<M, N> for Fixed {
    #[inline]
    fn control(&mut self, _s: &Sample<'_, M, N>) -> f64 {
        0.0
    }

    #[inline]
    fn learn(&mut self, _s: &Sample<'_, M, N>, _v: f64) -> Option<Update<N>> {
        None
    }
}

/// `augmented-fel`: causal feedback error learning with an augmented error
/// (Monopoli's augmented error; Goodwin & Sin's normalised gradient), beyond the paper.
///
/// `H(z) = K (zI - A)^-1 b` maps `v` to the feedback error `e1 = K E`. The law
/// filters the regressor and the model output through it (states start at zero):
///
/// * `X(k+1) = A X(k) + b phi(k)^T` (column `i` is `X_i`), `psi(k) = X(k)^T K^T`;
/// * `Z(k+1) = A Z(k) + b phi(k)^T theta^(k)`, `zeta(k) = K Z(k)`;
/// * `eps(k) = K E(k) - psi(k)^T theta^(k) + zeta(k)` (`= -psi^T theta~ + K A^k E(0)`);
/// * `theta^(k+1) = theta^(k) + mu Gamma psi(k) eps(k) / (1 + psi^T Gamma psi)`, `0 < mu < 2`.
///
/// Everything in the update is known at time `k` (it is "made at time `k`"); it
/// is applied when step `k+1` begins, like every other law, so `theta^(k+1)` is
/// first used in `u(k+1)`. `u_ad = 0`. With a matched basis and `w = 0`,
/// `theta~^T Gamma^-1 theta~` is nonincreasing once the transient `K A^k E(0)` has decayed.
/// The reported `e1` is `eps(k)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AugmentedFel<const M: usize, const N: usize> {
    mu: f64,
    x: SMatrix<f64, M, N>,
    z: SVector<f64, M>,
    psi: SVector<f64, N>,
    eps: f64,
}

impl<const M: usize, const N: usize> AugmentedFel<M, N> {
    /// Step size `mu` in `(0, 2)`; filter states at zero.
    pub fn new(mu: f64) -> Result<Self, CoreError> {
        Ok(Self {
            mu: check_mu(mu)?,
            x: SMatrix::zeros(),
            z: SVector::zeros(),
            psi: SVector::zeros(),
            eps: 0.0,
        })
    }

    /// The step size `mu`.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// The filtered regressor `psi(k)` of the latest `control`.
    pub fn psi(&self) -> &SVector<f64, N> {
        &self.psi
    }

    /// The augmented error `eps(k)` of the latest `control`.
    pub fn augmented_error(&self) -> f64 {
        self.eps
    }
}

impl<const M: usize, const N: usize> Law<M, N> for AugmentedFel<M, N> {
    #[inline]
    fn control(&mut self, s: &Sample<'_, M, N>) -> f64 {
        let psi = self.x.tr_mul(s.gains);
        let zeta = s.gains.dot(&self.z);
        let model = s.phi.dot(s.theta_hat);
        self.eps = s.feedback - psi.dot(s.theta_hat) + zeta;
        self.psi = psi;
        // X(k+1) = A X(k) + b phi^T: shift rows up, last row = phi^T - K X(k) = phi^T - psi^T.
        for i in 1..M {
            for j in 0..N {
                self.x[(i - 1, j)] = self.x[(i, j)];
            }
            self.z[i - 1] = self.z[i];
        }
        for j in 0..N {
            self.x[(M - 1, j)] = s.phi[j] - psi[j];
        }
        self.z[M - 1] = model - zeta;
        0.0
    }

    #[inline]
    fn learn(&mut self, s: &Sample<'_, M, N>, _v: f64) -> Option<Update<N>> {
        let gpsi = s.adaptation_gain.apply(&self.psi);
        let den = 1.0 + self.psi.dot(&gpsi);
        Some(Update {
            delta: gpsi * (self.mu * self.eps / den),
            signal: self.eps,
            e1: Some(self.eps),
            v: None,
        })
    }

    fn reset(&mut self) {
        self.x = SMatrix::zeros();
        self.z = SVector::zeros();
        self.psi = SVector::zeros();
        self.eps = 0.0;
    }

    fn needs_feedback(&self) -> bool {
        true
    }
}
