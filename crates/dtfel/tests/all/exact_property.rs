//! Property tests of the certified verdicts (issue 11, issue 12): random
//! systems with poles pushed to radius `1 - 10^-s` (`s = 6..12`) and degree
//! up to 40, checked against the rational checker of `exact_check`; and
//! the verdict's invariance under scaling `(N, D)` by `2^-1000 .. 2^1000`.

use super::common::Rng;
use super::exact_check;
use dtfel::lti::{Complex64, Poly, TransferFunction};
use dtfel::passivity::{Certified, SprSettings, analyse};
use std::f64::consts::PI;

/// A random system of degree `n`: poles a mix of real ones and pairs, some
/// pushed to radius `1 - 10^-s`, some (one case in eight) outside; the
/// numerator random, or the denominator perturbed (often SPR), or the
/// all-pass form `D + a D*` (SPR for `|a| < 1`, of either sign of margin).
fn random_system(rng: &mut Rng, n: usize) -> (Vec<f64>, Vec<f64>) {
    let s = rng.int(6, 12) as i32;
    let near = 1.0 - 10f64.powi(-s);
    let unstable = rng.coin(0.125);
    let mut poles = Vec::new();
    while poles.len() < n {
        let r = if rng.coin(0.35) {
            near
        } else if unstable && poles.is_empty() {
            rng.uniform(1.01, 1.5)
        } else {
            rng.uniform(0.0, 0.95)
        };
        if n - poles.len() >= 2 && rng.coin(0.6) {
            let p = Complex64::from_polar(r, rng.uniform(0.01, PI - 0.01));
            poles.push(p);
            poles.push(p.conj());
        } else {
            poles.push(Complex64::new(r * rng.sign(), 0.0));
        }
    }
    let den = Poly::from_roots(&poles, 1.0).coeffs().to_vec();
    let num: Vec<f64> = match rng.int(0, 2) {
        0 => (0..=n).map(|_| rng.uniform(-1.0, 1.0)).collect(),
        1 => den
            .iter()
            .map(|c| c * (1.0 + rng.uniform(-0.05, 0.05)) + rng.uniform(-1e-3, 1e-3))
            .collect(),
        _ => {
            let a = rng.uniform(-1.2, 1.2);
            den.iter()
                .zip(den.iter().rev())
                .map(|(x, y)| x + a * y)
                .collect()
        }
    };
    (num, den)
}

#[test]
fn certified_verdicts_are_never_wrong_near_the_circle() {
    let mut rng = Rng::new(11);
    let (mut exact, mut tolerance, mut undecided, mut skipped) = (0, 0, 0, 0);
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    for case in 0..100 {
        // Mostly small orders, a tail up to 40 (the checker's rational Sturm
        // chains take seconds there).
        let n = if case % 25 == 0 {
            rng.int(20, 40)
        } else {
            rng.int(1, 12)
        };
        let (num, den) = random_system(&mut rng, n);
        let h = TransferFunction::new(&num, &den).unwrap();
        let Ok(v) = analyse(&h, &settings) else {
            undecided += 1;
            continue;
        };
        let Some(truth) = exact_check::truth(&num, &den) else {
            skipped += 1;
            continue;
        };
        let what = format!("case {case}: num {num:?} den {den:?}");
        assert_eq!(v.stable, truth.0, "stability (always exact): {what}");
        match &v.certified {
            Certified::Exact => {
                assert_eq!(
                    (v.positive_real, v.strictly_positive_real),
                    (truth.1, truth.2),
                    "exact verdict wrong: {what}"
                );
                exact += 1;
            }
            Certified::Tolerance(t) => {
                // PR and not SPR up to t: the exact answer is PR/SPR or
                // not PR, but within t of the boundary (not checkable by
                // the sign alone); the flags must say "PR, not SPR".
                assert!(v.positive_real && !v.strictly_positive_real, "{what}");
                assert!(*t > 0.0);
                tolerance += 1;
            }
            Certified::Undecided(reason) => {
                assert!(!reason.is_empty());
                undecided += 1;
            }
        }
    }
    eprintln!("exact {exact}, tolerance {tolerance}, undecided {undecided}, skipped {skipped}");
    assert!(exact >= 80, "only {exact} of 100 certified exact");
}

#[test]
fn verdict_is_invariant_under_power_of_two_scaling() {
    let mut rng = Rng::new(12);
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let mut checked = 0;
    for _ in 0..24 {
        let n = rng.int(1, 6);
        let (num, den) = random_system(&mut rng, n);
        let h = TransferFunction::new(&num, &den).unwrap();
        let Ok(base) = analyse(&h, &settings) else {
            continue;
        };
        for k in (-1000..=1000)
            .step_by(125)
            .chain([rng.int(0, 2000) as i32 - 1000])
        {
            let c = 2f64.powi(k);
            let scale = |v: &[f64]| v.iter().map(|x| x * c).collect::<Vec<_>>();
            let (sn, sd) = (scale(&num), scale(&den));
            // Only exact scalings: every scaled coefficient normal (or zero).
            if sn.iter().chain(&sd).any(|x| *x != 0.0 && !x.is_normal()) {
                continue;
            }
            let hs = TransferFunction::new(&sn, &sd).unwrap();
            let v = analyse(&hs, &settings).unwrap();
            assert_eq!(
                (v.stable, v.positive_real, v.strictly_positive_real),
                (base.stable, base.positive_real, base.strictly_positive_real),
                "c = 2^{k}: num {num:?} den {den:?}"
            );
            assert_eq!(v.certified.label(), base.certified.label(), "c = 2^{k}");
            checked += 1;
        }
    }
    assert!(checked > 200, "{checked}");
}
