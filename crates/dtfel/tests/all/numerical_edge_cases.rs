//! Numerical edge cases of the PR/SPR analysis (issue 6, part 5):
//! coefficients spanning 1e-8..1e8, poles at radius 0.999999, repeated poles,
//! order 20, near-cancelling pole/zero pairs, high-degree `z^n + c`. Each must
//! give a verdict that agrees with dense sampling and the roots, or a clear
//! `IllConditioned` / `NotConverged` error; never a wrong verdict whose
//! certificate passes the (recomputed) Cholesky check.

use crate::oracle;

use num_complex::Complex64 as C;
use oracle::{Outcome, Rng, check, from_roots};

fn pair(r: f64, angle: f64) -> [C; 2] {
    let z = C::from_polar(r, angle);
    [z, z.conj()]
}

fn verdicts_and_refusals(cases: &[(Vec<f64>, Vec<f64>)]) -> (usize, usize) {
    let (mut v, mut r) = (0, 0);
    for (n, d) in cases {
        match check(n, d) {
            Outcome::Verdict(_) => v += 1,
            Outcome::Refused(_) => r += 1,
        }
    }
    (v, r)
}

// ---------------------------------------------------------------- scaling

#[test]
fn coefficients_spanning_1e_minus8_to_1e8() {
    // Scaling N and D together changes nothing.
    let num = [1.0, 0.5];
    let den = [1.0, -0.3];
    let base = check(&num, &den).verdict();
    for k in [1e-8, 1e-4, 1e4, 1e8] {
        let n: Vec<f64> = num.iter().map(|c| c * k).collect();
        let d: Vec<f64> = den.iter().map(|c| c * k).collect();
        let v = check(&n, &d).verdict();
        assert_eq!(v.strictly_positive_real, base.strictly_positive_real);
        let (a, b) = (v.min_re.unwrap(), base.min_re.unwrap());
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b} at scale {k}");
    }
    // A numerator with 1e8 and 1e-8 together: H = (1e8 z^2 + z + 1e-8) / (z^2 - 0.25)
    // is dominated by 1e8 z^2 / (z^2 - 0.25), whose Re on the circle is
    // 1e8 (1 - 0.25 cos 2t) / |z^2 - 0.25|^2 > 0: SPR.
    let v = check(&[1e8, 1.0, 1e-8], &[1.0, 0.0, -0.25]).verdict();
    assert!(v.stable && v.strictly_positive_real);
    // Poles spread over eight decades: roots 0.9, 1e-4, 1e-8.
    let den = from_roots(
        &[C::new(0.9, 0.0), C::new(1e-4, 0.0), C::new(1e-8, 0.0)],
        1.0,
    );
    let v = check(&[2.0, 0.0, 0.0, 0.0], &den).verdict();
    assert!(v.stable);
    let mut poles: Vec<f64> = v.poles.iter().map(|p| p.re).collect();
    poles.sort_by(f64::total_cmp);
    assert!((poles[0] - 1e-8).abs() < 1e-16, "{poles:?}");
    assert!((poles[1] - 1e-4).abs() < 1e-14, "{poles:?}");
    // Random coefficients with magnitudes log-uniform in [1e-8, 1e8].
    let mut rng = Rng(11);
    let mut cases = Vec::new();
    for order in 1..=8 {
        for _ in 0..25 {
            let den: Vec<f64> = (0..=order).map(|_| rng.logu(-8.0, 8.0)).collect();
            let num: Vec<f64> = (0..=order).map(|_| rng.logu(-8.0, 8.0)).collect();
            cases.push((num, den));
        }
    }
    let (v, r) = verdicts_and_refusals(&cases);
    assert!(v >= cases.len() * 9 / 10, "{v} verdicts, {r} refusals");
}

// ---------------------------------------------------------------- radius 0.999999

