//! `min_re` is the true infimum of `Re H` on the circle minus the poles
//! (issue 11, item 3 and "What to build"): finite wherever `Re H` is
//! bounded below, to `1e-10` relative, and `null` only where it is `-inf`,
//! with simple and double poles on the circle.
//!
//! The systems are built as sums whose behaviour on the circle is known
//! from the maths: `A = N_s / D_s` stable, plus lossless terms (`Re = 0` on
//! the circle, any sign), plus `-e L^2` with `L` lossless (`Re = e |L|^2 >= 0`:
//! a double pole, bounded below for `e > 0`, unbounded for `e < 0`), plus
//! `g / (z^2 - 2 cos(phi) z + 1)` (a residue with `Res / p` not real:
//! unbounded below). Every coefficient is a small dyadic, so the `f64`
//! polynomials are exactly the sum. The test evaluates each term apart
//! (complex arithmetic, no common denominator) and samples densely.

use super::common::{Rng, golden_min};
use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, analyse};
use num_complex::Complex64;
use std::f64::consts::PI;

type Cx = Complex64;

/// Ascending-power polynomial product.
fn conv(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            c[i + j] += x * y;
        }
    }
    c
}

fn add(a: &[f64], b: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; a.len().max(b.len())];
    for (i, x) in a.iter().enumerate() {
        c[i] += x;
    }
    for (i, x) in b.iter().enumerate() {
        c[i] += x;
    }
    c
}

fn scale(a: &[f64], s: f64) -> Vec<f64> {
    a.iter().map(|x| x * s).collect()
}

fn eval(a: &[f64], z: Cx) -> Cx {
    a.iter().rev().fold(Cx::new(0.0, 0.0), |acc, c| acc * z + c)
}

/// A factor with roots exactly on the circle (ascending) and the lossless
/// `L = P / B` with the same poles (`Re L = 0` on the circle).
#[derive(Clone, Copy)]
struct UnitFactor {
    b: &'static [f64],
    p: &'static [f64],
    /// A pole angle in `[0, pi]`.
    angle: f64,
    /// Complex pair (the imaginary-residue term applies).
    pair: bool,
}

const FACTORS: [UnitFactor; 5] = [
    // z - 1, L = (z + 1) / (z - 1)
    UnitFactor {
        b: &[-1.0, 1.0],
        p: &[1.0, 1.0],
        angle: 0.0,
        pair: false,
    },
    // z + 1, L = (z - 1) / (z + 1)
    UnitFactor {
        b: &[1.0, 1.0],
        p: &[-1.0, 1.0],
        angle: PI,
        pair: false,
    },
    // z^2 + 1, L = (z^2 - 1) / (z^2 + 1)
    UnitFactor {
        b: &[1.0, 0.0, 1.0],
        p: &[-1.0, 0.0, 1.0],
        angle: PI / 2.0,
        pair: true,
    },
    // z^2 - z + 1 (angle pi/3)
    UnitFactor {
        b: &[1.0, -1.0, 1.0],
        p: &[-1.0, 0.0, 1.0],
        angle: PI / 3.0,
        pair: true,
    },
    // z^2 + z + 1 (angle 2 pi/3)
    UnitFactor {
        b: &[1.0, 1.0, 1.0],
        p: &[-1.0, 0.0, 1.0],
        angle: 2.0 * PI / 3.0,
        pair: true,
    },
];

/// One pole location on the circle and its terms `c L - e L^2 + g / B`.
#[derive(Clone, Copy)]
struct Term {
    f: UnitFactor,
    c: f64,
    e: f64,
    g: f64,
}

struct Built {
    num: Vec<f64>,
    den: Vec<f64>,
    /// `A`'s numerator and denominator, and the terms (the test's own evaluation).
    ns: Vec<f64>,
    ds: Vec<f64>,
    terms: Vec<Term>,
    /// Known from the construction: `Re H` unbounded below.
    unbounded: bool,
}

impl Built {
    /// `Re H(e^{j theta})`, each term on its own: `Re(c L) = 0` on the
    /// circle (dropped), `Re(-e L^2) = e |L|^2` (`L` is imaginary there),
    /// and `B` in a form without cancellation beside its roots.
    fn re(&self, theta: f64) -> f64 {
        let z = Cx::from_polar(1.0, theta);
        let mut v = (eval(&self.ns, z) / eval(&self.ds, z)).re;
        for t in &self.terms {
            let bz = accurate_b(&t.f, theta);
            let l2 = eval(t.f.p, z).norm_sqr() / bz.norm_sqr();
            v += t.e * l2 + (Cx::new(t.g, 0.0) / bz).re;
        }
        v
    }

