//! Exact decisions on the exact value of the coefficients (docs/analysis.md).
//!
//! A finite `f64` is a dyadic rational `m 2^e`, so a polynomial with `f64`
//! coefficients is, after multiplying by a power of two, an integer
//! polynomial with the same roots. On those integer polynomials:
//!
//! - **Schur**: the Schur–Cohn recursion. `p(z) = a_0 + .. + a_n z^n` has all
//!   roots in `|z| < 1` iff `|a_0| < |a_n|` and `(a_n p(z) - a_0 p*(z)) / z`
//!   (degree `n - 1`, `p*` the reversed polynomial) has too. Each step is
//!   made primitive (divided by the gcd of its coefficients, a positive
//!   factor, which changes no root).
//! - **The sign of `Re H` on the circle**: with `x = cos(theta)`,
//!   `Re H(e^{j theta}) = R(x) / Q(x)`, `R = Re[N(z) D(1/z)]` and
//!   `Q = |D(z)|^2`, both integer polynomials in `x` (`cos(k theta) = T_k(x)`).
//!   Where `D` has no root on the circle, `Q > 0` on `[-1, 1]`, so the sign of
//!   `Re H` is that of `R`, decided on `[-1, 1]` by a Sturm sequence of the
//!   square-free part of `R` (distinct real roots counted in any interval)
//!   and the sign of `R` at dyadic points between them, all in big integers.
//!
//! Nothing here rounds: the answers are those of the exact input.

use num_bigint::{BigInt, Sign};
use num_integer::Integer;
use num_rational::BigRational;
use num_traits::{One, Signed, ToPrimitive, Zero};
use std::time::Instant;

/// An integer polynomial, ascending powers, without trailing zeros (the
/// zero polynomial is empty).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IntPoly(pub Vec<BigInt>);

/// `x = m 2^e` exactly (`m` odd, or zero).
fn f64_parts(x: f64) -> (BigInt, i64) {
    debug_assert!(x.is_finite());
    if x == 0.0 {
        return (BigInt::zero(), 0);
    }
    let bits = x.to_bits();
    let negative = bits >> 63 == 1;
    let ex = ((bits >> 52) & 0x7ff) as i64;
    let frac = bits & ((1u64 << 52) - 1);
    let (mut m, mut e) = if ex == 0 {
        (frac, -1074)
    } else {
        (frac | (1u64 << 52), ex - 1075)
    };
    let tz = m.trailing_zeros();
    m >>= tz;
    e += tz as i64;
    let m = BigInt::from(m);
    (if negative { -m } else { m }, e)
}

/// Integers `c_i` and an exponent `e` with `values[i] = c_i 2^e` exactly.
pub fn dyadic_ints(values: &[f64]) -> (Vec<BigInt>, i64) {
    let parts: Vec<(BigInt, i64)> = values.iter().map(|&v| f64_parts(v)).collect();
    let emin = parts
        .iter()
        .filter(|(m, _)| !m.is_zero())
        .map(|(_, e)| *e)
        .min()
        .unwrap_or(0);
    let ints = parts
        .into_iter()
        .map(|(m, e)| {
            if m.is_zero() {
                m
            } else {
                m << ((e - emin) as usize)
            }
        })
        .collect();
    (ints, emin)
}

impl IntPoly {
    /// From ascending coefficients (trailing zeros dropped).
    pub fn new(mut c: Vec<BigInt>) -> Self {
        while c.last().is_some_and(|v| v.is_zero()) {
            c.pop();
        }
        IntPoly(c)
    }

    /// From rational ascending coefficients, times the (positive) least
    /// common multiple of their denominators.
    pub(crate) fn from_rationals(c: &[BigRational]) -> Self {
        let mut l = BigInt::one();
        for v in c {
            l = l.lcm(v.denom());
        }
        IntPoly::new(c.iter().map(|v| v.numer() * (&l / v.denom())).collect()).primitive()
    }

    pub(crate) fn is_zero(&self) -> bool {
        self.0.is_empty()
    }

    /// Degree (0 for the zero polynomial too).
    pub(crate) fn degree(&self) -> usize {
        self.0.len().saturating_sub(1)
    }

    fn lead(&self) -> &BigInt {
        self.0.last().expect("nonzero polynomial")
    }

    /// Divided by the gcd of its coefficients (a positive factor).
    pub(crate) fn primitive(self) -> Self {
        let mut g = BigInt::zero();
        for c in &self.0 {
            g = g.gcd(c);
            if g.is_one() {
                return self;
            }
        }
        if g.is_zero() {
            return self;
        }
        IntPoly(self.0.into_iter().map(|c| c / &g).collect())
    }

    fn neg(self) -> Self {
        IntPoly(self.0.into_iter().map(|c| -c).collect())
    }

    /// `self + o`.
    pub fn add(&self, o: &Self) -> Self {
        let n = self.0.len().max(o.0.len());
        IntPoly::new(
            (0..n)
                .map(|i| {
                    let a = self.0.get(i).cloned().unwrap_or_default();
                    a + o.0.get(i).cloned().unwrap_or_default()
                })
                .collect(),
        )
    }

    /// `self - o`.
    pub fn sub(&self, o: &Self) -> Self {
        self.add(&o.clone().neg())
    }

    /// `self o`.
    pub fn mul(&self, o: &Self) -> Self {
        if self.is_zero() || o.is_zero() {
            return IntPoly(Vec::new());
        }
        let mut c = vec![BigInt::zero(); self.0.len() + o.0.len() - 1];
        for (i, a) in self.0.iter().enumerate() {
            if a.is_zero() {
                continue;
            }
            for (j, b) in o.0.iter().enumerate() {
                c[i + j] += a * b;
            }
        }
        IntPoly::new(c)
    }

