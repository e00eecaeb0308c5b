//! The controller: error filter, law, safeguards and estimate in one value.

use nalgebra::SVector;

use crate::error::CoreError;
use crate::filter::ErrorFilter;
use crate::gain::AdaptationGain;
use crate::law::{Law, Sample};
use crate::safeguards::Safeguards;

/// What a real loop has at time `k` (docs/theory.md): the newest measured output, the
/// reference and its one-step preview, and the caller-evaluated `f0(k)`, `phi(k)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepInput<const N: usize> {
    /// The newest measured output `x_n(k) = y(k+n-1)`.
    pub x_n: f64,
    /// The reference `x_d(k+n-1)` matching `x_n(k)`.
    pub x_d: f64,
    /// The preview `x_d(k+n)` (the `x_d(k+n)` of eq. 7, 8).
    pub x_d_preview: f64,
    /// The known part `f0(k)` of the plant (the part of `f^` of eq. 9, 11 that is not learned).
    pub f0: f64,
    /// The basis vector `phi(k)` (eq. 5, 11).
    pub phi: SVector<f64, N>,
}

impl<const N: usize> StepInput<N> {
    /// The newest error `e(k+n-1) = x_n(k) - x_d(k+n-1)`.
    #[inline]
    pub fn error(&self) -> f64 {
        self.x_n - self.x_d
    }
}

/// Everything a trace needs about the latest step `k` (docs/scenario-format.md trace columns).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport<const N: usize> {
    /// The time index `k` of the step.
    pub k: u64,
    /// The newest error `e(k+n-1)` formed in this step.
    pub e: f64,
    /// The applied input `u(k)` (after saturation; eq. 7).
    pub u: f64,
    /// `u(k)` before saturation (equal to `u` without it).
    pub u_unsaturated: f64,
    /// `u_ff(k) = -f0(k) - phi(k)^T theta^(k)` (eq. 9, 11).
    pub u_ff: f64,
    /// `u_fb(k) = K E(k)`, the feedback error (eq. 10, 14); it enters `u` with a minus sign.
    pub u_fb: f64,
    /// `u_ad(k)`, the law's adaptive term (eq. 8 without `x_d(k+n)`).
    pub u_ad: f64,
    /// `g(k) = phi(k)^T Gamma phi(k)`.
    pub g: f64,
    /// `e1` of the update just made (`theta^(k-1) -> theta^(k)`), if the law has one.
    pub e1: Option<f64>,
    /// `v(k-1)` used by the update just made, if the law uses it.
    pub v: Option<f64>,
    /// The signal that drove the update just made (what the dead zone looks at); `None` if none was made.
    pub signal: Option<f64>,
    /// `true` if the dead zone suppressed the update just made.
    pub frozen: bool,
    /// `theta^(k)`, the estimate that produced `u(k)`.
    pub theta_hat: SVector<f64, N>,
}

impl<const N: usize> StepReport<N> {
    fn empty(theta_hat: SVector<f64, N>) -> Self {
        Self {
            k: 0,
            e: 0.0,
            u: 0.0,
            u_unsaturated: 0.0,
            u_ff: 0.0,
            u_fb: 0.0,
            u_ad: 0.0,
            g: 0.0,
            e1: None,
            v: None,
            signal: None,
            frozen: false,
            theta_hat,
        }
    }
}

/// The data of time `k` kept until `v(k)` arrives.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Pending<const N: usize> {
    phi: SVector<f64, N>,
    feedback: f64,
    g: f64,
}

