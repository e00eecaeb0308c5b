//! "Never confidently wrong" (issue 11 items 1–4, issue 12's scale cases):
//! each case that used to get a confident wrong answer, with the truth
//! computed here from the maths (all-pass constructions, exact roots) or by
//! the rational checker of `exact_check`.

use super::exact_check;
use dtfel::gains::{ErrorModel, Feedthrough};
use dtfel::lti::{Complex64, Poly, TransferFunction, is_schur};
use dtfel::passivity::{Certified, SprSettings, analyse};

/// Monic polynomial (descending) with the given real roots and `z^2 - z + 1`
/// factors (roots `e^{+-j pi/3}`, on the circle); exact in `f64` for these
/// small dyadic roots.
fn monic(real: &[f64], unit_pairs: usize) -> Vec<f64> {
    let mut c = vec![1.0];
    let mul = |c: &[f64], f: &[f64]| {
        let mut out = vec![0.0; c.len() + f.len() - 1];
        for (i, a) in c.iter().enumerate() {
            for (j, b) in f.iter().enumerate() {
                out[i + j] += a * b;
            }
        }
        out
    };
    for &r in real {
        c = mul(&c, &[1.0, -r]);
    }
    for _ in 0..unit_pairs {
        c = mul(&c, &[1.0, -1.0, 1.0]);
    }
    c
}

/// Gains `K1..Km` of the error model whose characteristic polynomial is `c`.
fn gains_of(c: &[f64]) -> Vec<f64> {
    c[1..].iter().rev().copied().collect()
}

#[test]
fn schur_flag_with_an_eigenvalue_exactly_on_the_circle() {
    // The issue's case: (z - 1)(z + 0.875)(z + 0.625).
    let k = [-0.546875, -0.953125, 0.5];
    assert_eq!(gains_of(&monic(&[1.0, -0.875, -0.625], 0)), k);
    let cases: Vec<Vec<f64>> = vec![
        monic(&[1.0, -0.875, -0.625], 0),
        monic(&[-1.0, 0.5, -0.25], 0),
        monic(&[1.0, -0.875, -0.625, 0.75], 0),
        monic(&[0.5, -0.25], 1),
        monic(&[-1.0, 0.5, -0.25, 0.75, -0.625], 0),
        monic(&[0.5, 0.75, -0.875], 1),
        monic(&[-0.25, -0.875], 2),
        monic(&[1.0, -1.0, 0.5, 0.25, -0.75, 0.125], 0),
    ];
    for c in cases {
        let m = c.len() - 1;
        assert!((3..=6).contains(&m));
        let model = ErrorModel::new(&gains_of(&c)).unwrap();
        assert!(!model.is_schur(), "m = {m}: {c:?} called Schur");
        assert!(!is_schur(&Poly::new(c.clone()).unwrap()));
        let a = model
            .analyse(Feedthrough::Value(1.0), &SprSettings::default())
            .unwrap();
        assert!(!a.schur && !a.verdict.stable, "{c:?}");
        assert!(!a.verdict.strictly_positive_real);
        if let Some(t) = a.theorem2 {
            assert!(!t.i_schur, "Theorem 2 (i) holds for {c:?}");
        }
    }
}

/// `H = 2 + D*(z) / D(z)` (`D*` the reverse of `D`): `D* / D` is all-pass
/// on the circle and its phase winds, so `min Re H = 1` exactly and `H` is
/// SPR whenever `D` is Schur. `D`'s coefficients are rounded to multiples
/// of `2^(E - 51)` (`2^E` above the largest), so that `N = 2 D + D*` is
/// exact in `f64` (checked in rationals).
fn allpass_system(poles: &[Complex64]) -> Option<TransferFunction> {
    let d = Poly::from_roots(poles, 1.0);
    let top = d.coeffs().iter().fold(0.0_f64, |a, c| a.max(c.abs()));
    let unit = 2f64.powi(top.log2().floor() as i32 + 1 - 51);
    let d: Vec<f64> = d
        .coeffs()
        .iter()
        .map(|c| (c / unit).round() * unit)
        .collect();
    let n: Vec<f64> = d
        .iter()
        .zip(d.iter().rev())
        .map(|(a, b)| 2.0 * a + b)
        .collect();
    for (i, v) in n.iter().enumerate() {
        let want = exact_check::q(2.0) * exact_check::q(d[i]) + exact_check::q(d[d.len() - 1 - i]);
        assert_eq!(exact_check::q(*v), want, "N = 2 D + D* rounded");
    }
    // The rounded D must still be Schur (checked exactly).
    exact_check::schur(&exact_check::asc(&d)).then(|| TransferFunction::new(&n, &d).unwrap())
}

fn assert_spr_with_min_one(h: &TransferFunction, what: &str) {
    let v = analyse(h, &SprSettings::default()).unwrap();
    assert!(v.stable, "{what}: not stable");
    assert_eq!(v.certified, Certified::Exact, "{what}");
    assert!(v.positive_real && v.strictly_positive_real, "{what}: {v:?}");
    let m = v.min_re.expect("finite minimum");
    assert!((m - 1.0).abs() <= 1e-10, "{what}: min_re {m}, truth 1");
}

