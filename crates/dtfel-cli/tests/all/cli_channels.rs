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

/// A one-channel file with `n` RBF centres on `u(k-1)` (`order` as given).
fn rbf(n: usize, order: &str) -> String {
    let theta: Vec<String> = (0..n)
        .map(|i| format!("{}", 0.05 * (i as f64 + 1.0) / n as f64))
        .collect();
    format!(
        r#"name = "rbf-{n}"
steps = 400
[plant]
order = {order}
known = "-0.5*x1"
basis = [{{ rbf = {{ inputs = ["u1"], lo = [-1.0], hi = [1.0], n = [{n}], width = 0.5 }} }}]
theta = [{theta}]
[reference]
kind = "sine"
amplitude = 1.0
period = 100
[controller]
law = "composite"
gains = [0.8, 1.0]
d = "spr"
gamma = 0.1
"#,
        theta = theta.join(", ")
    )
}

/// One-channel files with 7 to 64 basis functions (more than the one-channel
/// loop's 6) run, with `order = 1` giving the trace and summary of
/// `order = [1]` byte for byte, the one-channel columns and the one-channel
/// summary's keys in its order (`tail_rms_error` and `growth_rate` were
/// missing); 65 are refused (exit 2) naming the basis.
#[test]
fn one_channel_files_take_up_to_64_basis_functions() {
    let dir = tempfile::tempdir().unwrap();
    let six = dir.path().join("six.toml");
    fs::write(&six, rbf(6, "1")).unwrap();
    let (_, s6) = simulate(&six, &dir.path().join("six"));
    let keys = |v: &Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    for n in [7, 20] {
        let bare = dir.path().join(format!("bare{n}.toml"));
        let listed = dir.path().join(format!("listed{n}.toml"));
        fs::write(&bare, rbf(n, "1")).unwrap();
        fs::write(&listed, rbf(n, "[1]")).unwrap();
        let (a, sa) = simulate(&bare, &dir.path().join(format!("bare{n}")));
        let (b, sb) = simulate(&listed, &dir.path().join(format!("listed{n}")));
        assert_eq!(a, b, "{n}");
        assert_eq!(sa, sb, "{n}");
        let mut want: Vec<String> = ["k", "xd", "y", "e", "u", "u_ff", "u_fb", "u_ad", "e1", "v"]
            .map(String::from)
            .to_vec();
        want.extend((1..=n).map(|i| format!("theta_hat_{i}")));
        want.extend(["V", "dV"].map(String::from));
        assert_eq!(a.lines().next().unwrap(), want.join(","), "{n}");
        assert_eq!(a.lines().count(), 401);
        assert_eq!(sa["outcome"], "completed", "{n}");
        assert!(sa["rms_error"].is_f64(), "{sa}");
        assert_eq!(sa["theta_hat_final"].as_array().unwrap().len(), n);
        // The Lyapunov monitor runs (the model is the plant's, d = "spr").
        assert!(sa["lyapunov_increases"].is_u64(), "{sa}");
        assert_eq!(keys(&sa), keys(&s6), "{n}");
        assert!(
            sa["tail_rms_error"].is_f64() && sa["growth_rate"].is_f64(),
            "{sa}"
        );
    }
    let f = dir.path().join("wide.toml");
    fs::write(&f, rbf(65, "1")).unwrap();
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .arg("simulate")
        .arg(&f)
        .arg("--out")
        .arg(dir.path().join("wide"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("plant.basis"), "{err}");
    assert!(err.contains("64"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(!dir.path().join("wide").exists());
}

/// A run with channels that diverged at its first step (a non-finite input
/// at k = 0) reported `"rms_error": [0, 0]`, numbers that claim perfect
/// tracking; with no step before the divergence they are null, as for one
/// channel.
#[test]
fn a_channel_run_diverged_at_its_first_step_reports_no_error_statistics() {
    let dir = tempfile::tempdir().unwrap();
    let text = fs::read_to_string(scenarios().join("mimo-normal-form.toml")).unwrap();
    let edited = text
        .replacen(
            "theta = [0.1, 0.2]",
            "theta = [0.1, 0.2]\ninitial = [[1000.0], [0.0]]",
            1,
        )
        .replacen(
            "[[0.8, 1.0], [0.5, 0.6]]",
            "[[1e306, 1e306], [0.5, 0.6]]",
            1,
        )
        .replacen("\nd = \"spr\"\n", "\nd = 1.0\n", 1);
    assert!(edited.contains("\nd = 1.0\n"));
    let f = dir.path().join("d0.toml");
    fs::write(&f, edited).unwrap();
    let (trace, s) = simulate(&f, &dir.path().join("d0"));
    assert_eq!(s["outcome"], "diverged", "{s}");
    assert_eq!(s["diverged_at"], 0, "{s}");
    assert_eq!(s["steps"], 0, "{s}");
    assert!(s["rms_error"].is_null(), "{s}");
    assert!(s["max_abs_error"].is_null(), "{s}");
    assert_eq!(trace.lines().count(), 1, "{trace}");
}

/// The plot of a run with channels labelled its disturbance windows
/// "shaded", where the one-channel plot says "disturbance on": the same words
/// now, for channel 1's pulse of the shipped two-channel file.
#[test]
fn the_channel_plot_names_the_disturbance_window_as_the_one_channel_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    simulate(&scenarios().join("mimo-normal-form.toml"), &out);
    let svg = fs::read_to_string(out.join("plot.svg")).unwrap();
    assert!(svg.contains(">\ndisturbance on\n<"), "no legend entry");
    assert!(!svg.contains(">\nshaded\n<"));
}
