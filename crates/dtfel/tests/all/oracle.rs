//! An independent check of PR/SPR verdicts (shared by `numerical_edge_cases`
//! and `fuzz_regressions`; the same checks as the `spr` fuzz target):
//! `min_re` against dense sampling of `Re H` evaluated term by term, the
//! verdict flags against `min_re` and the poles, and every certificate
//! against a recomputed Cholesky check of `P` and `-M`.

#![allow(dead_code)]

use dtfel::Error;
use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, Verdict, analyse};
use nalgebra::{Cholesky, DMatrix};
use num_complex::Complex64;
use std::f64::consts::PI;

/// `sum c[i] z^(n-i)` at `e^{j theta}`, term by term; and `sum |c[i]|`.
fn eval_terms(c: &[f64], theta: f64) -> (Complex64, f64) {
    let n = c.len() - 1;
    let mut s = Complex64::new(0.0, 0.0);
    let mut mag = 0.0;
    for (i, &ci) in c.iter().enumerate() {
        s += Complex64::from_polar(ci, (n - i) as f64 * theta);
        mag += ci.abs();
    }
    (s, mag)
}

/// `Re H(e^{j theta})` and a bound on its rounding error.
pub fn re_h(num: &[f64], den: &[f64], theta: f64) -> (f64, f64) {
    let (n, nm) = eval_terms(num, theta);
    let (d, dm) = eval_terms(den, theta);
    let h = n / d;
    let k = (num.len().max(den.len()) + 4) as f64 * f64::EPSILON;
    (h.re, 8.0 * k * (nm + h.norm() * dm) / d.norm())
}

/// The result of sampling `Re H`.
#[derive(Debug, Clone, Copy)]
pub struct Sampled {
    /// Smallest sample.
    pub min: f64,
    /// Where.
    pub at: f64,
    /// Largest `|Re H|` sampled.
    pub scale: f64,
    /// Largest rounding-error bound.
    pub err: f64,
}

/// Samples `Re H` on 20001 uniform angles, densely around every pole near the
/// circle and around `extra` angles; skips angles within `1e-5` of `avoid`.
pub fn sample(
    num: &[f64],
    den: &[f64],
    poles: &[Complex64],
    extra: &[f64],
    avoid: &[f64],
) -> Sampled {
    let mut th: Vec<f64> = (0..=20000).map(|i| PI * i as f64 / 20000.0).collect();
    for p in poles {
        let r = p.norm();
        if r > 0.8 && r.is_finite() {
            let w = (1.0 - r).abs().max(1e-9);
            for k in -80..=80 {
                th.push((p.arg().abs() + w * k as f64 / 16.0).clamp(0.0, PI));
            }
        }
    }
    for &t in extra {
        for k in -40..=40 {
            th.push((t + 1e-5 * k as f64).clamp(0.0, PI));
        }
    }
    let mut s = Sampled {
        min: f64::INFINITY,
        at: 0.0,
        scale: 0.0,
        err: 0.0,
    };
    for t in th {
        if avoid.iter().any(|&a| (t - a).abs() < 1e-5) {
            continue;
        }
        let (re, err) = re_h(num, den, t);
        if !re.is_finite() {
            continue;
        }
        if re < s.min {
            s.min = re;
            s.at = t;
        }
        s.scale = s.scale.max(re.abs());
        s.err = s.err.max(err);
    }
    s
}

/// Recomputes `M` for the verdict's realisation and `P`; Cholesky of `P`, `-M`.
pub fn certificate_passes(v: &Verdict, p: &DMatrix<f64>) -> bool {
    let ss = &v.realization;
    let n = ss.a.nrows();
    if p.nrows() != n || p.ncols() != n {
        return false;
    }
    let (a, b, c, d) = (&ss.a, &ss.b, &ss.c, ss.d);
    let mut m = DMatrix::<f64>::zeros(n + 1, n + 1);
    let tl = a.transpose() * p * a - p;
    let tr = a.transpose() * p * b - c.transpose();
    m.view_mut((0, 0), (n, n)).copy_from(&tl);
    m.view_mut((0, n), (n, 1)).copy_from(&tr);
    m.view_mut((n, 0), (1, n)).copy_from(&tr.transpose());
    m[(n, n)] = (b.transpose() * p * b)[(0, 0)] - 2.0 * d;
    let sym = (p + p.transpose()) * 0.5;
    let msym = (&m + m.transpose()) * 0.5;
    if n == 0 {
        return m[(0, 0)] < 0.0;
    }
    Cholesky::new(sym).is_some() && Cholesky::new(-msym).is_some()
}

/// What [`check`] found.
#[derive(Debug)]
pub enum Outcome {
    /// A verdict that passed every check.
    Verdict(Box<Verdict>),
    /// A clear numerical error.
    Refused(Error),
}

impl Outcome {
    /// The verdict (panics on a refusal).
    pub fn verdict(self) -> Verdict {
        match self {
            Outcome::Verdict(v) => *v,
            Outcome::Refused(e) => panic!("expected a verdict, got: {e}"),
        }
    }
}

