//! `dtfel reproduce`: the paper's figures, summary.json and the computed errata report.

use assert_cmd::Command;
use serde_json::Value;
use std::path::Path;

fn reproduce(cwd: &Path, out: &str) -> (String, String) {
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(cwd)
        .args(["reproduce", "--out", out])
        .output()
        .unwrap();
    let stdout = String::from_utf8(o.stdout).unwrap();
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert!(o.status.success(), "exit {:?}: {stderr}", o.status);
    assert!(!stderr.contains("panicked"));
    (stdout, stderr)
}

#[test]
fn reproduce_writes_every_artifact_only_inside_out() {
    let tmp = tempfile::tempdir().unwrap();
    let (stdout, stderr) = reproduce(tmp.path(), "rep");
    // Only the output folder appears in the working directory.
    let top: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(top, vec![std::ffi::OsString::from("rep")]);
    let dir = tmp.path().join("rep");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    names.sort();
    let mut expected: Vec<String> = [
        "fig3",
        "fig4",
        "fig5",
        "regions",
        "sweep-fel",
        "sweep-composite",
        "sweep-augmented-fel",
    ]
    .iter()
    .flat_map(|b| [format!("{b}.png"), format!("{b}.svg")])
    .chain(
        ["summary.json", "report.md", "report.html"]
            .iter()
            .map(|s| s.to_string()),
    )
    .collect();
    expected.sort();
    assert_eq!(
        names, expected,
        "no temporary files left, nothing else written"
    );
    for b in ["fig3", "fig4", "fig5", "regions"] {
        let png = std::fs::read(dir.join(format!("{b}.png"))).unwrap();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        let svg = std::fs::read_to_string(dir.join(format!("{b}.svg"))).unwrap();
        assert!(svg.contains("<svg"));
    }
    // Progress on stderr, a table on stdout.
    assert!(stderr.contains("fig3 fel"));
    assert!(stdout.contains("RMS [100,400)"));
    assert!(stdout.contains("12 of 12 confirmed"));
}

#[test]
fn summary_json_has_a_summary_per_figure_and_law() {
    let tmp = tempfile::tempdir().unwrap();
    reproduce(tmp.path(), "rep");
    let v: Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("rep/summary.json")).unwrap(),
    )
    .unwrap();
    for fig in ["fig3", "fig4", "fig5"] {
        let f = &v[fig];
        for key in [
            "outcome",
            "steps",
            "diverged_at",
            "rms_error",
            "max_abs_error",
            "theta_hat_final",
            "lyapunov_increases",
        ] {
            assert!(f.get(key).is_some(), "{fig}.{key}");
            for law in ["fel", "composite", "augmented-fel"] {
                assert!(f["laws"][law].get(key).is_some(), "{fig}.laws.{law}.{key}");
            }
        }
    }
    assert_eq!(v["fig3"]["outcome"], "completed");
    assert_eq!(v["fig5"]["outcome"], "completed");
    for law in ["fel", "composite"] {
        assert_eq!(v["fig4"]["laws"][law]["outcome"], "diverged");
        assert!(v["fig4"]["laws"][law]["diverged_at"].as_u64().unwrap() < 60);
        let t = v["fig3"]["laws"][law]["theta_hat_final"][0]
            .as_f64()
            .unwrap();
        assert!((t - 0.1).abs() < 1e-2, "{law}: {t}");
    }
}

#[test]
fn report_lists_all_twelve_errata_with_computed_verdicts() {
    let tmp = tempfile::tempdir().unwrap();
    reproduce(tmp.path(), "rep");
    let md = std::fs::read_to_string(tmp.path().join("rep/report.md")).unwrap();
    for n in 1..=12 {
        assert!(md.contains(&format!("### {n}. ")), "erratum {n} missing");
    }
    assert_eq!(md.matches("**Verdict:** confirmed").count(), 12);
    // The counterexample of erratum 2, computed: H(1) = -2.22...
    assert!(md.contains("| H(1) | -2.222222 |"));
    let html = std::fs::read_to_string(tmp.path().join("rep/report.html")).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert_eq!(html.matches("<svg").count(), 7, "seven figures inlined");
    assert!(md.contains("Empirical stability maps of the three laws"));
    assert!(
        !html.contains("src=\""),
        "self-contained: no external images"
    );
}

#[test]
fn default_out_is_a_fresh_folder() {
    let tmp = tempfile::tempdir().unwrap();
    for _ in 0..2 {
        let o = Command::cargo_bin("dtfel")
            .unwrap()
            .current_dir(tmp.path())
            .arg("reproduce")
            .output()
            .unwrap();
        assert!(o.status.success());
    }
    assert!(tmp.path().join("dtfel-out-reproduce/report.md").exists());
    assert!(tmp.path().join("dtfel-out-reproduce-2/report.md").exists());
}

#[test]
fn out_that_is_a_file_is_an_io_error() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("f"), b"x").unwrap();
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(tmp.path())
        .args(["reproduce", "--out", "f"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8(o.stderr).unwrap();
    assert_eq!(stderr.trim().lines().count(), 1, "{stderr}");
    assert!(!stderr.contains("panicked"));
}
