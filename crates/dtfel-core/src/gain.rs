//! The adaptation gain `Gamma` (symmetric positive definite).

use nalgebra::{Cholesky, SMatrix, SVector};

use crate::error::{CoreError, finite};

/// The paper's adaptation gain `Gamma = Gamma^T > 0` (eq. 7, 8, 15): a scalar
/// times the identity, a diagonal, or a full symmetric matrix. Built only through
/// the validating constructors, so a value of this type is always symmetric
/// positive definite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptationGain<const N: usize> {
    pub(crate) kind: Kind<N>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Kind<const N: usize> {
    Scalar(f64),
    Diagonal(SVector<f64, N>),
    Full(SMatrix<f64, N, N>),
}

const FIELD: &str = "gamma";

impl<const N: usize> AdaptationGain<N> {
    /// `Gamma = gamma I`, `gamma` finite and `> 0`.
    pub fn scalar(gamma: f64) -> Result<Self, CoreError> {
        finite(FIELD, gamma)?;
        if gamma <= 0.0 {
            return Err(CoreError::NotPositiveDefinite {
                field: FIELD,
                min_eigenvalue: gamma,
            });
        }
        Ok(Self {
            kind: Kind::Scalar(gamma),
        })
    }

    /// `Gamma = diag(diagonal)`, every entry finite and `> 0`.
    pub fn diagonal(diagonal: impl Into<SVector<f64, N>>) -> Result<Self, CoreError> {
        let d: SVector<f64, N> = diagonal.into();
        if d.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite { field: FIELD });
        }
        let min = d.iter().copied().fold(f64::INFINITY, f64::min);
        if N > 0 && min <= 0.0 {
            return Err(CoreError::NotPositiveDefinite {
                field: FIELD,
                min_eigenvalue: min,
            });
        }
        Ok(Self {
            kind: Kind::Diagonal(d),
        })
    }

    /// A full matrix: finite, symmetric (to `1e-12` relative to its largest entry;
    /// it is then symmetrised exactly) and positive definite (decided by a Cholesky
    /// factorisation).
    pub fn full(matrix: SMatrix<f64, N, N>) -> Result<Self, CoreError> {
        if matrix.iter().any(|x| !x.is_finite()) {
            return Err(CoreError::NonFinite { field: FIELD });
        }
        let scale = matrix.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        for i in 0..N {
            for j in (i + 1)..N {
                if (matrix[(i, j)] - matrix[(j, i)]).abs() > 1e-12 * scale {
                    return Err(CoreError::NotSymmetric { field: FIELD });
                }
            }
        }
        let sym = (matrix + matrix.transpose()) * 0.5;
        if N > 0 && Cholesky::new(sym).is_none() {
            return Err(CoreError::NotPositiveDefinite {
                field: FIELD,
                min_eigenvalue: min_eigenvalue(&sym),
            });
        }
        Ok(Self {
            kind: Kind::Full(sym),
        })
    }

    /// `Gamma x`.
    #[inline]
    pub fn apply(&self, x: &SVector<f64, N>) -> SVector<f64, N> {
        match &self.kind {
            Kind::Scalar(s) => x * *s,
            Kind::Diagonal(d) => d.component_mul(x),
            Kind::Full(m) => m * x,
        }
    }

    /// The quadratic form `x^T Gamma x`; with `x = phi(k)` this is the paper's
    /// `g(k) = phi^T Gamma phi` (eq. 7, 8).
    #[inline]
    pub fn quadratic(&self, x: &SVector<f64, N>) -> f64 {
        match &self.kind {
            Kind::Scalar(s) => s * x.norm_squared(),
            Kind::Diagonal(d) => d.iter().zip(x.iter()).map(|(d, x)| d * x * x).sum(),
            Kind::Full(m) => x.dot(&(m * x)),
        }
    }

    /// `Gamma` as a full matrix (for analysis, e.g. `Gamma^-1` in the Lyapunov function).
    pub fn matrix(&self) -> SMatrix<f64, N, N> {
        match &self.kind {
            Kind::Scalar(s) => SMatrix::<f64, N, N>::identity() * *s,
            Kind::Diagonal(d) => SMatrix::<f64, N, N>::from_diagonal(d),
            Kind::Full(m) => *m,
        }
    }
}

/// Smallest eigenvalue of a symmetric matrix, by bisection on the shift `s` for
/// which `A - s I` stops being positive definite (decided by Cholesky): it lies in
/// `[-|A|_F, |A|_F]`, and 100 halvings pin it to rounding.
fn min_eigenvalue<const N: usize>(a: &SMatrix<f64, N, N>) -> f64 {
    let r = a.norm();
    let (mut lo, mut hi) = (-r - 1e-300, r + 1e-300);
    let id = SMatrix::<f64, N, N>::identity();
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if Cholesky::new(a - id * mid).is_some() {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}