#[test]
fn poles_at_radius_0_999999() {
    let r = 0.999999;
    // H = d + c/(z - r): Re c/(e^{jt} - r) is smallest at t = pi, -c/(1 + r).
    let c = 1.0;
    let exact = |d: f64| d - c / (1.0 + r);
    for d in [0.6, 0.5000003, 0.5000002, 0.4999] {
        // d + c/(z - r) = (d z + c - d r) / (z - r)
        let v = check(&[d, c - d * r], &[1.0, -r]).verdict();
        let m = v.min_re.unwrap();
        assert!(
            (m - exact(d)).abs() <= 1e-10,
            "d = {d}: {m} vs {}",
            exact(d)
        );
        assert_eq!(v.strictly_positive_real, exact(d) > 0.0, "d = {d}");
        assert!(v.stable);
    }
    // The same at z = -r (the dip is then at t = 0).
    let v = check(&[0.6, -(1.0 - 0.6 * -r)], &[1.0, r]).verdict();
    assert!(v.stable);
    // Lightly damped complex pairs at several angles, random numerators.
    let mut rng = Rng(5);
    let mut cases = Vec::new();
    for &angle in &[0.01, 0.5, 1.0, 2.0, 3.1] {
        for extra in 0..3 {
            let mut roots: Vec<C> = pair(r, angle).to_vec();
            for k in 0..extra {
                roots.extend(pair(0.5, 0.7 + k as f64));
            }
            let den = from_roots(&roots, 1.0);
            let num: Vec<f64> = (0..den.len()).map(|_| rng.f64() * 2.0 - 0.5).collect();
            cases.push((num, den.clone()));
            // And an SPR one: 1 + 1e-7 * (something) / D.
            let mut num2: Vec<f64> = den.iter().map(|c| 2.0 * c).collect();
            let last = num2.len() - 1;
            num2[last] += 1e-9;
            cases.push((num2, den));
        }
    }
    let (v, rr) = verdicts_and_refusals(&cases);
    assert_eq!(v + rr, cases.len());
    assert!(v >= cases.len() - 2, "{rr} refusals");
}

// ---------------------------------------------------------------- repeated poles

#[test]
fn repeated_poles_double_and_triple() {
    let mut cases = Vec::new();
    for &p in &[0.5, -0.7, 0.9, 0.0] {
        for mult in 2..=3 {
            let den = from_roots(&vec![C::new(p, 0.0); mult], 1.0);
            // A proper numerator of full degree, and a constant.
            let mut num = den.clone();
            num[0] = 3.0;
            cases.push((num, den.clone()));
            cases.push((vec![1.0], den));
        }
    }
    // A repeated complex pair and a triple real pole beside other poles.
    let mut roots: Vec<C> = pair(0.8, 1.2).to_vec();
    roots.extend(pair(0.8, 1.2));
    roots.extend([C::new(-0.3, 0.0); 3]);
    let den = from_roots(&roots, 1.0);
    cases.push((vec![1.0, 0.2, 0.1, 0.0, 0.0, 0.0, 0.0, 0.05], den.clone()));
    cases.push((den.iter().map(|c| c * 4.0).collect(), den));
    let (v, r) = verdicts_and_refusals(&cases);
    assert!(v >= cases.len() - 1, "{v} verdicts, {r} refusals");
    // A known answer: H = 3 + 1/(z - 0.5)^2, whose Re on the circle is smallest
    // at t = pi: 3 + 1/2.25.
    let den = from_roots(&[C::new(0.5, 0.0); 2], 1.0);
    let num: Vec<f64> = den
        .iter()
        .enumerate()
        .map(|(i, c)| 3.0 * c + if i == 2 { 1.0 } else { 0.0 })
        .collect();
    let v = check(&num, &den).verdict();
    assert!(v.stable && v.strictly_positive_real);
    // (Re of 1/(e^{jt}-0.5)^2 has its minimum inside (0, pi); compare with sampling.)
    let m = v.min_re.unwrap();
    let s = oracle::sample(&num, &den, &v.poles, &[], &[]);
    assert!((m - s.min).abs() < 1e-8, "{m} vs sampled {}", s.min);
}

// ---------------------------------------------------------------- order 20

#[test]
fn order_20() {
    let mut rng = Rng(20);
    let mut roots = Vec::new();
    for k in 0..10 {
        roots.extend(pair(0.6 + 0.03 * k as f64, 0.15 + 0.29 * k as f64));
    }
    let den = from_roots(&roots, 1.0);
    assert_eq!(den.len(), 21);
    // SPR by construction: 2 + 0.01 * (random numerator) / D, with |N/D| small.
    let small: Vec<f64> = (0..21).map(|_| rng.f64() * 2.0 - 1.0).collect();
    let num: Vec<f64> = den
        .iter()
        .zip(&small)
        .map(|(d, s)| 2.0 * d + 1e-4 * s)
        .collect();
    let v = check(&num, &den).verdict();
    assert!(v.stable && v.strictly_positive_real);
    assert!(v.certificate.is_some(), "order 20 SPR: no certificate");
    // Random numerators: whatever the verdict, it must agree with sampling.
    let mut cases = Vec::new();
    for _ in 0..20 {
        let num: Vec<f64> = (0..21).map(|_| rng.f64() * 2.0 - 1.0).collect();
        cases.push((num, den.clone()));
    }
    // Order 20 with clustered poles (all at about the same angle).
    let mut roots = Vec::new();
    for k in 0..10 {
        roots.extend(pair(0.85 + 0.01 * k as f64, 1.0 + 0.002 * k as f64));
    }
    let den2 = from_roots(&roots, 1.0);
    for _ in 0..10 {
        let num: Vec<f64> = (0..21).map(|_| rng.f64() * 2.0 - 1.0).collect();
        cases.push((num, den2.clone()));
    }
    let (v, r) = verdicts_and_refusals(&cases);
    assert!(v >= cases.len() - 3, "{v} verdicts, {r} refusals");
}

