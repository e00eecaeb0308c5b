//! Studies: field paths, grids in row-major order, seeded samples with the
//! right distribution, shards that partition the points, nearest-rank
//! quantiles.

use crate::common::no_csv;
use dtfel::sim::{ScenarioSpec, parse_toml_table};
use dtfel::study::{Shard, Study, Vary, VaryKind, quantile, summarize};

const S1: &str = include_str!("../../../../scenarios/s1.toml");

fn study(vary: &[&str], samples: Option<u64>) -> dtfel::Result<Study> {
    let vary = vary
        .iter()
        .map(|v| Vary::parse("--vary", v))
        .collect::<dtfel::Result<Vec<_>>>()?;
    Study::new(parse_toml_table(S1)?, vary, samples, 7, 1e-2)
}

#[test]
fn a_grid_is_row_major_with_the_last_field_fastest() {
    let s = study(
        &["plant.theta[0]=0:1:3", "controller.gamma=0.1:0.4:4"],
        None,
    )
    .unwrap();
    assert_eq!(s.points(), 12);
    for i in 0..12u64 {
        let v = s.values(i);
        assert_eq!(v[0], [0.0, 0.5, 1.0][(i / 4) as usize]);
        assert!((v[1] - [0.1, 0.2, 0.3, 0.4][(i % 4) as usize]).abs() < 1e-15);
        // The scenario at the point has exactly those values.
        let sc = s.scenario(i, &no_csv).unwrap();
        assert_eq!(sc.plant.theta()[0], v[0]);
    }
}

#[test]
fn each_path_sets_its_field_and_nothing_else() {
    let s = study(
        &[
            "controller.gains[1]=2:3:2",
            "disturbance.amplitude=0.25:0.5:2",
        ],
        None,
    )
    .unwrap();
    let base = ScenarioSpec::from_toml_str(S1).unwrap();
    let mut t = parse_toml_table(S1).unwrap();
    assert_eq!(s.values(3), vec![3.0, 0.5]);
    // By hand: the same edit of the spec.
    let mut want = base.clone();
    want.controller.gains[1] = 3.0;
    if let Some(dtfel::sim::spec::DisturbanceSpec::Pulse { amplitude, .. }) = &mut want.disturbance
    {
        *amplitude = 0.5;
    } else {
        panic!("S1 has a pulse");
    }
    for (path, x) in [("controller.gains[1]", 3.0), ("disturbance.amplitude", 0.5)] {
        dtfel::study::set_number(&mut t, path, x).unwrap();
    }
    assert_eq!(ScenarioSpec::from_toml_table(t).unwrap(), want);
}

#[test]
fn bad_paths_and_values_are_refused_naming_them() {
    let msg = |v: &[&str], n: Option<u64>| study(v, n).unwrap_err().to_string();
    assert!(msg(&["plant.thetaa[0]=0:1:2"], None).contains("plant"));
    assert!(msg(&["plant.theta[5]=0:1:2"], None).contains("out of range"));
    assert!(msg(&["controller.law=0:1:2"], None).contains("not a number"));
    assert!(msg(&["steps=1.5:3:2"], None).contains("whole number"));
    assert!(msg(&["output.every=1:2:2"], None).contains("no effect"));
    assert!(msg(&["controller.gamma=0:1:2", "controller.gamma=0:1:2"], None).contains("twice"));
    assert!(msg(&["controller.gamma~U(0,1)"], None).contains("samples"));
    assert!(msg(&["controller.gamma=0:1:2"], Some(3)).contains("grid"));
    assert!(Vary::parse("--vary", "controller.gamma~U(1,0)").is_err());
    assert!(Vary::parse("--vary", "controller.gamma~N(0,-1)").is_err());
    assert!(Vary::parse("--vary", "controller.gamma~N(0,inf)").is_err());
    assert!(Vary::parse("--vary", "controller.gamma=U(0,1)").is_err());
    assert!(Vary::parse("--vary", "controller.gamma").is_err());
    assert!(Vary::parse("--vary", "a..b=0:1:2").is_err());
    // A missing optional field is set (its default replaced).
    assert!(!S1.contains("divergence_limit"));
    let s = study(&["divergence_limit=10:20:2"], None).unwrap();
    assert_eq!(s.scenario(1, &no_csv).unwrap().divergence_limit, 20.0);
}

