//! SISO discrete-time transfer functions `H(z) = N(z) / D(z)`.

use crate::error::{Error, Result, check_finite};
use crate::lti::{Poly, StateSpace, is_schur};
use num_complex::Complex64;

/// A proper SISO transfer function `H(z) = N(z)/D(z)` in descending powers of `z`.
///
/// Validated on construction: finite coefficients, a nonzero leading
/// denominator coefficient, `deg N <= deg D` (proper).
#[derive(Debug, Clone, PartialEq)]
pub struct TransferFunction {
    num: Poly,
    den: Poly,
}

impl TransferFunction {
    /// `H = num/den`, checked; errors name `num` or `den`.
    pub fn new(num: &[f64], den: &[f64]) -> Result<Self> {
        Self::with_names(num, den, "num", "den")
    }

    /// As [`TransferFunction::new`], naming the fields in errors as given.
    pub fn with_names(num: &[f64], den: &[f64], num_name: &str, den_name: &str) -> Result<Self> {
        if num.is_empty() {
            return Err(Error::invalid(num_name, "no coefficients"));
        }
        if den.is_empty() {
            return Err(Error::invalid(den_name, "no coefficients"));
        }
        check_finite(num_name, num)?;
        check_finite(den_name, den)?;
        if den[0] == 0.0 {
            return Err(Error::invalid(
                den_name,
                "leading coefficient is zero (give the denominator without leading zeros)",
            ));
        }
        let num = Poly::from_vec_unchecked(num.to_vec());
        let den = Poly::from_vec_unchecked(den.to_vec());
        Self::from_polys(num, den)
    }

    /// From polynomials (the denominator must not be zero; proper).
    pub fn from_polys(num: Poly, den: Poly) -> Result<Self> {
        if den.is_zero() {
            return Err(Error::invalid("den", "zero denominator"));
        }
        if num.degree() > den.degree() && !num.is_zero() {
            return Err(Error::Improper {
                num: num.degree(),
                den: den.degree(),
            });
        }
        Ok(Self { num, den })
    }

    /// Numerator `N(z)`.
    pub fn num(&self) -> &Poly {
        &self.num
    }

    /// Denominator `D(z)`.
    pub fn den(&self) -> &Poly {
        &self.den
    }

    /// Order (degree of the denominator).
    pub fn order(&self) -> usize {
        self.den.degree()
    }

    /// `H(z)` at a complex point.
    pub fn eval(&self, z: Complex64) -> Complex64 {
        self.num.eval_complex(z) / self.den.eval_complex(z)
    }

    /// Frequency response `H(e^{j theta})`.
    pub fn freq_response(&self, theta: f64) -> Complex64 {
        self.eval(unit(theta))
    }

    /// Frequency response on a list of angles.
    pub fn freq_response_many(&self, thetas: &[f64]) -> Vec<Complex64> {
        thetas.iter().map(|&t| self.freq_response(t)).collect()
    }

    /// Feedthrough `H(inf)` (zero when strictly proper).
    pub fn feedthrough(&self) -> f64 {
        if self.num.degree() == self.den.degree() && !self.num.is_zero() {
            self.num.leading() / self.den.leading()
        } else {
            0.0
        }
    }

    /// Whether `deg N < deg D`.
    pub fn is_strictly_proper(&self) -> bool {
        self.num.is_zero() || self.num.degree() < self.den.degree()
    }

    /// Poles (roots of `D`).
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        self.den.roots()
    }

    /// Zeros (roots of `N`).
    pub fn zeros(&self) -> Result<Vec<Complex64>> {
        self.num.roots()
    }

    /// Whether all poles are strictly inside the unit circle (Jury's test).
    pub fn is_stable(&self) -> bool {
        is_schur(&self.den)
    }

    /// Spectral radius: the largest pole modulus.
    pub fn spectral_radius(&self) -> Result<f64> {
        self.den.spectral_radius()
    }

    /// The same transfer function with a monic denominator.
    pub fn normalized(&self) -> Self {
        let a0 = self.den.leading();
        Self {
            num: self.num.scale(1.0 / a0),
            den: self.den.scale(1.0 / a0),
        }
    }

    /// `H + delta` (a feedthrough shift).
    pub fn shifted(&self, delta: f64) -> Self {
        Self {
            num: self.num.lin_comb(1.0, &self.den, delta),
            den: self.den.clone(),
        }
    }

    /// Controllable canonical realisation (the paper's eq. 13 layout).
    pub fn to_state_space(&self) -> StateSpace {
        StateSpace::from_tf(self)
    }
}

/// `e^{j theta}`, exact at the multiples of `pi/2` that matter (`0`, `pi`).
pub fn unit(theta: f64) -> Complex64 {
    if theta == 0.0 {
        Complex64::new(1.0, 0.0)
    } else if theta == std::f64::consts::PI {
        Complex64::new(-1.0, 0.0)
    } else {
        Complex64::from_polar(1.0, theta)
    }
}