/// The DTFEL controller of docs/theory.md: `M` error taps, `N` basis functions, law `L`.
///
/// `u(k) = x_d(k+n) - f0(k) - phi(k)^T theta^(k) - K E(k) + u_ad(k)` (eq. 7).
///
/// [`step`](Controller::step) does, at time `k`:
/// 1. forms the newest error `e(k+n-1) = x_n(k) - x_d(k+n-1)`;
/// 2. if `k > 0`, completes learning for `k-1`: `v(k-1) = e(k+n-1) + K E(k-1)` and
///    `theta^(k) = theta^(k-1) + ...` (law, then [`Safeguards`]);
/// 3. pushes `e(k+n-1)` into the error state, giving `E(k)`;
/// 4. computes `u(k)` (saturated if asked) and records a [`StepReport`].
///
/// [`learn`](Controller::learn) and [`control`](Controller::control) are moments 2
/// and 3–4 on their own, for a simulator that computes `v` itself.
/// Nothing allocates; a step is a few dozen floating-point operations.
/// Non-finite inputs are not filtered: they propagate (and stay visible) in `u` and `theta^`.
#[derive(Clone, Debug)]
pub struct Controller<L, const M: usize, const N: usize> {
    filter: ErrorFilter<M>,
    law: L,
    gamma: AdaptationGain<N>,
    safeguards: Safeguards<N>,
    theta0: SVector<f64, N>,
    theta_hat: SVector<f64, N>,
    initial_errors: SVector<f64, M>,
    /// The step waiting for its `v` (valid while `has_pending`; kept in
    /// place rather than as an `Option` that `take` would move out, a copy
    /// the CPU then stalls on when reading it back).
    pending: Pending<N>,
    has_pending: bool,
    k: u64,
    last_update: LearnReport,
    report: StepReport<N>,
}

/// What the update just made used (returned by [`Controller::learn`], repeated in
/// the next [`StepReport`]). All `None` when no update was made (no pending step,
/// or a law without update such as [`Fixed`](crate::Fixed)).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LearnReport {
    /// `e1` of the update, if the law has one.
    pub e1: Option<f64>,
    /// `v` used by the update, if the law uses it.
    pub v: Option<f64>,
    /// The signal that drove the update (what the dead zone looks at).
    pub signal: Option<f64>,
    /// `true` if the dead zone suppressed the update.
    pub frozen: bool,
}

impl<L: Law<M, N>, const M: usize, const N: usize> Controller<L, M, N> {
    /// A controller with gains `K = [K1 .. Km]` (`K1` on the oldest error sample),
    /// adaptation gain `Gamma`, the law, `theta^(0) = theta0 = 0`, no safeguards and
    /// a zero initial error state.
    ///
    /// Errors: non-finite gains; all-zero gains with a law that learns only from
    /// `K E` ([`CoreError::NoFeedback`]).
    pub fn new(
        gains: [f64; M],
        adaptation_gain: AdaptationGain<N>,
        law: L,
    ) -> Result<Self, CoreError> {
        let filter = ErrorFilter::new(gains)?;
        if law.needs_feedback() && filter.is_zero() {
            return Err(CoreError::NoFeedback);
        }
        Ok(Self {
            filter,
            law,
            gamma: adaptation_gain,
            safeguards: Safeguards::new(),
            theta0: SVector::zeros(),
            theta_hat: SVector::zeros(),
            initial_errors: SVector::zeros(),
            pending: Pending {
                phi: SVector::zeros(),
                feedback: 0.0,
                g: 0.0,
            },
            has_pending: false,
            k: 0,
            last_update: LearnReport::default(),
            report: StepReport::empty(SVector::zeros()),
        })
    }