    fn pole_angles(&self) -> Vec<f64> {
        self.terms.iter().map(|t| t.f.angle).collect()
    }
}

/// `B(e^{j theta})` without cancellation: `z - 1 = e^{j theta/2} 2j sin(theta/2)`,
/// `z + 1 = e^{j theta/2} 2 cos(theta/2)`, and `z^2 - 2 cos(phi) z + 1 =
/// z (2 cos(theta) - 2 cos(phi)) = -4 z sin((theta + phi)/2) sin((theta - phi)/2)`.
fn accurate_b(f: &UnitFactor, theta: f64) -> Cx {
    let half = Cx::from_polar(1.0, theta / 2.0);
    if !f.pair {
        return if f.angle == 0.0 {
            half * Cx::new(0.0, 2.0 * (theta / 2.0).sin())
        } else {
            half * 2.0 * (theta / 2.0).cos()
        };
    }
    let phi = f.angle;
    Cx::from_polar(1.0, theta) * (-4.0 * ((theta + phi) / 2.0).sin() * ((theta - phi) / 2.0).sin())
}

fn dyadic(rng: &mut Rng, lo: i64, hi: i64, denom: f64) -> f64 {
    (lo + rng.int(0, (hi - lo) as usize) as i64) as f64 / denom
}

fn build(rng: &mut Rng) -> Built {
    // A = N_s / D_s, D_s with roots k/8 and stable pairs z^2 + b z + c.
    let mut ds = vec![1.0];
    let ns_deg = rng.int(0, 3);
    for _ in 0..rng.int(0, 2) {
        if rng.coin(0.5) {
            ds = conv(&ds, &[-dyadic(rng, -7, 7, 8.0), 1.0]);
        } else {
            let c = dyadic(rng, 0, 7, 8.0);
            let b = dyadic(rng, -7, 7, 8.0) * (1.0 + c) / 1.0;
            let b = (b * 8.0).trunc() / 8.0;
            ds = conv(&ds, &[c, b, 1.0]);
        }
    }
    let ns: Vec<f64> = (0..=ns_deg.min(ds.len() - 1))
        .map(|_| dyadic(rng, -32, 32, 16.0))
        .collect();
    let mut terms = Vec::new();
    let mut used = [false; 5];
    for _ in 0..rng.int(1, 2) {
        let k = rng.int(0, 4);
        if used[k] {
            continue;
        }
        used[k] = true;
        let f = FACTORS[k];
        let c = dyadic(rng, -16, 16, 8.0);
        let e = if rng.coin(0.4) {
            let e = dyadic(rng, 1, 8, 8.0);
            if rng.coin(0.25) { -e } else { e }
        } else {
            0.0
        };
        let g = if f.pair && rng.coin(0.3) {
            dyadic(rng, 1, 8, 8.0) * rng.sign()
        } else {
            0.0
        };
        terms.push(Term { f, c, e, g });
    }
    // Common denominator D = D_s prod B^(1 or 2); N = sum of term * D.
    let mut den = ds.clone();
    let mut parts: Vec<Vec<f64>> = Vec::new();
    for t in &terms {
        den = conv(&den, t.f.b);
        if t.e != 0.0 {
            den = conv(&den, t.f.b);
        }
    }
    // Each piece's numerator over D: piece * D.
    let others = |skip: Option<usize>, twice_self: bool| -> Vec<f64> {
        let mut p = ds.clone();
        for (i, t) in terms.iter().enumerate() {
            let mult = if Some(i) == skip {
                usize::from(t.e != 0.0 && twice_self)
            } else if t.e != 0.0 {
                2
            } else {
                1
            };
            for _ in 0..mult {
                p = conv(&p, t.f.b);
            }
        }
        p
    };
    // A: N_s times all the B's.
    let mut all_b = vec![1.0];
    for t in &terms {
        all_b = conv(&all_b, t.f.b);
        if t.e != 0.0 {
            all_b = conv(&all_b, t.f.b);
        }
    }
    parts.push(conv(&ns, &all_b));
    for (i, t) in terms.iter().enumerate() {
        // c P / B and g / B: over D, times D_s prod_{j != i} B_j^mult and B_i^(mult - 1).
        let rest = others(Some(i), true);
        parts.push(conv(&scale(t.f.p, t.c), &rest));
        parts.push(scale(&rest, t.g));
        if t.e != 0.0 {
            // -e P^2 / B^2 over D: times D_s prod_{j != i} B_j^mult.
            let rest2 = others(Some(i), false);
            parts.push(conv(&scale(&conv(t.f.p, t.f.p), -t.e), &rest2));
        }
    }
    let mut num = vec![0.0];
    for p in &parts {
        num = add(&num, p);
    }
    num.truncate(den.len());
    // g / (z^2 - 2 cos(phi) z + 1) has Res / p = -j g e^{-j phi} / (2 sin phi),
    // not real unless phi = pi/2 (where Re = g/2 on the circle): unbounded
    // beside the pole unless a double-pole term dominates.
    let unbounded = terms
        .iter()
        .any(|t| t.e < 0.0 || (t.e == 0.0 && t.g != 0.0 && t.f.angle != PI / 2.0));
    Built {
        num,
        den,
        ns,
        ds,
        terms,
        unbounded,
    }
}

