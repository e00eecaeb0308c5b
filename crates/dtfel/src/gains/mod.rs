//! Feedback gains and their error model (docs/theory.md): the companion matrix of
//! a gain vector, the feedthrough choices, the paper's conditions (21)–(24),
//! and gain regions over a `(Kp, Kd)` grid.

pub mod design;
pub(crate) mod grid;
pub(crate) mod margin;

pub(crate) use grid::classify_values;
pub use grid::{
    GridAxis, RegionCell, RegionCounts, RegionMap, classify_grid, classify_point,
    take_exact_cell_count,
};

use crate::error::{Error, Result, check_finite};
use crate::lti::{Poly, StateSpace, TransferFunction, is_schur};
use crate::passivity::{self, SprSettings, Theorem2, Verdict, pole_seeds, real_part_extrema};
use nalgebra::{DMatrix, DVector, RowDVector};
use num_complex::Complex64;

/// Default SPR margin added to `d*` by [`Feedthrough::Spr`].
pub const DEFAULT_SPR_MARGIN: f64 = 0.1;

/// How the feedthrough `d` of `H(z) = c (zI - A)^-1 b + d` is chosen (docs/theory.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Feedthrough {
    /// The paper's eq. (20): `d = c (A + I)^-1 b`; an error when `A + I` is singular.
    Paper,
    /// `d = d* + margin`, `d* = -min_theta Re[c (e^{j theta} I - A)^-1 b]`:
    /// the smallest shift that makes `H` SPR, plus a margin.
    Spr {
        /// The margin added to `d*` (default 0.1).
        margin: f64,
    },
    /// A given number.
    Value(f64),
}

impl Feedthrough {
    /// Parses `paper`, `spr` or a number (the CLI's and scenario files' `d`).
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        match s.trim() {
            "paper" => Ok(Feedthrough::Paper),
            "spr" => Ok(Feedthrough::Spr {
                margin: DEFAULT_SPR_MARGIN,
            }),
            t => match t.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(Feedthrough::Value(v)),
                Ok(_) => Err(Error::invalid(field, format!("'{t}' is not finite"))),
                Err(_) => Err(Error::invalid(
                    field,
                    format!("'{t}' is not 'paper', 'spr' or a number"),
                )),
            },
        }
    }

    /// A short label (`paper`, `spr`, or the number in shortest round-trip
    /// form: `1e-12`, not `0.000000000001`; `1e308`, not 309 digits).
    pub fn label(&self) -> String {
        fn short(x: f64) -> String {
            let s = format!("{x:?}");
            s.strip_suffix(".0").map(str::to_string).unwrap_or(s)
        }
        match self {
            Feedthrough::Paper => "paper".into(),
            Feedthrough::Spr { margin } if *margin == DEFAULT_SPR_MARGIN => "spr".into(),
            Feedthrough::Spr { margin } => format!("spr+{}", short(*margin)),
            Feedthrough::Value(v) => short(*v),
        }
    }
}

/// The error model of a gain vector `K = [K1 .. Km]` (K1 on the **oldest**
/// error sample): `A` the companion matrix with last row `[-K1 .. -Km]`,
/// `b = e_m`, `c = K` (the paper's eq. 13), so `e(k+n) = -K E(k) + v(k)`.
#[derive(Debug, Clone, PartialEq)]
pub struct ErrorModel {
    gains: Vec<f64>,
}

impl ErrorModel {
    /// A model from gains `K1..Km` (at least one, all finite).
    pub fn new(gains: &[f64]) -> Result<Self> {
        Self::with_name(gains, "gains")
    }

    /// As [`ErrorModel::new`], naming the field in errors.
    pub fn with_name(gains: &[f64], field: &str) -> Result<Self> {
        check_gains(gains, field)?;
        Ok(Self {
            gains: gains.to_vec(),
        })
    }

    /// The gains `K1..Km`.
    pub fn gains(&self) -> &[f64] {
        &self.gains
    }

    /// Number of taps `m`.
    pub fn taps(&self) -> usize {
        self.gains.len()
    }

    /// `z^m + Km z^(m-1) + ... + K1`: `A` is Schur iff its roots are in `|z| < 1`.
    pub fn characteristic_polynomial(&self) -> Poly {
        let mut c = Vec::with_capacity(self.gains.len() + 1);
        c.push(1.0);
        c.extend(self.gains.iter().rev());
        Poly::from_vec_unchecked(c)
    }

    /// The companion matrix `A` of eq. (13).
    pub fn companion(&self) -> DMatrix<f64> {
        let m = self.taps();
        let mut a = DMatrix::zeros(m, m);
        for i in 0..m - 1 {
            a[(i, i + 1)] = 1.0;
        }
        for j in 0..m {
            a[(m - 1, j)] = -self.gains[j];
        }
        a
    }

