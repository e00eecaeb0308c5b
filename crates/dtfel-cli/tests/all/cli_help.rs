//! What a new user reads: the README's links to the docs, the limits in each
//! command's `--help`, and error lines that point to the right `--help`.

use assert_cmd::Command;
use std::path::Path;

fn dtfel(args: &[&str]) -> (Option<i32>, String, String) {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(dir.path())
        .args(args)
        .output()
        .unwrap();
    assert!(
        std::fs::read_dir(dir.path()).unwrap().next().is_none(),
        "{args:?} wrote files"
    );
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn help(sub: &str) -> String {
    let (code, out, err) = dtfel(&[sub, "--help"]);
    assert_eq!(code, Some(0), "{err}");
    out
}

/// docs/analysis.md (what each verdict means and how it is proven) was not
/// linked from the README: every page under docs/ must be.
#[test]
fn the_readme_links_every_doc_page() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let mut pages = 0;
    for e in std::fs::read_dir(root.join("docs")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".md") {
            pages += 1;
            assert!(
                readme.contains(&format!("(docs/{name})"))
                    || readme.contains(&format!("(docs/{name}#")),
                "README.md has no link to docs/{name}"
            );
        }
    }
    assert!(pages >= 5, "{pages} pages");
}

/// The limits were in `dtfel --help` only: each command's `--help` now
/// states the limits of its own arguments, the same numbers its errors use.
#[test]
fn each_commands_help_states_its_limits() {
    let g = help("gains");
    for s in ["at most 200 gains", "N at most 100000", "10^7 points"] {
        assert!(g.contains(s), "gains --help lacks {s:?}");
    }
    let s = help("spr");
    assert!(
        s.contains("at most 200"),
        "spr --help lacks the coefficient limit"
    );
    assert!(help("design").contains("1..8"));
    // The errors use the same numbers.
    let (code, _, err) = dtfel(&["gains", "--kp", "0:1:100001", "--kd", "0:1:2"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("100000"), "{err}");
    let (code, _, err) = dtfel(&["gains", "--kp", "0:1:10000", "--kd", "0:1:1001"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("10000000"), "{err}");
    let many = vec!["0.1"; 201].join(" ");
    let (code, _, err) = dtfel(&["gains", "--gains", &many]);
    assert_eq!(code, Some(2));
    assert!(err.contains("200"), "{err}");
    let (code, _, err) = dtfel(&["design", "--taps", "9"]);
    assert_eq!(code, Some(2));
    assert!(err.contains("between 1 and 8"), "{err}");
}

/// Errors found after parsing (`design --taps 9`, a bad `--kp`) said
/// nothing of where to read more; clap's own errors already pointed to the
/// command's help. Every argument error now does.
#[test]
fn argument_errors_point_to_their_commands_help() {
    let cases: [&[&str]; 5] = [
        &["design", "--taps", "9"],
        &["gains", "--kp", "0:1", "--kd", "0:1:3"],
        &["spr", "--num", "1 x", "--den", "1 0.5"],
        &["gains", "--gains", "0.8 1", "--force"],
        &["design", "--taps", "2", "--require", "nonsense"],
    ];
    for args in cases {
        let (code, out, err) = dtfel(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(out.is_empty());
        assert_eq!(err.lines().count(), 1, "{err}");
        let want = format!("(see 'dtfel {} --help')", args[0]);
        assert!(err.trim_end().ends_with(&want), "{args:?}: {err}");
    }
    // A scenario file's error names the file and field, not a --help.
    let (code, _, err) = dtfel(&["simulate", "missing.toml"]);
    assert_eq!(code, Some(2));
    assert!(!err.contains("--help"), "{err}");
}
