//! Issue 11, "Margins that hold": every design margin is a proven lower bound
//! of the radius of the ball of gain vectors satisfying the requirement, for
//! every requirement and feedthrough rule, and is not absurdly small.
//!
//! Each check classifies gain vectors by the exact verdicts (`dtfel gains`'s
//! analysis: Schur–Cohn / Jury in integers, the root-based PR/SPR decision,
//! the paper's `d` as the exact rational it is), independently of the margin
//! code.

use super::common::{Rng, random_schur_gains};
use dtfel::gains::design::{
    DesignSettings, MarginKind, Requirement, design, margin, satisfies, schur_distance,
    schur_distance_estimate,
};
use dtfel::gains::{ErrorModel, Feedthrough};
use dtfel::passivity::{Certified, SprSettings};

/// The requirement holds at `k`, by the exact analysis (an undecided
/// verdict does not count as holding).
fn holds(k: &[f64], choice: Feedthrough, req: Requirement) -> bool {
    let Ok(model) = ErrorModel::new(k) else {
        return false;
    };
    if req == Requirement::Schur {
        return model.is_schur();
    }
    let settings = SprSettings {
        certificate: false,
        ..SprSettings::default()
    };
    let Ok(a) = model.analyse(choice, &settings) else {
        return false;
    };
    if !a.schur || matches!(a.verdict.certified, Certified::Undecided(_)) {
        return false;
    }
    match req {
        Requirement::Pr => a.verdict.positive_real,
        Requirement::Spr => a.verdict.strictly_positive_real,
        Requirement::Schur => true,
    }
}