    /// The state-space model `(A, b, c, d)` with the given `d`.
    pub fn state_space(&self, d: f64) -> StateSpace {
        let m = self.taps();
        let mut b = DVector::zeros(m);
        b[m - 1] = 1.0;
        StateSpace {
            a: self.companion(),
            b,
            c: RowDVector::from_row_slice(&self.gains),
            d,
        }
    }

    /// `G(z) = c (zI - A)^-1 b = (Km z^(m-1) + ... + K1) / (z^m + Km z^(m-1) + ... + K1)`.
    pub fn strictly_proper(&self) -> TransferFunction {
        let num = Poly::from_vec_unchecked(self.gains.iter().rev().copied().collect());
        TransferFunction::from_polys(num, self.characteristic_polynomial())
            .expect("monic denominator of higher degree")
    }

    /// `H(z) = G(z) + d`.
    pub fn transfer_function(&self, d: f64) -> TransferFunction {
        self.strictly_proper().shifted(d)
    }

    /// Schur stability of `A` (Jury's test on the characteristic polynomial).
    pub fn is_schur(&self) -> bool {
        is_schur(&self.characteristic_polynomial())
    }

    /// Poles: eigenvalues of `A`.
    pub fn poles(&self) -> Result<Vec<Complex64>> {
        self.characteristic_polynomial().roots()
    }

    /// The paper's `d = c (A + I)^-1 b = -G(-1)` (eq. 20); an error when `A + I` is singular.
    pub fn paper_feedthrough(&self) -> Result<f64> {
        paper_feedthrough_of(&self.gains)
    }

    /// `H = G + d` with the paper's `d = -G(-1)` as the exact rational it is
    /// (its rounding would put `Re H(-1) = 0` on either side of zero):
    /// `H = (b N - a D) / (b D)`, `a = N(-1)`, `b = D(-1)`, in integers.
    pub(crate) fn exact_paper_model(&self) -> passivity::exact::ExactTf {
        use num_bigint::BigInt;
        use num_traits::Signed;
        use passivity::exact::{IntPoly, dyadic_ints};
        let mut v = vec![1.0];
        v.extend(&self.gains);
        let (c, _) = dyadic_ints(&v);
        let m = self.gains.len();
        let nk = IntPoly::new(c[1..].to_vec());
        let mut dc = c[1..].to_vec();
        dc.push(c[0].clone());
        let dc = IntPoly::new(dc);
        let at_minus_one = |p: &IntPoly| -> BigInt {
            p.0.iter()
                .enumerate()
                .map(|(i, x)| if i % 2 == 0 { x.clone() } else { -x })
                .sum()
        };
        let (a, b) = (at_minus_one(&nk), at_minus_one(&dc));
        let _ = m;
        let cst = |x: BigInt| IntPoly::new(vec![x]);
        let mut num = cst(b.clone()).mul(&nk).sub(&cst(a).mul(&dc));
        if b.is_negative() {
            num = IntPoly::new(num.0.into_iter().map(|x| -x).collect());
        }
        passivity::exact::ExactTf {
            num,
            den: cst(b.abs()).mul(&dc),
            exp: 0,
        }
    }

    /// `d* = -min_theta Re G(e^{j theta})`: `H = G + d` has `min Re H = d - d*`.
    pub fn critical_feedthrough(&self) -> Result<f64> {
        let g = self.strictly_proper();
        let poles = g.poles()?;
        if poles.iter().any(|p| (p.norm() - 1.0).abs() <= 1e-12) {
            return Err(Error::UnitCirclePoles { what: "d*".into() });
        }
        Ok(-real_part_extrema(g.num(), g.den(), &pole_seeds(&poles))?.min)
    }

    /// The feedthrough for a choice.
    pub fn feedthrough(&self, choice: Feedthrough) -> Result<f64> {
        match choice {
            Feedthrough::Paper => self.paper_feedthrough(),
            Feedthrough::Spr { margin } => Ok(self.critical_feedthrough()? + margin),
            Feedthrough::Value(v) => Ok(v),
        }
    }

    /// The paper's closed-form conditions (21)–(24) for the second-order model
    /// (19), `Kp = K1`, `Kd = K2`; `None` unless `m = 2`.
    pub fn paper_conditions(&self) -> Option<PaperConditions> {
        (self.taps() == 2).then(|| PaperConditions::new(self.gains[0], self.gains[1]))
    }

    /// Full analysis with a feedthrough choice (what `dtfel gains` prints).
    pub fn analyse(&self, choice: Feedthrough, settings: &SprSettings) -> Result<GainAnalysis> {
        let d = self.feedthrough(choice)?;
        let d_star = self.critical_feedthrough().ok();
        let exact = match choice {
            Feedthrough::Paper => Some(self.exact_paper_model()),
            _ => None,
        };
        let verdict =
            passivity::analyse_with(&self.transfer_function(d), settings, exact.as_ref())?;
        let theorem2 = passivity::theorem2(&self.state_space(0.0));
        Ok(GainAnalysis {
            gains: self.gains.clone(),
            schur: self.is_schur(),
            poles: self.poles()?,
            d,
            choice,
            d_star,
            paper: self.paper_conditions(),
            theorem2,
            verdict,
        })
    }
}