/// Dense minimum of `Re H` over `(0, pi)`, away from the poles (where it
/// tends to `+inf` for the bounded systems), refined by golden section.
fn dense_min(b: &Built) -> (f64, f64) {
    let poles = b.pole_angles();
    let n = 20_000;
    let mut samples: Vec<(f64, f64)> = Vec::with_capacity(n + 1);
    for i in 0..=n {
        let t = PI * i as f64 / n as f64;
        if poles.iter().any(|p| (t - p).abs() < 1e-9) {
            continue;
        }
        samples.push((t, b.re(t)));
    }
    let mut best = samples
        .iter()
        .copied()
        .fold((0.0, f64::INFINITY), |a, s| if s.1 < a.1 { s } else { a });
    // Refine around the best few local minima.
    let mut locals: Vec<(f64, f64)> = (1..samples.len() - 1)
        .filter(|&i| samples[i].1 <= samples[i - 1].1 && samples[i].1 <= samples[i + 1].1)
        .map(|i| samples[i])
        .collect();
    locals.push(samples[0]);
    locals.push(samples[samples.len() - 1]);
    locals.sort_by(|a, b| a.1.total_cmp(&b.1));
    for &(t, _) in locals.iter().take(6) {
        let step = PI / n as f64;
        let (lo, hi) = ((t - step).max(0.0), (t + step).min(PI));
        let (tt, v) = golden_min(|x| b.re(x), lo, hi);
        if v < best.1 {
            best = (tt, v);
        }
    }
    best
}

/// Issue 11 item 3: with a double pole on the circle, `min_re` was about
/// `-2e16` (or `null`) where `Re H` is bounded below. `H = 0.75 - 1/(z-1)^2`
/// has `Re H = 0.75 + cos(theta) / (2 (1 - cos(theta)))`, least at
/// `theta = pi`: `0.5`.
#[test]
fn double_pole_on_the_circle_has_a_finite_min_re() {
    let h = TransferFunction::new(&[0.75, -1.5, -0.25], &[1.0, -2.0, 1.0]).unwrap();
    let v = analyse(&h, &SprSettings::default()).unwrap();
    assert!(!v.positive_real && !v.strictly_positive_real);
    let m = v.min_re.expect("Re H is bounded below: min_re is finite");
    assert!((m - 0.5).abs() <= 1e-10 * 0.5, "{m}");
    let t = v.theta_at_min.unwrap();
    assert!((t - PI).abs() < 1e-6, "{t}");
    // The error model's own case: gains (1, -2) put a double root at z = 1;
    // Re G = 1 + cos/(2 (1 - cos)) >= 0.75, at theta = pi.
    let g = dtfel::gains::ErrorModel::new(&[1.0, -2.0]).unwrap();
    let v = analyse(&g.transfer_function(0.0), &SprSettings::default()).unwrap();
    let m = v.min_re.expect("bounded below");
    assert!((m - 0.75).abs() <= 1e-10 * 0.75, "{m}");
}

