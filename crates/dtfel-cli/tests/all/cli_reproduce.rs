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
        "robust",
        "arm",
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
    for b in ["fig3", "fig4", "fig5", "regions", "robust"] {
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
    assert_eq!(
        html.matches("<svg").count(),
        9,
        "nine figures inlined (the arm's included)"
    );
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

/// The robust scenarios reproduce runs (embedded copies of these files).
const ROBUST: [(&str, &str, &str); 4] = [
    ("projection", "robust-projection", "projection"),
    ("dead-zone", "robust-dead-zone", "dead_zone"),
    ("leakage", "robust-leakage", "leakage"),
    ("disturbance", "robust-disturbance", "leakage"),
];

fn scenario_steps(file: &str) -> u64 {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../scenarios/{file}.toml"));
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .find_map(|l| l.strip_prefix("steps = "))
        .unwrap()
        .trim()
        .parse()
        .unwrap()
}

#[test]
fn robust_figure_summary_and_report_show_each_safeguard() {
    let tmp = tempfile::tempdir().unwrap();
    let (stdout, _) = reproduce(tmp.path(), "rep");
    let dir = tmp.path().join("rep");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let robust = v["robust"].as_object().expect("summary.json: robust");
    assert_eq!(robust.len(), ROBUST.len(), "{robust:?}");
    let svg = std::fs::read_to_string(dir.join("robust.svg")).unwrap();
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    for (id, file, safeguard) in ROBUST {
        let r = &robust[id];
        assert_eq!(r["scenario"], file, "{id}");
        assert_eq!(r["safeguard"], safeguard, "{id}");
        for run in ["with", "without"] {
            for key in [
                "outcome",
                "steps",
                "diverged_at",
                "theta_hat_final",
                "max_abs_theta_hat",
                "theta_updates",
            ] {
                assert!(r[run].get(key).is_some(), "robust.{id}.{run}.{key}");
            }
        }
        // With the safeguard: every step runs and the estimate stays bounded.
        let with = &r["with"];
        assert_eq!(with["outcome"], "completed", "{id}: {with}");
        assert!(with["diverged_at"].is_null());
        assert_eq!(
            with["steps"].as_u64().unwrap(),
            scenario_steps(file),
            "{id}"
        );
        let max = with["max_abs_theta_hat"].as_f64().unwrap();
        assert!(max.is_finite() && max < 2.0, "{id}: max |theta^| = {max}");
        let last = with["theta_hat_final"][0].as_f64().unwrap();
        assert!(last.abs() <= max, "{id}");
        // Bounded by adapting, not by switching adaptation off.
        let updates = with["theta_updates"].as_u64().unwrap();
        assert!(updates >= 20, "{id}: only {updates} updates");
        // Without it: the estimate drifts and the run diverges.
        let bare = &r["without"];
        assert_eq!(bare["outcome"], "diverged", "{id}: {bare}");
        let at = bare["diverged_at"].as_u64().unwrap();
        assert!(bare["max_abs_theta_hat"].as_f64().unwrap() > 10.0 * max.max(0.1));
        // The figure marks the step; the report has both runs.
        assert!(
            svg.contains(&format!("without: diverged at k = {at}")),
            "{id}: no divergence mark at {at}"
        );
        assert!(md.contains(&format!("| {file} |")), "{id} not in report.md");
        assert!(md.contains(&format!("diverged at k = {at}")));
        assert!(
            html.contains(&format!("<td>{file}</td>")),
            "{id} not in report.html"
        );
        assert!(stdout.contains(&format!("robust {id}")));
    }
    // The persistent disturbance drifts slowly: thousands of steps before it diverges.
    assert!(
        robust["disturbance"]["without"]["diverged_at"]
            .as_u64()
            .unwrap()
            > 1000
    );
    // The dead zone: the report says, from the run, how often and until when it let updates through.
    let dz = &robust["dead-zone"];
    let updates = dz["with"]["theta_updates"].as_u64().unwrap();
    let note = format!(
        "robust-dead-zone: with dead_zone = {} the estimate changed at {updates} of {} steps, the last time at k = ",
        dz["setting"].as_str().unwrap(),
        dz["with"]["steps"]
    );
    assert!(md.contains(&note), "no dead-zone note: {note}");
    assert!(!md.contains("never moved"));
    assert!(md.contains("## Robust adaptation"));
    assert!(md.contains("![robust](robust.svg)"));
    assert!(md.contains(
        "4 of 4 scenarios: bounded (completed) with the safeguard, diverged without it."
    ));
    assert!(!md.contains("NOT shown"));
    assert!(html.contains("<h2>Robust adaptation"));
}

#[test]
fn reproduce_shows_the_arm_learning_tenfold_better_than_fixed() {
    let tmp = tempfile::tempdir().unwrap();
    let _ = reproduce(tmp.path(), "rep");
    let dir = tmp.path().join("rep");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let arm = &v["arm"];
    let ratio = arm["ratio"].as_f64().expect("summary.json: arm.ratio");
    assert!(ratio >= 10.0, "{arm}");
    assert_eq!(arm["true_parameters"].as_array().unwrap().len(), 4);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("## The two-link arm"),
        "report.md lacks the arm section"
    );
    assert!(md.contains("![arm](arm.svg)"));
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    assert!(html.contains("The two-link arm") && html.trim_end().ends_with("</html>"));
}