#[test]
fn samples_are_seeded_functions_of_the_point_with_the_right_law() {
    let u = Vary {
        path: "x".into(),
        kind: VaryKind::Uniform { lo: 2.0, hi: 5.0 },
    };
    let n = Vary {
        path: "y".into(),
        kind: VaryKind::Normal { mu: -1.0, sd: 0.5 },
    };
    let m = 20_000u64;
    let us: Vec<f64> = (0..m).map(|i| u.sample(3, i, 0)).collect();
    let ns: Vec<f64> = (0..m).map(|i| n.sample(3, i, 1)).collect();
    assert!(us.iter().all(|x| (2.0..5.0).contains(x)));
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let sd = |v: &[f64]| {
        let mu = mean(v);
        (v.iter().map(|x| (x - mu).powi(2)).sum::<f64>() / v.len() as f64).sqrt()
    };
    // Standard errors: 3/sqrt(12)/sqrt(m) = 0.006 and 0.5/sqrt(m) = 0.0035.
    assert!((mean(&us) - 3.5).abs() < 0.03, "{}", mean(&us));
    assert!((sd(&us) - 3.0 / 12f64.sqrt()).abs() < 0.02);
    assert!((mean(&ns) + 1.0).abs() < 0.02, "{}", mean(&ns));
    assert!((sd(&ns) - 0.5).abs() < 0.02, "{}", sd(&ns));
    // About 95.4 % within two standard deviations.
    let within = ns.iter().filter(|x| (*x + 1.0).abs() < 1.0).count() as f64 / m as f64;
    assert!((within - 0.9545).abs() < 0.01, "{within}");
    // Same seed, same values; another seed or field, others.
    assert_eq!(u.sample(3, 17, 0), u.sample(3, 17, 0));
    assert_ne!(u.sample(3, 17, 0), u.sample(4, 17, 0));
    assert_ne!(u.sample(3, 17, 0), u.sample(3, 17, 1));
}

#[test]
fn shards_partition_the_points_and_merge_to_the_whole() {
    let s = study(&["controller.gamma~U(0.01,2)"], Some(11)).unwrap();
    let whole = s.run(Shard::ALL, &no_csv, &|_| {}, &|| false).unwrap();
    assert_eq!(whole.len(), 11);
    for n in 1..=4u64 {
        let mut all = Vec::new();
        for i in 0..n {
            let part = s
                .run(Shard { index: i, count: n }, &no_csv, &|_| {}, &|| false)
                .unwrap();
            assert!(part.iter().all(|p| p.index % n == i));
            all.extend(part);
        }
        all.sort_by_key(|p| p.index);
        assert_eq!(all, whole);
    }
    assert!(Shard::parse("--shard", "3/3").is_err());
    assert!(Shard::parse("--shard", "0/0").is_err());
    assert_eq!(
        Shard::parse("--shard", "2/5").unwrap(),
        Shard { index: 2, count: 5 }
    );
    // Interrupted: an error, not a partial result.
    assert!(s.run(Shard::ALL, &no_csv, &|_| {}, &|| true).is_err());
}

#[test]
fn quantiles_are_nearest_rank() {
    let v: Vec<f64> = (1..=200).map(f64::from).collect();
    for q in [0.5, 0.9, 0.99, 1.0] {
        let x = quantile(&v, q).unwrap();
        // The smallest value with at least a fraction q at or below it.
        let at_or_below = v.iter().filter(|y| **y <= x).count() as f64 / v.len() as f64;
        assert!(at_or_below >= q);
        let prev = v.iter().filter(|y| **y < x).count() as f64 / v.len() as f64;
        assert!(prev < q);
    }
    assert_eq!(quantile(&[], 0.5), None);
    assert_eq!(quantile(&[4.0], 0.01), Some(4.0));
    let s = study(&["controller.gamma=0.05:0.5:4"], None).unwrap();
    let pts = s.run(Shard::ALL, &no_csv, &|_| {}, &|| false).unwrap();
    let sum = summarize(&s.vary, &pts);
    assert_eq!(sum.points, 4);
    assert_eq!(sum.outcomes.0.iter().map(|(_, n)| n).sum::<u64>(), 4);
    let max = pts
        .iter()
        .filter_map(|p| p.rms_tail)
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(sum.rms_tail_quantiles.q100, Some(max));
}
