//! Real polynomials in `z`, coefficients in descending powers.

use crate::error::{Error, Result, check_finite};
use crate::lti::roots;
use num_complex::Complex64;

/// A real polynomial `p(z) = c[0] z^n + c[1] z^(n-1) + ... + c[n]`
/// (coefficients in **descending** powers of `z`, as docs/theory.md and MATLAB use).
///
/// Leading zeros are trimmed on construction, so [`Poly::degree`] is the true
/// degree; the zero polynomial is `[0]` with degree 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Poly {
    coeffs: Vec<f64>,
}

impl Poly {
    /// A polynomial from descending coefficients; all must be finite.
    pub fn new(coeffs: impl Into<Vec<f64>>) -> Result<Self> {
        let coeffs = coeffs.into();
        if coeffs.is_empty() {
            return Err(Error::invalid("polynomial", "no coefficients"));
        }
        check_finite("polynomial", &coeffs)?;
        Ok(Self::from_vec_unchecked(coeffs))
    }

    /// A polynomial from coefficients known to be finite (trims leading zeros).
    pub(crate) fn from_vec_unchecked(mut coeffs: Vec<f64>) -> Self {
        let first = coeffs.iter().position(|&c| c != 0.0);
        match first {
            None => coeffs = vec![0.0],
            Some(0) => {}
            Some(i) => {
                coeffs.drain(..i);
            }
        }
        Self { coeffs }
    }

    /// The constant polynomial `c`.
    pub fn constant(c: f64) -> Self {
        Self { coeffs: vec![c] }
    }

    /// The monomial `z^n`.
    pub fn monomial(n: usize) -> Self {
        let mut coeffs = vec![0.0; n + 1];
        coeffs[0] = 1.0;
        Self { coeffs }
    }

    /// The real polynomial with the given roots (complex roots must come in
    /// conjugate pairs; imaginary parts of the product are dropped), times `gain`.
    pub fn from_roots(roots: &[Complex64], gain: f64) -> Self {
        let mut c = vec![Complex64::new(1.0, 0.0)];
        for &r in roots {
            let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
            for (i, &ci) in c.iter().enumerate() {
                next[i] += ci;
                next[i + 1] -= ci * r;
            }
            c = next;
        }
        Self::from_vec_unchecked(c.into_iter().map(|x| x.re * gain).collect())
    }

    /// Coefficients, descending powers.
    pub fn coeffs(&self) -> &[f64] {
        &self.coeffs
    }

    /// Degree (0 for constants, including the zero polynomial).
    pub fn degree(&self) -> usize {
        self.coeffs.len() - 1
    }

    /// Leading coefficient.
    pub fn leading(&self) -> f64 {
        self.coeffs[0]
    }

    /// Whether this is the zero polynomial.
    pub fn is_zero(&self) -> bool {
        self.coeffs.len() == 1 && self.coeffs[0] == 0.0
    }

    /// Coefficient of `z^i` (zero beyond the degree).
    pub fn coeff_of_power(&self, i: usize) -> f64 {
        let n = self.degree();
        if i > n { 0.0 } else { self.coeffs[n - i] }
    }

    /// Coefficients in ascending powers (`[c_0, c_1, ..., c_n]` for `sum c_i z^i`).
    pub fn ascending(&self) -> Vec<f64> {
        self.coeffs.iter().rev().copied().collect()
    }

    /// Evaluates at a real point (Horner).
    pub fn eval(&self, z: f64) -> f64 {
        self.coeffs.iter().fold(0.0, |acc, &c| acc * z + c)
    }

    /// Evaluates at a complex point (Horner).
    pub fn eval_complex(&self, z: Complex64) -> Complex64 {
        self.coeffs
            .iter()
            .fold(Complex64::new(0.0, 0.0), |acc, &c| acc * z + c)
    }

    /// Evaluates `p`, `p'` and `p''` at a complex point in one pass.
    pub fn eval_with_derivatives(&self, z: Complex64) -> [Complex64; 3] {
        let zero = Complex64::new(0.0, 0.0);
        let (mut p, mut dp, mut ddp) = (zero, zero, zero);
        for &c in &self.coeffs {
            ddp = ddp * z + dp * 2.0;
            dp = dp * z + p;
            p = p * z + c;
        }
        [p, dp, ddp]
    }

    /// The derivative `dp/dz`.
    pub fn derivative(&self) -> Self {
        let n = self.degree();
        if n == 0 {
            return Self::constant(0.0);
        }
        Self::from_vec_unchecked(
            self.coeffs[..n]
                .iter()
                .enumerate()
                .map(|(i, &c)| c * (n - i) as f64)
                .collect(),
        )
    }

    /// The product `self * other`.
    pub fn mul(&self, other: &Self) -> Self {
        let mut out = vec![0.0; self.coeffs.len() + other.coeffs.len() - 1];
        for (i, &a) in self.coeffs.iter().enumerate() {
            for (j, &b) in other.coeffs.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        Self::from_vec_unchecked(out)
    }

    /// `a * self + b * other`.
    pub fn lin_comb(&self, a: f64, other: &Self, b: f64) -> Self {
        let n = self.coeffs.len().max(other.coeffs.len());
        let mut out = vec![0.0; n];
        for (k, &c) in self.coeffs.iter().rev().enumerate() {
            out[n - 1 - k] += a * c;
        }
        for (k, &c) in other.coeffs.iter().rev().enumerate() {
            out[n - 1 - k] += b * c;
        }
        Self::from_vec_unchecked(out)
    }

    /// `self * s`.
    pub fn scale(&self, s: f64) -> Self {
        Self::from_vec_unchecked(self.coeffs.iter().map(|c| c * s).collect())
    }

    /// The reciprocal polynomial `z^n p(1/z)` (coefficients reversed, same degree slot).
    pub fn reciprocal(&self) -> Self {
        Self {
            coeffs: self.coeffs.iter().rev().copied().collect(),
        }
    }

    /// Polynomial division: `(quotient, remainder)` with `self = q * divisor + r`,
    /// `deg r < deg divisor`. The divisor must not be zero.
    pub fn div_rem(&self, divisor: &Self) -> Result<(Self, Self)> {
        if divisor.is_zero() {
            return Err(Error::invalid("divisor", "zero polynomial"));
        }
        let n = self.degree();
        let m = divisor.degree();
        if n < m {
            return Ok((Self::constant(0.0), self.clone()));
        }
        let mut rem = self.coeffs.clone();
        let mut quot = vec![0.0; n - m + 1];
        for i in 0..=(n - m) {
            let q = rem[i] / divisor.coeffs[0];
            quot[i] = q;
            for (j, &d) in divisor.coeffs.iter().enumerate() {
                rem[i + j] -= q * d;
            }
        }
        let r = if m == 0 {
            vec![0.0]
        } else {
            rem[n - m + 1..].to_vec()
        };
        Ok((Self::from_vec_unchecked(quot), Self::from_vec_unchecked(r)))
    }

    /// All complex roots (companion-matrix eigenvalues, Newton-polished).
    pub fn roots(&self) -> Result<Vec<Complex64>> {
        roots::poly_roots(&self.coeffs)
    }

    /// The largest root modulus (0 for constants).
    pub fn spectral_radius(&self) -> Result<f64> {
        Ok(self.roots()?.iter().map(|r| r.norm()).fold(0.0, f64::max))
    }

    /// Sum of absolute coefficients (a scale for tolerances).
    pub fn norm1(&self) -> f64 {
        self.coeffs.iter().map(|c| c.abs()).sum()
    }
}
