//! src/passivity/frequency.rs

use dtfel::lti::Poly;
use dtfel::test_support::frequency::*;
use dtfel::test_support::roots;
use num_complex::Complex64;
use std::f64::consts::PI;

use crate::common::Rng;

/// The series, roots and enclosure `real_part_extrema` would use.
fn enclose(num: &Poly, den: &Poly) -> (Vec<Complex64>, Option<Vec<Enclosed>>) {
    let (n_asc, d_asc) = (num.ascending(), den.ascending());
    let (s, a, b) = critical_series(&n_asc, &d_asc);
    let roots = roots::chebyshev_roots(&s).unwrap();
    let crit = certify(&n_asc, &d_asc, a, b, &s, &roots);
    (roots, crit)
}

/// A random stable system of order `n` (poles up to radius 0.995, often
/// near the circle), with a random numerator of degree `n`.
fn random_system(rng: &mut Rng, n: usize) -> (Poly, Poly) {
    let mut poles = Vec::new();
    while poles.len() < n {
        let r = if rng.unit() < 0.4 {
            rng.uniform(0.8, 0.995)
        } else {
            rng.uniform(0.0, 0.95)
        };
        if n - poles.len() >= 2 && rng.unit() < 0.5 {
            let p = Complex64::from_polar(r, rng.uniform(0.02, PI - 0.02));
            poles.push(p);
            poles.push(p.conj());
        } else {
            let sign = if rng.unit() < 0.5 { -1.0 } else { 1.0 };
            poles.push(Complex64::new(sign * r, 0.0));
        }
    }
    let den = Poly::from_roots(&poles, 1.0);
    let num = Poly::new((0..=n).map(|_| rng.uniform(-1.0, 1.0)).collect::<Vec<_>>()).unwrap();
    (num, den)
}

/// Wherever the enclosure succeeds, its minimum equals the seeded
/// search's (which polishes every root, pole seed and sample seed), to
/// 1e-12 of the scale; and the enclosures bracket every critical point a
/// sampling of the slope finds.
#[test]
fn enclosed_minimum_equals_seeded_search() {
    let mut rng = Rng::from_state(7);
    let mut enclosed = 0;
    for i in 0..1500 {
        let (num, den) = random_system(&mut rng, 1 + i % 8);
        let poles = den.roots().unwrap();
        let (roots, crit) = enclose(&num, &den);
        let Some(crit) = crit else { continue };
        enclosed += 1;
        let c = extrema_certified(&num, &den, &crit);
        let s = extrema_seeded(&num, &den, &roots, &pole_seeds(&poles));
        let scale = c.max.abs().max(c.min.abs());
        assert!(
            (c.min - s.min).abs() <= 1e-12 * scale,
            "enclosed {c:?} vs seeded {s:?} for {num:?} / {den:?}"
        );
        // Every sign change of the slope on a 2000-point grid is
        // bracketed by an enclosure.
        let m = 2000;
        let at = |j: usize| PI * j as f64 / m as f64;
        let slope = |j: usize| re_h_derivatives(&num, &den, at(j)).1;
        let noise = 1e-9 * scale;
        for j in 0..m {
            let (g0, g1) = (slope(j), slope(j + 1));
            if g0.abs() > noise && g1.abs() > noise && (g0 > 0.0) != (g1 > 0.0) {
                assert!(
                    crit.iter().any(|e| e.hi >= at(j) && e.lo <= at(j + 1)),
                    "slope changes sign in [{}, {}], not enclosed: {crit:?}",
                    at(j),
                    at(j + 1)
                );
            }
        }
    }
    // Most of them are proven (the rest take the seeded search).
    assert!(enclosed > 1000, "only {enclosed} of 1500 enclosed");
}

/// A double critical point (`Re H = (cos theta - x0)^4 + 1`, so `s` has a
/// triple root) cannot be enclosed: the discs touch, and the seeded
/// search decides.
#[test]
fn multiple_critical_point_is_left_to_the_seeded_search() {
    // H(z) = sum_k t_k z^-k has Re H = sum_k t_k cos(k theta), so with
    // t the Chebyshev coefficients of (x - x0)^4 + 1 it is that quartic.
    let x0: f64 = 0.3;
    let t = [
        x0.powi(4) + 3.0 * x0 * x0 + 3.0 / 8.0 + 1.0,
        -4.0 * x0.powi(3) - 3.0 * x0,
        3.0 * x0 * x0 + 0.5,
        -x0,
        1.0 / 8.0,
    ];
    let num = Poly::new(t.to_vec()).unwrap();
    let den = Poly::new(vec![1.0, 0.0, 0.0, 0.0, 0.0]).unwrap();
    for theta in [0.2_f64, 1.0, 2.5] {
        let want = (theta.cos() - x0).powi(4) + 1.0;
        assert!((re_h(&num, &den, theta) - want).abs() < 1e-14);
    }
    let (_, crit) = enclose(&num, &den);
    assert!(crit.is_none());
    let ext = real_part_extrema(&num, &den, &[]).unwrap();
    assert!((ext.min - 1.0).abs() <= 1e-12);
    assert!((ext.theta_at_min - x0.acos()).abs() <= 1e-3);
}

/// The paper's S1 gains and a clean fourth-order system are enclosed.
#[test]
fn ordinary_systems_are_enclosed() {
    // G = (z + 0.8) / (z^2 + z + 0.8) (K = [0.8, 1.0]).
    let num = Poly::new(vec![1.0, 0.8]).unwrap();
    let den = Poly::new(vec![1.0, 1.0, 0.8]).unwrap();
    let (_, crit) = enclose(&num, &den);
    assert!(crit.is_some());
    let p = [
        Complex64::from_polar(0.7, 0.5),
        Complex64::from_polar(0.7, -0.5),
        Complex64::from_polar(0.5, 2.0),
        Complex64::from_polar(0.5, -2.0),
    ];
    let den = Poly::from_roots(&p, 1.0);
    let num = Poly::new(vec![0.3, -0.2, 0.5, 0.1, 1.0]).unwrap();
    let (_, crit) = enclose(&num, &den);
    assert!(crit.is_some());
}
