//! The discrete Lyapunov (Stein) equation `A^T P A - P = -W`.

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// Orders up to which the Kronecker form is used unconditionally.
const KRONECKER_MAX: usize = 24;

/// Orders beyond which the Kronecker form (`n^2 x n^2`, `O(n^6)` work) is
/// never built: at order 100 it is 800 MB and minutes of LU.
const KRONECKER_LIMIT: usize = 48;

/// Solves `A^T P A - P = -W` for `P` by the Kronecker form
/// `(I - A^T (x) A^T) vec P = vec W` (LU with partial pivoting); the result is
/// symmetrised when `W` is symmetric. Unique when no two eigenvalues of `A`
/// multiply to 1 (always when `A` is Schur stable).
///
/// Above order 24 the Kronecker system costs `O(n^6)` (an order-60
/// certificate took a minute), so a Schur-stable `A` is solved instead by the
/// squared Smith iteration `P <- P + A_k^T P A_k`, `A_k <- A_k^2` (`O(n^3)`
/// per squaring, about 25 squarings for a spectral radius of `1 - 1e-6`),
/// followed by two steps of iterative refinement on the residual. A non-Schur
/// `A` falls back to the Kronecker form up to order 48 and is refused above.
pub fn solve_stein(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n || w.nrows() != n || w.ncols() != n {
        return Err(Error::invalid("stein", "dimension mismatch"));
    }
    if n > KRONECKER_MAX {
        if let Some(p) = smith(a, w) {
            return Ok(finish(w, p));
        }
        if n > KRONECKER_LIMIT {
            return Err(Error::IllConditioned(format!(
                "Stein equation of order {n}: A is not Schur stable (the squared Smith \
                 iteration diverges) and the order is too high for the direct solver"
            )));
        }
    }
    kronecker(a, w)
}

/// The squared Smith iteration with two refinement steps; `None` if it does
/// not converge (`A` not Schur stable, or too close to the circle).
fn smith(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let sweep = |rhs: &DMatrix<f64>| -> Option<DMatrix<f64>> {
        let mut p = rhs.clone();
        let mut ak = a.clone();
        for _ in 0..64 {
            let term = ak.transpose() * &p * &ak;
            p += &term;
            if !p.iter().all(|v| v.is_finite()) {
                return None;
            }
            if term.amax() <= 1e-18 * p.amax().max(1e-300) {
                return Some(p);
            }
            ak = &ak * &ak;
            if !(ak.amax() < 1e150) {
                return None;
            }
        }
        None
    };
    let mut p = sweep(w)?;
    for _ in 0..2 {
        let residual = w - (&p - a.transpose() * &p * a);
        if residual.amax() <= 1e-16 * p.amax() {
            break;
        }
        p += sweep(&residual)?;
    }
    Some(p)
}

fn finish(w: &DMatrix<f64>, p: DMatrix<f64>) -> DMatrix<f64> {
    let symmetric = (w - w.transpose()).norm() <= 1e-14 * w.norm().max(1e-300);
    if symmetric {
        (&p + p.transpose()) * 0.5
    } else {
        p
    }
}

/// The Stein equation solved directly through its Kronecker form (the
/// solver up to order `KRONECKER_MAX`, and the fallback of the Smith iteration).
pub fn kronecker(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    let at = a.transpose();
    let nn = n * n;
    // vec is column-major: vec(A^T P A) = (A^T kron A^T) vec(P).
    let mut k = DMatrix::<f64>::identity(nn, nn);
    for i in 0..n {
        for j in 0..n {
            let aij = at[(i, j)];
            if aij == 0.0 {
                continue;
            }
            for p in 0..n {
                for q in 0..n {
                    k[(i * n + p, j * n + q)] -= aij * at[(p, q)];
                }
            }
        }
    }
    let rhs = nalgebra::DVector::from_column_slice(w.as_slice());
    let x = k
        .lu()
        .solve(&rhs)
        .ok_or_else(|| Error::IllConditioned("Lyapunov equation is singular".into()))?;
    let p = DMatrix::from_column_slice(n, n, x.as_slice());
    if x.iter().any(|v| !v.is_finite()) {
        return Err(Error::IllConditioned(
            "Lyapunov solution is not finite".into(),
        ));
    }
    Ok(finish(w, p))
}
