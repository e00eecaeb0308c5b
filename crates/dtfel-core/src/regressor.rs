//! The controller in regressor form: `p` channels, fixed capacity with run-time lengths.
//!
//! For any plant kind the controller's model is its feedforward
//! `kappa(k) + W(k) theta^(k)`: `kappa` a vector of `p` known values, `W` a `p x N`
//! regressor matrix (the inverse dynamics, linear in the unknown parameters). It applies
//!
//! `u(k) = kappa(k) + W(k) theta^(k) - u_fb(k) + u_ad(k)`,  `u_fb,i(k) = K_i E_i(k)`
//!
//! with one gain vector `K_i` (`K1` on the oldest sample) and one error state `E_i` per
//! channel (docs/plants.md, "the controller in regressor form"). The normal form
//! `y_i(k+n_i) = f0_i + phi_i^T theta + u_i + w_i` is the special case
//! `kappa_i = x_d,i(k+n_i) - f0_i`, `W = -Phi` (`Phi` the matrix with rows `phi_i^T`);
//! with `p = 1` the controller then computes exactly what [`Controller`](crate::Controller)
//! computes, operation for operation (the same `u(k)`, `theta^` and report, bit for bit).
//!
//! # Capacity
//!
//! [`RegressorController<P, M, N>`] holds at most `P` channels, `M` error taps per
//! channel and `N` basis functions in fixed arrays (defaults: the supported maxima
//! [`MAX_CHANNELS`] = 8, [`MAX_TAPS`] = 8, [`MAX_BASIS`] = 64); the lengths actually
//! used (`p`, `m_i`, `n`) are set when it is built. Nothing allocates, ever; a
//! step costs what the used lengths cost (entries beyond them are never read).
//! Choose tight capacities on a small target (e.g. `RegressorController<1, 2, 1>`
//! for the paper's S1 loop); the full Gamma matrix alone is `8 N^2` bytes.
//!
//! # Error states
//!
//! [`ErrorStructure::NormalForm`]: the caller gives, for each channel, the newest
//! output the state holds, `x_n,i(k) = y_i(k+n_i-1)`, and its reference `x_d,i(k+n_i-1)`;
//! `E_i(k) = [e_i(k+n_i-m_i) .. e_i(k+n_i-1)]`, and `v_i(k) = e_i(k+n_i) + K_i E_i(k)`
//! is the one-step model error every normal-form law may use.
//!
//! [`ErrorStructure::MeasuredOutput`] (discrete and continuous plants): the caller
//! gives the measured `y_i(k)` and `r_i(k)`; `E_i(k) = [e_i(k-m_i+1) .. e_i(k)]`, so
//! `K = [-Kd/dt, Kp + Kd/dt]` is a discrete PD. There is no error model, hence no `v`:
//! laws that need one ([`RegressorLaw::needs_normal_form`]) are refused.
//!
//! # How a simulator drives it
//!
//! Build once ([`RegressorController::new`], then the `with_*` setters, which
//! validate and reset). Then, at every sample `k = 0, 1, ...`:
//!
//! 1. fill a [`RegressorInput`] (keep one and overwrite it: at full capacity it is
//!    about 4 KiB): for every channel `i < p`
//!    * `output[i]`, `target[i]`: `x_n,i(k)` and `x_d,i(k+n_i-1)` (normal form) or
//!      `y_i(k)` and `r_i(k)` (measured output); the controller forms `e = output - target`;
//!    * `preview[i]` and `known[i]`, with `kappa_i = preview[i] + known[i]`: the
//!      normal form puts `x_d,i(k+n_i)` in `preview` and `-f0_i(k)` in `known` (so the
//!      trace's `u_ff_i = known_i + W_i theta^ = -f0_i - phi_i^T theta^`); other kinds
//!      put `0` in `preview` and `kappa_i` in `known` (then `u_ff_i = kappa_i + W_i theta^`);
//!    * `regressor[i][j]`, `j < n`: `W_ij(k)` (`-phi_ij(k)` for the normal form; for
//!      `inverse-model` the caller evaluates it on the desired trajectory);
//! 2. `let u = ctl.step(&input);` — it first completes the update of step `k - 1`
//!    (for the normal form `v_i(k-1) = e_i(k+n_i-1) + K_i E_i(k-1)` from the new errors),
//!    then pushes `e_i` into `E_i`, then computes `u(k)` (clamped by the input limits)
//!    with `theta^(k)`;
//! 3. apply `u[i]` to the plant; read the trace from [`report`](RegressorController::report)
//!    (`e1`, `v`, frozen: of the update just made, `k-1 -> k`; `u`, `u_ff`, `u_fb`, `u_ad`, `G`: of step `k`)
//!    and [`theta_hat`](RegressorController::theta_hat) (`theta^(k)`).
//!
//! After the last step, [`finish`](RegressorController::finish) with the
//! following sample's `output`/`target` completes the last update (the simulator's
//! last trace row), or [`learn`](RegressorController::learn) with `v` computed by the caller.
//!
//! # Laws
//!
//! Every update `Gamma phi s` of the single-channel laws becomes
//! `-Gamma W^T s = Gamma Phi^T s` (a sum over channels); `G = W Gamma W^T` (`p x p`,
//! `g = phi^T Gamma phi` when `p = 1`). See [`RegressorLaw`] for each law.
//!
//! # Safeguards
//!
//! [`Safeguards`] as for the single-channel controller, generalised: the dead zone
//! compares the Euclidean norm of the law's error vector with its width;
//! normalisation divides by `1 + trace G`; a saturation in the safeguards clamps every
//! channel to the same limits, [`with_input_limits`](RegressorController::with_input_limits)
//! gives each channel its own.

// Index loops over run-time lengths of parallel fixed arrays read better than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use nalgebra::SMatrix;

use crate::error::{CoreError, finite};
use crate::gain::{AdaptationGain, Kind};
use crate::safeguards::{Safeguards, valid_interval};

/// Most channels (`p`) a regressor-form controller supports.
pub const MAX_CHANNELS: usize = 8;
/// Most error taps per channel (`m_i`).
pub const MAX_TAPS: usize = 8;
/// Most basis functions (`N`; a 7 x 7 RBF grid has 49).
pub const MAX_BASIS: usize = 64;

/// Which error states the controller keeps (module docs, "Error states").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorStructure {
    /// Normal-form channels: `E_i(k) = [e_i(k+n_i-m_i) .. e_i(k+n_i-1)]`, `v` available.
    NormalForm,
    /// Measured outputs only (discrete and continuous plants): `E_i(k) = [e_i(k-m_i+1) .. e_i(k)]`, no `v`.
    MeasuredOutput,
}

