//! `dtfel sweep` writes what it wrote before it became a front over the study
//! engine, byte for byte: `map.csv`, `summary.json`, `map.svg`, `map.png`, the
//! `--json` summary, a shard folder, and what `dtfel merge` makes of the shards.
//!
//! Fixtures (in `tests/fixtures/sweep/`) were written by the `dtfel` binary of
//! the commit that added this test, before the sweep was rebuilt on the study
//! engine; never regenerate them for a change that is not meant to alter a
//! sweep's output (and say so in the commit if one is).

use assert_cmd::Command;
use std::fs;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/sweep")
        .join(name)
}

fn dtfel(args: &[&str], out: &Path) -> Vec<u8> {
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .args(args)
        .arg("--out")
        .arg(out)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o.stdout
}

/// Every file of `expected` is in `got` with the same bytes, and `got` has no other file.
fn same_files(expected: &Path, got: &Path) {
    let names = |d: &Path| {
        let mut v: Vec<String> = fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n != "stdout.json")
            .collect();
        v.sort();
        v
    };
    assert_eq!(names(expected), names(got), "{}", got.display());
    for n in names(expected) {
        let a = fs::read(expected.join(&n)).unwrap();
        let b = fs::read(got.join(&n)).unwrap();
        if a != b {
            let line = String::from_utf8_lossy(&a)
                .lines()
                .zip(String::from_utf8_lossy(&b).lines())
                .position(|(x, y)| x != y);
            panic!(
                "{n} differs from {} (first differing line: {line:?})",
                expected.join(&n).display()
            );
        }
    }
}

fn s1_args(threads: &str) -> Vec<String> {
    [
        "sweep",
        &root().join("scenarios/s1.toml").display().to_string(),
        "--kp",
        "-1.2:1.2:9",
        "--kd",
        "-2.4:2.4:7",
        "--threads",
        threads,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect()
}

#[test]
fn sweep_of_s1_writes_the_frozen_files() {
    let tmp = tempfile::tempdir().unwrap();
    for threads in ["1", "2"] {
        let args = s1_args(threads);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = tmp.path().join(format!("t{threads}"));
        let stdout = dtfel(&args, &out);
        same_files(&fixture("s1"), &out);
        assert_eq!(stdout, fs::read(fixture("s1/stdout.json")).unwrap());
    }
}

#[test]
fn sweep_of_s3_with_a_tolerance_writes_the_frozen_files() {
    let tmp = tempfile::tempdir().unwrap();
    let s3 = root().join("scenarios/s3.toml").display().to_string();
    let out = tmp.path().join("out");
    let stdout = dtfel(
        &[
            "sweep",
            &s3,
            "--kp",
            "0:0.9:6",
            "--kd",
            "-0.9:0.9:5",
            "--tol",
            "0.05",
        ],
        &out,
    );
    same_files(&fixture("s3"), &out);
    assert_eq!(stdout, fs::read(fixture("s3/stdout.json")).unwrap());
}

#[test]
fn sweep_shards_and_their_merge_write_the_frozen_files() {
    let tmp = tempfile::tempdir().unwrap();
    let mut dirs = Vec::new();
    for i in 0..3 {
        let mut args = s1_args("2");
        args.push("--shard".into());
        args.push(format!("{i}/3"));
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = tmp.path().join(format!("shard{i}"));
        dtfel(&args, &out);
        dirs.push(out);
    }
    same_files(&fixture("s1-shard-1-of-3"), &dirs[1]);
    // Merged in another order than computed.
    let merged = tmp.path().join("merged");
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .arg("merge")
        .args([&dirs[2], &dirs[0], &dirs[1]])
        .arg("--out")
        .arg(&merged)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    same_files(&fixture("s1"), &merged);
    assert_eq!(o.stdout, fs::read(fixture("s1/stdout.json")).unwrap());
}
