//! Gain regions over a `(Kp, Kd)` grid, classified in parallel.

use super::{ErrorModel, Feedthrough, PaperConditions};
use crate::error::{Error, Result};
use crate::passivity::{self, SprSettings};
use rayon::prelude::*;

/// `n` points from `lo` to `hi` inclusive.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridAxis {
    /// First value.
    pub lo: f64,
    /// Last value.
    pub hi: f64,
    /// Number of points (>= 1; with 1 point, `lo == hi` is required).
    pub n: usize,
}

impl GridAxis {
    /// A checked axis (finite ends, `lo <= hi`, `n >= 1`, `n = 1` only when `lo == hi`).
    pub fn new(field: &str, lo: f64, hi: f64, n: usize) -> Result<Self> {
        if !lo.is_finite() || !hi.is_finite() {
            return Err(Error::invalid(field, "bounds must be finite"));
        }
        if lo > hi {
            return Err(Error::invalid(field, format!("LO {lo} > HI {hi}")));
        }
        if n == 0 {
            return Err(Error::invalid(field, "N must be at least 1"));
        }
        if n == 1 && lo != hi {
            return Err(Error::invalid(field, "N = 1 needs LO = HI"));
        }
        if n > 100_000 {
            return Err(Error::invalid(
                field,
                format!("N = {n} is too large (at most 100000)"),
            ));
        }
        Ok(Self { lo, hi, n })
    }

    /// Parses `LO:HI:N`.
    pub fn parse(field: &str, s: &str) -> Result<Self> {
        let parts: Vec<&str> = s.split(':').collect();
        if parts.len() != 3 {
            return Err(Error::invalid(field, format!("'{s}' is not LO:HI:N")));
        }
        let num = |t: &str, what: &str| -> Result<f64> {
            t.trim().parse::<f64>().map_err(|_| {
                Error::invalid(field, format!("{what} '{}' is not a number", t.trim()))
            })
        };
        let lo = num(parts[0], "LO")?;
        let hi = num(parts[1], "HI")?;
        let n: usize = parts[2].trim().parse().map_err(|_| {
            Error::invalid(
                field,
                format!("N '{}' is not a positive whole number", parts[2].trim()),
            )
        })?;
        Self::new(field, lo, hi, n)
    }

    /// The `i`-th value: the `f64` nearest to the exact `LO + i (HI - LO) / (N - 1)`,
    /// with `LO` and `HI` read as their shortest decimals (the numbers as
    /// written: `0.1`, not the binary `0.1000000000000000055..`) and the rest
    /// computed in rationals. So `-1.5:1.5:31` has the points -1.4, -1.3, ..
    /// (not the `-0.30000000000000004` of floating-point steps), `0.1:0.7:7`
    /// has 0.4, and the ends are `LO` and `HI` exactly.
    pub fn value(&self, i: usize) -> f64 {
        if self.n == 1 || i == 0 || i + 1 >= self.n {
            return self.value_on(i, None);
        }
        self.value_on(i, self.exact_ends().as_ref())
    }

    /// `LO` and `HI - LO` as exact rationals (None for a non-finite end).
    fn exact_ends(&self) -> Option<(num_rational::BigRational, num_rational::BigRational)> {
        let (lo, hi) = (shortest_decimal(self.lo)?, shortest_decimal(self.hi)?);
        let span = hi - &lo;
        Some((lo, span))
    }

    /// [`value`](Self::value) with the exact ends given (computed once for
    /// all the values of [`values`](Self::values)).
    fn value_on(
        &self,
        i: usize,
        ends: Option<&(num_rational::BigRational, num_rational::BigRational)>,
    ) -> f64 {
        use num_bigint::BigInt;
        use num_rational::BigRational;
        use num_traits::ToPrimitive;
        if self.n == 1 || i == 0 {
            return self.lo;
        }
        if i + 1 >= self.n {
            return self.hi;
        }
        let naive = || self.lo + (self.hi - self.lo) * i as f64 / (self.n - 1) as f64;
        let Some((lo, span)) = ends else {
            return naive();
        };
        let x = lo + span * BigRational::new(BigInt::from(i), BigInt::from(self.n - 1));
        x.to_f64().filter(|v| v.is_finite()).unwrap_or_else(naive)
    }