/// The adaptation law of a [`RegressorController`], validated when built. `P` and `N` are
/// the controller's capacities (per-channel `d` and the oracle's `theta` are stored at
/// capacity; only the first `p`, `n` entries are read).
///
/// With `Phi = -W` (the normal form's basis matrix) and `G = Phi Gamma Phi^T = W Gamma W^T`:
///
/// | law | `u_ad(k)` | update `theta^(k+1) - theta^(k)` |
/// |---|---|---|
/// | `fel` | `alpha G u_fb` | `Gamma Phi^T u_fb` (Kawato's rule: `-Gamma W^T u_fb`) |
/// | `inverse-model` | 0 | as `fel` (the caller evaluates `W` on the desired trajectory) |
/// | `fixed` | 0 | none |
/// | `composite` | 0, or `alpha G e1(k-1)` | `Gamma Phi^T e1`, `e1_i = u_fb,i + d_i v_i` |
/// | `oracle` | `alpha G e1(k)` | `Gamma Phi^T e1`, `(I - alpha D G) e1 = u_fb + D W theta~` |
/// | `normalized-gradient` | 0 | `mu Phi^T v / (1 + |W|_F^2)` |
/// | `augmented-fel` | 0 | `mu Gamma psi eps / (1 + psi^T Gamma psi)` (`p = 1`, see [`AugmentedFel`](crate::AugmentedFel)) |
///
/// `composite`, `oracle`, `normalized-gradient` and `augmented-fel` need the normal
/// form (they use `v` or the error model); `augmented-fel` takes one channel only.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RegressorLaw<const P: usize = MAX_CHANNELS, const N: usize = MAX_BASIS> {
    /// `fel`: `u_ad = alpha G u_fb`, `theta^ += Gamma Phi^T u_fb` (eq. 8, 15 made causal).
    Fel {
        /// `alpha` of `u_ad` (finite).
        alpha: f64,
    },
    /// `inverse-model` (the paper's Fig. 1): `fel`'s update, `u_ad = 0`.
    InverseModel,
    /// `fixed`: `theta^ = theta0`, `u_ad = 0`.
    Fixed,
    /// `composite`: `e1_i(k) = K_i E_i(k) + d_i v_i(k)` at `k+1`, `theta^ += Gamma Phi^T e1`;
    /// `u_ad = alpha G(k) e1(k-1)` with the auxiliary term, else 0.
    Composite {
        /// Feedthrough `d_i` per channel (finite).
        d: [f64; P],
        /// `Some(alpha)`: the auxiliary term is on.
        aux: Option<f64>,
    },
    /// `oracle` (analysis only: needs the true `theta`): `(I - alpha D G) e1 = K E + D W theta~`,
    /// `u_ad = alpha G e1`, `theta^ += Gamma Phi^T e1`.
    Oracle {
        /// `alpha` (finite).
        alpha: f64,
        /// Feedthrough `d_i` per channel (finite).
        d: [f64; P],
        /// The true parameters (finite).
        theta: [f64; N],
    },
    /// `normalized-gradient` (Goodwin & Sin): `theta^ += mu Phi^T v / (1 + |W|_F^2)`, `0 < mu < 2`.
    NormalizedGradient {
        /// Step size in `(0, 2)`.
        mu: f64,
    },
    /// `augmented-fel` (Monopoli's augmented error), `p = 1` only, `0 < mu < 2`.
    AugmentedFel {
        /// Step size in `(0, 2)`.
        mu: f64,
    },
}

/// Calls `$method::<EXACT, LAW>($arg)` on the copy chosen by `$self.copy`:
/// one copy per law (its tag a constant, the other laws' code compiled out)
/// and, for lengths equal to the capacities (a controller sized for its loop),
/// one with every length a constant, so loops unroll as in the single-channel
/// controller. The constant-length copies of `fel` and `composite` are found by
/// one bit test each on `$self.first` (a step of a few dozen operations pays
/// about six for a jump through a table, and a taken indirect jump); every other
/// copy by one jump on `$self.copy`.
macro_rules! by_law {
    ($self:ident, $method:ident, $arg:expr) => {
        if Self::EXACT_COPIES && $self.first & FIRST_FEL != 0 {
            $self.$method::<true, { FEL }>($arg)
        } else if Self::EXACT_COPIES && $self.first & FIRST_COMPOSITE != 0 {
            $self.$method::<true, { COMPOSITE }>($arg)
        } else {
            by_law!(@copies $self, $method, $arg;
                FEL, INVERSE_MODEL, FIXED, COMPOSITE, ORACLE, NORMALIZED_GRADIENT, AUGMENTED_FEL)
        }
    };
    (@copies $self:ident, $method:ident, $arg:expr; $($tag:expr),*) => {
        match $self.copy {
            $(
                c if c == 2 * $tag => $self.$method::<false, { $tag }>($arg),
                // The copies found through `first` are not repeated here.
                c if c == 2 * $tag + 1 && Self::EXACT_COPIES && first_of($tag) == 0 => {
                    $self.$method::<true, { $tag }>($arg)
                }
            )*
            _ => $self.$method::<false, { FIXED }>($arg),
        }
    };
}

/// `first` of a controller whose law has this tag, with constant lengths.
const fn first_of(tag: u8) -> u8 {
    match tag {
        FEL => FIRST_FEL,
        COMPOSITE => FIRST_COMPOSITE,
        _ => 0,
    }
}

const FIRST_FEL: u8 = 1;
const FIRST_COMPOSITE: u8 = 2;

impl<const P: usize, const N: usize> RegressorLaw<P, N> {
    /// The law's name as scenario files spell it.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Fel { .. } => "fel",
            Self::InverseModel => "inverse-model",
            Self::Fixed => "fixed",
            Self::Composite { .. } => "composite",
            Self::Oracle { .. } => "oracle",
            Self::NormalizedGradient { .. } => "normalized-gradient",
            Self::AugmentedFel { .. } => "augmented-fel",
        }
    }

    /// The law's tag (the constant parameter of its copy of the step).
    fn tag(&self) -> u8 {
        match self {
            Self::Fel { .. } => FEL,
            Self::InverseModel => INVERSE_MODEL,
            Self::Fixed => FIXED,
            Self::Composite { .. } => COMPOSITE,
            Self::Oracle { .. } => ORACLE,
            Self::NormalizedGradient { .. } => NORMALIZED_GRADIENT,
            Self::AugmentedFel { .. } => AUGMENTED_FEL,
        }
    }

    /// `true` for the laws that use `v` or the error model, hence normal-form channels.
    pub fn needs_normal_form(&self) -> bool {
        matches!(
            self,
            Self::Composite { .. }
                | Self::Oracle { .. }
                | Self::NormalizedGradient { .. }
                | Self::AugmentedFel { .. }
        )
    }

    /// `true` for the laws that learn only through `K E` (all-zero gains are refused).
    pub fn needs_feedback(&self) -> bool {
        matches!(
            self,
            Self::Fel { .. } | Self::InverseModel | Self::AugmentedFel { .. }
        )
    }

    fn validate(&self, p: usize, n: usize) -> Result<(), CoreError> {
        let mu_ok = |mu: f64| {
            finite("mu", mu)?;
            if mu > 0.0 && mu < 2.0 {
                Ok(())
            } else {
                Err(CoreError::OutOfRange {
                    field: "mu",
                    value: mu,
                    range: "(0, 2)",
                })
            }
        };
        let d_ok = |d: &[f64; P]| d[..p].iter().try_for_each(|x| finite("d", *x).map(|_| ()));
        match self {
            Self::Fel { alpha } => finite("alpha", *alpha).map(|_| ()),
            Self::InverseModel | Self::Fixed => Ok(()),
            Self::Composite { d, aux } => {
                d_ok(d)?;
                if let Some(a) = aux {
                    finite("alpha", *a)?;
                }
                Ok(())
            }
            Self::Oracle { alpha, d, theta } => {
                finite("alpha", *alpha)?;
                d_ok(d)?;
                theta[..n]
                    .iter()
                    .try_for_each(|x| finite("theta", *x).map(|_| ()))
            }
            Self::NormalizedGradient { mu } | Self::AugmentedFel { mu } => mu_ok(*mu),
        }
    }
}

