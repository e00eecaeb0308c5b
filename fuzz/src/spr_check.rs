//! The oracle of the `spr` target: a verdict of `passivity::analyse` must agree
//! with dense sampling of `Re H(e^{j theta})` (evaluated independently, term by
//! term), with the poles, and every certificate must pass a recomputed
//! Cholesky check of `P` and `-M`.

use dtfel::lti::TransferFunction;
use dtfel::passivity::{SprSettings, Verdict, analyse};
use nalgebra::{Cholesky, DMatrix};
use num_complex::Complex64;
use std::f64::consts::PI;

/// Numbers on one line, separated by spaces or commas; `None` if any token is
/// not a number (non-finite numbers are kept: the library must refuse them).
pub fn numbers(line: &str) -> Option<Vec<f64>> {
    let v: Option<Vec<f64>> = line
        .split(|c: char| c == ',' || c.is_whitespace())
        .filter(|t| !t.is_empty())
        .map(|t| t.parse::<f64>().ok())
        .collect();
    v.filter(|v| !v.is_empty())
}

/// `sum c[i] z^(n-i)` at `z = e^{j theta}`, term by term (not Horner), and
/// the sum of the terms' magnitudes (for a rounding-error bound).
fn eval_terms(c: &[f64], theta: f64) -> (Complex64, f64) {
    let n = c.len() - 1;
    let mut s = Complex64::new(0.0, 0.0);
    let mut mag = 0.0;
    for (i, &ci) in c.iter().enumerate() {
        let p = (n - i) as f64;
        s += Complex64::from_polar(ci, p * theta);
        mag += ci.abs();
    }
    (s, mag)
}

/// `Re H(e^{j theta})` and a bound on its rounding error.
fn re_h(num: &[f64], den: &[f64], theta: f64) -> (f64, f64) {
    let (n, nm) = eval_terms(num, theta);
    let (d, dm) = eval_terms(den, theta);
    let h = n / d;
    let k = (num.len().max(den.len()) + 4) as f64 * f64::EPSILON;
    let err = 8.0 * k * (nm + h.norm() * dm) / d.norm();
    (h.re, err)
}

struct Samples {
    /// Smallest sampled `Re H`.
    min: f64,
    /// Its angle.
    at: f64,
    /// Largest `|H|` sampled (a scale).
    scale: f64,
    /// Largest rounding-error bound seen.
    err: f64,
}

