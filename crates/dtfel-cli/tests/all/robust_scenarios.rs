//! The robust scenarios (issue 6): without the safeguard the estimate drifts
//! and the run diverges; with it the run completes with a bounded estimate.
//! Unmodelled dynamics with bounded noise (projection, leakage), bounded noise
//! after a loss of excitation (dead zone) and a persistent disturbance (leakage).

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

/// Column `name` of `trace.csv` in `dir`, one value per row (NaN where empty).
fn column(dir: &Path, name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = head.iter().position(|c| *c == name).unwrap();
    lines
        .map(|l| match l.split(',').nth(col).unwrap() {
            "" => f64::NAN,
            x => x.parse::<f64>().unwrap(),
        })
        .collect()
}

/// `max |theta^_1(k)|` over `trace.csv` in `dir`.
fn max_abs_theta(dir: &Path) -> f64 {
    column(dir, "theta_hat_1")
        .iter()
        .map(|t| t.abs())
        .fold(0.0, f64::max)
}

fn simulate(cwd: &Path, file: &Path) -> Value {
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(cwd)
        .arg("simulate")
        .arg(file)
        .args(["--json", "--out", "out"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn each_safeguard_prevents_the_drift_that_diverges_without_it() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    for (name, option) in [
        ("robust-projection", "projection"),
        ("robust-dead-zone", "dead_zone"),
        ("robust-leakage", "leakage"),
        ("robust-disturbance", "leakage"),
    ] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let with = simulate(tmp.path(), &dir.join(format!("{name}.toml")));
        assert_eq!(with["outcome"], "completed", "{name}: {with}");
        let th = with["theta_hat_final"][0].as_f64().unwrap();
        assert!(th.abs() < 2.0, "{name}: theta^ = {th}");
        // Bounded over the whole run, not only at its end.
        let max = max_abs_theta(&tmp.path().join("out"));
        assert!(max < 2.0, "{name}: max |theta^| = {max}");
        // Bounded by adapting, not by switching adaptation off.
        let th_k = column(&tmp.path().join("out"), "theta_hat_1");
        let updates = (1..th_k.len()).filter(|&k| th_k[k] != th_k[k - 1]).count();
        assert!(
            updates >= 20,
            "{name}: only {updates} updates with {option}"
        );
        if option == "projection" {
            assert!((-0.5..=0.5).contains(&th), "{th}");
            assert!(max <= 0.5, "{max}");
        }
        // The same file without the safeguard's line.
        let without: String = text
            .lines()
            .filter(|l| !l.starts_with(option))
            .collect::<Vec<_>>()
            .join("\n");
        assert_ne!(without, text);
        let f = tmp.path().join("without.toml");
        std::fs::write(&f, without).unwrap();
        std::fs::remove_dir_all(tmp.path().join("out")).unwrap();
        let bare = simulate(tmp.path(), &f);
        assert_eq!(
            bare["outcome"], "diverged",
            "{name} without {option}: {bare}"
        );
        if name == "robust-disturbance" {
            // A slow drift, not an unstable loop from the start: the estimate
            // integrates the offset for thousands of steps, while with leakage it
            // settles (and does move: adaptation is not switched off).
            let at = bare["diverged_at"].as_u64().unwrap();
            assert!(at > 1000, "diverged at {at}");
            assert!(th > 0.0 && max > 0.0, "{with}");
        }
    }
}

#[test]
fn the_persistent_disturbance_alone_drives_the_drift() {
    // robust-disturbance has a matched basis and no noise: with w = 0 nothing
    // moves, so the divergence without leakage is the offset's doing.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let text = std::fs::read_to_string(dir.join("robust-disturbance.toml")).unwrap();
    assert!(
        text.contains("kind = \"constant\"\namplitude = 0.1"),
        "{text}"
    );
    let calm = text
        .replace("kind = \"constant\"\namplitude = 0.1", "kind = \"none\"")
        .lines()
        .filter(|l| !l.starts_with("leakage"))
        .collect::<Vec<_>>()
        .join("\n");
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("calm.toml");
    std::fs::write(&f, calm).unwrap();
    let v = simulate(tmp.path(), &f);
    assert_eq!(v["outcome"], "completed", "{v}");
    assert_eq!(v["theta_hat_final"][0].as_f64().unwrap(), 0.0);
    assert_eq!(v["max_abs_error"].as_f64().unwrap(), 0.0);
}

#[test]
fn the_dead_zone_lets_learning_through_and_stops_the_drift() {
    // Not a dead zone so wide that adaptation is switched off: the estimate
    // learns while the error is large (x_d = 1), and once x_d = 0 leaves only
    // noise in the regressor the dead zone stops the drift that, without it,
    // diverges; one narrower than the noise-induced error does not.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let file = dir.join("robust-dead-zone.toml");
    let text = std::fs::read_to_string(&file).unwrap();
    let spec: toml::Table = text.parse().unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let with = simulate(tmp.path(), &file);
    assert_eq!(with["outcome"], "completed", "{with}");
    let th = column(&tmp.path().join("out"), "theta_hat_1");
    let e1 = column(&tmp.path().join("out"), "e1");
    let changes: Vec<usize> = (1..th.len()).filter(|&k| th[k] != th[k - 1]).collect();
    // Adaptation does happen: a good number of updates ...
    assert!(changes.len() >= 20, "only {} updates", changes.len());

    let theta = spec["plant"]["theta"][0].as_float().unwrap();
    let delta = spec["controller"]["dead_zone"].as_float().unwrap();
    let steps = spec["steps"].as_integer().unwrap() as usize;
    assert_eq!(spec["reference"]["kind"].as_str(), Some("step"));
    let step_at = spec["reference"]["start"].as_integer().unwrap() as usize;
    assert!(spec["controller"].get("theta0").is_none(), "theta^(0) = 0");
    assert_eq!(th.len(), steps);
    // ... all while x_d = 1 ...
    let last = *changes.last().unwrap();
    assert!(last < step_at, "last update at k = {last}");
    // ... and they take the estimate most of the way from 0 to theta.
    let fin = with["theta_hat_final"][0].as_f64().unwrap();
    assert_eq!(fin, th[steps - 1]);
    assert!((fin - theta).abs() < 0.1 * theta.abs(), "theta^ = {fin}");
    // Afterwards every error is inside the dead zone: the drift is stopped.
    let tail = e1[step_at..]
        .iter()
        .filter(|x| x.is_finite())
        .fold(0.0, |m: f64, x| m.max(x.abs()));
    assert!(tail <= delta, "max |e1| after the step {tail} > {delta}");

    let strip = |replacement: Option<&str>| -> String {
        text.lines()
            .filter_map(|l| {
                if l.starts_with("dead_zone") {
                    replacement.map(|r| format!("dead_zone = {r}"))
                } else {
                    Some(l.to_string())
                }
            })
            .collect::<Vec<_>>()
            .join("\n")
    };
    for (label, variant) in [("without", strip(None)), ("0.05", strip(Some("0.05")))] {
        let f = tmp.path().join("variant.toml");
        std::fs::write(&f, variant).unwrap();
        std::fs::remove_dir_all(tmp.path().join("out")).unwrap();
        let v = simulate(tmp.path(), &f);
        assert_eq!(v["outcome"], "diverged", "dead zone {label}: {v}");
        // The drift starts once the excitation is gone, not at once.
        let at = v["diverged_at"].as_u64().unwrap() as usize;
        assert!(at > step_at, "dead zone {label}: diverged at {at}");
        if label == "without" {
            // It had learned theta by the step: the divergence is drift.
            let th = column(&tmp.path().join("out"), "theta_hat_1");
            assert!(
                (th[step_at] - theta).abs() < 0.1 * theta.abs(),
                "{}",
                th[step_at]
            );
        }
    }
}
