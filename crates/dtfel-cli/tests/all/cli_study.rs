//! `dtfel study`, `--shard` and `dtfel merge`: shards merged in any order give
//! the unsharded run's files byte for byte; a point equals `dtfel simulate` of
//! the scenario with its values; grids are row-major; bad input exits 2.

use assert_cmd::Command;
use serde_json::Value;
use std::path::{Path, PathBuf};

fn scenarios() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn dtfel<S: AsRef<std::ffi::OsStr>>(cwd: &Path, args: &[S]) -> std::process::Output {
    Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap()
}

fn ok<S: AsRef<std::ffi::OsStr> + std::fmt::Debug>(cwd: &Path, args: &[S]) -> String {
    let o = dtfel(cwd, args);
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8(o.stdout).unwrap()
}

fn refused(cwd: &Path, args: &[&str]) -> String {
    let o = dtfel(cwd, args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {o:?}");
    let e = String::from_utf8(o.stderr).unwrap();
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn s1() -> String {
    scenarios().join("s1.toml").display().to_string()
}

/// Runs `cmd` whole, in 3 shards merged in the order 2, 0, 1, and in 2 shards
/// merged 1, 0; every output file must be the same bytes.
fn shards_merge_to_the_whole(cmd: &[&str], files: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let with = |extra: &[&str]| -> Vec<String> {
        cmd.iter().chain(extra).map(|s| s.to_string()).collect()
    };
    ok(t, &with(&["--out", "whole"]));
    for n in [3usize, 2] {
        let mut dirs = Vec::new();
        for i in 0..n {
            let d = format!("s{n}-{i}");
            let shard = format!("{i}/{n}");
            ok(t, &with(&["--shard", &shard, "--out", &d]));
            assert!(t.join(&d).join("shard.json").is_file());
            dirs.push(d);
        }
        dirs.rotate_right(1);
        let out = format!("merged{n}");
        let mut args = vec!["merge"];
        args.extend(dirs.iter().map(String::as_str));
        args.extend(["--out", &out]);
        ok(t, &args);
        for f in files {
            let a = std::fs::read(t.join("whole").join(f)).unwrap();
            let b = std::fs::read(t.join(&out).join(f)).unwrap();
            assert!(a == b, "{f} differs after merging {n} shards");
        }
    }
}

#[test]
fn grid_study_shards_merge_to_the_unsharded_files() {
    shards_merge_to_the_whole(
        &[
            "study",
            &s1(),
            "--vary",
            "plant.theta[0]=0.05:0.6:4",
            "--vary",
            "controller.gains[1]=0.2:2.2:5",
        ],
        &["study.csv", "summary.json", "study.svg", "study.png"],
    );
}

#[test]
fn random_study_shards_merge_to_the_unsharded_files() {
    shards_merge_to_the_whole(
        &[
            "study",
            &s1(),
            "--vary",
            "controller.gamma~U(0.01,2)",
            "--vary",
            "disturbance.amplitude~N(0.5,0.5)",
            "--samples",
            "23",
            "--seed",
            "5",
        ],
        &["study.csv", "summary.json", "study.svg", "study.png"],
    );
}

#[test]
fn sweep_shards_merge_to_the_unsharded_files() {
    shards_merge_to_the_whole(
        &["sweep", &s1(), "--kp", "-1:2:7", "--kd", "-1:2:5"],
        &["map.csv", "summary.json", "map.svg", "map.png"],
    );
}

fn csv(path: &Path) -> Vec<Vec<String>> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| l.split(',').map(String::from).collect())
        .collect()
}

