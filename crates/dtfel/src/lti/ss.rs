//! SISO state space `(A, b, c, d)`.

use crate::error::{Error, Result, check_finite};
use crate::lti::{Poly, TransferFunction, roots};
use nalgebra::{DMatrix, DVector, RowDVector};
use num_complex::Complex64;

/// A SISO discrete-time state-space model `x(k+1) = A x + b u`, `y = c x + d u`,
/// i.e. `H(z) = c (zI - A)^-1 b + d`.
#[derive(Debug, Clone, PartialEq)]
pub struct StateSpace {
    /// State matrix `A` (n x n).
    pub a: DMatrix<f64>,
    /// Input vector `b` (n).
    pub b: DVector<f64>,
    /// Output row `c` (1 x n).
    pub c: RowDVector<f64>,
    /// Feedthrough `d`.
    pub d: f64,
}

impl StateSpace {
    /// A checked model: dimensions agree and all entries are finite.
    pub fn new(a: DMatrix<f64>, b: DVector<f64>, c: RowDVector<f64>, d: f64) -> Result<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return Err(Error::invalid("A", "not square"));
        }
        if b.len() != n {
            return Err(Error::invalid("b", format!("length {} != {}", b.len(), n)));
        }
        if c.len() != n {
            return Err(Error::invalid("c", format!("length {} != {}", c.len(), n)));
        }
        check_finite("A", a.as_slice())?;
        check_finite("b", b.as_slice())?;
        check_finite("c", c.as_slice())?;
        check_finite("d", &[d])?;
        Ok(Self { a, b, c, d })
    }

    /// Controllable canonical form of a proper `H = N/D` (paper eq. 13): with
    /// `D` made monic, `D = z^n + a_1 z^(n-1) + ... + a_n`, `A` is the companion
    /// matrix with last row `[-a_n .. -a_1]`, `b = e_n`, `d = H(inf)`, and `c`
    /// holds the coefficients of `N - d D` in ascending powers
    /// (`c (zI - A)^-1 b = (c_1 + c_2 z + ... + c_n z^(n-1)) / D`).
    pub fn from_tf(h: &TransferFunction) -> Self {
        let h = h.normalized();
        let n = h.order();
        let d = h.feedthrough();
        let rem = h.num().lin_comb(1.0, h.den(), -d);
        let mut a = DMatrix::zeros(n, n);
        for i in 0..n.saturating_sub(1) {
            a[(i, i + 1)] = 1.0;
        }
        if n > 0 {
            for j in 0..n {
                a[(n - 1, j)] = -h.den().coeff_of_power(j);
            }
        }
        let mut b = DVector::zeros(n);
        if n > 0 {
            b[n - 1] = 1.0;
        }
        let c = RowDVector::from_fn(n, |_, j| rem.coeff_of_power(j));
        Self { a, b, c, d }
    }

    /// Order `n`.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// The transfer function: `D = det(zI - A)`, and by the matrix determinant
    /// lemma `N = det(zI - A + b c) - det(zI - A) + d det(zI - A)`.
    pub fn to_tf(&self) -> Result<TransferFunction> {
        let den = characteristic_polynomial(&self.a)?;
        let closed = &self.a - &self.b * &self.c;
        let p = characteristic_polynomial(&closed)?;
        // Remove the exact z^n terms before combining (both are monic).
        let num = p.lin_comb(1.0, &den, self.d - 1.0);
        TransferFunction::from_polys(num, den)
    }

    /// `H(z)` at a complex point, from the state-space matrices.
    pub fn eval(&self, z: Complex64) -> Result<Complex64> {
        let n = self.order();
        let m = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
            let aij = Complex64::new(self.a[(i, j)], 0.0);
            if i == j { z - aij } else { -aij }
        });
        let bc = DVector::<Complex64>::from_fn(n, |i, _| Complex64::new(self.b[i], 0.0));
        let x = m
            .lu()
            .solve(&bc)
            .ok_or_else(|| Error::invalid("z", "zI - A is singular (z is a pole)"))?;
        let cx: Complex64 = (0..n).map(|i| x[i] * self.c[i]).sum();
        Ok(cx + self.d)
    }

    /// Poles: the eigenvalues of `A`.
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        if self.order() == 0 {
            return Ok(Vec::new());
        }
        roots::eigenvalues(self.a.clone())
    }

    /// `[b, A b, ..., A^(n-1) b]`.
    pub fn controllability_matrix(&self) -> DMatrix<f64> {
        let n = self.order();
        let mut m = DMatrix::zeros(n, n);
        let mut v = self.b.clone();
        for j in 0..n {
            m.set_column(j, &v);
            v = &self.a * v;
        }
        m
    }

    /// `[c; c A; ...; c A^(n-1)]`.
    pub fn observability_matrix(&self) -> DMatrix<f64> {
        let n = self.order();
        let mut m = DMatrix::zeros(n, n);
        let mut v = self.c.clone();
        for i in 0..n {
            m.set_row(i, &v);
            v = &v * &self.a;
        }
        m
    }

    /// Whether `(A, b)` is controllable (numerical rank of the controllability matrix).
    pub fn is_controllable(&self) -> bool {
        full_rank(&self.controllability_matrix())
    }

    /// Whether `(c, A)` is observable.
    pub fn is_observable(&self) -> bool {
        full_rank(&self.observability_matrix())
    }

    /// Controllable and observable.
    pub fn is_minimal(&self) -> bool {
        self.is_controllable() && self.is_observable()
    }
}

/// `det(zI - A)` from the eigenvalues of `A`.
pub fn characteristic_polynomial(a: &DMatrix<f64>) -> Result<Poly> {
    if a.nrows() == 0 {
        return Ok(Poly::constant(1.0));
    }
    let eig = roots::eigenvalues(a.clone())?;
    Ok(Poly::from_roots(&eig, 1.0))
}

fn full_rank(m: &DMatrix<f64>) -> bool {
    let n = m.nrows().min(m.ncols());
    if n == 0 {
        return true;
    }
    let sv = m.clone().svd(false, false).singular_values;
    let smax = sv.iter().fold(0.0_f64, |a, &b| a.max(b));
    let smin = sv.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    smax > 0.0 && smin > smax * 1e-10 * n as f64
}
