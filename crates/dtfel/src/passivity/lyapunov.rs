//! The discrete Lyapunov (Stein) equation `A^T P A - P = -W`.

use crate::error::{Error, Result};
use nalgebra::DMatrix;

/// Solves `A^T P A - P = -W` for `P` by the Kronecker form
/// `(I - A^T (x) A^T) vec P = vec W` (LU with partial pivoting); the result is
/// symmetrised when `W` is symmetric. Unique when no two eigenvalues of `A`
/// multiply to 1 (always when `A` is Schur stable).
pub fn solve_stein(a: &DMatrix<f64>, w: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = a.nrows();
    if a.ncols() != n || w.nrows() != n || w.ncols() != n {
        return Err(Error::invalid("stein", "dimension mismatch"));
    }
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
    let symmetric = (w - w.transpose()).norm() <= 1e-14 * w.norm().max(1e-300);
    Ok(if symmetric {
        (&p + p.transpose()) * 0.5
    } else {
        p
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stein_residual_is_small() {
        let a = DMatrix::from_row_slice(3, 3, &[0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -0.2, 0.3, 0.5]);
        let w = DMatrix::identity(3, 3);
        let p = solve_stein(&a, &w).unwrap();
        let res = a.transpose() * &p * &a - &p + &w;
        assert!(res.norm() < 1e-12 * p.norm());
    }
}