    /// All values (the ends read as rationals once).
    pub fn values(&self) -> Vec<f64> {
        let ends = if self.n > 2 { self.exact_ends() } else { None };
        (0..self.n)
            .map(|i| self.value_on(i, ends.as_ref()))
            .collect()
    }

    /// Spacing between points (0 with one point).
    pub fn step(&self) -> f64 {
        if self.n > 1 {
            (self.hi - self.lo) / (self.n - 1) as f64
        } else {
            0.0
        }
    }
}

/// The shortest decimal that reads back as `x` (Rust's `{:?}`: `0.1`,
/// `1e-7`, `2.5e300`) as an exact rational; None for a non-finite `x`.
fn shortest_decimal(x: f64) -> Option<num_rational::BigRational> {
    use num_bigint::BigInt;
    use num_rational::BigRational;
    if !x.is_finite() {
        return None;
    }
    let s = format!("{x:?}");
    let (mant, exp) = match s.split_once(['e', 'E']) {
        Some((m, e)) => (m, e.parse::<i64>().ok()?),
        None => (s.as_str(), 0),
    };
    let (neg, mant) = match mant.strip_prefix('-') {
        Some(m) => (true, m),
        None => (false, mant),
    };
    let (int, frac) = mant.split_once('.').unwrap_or((mant, ""));
    let digits: BigInt = format!("{int}{frac}").parse().ok()?;
    let digits = if neg { -digits } else { digits };
    let scale = exp - frac.len() as i64;
    let ten = BigInt::from(10);
    let pow = |k: i64| num_traits::pow(ten.clone(), usize::try_from(k).unwrap_or(0));
    Some(if scale >= 0 {
        BigRational::from_integer(digits * pow(scale))
    } else {
        BigRational::new(digits, pow(-scale))
    })
}

/// The classification of one grid point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RegionCell {
    /// `A` Schur stable.
    pub schur: bool,
    /// The paper's (21)–(24) all hold.
    pub paper: bool,
    /// `H = G + d` is PR (exact).
    pub pr: bool,
    /// `H = G + d` is SPR (exact).
    pub spr: bool,
    /// `d` is defined at this point (false where `d = paper` meets a singular `A + I`).
    pub d_defined: bool,
    /// The PR/SPR verdict could not be proven (then `pr` and `spr` are false
    /// and claim nothing; docs/analysis.md).
    pub undecided: bool,
}

/// Counts over a grid (`summary.json` of `dtfel gains` grid mode).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RegionCounts {
    /// Grid points.
    pub points: usize,
    /// Points with Schur-stable `A`.
    pub schur: usize,
    /// Points inside the paper's region (21)–(24).
    pub paper: usize,
    /// PR points.
    pub pr: usize,
    /// SPR points.
    pub spr: usize,
    /// Points whose PR/SPR verdict is undecided.
    pub undecided: usize,
}

/// A classified `(Kp, Kd)` grid; `cells[i_kd * kp.len() + i_kp]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RegionMap {
    /// `Kp = K1` values (x axis).
    pub kp: Vec<f64>,
    /// `Kd = K2` values (y axis).
    pub kd: Vec<f64>,
    /// Row-major cells, one row per `Kd`.
    pub cells: Vec<RegionCell>,
    /// The feedthrough choice used.
    pub feedthrough: Feedthrough,
}

impl RegionMap {
    /// The cell at `(i_kp, i_kd)`.
    pub fn cell(&self, i_kp: usize, i_kd: usize) -> RegionCell {
        self.cells[i_kd * self.kp.len() + i_kp]
    }

    /// Counts per class.
    pub fn counts(&self) -> RegionCounts {
        let mut c = RegionCounts {
            points: self.cells.len(),
            ..Default::default()
        };
        for cell in &self.cells {
            c.schur += cell.schur as usize;
            c.paper += cell.paper as usize;
            c.pr += cell.pr as usize;
            c.spr += cell.spr as usize;
            c.undecided += cell.undecided as usize;
        }
        c
    }