/// Points at distance `r` from `k`: both directions of every axis, then
/// `random` uniformly random directions.
fn sphere(rng: &mut Rng, k: &[f64], r: f64, random: usize) -> Vec<Vec<f64>> {
    let m = k.len();
    let mut out = Vec::new();
    for i in 0..m {
        for s in [1.0, -1.0] {
            let mut p = k.to_vec();
            p[i] += s * r;
            out.push(p);
        }
    }
    while out.len() < 2 * m + random {
        // Normal directions from Box–Muller pairs.
        let u: Vec<f64> = (0..m)
            .map(|_| {
                let (a, b) = (rng.unit().max(1e-300), rng.unit());
                (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
            })
            .collect();
        let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        if n > 1e-9 {
            out.push(k.iter().zip(&u).map(|(a, b)| a + r * b / n).collect());
        }
    }
    out
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

/// Every requirement and feedthrough rule `dtfel design` accepts.
fn cases() -> Vec<(Requirement, Feedthrough)> {
    let spr = Feedthrough::Spr {
        margin: dtfel::gains::DEFAULT_SPR_MARGIN,
    };
    vec![
        (Requirement::Schur, spr),
        (Requirement::Pr, spr),
        (Requirement::Spr, spr),
        (Requirement::Pr, Feedthrough::Paper),
        (Requirement::Pr, Feedthrough::Value(1.0)),
        (Requirement::Spr, Feedthrough::Value(1.0)),
    ]
}

/// For random gains (m = 2..6) satisfying each requirement: every sampled
/// point at 0.999 times the margin (the axes and random directions)
/// satisfies it by the exact verdict, and some point at 3 times the margin
/// fails (the margin is not absurdly small).
#[test]
fn margins_hold_on_their_sphere_and_are_not_absurdly_small() {
    let mut rng = Rng::new(1111);
    for (req, choice) in cases() {
        let mut tested = 0;
        let mut attempts = 0;
        while tested < 10 && attempts < 400 {
            attempts += 1;
            let m = 2 + tested % 5;
            let (k, _) = random_schur_gains(&mut rng, m, 0.75);
            if !satisfies(&k, choice, req) {
                assert_eq!(margin(&k, choice, req), 0.0, "{k:?}");
                continue;
            }
            let r = margin(&k, choice, req);
            if r <= 1e-6 {
                continue;
            }
            tested += 1;
            for p in sphere(&mut rng, &k, 0.999 * r, 40) {
                assert!(
                    holds(&p, choice, req),
                    "{req:?} d = {}: {p:?} at {} of {k:?} (margin {r}) fails",
                    choice.label(),
                    0.999 * r
                );
            }
            let outside = sphere(&mut rng, &k, 3.0 * r, 400);
            assert!(
                outside.iter().any(|p| !holds(p, choice, req)),
                "{req:?} d = {}: margin {r} of {k:?}: nothing fails at 3x",
                choice.label()
            );
        }
        assert_eq!(tested, 10, "{req:?} d = {}", choice.label());
    }
}

/// The designs themselves (m = 2..4): the margin holds on its sphere for
/// each requirement and feedthrough rule, says what it is, and issue 11's
/// counter-example (0.277 from the m = 4, d = 1 design, not PR; the old
/// margin claimed 0.370) stays outside it.
#[test]
fn designed_margins_hold() {
    let mut rng = Rng::new(2222);
    let k_star = [
        0.2263502342860926,
        -0.1905777970896513,
        0.10491877240640993,
        0.1743420942320359,
    ];
    assert!(!holds(&k_star, Feedthrough::Value(1.0), Requirement::Pr));
    for (i, (req, choice)) in cases().into_iter().enumerate() {
        let m = 2 + i % 3;
        let m = if matches!(choice, Feedthrough::Value(_)) && req == Requirement::Pr {
            4
        } else {
            m
        };
        let found = design(&DesignSettings::new(m, choice, req)).unwrap();
        let kind = MarginKind::of(choice, req);
        assert_eq!(found.margin_kind, kind);
        assert_eq!(
            kind == MarginKind::SchurDistance,
            req == Requirement::Schur || matches!(choice, Feedthrough::Spr { .. })
        );
        assert!(found.margin > 0.0);
        assert!(holds(&found.gains, choice, req));
        for p in sphere(&mut rng, &found.gains, 0.999 * found.margin, 60) {
            assert!(
                holds(&p, choice, req),
                "{req:?} d = {}: {p:?} in the designed ball fails",
                choice.label()
            );
        }
        if m == 4 && choice == Feedthrough::Value(1.0) && req == Requirement::Pr {
            assert!(found.margin < distance(&found.gains, &k_star));
        }
    }
}

/// The Schur distance against an independent closed form: for m = 2 the
/// Schur region is the triangle `|K1| < 1`, `|K2| < 1 + K1`, so the distance
/// is the least distance to its three edge lines. The proven margin is
/// below it and within 1e-8 relative of it.
#[test]
fn schur_distance_matches_the_triangle_for_two_taps() {
    let mut rng = Rng::new(3333);
    for _ in 0..200 {
        let k1 = rng.uniform(-0.999, 0.999);
        let k2 = rng.uniform(-(1.0 + k1), 1.0 + k1) * 0.999;
        let truth = (1.0 - k1)
            .min((1.0 + k1 - k2) / 2f64.sqrt())
            .min((1.0 + k1 + k2) / 2f64.sqrt());
        let r = schur_distance(&[k1, k2]);
        assert!(
            r <= truth * (1.0 + 1e-14) && r >= truth * (1.0 - 1e-8),
            "({k1}, {k2}): {r} vs {truth}"
        );
    }
}

/// The Schur distance is never above the distance to any gain vector with a
/// root on the circle (dense angles, each a least-norm correction computed
/// here) and within 1e-6 of the least of them (random m = 2..8).
#[test]
fn schur_distance_is_below_every_circle_root_and_tight() {
    let mut rng = Rng::new(4444);
    for case in 0..60 {
        let m = 2 + case % 7;
        let (k, _) = random_schur_gains(&mut rng, m, 0.9);
        let r = schur_distance(&k);
        let dense = dense_schur_distance(&k, 40_000);
        assert!(r <= dense * (1.0 + 1e-12), "{k:?}: {r} vs {dense}");
        assert!(r >= dense * (1.0 - 1e-6), "{k:?}: {r} vs {dense}");
    }
}

/// The least-norm distance from `k` to the gain vectors with a root at
/// `e^{jw}`, least over `n` angles on `(0, pi)` and the real points.
fn dense_schur_distance(k: &[f64], n: usize) -> f64 {
    let m = k.len();
    let p_at = |z: f64| {
        z.powi(m as i32)
            + k.iter()
                .enumerate()
                .map(|(i, c)| c * z.powi(i as i32))
                .sum::<f64>()
    };
    let mut best = p_at(1.0).abs().min(p_at(-1.0).abs()) / (m as f64).sqrt();
    for j in 1..n {
        let w = std::f64::consts::PI * j as f64 / n as f64;
        // Solve B delta = -r for the least-norm delta: B rows (cos iw), (sin iw).
        let (mut rc, mut rs) = ((m as f64 * w).cos(), (m as f64 * w).sin());
        let (mut a11, mut a12, mut a22) = (0.0, 0.0, 0.0);
        for (i, c) in k.iter().enumerate() {
            let (ci, si) = ((i as f64 * w).cos(), (i as f64 * w).sin());
            rc += c * ci;
            rs += c * si;
            a11 += ci * ci;
            a12 += ci * si;
            a22 += si * si;
        }
        let det = a11 * a22 - a12 * a12;
        // lambda = (B B^T)^-1 r, |delta|^2 = r . lambda.
        let l1 = (a22 * rc - a12 * rs) / det;
        let l2 = (a11 * rs - a12 * rc) / det;
        best = best.min((rc * l1 + rs * l2).max(0.0).sqrt());
    }
    best
}

/// The old Schur distance (720 angles refined by golden-section search
/// around the best four) overestimated where a narrow dip of the distance
/// lies between grid points away from the best four: here by 4.6 %
/// (found by a random search over gains with roots near the circle). The
/// proven distance lies below the dense least-norm distance; the old one
/// (kept as the optimiser's estimate) above it.
#[test]
fn old_grid_schur_distance_overestimated() {
    let k = [
        0.10956355818861861,
        0.9571774111974913,
        2.6703553816790273,
        4.735331546645342,
        6.648398960943882,
        7.5973000053210145,
        6.727663723308658,
        4.993626424431143,
        2.962503140440141,
    ];
    let dense = dense_schur_distance(&k, 400_000);
    let old = schur_distance_estimate(&k);
    let new = schur_distance(&k);
    assert!(old > dense * 1.01, "old {old} vs dense {dense}");
    assert!(new <= dense * (1.0 + 1e-12), "new {new} vs dense {dense}");
    assert!(new >= dense * (1.0 - 1e-6), "new {new} vs dense {dense}");
}
