//! Helpers shared by the integration tests: a small deterministic generator of
//! random systems, direct evaluation of `Re H(e^{j theta})` (independent of the
//! library's own evaluation), dense sampling and golden-section refinement.
#![allow(dead_code)]

use dtfel::lti::{Poly, TransferFunction};
use num_complex::Complex64;
use std::f64::consts::PI;

/// SplitMix64: tiny, deterministic, good enough for test data.
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed ^ 0x9E37_79B9_7F4A_7C15)
    }

    /// The generator at a raw state: `unit` then gives the library's
    /// `splitmix64(state)` stream (`dtfel::sim::signal::splitmix64`).
    pub fn from_state(state: u64) -> Self {
        Self(state)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)`.
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Log-uniform in `[lo, hi)` (both positive).
    pub fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit()).exp()
    }

    /// Uniform integer in `lo..=hi`.
    pub fn int(&mut self, lo: usize, hi: usize) -> usize {
        lo + (self.next_u64() % (hi - lo + 1) as u64) as usize
    }

    pub fn coin(&mut self, p: f64) -> bool {
        self.unit() < p
    }

    pub fn sign(&mut self) -> f64 {
        if self.coin(0.5) { 1.0 } else { -1.0 }
    }
}

/// Where the random poles may lie.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PoleKind {
    /// All poles with `|p| <= 1 - gap`.
    Stable,
    /// At least one pole with `|p| >= 1 + gap`, none within `gap` of the circle.
    Unstable,
}

/// `n` poles, conjugate-closed, a mix of real poles and complex pairs, none
/// within `gap` of the unit circle; radii up to `rmax` for unstable poles.
pub fn random_poles(rng: &mut Rng, n: usize, kind: PoleKind, gap: f64) -> Vec<Complex64> {
    let mut poles = Vec::with_capacity(n);
    let radius = |rng: &mut Rng, outside: bool| {
        if outside {
            rng.uniform(1.0 + gap, 1.6)
        } else if rng.coin(0.3) {
            // Often close to the circle: the interesting cases.
            rng.uniform(0.8_f64.min(1.0 - gap), 1.0 - gap)
        } else {
            rng.uniform(0.0, 1.0 - gap)
        }
    };
    let unstable_slot = match kind {
        PoleKind::Stable => usize::MAX,
        PoleKind::Unstable => 0,
    };
    while poles.len() < n {
        let outside =
            poles.len() == unstable_slot || (kind == PoleKind::Unstable && rng.coin(0.25));
        let r = radius(rng, outside);
        if n - poles.len() >= 2 && rng.coin(0.5) {
            let a = rng.uniform(0.02, PI - 0.02);
            let p = Complex64::from_polar(r, a);
            poles.push(p);
            poles.push(p.conj());
        } else {
            poles.push(Complex64::new(rng.sign() * r, 0.0));
        }
    }
    poles
}

/// Random real polynomial coefficients (descending) of exactly degree `deg`.
pub fn random_coeffs(rng: &mut Rng, deg: usize) -> Vec<f64> {
    let mut c: Vec<f64> = (0..=deg).map(|_| rng.uniform(-1.0, 1.0)).collect();
    if c[0].abs() < 0.1 {
        c[0] = 0.1f64.copysign(c[0]);
    }
    c
}

/// A random transfer function of order `n` with the given pole kind.
/// The numerator has a random degree `0..=n` (biproper half the time), from
/// random roots or random coefficients; the denominator a random leading
/// coefficient (so normalisation is exercised).
pub fn random_tf(rng: &mut Rng, n: usize, kind: PoleKind, gap: f64) -> TransferFunction {
    let poles = random_poles(rng, n, kind, gap);
    let lead = rng.sign() * rng.uniform(0.5, 2.0);
    let den = Poly::from_roots(&poles, lead);
    let deg = if rng.coin(0.5) { n } else { rng.int(0, n) };
    let num = if rng.coin(0.5) {
        let zeros = random_poles(rng, deg, PoleKind::Stable, 0.0)
            .into_iter()
            .map(|z| z * rng.uniform(0.3, 1.5))
            .collect::<Vec<_>>();
        Poly::from_roots(&zeros, rng.sign() * rng.log_uniform(0.1, 10.0))
    } else {
        Poly::new(random_coeffs(rng, deg))
            .unwrap()
            .scale(rng.log_uniform(0.1, 10.0))
    };
    TransferFunction::from_polys(num, den).unwrap()
}

/// Horner at a complex point, descending coefficients (the test's own code).
pub fn horner(c: &[f64], z: Complex64) -> Complex64 {
    c.iter()
        .fold(Complex64::new(0.0, 0.0), |acc, &x| acc * z + x)
}

/// `H(z)` evaluated directly from the coefficients.
pub fn h_at(h: &TransferFunction, z: Complex64) -> Complex64 {
    horner(h.num().coeffs(), z) / horner(h.den().coeffs(), z)
}

/// `Re H(e^{j theta})`, evaluated directly.
pub fn re_h(h: &TransferFunction, theta: f64) -> f64 {
    h_at(h, Complex64::from_polar(1.0, theta)).re
}

/// Dense sampling of `Re H` on `n` equispaced points of `[lo, hi]`.
#[derive(Debug, Clone, Copy)]
pub struct Sampled {
    pub min: f64,
    pub argmin: f64,
    pub max: f64,
    /// `max |H(e^{j theta})|` over the samples (a scale for tolerances).
    pub scale: f64,
    pub step: f64,
}

pub fn sample_re_on(h: &TransferFunction, lo: f64, hi: f64, n: usize) -> Sampled {
    let step = (hi - lo) / (n - 1) as f64;
    let mut s = Sampled {
        min: f64::INFINITY,
        argmin: lo,
        max: f64::NEG_INFINITY,
        scale: 0.0,
        step,
    };
    for i in 0..n {
        let t = if i + 1 == n { hi } else { lo + step * i as f64 };
        let v = h_at(h, Complex64::from_polar(1.0, t));
        if v.re < s.min {
            s.min = v.re;
            s.argmin = t;
        }
        s.max = s.max.max(v.re);
        s.scale = s.scale.max(v.norm());
    }
    s
}

/// Dense sampling over `[0, pi]` (by conjugate symmetry, all of the circle).
pub fn sample_re(h: &TransferFunction, n: usize) -> Sampled {
    sample_re_on(h, 0.0, PI, n)
}

/// Golden-section minimisation of `f` on `[a, b]`; returns `(argmin, min)`,
/// the best point ever evaluated (including the ends).
pub fn golden_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut best = (a, f(a));
    let fb = f(b);
    if fb < best.1 {
        best = (b, fb);
    }
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..200 {
        if (b - a).abs() <= 1e-15 * (1.0 + a.abs()) {
            break;
        }
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c);
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d);
        }
        for (t, v) in [(c, fc), (d, fd)] {
            if v < best.1 {
                best = (t, v);
            }
        }
    }
    best
}

/// The sampled minimum of `Re H` over `[0, pi]`, refined by golden section on
/// the two sample intervals around the best sample.
pub fn refined_min(h: &TransferFunction, s: &Sampled) -> (f64, f64) {
    let lo = (s.argmin - s.step).max(0.0);
    let hi = (s.argmin + s.step).min(PI);
    let (t, v) = golden_min(|t| re_h(h, t), lo, hi);
    if v < s.min { (t, v) } else { (s.argmin, s.min) }
}

/// Schur-stable gains `K1..Km` (K1 on the oldest sample) from random roots in
/// `|z| <= rmax`: `z^m + Km z^(m-1) + ... + K1` has exactly those roots.
pub fn random_schur_gains(rng: &mut Rng, m: usize, rmax: f64) -> (Vec<f64>, Vec<Complex64>) {
    let mut roots = random_poles(rng, m, PoleKind::Stable, 0.0);
    for r in roots.iter_mut() {
        *r *= rmax;
    }
    let p = Poly::from_roots(&roots, 1.0);
    // Descending [1, Km, .., K1] -> gains [K1, .., Km].
    let gains: Vec<f64> = p.coeffs()[1..].iter().rev().copied().collect();
    assert_eq!(gains.len(), m);
    (gains, roots)
}

/// Relative distance of two coefficient vectors, aligned at the constant term.
pub fn coeff_distance(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().max(b.len());
    let pad = |v: &[f64]| {
        let mut out = vec![0.0; n - v.len()];
        out.extend_from_slice(v);
        out
    };
    let (a, b) = (pad(a), pad(b));
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let scale = a.iter().chain(&b).map(|x| x.abs()).fold(0.0, f64::max);
    diff / scale.max(1e-300)
}

/// A first-order bound on the rounding error of evaluating `Re H(e^{j theta})`
/// from the coefficients in `f64` (Horner's error bound for numerator and
/// denominator, with a safety factor): near poles close to the circle, or
/// where `D(e^{j theta})` is a cancellation of large terms, it exceeds
/// `1e-12 |H|` by orders of magnitude, and no `f64` evaluation (the
/// library's, after normalising the coefficients, or the test's) can be
/// compared more tightly than this.
pub fn eval_error(h: &TransferFunction, theta: f64) -> f64 {
    let z = Complex64::from_polar(1.0, theta);
    let n = horner(h.num().coeffs(), z);
    let d = horner(h.den().coeffs(), z);
    let sn: f64 = h.num().coeffs().iter().map(|c| c.abs()).sum();
    let sd: f64 = h.den().coeffs().iter().map(|c| c.abs()).sum();
    let deg = h.order() as f64 + 1.0;
    let rel = 4.0 * deg * f64::EPSILON * (sn / n.norm().max(1e-300) + sd / d.norm());
    if n.norm() == 0.0 {
        4.0 * deg * f64::EPSILON * sn / d.norm()
    } else {
        rel * (n / d).norm()
    }
}

/// A transfer function whose `n` poles (3..=8) cluster at about the same
/// angle (0 or pi): radii in a band of width 0.15 somewhere in [0.3, 1), or
/// (one case in three) in [0.85, 0.995]; real poles and pairs within 0.1 rad
/// of the axis. Such clusters make the critical-point polynomial of
/// `Re H` badly conditioned; random strictly proper or biproper numerator.
pub fn random_cluster_tf(rng: &mut Rng) -> TransferFunction {
    let n = rng.int(3, 8);
    let tight = rng.coin(1.0 / 3.0);
    let a = if tight {
        rng.uniform(0.85, 0.99)
    } else {
        rng.uniform(0.3, 0.95)
    };
    let hi = if tight { 0.995 } else { (a + 0.15).min(0.995) };
    let at_pi = rng.coin(0.5);
    let mut poles = Vec::with_capacity(n);
    while poles.len() < n {
        let r = rng.uniform(a, hi);
        if n - poles.len() >= 2 && rng.coin(0.3) {
            let off = rng.uniform(0.0, 0.1);
            let p = Complex64::from_polar(r, if at_pi { PI - off } else { off });
            poles.push(p);
            poles.push(p.conj());
        } else {
            poles.push(Complex64::new(if at_pi { -r } else { r }, 0.0));
        }
    }
    let den = Poly::from_roots(&poles, 1.0);
    let deg = rng.int(0, n);
    let num = Poly::new(random_coeffs(rng, deg)).unwrap();
    TransferFunction::from_polys(num, den).unwrap()
}

/// A CSV loader for scenarios that have no CSV reference: any call is an error.
pub fn no_csv(_: &str, _: Option<&str>, _: Option<bool>) -> dtfel::Result<Vec<f64>> {
    Err(dtfel::Error::invalid("reference.file", "no files here"))
}

/// A study of scenario `text` over the `--vary` specifications `vary`
/// (full grid, tolerance 1e-2).
pub fn study(text: &str, vary: &[&str]) -> dtfel::study::Study {
    let vary = vary
        .iter()
        .map(|v| dtfel::study::Vary::parse("--vary", v).unwrap())
        .collect();
    dtfel::study::Study::new(
        dtfel::sim::parse_toml_table(text).unwrap(),
        vary,
        None,
        0,
        1e-2,
    )
    .unwrap()
}

/// The points of two studies are the same, bit for bit, those of `b` with
/// one more (leading) axis: its values after the first, the outcome, the
/// statistics, the divergence step and the final estimate.
pub fn assert_same_points_with_leading_axis(
    a: &[dtfel::study::StudyPoint],
    b: &[dtfel::study::StudyPoint],
    context: &str,
) {
    assert_eq!(a.len(), b.len(), "{context}");
    for (a, b) in a.iter().zip(b) {
        assert_eq!(a.values[..], b.values[1..], "{context}");
        assert_eq!(a.outcome, b.outcome, "{context} at {:?}", a.values);
        assert_eq!(a.rms_tail.map(f64::to_bits), b.rms_tail.map(f64::to_bits));
        assert_eq!(
            a.max_abs_error.map(f64::to_bits),
            b.max_abs_error.map(f64::to_bits)
        );
        assert_eq!(a.diverged_at, b.diverged_at);
        assert_eq!(a.theta_hat_final, b.theta_hat_final);
    }
}

/// A random expression over `leaf`, fully parenthesised: the binary
/// operators, negation and every function of the expression language, up to
/// `depth` levels and about `size` nodes.
pub fn expression_tree(
    leaf: impl proptest::strategy::Strategy<Value = String> + 'static,
    depth: u32,
    size: u32,
) -> impl proptest::strategy::Strategy<Value = String> {
    use proptest::prelude::*;
    leaf.prop_recursive(depth, size, 2, |inner| {
        prop_oneof![
            (
                inner.clone(),
                prop::sample::select(vec!["+", "-", "*", "/", "^"]),
                inner.clone()
            )
                .prop_map(|(a, op, b)| format!("({a} {op} {b})")),
            inner.clone().prop_map(|a| format!("(-{a})")),
            (
                prop::sample::select(vec![
                    "sin", "cos", "tan", "exp", "log", "sqrt", "abs", "tanh"
                ]),
                inner
            )
                .prop_map(|(f, a)| format!("{f}({a})")),
        ]
    })
}

/// A rayon pool of `threads` threads.
pub fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}