    pub(crate) fn derivative(&self) -> Self {
        IntPoly::new(
            self.0
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, c)| c * BigInt::from(i))
                .collect(),
        )
    }

    /// The reversed polynomial `z^n p(1/z)`.
    pub(crate) fn reversed(&self) -> Self {
        IntPoly::new(self.0.iter().rev().cloned().collect())
    }

    /// `2^(k n) p(m / 2^k)`, `n` the degree: the value's sign is `p`'s at `m / 2^k`.
    fn eval_hom(&self, x: &Dyadic) -> BigInt {
        let n = self.degree();
        let mut acc = BigInt::zero();
        for (i, c) in self.0.iter().enumerate().rev() {
            acc = acc * &x.m + (c << (x.k as usize * (n - i)));
        }
        acc
    }

    /// The sign of `p(x)`.
    pub fn sign_at(&self, x: &Dyadic) -> Sign {
        if self.is_zero() {
            return Sign::NoSign;
        }
        self.eval_hom(x).sign()
    }

    /// A positive multiple of the remainder of `self` divided by `b`.
    fn pseudo_rem(&self, b: &Self) -> Self {
        let lb = b.lead().clone();
        let (alb, slb) = (lb.abs(), lb.signum());
        let mut r = self.clone();
        while !r.is_zero() && r.degree() >= b.degree() {
            let shift = r.degree() - b.degree();
            let lr = r.lead().clone();
            let mut c: Vec<BigInt> = r.0.iter().map(|v| v * &alb).collect();
            let f = &lr * &slb;
            for (j, bj) in b.0.iter().enumerate() {
                c[j + shift] -= &f * bj;
            }
            r = IntPoly::new(c).primitive();
        }
        r
    }

    /// The greatest common divisor (primitive, positive leading coefficient).
    pub(crate) fn gcd(&self, o: &Self) -> Self {
        let (mut a, mut b) = (self.clone().primitive(), o.clone().primitive());
        if a.degree() < b.degree() {
            std::mem::swap(&mut a, &mut b);
        }
        while !b.is_zero() {
            let r = a.pseudo_rem(&b);
            a = b;
            b = r;
        }
        if !a.is_zero() && a.lead().is_negative() {
            a = a.neg();
        }
        a
    }

    /// `self / g` for a divisor `g` (exact over the rationals), made primitive
    /// with the sign of `self / g` kept up to a positive factor.
    pub(crate) fn div_exact(&self, g: &Self) -> Self {
        if g.degree() == 0 {
            return if g.lead().is_negative() {
                self.clone().neg().primitive()
            } else {
                self.clone().primitive()
            };
        }
        // Long division over Q: the quotient times lead(g)^(n - m + 1).
        let (n, m) = (self.degree(), g.degree());
        let lg = g.lead().clone();
        let mut r: Vec<BigRational> = self
            .0
            .iter()
            .map(|c| BigRational::from(c.clone()))
            .collect();
        let mut q = vec![BigRational::zero(); n - m + 1];
        for i in (0..=n - m).rev() {
            let c = &r[i + m] / BigRational::from(lg.clone());
            for (j, gj) in g.0.iter().enumerate() {
                r[i + j] -= &c * BigRational::from(gj.clone());
            }
            q[i] = c;
        }
        IntPoly::from_rationals(&q)
    }
}

/// A dyadic rational `m / 2^k`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Dyadic {
    pub(crate) m: BigInt,
    pub(crate) k: u32,
}

impl Dyadic {
    /// The integer `v`.
    pub fn int(v: i64) -> Self {
        Dyadic {
            m: BigInt::from(v),
            k: 0,
        }
    }

    /// The exact value of a finite `f64`.
    pub fn from_f64(x: f64) -> Self {
        let (m, e) = f64_parts(x);
        if e >= 0 {
            Dyadic {
                m: m << (e as usize),
                k: 0,
            }
        } else {
            Dyadic { m, k: (-e) as u32 }
        }
    }

    fn mid(&self, o: &Self) -> Self {
        let k = self.k.max(o.k);
        let a = &self.m << ((k - self.k) as usize);
        let b = &o.m << ((k - o.k) as usize);
        Dyadic { m: a + b, k: k + 1 }
    }

    /// The nearest `f64` (NaN if out of range).
    pub fn to_f64(&self) -> f64 {
        BigRational::new(self.m.clone(), BigInt::one() << (self.k as usize))
            .to_f64()
            .unwrap_or(f64::NAN)
    }
}

/// All roots of `p` (integer, ascending) in `|z| < 1`: the Schur–Cohn
/// recursion in exact arithmetic. A constant has no roots (true); the zero
/// polynomial is not Schur.
pub fn schur(p: &IntPoly) -> bool {
    let mut a = p.clone().primitive();
    if a.is_zero() {
        return false;
    }
    loop {
        let n = a.degree();
        if n == 0 {
            return true;
        }
        let (a0, an) = (&a.0[0], &a.0[n]);
        if a0.abs() >= an.abs() {
            return false;
        }
        let b: Vec<BigInt> = (0..n)
            .map(|k| an * &a.0[k + 1] - a0 * &a.0[n - 1 - k])
            .collect();
        a = IntPoly::new(b).primitive();
    }
}

/// Whether `p` has a root on the unit circle or a pair of roots `r, 1/r`
/// (both are roots of `p` and of its reverse): `gcd(p, p*)` not constant.
pub fn has_reciprocal_roots(p: &IntPoly) -> bool {
    p.gcd(&p.reversed()).degree() > 0
}

/// `sum_k c_k cos(k theta)` for `N(z) D(1/z)` with ascending integer
/// coefficients: `c_0 = sum n_i d_i`, `c_m = sum_i n_i (d_{i-m} + d_{i+m})`.
fn cross_cosine(n: &[BigInt], d: &[BigInt]) -> Vec<BigInt> {
    let len = n.len().max(d.len());
    let mut c = vec![BigInt::zero(); len];
    for (i, ni) in n.iter().enumerate() {
        for (k, dk) in d.iter().enumerate() {
            let m = i.abs_diff(k);
            c[m] += ni * dk;
        }
    }
    c
}

/// `sum_k c_k T_k(x)` in powers of `x`.
fn chebyshev_to_power(c: &[BigInt]) -> IntPoly {
    let n = c.len();
    let mut out = vec![BigInt::zero(); n.max(1)];
    let mut t_prev: Vec<BigInt> = vec![BigInt::one()];
    let mut t_cur: Vec<BigInt> = vec![BigInt::zero(), BigInt::one()];
    for (k, ck) in c.iter().enumerate() {
        let t = match k {
            0 => &t_prev,
            1 => &t_cur,
            _ => {
                let mut next = vec![BigInt::zero(); k + 1];
                for (i, v) in t_cur.iter().enumerate() {
                    next[i + 1] += v << 1usize;
                }
                for (i, v) in t_prev.iter().enumerate() {
                    next[i] -= v;
                }
                t_prev = std::mem::replace(&mut t_cur, next);
                &t_cur
            }
        };
        if !ck.is_zero() {
            for (i, v) in t.iter().enumerate() {
                out[i] += ck * v;
            }
        }
    }
    IntPoly::new(out)
}

/// `H = 2^exp * num / den` with integer polynomials (ascending).
#[derive(Clone, Debug)]
pub struct ExactTf {
    /// The numerator.
    pub num: IntPoly,
    /// The denominator.
    pub den: IntPoly,
    /// The binary exponent of the gain.
    pub exp: i64,
}

impl ExactTf {
    /// The exact value of `f64` coefficients (descending powers, as `Poly` keeps them).
    pub(crate) fn from_f64(num_desc: &[f64], den_desc: &[f64]) -> Self {
        let rev = |v: &[f64]| v.iter().rev().copied().collect::<Vec<_>>();
        let (n, en) = dyadic_ints(&rev(num_desc));
        let (d, ed) = dyadic_ints(&rev(den_desc));
        ExactTf {
            num: IntPoly::new(n),
            den: IntPoly::new(d),
            exp: en - ed,
        }
    }

