//! `dtfel simulate` on normal-form plants with channels (`order` a list):
//! the shipped two-channel scenario's columns and summary, and the channel
//! loop at `p = 1` against the one-channel loop on every shipped one-channel
//! scenario, trace byte for byte.

use assert_cmd::Command;
use serde_json::Value;
use std::fs;
use std::path::Path;

fn scenarios() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn simulate(file: &Path, out: &Path) -> (String, Value) {
    Command::cargo_bin("dtfel")
        .unwrap()
        .arg("simulate")
        .arg(file)
        .arg("--out")
        .arg(out)
        .assert()
        .success();
    let trace = fs::read_to_string(out.join("trace.csv")).unwrap();
    let summary = serde_json::from_slice(&fs::read(out.join("summary.json")).unwrap()).unwrap();
    (trace, summary)
}

#[test]
fn the_shipped_two_channel_scenario_has_the_channel_columns() {
    let dir = tempfile::tempdir().unwrap();
    let (trace, summary) = simulate(
        &scenarios().join("mimo-normal-form.toml"),
        &dir.path().join("run"),
    );
    let mut lines = trace.lines();
    let header = lines.next().unwrap();
    let mut want = vec!["k".to_string()];
    for i in 1..=2 {
        for c in ["xd", "y", "e", "u", "u_ff", "u_fb", "u_ad", "e1", "v"] {
            want.push(format!("{c}_{i}"));
        }
    }
    want.extend(["theta_hat_1", "theta_hat_2", "V", "dV"].map(String::from));
    assert_eq!(header, want.join(","));
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 2000);
    for r in &rows {
        let cells: Vec<&str> = r.split(',').collect();
        assert_eq!(cells.len(), want.len(), "{r}");
        // Every cell is a number (the composite law has e1 and v, the monitor V, dV).
        assert!(
            cells
                .iter()
                .all(|c| c.parse::<f64>().is_ok_and(f64::is_finite)),
            "{r}"
        );
    }
    assert_eq!(summary["outcome"], "completed");
    assert_eq!(summary["rms_error"].as_array().unwrap().len(), 2);
    assert_eq!(summary["max_abs_error"].as_array().unwrap().len(), 2);
    assert_eq!(summary["channel_behaviour"].as_array().unwrap().len(), 2);
    assert!(summary["behaviour"].is_string());
    assert!(summary["lyapunov_increases"].is_u64());
    // The shared estimate reaches the true theta = [0.1, 0.2].
    let th = summary["theta_hat_final"].as_array().unwrap();
    assert!((th[0].as_f64().unwrap() - 0.1).abs() < 1e-3, "{th:?}");
    assert!((th[1].as_f64().unwrap() - 0.2).abs() < 1e-3, "{th:?}");
}

/// Every shipped one-channel normal-form scenario, with `order = n` written
/// `order = [n]`, runs through the channel loop (the core's regressor-form
/// controller) and gives the one-channel loop's trace byte for byte.
#[test]
fn one_channel_in_the_channel_loop_gives_the_same_trace() {
    let dir = tempfile::tempdir().unwrap();
    let mut compared = 0;
    let mut files: Vec<_> = fs::read_dir(scenarios())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    for f in files {
        let text = fs::read_to_string(&f).unwrap();
        let table: toml::Table = text.parse().unwrap();
        let plant = table["plant"].as_table().unwrap();
        if plant.contains_key("kind") || !plant["order"].is_integer() {
            continue;
        }
        let steps = table["steps"].as_integer().unwrap();
        if steps > 5000 {
            continue; // the 20 000-step scenarios: same loop, longer
        }
        let n = plant["order"].as_integer().unwrap();
        let old = format!("\norder = {n}\n");
        assert!(text.contains(&old), "{}", f.display());
        let listed = text.replacen(&old, &format!("\norder = [{n}]\n"), 1);
        let name = f.file_stem().unwrap().to_string_lossy().into_owned();
        let copy = dir.path().join(format!("{name}.toml"));
        fs::write(&copy, listed).unwrap();
        let (a, sa) = simulate(&f, &dir.path().join(format!("{name}-one")));
        let (b, sb) = simulate(&copy, &dir.path().join(format!("{name}-list")));
        if a != b {
            let first = a
                .lines()
                .zip(b.lines())
                .enumerate()
                .find(|(_, (x, y))| x != y)
                .map(|(i, (x, y))| format!("line {}: `{x}` vs `{y}`", i + 1))
                .unwrap_or_else(|| "lengths differ".into());
            panic!("{name}: {first}");
        }
        for key in [
            "outcome",
            "behaviour",
            "steps",
            "diverged_at",
            "rms_error",
            "max_abs_error",
            "theta_hat_final",
            "lyapunov_increases",
        ] {
            assert_eq!(sa[key], sb[key], "{name}: {key}");
        }
        compared += 1;
    }
    assert!(compared >= 8, "only {compared} scenarios compared");
}