/// Issue 11: summary.json lacked the errata's verdicts and the region and
/// sweep counts (a script had to read markdown); erratum 1 printed an empty
/// "(inside: )"; erratum 2 said "confirmed" beside 6 unexplained disagreeing
/// points (grid points within rounding of the line Kd = Kp + 1, where d is
/// undefined); report.html lacked report.md's estimates and drew the three
/// sweep maps a third of the page wide.
#[test]
fn summary_and_report_carry_every_verdict_and_count() {
    let tmp = tempfile::tempdir().unwrap();
    reproduce(tmp.path(), "rep");
    let dir = tmp.path().join("rep");
    let v: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    let errata = v["errata"].as_array().expect("errata array");
    assert_eq!(errata.len(), 12);
    for (i, e) in errata.iter().enumerate() {
        assert_eq!(e["number"], i as u64 + 1);
        let verdict = e["verdict"].as_str().unwrap();
        assert!(verdict == "confirmed" || verdict == "not confirmed");
        // The report says the same.
        let title = e["title"].as_str().unwrap();
        assert!(md.contains(&format!("### {}. {title}", i + 1)), "{title}");
        assert!(!e["findings"].as_array().unwrap().is_empty());
    }
    assert!(!md.contains("(inside: )"));
    let e2 = errata[1]["findings"]
        .as_array()
        .unwrap()
        .iter()
        .find(|f| f["label"].as_str().unwrap().contains("agrees with"))
        .expect("erratum 2's grid check");
    let text = e2["value"].as_str().unwrap();
    assert!(text.contains(" 0 disagree"), "{text}");
    assert!(text.contains("Kd = Kp + 1"), "{text}");
    // Region counts as in the report's table.
    let r = &v["regions"];
    for key in ["schur", "paper", "pr", "spr"] {
        assert!(r[key].as_u64().is_some(), "regions.{key}");
    }
    assert!(md.contains(&format!("| Schur stable | {} |", r["schur"])));
    // Sweep counts: every label, summing to the points.
    for law in ["fel", "composite", "augmented-fel"] {
        let c = &v["sweeps"][law];
        let total: u64 = ["converged", "bounded", "growing", "diverged", "undefined"]
            .iter()
            .map(|k| c[k].as_u64().unwrap())
            .sum();
        assert_eq!(total, c["points"].as_u64().unwrap(), "{law}");
        assert!(md.contains(&format!(
            "| {law} | {} | {} | {} |",
            c["converged"], c["bounded"], c["growing"]
        )));
    }
    // The HTML has the estimates and the outcome rules, and no side-by-side maps.
    assert_eq!(html.matches("θ^ at k = 399").count(), 3);
    assert!(html.contains("growing"));
    assert!(!html.contains("display:flex"));
}

/// fig4's symlog axes were labelled like linear ones, the disturbance
/// window had no legend entry, and docs/fig3.png (shown in the README) was
/// an older rendering than `reproduce` makes (docs/regions.png too, once the
/// grid points became exact decimals).
#[test]
fn figures_name_their_scales_and_the_disturbance_and_docs_fig3_is_current() {
    let tmp = tempfile::tempdir().unwrap();
    reproduce(tmp.path(), "rep");
    let dir = tmp.path().join("rep");
    let fig4 = std::fs::read_to_string(dir.join("fig4.svg")).unwrap();
    for label in [
        "x_d and y (symlog)",
        "error e (symlog)",
        "estimate (symlog)",
    ] {
        assert!(
            fig4.contains(&format!(">\n{label}\n<")),
            "fig4 lacks {label:?}"
        );
    }
    let fig3 = std::fs::read_to_string(dir.join("fig3.svg")).unwrap();
    assert!(!fig3.contains("(symlog)"));
    assert!(
        fig3.contains(">\ndisturbance on\n<"),
        "fig3 has no legend entry for the disturbance"
    );
    assert!(fig3.contains(">\ntheta = 0.1 (true)\n<"));
    // S2 diverges before its disturbance starts: no window, no entry.
    assert!(!fig4.contains("disturbance on"));
    // The README shows docs/fig3.png and docs/regions.png: what reproduce renders now.
    for png in ["fig3.png", "regions.png"] {
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs")
            .join(png);
        assert!(
            std::fs::read(&shipped).unwrap() == std::fs::read(dir.join(png)).unwrap(),
            "docs/{png} is not what reproduce renders now: copy the new {png} there"
        );
    }
}