#[test]
fn near_circle_pole_pair_is_spr_with_the_right_minimum() {
    for s in [6, 8, 10, 12] {
        let r = 1.0 - 10f64.powi(-s);
        let p = Complex64::from_polar(r, 1.1);
        let mut poles = vec![p, p.conj()];
        poles.extend([Complex64::new(-0.3, 0.0), Complex64::new(0.6, 0.0)]);
        let h = allpass_system(&poles).expect("Schur after rounding");
        assert_spr_with_min_one(&h, &format!("pair at 1 - 1e-{s}"));
    }
}

#[test]
fn repeated_near_circle_pairs_are_spr_with_the_right_minimum() {
    let mut done = 0;
    for s in [4, 5, 6, 7] {
        let p = Complex64::from_polar(1.0 - 10f64.powi(-s), 2.0);
        let poles = vec![p, p.conj(), p, p.conj()];
        let Some(h) = allpass_system(&poles) else {
            continue;
        };
        assert_spr_with_min_one(&h, &format!("double pair at 1 - 1e-{s}"));
        done += 1;
    }
    assert!(
        done >= 2,
        "only {done} double pairs stayed Schur after rounding"
    );
}

#[test]
fn degree_64_clustered_poles_are_spr_with_the_right_minimum() {
    let mut done = 0;
    // The first configuration whose rounded denominator stays Schur (the
    // exact path on a degree-64 R(x) takes seconds: one is enough).
    for (radius, spread) in [(0.8, 2.6), (0.7, 2.6), (0.6, 2.8)] {
        let mut poles = Vec::new();
        for i in 0..32 {
            // Clusters of four pairs, 0.002 apart in radius.
            let a = 0.2 + spread * (i / 4) as f64 / 8.0 + 0.01 * (i % 4) as f64;
            let p = Complex64::from_polar(radius - 0.002 * (i % 4) as f64, a);
            poles.push(p);
            poles.push(p.conj());
        }
        let Some(h) = allpass_system(&poles) else {
            eprintln!("radius {radius}: not Schur after rounding");
            continue;
        };
        assert_eq!(h.den().degree(), 64);
        assert_spr_with_min_one(&h, &format!("64 poles clustered at radius {radius}"));
        done += 1;
        break;
    }
    assert!(
        done > 0,
        "no clustered denominator stayed Schur after rounding"
    );
}

/// The issue's own example (a pole pair at radius 1 - 1e-8): SPR, exactly,
/// and `min_re` positive and a minimum of the exact `Re H` nearby.
#[test]
fn issue_example_near_circle_pair() {
    let num = [
        894268.9653678215,
        2781271.6619468024,
        3242733.9635538952,
        1269136.8535331062,
        -410253.23804226075,
        -370175.58942578663,
    ];
    let den = [
        1.0,
        3.110107805663607,
        3.62613103128528,
        1.4191890543460368,
        -0.45876181107185665,
        -0.4139444007222871,
    ];
    let h = TransferFunction::new(&num, &den).unwrap();
    let v = analyse(&h, &SprSettings::default()).unwrap();
    assert_eq!(exact_check::truth(&num, &den), Some((true, true, true)));
    assert!(
        v.stable && v.positive_real && v.strictly_positive_real,
        "{v:?}"
    );
    assert_eq!(v.certified, Certified::Exact);
    let m = v.min_re.unwrap();
    assert!(m > 0.0);
    // Exact Re H = R(x) / Q(x) at the reported angle and around it.
    let (n, d) = (exact_check::asc(&num), exact_check::asc(&den));
    let r = exact_check::re_numerator(&n, &d);
    let q = exact_check::re_numerator(&d, &d);
    let at = |x: f64| {
        let x = exact_check::q(x);
        let v = exact_check::eval(&r, &x) / exact_check::eval(&q, &x);
        num_traits::ToPrimitive::to_f64(&v).unwrap()
    };
    // (theta_at_min is the argmin rounded to an angle; within the dip's
    // width of 1e-8 rad that rounding moves Re H by about 1e-10 of m.)
    let x0 = v.theta_at_min.unwrap().cos();
    assert!((at(x0) - m).abs() <= 1e-9 * m.abs(), "{} vs {m}", at(x0));
    for k in 1..=40 {
        let dx = 1e-16 * 1.6f64.powi(k);
        for x in [x0 - dx, x0 + dx] {
            if (-1.0..=1.0).contains(&x) {
                assert!(
                    at(x) >= m * (1.0 - 1e-10),
                    "Re H({x}) = {} below {m}",
                    at(x)
                );
            }
        }
    }
}

/// Issue 12: normalising `1e-200 / (1e200 z + 0.5)` underflowed the
/// numerator to zero (then PR); `Re H` is negative at `theta = pi`.
#[test]
fn tiny_numerator_over_huge_denominator_is_not_pr() {
    let h = TransferFunction::new(&[1e-200], &[1e200, 0.5]).unwrap();
    let v = analyse(&h, &SprSettings::default()).unwrap();
    assert!(v.stable);
    assert!(!v.positive_real && !v.strictly_positive_real, "{v:?}");
    assert_eq!(v.certified, Certified::Exact);
    assert_eq!(
        exact_check::truth(&[1e-200], &[1e200, 0.5]),
        Some((true, false, false))
    );
}