    /// `R(x)` with `Re H(e^{j theta}) = 2^exp R(x) / Q(x)`, `x = cos(theta)`.
    pub fn re_numerator(&self) -> IntPoly {
        chebyshev_to_power(&cross_cosine(&self.num.0, &self.den.0))
    }

    /// `Q(x) = |D(e^{j theta})|^2`.
    pub fn re_denominator(&self) -> IntPoly {
        chebyshev_to_power(&cross_cosine(&self.den.0, &self.den.0))
    }
}

/// The sign of a polynomial on `[-1, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub enum SignOnInterval {
    /// Positive everywhere on `[-1, 1]`.
    Positive,
    /// Nonnegative, and zero somewhere (or everywhere).
    Touches,
    /// Negative at `at` (a dyadic point of `[-1, 1]`).
    Negative {
        /// The point.
        at: Dyadic,
    },
}

/// What the exact sign decision may spend.
#[derive(Clone, Debug, PartialEq)]
pub struct Budget {
    /// Sturm sequence evaluations left.
    pub evaluations: usize,
}

/// A Sturm sequence of a square-free polynomial.
struct Sturm(Vec<IntPoly>);

impl Sturm {
    fn new(s: &IntPoly) -> Self {
        let mut seq = vec![s.clone(), s.derivative().primitive()];
        while !seq[seq.len() - 1].is_zero() {
            let n = seq.len();
            let r = seq[n - 2].pseudo_rem(&seq[n - 1]).neg();
            seq.push(r);
        }
        seq.pop();
        Sturm(seq)
    }

    /// Sign variations at `x`, zeros skipped.
    fn variations(&self, x: &Dyadic) -> usize {
        let mut last = Sign::NoSign;
        let mut v = 0;
        for p in &self.0 {
            let s = p.sign_at(x);
            if s == Sign::NoSign {
                continue;
            }
            if last != Sign::NoSign && s != last {
                v += 1;
            }
            last = s;
        }
        v
    }

    /// Distinct roots in the open interval `(a, b)`: `V(a) - V(b)` counts
    /// those in `(a, b]` (zeros skipped: at a simple root the pair `p, p'`
    /// counts as just right of it), less one when `b` is a root.
    fn count_open(&self, a: &Dyadic, b: &Dyadic) -> usize {
        let at_b = (self.0[0].sign_at(b) == Sign::NoSign) as usize;
        (self.variations(a) - self.variations(b)).saturating_sub(at_b)
    }
}

/// Subdivisions [`sign_on_unit_interval`] tries before its Sturm sequence.
const QUICK_SIGN_STEPS: usize = 4_000;

/// The sign of `r` on `[-1, 1]`, exactly; `None` when `budget` runs out
/// (roots so close that separating them would take more bisections).
pub fn sign_on_unit_interval(r: &IntPoly, budget: &mut Budget) -> Option<SignOnInterval> {
    if r.is_zero() {
        return Some(SignOnInterval::Touches);
    }
    let (lo, hi) = (Dyadic::int(-1), Dyadic::int(1));
    let (s_lo, s_hi) = (r.sign_at(&lo), r.sign_at(&hi));
    for (x, s) in [(&lo, s_lo), (&hi, s_hi)] {
        if s == Sign::Minus {
            return Some(SignOnInterval::Negative { at: x.clone() });
        }
    }
    if r.degree() == 0 {
        return Some(SignOnInterval::Positive);
    }
    // Bernstein subdivision settles "positive" and "negative somewhere" in
    // O(n^2) per step, much faster than a Sturm sequence at high degree; a
    // root of r (touching or crossing) is left to the Sturm count below.
    let mut quick = Budget {
        evaluations: budget.evaluations.min(QUICK_SIGN_STEPS),
    };
    match positive_on_unit_interval(r, &mut quick, None) {
        Some(Positivity::Positive) => return Some(SignOnInterval::Positive),
        Some(Positivity::NotAt(w)) if r.sign_at(&w) == Sign::Minus => {
            return Some(SignOnInterval::Negative { at: w });
        }
        _ => {}
    }
    let g = r.gcd(&r.derivative());
    let sq = r.div_exact(&g);
    let sturm = Sturm::new(&sq);
    let mut touches = s_lo == Sign::NoSign || s_hi == Sign::NoSign;
    let mut stack = vec![(lo, s_lo, hi, s_hi)];
    while let Some((a, sa, b, sb)) = stack.pop() {
        if budget.evaluations == 0 {
            return None;
        }
        budget.evaluations -= 1;
        let k = sturm.count_open(&a, &b);
        if k == 0 {
            // No root inside: one sign on (a, b).
            let s = if sa != Sign::NoSign {
                sa
            } else if sb != Sign::NoSign {
                sb
            } else {
                r.sign_at(&a.mid(&b))
            };
            if s == Sign::Minus {
                return Some(SignOnInterval::Negative { at: a.mid(&b) });
            }
            continue;
        }
        touches = true;
        if k == 1 && sa != Sign::NoSign && sb != Sign::NoSign {
            // One root: the sign is sa left of it and sb right of it.
            if sa == Sign::Minus {
                return Some(SignOnInterval::Negative { at: a });
            }
            if sb == Sign::Minus {
                return Some(SignOnInterval::Negative { at: b });
            }
            continue;
        }
        let m = a.mid(&b);
        let sm = r.sign_at(&m);
        if sm == Sign::Minus {
            return Some(SignOnInterval::Negative { at: m });
        }
        stack.push((a, sa, m.clone(), sm));
        stack.push((m, sm, b, sb));
    }
    Some(if touches {
        SignOnInterval::Touches
    } else {
        SignOnInterval::Positive
    })
}

/// `2^exp R(x) / Q(x)` exactly, rounded to the nearest `f64` (`None` where `Q(x) = 0`).
pub(crate) fn re_h_at(r: &IntPoly, q: &IntPoly, exp: i64, x: &Dyadic) -> Option<f64> {
    let (rv, qv) = (r.eval_hom(x), q.eval_hom(x));
    if qv.is_zero() {
        return None;
    }
    // rv = 2^(k deg R) R(x), qv = 2^(k deg Q) Q(x).
    let shift = exp + x.k as i64 * (q.degree() as i64 - r.degree() as i64);
    let (n, d) = if shift >= 0 {
        (rv << (shift as usize), qv)
    } else {
        (rv, qv << ((-shift) as usize))
    };
    if r.is_zero() {
        return Some(0.0);
    }
    ratio_f64(&n, &d)
}

