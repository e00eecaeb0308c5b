//! The error state `E(k)` and the feedback error `K E(k)`.

use nalgebra::{SMatrix, SVector};

use crate::error::CoreError;

/// The feedback part of the controller: the gains `K = [K1 .. Km]` and the
/// error state (the paper's tracking error vector `e` of eq. 10, 12, taken in
/// causal order)
///
/// `E(k) = [e(k+n-m), ..., e(k+n-1)]`, newest last, `K1` multiplying the **oldest** sample,
///
/// so that the error model (eq. 12, 13) is `E(k+1) = A E(k) + b v(k)` with `A` the
/// companion matrix whose last row is `[-K1 .. -Km]` and `b = e_m`.
/// Samples before time 0 are zero unless given as initial errors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorFilter<const M: usize> {
    gains: SVector<f64, M>,
    state: SVector<f64, M>,
}

impl<const M: usize> ErrorFilter<M> {
    /// Gains `[K1 .. Km]`, oldest sample first; all finite. The error state starts at zero.
    /// `M` must be at least 1 (checked at compile time).
    pub fn new(gains: [f64; M]) -> Result<Self, CoreError> {
        const { assert!(M >= 1, "an error filter needs at least one tap") };
        if gains.iter().any(|k| !k.is_finite()) {
            return Err(CoreError::NonFinite { field: "gains" });
        }
        Ok(Self {
            gains: SVector::from(gains),
            state: SVector::zeros(),
        })
    }

    /// The gain row vector `K` (eq. 10, 13, 14), `K1` first (oldest sample).
    #[inline]
    pub fn gains(&self) -> &SVector<f64, M> {
        &self.gains
    }

    /// The error state `E(k)`, newest sample last.
    #[inline]
    pub fn error_state(&self) -> &SVector<f64, M> {
        &self.state
    }

    /// The feedback error `K E(k)` (eq. 10, 14: `u_fb`).
    #[inline]
    pub fn feedback(&self) -> f64 {
        self.gains.dot(&self.state)
    }

    /// Shift the oldest sample out and append `e` as the newest: `E(k-1) -> E(k)`.
    #[inline]
    pub fn push(&mut self, e: f64) {
        for i in 1..M {
            self.state[i - 1] = self.state[i];
        }
        self.state[M - 1] = e;
    }

    /// Overwrite the error state (newest last).
    #[inline]
    pub fn set_error_state(&mut self, state: SVector<f64, M>) {
        self.state = state;
    }

    /// Zero the error state.
    pub fn reset(&mut self) {
        self.state = SVector::zeros();
    }

    /// `true` when every gain is zero (no feedback at all).
    pub fn is_zero(&self) -> bool {
        self.gains.iter().all(|k| *k == 0.0)
    }

    /// The companion matrix `A` of eq. (13): ones on the superdiagonal, last row `[-K1 .. -Km]`.
    pub fn companion(&self) -> SMatrix<f64, M, M> {
        let mut a = SMatrix::<f64, M, M>::zeros();
        for i in 0..M - 1 {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..M {
            a[(M - 1, j)] = -self.gains[j];
        }
        a
    }
}
