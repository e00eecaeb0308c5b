//! An exact checker written for the tests, apart from the library's exact
//! path: rational arithmetic (`BigRational`, no integer tricks), the Jury
//! table with its reflection coefficients for Schur, and a Sturm count of
//! `R(x)` itself (no square-free part: the callers skip the rare case of a
//! repeated root) for the sign of `Re H` on the circle.

use num_bigint::BigInt;
use num_rational::BigRational;
use num_traits::{One, Signed, Zero};

pub type Q = BigRational;

/// The exact value of a finite `f64`.
pub fn q(x: f64) -> Q {
    Q::from_float(x).expect("finite")
}

/// Ascending rational coefficients from descending `f64` ones.
pub fn asc(desc: &[f64]) -> Vec<Q> {
    desc.iter().rev().map(|&c| q(c)).collect()
}

fn trim(mut p: Vec<Q>) -> Vec<Q> {
    while p.last().is_some_and(|c| c.is_zero()) {
        p.pop();
    }
    p
}

/// Schur stability (all roots in `|z| < 1`) of ascending coefficients:
/// `k = a_0 / a_n`, `p_(n-1)(z) = (p(z) - k p*(z)) / z`, Schur iff every
/// `|k| < 1`.
pub fn schur(asc: &[Q]) -> bool {
    let mut a = trim(asc.to_vec());
    assert!(!a.is_empty());
    while a.len() > 1 {
        let n = a.len() - 1;
        let k = &a[0] / &a[n];
        if k.abs() >= Q::one() {
            return false;
        }
        // p - k p*: coefficient i is a_i - k a_(n-i); coefficient 0 vanishes.
        let b: Vec<Q> = (1..=n).map(|i| &a[i] - &k * &a[n - i]).collect();
        a = trim(b);
    }
    true
}

/// `R(x)` (ascending powers of `x = cos theta`) with `Re N/D = R / |D|^2`.
pub fn re_numerator(num: &[Q], den: &[Q]) -> Vec<Q> {
    // Re[N(z) D(1/z)] = sum_{i,k} n_i d_k cos((i - k) theta).
    let len = num.len().max(den.len());
    let mut c = vec![Q::zero(); len];
    for (i, ni) in num.iter().enumerate() {
        for (k, dk) in den.iter().enumerate() {
            c[i.abs_diff(k)] += ni * dk;
        }
    }
    // cos(m theta) = T_m(x).
    let mut out = vec![Q::zero(); len];
    let mut t0 = vec![Q::one()];
    let mut t1 = vec![Q::zero(), Q::one()];
    for (m, cm) in c.iter().enumerate() {
        let t = if m == 0 {
            t0.clone()
        } else if m == 1 {
            t1.clone()
        } else {
            let mut t2 = vec![Q::zero(); m + 1];
            for (i, v) in t1.iter().enumerate() {
                t2[i + 1] += v * Q::from(BigInt::from(2));
            }
            for (i, v) in t0.iter().enumerate() {
                t2[i] -= v;
            }
            t0 = std::mem::replace(&mut t1, t2);
            t1.clone()
        };
        for (i, v) in t.iter().enumerate() {
            out[i] += cm * v;
        }
    }
    trim(out)
}

pub fn eval(p: &[Q], x: &Q) -> Q {
    let mut acc = Q::zero();
    for c in p.iter().rev() {
        acc = acc * x + c;
    }
    acc
}

fn rem(a: &[Q], b: &[Q]) -> Vec<Q> {
    let mut r = a.to_vec();
    let (db, lb) = (b.len() - 1, b[b.len() - 1].clone());
    while r.len() > db && !r.is_empty() {
        let shift = r.len() - 1 - db;
        let f = &r[r.len() - 1] / &lb;
        for (j, bj) in b.iter().enumerate() {
            r[j + shift] -= &f * bj;
        }
        r.pop();
        r = trim(r);
    }
    r
}

fn derivative(p: &[Q]) -> Vec<Q> {
    p.iter()
        .enumerate()
        .skip(1)
        .map(|(i, c)| c * Q::from(BigInt::from(i)))
        .collect()
}

/// Distinct real roots of `p` in `(a, b]` by Sturm's theorem, or `None`
/// when `p` has a repeated root (its Sturm chain ends in a non-constant).
pub fn sturm_count(p: &[Q], a: &Q, b: &Q) -> Option<usize> {
    let p = trim(p.to_vec());
    if p.len() <= 1 {
        return Some(0);
    }
    let mut chain = vec![p.clone(), derivative(&p)];
    loop {
        let n = chain.len();
        let r = rem(&chain[n - 2], &chain[n - 1]);
        if r.is_empty() {
            break;
        }
        // -rem, divided by |its leading coefficient| (a positive factor:
        // signs kept, coefficient growth tamed).
        let lead = r[r.len() - 1].abs();
        chain.push(r.into_iter().map(|c| -c / &lead).collect());
    }
    if chain.last().unwrap().len() > 1 {
        return None;
    }
    let var = |x: &Q| {
        let signs: Vec<bool> = chain
            .iter()
            .map(|c| eval(c, x))
            .filter(|v| !v.is_zero())
            .map(|v| v.is_positive())
            .collect();
        signs.windows(2).filter(|w| w[0] != w[1]).count()
    };
    Some(var(a) - var(b))
}

/// The exact truth for `H = N/D` (descending `f64` coefficients) with no
/// root of `R` at `x = +-1`: `(stable, PR, SPR)`, or `None` when `R` has a
/// repeated root or a root at an end (the checker does not decide those).
pub fn truth(num: &[f64], den: &[f64]) -> Option<(bool, bool, bool)> {
    let (n, d) = (asc(num), asc(den));
    let stable = schur(&d);
    if !stable {
        return Some((false, false, false));
    }
    let r = re_numerator(&n, &d);
    let one = Q::one();
    if r.is_empty() || eval(&r, &one).is_zero() || eval(&r, &-one.clone()).is_zero() {
        return None;
    }
    let roots = sturm_count(&r, &-one.clone(), &one)?;
    // Simple roots only: any root inside is a sign change.
    let positive = roots == 0 && eval(&r, &one).is_positive();
    Some((true, positive, positive))
}