/// Simple poles on the circle with `Res / p` real make `Re H` bounded
/// whatever the residue's sign: `min_re` was `null` for a negative residue.
/// `+-(z + 1)/(z - 1)` has `Re H = 0` exactly on the circle.
#[test]
fn simple_pole_with_negative_residue_has_min_re_zero() {
    for (s, pr) in [(1.0, true), (-1.0, false)] {
        let h = TransferFunction::new(&[s, s], &[1.0, -1.0]).unwrap();
        let v = analyse(&h, &SprSettings::default()).unwrap();
        assert_eq!(v.positive_real, pr, "sign {s}");
        assert_eq!(v.min_re, Some(0.0), "sign {s}: {:?}", v.min_re);
    }
    // z / (z^2 + 1): Re H = 1 / (2 cos(theta)), unbounded below at pi/2+.
    let h = TransferFunction::new(&[1.0, 0.0], &[1.0, 0.0, 1.0]).unwrap();
    let v = analyse(&h, &SprSettings::default()).unwrap();
    assert_eq!(v.min_re, None);
    assert!(!v.positive_real);
    assert!(v.certified.is_proven());
}

/// The property: on random systems with simple and double poles exactly on
/// the circle, `min_re` is `null` exactly when the construction makes `Re H`
/// unbounded below, and otherwise a value `Re H` takes at `theta_at_min`
/// (checked by the test's own evaluation) that no dense sample undercuts by
/// more than `1e-10` relative.
#[test]
fn min_re_is_the_infimum_with_poles_on_the_circle() {
    let mut rng = Rng::new(113);
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let (mut finite, mut infinite) = (0, 0);
    for case in 0..300 {
        let b = build(&mut rng);
        let desc = |v: &[f64]| v.iter().rev().copied().collect::<Vec<_>>();
        let (num, den) = (desc(&b.num), desc(&b.den));
        let Ok(h) = TransferFunction::new(&num, &den) else {
            continue;
        };
        let v = analyse(&h, &settings).unwrap();
        let what = format!("case {case}: num {num:?} den {den:?}");
        if b.unbounded {
            assert_eq!(v.min_re, None, "{what}: Re H is unbounded below");
            assert!(!v.positive_real, "{what}");
            infinite += 1;
            continue;
        }
        let m = v
            .min_re
            .unwrap_or_else(|| panic!("{what}: bounded below, min_re null"));
        let t = v.theta_at_min.unwrap();
        let (dt, dv) = dense_min(&b);
        let scale = dv.abs().max(1e-300);
        // At a pole on the circle beside which Re H has a finite limit (a
        // removable point of Re H), the infimum is that limit.
        let at = if b.re(t).is_finite() {
            b.re(t)
        } else {
            [t - 1e-12, t + 1e-12]
                .iter()
                .filter(|x| (0.0..=PI).contains(*x))
                .map(|&x| b.re(x))
                .fold(f64::INFINITY, f64::min)
        };
        assert!(
            (at - m).abs() <= 1e-10 * m.abs().max(1.0) * 10.0,
            "{what}: min_re {m} but Re H({t}) = {at}"
        );
        assert!(
            m <= dv + 1e-10 * scale + 1e-13,
            "{what}: min_re {m} above the dense minimum {dv} at {dt}"
        );
        if v.positive_real {
            assert!(m >= -v.tolerance, "{what}");
        }
        finite += 1;
    }
    assert!(
        finite >= 80 && infinite >= 40,
        "finite {finite}, infinite {infinite}"
    );
}

// ---------- min_re to 1e-10 relative at high degree ----------

/// `Re H` at `theta`, exactly, on its own route (not the library's `R / Q`
/// in `cos theta`): the point `z = ((1 - t^2) + 2 t j) / (1 + t^2)`, with
/// `t = tan(theta / 2)` the `f64` it rounds to, is exactly on the circle and
/// rational, so `N(z)`, `D(z)` are Gaussian rationals and
/// `Re H = Re(N conj(D)) / |D|^2` is exact (rounded once, to `f64`).
struct CircleEval {
    num: Vec<num_bigint::BigInt>,
    den: Vec<num_bigint::BigInt>,
}