/// `n / d` rounded to within an ulp or two (no gcd: a 64-bit quotient of
/// shifted integers, then the exponent), `None` when `d = 0`.
pub(crate) fn ratio_f64(n: &BigInt, d: &BigInt) -> Option<f64> {
    if d.is_zero() {
        return None;
    }
    if n.is_zero() {
        return Some(0.0);
    }
    let shift = 66 - (n.bits() as i64 - d.bits() as i64);
    let q = if shift >= 0 {
        (n << (shift as usize)) / d
    } else {
        n / (d << ((-shift) as usize))
    };
    let v = q.to_f64()?;
    let e = -shift;
    Some(if e > 2000 {
        v.signum() * f64::INFINITY
    } else if e < -2200 {
        v.signum() * 0.0
    } else {
        libm::scalbn(v, e as i32)
    })
}

/// The least of `2^exp R(x) / Q(x)` found from `seeds` (points of `[-1, 1]`):
/// the best few seeds by exact value, and every local minimum among them,
/// are polished by Newton's method on `d/dx (R / Q)`, every step evaluated
/// exactly and kept only if it lowers the exact value. Returns the value
/// (a value `Re H` takes, rounded to `f64`) and its `x`. `Q` must not vanish
/// on `[-1, 1]`.
pub(crate) fn minimise(r: &IntPoly, q: &IntPoly, exp: i64, seeds: &[f64]) -> (f64, f64) {
    let f = |x: f64| re_h_at(r, q, exp, &Dyadic::from_f64(x)).unwrap_or(f64::INFINITY);
    let mut scored: Vec<(f64, f64)> = seeds
        .iter()
        .filter(|x| x.is_finite())
        .map(|&x| {
            let x = x.clamp(-1.0, 1.0);
            (f(x), x)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    scored.dedup_by(|a, b| a.1 == b.1);
    let (r1, q1) = (r.derivative(), q.derivative());
    let (r2, q2) = (r1.derivative(), q1.derivative());
    let mut best = scored.first().copied().unwrap_or((f64::INFINITY, 0.0));
    // The best few, and every local minimum among the seeds in `x` order
    // (a narrow dip beside a pole may start higher than a broad minimum).
    let mut by_x = scored.clone();
    by_x.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut starts: Vec<(f64, f64)> = scored.iter().take(4).copied().collect();
    for i in 0..by_x.len() {
        let lower_left = i == 0 || by_x[i].0 <= by_x[i - 1].0;
        let lower_right = i + 1 == by_x.len() || by_x[i].0 <= by_x[i + 1].0;
        if lower_left && lower_right {
            starts.push(by_x[i]);
        }
    }
    starts.sort_by(|a, b| a.1.total_cmp(&b.1));
    starts.dedup_by(|a, b| a.1 == b.1);
    for &(v0, x0) in &starts {
        let (mut v, mut x) = (v0, x0);
        for _ in 0..60 {
            let xd = Dyadic::from_f64(x);
            // Homogeneous values (2^(k deg) p(x)); each product below has
            // one homogeneous degree, so the quotient needs one 2^-k.
            let (rv, qv) = (r.eval_hom(&xd), q.eval_hom(&xd));
            let (rv1, qv1) = (r1.eval_hom(&xd), q1.eval_hom(&xd));
            let (rv2, qv2) = (r2.eval_hom(&xd), q2.eval_hom(&xd));
            // f' = s / Q^2, s = R'Q - RQ'; f'' = (s' Q - 2 Q' s) / Q^3, s' = R''Q - RQ''.
            let s = &rv1 * &qv - &rv * &qv1;
            if s.is_zero() {
                break;
            }
            let s1 = &rv2 * &qv - &rv * &qv2;
            let num = &s * &qv;
            let den = &s1 * &qv - ((&qv1 * &s) << 1usize);
            let g = if s.is_positive() { 1.0 } else { -1.0 };
            let mut step = if den.is_positive() {
                match ratio_f64(&num, &den) {
                    Some(t) => -libm::scalbn(t, -(xd.k as i32)),
                    None => break,
                }
            } else {
                -g * 1e-3
            };
            if !step.is_finite() {
                break;
            }
            step = step.clamp(-0.5, 0.5);
            let mut moved = false;
            for _ in 0..40 {
                let xn = (x + step).clamp(-1.0, 1.0);
                if xn == x {
                    break;
                }
                let vn = f(xn);
                if vn < v {
                    (v, x) = (vn, xn);
                    moved = true;
                    break;
                }
                step *= 0.5;
            }
            if !moved {
                break;
            }
        }
        if v < best.0 {
            best = (v, x);
        }
    }
    best
}

/// The square-free part `p / gcd(p, p')` (primitive; the sign of `p` kept
/// up to a positive factor where `p` has no multiple root).
pub(crate) fn square_free(p: &IntPoly) -> IntPoly {
    if p.degree() == 0 {
        return p.clone();
    }
    p.div_exact(&p.gcd(&p.derivative()))
}

/// A real root of a square-free polynomial, isolated: exactly at a dyadic
/// point, or the only root in the open interval `(a, b)`, where the
/// polynomial changes sign (nonzero at both ends).
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum Isolated {
    /// The root itself.
    At(Dyadic),
    /// The only root in `(a, b)`.
    In(Dyadic, Dyadic),
}

impl Isolated {
    fn left(&self) -> &Dyadic {
        match self {
            Isolated::At(x) | Isolated::In(x, _) => x,
        }
    }
}

/// `a < b` for dyadics.
fn dy_lt(a: &Dyadic, b: &Dyadic) -> bool {
    let k = a.k.max(b.k);
    (&a.m << ((k - a.k) as usize)) < (&b.m << ((k - b.k) as usize))
}

/// The real roots of the square-free `p` in `[-1, 1]`, isolated, in
/// increasing order (`None` when `budget` runs out).
pub(crate) fn isolate_roots(p: &IntPoly, budget: &mut Budget) -> Option<Vec<Isolated>> {
    let mut out = Vec::new();
    if p.degree() == 0 {
        return Some(out);
    }
    let (lo, hi) = (Dyadic::int(-1), Dyadic::int(1));
    let (s_lo, s_hi) = (p.sign_at(&lo), p.sign_at(&hi));
    if s_lo == Sign::NoSign {
        out.push(Isolated::At(lo.clone()));
    }
    if s_hi == Sign::NoSign {
        out.push(Isolated::At(hi.clone()));
    }
    let sturm = Sturm::new(p);
    let mut stack = vec![(lo, s_lo, hi, s_hi)];
    while let Some((a, sa, b, sb)) = stack.pop() {
        if budget.evaluations == 0 {
            return None;
        }
        budget.evaluations -= 1;
        let k = sturm.count_open(&a, &b);
        if k == 0 {
            continue;
        }
        if k == 1 && sa != Sign::NoSign && sb != Sign::NoSign && sa != sb {
            out.push(Isolated::In(a, b));
            continue;
        }
        let m = a.mid(&b);
        let sm = p.sign_at(&m);
        if sm == Sign::NoSign {
            out.push(Isolated::At(m.clone()));
        }
        stack.push((a, sa, m.clone(), sm));
        stack.push((m, sm, b, sb));
    }
    out.sort_by(|x, y| {
        if dy_lt(x.left(), y.left()) {
            std::cmp::Ordering::Less
        } else if dy_lt(y.left(), x.left()) {
            std::cmp::Ordering::Greater
        } else {
            std::cmp::Ordering::Equal
        }
    });
    Some(out)
}

/// Narrows an isolating interval of a root of `p` by bisection on the sign
/// of `p` until its width is at most `2^-bits` (or the root is hit).
#[allow(dead_code)]
fn refine(p: &IntPoly, root: Isolated, bits: u32, budget: &mut Budget) -> Option<Isolated> {
    let Isolated::In(mut a, mut b) = root else {
        return Some(root);
    };
    let sa = p.sign_at(&a);
    loop {
        let k = a.k.max(b.k);
        let w = (&b.m << ((k - b.k) as usize)) - (&a.m << ((k - a.k) as usize));
        // width = w / 2^k
        if (w.bits() as i64) - (k as i64) <= -(bits as i64) {
            return Some(Isolated::In(a, b));
        }
        if budget.evaluations == 0 {
            return None;
        }
        budget.evaluations -= 1;
        let m = a.mid(&b);
        let sm = p.sign_at(&m);
        if sm == Sign::NoSign {
            return Some(Isolated::At(m));
        }
        if sm == sa {
            a = m;
        } else {
            b = m;
        }
    }
}

/// The sign of `p` just right of `x` (`p` not the zero polynomial): that of
/// its first derivative not vanishing at `x`.
fn sign_right_of(p: &IntPoly, x: &Dyadic) -> Sign {
    let mut d = p.clone();
    loop {
        let s = d.sign_at(x);
        if s != Sign::NoSign || d.degree() == 0 {
            return s;
        }
        d = d.derivative();
    }
}

/// The multiplicity of `x` as a root of `p` (0 when `p(x) != 0`).
fn multiplicity_at(p: &IntPoly, x: &Dyadic) -> usize {
    let mut d = p.clone();
    let mut k = 0;
    while !d.is_zero() && d.sign_at(x) == Sign::NoSign {
        d = d.derivative();
        k += 1;
    }
    k
}

fn flip(s: Sign) -> Sign {
    match s {
        Sign::Minus => Sign::Plus,
        Sign::Plus => Sign::Minus,
        Sign::NoSign => Sign::NoSign,
    }
}

/// `inf Re H(e^{j theta})` over the circle minus the poles on it, exactly.
#[derive(Clone, Debug, PartialEq)]
pub enum Infimum {
    /// `Re H` is unbounded below (near a pole on the circle).
    NegInfinity,
    /// The infimum, attained at `x = cos(theta)`: the exact value at a dyadic
    /// point within `2^-64` of a critical point (or at `x = +-1`), rounded
    /// to `f64`.
    Finite {
        /// The infimum.
        value: f64,
        /// Where it is attained, `x = cos(theta)`.
        x: f64,
    },
}

/// The infimum of `Re H = 2^exp R(x) / Q(x)` on `[-1, 1]` minus the zeros of
/// `Q` (`R`, `Q` of [`ExactTf::re_numerator`] and
/// [`ExactTf::re_denominator`], `Q >= 0` there), decided in big integers.
///
/// With `g = gcd(R, Q)`, `R1 = R / g` and `Q1 = Q / g` (coprime, scaled so
/// that `R1 / Q1 = R / Q` exactly, which also fills in the removable points
/// where `R = Q = 0`), the poles of `Re H` on the circle are
/// the roots of `Q1` in `[-1, 1]`; beside each, `Re H` tends to infinity
/// with the sign of `R1(x0) Q1(x)`: `-inf` on some side makes the infimum
/// `-inf`. Otherwise the infimum is attained at `x = +-1` or at a real root
/// of `W = (R1' Q1 - R1 Q1') / gcd(R1' Q1 - R1 Q1', Q1)` (the critical
/// points, the factor vanishing at multiple roots of `Q1` divided out):
/// those are isolated by a Sturm sequence and narrowed to `2^-64`, and
/// `Re H` is evaluated exactly there. `None` when `budget` runs out.
// (The design margins call it; the verdicts use `infimum_within`, and the
// tests check the two against each other.)
#[allow(dead_code)]
pub fn infimum(r: &IntPoly, q: &IntPoly, exp: i64, budget: &mut Budget) -> Option<Infimum> {
    if r.is_zero() {
        // Re H = 0 wherever it is defined.
        return Some(Infimum::Finite {
            value: 0.0,
            x: nonroot(q).to_f64(),
        });
    }
    let (r1, q1) = match structure(r, q, budget)? {
        Structure::NegInfinity => return Some(Infimum::NegInfinity),
        Structure::Bounded(a, b) => (a, b),
    };
    // Candidates: x = +-1 (unless poles) and the critical points.
    let mut best: Option<(f64, f64)> = None;
    let mut consider = |x: &Dyadic| {
        // -inf: a value below -f64::MAX (the coefficients near overflow).
        if let Some(v) = re_h_at(&r1, &q1, exp, x) {
            if v < f64::INFINITY && best.is_none_or(|(b, _)| v < b) {
                best = Some((v, x.to_f64()));
            }
        }
    };
    for x in [Dyadic::int(-1), Dyadic::int(1)] {
        consider(&x);
    }
    let w1 = r1.derivative().mul(&q1).sub(&r1.mul(&q1.derivative()));
    if !w1.is_zero() {
        let w2 = w1.div_exact(&w1.gcd(&q1));
        let ws = square_free(&w2);
        if ws.degree() > 0 {
            for root in isolate_roots(&ws, budget)? {
                match refine(&ws, root, 64, budget)? {
                    Isolated::At(x) => consider(&x),
                    Isolated::In(a, b) => {
                        consider(&a);
                        consider(&b);
                    }
                }
            }
        }
    }
    // No finite value found (only poles): cannot happen for a nonconstant
    // Q1 on an interval, but never guess.
    best.map(|(value, x)| Infimum::Finite { value, x })
}

/// The sign of `s` at the root of the square-free `g` isolated by `root`
/// (`NoSign` when `s` vanishes there); `None` when `budget` runs out.
fn sign_at_root(s: &IntPoly, g: &IntPoly, root: &Isolated, budget: &mut Budget) -> Option<Sign> {
    let (mut a, mut b) = match root {
        Isolated::At(x) => return Some(s.sign_at(x)),
        Isolated::In(a, b) => (a.clone(), b.clone()),
    };
    if s.is_zero() {
        return Some(Sign::NoSign);
    }
    // s(x0) = 0 iff x0 is a root of h = gcd(s, g), simple (g is square-free)
    // and the only one in (a, b): a sign change of h there.
    let h = s.gcd(g);
    if h.degree() > 0 && h.sign_at(&a) != h.sign_at(&b) {
        return Some(Sign::NoSign);
    }
    // Narrow (a, b) around the root of g until s has no root in [a, b].
    let ss = square_free(s);
    let sturm = (ss.degree() > 0).then(|| Sturm::new(&ss));
    let sg = g.sign_at(&a);
    loop {
        let sa = s.sign_at(&a);
        if sa != Sign::NoSign
            && sa == s.sign_at(&b)
            && sturm.as_ref().is_none_or(|t| t.count_open(&a, &b) == 0)
        {
            return Some(sa);
        }
        if budget.evaluations == 0 {
            return None;
        }
        budget.evaluations -= 1;
        let m = a.mid(&b);
        match g.sign_at(&m) {
            Sign::NoSign => return Some(s.sign_at(&m)),
            x if x == sg => a = m,
            _ => b = m,
        }
    }
}

/// Definition 1 decided exactly for an `H = N / D` whose `D` has roots on
/// the unit circle (`gcd(D, D*)` not constant): `H` is PR iff
///
/// 1. no pole is outside the circle and those on it are simple: with
///    `G = gcd(D, D*)` (the roots on the circle and the pairs `r, 1/r`) and
///    `E = D / G`, `E` is Schur, `G` is square-free, and every root of `G`
///    is on the circle: after `z -+ 1` are divided out, `G(z) = z^k g(x)`
///    (`x = (z + 1/z) / 2`, `G` palindromic) and `g` has `k` roots in
///    `(-1, 1)`;
/// 2. at each such pole `p`, `Res(H, p) / p = N(p) / (p D'(p))` is real
///    (else `Re H` is unbounded below beside it) and not negative: its sign
///    is that of `S(cos(arg p))`, `S(x) = Re[N(z) conj(z D'(z))]` on the
///    circle, an integer polynomial in `x` (zero: `N(p) = 0`, no pole);
/// 3. `Re H >= 0` wherever it is defined: `R / Q` reduced to `r~ / q~`
///    (`q~` of one sign `s` on `[-1, 1]`), `s r~ >= 0` there.
///
/// `None` when `budget` runs out (or `G` is not palindromic, which a gcd of
/// `D` and its reverse always is).
pub(crate) fn pr_with_circle_poles(tf: &ExactTf, budget: &mut Budget) -> Option<bool> {
    let d = tf.den.clone().primitive();
    let g0 = d.gcd(&d.reversed());
    if g0.degree() == 0 {
        return None;
    }
    if !schur(&d.div_exact(&g0)) {
        return Some(false);
    }
    if g0.gcd(&g0.derivative()).degree() > 0 {
        return Some(false);
    }
    // Divide out z - 1 and z + 1.
    let mut g = g0.clone();
    let mut ends = Vec::new();
    for (root, factor) in [(1i64, [-1i64, 1]), (-1, [1, 1])] {
        if g.sign_at(&Dyadic::int(root)) == Sign::NoSign {
            g = g.div_exact(&IntPoly::new(
                factor.iter().map(|&v| BigInt::from(v)).collect(),
            ));
            ends.push(Dyadic::int(root));
        }
    }
    let n = g.degree();
    let mut roots: Vec<Isolated> = ends.into_iter().map(Isolated::At).collect();
    let mut gx = IntPoly::new(Vec::new());
    if n > 0 {
        if n % 2 == 1 {
            return None;
        }
        let k = n / 2;
        let c = &g.0;
        let palindromic = (0..=n).all(|i| c[i] == c[n - i]);
        let anti = (0..=n).all(|i| c[i] == -&c[n - i]);
        if !palindromic && !anti {
            return None;
        }
        if anti {
            // Anti-palindromic of even degree vanishes at z = +-1, divided out.
            return None;
        }
        // z^-k G = c_k + sum_i c_(k+i) (z^i + z^-i) = c_k + sum 2 c_(k+i) T_i(x).
        let cheb: Vec<BigInt> = (0..=k)
            .map(|i| {
                if i == 0 {
                    c[k].clone()
                } else {
                    &c[k + i] << 1usize
                }
            })
            .collect();
        gx = chebyshev_to_power(&cheb).primitive();
        let inside = isolate_roots(&gx, budget)?;
        if inside.len() < k {
            // A pair r, 1/r off the circle: a pole outside.
            return Some(false);
        }
        roots.extend(inside);
    }
    // Residue signs: S(x) = sum n_i (k d_k) cos((i - k) theta).
    let e: Vec<BigInt> = tf
        .den
        .0
        .iter()
        .enumerate()
        .map(|(k, dk)| dk * BigInt::from(k))
        .collect();
    let s = chebyshev_to_power(&cross_cosine(&tf.num.0, &e));
    for root in &roots {
        let sign = match root {
            Isolated::At(x) => s.sign_at(x),
            _ => sign_at_root(&s, &gx, root, budget)?,
        };
        if sign == Sign::Minus {
            return Some(false);
        }
    }
    // Re H >= 0 wherever it is defined.
    let (r, q) = (tf.re_numerator(), tf.re_denominator());
    if r.is_zero() {
        return Some(true);
    }
    let (rt, qt) = match structure(&r, &q, budget)? {
        Structure::NegInfinity => return Some(false),
        Structure::Bounded(a, b) => (a, b),
    };
    let rt = if qt.sign_at(&nonroot(&qt)) == Sign::Minus {
        rt.neg()
    } else {
        rt
    };
    Some(!matches!(
        sign_on_unit_interval(&rt, budget)?,
        SignOnInterval::Negative { .. }
    ))
}

/// `c(x) -> c(x + 1)` in place (ascending coefficients): `n^2 / 2` additions.
fn taylor_shift_one(c: &mut [BigInt]) {
    let n = c.len();
    for i in 0..n.saturating_sub(1) {
        for j in (i..n - 1).rev() {
            let (lo, hi) = c.split_at_mut(j + 1);
            lo[j] += &hi[0];
        }
    }
}

/// Divides every coefficient by their common power of two (a positive
/// factor: no sign changes).
fn strip_twos(c: &mut [BigInt]) {
    let t = c
        .iter()
        .filter_map(|v| v.trailing_zeros())
        .min()
        .unwrap_or(0);
    if t > 0 {
        for v in c.iter_mut() {
            *v >>= t as usize;
        }
    }
}

/// Integer multiples (one positive factor for all) of the Bernstein
/// coefficients of `p` on `[-1, 1]`, degree `n = deg p`.
///
/// With `q(y) = p(2y - 1) = sum_j a_j y^j` and `q = sum_i b_i C(n, i) y^i
/// (1 - y)^(n - i)`, the coefficient of `t^(n - i)` in `(1 + t)^n q(1 / (1 +
/// t))`, which is `rev(a)(t + 1)`, is `C(n, i) b_i`; times `lcm_i C(n, i)`
/// every `b_i` is an integer.
fn bernstein_on_unit_interval(p: &IntPoly) -> Vec<BigInt> {
    let n = p.degree();
    // p(x - 1): negate the odd coefficients, shift by one, negate again.
    let mut a = p.0.clone();
    let negate_odd = |a: &mut [BigInt]| {
        for (i, v) in a.iter_mut().enumerate() {
            if i % 2 == 1 {
                *v = -std::mem::take(v);
            }
        }
    };
    negate_odd(&mut a);
    taylor_shift_one(&mut a);
    negate_odd(&mut a);
    // p(2y - 1): a_i 2^i.
    for (i, v) in a.iter_mut().enumerate() {
        *v <<= i;
    }
    a.reverse();
    taylor_shift_one(&mut a);
    let mut binom = vec![BigInt::one(); n + 1];
    for i in 1..=n {
        binom[i] = &binom[i - 1] * BigInt::from(n + 1 - i) / BigInt::from(i);
    }
    let l = binom.iter().fold(BigInt::one(), |acc, c| acc.lcm(c));
    let mut b: Vec<BigInt> = (0..=n).map(|i| &a[n - i] * (&l / &binom[i])).collect();
    strip_twos(&mut b);
    b
}

/// Whether a polynomial is positive on `[-1, 1]`.
#[derive(Clone, Debug, PartialEq)]
pub enum Positivity {
    /// Positive at every point of `[-1, 1]`.
    Positive,
    /// Zero or negative at this dyadic point of `[-1, 1]`.
    NotAt(Dyadic),
}

/// Decides `p > 0` on `[-1, 1]` exactly by Bernstein subdivision (the
/// Descartes / Vincent–Collins–Akritas bisection in the Bernstein basis):
/// on an interval where every Bernstein coefficient is positive, so is `p`
/// (a convex combination); otherwise the interval is halved by de
/// Casteljau's scheme (in integers: each half's coefficients times `2^n`),
/// and `p` at the midpoint, which that scheme gives, is checked. Every
/// interval end is a point where `p > 0` was verified. A positive `p`
/// whose nearest complex roots are `delta` from `[-1, 1]` needs intervals
/// of about that width near them (Obreshkoff's lens), so about
/// `log2(1 / delta)` levels per cluster, each `O(n^2)` additions.
///
/// `None` when `budget` (one evaluation per subdivision) or `deadline`
/// runs out.
pub fn positive_on_unit_interval(
    p: &IntPoly,
    budget: &mut Budget,
    deadline: Option<Instant>,
) -> Option<Positivity> {
    let (lo, hi) = (Dyadic::int(-1), Dyadic::int(1));
    for x in [&lo, &hi] {
        if p.sign_at(x) != Sign::Plus {
            return Some(Positivity::NotAt(x.clone()));
        }
    }
    let n = p.degree();
    if n == 0 {
        return Some(Positivity::Positive);
    }
    let mut stack = vec![(bernstein_on_unit_interval(p), lo, hi)];
    let mut work: Vec<BigInt> = Vec::with_capacity(n + 1);
    while let Some((b, a, c)) = stack.pop() {
        if b.iter().all(|v| !v.is_negative()) {
            // b_0, b_n > 0 (p > 0 at both ends): p > 0 on [a, c].
            continue;
        }
        if budget.evaluations == 0 || deadline.is_some_and(|d| Instant::now() >= d) {
            return None;
        }
        budget.evaluations -= 1;
        // de Casteljau at 1/2 with sums: level k holds 2^k times the
        // averages; the halves' coefficients are scaled to 2^n.
        work.clear();
        work.extend(b.iter().cloned());
        let mut left = vec![BigInt::zero(); n + 1];
        let mut right = vec![BigInt::zero(); n + 1];
        for k in 0..=n {
            left[k] = &work[0] << (n - k);
            right[n - k] = &work[n - k] << (n - k);
            for i in 0..n - k {
                let (l, h) = work.split_at_mut(i + 1);
                l[i] += &h[0];
            }
        }
        let m = a.mid(&c);
        if !work[0].is_positive() {
            return Some(Positivity::NotAt(m));
        }
        strip_twos(&mut left);
        strip_twos(&mut right);
        stack.push((right, m.clone(), c));
        stack.push((left, a, m));
    }
    Some(Positivity::Positive)
}

/// `min_re` proven to a stated accuracy, or why not.
#[derive(Clone, Debug, PartialEq)]
pub enum Within {
    /// The infimum: `NegInfinity`, or `Finite { value, x }` with `value`
    /// within `max(rel |value|, floor)` of it (proven) and the exact `Re H`
    /// at `x` rounded to `value`.
    Proven(Infimum),
    /// Not proven within the limits: `best` is the least value `Re H` was
    /// found to take (an upper bound of the infimum), if any.
    Unproven {
        /// `(value, x)`: the least value found and where.
        best: Option<(f64, f64)>,
        /// Why the bound was not proven.
        reason: String,
    },
}

/// What [`infimum_within`] may spend and must reach.
#[derive(Clone, Copy, Debug)]
pub struct Accuracy {
    /// Relative accuracy of the reported value.
    pub rel: f64,
    /// Absolute accuracy where `rel |value|` is smaller (`min_re` near 0).
    pub floor: f64,
    /// Wall-clock limit.
    pub deadline: Option<Instant>,
}

/// `(r~, q~)` with `r / q = r~ / q~` and no common factor vanishing on
/// `[-1, 1]`; `NegInfinity` when `r / q` tends to `-inf` beside a pole.
enum Structure {
    NegInfinity,
    Bounded(IntPoly, IntPoly),
}

/// The poles of `r / q` on `[-1, 1]` and whether it is bounded below there
/// (see [`infimum`]); for a bounded one, the reduced pair scaled so that
/// `r / q = r~ / q~` exactly: with `g = gcd(r, q)`, `r1 = c_r r / g`,
/// `q1 = c_q q / g`, `r / q = (r1 lead(r) lead(q1)) / (q1 lead(q) lead(r1))`.
fn structure(r: &IntPoly, q: &IntPoly, budget: &mut Budget) -> Option<Structure> {
    let one = Dyadic::int(1);
    let minus_one = Dyadic::int(-1);
    let g = r.gcd(q);
    let (r1, q1) = (r.div_exact(&g), q.div_exact(&g));
    let poles = if q1.degree() == 0 {
        Vec::new()
    } else {
        isolate_roots(&square_free(&q1), budget)?
    };
    let r1s = square_free(&r1);
    let r1_sturm = (r1s.degree() > 0).then(|| Sturm::new(&r1s));
    for pole in poles {
        let (sr, left, right, at) = match pole {
            Isolated::At(x0) => {
                let right = sign_right_of(&q1, &x0);
                let k = multiplicity_at(&q1, &x0);
                let left = if k % 2 == 1 { flip(right) } else { right };
                (r1.sign_at(&x0), left, right, x0)
            }
            Isolated::In(a0, b0) => {
                // Narrow until R1 has no root in [a, b]: its sign there is
                // its (nonzero) sign at the pole.
                let (mut a, mut b) = (a0, b0);
                let qs = square_free(&q1);
                loop {
                    let clear = r1.sign_at(&a) != Sign::NoSign
                        && r1.sign_at(&a) == r1.sign_at(&b)
                        && r1_sturm.as_ref().is_none_or(|s| s.count_open(&a, &b) == 0);
                    if clear {
                        break;
                    }
                    if budget.evaluations == 0 {
                        return None;
                    }
                    budget.evaluations -= 1;
                    let m = a.mid(&b);
                    match qs.sign_at(&m) {
                        Sign::NoSign => {
                            a = m.clone();
                            b = m;
                            break;
                        }
                        s if s == qs.sign_at(&a) => a = m,
                        _ => b = m,
                    }
                }
                if a == b {
                    let right = sign_right_of(&q1, &a);
                    let k = multiplicity_at(&q1, &a);
                    let left = if k % 2 == 1 { flip(right) } else { right };
                    (r1.sign_at(&a), left, right, a)
                } else {
                    let m = a.mid(&b);
                    (r1.sign_at(&a), q1.sign_at(&a), q1.sign_at(&b), m)
                }
            }
        };
        let has_left = dy_lt(&minus_one, &at);
        let has_right = dy_lt(&at, &one);
        let down = |s: Sign| s != Sign::NoSign && sr != Sign::NoSign && s != sr;
        if (has_left && down(left)) || (has_right && down(right)) {
            return Some(Structure::NegInfinity);
        }
    }
    let cr = r.lead() * q1.lead();
    let cq = q.lead() * r1.lead();
    let scale = |p: &IntPoly, c: &BigInt| IntPoly::new(p.0.iter().map(|v| v * c).collect());
    Some(Structure::Bounded(scale(&r1, &cr), scale(&q1, &cq)))
}

/// A point of `[-1, 1]` where `p` (not zero) does not vanish.
fn nonroot(p: &IntPoly) -> Dyadic {
    let mut k = 0u32;
    loop {
        // 0, then the odd multiples of 2^-k: more than deg p points in all.
        for i in 0..(1i64 << k.min(20)) {
            let x = if k == 0 {
                Dyadic::int(0)
            } else {
                Dyadic {
                    m: BigInt::from(2 * i + 1 - (1i64 << k)),
                    k,
                }
            };
            if p.sign_at(&x) != Sign::NoSign {
                return x;
            }
        }
        k += 1;
    }
}

/// The infimum of `Re H = 2^exp r(x) / q(x)` on `[-1, 1]` minus the poles,
/// proven to `acc` (any degree; the limits are `budget` and the deadline).
///
/// An upper bound `U` is a value `Re H` takes: Newton's method on exact
/// values ([`minimise`]) from `seeds`. With `L = U - max(rel |U|, floor)`
/// the claim `Re H > L` everywhere is the positivity on `[-1, 1]` of the
/// integer polynomial `s (2^exp r~ - L q~)` (`r~ / q~ = r / q` reduced,
/// `s` the constant sign of `q~` there: an odd root of `q~` inside would
/// make `Re H` unbounded below), decided by [`positive_on_unit_interval`].
/// Where it fails, the point it returns has `Re H <= L`: Newton's method
/// from there lowers `U`, and the test is repeated. So the value returned
/// is within the accuracy of the infimum whatever the seeds missed.
/// `no_poles`: the caller knows `q > 0` on `[-1, 1]` (a Schur `D`).
pub fn infimum_within(
    r: &IntPoly,
    q: &IntPoly,
    exp: i64,
    seeds: &[f64],
    no_poles: bool,
    acc: Accuracy,
    budget: &mut Budget,
) -> Within {
    let out_of = |best: Option<(f64, f64)>| Within::Unproven {
        best,
        reason: "the proof of min Re H's accuracy ran out of time".into(),
    };
    if r.is_zero() {
        let x = nonroot(q);
        return Within::Proven(Infimum::Finite {
            value: 0.0,
            x: x.to_f64(),
        });
    }
    // Q > 0 on [-1, 1] (no pole on the circle): Q itself, no reduction.
    let no_poles = no_poles
        || positive_on_unit_interval(q, budget, acc.deadline) == Some(Positivity::Positive);
    let (rt, qt) = if no_poles {
        (r.clone(), q.clone())
    } else {
        match structure(r, q, budget) {
            None => return out_of(None),
            Some(Structure::NegInfinity) => return Within::Proven(Infimum::NegInfinity),
            Some(Structure::Bounded(a, b)) => (a, b),
        }
    };
    let sigma = qt.sign_at(&nonroot(&qt));
    let mut all: Vec<f64> = seeds.to_vec();
    all.extend([-1.0, 1.0, 0.0]);
    let (mut u, mut xu) = minimise(&rt, &qt, exp, &all);
    for _ in 0..64 {
        if !u.is_finite() {
            return out_of(None);
        }
        let tol = (acc.rel * u.abs()).max(acc.floor);
        let l = u - tol;
        if !l.is_finite() || !(l < u) {
            return out_of(Some((u, xu)));
        }
        // s (2^exp r~ - L q~), both sides times 2^-min(exp, e_L).
        let (lm, le) = f64_parts(l);
        let e0 = exp.min(le);
        let a = IntPoly::new(rt.0.iter().map(|v| v << ((exp - e0) as usize)).collect());
        let b = IntPoly::new(
            qt.0.iter()
                .map(|v| (v * &lm) << ((le - e0) as usize))
                .collect(),
        );
        let mut p = a.sub(&b);
        if sigma == Sign::Minus {
            p = p.neg();
        }
        match positive_on_unit_interval(&p, budget, acc.deadline) {
            None => return out_of(Some((u, xu))),
            Some(Positivity::Positive) => {
                return Within::Proven(Infimum::Finite { value: u, x: xu });
            }
            Some(Positivity::NotAt(w)) => {
                // Re H(w) <= L < U: a lower value; Newton's method from it.
                let vw = re_h_at(&rt, &qt, exp, &w).unwrap_or(f64::INFINITY);
                let (mut nu, mut nx) = minimise(&rt, &qt, exp, &[w.to_f64(), xu]);
                if vw < nu {
                    (nu, nx) = (vw, w.to_f64());
                }
                if !(nu < u) {
                    return out_of(Some((u, xu)));
                }
                (u, xu) = (nu, nx);
            }
        }
    }
    out_of(Some((u, xu)))
}
