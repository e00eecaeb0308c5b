//! `dtfel sweep`: the empirical map equals `simulate` at each point, does not
//! depend on the thread count, and refuses what it cannot do.

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

fn scenarios() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn sweep(cwd: &Path, out: &str, threads: &str, kp: &str, kd: &str) -> String {
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(cwd)
        .args(["sweep"])
        .arg(scenarios().join("s1.toml"))
        .args([
            "--kp",
            kp,
            "--kd",
            kd,
            "--threads",
            threads,
            "--out",
            out,
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(cwd.join(out).join("map.csv")).unwrap()
}

#[test]
fn map_does_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let a = sweep(tmp.path(), "one", "1", "-1:1:9", "-2:2:7");
    let b = sweep(tmp.path(), "two", "2", "-1:1:9", "-2:2:7");
    let c = sweep(tmp.path(), "three", "3", "-1:1:9", "-2:2:7");
    assert_eq!(a, b);
    assert_eq!(a, c);
    assert_eq!(
        a.lines().next().unwrap(),
        "kp,kd,outcome,rms_tail,diverged_at,growth_rate"
    );
    assert_eq!(a.lines().count(), 1 + 9 * 7);
    for name in ["map.svg", "map.png", "summary.json"] {
        assert!(tmp.path().join("one").join(name).exists(), "{name}");
    }
}

#[test]
fn each_point_equals_simulate_at_those_gains() {
    let tmp = tempfile::tempdir().unwrap();
    let csv = sweep(tmp.path(), "map", "2", "-0.6:0.9:4", "-0.5:1.9:4");
    let base = std::fs::read_to_string(scenarios().join("s1.toml")).unwrap();
    let summary: Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("map/summary.json")).unwrap(),
    )
    .unwrap();
    let mut counted = std::collections::HashMap::new();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let (kp, kd, outcome) = (f[0], f[1], f[2]);
        *counted.entry(outcome.to_string()).or_insert(0u64) += 1;
        // The same scenario with these gains, simulated alone.
        let text = base.replace("gains = [0.8, 1.0]", &format!("gains = [{kp}, {kd}]"));
        let file = tmp.path().join(format!("p_{kp}_{kd}.toml"));
        std::fs::write(&file, text).unwrap();
        let o = Command::cargo_bin("dtfel")
            .unwrap()
            .current_dir(tmp.path())
            .arg("simulate")
            .arg(&file)
            .args(["--json", "--out"])
            .arg(tmp.path().join(format!("sim_{kp}_{kd}")))
            .output()
            .unwrap();
        if outcome == "undefined" {
            assert_eq!(o.status.code(), Some(2), "{kp},{kd}");
            continue;
        }
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let s: Value = serde_json::from_slice(&o.stdout).unwrap();
        // The label is simulate's `behaviour` (one rule for both commands).
        let expected = s["behaviour"].as_str().unwrap();
        assert_eq!(outcome, expected, "({kp}, {kd})");
        if outcome == "diverged" {
            assert_eq!(f[4], s["diverged_at"].to_string(), "({kp}, {kd})");
        }
    }
    for key in ["converged", "bounded", "growing", "diverged", "undefined"] {
        assert_eq!(
            summary[key].as_u64().unwrap(),
            *counted.get(key).unwrap_or(&0),
            "{key}"
        );
    }
    assert_eq!(summary["points"].as_u64().unwrap(), 16);
    assert!(summary.get("converged_outside_pr").is_some());
    assert!(summary.get("diverged_inside_pr").is_some());
}

#[test]
fn refuses_scenarios_without_two_taps_and_bad_options() {
    let tmp = tempfile::tempdir().unwrap();
    let three = std::fs::read_to_string(scenarios().join("s1.toml"))
        .unwrap()
        .replace("gains = [0.8, 1.0]", "gains = [0.1, 0.2, 0.3]");
    std::fs::write(tmp.path().join("three.toml"), three).unwrap();
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "three.toml".into(),
                "--kp".into(),
                "0:1:3".into(),
                "--kd".into(),
                "0:1:3".into(),
            ],
            "two taps",
        ),
        (
            vec![
                scenarios().join("s1.toml").display().to_string(),
                "--kp".into(),
                "0:1".into(),
                "--kd".into(),
                "0:1:3".into(),
            ],
            "--kp",
        ),
        (
            vec![
                scenarios().join("s1.toml").display().to_string(),
                "--kp".into(),
                "0:1:3".into(),
                "--kd".into(),
                "0:1:3".into(),
                "--tol".into(),
                "-1".into(),
            ],
            "--tol",
        ),
        (
            vec![
                scenarios().join("s1.toml").display().to_string(),
                "--kp".into(),
                "0:1:3".into(),
                "--kd".into(),
                "0:1:3".into(),
                "--threads".into(),
                "0".into(),
            ],
            "--threads",
        ),
    ];
    for (args, needle) in cases {
        let o = Command::cargo_bin("dtfel")
            .unwrap()
            .current_dir(tmp.path())
            .arg("sweep")
            .args(&args)
            .args(["--out", "out"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1);
        assert!(!tmp.path().join("out").exists());
    }
}