#[test]
fn grid_is_row_major_and_each_point_is_the_simulation_with_its_values() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    ok(
        t,
        &[
            "study",
            &s1(),
            "--vary",
            "plant.theta[0]=0.05:0.65:3",
            "--vary",
            "controller.gamma=0.05:0.45:3",
            "--out",
            "st",
        ],
    );
    let rows = csv(&t.join("st/study.csv"));
    assert_eq!(
        rows[0],
        [
            "plant.theta[0]",
            "controller.gamma",
            "outcome",
            "rms_tail",
            "max_abs_error",
            "diverged_at",
            "theta_hat_1"
        ]
    );
    assert_eq!(rows.len(), 10);
    let text = std::fs::read_to_string(scenarios().join("s1.toml")).unwrap();
    for (i, r) in rows[1..].iter().enumerate() {
        // The last field varies fastest.
        let theta: f64 = r[0].parse().unwrap();
        let gamma: f64 = r[1].parse().unwrap();
        assert_eq!(theta, [0.05, 0.35, 0.65][i / 3]);
        assert!((gamma - [0.05, 0.25, 0.45][i % 3]).abs() < 1e-15);
        // The same scenario edited by hand and simulated.
        let edited = text
            .replace("theta = [0.1]", &format!("theta = [{theta:?}]"))
            .replace("gamma = 0.1", &format!("gamma = {gamma:?}"));
        assert_ne!(edited, text);
        let f = t.join(format!("p{i}.toml"));
        std::fs::write(&f, edited).unwrap();
        let out = ok(
            t,
            &[
                "simulate",
                f.to_str().unwrap(),
                "--out",
                &format!("sim{i}"),
                "--json",
            ],
        );
        let s: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(
            r[4].parse::<f64>().unwrap(),
            s["max_abs_error"].as_f64().unwrap()
        );
        assert_eq!(
            r[6].parse::<f64>().unwrap(),
            s["theta_hat_final"][0].as_f64().unwrap()
        );
        let completed = s["outcome"] == "completed";
        assert_eq!(r[2] == "diverged", !completed, "{r:?}");
        // One outcome rule for study and simulate.
        assert_eq!(r[2], s["behaviour"].as_str().unwrap(), "{r:?}");
    }
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(t.join("st/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["points"], 9);
    let total: u64 = summary["outcomes"]
        .as_object()
        .unwrap()
        .values()
        .map(|v| v.as_u64().unwrap())
        .sum();
    assert_eq!(total, 9);
    // The maximum of the tail RMS is the largest value in the file.
    let max = rows[1..]
        .iter()
        .filter_map(|r| r[3].parse::<f64>().ok())
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(summary["rms_tail_quantiles"]["1"].as_f64().unwrap(), max);
}

/// Every file of a study is the same bytes for 1, 2 and 3 threads: a
/// sampled study (the histogram figure) and a two-field grid (the map
/// figure), both larger than a block of `study.csv`'s rows formatted in
/// parallel (256) and than the engine's chunks.
#[test]
fn study_does_not_depend_on_the_thread_count() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let run = |vary: &[&str], threads: &str, out: &str| {
        let mut args = vec!["study".to_string(), s1()];
        for v in vary {
            args.extend(["--vary".to_string(), v.to_string()]);
        }
        if vary.len() == 1 {
            args.extend(["--samples".into(), "600".into()]);
        }
        args.extend([
            "--threads".into(),
            threads.into(),
            "--out".into(),
            out.into(),
        ]);
        ok(t, &args.iter().map(String::as_str).collect::<Vec<_>>());
        ["study.csv", "summary.json", "study.svg", "study.png"]
            .map(|f| std::fs::read(t.join(out).join(f)).unwrap())
    };
    let sampled = ["controller.gamma~U(0.01,3)"];
    let grid = [
        "controller.gains[0]=-1.2:1.2:31",
        "controller.gains[1]=-2.4:2.4:29",
    ];
    for (name, vary) in [("sampled", &sampled[..]), ("grid", &grid[..])] {
        let one = run(vary, "1", &format!("{name}1"));
        assert_eq!(one, run(vary, "2", &format!("{name}2")), "{name}");
        assert_eq!(one, run(vary, "3", &format!("{name}3")), "{name}");
    }
}

#[test]
fn samples_are_seeded_and_within_their_range() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let run = |seed: &str, out: &str| {
        ok(
            t,
            &[
                "study",
                &s1(),
                "--vary",
                "controller.gamma~U(0.05,0.2)",
                "--samples",
                "40",
                "--seed",
                seed,
                "--out",
                out,
            ],
        );
        csv(&t.join(out).join("study.csv"))[1..]
            .iter()
            .map(|r| r[0].parse::<f64>().unwrap())
            .collect::<Vec<_>>()
    };
    let a = run("1", "a");
    let b = run("1", "b");
    let c = run("2", "c");
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.iter().all(|x| (0.05..0.2).contains(x)), "{a:?}");
}

