//! The outcome rules (`dtfel::sim::outcome`): each label on constructed error
//! signals whose behaviour is known by construction, and on real runs, where
//! a label is checked against what the run does when it is run longer.

use dtfel::paper;
use dtfel::sim::outcome::{Behaviour, ErrorWindows, OutcomeRules, assess};
use dtfel::sim::spec::ScenarioSpec;
use dtfel::sim::sweep::sweep_point;
use dtfel::sim::{NoTrace, Outcome, Scenario, VecTrace, run};
use std::f64::consts::PI;

/// Feeds `e(k)`, `x_d(k)` for `k < steps` and judges with the default rules.
fn judge(steps: u64, e: impl Fn(u64) -> f64, xd: impl Fn(u64) -> f64) -> dtfel::sim::Assessment {
    let mut w = ErrorWindows::new(steps);
    for k in 0..steps {
        w.push(k, e(k), xd(k));
    }
    assess(&w, None, &OutcomeRules::default())
}

fn sine(k: u64) -> f64 {
    (2.0 * PI * k as f64 / 100.0).sin()
}

#[test]
fn decaying_error_is_converged() {
    let a = judge(1000, |k| 0.5 * (-(k as f64) / 50.0).exp() * sine(k), sine);
    assert_eq!(a.behaviour, Behaviour::Converged);
    assert!(a.growth_rate.unwrap() < 0.0);
}

#[test]
fn steady_error_below_the_tolerance_is_converged_and_above_it_bounded() {
    // RMS of x_d = 1/sqrt(2); tolerance 1e-2 of it = 7.07e-3.
    let small = judge(1000, |k| 0.009 * sine(k + 7), sine);
    assert_eq!(small.behaviour, Behaviour::Converged, "{small:?}");
    let large = judge(1000, |k| 0.011 * sine(k + 7), sine);
    assert_eq!(large.behaviour, Behaviour::Bounded, "{large:?}");
    let r = large.reference_scale.unwrap();
    assert!((r - 0.5f64.sqrt()).abs() < 1e-12);
}

#[test]
fn steady_error_of_several_times_the_reference_is_bounded() {
    let a = judge(1000, |k| 5.0 * sine(k), sine);
    assert_eq!(a.behaviour, Behaviour::Bounded);
    assert!(a.growth_rate.unwrap().abs() < 1e-12);
}

#[test]
fn exponential_growth_is_growing_with_its_rate() {
    // 1.004 per step: the RMS grows by 1.004^250 = 2.7 between the windows.
    let a = judge(1000, |k| 1e-6 * 1.004f64.powi(k as i32) * sine(k), sine);
    assert_eq!(a.behaviour, Behaviour::Growing);
    let rate = a.growth_rate.unwrap();
    assert!(
        (rate - 1.004f64.ln()).abs() < 1e-4,
        "rate {rate} vs {}",
        1.004f64.ln()
    );
    // Tiny throughout (tail far below the tolerance), yet not converged.
    assert!(a.tail_rms_error.unwrap() < 1e-3);
}

#[test]
fn error_beyond_the_bounded_multiple_is_growing_even_if_steady() {
    let a = judge(1000, |k| 20.0 * sine(k), sine);
    assert_eq!(a.behaviour, Behaviour::Growing);
}

#[test]
fn periodic_error_whose_period_does_not_divide_the_window_is_not_growing() {
    // Period 300 against windows of 250 steps: the windows' RMS differ, by
    // less than the growth factor.
    for phase in 0..30 {
        let p = |k: u64| (2.0 * PI * (k + 10 * phase) as f64 / 300.0).sin();
        let a = judge(1000, |k| 0.5 * p(k), p);
        assert_eq!(a.behaviour, Behaviour::Bounded, "phase {phase}: {a:?}");
    }
}

#[test]
fn rounding_noise_of_a_converged_run_is_not_growth() {
    let a = judge(
        1000,
        |k| if k < 750 { 1e-17 } else { 3e-16 * sine(k) },
        sine,
    );
    assert_eq!(a.behaviour, Behaviour::Converged);
}

#[test]
fn regulation_is_judged_on_absolute_error() {
    let a = judge(1000, |_| 0.005, |_| 0.0);
    assert_eq!(a.reference_scale, Some(1.0));
    assert_eq!(a.behaviour, Behaviour::Converged);
    let b = judge(1000, |_| 0.5, |_| 0.0);
    assert_eq!(b.behaviour, Behaviour::Bounded);
}

#[test]
fn diverged_and_too_short_runs() {
    let mut w = ErrorWindows::new(1000);
    for k in 0..37 {
        w.push(k, 1.0, 1.0);
    }
    let a = assess(&w, Some(37), &OutcomeRules::default());
    assert_eq!(a.behaviour, Behaviour::Diverged);
    assert_eq!(a.diverged_at, Some(37));
    let short = judge(7, |_| 0.0, sine);
    assert_eq!(short.behaviour, Behaviour::Undefined);
    let eight = judge(8, |_| 0.0, |_| 1.0);
    assert_eq!(eight.behaviour, Behaviour::Converged);
}

#[test]
fn rules_with_meaningless_numbers_are_refused() {
    let bad = [
        OutcomeRules {
            converged_tol: 0.0,
            ..OutcomeRules::default()
        },
        OutcomeRules {
            converged_tol: f64::NAN,
            ..OutcomeRules::default()
        },
        OutcomeRules {
            bounded_multiple: 1e-3,
            ..OutcomeRules::default()
        },
        OutcomeRules {
            growth_factor: 0.9,
            ..OutcomeRules::default()
        },
    ];
    for r in bad {
        assert!(r.check().is_err(), "{r:?}");
    }
    assert!(OutcomeRules::default().check().is_ok());
}

