//! Every shipped scenario gives the trace it gave when these fixtures were made,
//! bit for bit: a valid scenario file keeps its meaning as the simulator grows
//! (general plants, channels, a faster step), so a change that alters any cell of
//! any column of any shipped scenario fails here.
//!
//! Fixtures (in `tests/fixtures/traces/`): `digests.txt` has, for every shipped
//! scenario, the byte count and the FNV-1a 64 digest of its `trace.csv` and the
//! summary fields that describe the run; scenarios of at most 3000 steps also have
//! their whole trace as `<name>.csv`, so a failure shows the first differing row.
//! They are written by this test itself, from the binary under test, only when
//! `DTFEL_REGENERATE_TRACE_FIXTURES=1` is set: do that only for a change that is
//! meant to alter traces, and say so in the commit.

use assert_cmd::Command;
use serde_json::Value;
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// Whole traces are kept for runs up to this many steps (the robust scenarios'
/// 20 000-step traces are 3.4 MB each: those are checked by digest only).
const WHOLE_TRACE_MAX_STEPS: u64 = 3000;

/// The summary fields that describe what the run did (not the error statistics,
/// whose definition may be corrected).
const SUMMARY_FIELDS: [&str; 4] = ["outcome", "steps", "diverged_at", "theta_hat_final"];

fn fixtures() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/traces")
}

fn scenarios() -> Vec<PathBuf> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios");
    let mut files: Vec<PathBuf> = fs::read_dir(&dir)
        .expect("scenarios/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    files
}

/// FNV-1a, 64 bits: enough to detect any accidental change of a trace.
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

struct Produced {
    trace: Vec<u8>,
    summary: Value,
}

fn simulate(scenario: &Path) -> Produced {
    let out = tempfile::tempdir().expect("temp dir");
    let dir = out.path().join("run");
    Command::cargo_bin("dtfel")
        .expect("the dtfel binary")
        .arg("simulate")
        .arg(scenario)
        .arg("--out")
        .arg(&dir)
        .assert()
        .success();
    let trace = fs::read(dir.join("trace.csv")).expect("trace.csv");
    let summary: Value =
        serde_json::from_slice(&fs::read(dir.join("summary.json")).expect("summary.json"))
            .expect("summary.json is JSON");
    Produced { trace, summary }
}

fn digest_line(name: &str, p: &Produced) -> String {
    let fields: BTreeMap<&str, &Value> = SUMMARY_FIELDS
        .iter()
        .map(|f| (*f, p.summary.get(*f).unwrap_or(&Value::Null)))
        .collect();
    format!(
        "{name} {} {:016x} {}",
        p.trace.len(),
        fnv1a64(&p.trace),
        serde_json::to_string(&fields).expect("JSON")
    )
}

fn steps(p: &Produced) -> u64 {
    p.summary["steps"].as_u64().expect("steps")
}

#[test]
fn every_shipped_scenario_keeps_its_trace_bit_for_bit() {
    let regenerate = std::env::var_os("DTFEL_REGENERATE_TRACE_FIXTURES").is_some_and(|v| v == "1");
    let files = scenarios();
    assert!(files.len() >= 12, "the shipped scenarios are missing");
    let produced: Vec<(String, Produced)> = files
        .iter()
        .map(|f| {
            let name = f.file_stem().expect("name").to_string_lossy().into_owned();
            (name, simulate(f))
        })
        .collect();
    let digests = fixtures().join("digests.txt");
    if regenerate {
        fs::create_dir_all(fixtures()).expect("fixtures dir");
        let mut text = String::new();
        for (name, p) in &produced {
            text.push_str(&digest_line(name, p));
            text.push('\n');
            if steps(p) <= WHOLE_TRACE_MAX_STEPS {
                fs::write(fixtures().join(format!("{name}.csv")), &p.trace).expect("write");
            }
        }
        fs::write(&digests, text).expect("write digests");
        return;
    }
    let expected_text = fs::read_to_string(&digests).expect("tests/fixtures/traces/digests.txt");
    let expected: BTreeMap<&str, &str> = expected_text
        .lines()
        .filter(|l| !l.is_empty())
        .map(|l| (l.split(' ').next().expect("name"), l))
        .collect();
    let mut failures = Vec::new();
    for (name, p) in &produced {
        // A scenario shipped after the fixtures were made has no fixture yet:
        // only the ones that existed are held to their old trace.
        let Some(want) = expected.get(name.as_str()) else {
            continue;
        };
        let whole = fixtures().join(format!("{name}.csv"));
        if whole.exists() {
            let old = fs::read(&whole).expect("fixture trace");
            if old != p.trace {
                let (o, n) = (
                    String::from_utf8_lossy(&old),
                    String::from_utf8_lossy(&p.trace),
                );
                let first = o
                    .lines()
                    .zip(n.lines())
                    .enumerate()
                    .find(|(_, (a, b))| a != b)
                    .map(|(i, (a, b))| format!("line {}: was `{a}`, now `{b}`", i + 1))
                    .unwrap_or_else(|| "the traces differ in length".into());
                failures.push(format!("{name}: trace.csv changed; {first}"));
                continue;
            }
        }
        let got = digest_line(name, p);
        if got != *want {
            failures.push(format!("{name}: was `{want}`, now `{got}`"));
        }
    }
    for name in expected.keys() {
        if !produced.iter().any(|(n, _)| n == name) {
            failures.push(format!("{name}: a shipped scenario with a fixture is gone"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_digest_detects_a_one_bit_change() {
    let a = b"k,xd,y\n0,0.0,0.0\n".to_vec();
    let mut b = a.clone();
    b[10] ^= 1;
    assert_ne!(fnv1a64(&a), fnv1a64(&b));
    assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
}