#[test]
fn bad_study_input_is_refused_naming_the_field() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let s = s1();
    let e = refused(t, &["study", &s, "--vary", "plant.thetaa[0]=0:1:3"]);
    assert!(e.contains("plant.thetaa"), "{e}");
    let e = refused(t, &["study", &s, "--vary", "plant.theta[3]=0:1:3"]);
    assert!(e.contains("out of range"), "{e}");
    let e = refused(t, &["study", &s, "--vary", "controller.law=0:1:3"]);
    assert!(e.contains("not a number"), "{e}");
    let e = refused(t, &["study", &s, "--vary", "output.every=1:3:3"]);
    assert!(e.contains("no effect"), "{e}");
    let e = refused(
        t,
        &[
            "study",
            &s,
            "--vary",
            "controller.gamma=0:1:3",
            "--samples",
            "4",
        ],
    );
    assert!(e.contains("--vary"), "{e}");
    let e = refused(t, &["study", &s, "--vary", "controller.gamma~U(0,1)"]);
    assert!(e.contains("--samples"), "{e}");
    let e = refused(
        t,
        &[
            "study",
            &s,
            "--vary",
            "controller.gamma~U(1,0)",
            "--samples",
            "3",
        ],
    );
    assert!(e.contains("LO < HI"), "{e}");
    let e = refused(t, &["study", &s, "--vary", "steps=10.5:20:3"]);
    assert!(e.contains("whole number"), "{e}");
    let e = refused(
        t,
        &[
            "study",
            &s,
            "--vary",
            "controller.gamma=0:1:3",
            "--shard",
            "3/3",
        ],
    );
    assert!(e.contains("--shard"), "{e}");
    let e = refused(
        t,
        &[
            "sweep", &s, "--kp", "0:1:2", "--kd", "0:1:2", "--shard", "x",
        ],
    );
    assert!(e.contains("--shard"), "{e}");
}

#[test]
fn merge_refuses_missing_duplicate_and_foreign_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let s = s1();
    for (i, d) in [(0, "a0"), (1, "a1"), (2, "a2")] {
        let sh = format!("{i}/3");
        ok(
            t,
            &[
                "study",
                &s,
                "--vary",
                "controller.gamma=0.1:1:4",
                "--shard",
                &sh,
                "--out",
                d,
            ],
        );
    }
    ok(
        t,
        &[
            "study",
            &s,
            "--vary",
            "controller.gamma=0.1:1:5",
            "--shard",
            "0/3",
            "--out",
            "b0",
        ],
    );
    let e = refused(t, &["merge", "a0", "a1", "--out", "m"]);
    assert!(e.contains("shard 2/3 is missing"), "{e}");
    let e = refused(t, &["merge", "a0", "a1", "a1", "a2", "--out", "m"]);
    assert!(e.contains("also in"), "{e}");
    let e = refused(t, &["merge", "b0", "a1", "a2", "--out", "m"]);
    assert!(e.contains("another run"), "{e}");
    let e = refused(t, &["merge", "nowhere", "--out", "m"]);
    assert!(e.contains("not a shard folder"), "{e}");
    assert!(!t.join("m").exists());
}

/// A study of a continuous plant (the two-link arm) by a parameter path:
/// each point is `simulate` of the file with that value; `max_abs_error` is
/// the largest of the channels'.
#[test]
fn a_study_of_a_continuous_plant_is_the_simulation_at_each_point() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let arm = scenarios().join("two-link-arm.toml");
    ok(
        t,
        &[
            "study",
            arm.to_str().unwrap(),
            "--vary",
            "plant.params.a1=3.0:3.6:2",
            "--out",
            "st",
        ],
    );
    let rows = csv(&t.join("st/study.csv"));
    assert_eq!(rows.len(), 3);
    assert_eq!(rows[0][0], "plant.params.a1");
    let text = std::fs::read_to_string(&arm).unwrap();
    for (i, r) in rows[1..].iter().enumerate() {
        let edited = text.replace("a1 = 3.34", &format!("a1 = {}", r[0]));
        assert_ne!(edited, text);
        let f = t.join(format!("p{i}.toml"));
        std::fs::write(&f, edited).unwrap();
        let out = ok(
            t,
            &[
                "simulate",
                f.to_str().unwrap(),
                "--out",
                &format!("sim{i}"),
                "--json",
            ],
        );
        let s: Value = serde_json::from_str(&out).unwrap();
        let max = s["max_abs_error"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .fold(0.0, f64::max);
        assert_eq!(r[3].parse::<f64>().unwrap(), max, "{r:?}");
        for j in 0..4 {
            assert_eq!(
                r[5 + j].parse::<f64>().unwrap(),
                s["theta_hat_final"][j].as_f64().unwrap()
            );
        }
        assert_eq!(r[1] == "diverged", s["outcome"] == "diverged", "{r:?}");
        assert_eq!(r[4].is_empty(), s["diverged_at"].is_null(), "{r:?}");
    }
}