/// What [`ErrorModel::with_name`] checks of gains `K1..Km` (at least one,
/// all finite), without building the model.
pub(crate) fn check_gains(gains: &[f64], field: &str) -> Result<()> {
    if gains.is_empty() {
        return Err(Error::invalid(field, "no gains"));
    }
    check_finite(field, gains)
}

/// The paper's `d = -G(-1)` (eq. 20) of gains `K1..Km`, without the heap (a
/// sweep sets the gains of every point): Horner's scheme at `-1` on
/// `G = (Km z^(m-1) + .. + K1) / (z^m + Km z^(m-1) + .. + K1)`, the
/// polynomials [`ErrorModel::strictly_proper`] builds, so the same value
/// to the bit; an error when `A + I` is singular.
pub(crate) fn paper_feedthrough_of(gains: &[f64]) -> Result<f64> {
    // (acc * -1 + c, as `Poly::eval` at -1: the product is the negation exactly.)
    let horner = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0, |acc: f64, c| -acc + c);
    // (Leading zero coefficients, which the polynomial trims, leave Horner's
    // sum at +0: the same value.)
    let num = horner(&mut gains.iter().rev().copied());
    let den_coeffs = || std::iter::once(1.0).chain(gains.iter().rev().copied());
    let den = horner(&mut den_coeffs());
    let norm1: f64 = den_coeffs().map(f64::abs).sum();
    if den.abs() <= 1e-12 * norm1 {
        return Err(Error::SingularFeedthrough);
    }
    Ok(-(num / den))
}

/// Everything `dtfel gains` reports for one gain vector.
#[derive(Debug, Clone, PartialEq)]
pub struct GainAnalysis {
    /// `K1..Km`.
    pub gains: Vec<f64>,
    /// `A` Schur stable.
    pub schur: bool,
    /// Eigenvalues of `A`.
    pub poles: Vec<Complex64>,
    /// The feedthrough used.
    pub d: f64,
    /// How `d` was chosen.
    pub choice: Feedthrough,
    /// `d*` (None with unit-circle poles).
    pub d_star: Option<f64>,
    /// The paper's (21)–(24) for `m = 2`.
    pub paper: Option<PaperConditions>,
    /// Theorem 2 (i)–(iii) in matrix form (None when `A + I` is singular).
    pub theorem2: Option<Theorem2>,
    /// The exact PR/SPR verdict of `H = G + d`, with its certificate.
    pub verdict: Verdict,
}

/// The paper's conditions (21)–(24) for model (19), as printed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperConditions {
    /// `Kp = K1`.
    pub kp: f64,
    /// `Kd = K2`.
    pub kd: f64,
    /// (21) `Kp + Kd > -1`.
    pub c21: bool,
    /// (22) `Kp - Kd > -1`.
    pub c22: bool,
    /// Value of (23)'s left side, `-(2Kp - Kd) / (-Kd + 1 + Kp)^2` (None where the denominator vanishes).
    pub v23: Option<f64>,
    /// (23) `> 0`.
    pub c23: bool,
    /// Value of (24)'s left side, `-2(-3KdKp - 4Kp + 4Kp^2 + Kd^2 + Kd) / (-Kd + 1 + Kp)^3`.
    pub v24: Option<f64>,
    /// (24) `<= 0`.
    pub c24: bool,
}

impl PaperConditions {
    /// Evaluates (21)–(24) at `(Kp, Kd)`.
    pub fn new(kp: f64, kd: f64) -> Self {
        let den = -kd + 1.0 + kp;
        let (v23, v24) = if den == 0.0 {
            (None, None)
        } else {
            (
                Some(-(2.0 * kp - kd) / (den * den)),
                Some(
                    -2.0 * (-3.0 * kd * kp - 4.0 * kp + 4.0 * kp * kp + kd * kd + kd)
                        / (den * den * den),
                ),
            )
        };
        Self {
            kp,
            kd,
            c21: kp + kd > -1.0,
            c22: kp - kd > -1.0,
            v23,
            c23: v23.is_some_and(|v| v > 0.0),
            v24,
            c24: v24.is_some_and(|v| v <= 0.0),
        }
    }

    /// Jury's conditions as the paper prints them, (21) and (22).
    pub fn jury_as_printed(&self) -> bool {
        self.c21 && self.c22
    }

    /// All of (21)–(24): the paper's claimed region.
    pub fn all(&self) -> bool {
        self.c21 && self.c22 && self.c23 && self.c24
    }
}
