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
        let (Some(lo), Some(hi)) = (shortest_decimal(self.lo), shortest_decimal(self.hi)) else {
            return naive();
        };
        let x = &lo + (hi - &lo) * BigRational::new(BigInt::from(i), BigInt::from(self.n - 1));
        x.to_f64().filter(|v| v.is_finite()).unwrap_or_else(naive)
    }

    /// All values.
    pub fn values(&self) -> Vec<f64> {
        (0..self.n).map(|i| self.value(i)).collect()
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
    let model = ErrorModel {
        gains: vec![kp, kd],
    };
    let Ok(poles) = model.poles() else {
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
    if let Ok(v) = passivity::decide(&h, &poles, settings, false, &input) {
        cell.pr = v.positive_real;
        cell.spr = v.strictly_positive_real;
        cell.undecided = !v.certified.is_proven();
    }
    cell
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
    let kps = kp.values();
    let kds = kd.values();
    let done = std::sync::atomic::AtomicUsize::new(0);
    let rows: Vec<Vec<RegionCell>> = kds
        .par_iter()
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