/// `Gamma` restricted to the first `n` of `N` entries (validated through
/// [`AdaptationGain`] on the padded matrix: identity outside the used block, so the
/// padded matrix is positive definite exactly when the used block is).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegressorGain<const N: usize = MAX_BASIS> {
    n: usize,
    gain: AdaptationGain<N>,
}

impl<const N: usize> RegressorGain<N> {
    /// `Gamma = gamma I` on `n` basis functions (`gamma > 0`, finite).
    pub fn scalar(n: usize, gamma: f64) -> Result<Self, CoreError> {
        check_len("basis", n, N)?;
        Ok(Self {
            n,
            gain: AdaptationGain::scalar(gamma)?,
        })
    }

    /// `Gamma = diag(d)`, `d.len()` basis functions, every entry finite and `> 0`.
    pub fn diagonal(d: &[f64]) -> Result<Self, CoreError> {
        check_len("basis", d.len(), N)?;
        let mut full = [1.0; N];
        full[..d.len()].copy_from_slice(d);
        Ok(Self {
            n: d.len(),
            gain: AdaptationGain::diagonal(full)?,
        })
    }

    /// A full symmetric positive definite `n x n` matrix, row-major (`rows.len() = n * n`).
    pub fn full(n: usize, rows: &[f64]) -> Result<Self, CoreError> {
        check_len("basis", n, N)?;
        if rows.len() != n * n {
            return Err(CoreError::Length {
                field: "gamma",
                given: rows.len(),
                expected: n * n,
            });
        }
        let mut m = SMatrix::<f64, N, N>::identity();
        for i in 0..n {
            for j in 0..n {
                m[(i, j)] = rows[i * n + j];
            }
        }
        Ok(Self {
            n,
            gain: AdaptationGain::full(m)?,
        })
    }

    /// From a single-channel controller's gain (all `N` entries used).
    pub fn from_adaptation_gain(gain: AdaptationGain<N>) -> Self {
        Self { n: N, gain }
    }

    /// The number of basis functions `n`.
    pub fn len(&self) -> usize {
        self.n
    }

    /// `true` when `n = 0` (no regressor: nothing to learn).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// `y = Gamma x` on the first `n` entries, in [`AdaptationGain::apply`]'s order.
    #[inline(always)]
    fn apply(&self, x: &[f64; N], y: &mut [f64; N], n: usize) {
        match &self.gain.kind {
            Kind::Scalar(s) => {
                for j in 0..n {
                    y[j] = x[j] * *s;
                }
            }
            Kind::Diagonal(d) => {
                for j in 0..n {
                    y[j] = d[j] * x[j];
                }
            }
            Kind::Full(m) => {
                // nalgebra's gemv: column by column, starting with the first product.
                for i in 0..n {
                    y[i] = m[(i, 0)] * x[0];
                }
                for c in 1..n {
                    for i in 0..n {
                        y[i] += m[(i, c)] * x[c];
                    }
                }
            }
        }
    }

    /// `x^T Gamma x` in [`AdaptationGain::quadratic`]'s order.
    #[inline(always)]
    fn quadratic(&self, x: &[f64; N], gx: &[f64; N], n: usize) -> f64 {
        match &self.gain.kind {
            Kind::Scalar(s) => s * (0.0 + dot(&x[..n], &x[..n])),
            Kind::Diagonal(d) => d.iter().zip(x[..n].iter()).map(|(d, x)| d * x * x).sum(),
            Kind::Full(_) => dot(&x[..n], &gx[..n]),
        }
    }
}

/// The inner product in nalgebra's order for a vector of static length `a.len()`
/// (special cases 2, 3, 4; else eight accumulators then the tail), so that a
/// run-time length gives the bits the single-channel controller gets at that size.
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    match n {
        2 => a[0] * b[0] + a[1] * b[1],
        3 => a[0] * b[0] + a[1] * b[1] + a[2] * b[2],
        4 => {
            let mut x = a[0] * b[0];
            let mut y = a[1] * b[1];
            x += a[2] * b[2];
            y += a[3] * b[3];
            x + y
        }
        _ => {
            let mut res = 0.0;
            let mut i = 0;
            let mut acc = [0.0f64; 8];
            while n - i >= 8 {
                for (l, acc) in acc.iter_mut().enumerate() {
                    *acc += a[i + l] * b[i + l];
                }
                i += 8;
            }
            res += acc[0] + acc[4];
            res += acc[1] + acc[5];
            res += acc[2] + acc[6];
            res += acc[3] + acc[7];
            for k in i..n {
                res += a[k] * b[k];
            }
            res
        }
    }
}

fn check_len(field: &'static str, given: usize, max: usize) -> Result<(), CoreError> {
    if given > max {
        Err(CoreError::Capacity { field, given, max })
    } else {
        Ok(())
    }
}

/// What the controller needs from time `k` (module docs, "How a simulator drives it").
/// Only the first `p` channels and `n` regressor entries are read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegressorInput<const P: usize = MAX_CHANNELS, const N: usize = MAX_BASIS> {
    /// The newest output of each channel's error state: `x_n,i(k) = y_i(k+n_i-1)`
    /// (normal form) or the measured `y_i(k)`.
    pub output: [f64; P],
    /// Its reference: `x_d,i(k+n_i-1)` (normal form) or `r_i(k)`.
    pub target: [f64; P],
    /// The part of `kappa_i(k)` reported outside `u_ff`: the preview `x_d,i(k+n_i)` for
    /// the normal form (eq. 7), 0 otherwise.
    pub preview: [f64; P],
    /// The rest of `kappa_i(k)`: `-f0_i(k)` for the normal form (eq. 9, 11), else `kappa_i(k)`.
    pub known: [f64; P],
    /// The regressor `W(k)`, row `i` for channel `i` (`-phi_i(k)^T` for the normal form).
    pub regressor: [[f64; N]; P],
}

impl<const P: usize, const N: usize> RegressorInput<P, N> {
    /// All zeros.
    pub const fn zeros() -> Self {
        Self {
            output: [0.0; P],
            target: [0.0; P],
            preview: [0.0; P],
            known: [0.0; P],
            regressor: [[0.0; N]; P],
        }
    }
}

impl<const P: usize, const N: usize> Default for RegressorInput<P, N> {
    fn default() -> Self {
        Self::zeros()
    }
}