/// The numbers of a JSON list `"key": [..]` read from the text with Rust's
/// exact parser (serde_json's default float parsing may be off by an ulp).
fn raw_numbers(json: &str, key: &str) -> Vec<f64> {
    let at = json.find(&format!("\"{key}\"")).unwrap();
    let open = at + json[at..].find('[').unwrap();
    let close = open + json[open..].find(']').unwrap();
    json[open + 1..close]
        .split(',')
        .map(|x| x.trim().parse().unwrap())
        .collect()
}

/// A study of the shipped two-channel normal-form file over a gain of
/// channel 2 and channel 1's disturbance: every point is `dtfel simulate` of
/// the file edited to its values (outcome, max |e| over the channels, the
/// final estimate), and the files are the same for 1 and 2 threads.
#[test]
fn a_study_of_a_two_channel_normal_form_file_is_the_simulation_at_each_point() {
    let tmp = tempfile::tempdir().unwrap();
    let t = tmp.path();
    let mimo = scenarios().join("mimo-normal-form.toml");
    let args = |threads: &str, out: &str| {
        vec![
            "study".to_string(),
            mimo.display().to_string(),
            "--vary".into(),
            "controller.gains[1][1]=0.6:1.4:3".into(),
            "--vary".into(),
            "disturbance[0].amplitude=0.5:2.5:3".into(),
            "--threads".into(),
            threads.into(),
            "--out".into(),
            out.into(),
        ]
    };
    ok(t, &args("1", "one"));
    ok(t, &args("2", "two"));
    for f in ["study.csv", "summary.json"] {
        assert_eq!(
            std::fs::read(t.join("one").join(f)).unwrap(),
            std::fs::read(t.join("two").join(f)).unwrap(),
            "{f}"
        );
    }
    let rows = csv(&t.join("one/study.csv"));
    assert_eq!(rows.len(), 10);
    assert_eq!(rows[0][6], "theta_hat_1");
    assert_eq!(rows[0][7], "theta_hat_2");
    let text = std::fs::read_to_string(&mimo).unwrap();
    let mut maxima = std::collections::HashSet::new();
    for (i, r) in rows[1..].iter().enumerate() {
        let edited = text
            .replace(
                "gains = [[0.8, 1.0], [0.5, 0.6]]",
                &format!("gains = [[0.8, 1.0], [0.5, {}]]", r[0]),
            )
            .replace(
                "kind = \"pulse\"\namplitude = 0.5",
                &format!("kind = \"pulse\"\namplitude = {}", r[1]),
            );
        assert_eq!(edited == text, i == 0, "{r:?}");
        let f = t.join(format!("p{i}.toml"));
        std::fs::write(&f, edited).unwrap();
        let out = ok(
            t,
            &[
                "simulate",
                f.to_str().unwrap(),
                "--out",
                &format!("sim{i}"),
                "--json",
            ],
        );
        let s: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(r[2], s["behaviour"].as_str().unwrap(), "{r:?}");
        let max = raw_numbers(&out, "max_abs_error")
            .into_iter()
            .fold(0.0, f64::max);
        assert_eq!(r[4].parse::<f64>().unwrap(), max, "{r:?}");
        let theta = raw_numbers(&out, "theta_hat_final");
        assert_eq!(theta.len(), 2);
        for j in 0..2 {
            assert_eq!(r[6 + j].parse::<f64>().unwrap(), theta[j], "{r:?}");
        }
        assert_eq!(r[5].is_empty(), s["diverged_at"].is_null(), "{r:?}");
        maxima.insert(r[4].clone());
    }
    // The values change the runs.
    assert!(maxima.len() > 1);
}
