//! Command-line regressions for what fuzzing and the bad-input catalogue
//! (issue 6) found.

use assert_cmd::Command;

fn dtfel(args: &[&str], cwd: &std::path::Path) -> (Option<i32>, String, String) {
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(cwd)
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

/// `dtfel spr --num 1 --den "1 0 .. 0 0.5"` (z^40 + 0.5) failed with
/// "eigenvalue iteration (real Schur) did not converge" (exit 1).
#[test]
fn spr_of_z40_plus_half() {
    let dir = tempfile::tempdir().unwrap();
    let den = format!("1 {}0.5", "0 ".repeat(39));
    let (code, out, err) = dtfel(&["spr", "--num", "1", "--den", &den, "--json"], dir.path());
    assert_eq!(code, Some(0), "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["stable"], true);
    assert_eq!(v["positive_real"], false);
    assert!((v["min_re"].as_f64().unwrap() + 2.0).abs() < 1e-12);
}

/// The catalogue's `--out` cases printed the cause twice ("cannot use output
/// directory afile: it exists and is not a directory: it exists and is not a
/// directory"): the error printed its source and the chain printed it again.
#[test]
fn output_errors_do_not_repeat_their_cause() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("afile"), "").unwrap();
    for out in ["afile", "afile/sub"] {
        let (code, _, err) = dtfel(
            &["gains", "--kp", "0:1:2", "--kd", "0:1:2", "--out", out],
            dir.path(),
        );
        assert_eq!(code, Some(1), "{err}");
        let line = err.trim();
        assert!(
            line.starts_with(&format!("dtfel: error: cannot use output directory {out}")),
            "{line}"
        );
        let cause = line.rsplit(": ").next().unwrap();
        assert_eq!(line.matches(cause).count(), 1, "repeated cause in: {line}");
    }
}

/// Found while checking the fuzzer's `-1e308` inputs by hand: `dtfel spr ...
/// | head -3` ended with "dtfel: internal error: failed printing to stdout:
/// Broken pipe ... (please report this)". A closed stdout is an I/O failure:
/// exit 1 with one plain line.
#[test]
fn closed_stdout_is_not_an_internal_error() {
    use std::process::Stdio;
    let den = format!("1 {}0.5", "0 ".repeat(39));
    for _ in 0..5 {
        let mut child = std::process::Command::new(assert_cmd::cargo::cargo_bin("dtfel"))
            .args(["spr", "--num", "1", "--den", &den])
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !err.contains("internal error") && !err.contains("panicked"),
            "{err}"
        );
        if o.status.code() == Some(1) {
            assert_eq!(
                err.trim(),
                "dtfel: error: standard output closed early (broken pipe)"
            );
        } else {
            // The output fitted in the pipe before it was closed.
            assert_eq!(o.status.code(), Some(0), "{err}");
        }
    }
}

/// The scenario seeds `s1`, `s2`, `s3` and `robust` set `alpha` on the
/// composite law, which is refused now (a field with no effect): the fuzzer
/// started from seeds the loader throws out at once, so it never reached the
/// simulation with them. Every seed not named `bad-*` must run, and every
/// `bad-*` seed must be refused cleanly.
#[test]
fn the_scenario_seed_corpus_is_valid_except_its_bad_seeds() {
    let corpus =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/scenario");
    let mut seen = 0;
    for e in std::fs::read_dir(&corpus).unwrap() {
        let path = e.unwrap().path();
        if path.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        seen += 1;
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let dir = tempfile::tempdir().unwrap();
        std::fs::copy(&path, dir.path().join(&name)).unwrap();
        // csv-ref.toml reads ref.csv beside it (not a seed itself).
        let rows: String = (0..400)
            .map(|k| format!("{}\n", (k as f64 * 0.1).sin()))
            .collect();
        std::fs::write(dir.path().join("ref.csv"), format!("xd\n{rows}")).unwrap();
        let (code, _, err) = dtfel(&["simulate", &name, "--out", "o"], dir.path());
        if name.starts_with("bad-") {
            assert_eq!(code, Some(2), "{name}: {err}");
            assert!(err.starts_with("dtfel: error:"), "{name}: {err}");
        } else {
            assert_eq!(code, Some(0), "{name} is refused: {err}");
        }
    }
    assert!(seen >= 20, "{seen} seeds");
}