/// The trace values of the latest step `k` (per channel, first `p` entries valid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RegressorReport<const P: usize = MAX_CHANNELS> {
    /// The time index `k`.
    pub k: u64,
    /// The newest error of each channel, `output - target`.
    pub e: [f64; P],
    /// The applied input `u_i(k)` (after the input limits).
    pub u: [f64; P],
    /// `u_i(k)` before the input limits.
    pub u_unsaturated: [f64; P],
    /// `u_ff,i = known_i + W_i theta^(k)` (`-f0_i - phi_i^T theta^` in the normal form).
    pub u_ff: [f64; P],
    /// `u_fb,i = K_i E_i(k)`; it enters `u` with a minus sign.
    pub u_fb: [f64; P],
    /// `u_ad,i(k)`, the law's adaptive term.
    pub u_ad: [f64; P],
    /// `G(k) = W Gamma W^T` (row-major `p x p` in the first `p` rows and columns);
    /// computed only when the law or normalisation uses it, else zero.
    pub g: [[f64; P]; P],
    /// `e1` of the update just made (`theta^(k-1) -> theta^(k)`), if the law has one.
    pub e1: Option<[f64; P]>,
    /// `v(k-1)` used by the update just made, if the law uses it.
    pub v: Option<[f64; P]>,
    /// The Euclidean norm of the error vector that drove the update just made (what
    /// the dead zone looks at; `|signal|` when `p = 1`); `None` if none was made.
    pub signal: Option<f64>,
    /// `true` if the dead zone suppressed the update just made.
    pub frozen: bool,
}

impl<const P: usize> RegressorReport<P> {
    const fn empty() -> Self {
        Self {
            k: 0,
            e: [0.0; P],
            u: [0.0; P],
            u_unsaturated: [0.0; P],
            u_ff: [0.0; P],
            u_fb: [0.0; P],
            u_ad: [0.0; P],
            g: [[0.0; P]; P],
            e1: None,
            v: None,
            signal: None,
            frozen: false,
        }
    }
}

/// The parameters of [`RegressorLaw`] the step reads, as plain fields.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LawParams<const P: usize> {
    /// `alpha` of `fel` and `oracle` (0 for the others).
    alpha: f64,
    /// `alpha` of `composite`'s auxiliary term, if on.
    aux: Option<f64>,
    /// `mu` of `normalized-gradient` and `augmented-fel` (0 for the others).
    mu: f64,
    /// `d` of `composite` and `oracle` (zeros for the others).
    d: [f64; P],
}

impl<const P: usize> LawParams<P> {
    fn of<const N: usize>(law: &RegressorLaw<P, N>) -> Self {
        let mut params = Self {
            alpha: 0.0,
            aux: None,
            mu: 0.0,
            d: [0.0; P],
        };
        match *law {
            RegressorLaw::Fel { alpha } => params.alpha = alpha,
            RegressorLaw::Composite { d, aux } => {
                params.d = d;
                params.aux = aux;
            }
            RegressorLaw::Oracle { alpha, d, .. } => {
                params.alpha = alpha;
                params.d = d;
            }
            RegressorLaw::NormalizedGradient { mu } | RegressorLaw::AugmentedFel { mu } => {
                params.mu = mu
            }
            RegressorLaw::InverseModel | RegressorLaw::Fixed => {}
        }
        params
    }
}

/// The law's memory between steps.
#[derive(Clone, Copy, Debug, PartialEq)]
struct LawState<const P: usize, const M: usize, const N: usize> {
    /// `composite` with aux: `e1(k-1)`; `oracle`: `e1(k)`.
    e1: [f64; P],
    /// `augmented-fel`: `X` (row `t` = tap `t`), `Z`, `psi(k)`, `eps(k)`.
    x: [[f64; N]; M],
    z: [f64; M],
    psi: [f64; N],
    /// `Gamma psi` (scratch of the update, kept here so a step zeroes no array).
    gpsi: [f64; N],
    eps: f64,
}

impl<const P: usize, const M: usize, const N: usize> LawState<P, M, N> {
    const fn zeros() -> Self {
        Self {
            e1: [0.0; P],
            x: [[0.0; N]; M],
            z: [0.0; M],
            psi: [0.0; N],
            gpsi: [0.0; N],
            eps: 0.0,
        }
    }
}

/// The regressor-form DTFEL controller: at most `P` channels, `M` taps per channel,
/// `N` basis functions (module docs: the equations, the step order, how to drive it).
#[derive(Clone, Debug)]
pub struct RegressorController<
    const P: usize = MAX_CHANNELS,
    const M: usize = MAX_TAPS,
    const N: usize = MAX_BASIS,
> {
    structure: ErrorStructure,
    law: RegressorLaw<P, N>,
    /// The law's scalar parameters read by the step (the law never changes after
    /// `new`), so that a step reads them without testing the law's variant.
    params: LawParams<P>,
    p: usize,
    n: usize,
    taps: [usize; P],
    /// `K_i`, first `taps[i]` entries, `K1` (oldest) first.
    gains: [[f64; M]; P],
    /// `E_i(k)`, newest last.
    state: [[f64; M]; P],
    initial: [[f64; M]; P],
    gamma: RegressorGain<N>,
    safeguards: Safeguards<N>,
    limits: Option<([f64; P], [f64; P])>,
    /// The bounds `u` is clamped to per channel: `limits`, or the safeguards'
    /// saturation on every channel (at most one of the two is set), or infinite.
    clamp: ([f64; P], [f64; P]),
    theta0: [f64; N],
    theta_hat: [f64; N],
    law_state: LawState<P, M, N>,
    /// `Phi(k) = -W(k)` of the step waiting for its `v` (rows used by the update).
    phi: [[f64; N]; P],
    /// `Gamma Phi_i(k)^T` per channel.
    gphi: [[f64; N]; P],
    /// `u_fb(k)` of the pending step.
    feedback: [f64; P],
    has_pending: bool,
    /// Which copy of the step runs: the law's tag, times two, plus one when `p = P`,
    /// `n = N` and every `m_i = M` (the copy with constant lengths applies); one
    /// jump on it per step, unless `first` names the copy.
    copy: u8,
    /// `FIRST_FEL` or `FIRST_COMPOSITE` for those laws' copies with constant
    /// lengths (tested before the jump on `copy`), else 0.
    first: u8,
    k: u64,
    report: RegressorReport<P>,
}

