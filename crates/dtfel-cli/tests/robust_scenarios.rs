//! The robust scenarios (issue 6): without the safeguard the estimate drifts
//! and the run diverges; with it the run completes with a bounded estimate.
//! Unmodelled dynamics with bounded noise (projection, dead zone, leakage) and
//! a persistent disturbance (leakage).

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

/// `max |theta^_1(k)|` over `trace.csv` in `dir`.
fn max_abs_theta(dir: &Path) -> f64 {
    let text = std::fs::read_to_string(dir.join("trace.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = head.iter().position(|c| *c == "theta_hat_1").unwrap();
    lines
        .map(|l| l.split(',').nth(col).unwrap().parse::<f64>().unwrap().abs())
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