    /// Set the initial estimate `theta^(0) = theta0` (finite, inside the projection
    /// box if any) and reset.
    pub fn with_theta0(mut self, theta0: impl Into<SVector<f64, N>>) -> Result<Self, CoreError> {
        let theta0 = theta0.into();
        if theta0.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite { field: "theta0" });
        }
        self.safeguards.check_in_box(&theta0)?;
        self.theta0 = theta0;
        self.reset();
        Ok(self)
    }

    /// Set the safeguards (the projection box must contain `theta0`) and reset.
    pub fn with_safeguards(mut self, safeguards: Safeguards<N>) -> Result<Self, CoreError> {
        safeguards.check_in_box(&self.theta0)?;
        self.safeguards = safeguards;
        self.reset();
        Ok(self)
    }

    /// Set the errors known from the initial state and reset. For relative degree
    /// `n > 1`, `E(0)` holds `e(0), ..., e(n-1)`: step 0 forms `e(n-1)` from `x_n(0)`,
    /// so give the older ones here, `errors = [e(0), ..., e(n-2)]` (oldest first;
    /// in general the samples preceding the first pushed one, at most `M - 1`;
    /// fewer are padded with zeros on the old side).
    pub fn with_initial_errors(mut self, errors: &[f64]) -> Result<Self, CoreError> {
        self.set_initial_errors(errors)?;
        Ok(self)
    }

    /// As [`with_initial_errors`](Self::with_initial_errors), in place.
    pub fn set_initial_errors(&mut self, errors: &[f64]) -> Result<(), CoreError> {
        if errors.len() > M - 1 {
            return Err(CoreError::TooManyInitialErrors {
                given: errors.len(),
                max: M - 1,
            });
        }
        if errors.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite {
                field: "initial errors",
            });
        }
        let mut state = SVector::<f64, M>::zeros();
        let offset = M - errors.len();
        for (i, e) in errors.iter().enumerate() {
            state[offset + i] = *e;
        }
        self.initial_errors = state;
        self.reset();
        Ok(())
    }

    /// Back to time 0: error state to the initial errors, `theta^ = theta0`, law reset.
    pub fn reset(&mut self) {
        self.filter.set_error_state(self.initial_errors);
        self.theta_hat = self.theta0;
        self.law.reset();
        self.has_pending = false;
        self.k = 0;
        self.last_update = LearnReport::default();
        self.report = StepReport::empty(self.theta0);
    }

    /// One time step (moments 1–4 above); returns the input `u(k)` to apply.
    #[inline]
    pub fn step(&mut self, input: &StepInput<N>) -> f64 {
        let report = self.step_report(input);
        self.report = report;
        report.u
    }

    /// As [`step`](Self::step), returning the step's report by value instead of
    /// keeping it for [`report`](Self::report) (which still shows the latest
    /// `step`'s). Inlined into a loop that reads only some of its fields (a
    /// simulator writing a trace row now and then), the others cost nothing.
    #[inline(always)]
    pub fn step_report(&mut self, input: &StepInput<N>) -> StepReport<N> {
        // theta^ stays in a local across both moments, so u(k) reads the freshly
        // updated estimate from registers rather than reloading what was just stored.
        let mut theta = self.theta_hat;
        let last = if self.has_pending {
            self.has_pending = false;
            let v = input.error() + self.pending.feedback;
            let last = self.learn_inner(v, &mut theta);
            self.theta_hat = theta;
            last
        } else {
            // What a `learn` on its own made, if anything.
            core::mem::take(&mut self.last_update)
        };
        self.control_inner(input, &theta, last)
    }

    /// `K E(k-1)` of the step waiting for its `v`, if any: `v(k-1) = e(k+n-1) + K E(k-1)`.
    #[inline]
    pub fn pending_feedback(&self) -> Option<f64> {
        self.has_pending.then_some(self.pending.feedback)
    }

    /// Moment 2 alone: complete learning for the latest `control` with the model
    /// error `v` of that step (`theta^(k) -> theta^(k+1)`, law then safeguards).
    /// Does nothing (and reports nothing) if there is no such step (before the
    /// first `control`, or twice for one step).
    #[inline]
    pub fn learn(&mut self, v: f64) -> LearnReport {
        if !self.has_pending {
            return LearnReport::default();
        }
        self.has_pending = false;
        let mut theta = self.theta_hat;
        self.last_update = self.learn_inner(v, &mut theta);
        self.theta_hat = theta;
        self.last_update
    }

    /// Moments 3–4 alone: push `e(k+n-1) = x_n(k) - x_d(k+n-1)` into the error
    /// state and compute `u(k)` with the current `theta^(k)`. A pending step not
    /// completed by [`learn`](Self::learn) is dropped (no update for it).
    #[inline]
    pub fn control(&mut self, input: &StepInput<N>) -> f64 {
        let theta = self.theta_hat;
        let last = core::mem::take(&mut self.last_update);
        let report = self.control_inner(input, &theta, last);
        self.report = report;
        report.u
    }

    /// The law's update for the pending sample, through the safeguards, applied to `theta`.
    #[inline(always)]
    fn learn_inner(&mut self, v: f64, theta: &mut SVector<f64, N>) -> LearnReport {
        let p = &self.pending;
        let sample = Sample {
            k: self.k - 1,
            error_state: self.filter.error_state(),
            gains: self.filter.gains(),
            feedback: p.feedback,
            phi: &p.phi,
            g: p.g,
            theta_hat: theta,
            adaptation_gain: &self.gamma,
        };
        match self.law.learn(&sample, v) {
            Some(update) => {
                let frozen = self.safeguards.apply(theta, &self.theta0, &update, p.g);
                LearnReport {
                    e1: update.e1,
                    v: update.v,
                    signal: Some(update.signal),
                    frozen,
                }
            }
            None => LearnReport::default(),
        }
    }

    /// Push the newest error and compute `u(k)` with `theta = theta^(k)` (equal to
    /// `self.theta_hat`); `last` is the update just made. Returns the step's report.
    #[inline(always)]
    fn control_inner(
        &mut self,
        input: &StepInput<N>,
        theta: &SVector<f64, N>,
        last: LearnReport,
    ) -> StepReport<N> {
        let e = input.error();
        self.filter.push(e);
        let feedback = self.filter.feedback();
        let g = self.gamma.quadratic(&input.phi);
        let sample = Sample {
            k: self.k,
            error_state: self.filter.error_state(),
            gains: self.filter.gains(),
            feedback,
            phi: &input.phi,
            g,
            theta_hat: theta,
            adaptation_gain: &self.gamma,
        };
        let u_ad = self.law.control(&sample);
        let u_ff = -input.f0 - input.phi.dot(theta);
        let u_unsaturated = input.x_d_preview + u_ff - feedback + u_ad;
        let u = self.safeguards.saturate(u_unsaturated);
        let report = StepReport {
            k: self.k,
            e,
            u,
            u_unsaturated,
            u_ff,
            u_fb: feedback,
            u_ad,
            g,
            e1: last.e1,
            v: last.v,
            signal: last.signal,
            frozen: last.frozen,
            theta_hat: *theta,
        };
        self.pending = Pending {
            phi: input.phi,
            feedback,
            g,
        };
        self.has_pending = true;
        self.k += 1;
        report
    }

    /// The report of the latest step.
    #[inline]
    pub fn report(&self) -> &StepReport<N> {
        &self.report
    }

    /// The current estimate: `theta^(k)` after a `step` at `k`, `theta^(k+1)` after the next `learn`.
    #[inline]
    pub fn theta_hat(&self) -> &SVector<f64, N> {
        &self.theta_hat
    }

    /// Overwrite the current estimate (e.g. a warm start); not validated, not projected.
    pub fn set_theta_hat(&mut self, theta_hat: SVector<f64, N>) {
        self.theta_hat = theta_hat;
    }

    /// The initial estimate `theta0` (also the leakage target).
    pub fn theta0(&self) -> &SVector<f64, N> {
        &self.theta0
    }

    /// The number of `control` calls since the last reset (the next `k`).
    pub fn time(&self) -> u64 {
        self.k
    }

    /// The error filter (gains `K`, error state `E(k)`).
    pub fn error_filter(&self) -> &ErrorFilter<M> {
        &self.filter
    }

    /// The error state `E(k)`, newest last.
    pub fn error_state(&self) -> &SVector<f64, M> {
        self.filter.error_state()
    }

    /// The adaptation gain `Gamma`.
    pub fn adaptation_gain(&self) -> &AdaptationGain<N> {
        &self.gamma
    }

    /// The safeguards in force.
    pub fn safeguards(&self) -> &Safeguards<N> {
        &self.safeguards
    }

    /// The law.
    pub fn law(&self) -> &L {
        &self.law
    }

    /// The law, mutably (e.g. for a law with run-time state the caller updates).
    pub fn law_mut(&mut self) -> &mut L {
        &mut self.law
    }
}