    /// Area estimate of a class: count times cell area (grid spacing product).
    pub fn area(&self, count: usize) -> f64 {
        let dx = if self.kp.len() > 1 {
            (self.kp[self.kp.len() - 1] - self.kp[0]) / (self.kp.len() - 1) as f64
        } else {
            0.0
        };
        let dy = if self.kd.len() > 1 {
            (self.kd[self.kd.len() - 1] - self.kd[0]) / (self.kd.len() - 1) as f64
        } else {
            0.0
        };
        count as f64 * dx * dy
    }
}

/// Classifies one gain pair `(Kp, Kd) = (K1, K2)`.
///
/// The PR and SPR flags are those of [`passivity::analyse`] on
/// `ErrorModel::transfer_function(d)` (the same decision function, on the
/// same `H = G + d`, with the same tolerance rule); only `schur` is the
/// closed form of Jury's test, `|Kp| < 1` and `|Kd| < 1 + Kp`.
pub fn classify_point(kp: f64, kd: f64, choice: Feedthrough, settings: &SprSettings) -> RegionCell {
    let mut cell = first_flags(kp, kd, choice);
    match fast_cell(kp, kd, choice, settings, &mut cell) {
        Fast::Done => cell,
        Fast::Exact => {
            count_exact_cell();
            general_cell(kp, kd, choice, settings, cell)
        }
    }
}

/// The flags every cell gets first: the paper's conditions, Schur, and
/// (outside the Schur region, where that is all `d` decides) whether `d`
/// is defined.
pub fn first_flags(kp: f64, kd: f64, choice: Feedthrough) -> RegionCell {
    let paper = PaperConditions::new(kp, kd).all();
    // Jury's test for z^2 + Kd z + Kp in closed form: |Kp| < 1 and |Kd| < 1 + Kp,
    // the second compared exactly (1 + Kp rounds).
    let schur = kp.abs() < 1.0 && lt_one_plus(kd.abs(), kp);
    let mut cell = RegionCell {
        schur,
        paper,
        ..Default::default()
    };
    if !schur {
        // d matters only for whether it is defined.
        cell.d_defined = match choice {
            Feedthrough::Paper => (1.0 - kd + kp) != 0.0,
            Feedthrough::Spr { .. } => true,
            Feedthrough::Value(_) => true,
        };
    }
    cell
}

/// The rest of a cell by the general decision (`passivity::decide`, which
/// escalates to big integers where floating point cannot settle it).
pub fn general_cell(
    kp: f64,
    kd: f64,
    choice: Feedthrough,
    settings: &SprSettings,
    mut cell: RegionCell,
) -> RegionCell {
    let schur = cell.schur;
    let model = ErrorModel {
        gains: vec![kp, kd],
    };
    // A step that fails leaves the cell undecided: "not PR" would be a
    // verdict nobody proved.
    let Ok(poles) = model.poles() else {
        cell.undecided = true;
        return cell;
    };
    if !schur {
        // PR and SPR need a stable A, or poles on the circle (Definition 1),
        // whatever d is; `analyse` decides stability as `stability` does
        // (which agrees with the closed form but for poles within
        // `unit_circle_tol` of the circle). A pole clearly outside (the
        // quadratic's roots are good to about 1e-8 even when double) makes
        // `analyse` say neither PR (Jury fails, and `outside` holds) nor SPR.
        if poles.iter().any(|p| p.norm() > 1.0 + 1e-6) {
            return cell;
        }
        let st = passivity::stability(&model.characteristic_polynomial(), &poles, settings);
        if !st.stable && st.unit_circle.is_empty() && st.inside_band.is_none() {
            return cell;
        }
    }
    let Ok(d) = model.feedthrough(choice) else {
        return cell;
    };
    if schur {
        cell.d_defined = true;
    }
    // `analyse` normalises H; its denominator is monic already (a division
    // by 1 changes nothing), so this is the same H, and its poles are `poles`.
    let h = model.transfer_function(d);
    let input = passivity::ExactInput {
        den: h.den(),
        tf: None,
        escalate_touching: false,
        exact_min: false,
        shift: 0,
    };
    match passivity::decide(&h, &poles, settings, false, &input) {
        Ok(v) => {
            cell.pr = v.positive_real;
            cell.spr = v.strictly_positive_real;
            cell.undecided = !v.certified.is_proven();
        }
        Err(_) => cell.undecided = true,
    }
    cell
}

