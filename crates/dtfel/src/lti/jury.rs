//! Jury's stability test (the Schur–Cohn–Jury recursion on coefficients; no roots).
//!
//! The recursion runs in double-double arithmetic (about 32 significant
//! digits). In plain `f64` it loses the verdict when several roots sit close
//! to the circle near the same point (e.g. real roots near `z = -1` at
//! distances `e1, e2`): a reflection coefficient is then `1 - O(e1 e2)`,
//! below what 16 digits resolve, although the coefficients determine the
//! roots far better than that.

use crate::lti::Poly;

/// Whether every root of `p` lies strictly inside the unit circle (`p` is Schur
/// stable), decided by Jury's test in its Schur–Cohn recursion form: with
/// `k = a_n / a_0`, `p` is Schur iff `|k| < 1` and the degree-`(n-1)` polynomial
/// `a_i - k a_(n-i)` is Schur. Constants are stable (no roots).
///
/// The verdict is exact: the recursion runs in big integers on the exact
/// (dyadic-rational) value of the coefficients, so a root exactly on the
/// circle, like `z = 1` of `(z - 1)(z + 0.875)(z + 0.625)`, is never taken
/// for one inside (docs/analysis.md). [`jury_reflection_coefficients`] keeps
/// the double-double recursion for its coefficients.
pub fn is_schur(p: &Poly) -> bool {
    let (c, _) = crate::passivity::exact::dyadic_ints(&p.ascending());
    crate::passivity::exact::schur(&crate::passivity::exact::IntPoly::new(c))
}

/// The reflection coefficients `k_n, k_(n-1), ..., k_1` of Jury's recursion
/// (rounded to `f64`), or `None` where the recursion breaks down (a leading
/// coefficient vanishes, which happens only after some `|k| >= 1`).
pub fn jury_reflection_coefficients(p: &Poly) -> Option<Vec<f64>> {
    recursion(p).map(|ks| ks.iter().map(|k| k.hi).collect())
}

fn recursion(p: &Poly) -> Option<Vec<Dd>> {
    let mut a: Vec<Dd> = p.coeffs().iter().map(|&c| Dd::from(c)).collect();
    let mut ks = Vec::with_capacity(a.len());
    while a.len() > 1 {
        let n = a.len() - 1;
        if a[0].hi == 0.0 || !a[0].hi.is_finite() {
            return None;
        }
        let k = a[n].div(a[0]);
        if !k.hi.is_finite() {
            return None;
        }
        ks.push(k);
        if !k.abs_lt_one() {
            // Later coefficients are meaningless for the verdict.
            return Some(ks);
        }
        let b: Vec<Dd> = (0..n).map(|i| a[i].sub(k.mul(a[n - i]))).collect();
        a = b;
    }
    Some(ks)
}

/// A double-double number `hi + lo` (`|lo| <= ulp(hi) / 2`).
#[derive(Debug, Clone, Copy)]
struct Dd {
    hi: f64,
    lo: f64,
}

fn two_sum(a: f64, b: f64) -> (f64, f64) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

fn quick_two_sum(a: f64, b: f64) -> Dd {
    let s = a + b;
    Dd {
        hi: s,
        lo: b - (s - a),
    }
}

impl Dd {
    fn from(x: f64) -> Self {
        Dd { hi: x, lo: 0.0 }
    }

    fn add(self, o: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let r = quick_two_sum(s, e + t);
        quick_two_sum(r.hi, r.lo + f)
    }

    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }

    fn sub(self, o: Dd) -> Dd {
        self.add(o.neg())
    }

    fn mul(self, o: Dd) -> Dd {
        let p = self.hi * o.hi;
        let e = self.hi.mul_add(o.hi, -p) + (self.hi * o.lo + self.lo * o.hi);
        quick_two_sum(p, e)
    }

    fn mul_f64(self, x: f64) -> Dd {
        self.mul(Dd::from(x))
    }

    fn div(self, o: Dd) -> Dd {
        let q1 = self.hi / o.hi;
        let r = self.sub(o.mul_f64(q1));
        let q2 = r.hi / o.hi;
        let r = r.sub(o.mul_f64(q2));
        let q3 = r.hi / o.hi;
        quick_two_sum(q1, q2).add(Dd::from(q3))
    }

    /// `|hi + lo| < 1`.
    fn abs_lt_one(self) -> bool {
        let (h, l) = if self.hi < 0.0 {
            (-self.hi, -self.lo)
        } else {
            (self.hi, self.lo)
        };
        h < 1.0 || (h == 1.0 && l < 0.0)
    }
}
