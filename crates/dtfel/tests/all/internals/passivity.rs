//! src/passivity/mod.rs

use dtfel::lti::{Poly, is_schur};
use dtfel::passivity::SprSettings;
use dtfel::test_support::passivity::{schur_by_discs, stability};
use num_complex::Complex64;

use crate::common::Rng;

/// The root-inclusion discs are a proof, so [`stability`] (which trusts
/// them before the exact recursion) is never confidently wrong: on random
/// polynomials with roots exactly on the circle (factors `z +- 1`,
/// `z^2 +- z + 1`, exact in `f64`), within `10^-s` of it on either side,
/// or anywhere, and with the computed roots also perturbed (poor
/// approximations must widen the discs, not fool them), every settled
/// disc verdict equals the exact Schur–Cohn verdict in big integers.
#[test]
fn schur_discs_never_contradict_the_exact_recursion() {
    let mut rng = Rng::from_state(7);
    let (mut settled, mut open) = (0, 0);
    for case in 0..3000 {
        let n = 1 + case % 12;
        let mut p = Poly::constant(1.0);
        let mut deg = 0;
        while deg < n {
            let u = rng.unit();
            let f: Vec<f64> = if u < 0.15 {
                // Exactly on the circle.
                match (rng.unit() * 4.0) as usize {
                    0 => vec![1.0, -1.0],
                    1 => vec![1.0, 1.0],
                    2 => vec![1.0, -1.0, 1.0],
                    _ => vec![1.0, 1.0, 1.0],
                }
            } else {
                let s = 1 + (rng.unit() * 15.0) as i32;
                let r = match (rng.unit() * 3.0) as usize {
                    0 => 1.0 - 10f64.powi(-s),
                    1 => 1.0 + 10f64.powi(-s),
                    _ => 1.4 * rng.unit(),
                };
                if rng.unit() < 0.5 {
                    let a = std::f64::consts::PI * rng.unit();
                    vec![1.0, -2.0 * r * a.cos(), r * r]
                } else {
                    vec![1.0, if rng.unit() < 0.5 { -r } else { r }]
                }
            };
            deg += f.len() - 1;
            p = p.mul(&Poly::new(f).unwrap());
        }
        let Ok(mut roots) = p.roots() else { continue };
        if case % 3 == 0 {
            let e = 10f64.powi(-(4 + (rng.unit() * 10.0) as i32));
            for z in &mut roots {
                *z += Complex64::new(e * (rng.unit() - 0.5), e * (rng.unit() - 0.5));
            }
        }
        let truth = is_schur(&p);
        match schur_by_discs(&p, &roots) {
            Some(b) => {
                settled += 1;
                assert_eq!(b, truth, "{:?} roots {roots:?}", p.coeffs());
            }
            None => open += 1,
        }
        let st = stability(&p, &roots, &SprSettings::default());
        assert!(!st.stable || truth, "{:?} called stable", p.coeffs());
        // A stable verdict is missed only for roots within the band.
        if truth && !st.stable {
            assert!(
                roots.iter().any(|z| (z.norm() - 1.0).abs() <= 1e-9),
                "{:?}",
                p.coeffs()
            );
        }
    }
    assert!(
        settled > 1000 && open > 50,
        "settled {settled}, open {open}"
    );
}

/// The issue's `(z - 1)(z + 0.875)(z + 0.625)`: never Schur, by the discs
/// or the fallback.
#[test]
fn root_exactly_on_the_circle_is_not_schur() {
    let p = Poly::new(vec![1.0, 0.5, -0.953125, -0.546875]).unwrap();
    let roots = p.roots().unwrap();
    assert_ne!(schur_by_discs(&p, &roots), Some(true));
    assert!(!stability(&p, &roots, &SprSettings::default()).stable);
}
