//! The study engine that sweeps and studies share: gains set in place give
//! what the scenario file read again gives; the sweep is the two-gain study;
//! the result does not depend on the thread count or the shards; a run
//! without the Lyapunov monitor gives the same summary otherwise.

use crate::common::{assert_same_points_with_leading_axis, no_csv, pool, study};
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
        assert_same_points_with_leading_axis(&typed, &reread, &format!("{gains:?}"));
        let outcomes: std::collections::HashSet<_> = typed.iter().map(|p| p.outcome).collect();
        // The grid crosses the stability boundary: several labels occur.
        assert!(outcomes.len() >= 3, "{outcomes:?}");
    }
}

/// Fields that are not gains, set in place by their typed setters, give
/// what the scenario file read again at every point gives (the study with
/// `steps` set to its own value besides), bit for bit: points refused by the
/// file's rules (`Gamma <= 0`, a start or reference beyond the divergence
/// limit, a non-whole period where the file has an integer, `alpha`
/// or `mu` where the law has none, leakage outside `[0, 1)`, `theta0`
/// outside its projection box) are undefined in both, every other point is
/// the same run.
#[test]
fn fields_set_in_place_equal_the_scenario_read_again() {
    const PROJECTION: &str = include_str!("../../../../scenarios/robust-projection.toml");
    // `d` left at its default (the table's `d` is then a number a point sets);
    // an explicit `theta0` inside the projection box.
    let s1_no_d = S1.replace("d = \"paper\"\n", "");
    assert_ne!(s1_no_d, S1);
    let proj_theta0 = PROJECTION.replace("gamma = 5.0\n", "gamma = 5.0\ntheta0 = [0.0]\n");
    assert_ne!(proj_theta0, PROJECTION);
    let cases: [(&str, &[&str]); 12] = [
        (
            S1,
            &["plant.theta[0]=-2:2:5", "controller.gamma=-0.1:0.3:5"],
        ),
        (
            S1,
            &["plant.initial[0]=-1.5e6:1.5e6:5", "plant.theta[0]=0:0.5:2"],
        ),
        (
            S1,
            &[
                "reference.amplitude=-2:2e6:4",
                "reference.offset=0:1:2",
                "reference.period=50:101:3",
            ],
        ),
        (
            S1,
            &["reference.phase=0:3:3", "disturbance.amplitude=-1:1:3"],
        ),
        (
            &s1_no_d,
            &["controller.d=-1:1:5", "controller.gains[0]=-1:1:3"],
        ),
        (&s1_no_d, &["controller.d=-1:1:5"]),
        (S1, &["controller.alpha=-1:0:2"]),
        (S1, &["controller.mu=0:2:5"]),
        (
            S1,
            &[
                "controller.leakage=-0.5:1.5:5",
                "controller.dead_zone=-0.1:0.1:3",
            ],
        ),
        (
            &proj_theta0,
            &[
                "controller.theta0[0]=-1:1:5",
                "controller.gamma=1:5:2",
                "controller.alpha=-1:1:3",
            ],
        ),
        (
            PROJECTION,
            &["reference.value=-1:1:3", "disturbance.amplitude=-0.2:0.2:3"],
        ),
        (S3, &["plant.theta[0]=-1:1:3", "reference.amplitude=0:2:3"]),
    ];
    for (text, fields) in cases {
        let typed = study(text, fields);
        assert!(typed.sets_in_place(), "{fields:?}");
        let steps = parse_toml_table(text).unwrap()["steps"]
            .as_integer()
            .unwrap();
        let again = format!("steps={steps}:{steps}:1");
        let mut with_steps = vec![again.as_str()];
        with_steps.extend_from_slice(fields);
        let reread = study(text, &with_steps);
        assert!(!reread.sets_in_place());
        let (a, b) = (all(&typed, Shard::ALL), all(&reread, Shard::ALL));
        assert_same_points_with_leading_axis(&a, &b, &format!("{fields:?}"));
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