impl CircleEval {
    /// From descending `f64` coefficients, both times one power of two.
    fn new(num: &[f64], den: &[f64]) -> Self {
        use super::exact_check::{Q, asc};
        let (n, d) = (asc(num), asc(den));
        let big = n.iter().chain(&d).map(|c| c.denom().clone()).max().unwrap();
        let int = |v: &[Q]| {
            v.iter()
                .map(|c| (c * Q::from(big.clone())).to_integer())
                .collect::<Vec<_>>()
        };
        CircleEval {
            num: int(&n),
            den: int(&d),
        }
    }

    fn re(&self, theta: f64) -> f64 {
        use num_bigint::BigInt;
        use num_traits::{One, ToPrimitive, Zero};
        // z = (a + b j) / c.
        let (a, b, c) = if theta >= PI {
            (BigInt::from(-1), BigInt::zero(), BigInt::one())
        } else {
            let t = super::exact_check::q((theta / 2.0).tan());
            let (m, k) = (t.numer().clone(), t.denom().clone());
            (
                &k * &k - &m * &m,
                BigInt::from(2) * &m * &k,
                &k * &k + &m * &m,
            )
        };
        let n = self.num.len().max(self.den.len()) - 1;
        let mut pw = vec![BigInt::one()];
        for i in 1..=n {
            let next = &pw[i - 1] * &c;
            pw.push(next);
        }
        // c^n p(z) = sum_i p_i (a + b j)^i c^(n - i), by Horner.
        let horner = |p: &[BigInt]| {
            let (mut re, mut im) = (BigInt::zero(), BigInt::zero());
            for i in (0..=n).rev() {
                let (r2, i2) = (&re * &a - &im * &b, &re * &b + &im * &a);
                re = r2 + p.get(i).cloned().unwrap_or_default() * &pw[n - i];
                im = i2;
            }
            (re, im)
        };
        let (nr, ni) = horner(&self.num);
        let (dr, di) = horner(&self.den);
        let top = &nr * &dr + &ni * &di;
        let bottom = &dr * &dr + &di * &di;
        num_rational::BigRational::new(top, bottom)
            .to_f64()
            .unwrap()
    }
}

/// A system of degree `n` with clustered poles near the circle: pairs in
/// one to three clusters of angles `0.01` apart, radii `1 - 10^-s (1 + j)`
/// (`s = 3..7`), the rest of the poles inside `0.3..0.9`; the numerator
/// random (times `10^0..10^6`), the denominator perturbed (large `|H|`
/// beside the poles, often SPR) or `D + a D*`. Returns the coefficients and
/// the upper poles.
fn clustered_near_circle(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>, Vec<Cx>) {
    let s = rng.int(3, 7) as i32;
    let clusters: Vec<f64> = (0..rng.int(1, 3))
        .map(|_| rng.uniform(0.1, PI - 0.1))
        .collect();
    let mut upper = Vec::new();
    let mut poles = Vec::new();
    let near = n / 4 + rng.int(0, n / 4);
    let mut j = 0;
    while poles.len() + 1 < n {
        let p = if poles.len() < 2 * near {
            let c = clusters[j % clusters.len()];
            let k = (j / clusters.len()) as f64;
            j += 1;
            Cx::from_polar(1.0 - 10f64.powi(-s) * (1.0 + k), c + 0.01 * k)
        } else {
            Cx::from_polar(rng.uniform(0.3, 0.9), rng.uniform(0.05, PI - 0.05))
        };
        upper.push(p);
        poles.push(p);
        poles.push(p.conj());
    }
    if poles.len() < n {
        poles.push(Cx::new(rng.uniform(-0.9, 0.9), 0.0));
    }
    let den = dtfel::lti::Poly::from_roots(&poles, 1.0).coeffs().to_vec();
    let num: Vec<f64> = match rng.int(0, 2) {
        0 => {
            let g = 10f64.powi(rng.int(0, 6) as i32);
            (0..=n).map(|_| g * rng.uniform(-1.0, 1.0)).collect()
        }
        1 => den
            .iter()
            .map(|c| c * (1.0 + rng.uniform(-0.05, 0.05)) + rng.uniform(-1e-3, 1e-3))
            .collect(),
        _ => {
            let a = rng.uniform(-0.9, 0.9);
            den.iter()
                .zip(den.iter().rev())
                .map(|(x, y)| x + a * y)
                .collect()
        }
    };
    (num, den, upper)
}

