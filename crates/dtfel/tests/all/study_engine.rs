//! The study engine that sweeps and studies share: gains set in place give
//! what the scenario file read again gives; the sweep is the two-gain study;
//! the result does not depend on the thread count or the shards; a run
//! without the Lyapunov monitor gives the same summary otherwise.

use crate::common::{no_csv, pool, study};
use dtfel::gains::GridAxis;
use dtfel::paper;
use dtfel::sim::sweep::{sweep_point, sweep_target};
use dtfel::sim::{NoTrace, OutcomeRules, Scenario, SummaryOnly, parse_toml_table, run, sweep};
use dtfel::study::{Shard, Study, Target};

const S1: &str = include_str!("../../../../scenarios/s1.toml");
const S3: &str = include_str!("../../../../scenarios/s3.toml");

fn all(s: &Study, shard: Shard) -> Vec<dtfel::study::StudyPoint> {
    s.run(shard, &no_csv, &|_| {}, &|| false).unwrap()
}

/// A study of the two gains only sets them on one validated scenario; with
/// one more field (here `steps`, set to its own value) every point reads the
/// scenario file again. Both must give the same points, bit for bit.
#[test]
fn gains_set_in_place_equal_the_scenario_read_again() {
    for text in [S1, S3] {
        let gains = [
            "controller.gains[1]=-2.4:2.4:7",
            "controller.gains[0]=-1.2:1.2:9",
        ];
        let typed = all(&study(text, &gains), Shard::ALL);
        let steps = parse_toml_table(text).unwrap()["steps"]
            .as_integer()
            .unwrap();
        let again = format!("steps={steps}:{steps}:1");
        let reread = all(&study(text, &[&again, gains[0], gains[1]]), Shard::ALL);
        assert_eq!(typed.len(), 63);
        assert_eq!(typed.len(), reread.len());
        let mut outcomes = std::collections::HashSet::new();
        for (a, b) in typed.iter().zip(&reread) {
            assert_eq!(a.values[..], b.values[1..]);
            assert_eq!(a.outcome, b.outcome, "{:?}", a.values);
            assert_eq!(a.rms_tail.map(f64::to_bits), b.rms_tail.map(f64::to_bits));
            assert_eq!(
                a.max_abs_error.map(f64::to_bits),
                b.max_abs_error.map(f64::to_bits)
            );
            assert_eq!(a.diverged_at, b.diverged_at);
            assert_eq!(a.theta_hat_final, b.theta_hat_final);
            outcomes.insert(a.outcome);
        }
        // The grid crosses the stability boundary: several labels occur.
        assert!(outcomes.len() >= 3, "{outcomes:?}");
    }
}

/// `sweep` is the study of `controller.gains[1]` (Kd, slow) and
/// `controller.gains[0]` (Kp, fast), and each point is `sweep_point`.
#[test]
fn the_sweep_is_the_two_gain_study() {
    let base = Scenario::from_spec(&paper::s1("composite"), &no_csv).unwrap();
    let kp = GridAxis::new("kp", -1.2, 1.2, 9).unwrap();
    let kd = GridAxis::new("kd", -2.4, 2.4, 7).unwrap();
    let rules = OutcomeRules::default();
    let map = sweep(&base, &kp, &kd, &rules, &|_| {}).unwrap();
    let st = study(
        S1,
        &[
            "controller.gains[1]=-2.4:2.4:7",
            "controller.gains[0]=-1.2:1.2:9",
        ],
    );
    let points = all(&st, Shard::ALL);
    assert_eq!(map.points.len(), points.len());
    for (i, (m, p)) in map.points.iter().zip(&points).enumerate() {
        assert_eq!(p.values, [kd.value(i / 9), kp.value(i % 9)]);
        assert_eq!(m.outcome, p.outcome);
        assert_eq!(m.rms_tail.map(f64::to_bits), p.rms_tail.map(f64::to_bits));
        assert_eq!(m.diverged_at, p.diverged_at);
        let alone = sweep_point(&base, kp.value(i % 9), kd.value(i / 9), &rules);
        assert_eq!(*m, alone, "point {i}");
    }
    assert!(map.regions.is_some());
}

#[test]
fn results_do_not_depend_on_threads_or_shards() {
    let base = Target::Normal(Box::new(
        Scenario::from_spec(&paper::s1("fel"), &no_csv).unwrap(),
    ));
    let kp = GridAxis::new("kp", -1.0, 1.0, 23).unwrap();
    let kd = GridAxis::new("kd", -2.0, 2.0, 11).unwrap();
    let rules = OutcomeRules::default();
    let whole = |threads| {
        pool(threads).install(|| {
            sweep_target(base.clone(), 0, &kp, &kd, &rules, Shard::ALL, &|_| {})
                .unwrap()
                .0
        })
    };
    let one = whole(1);
    assert_eq!(one, whole(2));
    assert_eq!(one, whole(5));
    // Shards of 4: each its own points, together all of them.
    let mut got = vec![None; one.points.len()];
    for index in 0..4 {
        let (_, pts) = pool(3).install(|| {
            sweep_target(
                base.clone(),
                0,
                &kp,
                &kd,
                &rules,
                Shard { index, count: 4 },
                &|_| {},
            )
            .unwrap()
        });
        for (i, p) in pts {
            assert_eq!(i % 4, index);
            assert!(got[i as usize].replace(p).is_none());
        }
    }
    let got: Vec<_> = got.into_iter().map(Option::unwrap).collect();
    assert_eq!(got, one.points);
    // A study of other fields, too.
    let st = study(S1, &["plant.theta[0]=0:1.5:5", "controller.gamma=0.05:2:7"]);
    let a = pool(1).install(|| all(&st, Shard::ALL));
    let b = pool(4).install(|| all(&st, Shard::ALL));
    assert_eq!(a, b);
}

/// Sweep and study points run without the Lyapunov monitor (its KYP set-up
/// costs more than a short run): every output but the monitor's is the same.
#[test]
fn a_run_without_the_monitor_differs_only_in_the_monitor() {
    let mut monitored = 0;
    for law in [
        "fel",
        "composite",
        "oracle",
        "normalized-gradient",
        "augmented-fel",
        "inverse-model",
        "fixed",
    ] {
        for spec in [paper::s1(law), paper::s2(law), paper::s3(law)] {
            let Ok(s) = Scenario::from_spec(&spec, &no_csv) else {
                continue;
            };
            let with = run(&s, &mut NoTrace).unwrap();
            let without = run(&s, &mut SummaryOnly).unwrap();
            assert!(!without.info.monitor);
            assert_eq!(without.summary.lyapunov_increases, None);
            monitored += usize::from(with.info.monitor);
            let mut a = with.summary.clone();
            a.lyapunov_increases = None;
            assert_eq!(a, without.summary, "{law}");
        }
    }
    assert!(monitored >= 3, "the monitor ran in {monitored} runs");
}
