//! The numbers issue 4 asks of the reproduced figures, computed from the
//! library's paper scenarios.

use dtfel::paper;
use dtfel::sim::{Outcome, Scenario, VecTrace, run};

fn trace(spec: dtfel::sim::ScenarioSpec) -> (dtfel::sim::Run, VecTrace) {
    let s = Scenario::from_spec(&spec, &|_, _, _| unreachable!()).unwrap();
    let mut t = VecTrace::default();
    let r = run(&s, &mut t).unwrap();
    (r, t)
}

fn rms(t: &VecTrace, from: u64, to: u64) -> f64 {
    let e: Vec<f64> =
        t.0.iter()
            .filter(|r| r.k >= from && r.k < to)
            .map(|r| r.e)
            .collect();
    assert!(!e.is_empty());
    (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt()
}

#[test]
fn s1_tracks_before_and_after_the_disturbance_with_both_laws() {
    for law in ["fel", "composite"] {
        let (r, t) = trace(paper::s1(law));
        assert_eq!(r.summary.outcome, Outcome::Completed);
        assert!(rms(&t, 100, 400) < 1e-3, "{law}: {}", rms(&t, 100, 400));
        assert!(rms(&t, 600, 1000) < 1e-3, "{law}: {}", rms(&t, 600, 1000));
        // The disturbance is visible: the error leaves zero inside the window.
        assert!(rms(&t, 400, 450) > 1e-2);
        let th = t.0.iter().find(|r| r.k == 399).unwrap().theta_hat[0];
        assert!((th - 0.1).abs() < 1e-2, "{law}: theta^(399) = {th}");
    }
}

#[test]
fn s2_diverges_before_step_60() {
    for law in ["fel", "composite"] {
        let (r, t) = trace(paper::s2(law));
        assert_eq!(r.summary.outcome, Outcome::Diverged);
        let k = r.summary.diverged_at.unwrap();
        assert!(k < 60, "{law}: {k}");
        assert!(
            t.0.iter()
                .all(|row| row.k < k && row.y.is_finite() && row.u.is_finite())
        );
    }
}

#[test]
fn s3_completes_and_tracks() {
    for law in ["fel", "composite"] {
        let (r, t) = trace(paper::s3(law));
        assert_eq!(r.summary.outcome, Outcome::Completed);
        assert!(rms(&t, 600, 1000) < 1e-2, "{law}: {}", rms(&t, 600, 1000));
    }
}
