//! Robust modifications of the adaptive laws (issue 6), applied in one place,
//! [`Safeguards::apply`], for every law.

use nalgebra::SVector;

use crate::error::{CoreError, finite};
use crate::law::Update;

/// The robustness options of docs/theory.md, all off by default. The controller applies
/// them to every adaptive law, in this order:
///
/// 1. **dead zone**: if `|signal| <= delta`, no update at all (`theta^(k+1) = theta^(k)`);
/// 2. **normalisation**: `delta_theta / (1 + g(k))`;
/// 3. **leakage**: `theta^(k+1) = theta^(k) + delta_theta - sigma (theta^(k) - theta0)`;
/// 4. **projection**: each component clamped to `[min_i, max_i]`;
///
/// and, separately, **saturation** of `u(k)` to `[lo, hi]`.
///
/// A law without an update ([`Fixed`](crate::Fixed)) is left alone by 1–4.
/// The paper assumes a perfect basis and no disturbance (`Delta = 0`); these
/// options are what the adaptive-control literature adds when neither holds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Safeguards<const N: usize> {
    normalize: bool,
    leakage: Option<f64>,
    projection: Option<(SVector<f64, N>, SVector<f64, N>)>,
    dead_zone: Option<f64>,
    saturation: Option<(f64, f64)>,
    /// Whether any of dead zone, normalisation, leakage or projection is on
    /// (kept by the builders): with none on, an update is one addition.
    shaping: bool,
}

impl<const N: usize> Default for Safeguards<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> Safeguards<N> {
    /// All options off.
    pub const fn new() -> Self {
        Self {
            normalize: false,
            leakage: None,
            projection: None,
            dead_zone: None,
            saturation: None,
            shaping: false,
        }
    }

    /// **Normalisation**: divide every update by `1 + g(k)`, `g = phi^T Gamma phi`.
    ///
    /// Source: the normalised adaptive laws of Ioannou & Sun, *Robust Adaptive
    /// Control* (1996), ch. 4 and 8 (normalising signal `m^2 = 1 + ...`), and the
    /// normalised gradient of Goodwin & Sin, *Adaptive Filtering, Prediction and
    /// Control* (1984), ch. 3. Guarantee: the step `|Gamma phi e1| / (1 + g)` stays
    /// bounded by `|e1| sqrt(|Gamma|)` however large the regressor grows, so a large
    /// `phi` cannot produce a huge parameter jump.
    pub fn with_normalization(mut self, on: bool) -> Self {
        self.normalize = on;
        self.shaping = self.shaping_on();
        self
    }

    /// **Leakage** (fixed sigma-modification towards `theta0`), `0 <= sigma < 1`:
    /// `theta^(k+1) = theta^(k) + update - sigma (theta^(k) - theta0)`.
    ///
    /// Source: Ioannou & Kokotovic, *Adaptive Systems with Reduced Models* (1983);
    /// Ioannou & Sun, *Robust Adaptive Control* (1996), ch. 8 (sigma-modification).
    /// Guarantee: with bounded disturbances and unmodelled dynamics the estimates
    /// stay bounded without persistent excitation (no parameter drift); the price is
    /// a bias of order `sigma` towards `theta0`, so exact convergence is lost.
    pub fn with_leakage(mut self, sigma: f64) -> Result<Self, CoreError> {
        finite("leakage", sigma)?;
        if !(0.0..1.0).contains(&sigma) {
            return Err(CoreError::OutOfRange {
                field: "leakage",
                value: sigma,
                range: "[0, 1)",
            });
        }
        self.leakage = Some(sigma);
        self.shaping = true;
        Ok(self)
    }

    /// **Projection** onto the box `min <= theta^ <= max` (componentwise; infinite
    /// bounds allowed, NaN not, `min_i <= max_i`).
    ///
    /// Source: parameter projection, Ioannou & Sun, *Robust Adaptive Control*
    /// (1996), ch. 4 and 8; Goodwin & Sin (1984), ch. 3. Guarantee: the estimates
    /// never leave the box; if the true `theta` lies in it, the clamp does not
    /// increase `|theta~|` in the Euclidean norm or in any diagonally weighted norm
    /// (so it keeps the Lyapunov argument for scalar or diagonal `Gamma`).
    pub fn with_projection(
        mut self,
        min: impl Into<SVector<f64, N>>,
        max: impl Into<SVector<f64, N>>,
    ) -> Result<Self, CoreError> {
        let (min, max) = (min.into(), max.into());
        for i in 0..N {
            if !valid_interval(min[i], max[i]) {
                return Err(CoreError::EmptyInterval {
                    field: "projection",
                    index: i,
                });
            }
        }
        self.projection = Some((min, max));
        self.shaping = true;
        Ok(self)
    }

    /// **Dead zone** of width `delta >= 0`: no update while `|e1| <= delta`. For laws
    /// without `e1` the signal that drives the update is used: `K E` for `fel` and
    /// `inverse-model`, `v` for `normalized-gradient`, `eps` for `augmented-fel`
    /// ([`Update::signal`]).
    ///
    /// Source: Peterson & Narendra, "Bounded error adaptive control", IEEE Trans.
    /// Automatic Control 27(6), 1982; Ioannou & Sun (1996), ch. 8. Guarantee: with a
    /// disturbance bound below the dead zone, adaptation stops once the error is at the
    /// noise level, so the estimates stay bounded and converge (finite total
    /// variation), at the price of a residual error of the order of `delta`.
    pub fn with_dead_zone(mut self, delta: f64) -> Result<Self, CoreError> {
        finite("dead_zone", delta)?;
        if delta < 0.0 {
            return Err(CoreError::OutOfRange {
                field: "dead_zone",
                value: delta,
                range: "[0, inf)",
            });
        }
        self.dead_zone = Some(delta);
        self.shaping = true;
        Ok(self)
    }