/// Analyses `num / den` and checks the result: a verdict consistent with
/// sampling, the poles and the certificate, or a clear `NotConverged` /
/// `IllConditioned` error. Panics (with the case) on anything else.
pub fn check(num: &[f64], den: &[f64]) -> Outcome {
    let h = TransferFunction::new(num, den).expect("valid transfer function");
    let v = match analyse(&h, &SprSettings::default()) {
        Ok(v) => v,
        Err(e @ (Error::NotConverged(_) | Error::IllConditioned(_))) => {
            assert!(!e.to_string().is_empty());
            return Outcome::Refused(e);
        }
        Err(e) => panic!("analyse({num:?} / {den:?}) fails with a non-numerical error: {e}"),
    };
    let hn = h.normalized();
    let (nc, dc) = (hn.num().coeffs().to_vec(), hn.den().coeffs().to_vec());
    let case = format!("{num:?} / {den:?}");
    assert_eq!(v.poles.len(), h.order(), "{case}: pole count");
    // Jury vs the roots (a margin for clustered roots' conditioning).
    if v.spectral_radius < 1.0 - 1e-4 {
        assert!(
            v.stable,
            "{case}: all roots inside ({}) but unstable",
            v.spectral_radius
        );
    }
    if v.spectral_radius > 1.0 + 1e-4 {
        assert!(
            !v.stable,
            "{case}: a root at radius {} but stable",
            v.spectral_radius
        );
    }
    if !v.stable {
        assert!(!v.strictly_positive_real, "{case}: unstable but SPR");
        assert!(
            v.certificate.is_none(),
            "{case}: unstable with a certificate"
        );
    }
    if let (Some(m), Some(t)) = (v.min_re, v.theta_at_min) {
        assert!(!m.is_nan(), "{case}: min_re NaN");
        assert!((0.0..=PI).contains(&t), "{case}: theta_at_min {t}");
        let avoid: Vec<f64> = v.unit_circle_poles.iter().map(|p| p.arg().abs()).collect();
        let s = sample(&nc, &dc, &v.poles, &[t], &avoid);
        // (The sampling's own evaluation loses everything below the normal
        // range: an absolute floor.)
        let tol =
            1e-8 * s.scale.max(m.abs()) + 64.0 * s.err + v.tolerance + 64.0 * f64::MIN_POSITIVE;
        if s.err <= 1e-6 * s.scale.max(1e-300) {
            assert!(
                s.min >= m - tol,
                "{case}: min_re = {m} but Re H({}) = {} (tol {tol})",
                s.at,
                s.min
            );
            if v.unit_circle_poles.is_empty() {
                let (at, err) = re_h(&nc, &dc, t);
                assert!(
                    (at - m).abs() <= tol + 64.0 * err,
                    "{case}: min_re = {m} but Re H({t}) = {at}"
                );
            }
            if s.min < -(1e-6 * s.scale + 64.0 * s.err) {
                assert!(
                    !v.positive_real,
                    "{case}: PR but Re H({}) = {}",
                    s.at, s.min
                );
            }
        }
        if v.stable && v.unit_circle_poles.is_empty() {
            assert_eq!(v.positive_real, m >= -v.tolerance, "{case}: PR flag");
            assert_eq!(
                v.strictly_positive_real,
                m > v.tolerance,
                "{case}: SPR flag"
            );
        }
    } else {
        assert!(!v.strictly_positive_real, "{case}: SPR without min_re");
    }
    if let Some(cert) = &v.certificate {
        assert!(
            certificate_passes(&v, &cert.p),
            "{case}: a certificate that fails the recomputed Cholesky check"
        );
        let s = sample(&nc, &dc, &v.poles, &[], &[]);
        if s.err <= 1e-6 * s.scale.max(1e-300) {
            assert!(
                s.min > -(1e-7 * s.scale + 64.0 * s.err),
                "{case}: a passing certificate, yet Re H({}) = {}",
                s.at,
                s.min
            );
        }
    }
    Outcome::Verdict(Box::new(v))
}

/// Descending coefficients of `gain * prod (z - r)` (conjugate pairs given).
pub fn from_roots(roots: &[Complex64], gain: f64) -> Vec<f64> {
    let mut c = vec![Complex64::new(1.0, 0.0)];
    for &r in roots {
        let mut next = vec![Complex64::new(0.0, 0.0); c.len() + 1];
        for (i, &ci) in c.iter().enumerate() {
            next[i] += ci;
            next[i + 1] -= ci * r;
        }
        c = next;
    }
    c.into_iter().map(|x| x.re * gain).collect()
}

/// A small deterministic PRNG (splitmix64).
pub struct Rng(pub u64);

impl Rng {
    /// Next value in `[0, 1)`.
    pub fn f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e3779b97f4a7c15);
        let mut x = self.0;
        x = (x ^ (x >> 30)).wrapping_mul(0xbf58476d1ce4e5b9);
        x = (x ^ (x >> 27)).wrapping_mul(0x94d049bb133111eb);
        ((x ^ (x >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    /// `10^[lo, hi]` with a random sign.
    pub fn logu(&mut self, lo: f64, hi: f64) -> f64 {
        let m = 10f64.powf(lo + (hi - lo) * self.f64());
        if self.f64() < 0.5 { m } else { -m }
    }
}