impl<const P: usize, const M: usize, const N: usize> RegressorController<P, M, N> {
    /// A controller for `gains.len()` channels (`gains[i] = K_i`, `K1` on the oldest
    /// sample, `1 <= m_i <= M` taps) and `gamma.len()` basis functions, with the given
    /// error structure and law; `theta^(0) = theta0 = 0`, no safeguards, zero initial errors.
    ///
    /// Refused ([`CoreError`]): no channel or more than `P` ([`CoreError::Capacity`],
    /// field `"channels"`), a channel without taps or with more than `M` (`"gains"`),
    /// non-finite gains, a law that needs the normal form on measured outputs
    /// ([`CoreError::NeedsNormalForm`]), `augmented-fel` with `p > 1`
    /// ([`CoreError::SingleChannelOnly`]), all-zero gains with a law that learns only
    /// from `K E` ([`CoreError::NoFeedback`]), and the law's own parameters (`alpha`, `d`,
    /// `mu`, `theta`).
    pub fn new(
        structure: ErrorStructure,
        gains: &[&[f64]],
        gamma: RegressorGain<N>,
        law: RegressorLaw<P, N>,
    ) -> Result<Self, CoreError> {
        let p = gains.len();
        if p == 0 {
            return Err(CoreError::Capacity {
                field: "channels",
                given: 0,
                max: P,
            });
        }
        check_len("channels", p, P)?;
        let mut taps = [0usize; P];
        let mut k = [[0.0; M]; P];
        for (i, g) in gains.iter().enumerate() {
            if g.is_empty() {
                return Err(CoreError::Length {
                    field: "gains",
                    given: 0,
                    expected: 1,
                });
            }
            check_len("gains", g.len(), M)?;
            if g.iter().any(|x| !x.is_finite()) {
                return Err(CoreError::NonFinite { field: "gains" });
            }
            taps[i] = g.len();
            k[i][..g.len()].copy_from_slice(g);
        }
        if structure == ErrorStructure::MeasuredOutput && law.needs_normal_form() {
            return Err(CoreError::NeedsNormalForm { law: law.name() });
        }
        if p > 1 && matches!(law, RegressorLaw::AugmentedFel { .. }) {
            return Err(CoreError::SingleChannelOnly { law: law.name() });
        }
        law.validate(p, gamma.len())?;
        if law.needs_feedback() && gains.iter().all(|g| g.iter().all(|x| *x == 0.0)) {
            return Err(CoreError::NoFeedback);
        }
        // Lengths equal to the capacities: the copy with constant lengths applies.
        let exact =
            Self::EXACT_COPIES && p == P && gamma.len() == N && taps.iter().all(|m| *m == M);
        let mut c = Self {
            structure,
            law,
            params: LawParams::of(&law),
            p,
            n: gamma.len(),
            taps,
            gains: k,
            state: [[0.0; M]; P],
            initial: [[0.0; M]; P],
            gamma,
            safeguards: Safeguards::new(),
            limits: None,
            clamp: ([f64::NEG_INFINITY; P], [f64::INFINITY; P]),
            theta0: [0.0; N],
            theta_hat: [0.0; N],
            law_state: LawState::zeros(),
            phi: [[0.0; N]; P],
            gphi: [[0.0; N]; P],
            feedback: [0.0; P],
            has_pending: false,
            copy: 2 * law.tag() + u8::from(exact),
            first: if exact { first_of(law.tag()) } else { 0 },
            k: 0,
            report: RegressorReport::empty(),
        };
        c.reset();
        Ok(c)
    }

    /// Set `theta^(0) = theta0` (`n` finite values, inside the projection box if any) and reset.
    pub fn with_theta0(mut self, theta0: &[f64]) -> Result<Self, CoreError> {
        self.set_theta0(theta0)?;
        Ok(self)
    }

