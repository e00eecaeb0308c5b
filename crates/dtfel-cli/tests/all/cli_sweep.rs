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

/// Every file of a sweep (map.csv, map.svg, map.png, summary.json) is the
/// same bytes for 1, 2 and 3 threads on a grid large enough that the
/// engine's chunks differ with the thread count (2091 points: 64 a chunk on
/// one thread, 32 on two, 21 on three) and that the rows, the region map
/// and the figure's two files are made side by side with the simulations.
#[test]
fn files_do_not_depend_on_the_thread_count_across_chunks() {
    let tmp = tempfile::tempdir().unwrap();
    let files = |threads: &str| {
        let out = format!("t{threads}");
        let csv = sweep(tmp.path(), &out, threads, "-1.2:1.2:41", "-2.4:2.4:51");
        assert_eq!(csv.lines().count(), 1 + 41 * 51);
        ["map.svg", "map.png", "summary.json"]
            .iter()
            .map(|f| std::fs::read(tmp.path().join(&out).join(f)).unwrap())
            .chain([csv.into_bytes()])
            .collect::<Vec<_>>()
    };
    let one = files("1");
    assert_eq!(one, files("2"));
    assert_eq!(one, files("3"));
    // Not a trivial map: every outcome of the wide grid is in it.
    let csv = String::from_utf8(one[3].clone()).unwrap();
    for label in ["converged", "diverged"] {
        assert!(csv.contains(&format!(",{label},")), "{label}");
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

fn arm() -> std::path::PathBuf {
    scenarios().join("two-link-arm.toml")
}

/// `map.csv`'s rows after the header, split.
fn rows(csv: &str) -> Vec<Vec<String>> {
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn sweep_file(cwd: &Path, file: &Path, args: &[&str], out: &str) -> (String, Value) {
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(cwd)
        .arg("sweep")
        .arg(file)
        .args(args)
        .args(["--out", out, "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: Value = serde_json::from_slice(&o.stdout).unwrap();
    let csv = std::fs::read_to_string(cwd.join(out).join("map.csv")).unwrap();
    (csv, summary)
}

/// Issue 13: `sweep --channel I` on the two-link arm sets channel I's gains
/// and nothing else: a point of channel 1's sweep is the run of the file
/// with channel 1's gains edited, swept on channel 2 at channel 2's own gains.
#[test]
fn channel_sweep_sets_that_channel_s_gains_only() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let grid = ["--kp", "-9000:-6000:2", "--kd", "8000:9000:2"];
    let mut args = vec!["--channel", "1", "--threads", "2"];
    args.extend(grid);
    let (csv, summary) = sweep_file(t, &arm(), &args, "ch1");
    assert_eq!(
        csv.lines().next().unwrap(),
        "kp,kd,outcome,rms_tail,diverged_at,growth_rate"
    );
    let map = rows(&csv);
    assert_eq!(map.len(), 4);
    // No exact region for a continuous plant: no comparison with one.
    assert_eq!(summary["points"], 4);
    assert!(summary.get("converged_outside_pr").is_none(), "{summary}");
    assert!(summary.get("diverged_inside_pr").is_none(), "{summary}");
    for name in ["map.svg", "map.png", "summary.json"] {
        assert!(t.join("ch1").join(name).is_file(), "{name}");
    }
    // The same on one thread.
    args[3] = "1";
    assert_eq!(sweep_file(t, &arm(), &args, "ch1-one").0, csv);
    let text = std::fs::read_to_string(arm()).unwrap();
    let line = "gains = [[-8000.0, 8400.0], [-8000.0, 8400.0]]";
    assert!(text.contains(line));
    for (i, r) in map.iter().enumerate() {
        let edited = text.replace(
            line,
            &format!("gains = [[{}, {}], [-8000.0, 8400.0]]", r[0], r[1]),
        );
        let file = t.join(format!("edited{i}.toml"));
        std::fs::write(&file, edited).unwrap();
        let (one, _) = sweep_file(
            t,
            &file,
            &[
                "--channel",
                "2",
                "--kp",
                "-8000:-8000:1",
                "--kd",
                "8400:8400:1",
            ],
            &format!("ch2-{i}"),
        );
        let got = &rows(&one)[0];
        assert_eq!(got[2..], r[2..], "point {i}: {r:?}");
    }
}

#[test]
fn channel_is_refused_where_it_cannot_apply_naming_the_flag_and_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let (s1, arm) = (scenarios().join("s1.toml"), arm());
    let cases: Vec<(&Path, Vec<&str>, &str)> = vec![
        (&s1, vec!["--channel", "1"], "one channel"),
        (&arm, vec![], "2 channels"),
        (&arm, vec!["--channel", "0"], "1..2"),
        (&arm, vec!["--channel", "3"], "1..2"),
    ];
    for (file, extra, needle) in cases {
        let o = Command::cargo_bin("dtfel")
            .unwrap()
            .current_dir(tmp.path())
            .arg("sweep")
            .arg(file)
            .args(["--kp", "0:1:2", "--kd", "0:1:2"])
            .args(&extra)
            .args(["--out", "out"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains("error: --channel:"), "{extra:?}: {err}");
        assert!(err.contains(needle), "{extra:?}: {err}");
        // And the file whose channels it picks from.
        assert!(
            err.contains(&file.display().to_string()),
            "{extra:?}: {err}"
        );
        assert_eq!(err.trim().lines().count(), 1);
        assert!(!tmp.path().join("out").exists());
    }
    // --help says what --channel does.
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .args(["sweep", "--help"])
        .output()
        .unwrap();
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("--channel <I>"), "{help}");
    assert!(help.contains("worst of its channels"), "{help}");
}

/// `--channel i` of the shipped two-channel normal-form file: the grid's
/// first point is the file's gains of channel i, and its outcome and
/// divergence are `dtfel simulate`'s on the file; the swept channel's exact
/// PR region is drawn (summary.json has the two counts against it), and the
/// map differs between the channels.
#[test]
fn a_sweep_of_one_channel_of_a_normal_form_file_is_simulate_at_its_gains() {
    let tmp = tempfile::tempdir().unwrap();
    let mimo = scenarios().join("mimo-normal-form.toml");
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(tmp.path())
        .arg("simulate")
        .arg(&mimo)
        .args(["--out", "sim", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let sim: Value = serde_json::from_slice(&o.stdout).unwrap();
    // The tail RMS of the worst channel (the first with the overall label),
    // from the trace: over the last quarter of the rows, summed in order.
    let trace = std::fs::read_to_string(tmp.path().join("sim/trace.csv")).unwrap();
    let head: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let worst = sim["channel_behaviour"]
        .as_array()
        .unwrap()
        .iter()
        .position(|b| *b == sim["behaviour"])
        .unwrap();
    let col = head
        .iter()
        .position(|c| *c == format!("e_{}", worst + 1))
        .unwrap();
    let errors: Vec<f64> = trace
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    let w = errors.len() / 4;
    let sum: f64 = errors[errors.len() - w..].iter().map(|e| e * e).sum();
    let tail = (sum / w as f64).sqrt();
    for (ch, kp, kd) in [("1", "0.8:1.2:3", "1:1.4:3"), ("2", "0.5:0.9:3", "0.6:1:3")] {
        let out = format!("ch{ch}");
        let o = Command::cargo_bin("dtfel")
            .unwrap()
            .current_dir(tmp.path())
            .arg("sweep")
            .arg(&mimo)
            .args([
                "--channel",
                ch,
                "--kp",
                kp,
                "--kd",
                kd,
                "--out",
                &out,
                "--json",
            ])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let counts: Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(counts["points"], 9);
        assert!(counts["converged_outside_pr"].is_u64(), "{counts}");
        assert!(counts["diverged_inside_pr"].is_u64(), "{counts}");
        let map = std::fs::read_to_string(tmp.path().join(&out).join("map.csv")).unwrap();
        let first: Vec<&str> = map.lines().nth(1).unwrap().split(',').collect();
        let lo = |g: &str| g.split(':').next().unwrap().parse::<f64>().unwrap();
        assert_eq!(first[0].parse::<f64>().unwrap(), lo(kp));
        assert_eq!(first[1].parse::<f64>().unwrap(), lo(kd));
        assert_eq!(first[2], sim["behaviour"].as_str().unwrap(), "channel {ch}");
        assert_eq!(first[3].parse::<f64>().unwrap(), tail, "channel {ch}");
        assert_eq!(first[4].is_empty(), sim["diverged_at"].is_null());
        assert!(tmp.path().join(&out).join("map.svg").is_file());
    }
}