/// `min_re` is the infimum to `1e-10` relative at degree 20..64 with
/// clustered poles near the circle (issue 11 item 2: at degree 64 floating
/// point gave `-8.5e8` for `+6.08e6`; before, above degree 16 `min_re` was
/// an unproven upper bound). Checked on the test's own exact route
/// ([`CircleEval`]): `Re H` at `theta_at_min` is `min_re`, and no point of a
/// dense set (uniform angles, and across each near-circle pole's width),
/// refined by golden section on exact values, is below `min_re` by more
/// than `1e-10` relative.
#[test]
fn min_re_to_1e_10_at_high_degree_with_clustered_poles() {
    let mut rng = Rng::new(2026);
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    for (case, n) in [20usize, 28, 40, 64].into_iter().enumerate() {
        let (num, den, upper) = clustered_near_circle(&mut rng, n);
        let h = TransferFunction::new(&num, &den).unwrap();
        let started = std::time::Instant::now();
        let v = analyse(&h, &settings).unwrap();
        let took = started.elapsed();
        let what = format!("case {case} (degree {n}, {took:?})");
        assert_eq!(v.min_re_unproven, None, "{what}");
        let m = v.min_re.expect("no pole on the circle: finite");
        let ev = CircleEval::new(&num, &den);
        let f = |t: f64| ev.re(t.clamp(0.0, PI));
        let t0 = v.theta_at_min.unwrap();
        let at = f(t0);
        assert!(
            (at - m).abs() <= 1e-9 * m.abs(),
            "{what}: min_re {m}, exact Re H(theta_at_min) {at}"
        );
        // The dense set: 256 angles, and each near pole's neighbourhood
        // (+-3 widths, half a width apart).
        let mut pts: Vec<f64> = (0..=256).map(|i| PI * i as f64 / 256.0).collect();
        for p in &upper {
            let w = 1.0 - p.norm();
            for k in -6..=6 {
                pts.push(p.arg() + w * k as f64 / 2.0);
            }
        }
        pts.retain(|t| (0.0..=PI).contains(t));
        pts.sort_by(f64::total_cmp);
        let vals: Vec<f64> = pts.iter().map(|&t| f(t)).collect();
        let mut best = (f64::INFINITY, 0.0);
        let mut locals: Vec<usize> = (0..pts.len())
            .filter(|&i| {
                (i == 0 || vals[i] <= vals[i - 1]) && (i + 1 == pts.len() || vals[i] <= vals[i + 1])
            })
            .collect();
        locals.sort_by(|&a, &b| vals[a].total_cmp(&vals[b]));
        for &i in locals.iter().take(4) {
            let lo = pts[i.saturating_sub(1)];
            let hi = pts[(i + 1).min(pts.len() - 1)];
            let (t, val) = golden_min(f, lo, hi);
            if val < best.0 {
                best = (val, t);
            }
        }
        for (&t, &val) in pts.iter().zip(&vals) {
            if val < best.0 {
                best = (val, t);
            }
        }
        let (dv, dt) = best;
        assert!(
            m <= dv + 1e-10 * dv.abs(),
            "{what}: min_re {m} above the exact Re H({dt}) = {dv}"
        );
        eprintln!("{what}: min_re {m:e}, dense {dv:e}");
    }
}

// ---------- PR with poles on the circle, exactly ----------