    /// As [`with_theta0`](Self::with_theta0), in place.
    pub fn set_theta0(&mut self, theta0: &[f64]) -> Result<(), CoreError> {
        if theta0.len() != self.n {
            return Err(CoreError::Length {
                field: "theta0",
                given: theta0.len(),
                expected: self.n,
            });
        }
        if theta0.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite { field: "theta0" });
        }
        let mut t = [0.0; N];
        t[..self.n].copy_from_slice(theta0);
        check_box(&self.safeguards, &t, self.n)?;
        self.theta0 = t;
        self.reset();
        Ok(())
    }

    /// Set the safeguards and reset. Their projection box is read on the first `n`
    /// entries and must contain `theta0`; their saturation (if any) clamps every
    /// channel, and is refused together with per-channel input limits.
    pub fn with_safeguards(mut self, safeguards: Safeguards<N>) -> Result<Self, CoreError> {
        self.set_safeguards(safeguards)?;
        Ok(self)
    }

    /// As [`with_safeguards`](Self::with_safeguards), in place.
    pub fn set_safeguards(&mut self, safeguards: Safeguards<N>) -> Result<(), CoreError> {
        check_box(&safeguards, &self.theta0, self.n)?;
        if safeguards.saturation().is_some() && self.limits.is_some() {
            return Err(CoreError::Conflict {
                field: "u_limits",
                with: "input limits per channel",
            });
        }
        self.safeguards = safeguards;
        self.reset();
        Ok(())
    }

    /// Clamp channel `i`'s input to `[lo[i], hi[i]]` (`p` values each, `lo <= hi`,
    /// no NaN, infinite allowed) and reset. Refused if the safeguards saturate already.
    pub fn with_input_limits(mut self, lo: &[f64], hi: &[f64]) -> Result<Self, CoreError> {
        self.set_input_limits(lo, hi)?;
        Ok(self)
    }

    /// As [`with_input_limits`](Self::with_input_limits), in place.
    pub fn set_input_limits(&mut self, lo: &[f64], hi: &[f64]) -> Result<(), CoreError> {
        for given in [lo.len(), hi.len()] {
            if given != self.p {
                return Err(CoreError::Length {
                    field: "u_limits",
                    given,
                    expected: self.p,
                });
            }
        }
        if self.safeguards.saturation().is_some() {
            return Err(CoreError::Conflict {
                field: "u_limits",
                with: "the safeguards' saturation",
            });
        }
        let (mut l, mut h) = ([f64::NEG_INFINITY; P], [f64::INFINITY; P]);
        for i in 0..self.p {
            // Same admissibility rule as the single-channel saturation.
            if !valid_interval(lo[i], hi[i]) {
                return Err(CoreError::EmptyInterval {
                    field: "u_limits",
                    index: i,
                });
            }
            l[i] = lo[i];
            h[i] = hi[i];
        }
        self.limits = Some((l, h));
        self.reset();
        Ok(())
    }

    /// Channel `i`'s errors known before the first pushed sample (oldest first, at
    /// most `m_i - 1`, padded with zeros on the old side), then reset. For the normal
    /// form with `n_i > 1`: `[e_i(0) .. e_i(n_i-2)]`.
    pub fn with_initial_errors(
        mut self,
        channel: usize,
        errors: &[f64],
    ) -> Result<Self, CoreError> {
        self.set_initial_errors(channel, errors)?;
        Ok(self)
    }

    /// As [`with_initial_errors`](Self::with_initial_errors), in place.
    pub fn set_initial_errors(&mut self, channel: usize, errors: &[f64]) -> Result<(), CoreError> {
        if channel >= self.p {
            return Err(CoreError::Capacity {
                field: "channel",
                given: channel + 1,
                max: self.p,
            });
        }
        let m = self.taps[channel];
        if errors.len() > m - 1 {
            return Err(CoreError::TooManyInitialErrors {
                given: errors.len(),
                max: m - 1,
            });
        }
        if errors.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite {
                field: "initial errors",
            });
        }
        let mut s = [0.0; M];
        s[m - errors.len()..m].copy_from_slice(errors);
        self.initial[channel] = s;
        self.reset();
        Ok(())
    }

    /// Back to time 0: error states to the initial errors, `theta^ = theta0`, law memory to zero.
    pub fn reset(&mut self) {
        self.clamp = match (self.limits, self.safeguards.saturation()) {
            (Some(l), _) => l,
            (None, Some((lo, hi))) => ([lo; P], [hi; P]),
            (None, None) => ([f64::NEG_INFINITY; P], [f64::INFINITY; P]),
        };
        self.state = self.initial;
        self.theta_hat = self.theta0;
        self.law_state = LawState::zeros();
        self.has_pending = false;
        self.k = 0;
        self.report = RegressorReport::empty();
    }

    /// One time step (module docs, "How a simulator drives it"); returns `u(k)`
    /// (first `p` entries).
    ///
    /// At small capacities (those with constant-length copies, `P N <= 64`, `M <= 8`)
    /// the step is inlined into the caller's loop, as the single-channel
    /// controller's is; at larger ones it is one call.
    #[inline(always)]
    pub fn step(&mut self, input: &RegressorInput<P, N>) -> [f64; P] {
        if Self::EXACT_COPIES {
            self.step_dispatch(input)
        } else {
            self.step_outlined(input)
        }
    }

    #[inline(never)]
    fn step_outlined(&mut self, input: &RegressorInput<P, N>) -> [f64; P] {
        self.step_dispatch(input)
    }

    /// The step's copy for this law and these lengths (`by_law!`).
    #[inline(always)]
    fn step_dispatch(&mut self, input: &RegressorInput<P, N>) -> [f64; P] {
        by_law!(self, step_impl, input)
    }

    #[inline(always)]
    fn step_impl<const EXACT: bool, const LAW: u8>(
        &mut self,
        input: &RegressorInput<P, N>,
    ) -> [f64; P] {
        // `has_pending` stays set: the control below sets it again (one store a step).
        if self.has_pending {
            let mut v = [0.0; P];
            for i in 0..self.len_p::<EXACT>() {
                v[i] = (input.output[i] - input.target[i]) + self.feedback[i];
            }
            self.learn_inner::<EXACT, LAW>(&v);
        } else {
            self.report.e1 = None;
            self.report.v = None;
            self.report.signal = None;
            self.report.frozen = false;
        }
        self.control_inner::<EXACT, LAW>(input)
    }

    /// Complete the pending update (moment 2 alone), dispatched as [`step`](Self::step).
    fn learn_dispatch(&mut self, v: &[f64; P]) {
        by_law!(self, learn_inner, v)
    }

    /// Whether the constant-length copies of the step exist: for small capacities
    /// only (a controller sized for its loop); at large ones their unrolled loops
    /// would cost far more code than they save time, and lengths equal to such
    /// capacities are rare.
    const EXACT_COPIES: bool = P * N <= 64 && M <= 8;

    /// `p`: the capacity itself when `EXACT`, else the run-time length (bounded by
    /// the capacity, which tells the compiler the loops' bounds).
    #[inline(always)]
    fn len_p<const EXACT: bool>(&self) -> usize {
        if EXACT { P } else { self.p.min(P) }
    }

    #[inline(always)]
    fn len_n<const EXACT: bool>(&self) -> usize {
        if EXACT { N } else { self.n.min(N) }
    }

    #[inline(always)]
    fn len_m<const EXACT: bool>(&self, channel: usize) -> usize {
        if EXACT {
            M
        } else {
            self.taps[channel].clamp(1, M)
        }
    }

    /// `u_fb,i(k-1) = K_i E_i(k-1)` of the step waiting for its update, if any
    /// (`v_i(k-1) = e_i(k+n_i-1) + u_fb,i(k-1)` in the normal form).
    pub fn pending_feedback(&self) -> Option<&[f64]> {
        self.has_pending.then(|| &self.feedback[..self.p])
    }

    /// Complete the update of the latest step with the model error `v` (`p` values;
    /// ignored by laws that do not use it) without a new control; the report's `e1`,
    /// `v`, `signal`, `frozen` then describe it. Does nothing if no step is pending.
    pub fn learn(&mut self, v: &[f64]) {
        if !self.has_pending {
            return;
        }
        self.has_pending = false;
        let mut vv = [0.0; P];
        for (i, x) in v.iter().take(self.p).enumerate() {
            vv[i] = *x;
        }
        self.learn_dispatch(&vv);
    }

    /// Complete the update of the latest step from the next sample's `output` and
    /// `target` (what the next [`step`](Self::step) would do first), without a new control.
    pub fn finish(&mut self, output: &[f64], target: &[f64]) {
        let mut v = [0.0; P];
        for i in 0..self.p.min(output.len()).min(target.len()) {
            v[i] = (output[i] - target[i]) + self.feedback[i];
        }
        self.learn(&v[..self.p]);
    }

    /// The law's update for the pending step, through the safeguards, made in place
    /// component by component (the single-channel controller's order:
    /// normalisation, leakage, add, projection). `LAW` is the law's tag, so the
    /// other laws' code is compiled out of each copy.
    #[inline(always)]
    fn learn_inner<const EXACT: bool, const LAW: u8>(&mut self, v: &[f64; P]) {
        let (p, n) = (self.len_p::<EXACT>(), self.len_n::<EXACT>());
        if LAW == FIXED {
            self.report.e1 = None;
            self.report.v = None;
            self.report.signal = None;
            self.report.frozen = false;
            return;
        }
        // The error vector s that drives the update.
        let mut s = [0.0; P];
        match LAW {
            FEL | INVERSE_MODEL => s[..p].copy_from_slice(&self.feedback[..p]),
            COMPOSITE => {
                let d = &self.params.d;
                for i in 0..p {
                    s[i] = self.feedback[i] + d[i] * v[i];
                }
                // Entries from p on are zero in both (only the first p are ever written).
                self.law_state.e1[..p].copy_from_slice(&s[..p]);
            }
            ORACLE => s = self.law_state.e1,
            NORMALIZED_GRADIENT => s[..p].copy_from_slice(&v[..p]),
            _ => s[0] = self.law_state.eps,
        }
        let signal = if p == 1 {
            s[0].abs()
        } else {
            let mut q = 0.0;
            for x in &s[..p] {
                q += x * x;
            }
            libm::sqrt(q)
        };
        // A law without `e1` (or `v`) leaves the report's `None` (set by `reset`)
        // as it is: only the copies of the laws that have one write it, and the
        // law never changes.
        if LAW == NORMALIZED_GRADIENT {
            debug_assert!(self.report.e1.is_none());
        } else {
            set_some::<EXACT, P>(&mut self.report.e1, &s, p);
        }
        if matches!(LAW, COMPOSITE | ORACLE | NORMALIZED_GRADIENT) {
            set_some::<EXACT, P>(&mut self.report.v, v, p);
        } else {
            debug_assert!(self.report.v.is_none());
        }
        self.report.signal = Some(signal);
        // Without dead zone, normalisation, leakage and projection (one test), the
        // update is a plain sum; the path with one is laid out of the common one's way.
        let guard = if self.safeguards.shaping() {
            cold_path();
            if let Some(width) = self.safeguards.dead_zone() {
                if signal <= width {
                    self.report.frozen = true;
                    return;
                }
            }
            Some(Guard {
                den: self.safeguards.normalize().then(|| {
                    // trace G(k) of the pending step: its G is still the report's
                    // (normalisation on, every step computes it).
                    let g = &self.report.g;
                    let mut tr = g[0][0];
                    for i in 1..p {
                        tr += g[i][i];
                    }
                    1.0 + tr
                }),
                leakage: self.safeguards.leakage(),
            })
        } else {
            None
        };
        self.report.frozen = false;
        match LAW {
            NORMALIZED_GRADIENT => {
                // mu Phi^T v / (1 + |W|_F^2), as the single-channel law: phi * (mu v / den).
                let mu = self.law_mu();
                let mut w2 = 0.0;
                for i in 0..p {
                    w2 += dot(&self.phi[i][..n], &self.phi[i][..n]);
                }
                let den = 1.0 + w2;
                let mut scale = [0.0; P];
                for i in 0..p {
                    scale[i] = mu * v[i] / den;
                }
                self.update_all(n, &guard, |c, j| {
                    let mut st = c.phi[0][j] * scale[0];
                    for i in 1..p {
                        st += c.phi[i][j] * scale[i];
                    }
                    st
                });
            }
            AUGMENTED_FEL => {
                let mu = self.law_mu();
                let ls = &mut self.law_state;
                self.gamma.apply(&ls.psi, &mut ls.gpsi, n);
                let den = 1.0 + dot(&ls.psi[..n], &ls.gpsi[..n]);
                let scale = mu * ls.eps / den;
                self.update_all(n, &guard, |c, j| c.law_state.gpsi[j] * scale);
            }
            _ => {
                self.update_all(n, &guard, |c, j| {
                    let mut st = c.gphi[0][j] * s[0];
                    for i in 1..p {
                        st += c.gphi[i][j] * s[i];
                    }
                    st
                });
            }
        }
    }

    /// `theta^_j += step(j)` for `j < n`, through the safeguards (`guard`); without
    /// any (the common case) a plain loop, so no component pays for the options' tests.
    #[inline(always)]
    fn update_all(&mut self, n: usize, guard: &Option<Guard>, step: impl Fn(&Self, usize) -> f64) {
        match guard {
            Some(guard)
                if guard.den.is_some()
                    || guard.leakage.is_some()
                    || self.safeguards.projection().is_some() =>
            {
                for j in 0..n {
                    let st = step(self, j);
                    self.update_component(j, st, guard);
                }
            }
            _ => {
                for j in 0..n {
                    let st = step(self, j);
                    self.theta_hat[j] += st;
                }
            }
        }
    }

    /// `theta^_j += step_j` through normalisation, leakage and projection.
    #[inline(always)]
    fn update_component(&mut self, j: usize, mut st: f64, g: &Guard) {
        if let Some(den) = g.den {
            st /= den;
        }
        let t = &mut self.theta_hat[j];
        if let Some(sigma) = g.leakage {
            st -= (*t - self.theta0[j]) * sigma;
        }
        *t += st;
        if let Some((lo, hi)) = self.safeguards.projection() {
            *t = clamp(*t, lo[j], hi[j]);
        }
    }

    /// Push the newest errors and compute `u(k)` with `theta^(k)`.
    #[inline(always)]
    fn control_inner<const EXACT: bool, const LAW: u8>(
        &mut self,
        input: &RegressorInput<P, N>,
    ) -> [f64; P] {
        let (p, n) = (self.len_p::<EXACT>(), self.len_n::<EXACT>());
        for i in 0..p {
            let m = self.len_m::<EXACT>(i);
            let e = input.output[i] - input.target[i];
            let st = &mut self.state[i];
            for t in 1..m {
                st[t - 1] = st[t];
            }
            st[m - 1] = e;
            self.report.e[i] = e;
            self.feedback[i] = dot(&self.gains[i][..m], &st[..m]);
            for j in 0..n {
                self.phi[i][j] = -input.regressor[i][j];
            }
        }
        let aux = self.law_aux();
        let needs_g = LAW == FEL || LAW == ORACLE || aux.is_some() || self.safeguards.normalize();
        let needs_gphi = matches!(LAW, FEL | INVERSE_MODEL | COMPOSITE | ORACLE);
        if needs_gphi || needs_g {
            for i in 0..p {
                self.gamma.apply(&self.phi[i], &mut self.gphi[i], n);
            }
        }
        if needs_g {
            for i in 0..p {
                for j in 0..p {
                    self.report.g[i][j] = if i == j {
                        self.gamma.quadratic(&self.phi[i], &self.gphi[i], n)
                    } else {
                        dot(&self.phi[i][..n], &self.gphi[j][..n])
                    };
                }
            }
        }
        let mut u_ad = [0.0; P];
        match LAW {
            FEL => alpha_g(
                &mut u_ad,
                self.law_alpha(),
                &self.report.g,
                &self.feedback,
                p,
            ),
            COMPOSITE => {
                if let Some(alpha) = aux {
                    alpha_g(&mut u_ad, alpha, &self.report.g, &self.law_state.e1, p)
                }
            }
            ORACLE => {
                if let RegressorLaw::Oracle {
                    alpha,
                    ref d,
                    theta: ref truth,
                } = self.law
                {
                    // (I - alpha D G) e1 = K E - D Phi theta~.
                    let g = &self.report.g;
                    let mut a = [[0.0; P]; P];
                    let mut rhs = [0.0; P];
                    let mut tilde = [0.0; N];
                    for j in 0..n {
                        tilde[j] = self.theta_hat[j] - truth[j];
                    }
                    for i in 0..p {
                        rhs[i] = self.feedback[i] - d[i] * dot(&self.phi[i][..n], &tilde[..n]);
                        for j in 0..p {
                            let delta = if i == j { 1.0 } else { 0.0 };
                            a[i][j] = delta - alpha * d[i] * g[i][j];
                        }
                    }
                    let e1 = solve(a, rhs, p);
                    self.law_state.e1 = e1;
                    alpha_g(&mut u_ad, alpha, g, &e1, p);
                }
            }
            AUGMENTED_FEL => self.augmented_control::<EXACT>(),
            _ => {}
        }
        let mut u = [0.0; P];
        for i in 0..p {
            let u_ff = input.known[i] - dot(&self.phi[i][..n], &self.theta_hat[..n]);
            let unsat = input.preview[i] + u_ff - self.feedback[i] + u_ad[i];
            // Without limits the bounds are infinite: clamp(x, -inf, inf) = x for every
            // x, NaN included, and the step takes no branch for it.
            let sat = clamp(unsat, self.clamp.0[i], self.clamp.1[i]);
            self.report.u_ff[i] = u_ff;
            self.report.u_fb[i] = self.feedback[i];
            self.report.u_ad[i] = u_ad[i];
            self.report.u_unsaturated[i] = unsat;
            self.report.u[i] = sat;
            u[i] = sat;
        }
        self.report.k = self.k;
        self.has_pending = true;
        self.k += 1;
        u
    }

    /// `alpha` of `fel` and `oracle` (0 for the others).
    #[inline(always)]
    fn law_alpha(&self) -> f64 {
        self.params.alpha
    }

    /// `alpha` of `composite`'s auxiliary term, if on.
    #[inline(always)]
    fn law_aux(&self) -> Option<f64> {
        self.params.aux
    }

    /// `mu` of `normalized-gradient` and `augmented-fel` (0 for the others).
    #[inline(always)]
    fn law_mu(&self) -> f64 {
        self.params.mu
    }

    /// `augmented-fel`'s filters at time `k` (channel 0), as [`AugmentedFel`](crate::AugmentedFel).
    #[inline(always)]
    fn augmented_control<const EXACT: bool>(&mut self) {
        let (n, m) = (self.len_n::<EXACT>(), self.len_m::<EXACT>(0));
        let k = &self.gains[0][..m];
        let ls = &mut self.law_state;
        let mut col = [0.0; M];
        for j in 0..n {
            for t in 0..m {
                col[t] = ls.x[t][j];
            }
            ls.psi[j] = dot(&col[..m], k);
        }
        let zeta = dot(k, &ls.z[..m]);
        let phi = &self.phi[0];
        let theta = &self.theta_hat;
        let model = dot(&phi[..n], &theta[..n]);
        ls.eps = self.feedback[0] - dot(&ls.psi[..n], &theta[..n]) + zeta;
        for t in 1..m {
            ls.x[t - 1] = ls.x[t];
            ls.z[t - 1] = ls.z[t];
        }
        for j in 0..n {
            ls.x[m - 1][j] = phi[j] - ls.psi[j];
        }
        ls.z[m - 1] = model - zeta;
    }

    /// The report of the latest step.
    #[inline]
    pub fn report(&self) -> &RegressorReport<P> {
        &self.report
    }

    /// The current estimate (first `n` entries): `theta^(k)` after a `step` at `k`,
    /// `theta^(k+1)` after `learn`/`finish`.
    #[inline]
    pub fn theta_hat(&self) -> &[f64] {
        &self.theta_hat[..self.n]
    }

    /// Overwrite the current estimate (`n` values; a warm start): not validated, not projected.
    pub fn set_theta_hat(&mut self, theta_hat: &[f64]) {
        let n = self.n.min(theta_hat.len());
        self.theta_hat[..n].copy_from_slice(&theta_hat[..n]);
    }

    /// `theta0` (also the leakage target).
    pub fn theta0(&self) -> &[f64] {
        &self.theta0[..self.n]
    }

    /// The error state `E_i(k)` of channel `i` (newest last).
    pub fn error_state(&self, channel: usize) -> &[f64] {
        &self.state[channel][..self.taps[channel]]
    }

    /// The gains `K_i` of channel `i` (`K1`, oldest sample, first).
    pub fn gains(&self, channel: usize) -> &[f64] {
        &self.gains[channel][..self.taps[channel]]
    }

    /// The number of channels `p`.
    pub fn channels(&self) -> usize {
        self.p
    }

    /// The number of basis functions `n`.
    pub fn basis_len(&self) -> usize {
        self.n
    }

    /// The error structure.
    pub fn structure(&self) -> ErrorStructure {
        self.structure
    }

    /// The law (with its parameters).
    pub fn law(&self) -> &RegressorLaw<P, N> {
        &self.law
    }

    /// The safeguards in force.
    pub fn safeguards(&self) -> &Safeguards<N> {
        &self.safeguards
    }

    /// The per-channel input limits, if set.
    pub fn input_limits(&self) -> Option<(&[f64], &[f64])> {
        self.limits
            .as_ref()
            .map(|(l, h)| (&l[..self.p], &h[..self.p]))
    }

    /// The number of steps since the last reset (the next `k`).
    pub fn time(&self) -> u64 {
        self.k
    }
}

