//! The paper's Theorem 2 (Tao & Ioannou) in matrix form, SISO.

use crate::lti::{StateSpace, is_schur};
use nalgebra::DMatrix;

/// The three conditions of the paper's Theorem 2 for `(A, b, c)` with
/// `d = c (A + I)^-1 b` (eq. 20): (i) `A` Schur, (ii) `c (A+I)^-2 b > 0`,
/// (iii) `2 c (A+I)^-1 (A-I) (A+I)^-2 b <= 0`. The paper claims (Theorem 3)
/// these are necessary and sufficient for PR when `n <= 2`; erratum 2 (docs/theory.md, section 9)
/// shows they are not sufficient (`H(1) >= 0` is missing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Theorem2 {
    /// The paper's `d = c (A + I)^-1 b`.
    pub d: f64,
    /// (i): every eigenvalue of `A` strictly inside the unit circle (Jury).
    pub i_schur: bool,
    /// The value `c (A+I)^-2 b` of (ii).
    pub ii_value: f64,
    /// (ii) holds.
    pub ii: bool,
    /// The value `2 c (A+I)^-1 (A-I)(A+I)^-2 b` of (iii).
    pub iii_value: f64,
    /// (iii) holds.
    pub iii: bool,
}

impl Theorem2 {
    /// All three conditions hold.
    pub fn holds(&self) -> bool {
        self.i_schur && self.ii && self.iii
    }
}

/// Evaluates Theorem 2 on `(A, b, c)`; `None` when `A + I` is singular (then
/// the paper's `d` is undefined).
pub fn theorem2(ss: &StateSpace) -> Option<Theorem2> {
    let n = ss.order();
    let i = DMatrix::<f64>::identity(n, n);
    let api = &ss.a + &i;
    let lu = api.clone().lu();
    let scale = api.amax().max(1.0);
    let det = lu.determinant();
    if !det.is_finite() || det.abs() <= 1e-12 * scale.powi(n as i32) {
        return None;
    }
    let inv = lu.try_inverse()?;
    let d = (&ss.c * &inv * &ss.b)[(0, 0)];
    let inv2 = &inv * &inv;
    let ii_value = (&ss.c * &inv2 * &ss.b)[(0, 0)];
    let x = (&ss.c * &inv * (&ss.a - &i) * &inv2 * &ss.b)[(0, 0)];
    let iii_value = 2.0 * x;
    // The companion form (the error model's) has its characteristic
    // polynomial in its last row, exactly; the eigenvalue route rounds, and
    // an eigenvalue exactly on the circle must not come out inside.
    let charpoly = match companion_charpoly(&ss.a) {
        Some(p) => p,
        None => crate::lti::characteristic_polynomial(&ss.a).ok()?,
    };
    Some(Theorem2 {
        d,
        i_schur: is_schur(&charpoly),
        ii_value,
        ii: ii_value > 0.0,
        iii_value,
        iii: iii_value <= 0.0,
    })
}

/// `z^m + a_{m,m} z^(m-1) .. ` read off a companion matrix (ones on the
/// superdiagonal, zeros elsewhere but the last row `[-K1 .. -Km]`), exactly.
fn companion_charpoly(a: &nalgebra::DMatrix<f64>) -> Option<crate::lti::Poly> {
    let m = a.nrows();
    if m == 0 || a.ncols() != m {
        return None;
    }
    for i in 0..m - 1 {
        for j in 0..m {
            if a[(i, j)] != if j == i + 1 { 1.0 } else { 0.0 } {
                return None;
            }
        }
    }
    let mut c = vec![1.0];
    c.extend((0..m).rev().map(|j| -a[(m - 1, j)]));
    crate::lti::Poly::new(c).ok()
}