// ---------------------------------------------------------------- cancellation

#[test]
fn near_cancelling_pole_zero_pairs() {
    // H = G (z - p (1 + delta)) / (z - p) with G = (z + 0.5)/(z - 0.2) (SPR):
    // as delta -> 0 the verdict and min_re tend to G's.
    let g = check(&[1.0, 0.5], &[1.0, -0.2]).verdict();
    let gmin = g.min_re.unwrap();
    for &p in &[0.5, -0.9, 0.99] {
        for &delta in &[1e-3, 1e-6, 1e-9, 1e-12] {
            let q = p * (1.0 + delta);
            let num = from_roots(&[C::new(-0.5, 0.0), C::new(q, 0.0)], 1.0);
            let den = from_roots(&[C::new(0.2, 0.0), C::new(p, 0.0)], 1.0);
            match check(&num, &den) {
                Outcome::Verdict(v) => {
                    let m = v.min_re.unwrap();
                    let allowed = 10.0 * delta * p.abs() / (1.0 - p.abs()) + 1e-9;
                    assert!(
                        (m - gmin).abs() <= allowed * gmin.abs().max(1.0),
                        "p {p} delta {delta}: {m} vs {gmin}"
                    );
                    if delta <= 1e-6 {
                        assert!(v.strictly_positive_real, "p {p} delta {delta}");
                    }
                }
                Outcome::Refused(e) => panic!("p {p} delta {delta}: {e}"),
            }
        }
    }
    // Complex pairs nearly cancelled, over a random stable remainder.
    let mut rng = Rng(3);
    let mut cases = Vec::new();
    for _ in 0..30 {
        let zp = pair(0.3 + 0.6 * rng.f64(), 3.0 * rng.f64());
        let eps = rng.logu(-12.0, -4.0).abs();
        let zz = [zp[0] * (1.0 + eps), zp[1] * (1.0 + eps)];
        let den = from_roots(&[zp[0], zp[1], C::new(0.1, 0.0)], 1.0);
        let num = from_roots(&[zz[0], zz[1], C::new(-0.4, 0.0)], 1.0 + rng.f64());
        cases.push((num, den));
    }
    let (v, r) = verdicts_and_refusals(&cases);
    assert!(v >= cases.len() - 1, "{v} verdicts, {r} refusals");
}

// ---------------------------------------------------------------- z^n + c

#[test]
fn high_degree_binomials_are_analysed() {
    // z^n + c: nalgebra's real Schur stalls on these companion matrices; the
    // root finder falls back to Aberth–Ehrlich. Re 1/(e^{jnt} + c) is
    // smallest where e^{jnt} = -1: 1/(c - 1).
    for n in [20usize, 33, 40, 41, 60] {
        for c in [0.5, -0.5, 0.9] {
            let mut den = vec![0.0; n + 1];
            den[0] = 1.0;
            den[n] = c;
            let v = check(&[1.0], &den).verdict();
            assert!(v.stable, "n {n} c {c}");
            assert!(!v.positive_real);
            let want = 1.0 / (c - 1.0);
            let m = v.min_re.unwrap();
            assert!((m - want).abs() < 1e-9, "n {n} c {c}: {m} vs {want}");
            let rad = c.abs().powf(1.0 / n as f64);
            for p in &v.poles {
                assert!((p.norm() - rad).abs() < 1e-10, "n {n} c {c}: pole {p}");
            }
            // 2 + 1/(z^n + c) is SPR (min 2 + 1/(c - 1) > 0 for c < 0.5).
            // (Its certificate solves order-n Stein equations by a Kronecker
            // product, O(n^6): kept to n <= 20 here.)
            if n > 20 {
                continue;
            }
            let num: Vec<f64> = den
                .iter()
                .enumerate()
                .map(|(i, d)| 2.0 * d + if i == n { 1.0 } else { 0.0 })
                .collect();
            let v = check(&num, &den).verdict();
            assert_eq!(
                v.strictly_positive_real,
                2.0 + 1.0 / (c - 1.0) > 0.0,
                "n {n} c {c}"
            );
        }
    }
}
