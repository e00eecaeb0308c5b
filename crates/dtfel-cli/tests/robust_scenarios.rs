//! The robust scenarios (issue 6): without the safeguard the estimate drifts
//! and the run diverges; with it the run completes with a bounded estimate.

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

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
    ] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.toml"))).unwrap();
        let tmp = tempfile::tempdir().unwrap();
        let with = simulate(tmp.path(), &dir.join(format!("{name}.toml")));
        assert_eq!(with["outcome"], "completed", "{name}: {with}");
        let th = with["theta_hat_final"][0].as_f64().unwrap();
        assert!(th.abs() < 2.0, "{name}: theta^ = {th}");
        if option == "projection" {
            assert!((-0.5..=0.5).contains(&th), "{th}");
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
    }
}