/// The safeguards acting on each component of an update.
struct Guard {
    den: Option<f64>,
    leakage: Option<f64>,
}

// The laws' tags (const generic parameters of the step's copies).
const FEL: u8 = 0;
const INVERSE_MODEL: u8 = 1;
const FIXED: u8 = 2;
const COMPOSITE: u8 = 3;
const ORACLE: u8 = 4;
const NORMALIZED_GRADIENT: u8 = 5;
const AUGMENTED_FEL: u8 = 6;

/// `*slot = Some(*x)` for a vector whose entries from `p` on are zero (so are the
/// slot's, if it holds one): at a large capacity only the first `p` are copied.
#[inline(always)]
fn set_some<const EXACT: bool, const P: usize>(
    slot: &mut Option<[f64; P]>,
    x: &[f64; P],
    p: usize,
) {
    match slot {
        Some(a) if !EXACT && P > 2 => a[..p].copy_from_slice(&x[..p]),
        _ => *slot = Some(*x),
    }
}

/// `out_i = sum_j (alpha G_ij) x_j` (for `p = 1`: `alpha g x`, the single-channel order).
#[inline(always)]
fn alpha_g<const P: usize>(
    out: &mut [f64; P],
    alpha: f64,
    g: &[[f64; P]; P],
    x: &[f64; P],
    p: usize,
) {
    for i in 0..p {
        let mut acc = alpha * g[i][0] * x[0];
        for j in 1..p {
            acc += alpha * g[i][j] * x[j];
        }
        out[i] = acc;
    }
}