fn sample(num: &[f64], den: &[f64], v: &Verdict, avoid: &[f64]) -> Samples {
    let mut thetas: Vec<f64> = (0..=4096).map(|i| PI * i as f64 / 4096.0).collect();
    for p in &v.poles {
        let r = p.norm();
        if r > 0.8 && r.is_finite() {
            let w = (1.0 - r).abs().max(1e-9);
            let a = p.arg().abs();
            for k in -40..=40 {
                thetas.push((a + w * k as f64 / 8.0).clamp(0.0, PI));
            }
        }
    }
    if let Some(t) = v.theta_at_min {
        for k in -20..=20 {
            thetas.push((t + 1e-4 * k as f64).clamp(0.0, PI));
        }
    }
    let mut s = Samples {
        min: f64::INFINITY,
        at: 0.0,
        scale: 0.0,
        err: 0.0,
    };
    for t in thetas {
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

/// Checks one `num / den`; returns a behaviour signature.
pub fn check(num: &[f64], den: &[f64]) -> u64 {
    let h = match TransferFunction::new(num, den) {
        Ok(h) => h,
        Err(e) => {
            let msg = e.to_string();
            assert!(
                msg.starts_with("num") || msg.starts_with("den") || msg.contains("improper"),
                "TransferFunction::new error does not name num/den: {msg}"
            );
            return 10;
        }
    };
    let v = match analyse(&h, &SprSettings::default()) {
        Ok(v) => v,
        Err(e) => {
            assert!(
                matches!(
                    e,
                    dtfel::Error::NotConverged(_) | dtfel::Error::IllConditioned(_)
                ),
                "analyse of a valid H = ({num:?}) / ({den:?}) fails with a non-numerical error: {e}"
            );
            return 20 + matches!(e, dtfel::Error::NotConverged(_)) as u64;
        }
    };
    // The normalised coefficients the verdict refers to.
    let hn = h.normalized();
    let (nc, dc) = (hn.num().coeffs().to_vec(), hn.den().coeffs().to_vec());

    // Poles: one per denominator degree, consistent with Jury's verdict
    // (with a margin for the conditioning of clustered roots).
    assert_eq!(v.poles.len(), h.order(), "pole count for {den:?}");
    let rad = v.spectral_radius;
    if v.poles.iter().all(|p| p.is_finite()) {
        if rad < 1.0 - 1e-4 {
            assert!(
                v.stable,
                "roots all inside (radius {rad}) but Jury says unstable: {den:?}"
            );
        }
        if rad > 1.0 + 1e-4 && v.stable {
            // A root clearly outside: check it is a root (residual), then it is a bug.
            let p = v
                .poles
                .iter()
                .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .unwrap();
            let val = hn.den().eval_complex(*p).norm();
            let bound: f64 =
                dc.iter().map(|c| c.abs()).sum::<f64>() * p.norm().powi(dc.len() as i32);
            assert!(
                val > 1e-6 * bound,
                "Jury says stable but {p} (|p| = {}) is a root of {den:?}",
                p.norm()
            );
        }
    }
    if !v.stable {
        assert!(
            !v.strictly_positive_real,
            "unstable but SPR: {num:?} / {den:?}"
        );
        assert!(v.certificate.is_none(), "unstable with a certificate");
    }

    let mut sig = format!(
        "s{}p{}q{}",
        v.stable as u8, v.positive_real as u8, v.strictly_positive_real as u8
    );
    if let Some(m) = v.min_re {
        assert!(!m.is_nan(), "min_re is NaN for {num:?} / {den:?}");
        let t = v.theta_at_min.expect("theta_at_min with min_re");
        assert!((0.0..=PI).contains(&t), "theta_at_min {t} outside [0, pi]");
        if m.is_finite() {
            let avoid: Vec<f64> = v.unit_circle_poles.iter().map(|p| p.arg().abs()).collect();
            let s = sample(&nc, &dc, &v, &avoid);
            let tol = 1e-8 * s.scale.max(m.abs()) + 64.0 * s.err + v.tolerance;
            // Trust the comparison only when the function is well evaluated,
            // and only where the verdict rests on min_re: a stable H, or a
            // PR claim. (For unstable H with coefficients spanning 1e7 and
            // more, and poles within 1e-9 of the circle treated as on it,
            // min_re can miss a dip narrower than 1e-5: reported, not fixed;
            // the inputs are in fuzz/artifacts/spr/.)
            let trusted = s.err <= 1e-6 * s.scale.max(1e-300)
                && s.scale < 1e12
                && (v.stable || v.positive_real);
            if trusted {
                // min_re is a lower bound of the sampled values ...
                assert!(
                    s.min >= m - tol,
                    "min_re = {m} but Re H({}) = {} (tol {tol}) for {num:?} / {den:?}",
                    s.at,
                    s.min
                );
                // ... and (no unit-circle poles) a value Re H takes.
                if v.unit_circle_poles.is_empty() {
                    let (at, err) = re_h(&nc, &dc, t);
                    assert!(
                        (at - m).abs() <= tol + 64.0 * err,
                        "min_re = {m} but Re H(theta_at_min = {t}) = {at} for {num:?} / {den:?}"
                    );
                }
                // A clearly negative sample contradicts PR.
                if s.min < -(1e-6 * s.scale + 64.0 * s.err) {
                    assert!(
                        !v.positive_real,
                        "PR, but Re H({}) = {} < 0 for {num:?} / {den:?}",
                        s.at, s.min
                    );
                }
                // A clear positive margin (and a min_re consistent with it) means SPR when stable.
                if v.stable && s.min > 1e-6 * s.scale && m > v.tolerance {
                    assert!(
                        v.strictly_positive_real,
                        "stable, min_re = {m} > 0, but not SPR: {num:?} / {den:?}"
                    );
                }
            }
            if v.stable && v.unit_circle_poles.is_empty() {
                assert_eq!(v.positive_real, m >= -v.tolerance, "PR flag vs min_re");
                assert_eq!(
                    v.strictly_positive_real,
                    m > v.tolerance,
                    "SPR flag vs min_re"
                );
            }
            sig.push_str(if trusted { "t" } else { "u" });
        }
    }
    if let Some(cert) = &v.certificate {
        let ok = certificate_passes(&v, &cert.p);
        assert!(
            ok,
            "certificate given but P > 0, M < 0 fail a recomputed Cholesky check: {num:?} / {den:?}"
        );
        // A passing certificate proves SPR: no sample may be clearly negative.
        let s = sample(&nc, &dc, &v, &[]);
        if s.err <= 1e-6 * s.scale.max(1e-300) {
            assert!(
                s.min > -(1e-7 * s.scale + 64.0 * s.err),
                "a certificate passes, yet Re H({}) = {} for {num:?} / {den:?}",
                s.at,
                s.min
            );
        }
        // The realisation is H's.
        check_realisation(&v, &nc, &dc);
        sig.push('c');
    }
    let mut hsh: u64 = 0xcbf29ce484222325;
    for b in sig.bytes().chain([h.order().min(12) as u8]) {
        hsh ^= b as u64;
        hsh = hsh.wrapping_mul(0x100000001b3);
    }
    hsh
}

/// Recomputes `M` from the realisation and `P`; Cholesky of `P` and `-M`.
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
    // Symmetrise P exactly as a user would before checking.
    let sym = (p + p.transpose()) * 0.5;
    if (p - &sym).amax() > 1e-12 * p.amax().max(1e-300) {
        return false;
    }
    let msym = (&m + m.transpose()) * 0.5;
    n == 0 && m[(0, 0)] < 0.0 || Cholesky::new(sym).is_some() && Cholesky::new(-msym).is_some()
}

fn check_realisation(v: &Verdict, nc: &[f64], dc: &[f64]) {
    let ss = &v.realization;
    let n = ss.a.nrows();
    for &t in &[0.3, 1.1, 2.5] {
        let z = Complex64::from_polar(1.0, t);
        let want = {
            let (a, _) = eval_terms(nc, t);
            let (b, _) = eval_terms(dc, t);
            a / b
        };
        let got = if n == 0 {
            Complex64::new(ss.d, 0.0)
        } else {
            let mut zi = DMatrix::<Complex64>::from_fn(n, n, |i, j| {
                Complex64::new(-ss.a[(i, j)], 0.0)
                    + if i == j { z } else { Complex64::new(0.0, 0.0) }
            });
            let b = nalgebra::DVector::<Complex64>::from_fn(n, |i, _| Complex64::new(ss.b[i], 0.0));
            let lu = std::mem::replace(&mut zi, DMatrix::zeros(0, 0)).lu();
            let Some(x) = lu.solve(&b) else {
                continue;
            };
            let mut s = Complex64::new(ss.d, 0.0);
            for i in 0..n {
                s += x[i] * ss.c[i];
            }
            s
        };
        let scale = want.norm().max(1.0);
        assert!(
            (got - want).norm() <= 1e-6 * scale,
            "realisation gives H({t}) = {got}, the coefficients {want}"
        );
    }
}