/// The paper's `d = c (A + I)^-1 b` puts `Re H(-1) = 0` exactly; decided
/// with that exact `d`, a PR point of the S1 region is PR and not SPR
/// `exact`ly, whichever side the rounded `d` falls.
#[test]
fn paper_feedthrough_touches_zero_exactly() {
    let mut exact = 0;
    for &(kp, kd) in &[
        (0.1, 0.3),
        (0.2, 0.5),
        (0.05, 0.2),
        (0.3, 0.9),
        (0.15, 0.45),
    ] {
        let a = ErrorModel::new(&[kp, kd])
            .unwrap()
            .analyse(Feedthrough::Paper, &SprSettings::default())
            .unwrap();
        let v = &a.verdict;
        assert!(!v.strictly_positive_real);
        if v.positive_real {
            assert_eq!(v.certified, Certified::Exact, "({kp}, {kd})");
            assert_eq!(v.min_re, Some(0.0));
            exact += 1;
        }
    }
    assert!(exact > 0, "no PR point among the cases");
}

/// Issue 11 item 4: with a fixed d the margin claimed up to 37 % more than
/// the true radius. Now a proven lower bound: every point of the ball
/// (dense random sampling, its surface included) satisfies the requirement.
#[test]
fn fixed_d_margin_is_never_larger_than_the_radius() {
    use dtfel::gains::design::{Requirement, fixed_d_margin, satisfies};
    let mut rng = super::common::Rng::new(4);
    let mut tested = 0;
    for case in 0..24 {
        let m = 2 + case % 3;
        let (gains, _) = super::common::random_schur_gains(&mut rng, m, 0.7);
        let d = [0.5, 1.0, 2.0][case % 3];
        let req = if case % 2 == 0 {
            Requirement::Pr
        } else {
            Requirement::Spr
        };
        let choice = Feedthrough::Value(d);
        if !satisfies(&gains, choice, req) {
            assert!(fixed_d_margin(&gains, d, req) <= 0.0, "{gains:?} d {d}");
            continue;
        }
        let rho = fixed_d_margin(&gains, d, req);
        if rho == 0.0 {
            continue;
        }
        tested += 1;
        for i in 0..300 {
            let mut u: Vec<f64> = (0..m).map(|_| rng.uniform(-1.0, 1.0)).collect();
            let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
            let t = if i % 3 == 0 {
                1.0
            } else {
                rng.unit().powf(1.0 / m as f64)
            };
            for x in &mut u {
                *x *= rho * t / n;
            }
            let k: Vec<f64> = gains.iter().zip(&u).map(|(a, b)| a + b).collect();
            assert!(
                satisfies(&k, choice, req),
                "{k:?} at {} of {gains:?} (margin {rho}) fails {req:?} with d = {d}",
                rho * t
            );
        }
    }
    assert!(tested >= 8, "{tested}");
}

/// Issue 11 item 4's counter-example: `dtfel design --taps 4 --require pr
/// --d 1` claimed a margin of 0.370 while `K*` below, 0.277 from the design,
/// is not PR with `d = 1`. The design's margin is now a proven lower bound:
/// below the distance to `K*` (which still fails), and every sampled point of
/// the ball (random directions, radius just below the margin, and inside)
/// is Schur and PR with `d = 1` by the exact verdict.
#[test]
fn design_m4_d1_margin_excludes_the_issue_counter_example() {
    use dtfel::gains::design::{DesignSettings, MarginKind, Requirement, design, satisfies};
    let k_star = [
        0.2263502342860926,
        -0.1905777970896513,
        0.10491877240640993,
        0.1743420942320359,
    ];
    let choice = Feedthrough::Value(1.0);
    assert!(!satisfies(&k_star, choice, Requirement::Pr));
    let d = design(&DesignSettings::new(4, choice, Requirement::Pr)).unwrap();
    assert_eq!(d.margin_kind, MarginKind::ProvenLowerBound);
    let dist = d
        .gains
        .iter()
        .zip(&k_star)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        .sqrt();
    assert!(
        d.margin > 0.0 && d.margin < dist,
        "margin {} vs {dist}",
        d.margin
    );
    let mut rng = super::common::Rng::new(44);
    for i in 0..400 {
        let mut u: Vec<f64> = (0..4).map(|_| rng.uniform(-1.0, 1.0)).collect();
        let n = u.iter().map(|x| x * x).sum::<f64>().sqrt();
        let t = if i % 2 == 0 {
            1.0 - 1e-9
        } else {
            rng.unit().powf(0.25)
        };
        for x in &mut u {
            *x *= d.margin * t / n;
        }
        let k: Vec<f64> = d.gains.iter().zip(&u).map(|(a, b)| a + b).collect();
        assert!(
            satisfies(&k, choice, Requirement::Pr),
            "{k:?} at {} of {:?} (margin {}) is not PR with d = 1",
            d.margin * t,
            d.gains,
            d.margin
        );
    }
}