fn scenario(spec: &ScenarioSpec) -> Scenario {
    Scenario::from_spec(spec, &|_, _, _| unreachable!()).expect("valid scenario")
}

fn with(spec: &ScenarioSpec, gains: [f64; 2], steps: u64) -> Scenario {
    let mut sp = spec.clone();
    sp.controller.gains = gains.to_vec();
    sp.steps = steps;
    scenario(&sp)
}

/// Issue 11: on the reproduce grid, composite at (Kp, Kd) = (0.52, -1.4667)
/// completed 1000 steps at |e| = 5.9e5 and was called "bounded"; run to 1100
/// steps it diverges at k = 1033.
#[test]
fn run_at_5_9e5_that_diverges_later_is_growing_not_bounded() {
    let gains = [0.52, -1.4666666666666668];
    let r = run(&with(&paper::s1("composite"), gains, 1000), &mut NoTrace).unwrap();
    assert_eq!(r.summary.outcome, Outcome::Completed);
    assert!(r.summary.max_abs_error > 1e5);
    assert_eq!(r.summary.behaviour, Behaviour::Growing, "{:?}", r.summary);
    assert!(r.summary.growth_rate.unwrap() > 0.0);
    let longer = run(&with(&paper::s1("composite"), gains, 1100), &mut NoTrace).unwrap();
    assert_eq!(longer.summary.outcome, Outcome::Diverged);
    // The sweep labels the point the same way.
    let p = sweep_point(
        &scenario(&paper::s1("composite")),
        gains[0],
        gains[1],
        &OutcomeRules::default(),
    );
    assert_eq!(p.outcome, Behaviour::Growing);
}

#[test]
fn paper_scenarios_are_labelled_by_what_they_do() {
    for law in ["fel", "composite"] {
        let r = run(&scenario(&paper::s1(law)), &mut NoTrace).unwrap();
        assert_eq!(r.summary.behaviour, Behaviour::Converged, "S1 {law}");
        let r = run(&scenario(&paper::s2(law)), &mut NoTrace).unwrap();
        assert_eq!(r.summary.behaviour, Behaviour::Diverged, "S2 {law}");
        assert_eq!(r.summary.outcome, Outcome::Diverged);
    }
}

/// The label of every point of a grid over S1's plant, recomputed from the
/// trace by the rules as the documentation states them (independently of
/// the windows the library accumulates).
#[test]
fn labels_of_real_runs_follow_the_documented_rules() {
    let mut seen = std::collections::HashSet::new();
    for law in ["fel", "composite", "augmented-fel"] {
        for i in 0..11 {
            for j in 0..11 {
                let (kp, kd) = (-1.2 + 0.24 * i as f64, -2.2 + 0.44 * j as f64);
                let mut sp = paper::s1(law);
                sp.controller.gains = vec![kp, kd];
                let Ok(sc) = Scenario::from_spec(&sp, &|_, _, _| unreachable!()) else {
                    continue;
                };
                let mut trace = VecTrace::default();
                let r = run(&sc, &mut trace).unwrap();
                let b = r.summary.behaviour;
                seen.insert(b);
                if r.summary.outcome == Outcome::Diverged {
                    assert_eq!(b, Behaviour::Diverged);
                    continue;
                }
                let rms = |lo: u64, hi: u64, f: &dyn Fn(&dtfel::sim::OwnedRow) -> f64| {
                    let v: Vec<f64> = trace.0[lo as usize..hi as usize].iter().map(f).collect();
                    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
                };
                let tail = rms(750, 1000, &|r| r.e);
                let prev = rms(500, 750, &|r| r.e);
                let xr = rms(750, 1000, &|r| r.xd);
                let growing = tail > 1.2 * prev && tail > 1e-12 * xr;
                let want = if growing || tail > 10.0 * xr {
                    Behaviour::Growing
                } else if tail <= 0.01 * xr {
                    Behaviour::Converged
                } else {
                    Behaviour::Bounded
                };
                assert_eq!(b, want, "{law} ({kp}, {kd}): tail {tail}, prev {prev}");
            }
        }
    }
    assert_eq!(seen.len(), 4, "labels seen: {seen:?}");
}

/// Points labelled converged at 1000 steps are still converged at 3000 (on
/// the full 61 x 61 grid of `reproduce` this held for every point; a
/// `bounded` label is a statement about the run's own length only, see the
/// module documentation).
#[test]
fn converged_points_stay_converged_when_run_longer() {
    let rules = OutcomeRules::default();
    let mut checked = 0;
    for law in ["fel", "composite", "augmented-fel"] {
        let base = scenario(&paper::s1(law));
        for i in 0..11 {
            for j in 0..11 {
                let kp = -1.2 + 0.24 * i as f64;
                let kd = -2.2 + 0.44 * j as f64;
                let p = sweep_point(&base, kp, kd, &rules);
                if p.outcome != Behaviour::Converged {
                    continue;
                }
                checked += 1;
                let long = run(&with(&paper::s1(law), [kp, kd], 3000), &mut NoTrace).unwrap();
                assert_eq!(
                    long.summary.behaviour,
                    Behaviour::Converged,
                    "{law} ({kp}, {kd}) at 3000 steps: {:?}",
                    long.summary
                );
            }
        }
    }
    assert!(checked > 20, "only {checked} points checked");
}