/// Whether [`fast_cell`] settled a cell.
pub enum Fast {
    /// The cell is complete.
    Done,
    /// Floating point cannot certify it: the general decision (which may
    /// escalate to big integers) decides it.
    Exact,
}

/// Cells of [`classify_grid`] that floating point could not settle, since
/// the process started (or the last [`take_exact_cell_count`]): the
/// evidence that the general (allocating, possibly big-integer) decision is
/// rare on a grid.
static EXACT_CELLS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn count_exact_cell() {
    EXACT_CELLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

/// The number of grid cells classified by the general decision rather than
/// the float-certified two-tap path since the last call (process-wide).
pub fn take_exact_cell_count() -> u64 {
    EXACT_CELLS.swap(0, std::sync::atomic::Ordering::Relaxed)
}

/// The quadratic `p2 x^2 + p1 x + p0` and a bound on how far its computed
/// coefficients may be from the exact ones (each, in absolute value).
#[derive(Clone, Copy)]
struct Quad {
    p: [f64; 3],
    err: f64,
}

impl Quad {
    /// The value at `x` (|x| <= 1).
    fn at(&self, x: f64) -> f64 {
        (self.p[2] * x + self.p[1]) * x + self.p[0]
    }

    /// The computed minimum over `[-1, 1]` and where it is (the vertex if it
    /// lies inside, else the smaller end).
    fn min(&self) -> (f64, f64) {
        let [_, p1, p2] = self.p;
        let mut best = (self.at(-1.0), -1.0);
        let right = self.at(1.0);
        if right < best.0 {
            best = (right, 1.0);
        }
        if p2 > 0.0 && p1.abs() < 2.0 * p2 {
            let x = (-p1 / (2.0 * p2)).clamp(-1.0, 1.0);
            let v = self.at(x);
            if v < best.0 {
                best = (v, x);
            }
        }
        best
    }

    /// A bound on `|q(x) - computed q(x)|` for every `|x| <= 1`, `q` the exact
    /// quadratic: the coefficients' error, the rounding of the evaluation
    /// (a few ulps of the coefficients' sizes), and the vertex's own rounding
    /// (second order), all bounded with room to spare (256 ulps of the
    /// sizes, where a handful are spent).
    fn slack(&self) -> f64 {
        3.0 * self.err + 256.0 * f64::EPSILON * abs_sum(&self.p)
    }
}

/// The two-tap cell without the heap, where floating point certifies it
/// (docs/analysis.md: a verdict is proven or undecided): `Done` with the
/// cell complete, or `Exact` where the general decision must run.
///
/// For a Schur `A` and `d` from `choice` (`paper`, or a value; `spr` always
/// goes the general way), `H = G + d` is formed as
/// [`ErrorModel::transfer_function`] forms it (the same floating-point
/// coefficients, which are what is decided), and on the unit circle
/// `Re H(e^{j theta}) = R(x) / Q(x)`, `x = cos theta`, with `R`, `Q`
/// quadratics in `x` and `Q = |D|^2 > 0`. With `U >= sup |H|` and
/// `T = 2 zero_tol U` (at least the tolerance the general decision applies
/// near zero), `R - T Q > 0` on `[-1, 1]` proves `min Re H > T`: PR and SPR,
/// what the general decision finds (proven in floating point, or exactly,
/// beyond its tolerance). A point with `R + T Q < 0` proves
/// `min Re H < -T`: neither. `|min Re H|` proven within a quarter of the
/// least tolerance the general decision can apply there: PR, not SPR (the
/// paper's `d`, which puts `Re H(-1)` at zero). Anything else goes the
/// general way.
///
/// For an `A` that is not Schur: a pole clearly outside the circle (by
/// `1e-3`, far beyond the roots' rounding) makes the cell neither PR nor SPR,
/// as the general path finds; poles nearer the circle go the general way.
pub fn fast_cell(
    kp: f64,
    kd: f64,
    choice: Feedthrough,
    settings: &SprSettings,
    cell: &mut RegionCell,
) -> Fast {
    // Roots of z^2 + kd z + kp.
    let disc = kd * kd - 4.0 * kp;
    let radius = if disc >= 0.0 {
        0.5 * (kd.abs() + disc.sqrt())
    } else {
        kp.abs().sqrt()
    };
    if !cell.schur {
        return if radius.is_finite() && radius > 1.0 + 1e-3 {
            Fast::Done
        } else {
            Fast::Exact
        };
    }
    let d = match choice {
        Feedthrough::Paper => match super::paper_feedthrough_of(&[kp, kd]) {
            Ok(d) => d,
            Err(_) => return Fast::Done,
        },
        Feedthrough::Value(v) => v,
        Feedthrough::Spr { .. } => return Fast::Exact,
    };
    // The d is defined (a Schur cell's flag).
    let (a1, a0) = (kd, kp);
    // H's numerator as `G.shifted(d)` forms it: N + d D.
    let (n2, n1, n0) = (0.0 + d, (0.0 + kd) + d * kd, (0.0 + kp) + d * kp);
    let eps = f64::EPSILON;
    // Re(Nh conj D) = c0 + c1 cos(theta) + c2 cos(2 theta), with
    // cos(2 theta) = 2 x^2 - 1; each coefficient within 16 eps of the sum of
    // its terms' sizes (a handful of roundings each).
    let c0 = n2 + n1 * a1 + n0 * a0;
    let c0m = n2.abs() + (n1 * a1).abs() + (n0 * a0).abs();
    let c1 = n2 * a1 + n1 + n1 * a0 + n0 * a1;
    let c1m = (n2 * a1).abs() + n1.abs() + (n1 * a0).abs() + (n0 * a1).abs();
    let c2 = n2 * a0 + n0;
    let c2m = (n2 * a0).abs() + n0.abs();
    let r = Quad {
        p: [c0 - c2, c1, 2.0 * c2],
        err: 16.0 * eps * (c0m + c1m + 2.0 * c2m),
    };
    // |D|^2 the same way (N = D).
    let q0 = 1.0 + a1 * a1 + a0 * a0;
    let q1 = 2.0 * a1 * (1.0 + a0);
    let q2 = 2.0 * a0;
    let q = Quad {
        p: [q0 - q2, q1, 2.0 * q2],
        err: 16.0
            * eps
            * (1.0 + a1 * a1 + a0 * a0 + 2.0 * a1.abs() * (1.0 + a0.abs()) + 4.0 * a0.abs()),
    };
    let all_finite =
        r.p.iter().chain(&q.p).all(|v| v.is_finite()) && r.err.is_finite() && q.err.is_finite();
    if !all_finite {
        return Fast::Exact;
    }
    let q_low = q.min().0 - q.slack();
    if !(q_low > 0.0) {
        return Fast::Exact;
    }
    // sup |H| <= (|n2| + |n1| + |n0|) / min |D|, rounded up generously.
    let sup_h = (n2.abs() + n1.abs() + n0.abs()) * (1.0 + 1e-9) / q_low.sqrt() * (1.0 + 1e-9);
    let t = 2.0 * settings.zero_tol.max(0.0) * sup_h;
    if !t.is_finite() {
        return Fast::Exact;
    }
    let shifted = |sign: f64| Quad {
        p: std::array::from_fn(|i| r.p[i] + sign * t * q.p[i]),
        err: r.err
            + t * q.err
            + 4.0
                * eps
                * (r.p.iter().map(|c| c.abs()).sum::<f64>()
                    + t * q.p.iter().map(|c| c.abs()).sum::<f64>()),
    };
    let above = shifted(-1.0);
    if above.min().0 - above.slack() > 0.0 {
        cell.d_defined = true;
        cell.pr = true;
        cell.spr = true;
        return Fast::Done;
    }
    let below = shifted(1.0);
    let (v, x) = below.min();
    if below.at(x) + below.slack() < 0.0 && v.is_finite() {
        cell.d_defined = true;
        return Fast::Done;
    }
    // Touching zero (the paper's d puts Re H(-1) at zero): the general
    // decision's tolerance is at least `zero_tol` times the median of |H|
    // at the angles `pi i / 32`; with `|min Re H|` within a quarter of
    // that, every branch of it says PR, not SPR (proven in floating point
    // within the tolerance, or exactly: the sign of R on one side of zero
    // within the tolerance, or touching).
    let Some(median) = median_modulus_lower([n2, n1, n0], [1.0, a1, a0]) else {
        return Fast::Exact;
    };
    let band = 0.25 * settings.zero_tol.max(0.0) * median;
    if band > 0.0 && band.is_finite() {
        let shifted_by = |b: f64| Quad {
            p: std::array::from_fn(|i| r.p[i] + b * q.p[i]),
            err: r.err + b.abs() * q.err + 4.0 * eps * (abs_sum(&r.p) + b.abs() * abs_sum(&q.p)),
        };
        let low = shifted_by(band);
        let high = shifted_by(-band);
        let (_, x) = high.min();
        if low.min().0 - low.slack() > 0.0 && high.at(x) + high.slack() < 0.0 {
            cell.d_defined = true;
            cell.pr = true;
            return Fast::Done;
        }
    }
    Fast::Exact
}

fn abs_sum(p: &[f64; 3]) -> f64 {
    p.iter().map(|c| c.abs()).sum()
}

/// A lower bound on the median the general decision's tolerance scales
/// with (`zero_scale`: `|N| / |D|` at `e^{j pi i / 32}`, `i = 0..=32`, the
/// element at index 16 of the sorted values), for `N`, `D` given by their
/// coefficients (highest first): each value bounded below through the
/// rounding of both evaluations (the median of lower bounds is a lower
/// bound of the median). None where `|D|` is too small to bound.
fn median_modulus_lower(num: [f64; 3], den: [f64; 3]) -> Option<f64> {
    use num_complex::Complex64;
    let horner = |c: &[f64; 3], z: Complex64| {
        c.iter()
            .fold(Complex64::new(0.0, 0.0), |acc, &k| acc * z + k)
    };
    let (en, ed) = (
        64.0 * f64::EPSILON * abs_sum(&num),
        64.0 * f64::EPSILON * abs_sum(&den),
    );
    let mut low = [0.0; 33];
    for (i, v) in low.iter_mut().enumerate() {
        let z = crate::lti::unit(std::f64::consts::PI * i as f64 / 32.0);
        let (n, d) = (horner(&num, z).norm(), horner(&den, z).norm());
        if !(d - ed > 0.0) || !n.is_finite() {
            return None;
        }
        *v = ((n - en).max(0.0) / (d + ed)) * (1.0 - 1e-9);
    }
    Some(*low.select_nth_unstable_by(16, f64::total_cmp).1)
}

/// `x < 1 + y` exactly, for `x >= 0` and `|y| < 1`: `1 + y = s + e` exactly
/// (Fast2Sum), and where `x` is within a factor two of `s` the difference
/// `x - s` is exact (Sterbenz).
pub(crate) fn lt_one_plus(x: f64, y: f64) -> bool {
    let s = 1.0 + y;
    let e = y - (s - 1.0);
    if e == 0.0 {
        return x < s;
    }
    if x >= 0.5 * s && x <= 2.0 * s {
        x - s < e
    } else {
        x < s
    }
}

/// Classifies every point of a `(Kp, Kd)` grid in parallel (rayon). `progress`
/// is called with the number of rows finished so far (the library never prints).
pub fn classify_grid(
    kp: &GridAxis,
    kd: &GridAxis,
    choice: Feedthrough,
    settings: &SprSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> RegionMap {
    classify_values(kp.values(), kd.values(), choice, settings, progress)
}

/// [`classify_grid`] on the axes' values (computed once by a caller that
/// needs them too: they are exact rationals rounded, not free).
pub(crate) fn classify_values(
    kps: Vec<f64>,
    kds: Vec<f64>,
    choice: Feedthrough,
    settings: &SprSettings,
    progress: &(dyn Fn(usize) + Sync),
) -> RegionMap {
    let done = std::sync::atomic::AtomicUsize::new(0);
    // A row a job, as the study's points (`Study::run_points`): no piece
    // too large for the other thread to share at the end.
    let rows: Vec<Vec<RegionCell>> = kds
        .par_iter()
        .with_max_len(1)
        .map(|&kdv| {
            let row = kps
                .iter()
                .map(|&kpv| classify_point(kpv, kdv, choice, settings))
                .collect();
            let n = done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
            progress(n);
            row
        })
        .collect();
    RegionMap {
        kp: kps,
        kd: kds,
        cells: rows.into_iter().flatten().collect(),
        feedthrough: choice,
    }
}