    /// **Saturation** of the control input to `[lo, hi]` (infinite limits allowed, `lo <= hi`).
    ///
    /// The controller reports the saturated value as `u(k)`: **apply that value to
    /// the plant**, so that the measured `v(k) = e(k+n) + K E(k)` is consistent with
    /// the input the plant received (it then contains the saturation error
    /// `u_sat - u`, which the update sees as model error).
    ///
    /// Source: adaptive control with input constraints, Karason & Annaswamy,
    /// "Adaptive control in the presence of input constraints", IEEE Trans.
    /// Automatic Control 39(11), 1994; Ioannou & Sun (1996) discuss amplitude
    /// constraints as a robustness issue. Guarantee: `lo <= u(k) <= hi` always; closed-loop
    /// stability is then only local (for a stable plant, bounded input gives bounded output).
    pub fn with_saturation(mut self, lo: f64, hi: f64) -> Result<Self, CoreError> {
        if !valid_interval(lo, hi) {
            return Err(CoreError::EmptyInterval {
                field: "u_limits",
                index: 0,
            });
        }
        self.saturation = Some((lo, hi));
        Ok(self)
    }

    fn shaping_on(&self) -> bool {
        self.normalize
            || self.leakage.is_some()
            || self.projection.is_some()
            || self.dead_zone.is_some()
    }

    /// Whether updates are divided by `1 + g`.
    pub fn normalize(&self) -> bool {
        self.normalize
    }

    /// The leakage `sigma`, if on.
    pub fn leakage(&self) -> Option<f64> {
        self.leakage
    }

    /// The projection box `(min, max)`, if on.
    pub fn projection(&self) -> Option<&(SVector<f64, N>, SVector<f64, N>)> {
        self.projection.as_ref()
    }

    /// The dead-zone width, if on.
    pub fn dead_zone(&self) -> Option<f64> {
        self.dead_zone
    }

    /// `true` if any of dead zone, normalisation, leakage or projection is on (with
    /// none, an update is one addition).
    #[inline]
    pub(crate) fn shaping(&self) -> bool {
        self.shaping
    }

    /// The input limits `(lo, hi)`, if on.
    pub fn saturation(&self) -> Option<(f64, f64)> {
        self.saturation
    }

    /// `Ok` if `theta` lies in the projection box (always without projection),
    /// else [`CoreError::InitialOutsideProjection`] naming the first component outside.
    pub fn check_in_box(&self, theta: &SVector<f64, N>) -> Result<(), CoreError> {
        if let Some((min, max)) = &self.projection {
            for i in 0..N {
                if !(theta[i] >= min[i] && theta[i] <= max[i]) {
                    return Err(CoreError::InitialOutsideProjection { index: i });
                }
            }
        }
        Ok(())
    }

    /// Apply a law's proposed update to `theta_hat` (steps 1–4 above): the one
    /// place where every law's update is made. `g` is `g(k)` of the sample learned
    /// from. Returns `true` if the dead zone froze the update.
    #[inline(always)]
    pub fn apply(
        &self,
        theta_hat: &mut SVector<f64, N>,
        theta0: &SVector<f64, N>,
        update: &Update<N>,
        g: f64,
    ) -> bool {
        if !self.shaping {
            // Nothing shapes the update: the same sum as `shape` ends with.
            *theta_hat += update.delta;
            return false;
        }
        let (shaped, frozen) = shape(*self, *theta_hat, *theta0, update.delta, update.signal, g);
        *theta_hat = shaped;
        frozen
    }

    /// `u` clamped to the input limits (unchanged without saturation; NaN stays NaN).
    #[inline]
    pub fn saturate(&self, u: f64) -> f64 {
        match self.saturation {
            Some((lo, hi)) => clamp(u, lo, hi),
            None => u,
        }
    }
}

/// [`Safeguards::apply`] with a safeguard on: out of line, and everything by
/// value. No address of the caller's state reaches the call: a controller
/// whose fields are read and written only by inlined code is kept in
/// registers by the compiler, where one pointer passed out of line would keep
/// all of it in memory, stored and reloaded every step, although this path
/// never runs without a safeguard. Returns the new estimate and whether the
/// dead zone froze the update.
#[inline(never)]
fn shape<const N: usize>(
    sg: Safeguards<N>,
    mut theta_hat: SVector<f64, N>,
    theta0: SVector<f64, N>,
    delta: SVector<f64, N>,
    signal: f64,
    g: f64,
) -> (SVector<f64, N>, bool) {
    if let Some(width) = sg.dead_zone {
        if signal.abs() <= width {
            return (theta_hat, true);
        }
    }
    let mut step = delta;
    if sg.normalize {
        step = normalized(step, g);
    }
    if let Some(sigma) = sg.leakage {
        step -= (theta_hat - theta0) * sigma;
    }
    theta_hat += step;
    if let Some((min, max)) = &sg.projection {
        for i in 0..N {
            theta_hat[i] = clamp(theta_hat[i], min[i], max[i]);
        }
    }
    (theta_hat, false)
}

/// `step / (1 + g)`. Kept out of line so that the division is not computed (and
/// selected away) on every step when normalisation is off.
#[inline(never)]
fn normalized<const N: usize>(step: SVector<f64, N>, g: f64) -> SVector<f64, N> {
    step / (1.0 + g)
}

/// `lo <= hi`, no NaN, and a non-empty set of finite values in between.
pub(crate) fn valid_interval(lo: f64, hi: f64) -> bool {
    matches!(
        lo.partial_cmp(&hi),
        Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
    ) && lo < f64::INFINITY
        && hi > f64::NEG_INFINITY
}

/// Clamp that never panics and lets NaN through (so a fault stays visible).
#[inline]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}