/// `a x = b` for `p <= P` by Gaussian elimination with partial pivoting (a zero pivot
/// gives non-finite values, which stay visible in `u`); `p = 1`: `b / a`.
#[inline(always)]
fn solve<const P: usize>(mut a: [[f64; P]; P], mut b: [f64; P], p: usize) -> [f64; P] {
    for c in 0..p {
        let mut piv = c;
        for r in c + 1..p {
            if a[r][c].abs() > a[piv][c].abs() {
                piv = r;
            }
        }
        a.swap(c, piv);
        b.swap(c, piv);
        for r in c + 1..p {
            let f = a[r][c] / a[c][c];
            for j in c..p {
                a[r][j] -= f * a[c][j];
            }
            b[r] -= f * b[c];
        }
    }
    let mut x = [0.0; P];
    for c in (0..p).rev() {
        let mut s = b[c];
        for j in c + 1..p {
            s -= a[c][j] * x[j];
        }
        x[c] = s / a[c][c];
    }
    x
}

fn check_box<const N: usize>(
    s: &Safeguards<N>,
    theta: &[f64; N],
    n: usize,
) -> Result<(), CoreError> {
    if let Some((lo, hi)) = s.projection() {
        for i in 0..n {
            if !(theta[i] >= lo[i] && theta[i] <= hi[i]) {
                return Err(CoreError::InitialOutsideProjection { index: i });
            }
        }
    }
    Ok(())
}

/// Marks the branch that calls it as rarely taken (its code is laid out of the
/// way of the common path); does nothing.
#[cold]
#[inline(never)]
fn cold_path() {}

/// Clamp that never panics and lets NaN through (as the single-channel saturation).
#[inline(always)]
fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}