/// Issue 11 task: PR verdicts with poles on the unit circle were certified
/// `tolerance` (a floating residue test); they are `exact` now.
/// `z / (z^2 + 1)` (`Res / p` imaginary) is not PR, `(z + 1) / (z - 1)` is
/// (Re H = 0), `-(z + 1) / (z - 1)` is not (negative residue), and a double
/// pole is not.
#[test]
fn pr_with_poles_on_the_circle_is_exact_for_the_classic_cases() {
    /// Numerator, denominator, PR, `min_re`.
    type Case<'a> = (&'a [f64], &'a [f64], bool, Option<f64>);
    let cases: [Case; 5] = [
        (&[1.0, 0.0], &[1.0, 0.0, 1.0], false, None),
        (&[1.0, 1.0], &[1.0, -1.0], true, Some(0.0)),
        (&[-1.0, -1.0], &[1.0, -1.0], false, Some(0.0)),
        // 0.75 - 1/(z - 1)^2: Re H >= 0.5, but a double pole.
        (&[0.75, -1.5, -0.25], &[1.0, -2.0, 1.0], false, Some(0.5)),
        // (z^2 - 1) / (z^2 + 1) + 1/2: lossless plus a constant, PR.
        (&[1.5, 0.0, -0.5], &[1.0, 0.0, 1.0], true, Some(0.5)),
    ];
    for (num, den, pr, min) in cases {
        let h = TransferFunction::new(num, den).unwrap();
        let v = analyse(&h, &SprSettings::default()).unwrap();
        let what = format!("{num:?} / {den:?}: {v:?}");
        assert_eq!(v.certified, dtfel::passivity::Certified::Exact, "{what}");
        assert_eq!(v.positive_real, pr, "{what}");
        assert!(!v.strictly_positive_real, "{what}");
        match min {
            None => assert_eq!(v.min_re, None, "{what}"),
            Some(m) => {
                let got = v.min_re.expect("finite");
                assert!((got - m).abs() <= 1e-10 * m.abs().max(1e-10), "{what}");
            }
        }
    }
}

/// Random products of on-circle factors with the answer known from the
/// construction: `H = a + b / (z - r) + sum_k c_k L_k` with `L_k` lossless
/// (`Re L_k = 0` on the circle, `Res(L_k, p) / p = 1` at each pole), some
/// terms squared (double poles) or with an imaginary residue `g / B_k`.
/// `H` is PR iff every `c_k > 0`, nothing is squared, no `g` term, and
/// `min Re(a + b / (z - r)) = a - b / (1 + r)` (`b > 0`) or `a + b / (1 - r)`
/// (`b < 0`) is `>= 0`; the verdict must be that, certified `exact`.
#[test]
fn pr_with_poles_on_the_circle_matches_the_construction() {
    let mut rng = Rng::new(1311);
    let (mut pr, mut not_pr) = (0, 0);
    for case in 0..160 {
        let a = dyadic(&mut rng, -4, 12, 8.0);
        let b = dyadic(&mut rng, -8, 8, 8.0);
        let r = dyadic(&mut rng, -6, 6, 8.0);
        let bg_min = if b > 0.0 {
            a - b / (1.0 + r)
        } else {
            a + b / (1.0 - r)
        };
        // The background a + b / (z - r) = (a z - a r + b) / (z - r).
        let mut num = vec![b - a * r, a];
        let mut den = vec![-r, 1.0];
        let mut known_pr = bg_min >= 0.0;
        let mut used = [false; 5];
        for _ in 0..rng.int(1, 3) {
            let k = rng.int(0, 4);
            if used[k] {
                continue;
            }
            used[k] = true;
            let f = FACTORS[k];
            let c = dyadic(&mut rng, -4, 12, 4.0);
            if c == 0.0 {
                continue;
            }
            let squared = rng.coin(0.15);
            let g = if f.pair && f.angle != PI / 2.0 && rng.coin(0.15) {
                dyadic(&mut rng, 1, 4, 4.0)
            } else {
                0.0
            };
            known_pr &= c > 0.0 && !squared && g == 0.0;
            // term = (c P + g) / B, or c P^2 / B^2 for the squared one.
            let (tn, td) = if squared {
                (scale(&conv(f.p, f.p), c), conv(f.b, f.b))
            } else {
                (add(&scale(f.p, c), &[g]), f.b.to_vec())
            };
            num = add(&conv(&num, &td), &conv(&tn, &den));
            den = conv(&den, &td);
        }
        let desc = |v: &[f64]| v.iter().rev().copied().collect::<Vec<_>>();
        let (nd, dd) = (desc(&num), desc(&den));
        let Ok(h) = TransferFunction::new(&nd, &dd) else {
            continue;
        };
        let v = analyse(&h, &SprSettings::default()).unwrap();
        let what = format!("case {case}: num {nd:?} den {dd:?}: {v:?}");
        assert_eq!(v.certified, dtfel::passivity::Certified::Exact, "{what}");
        assert_eq!(v.positive_real, known_pr, "{what}");
        if known_pr {
            pr += 1;
        } else {
            not_pr += 1;
        }
    }
    assert!(pr >= 20 && not_pr >= 40, "PR {pr}, not PR {not_pr}");
}
