//! Command-line tests of `dtfel simulate SCENARIO.toml [--out DIR] [--json]`
//! (docs/scenario-format.md): the files and their layout, `--json`, fresh default output
//! folders, `[output] every`, a diverged run, the shipped scenarios (S1–S3 are
//! exactly `dtfel::paper::s1..s3`), and the catalogue of bad scenario files
//! (exit 2, one line naming the field, no panic, nothing written).

use assert_cmd::Command;
use dtfel::sim::spec::ScenarioSpec;
use dtfel::sim::{OwnedRow, Scenario, VecTrace, run};
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------------------
// Helpers

fn dtfel() -> Command {
    Command::cargo_bin("dtfel").expect("the dtfel binary")
}

fn scenarios_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn shipped(name: &str) -> PathBuf {
    scenarios_dir().join(name)
}

fn shipped_text(name: &str) -> String {
    fs::read_to_string(shipped(name)).unwrap()
}

struct Out {
    code: Option<i32>,
    stdout: String,
    stderr: String,
}

fn run_in(cwd: &Path, args: &[&str]) -> Out {
    let o = dtfel().current_dir(cwd).args(args).output().unwrap();
    Out {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
    }
}

fn run_ok(cwd: &Path, args: &[&str]) -> String {
    let o = run_in(cwd, args);
    assert_eq!(o.code, Some(0), "{args:?}: {}", o.stderr);
    assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
    o.stdout
}

/// Everything under `dir`, relative, sorted (hidden files included).
fn listing(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        for e in fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(base).unwrap().display().to_string());
            if p.is_dir() {
                walk(base, &p, out);
            }
        }
    }
    let mut v = Vec::new();
    walk(dir, dir, &mut v);
    v.sort();
    v
}

/// Replaces exactly one occurrence of `from` (so a typo in a test cannot go unnoticed).
fn edit(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "'{from}' must occur once");
    text.replacen(from, to, 1)
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

fn read_json(p: &Path) -> Value {
    let s = fs::read_to_string(p).unwrap();
    serde_json::from_str(&s).unwrap_or_else(|e| panic!("{}: {e}: {s}", p.display()))
}

/// The trace CSV: header and rows of cells (`None` for an empty cell).
fn read_trace(p: &Path) -> (String, Vec<Vec<Option<f64>>>) {
    let text = fs::read_to_string(p).unwrap();
    let lower = text.to_ascii_lowercase();
    assert!(
        !lower.contains("nan") && !lower.contains("inf"),
        "non-finite text in {}",
        p.display()
    );
    let mut lines = text.lines();
    let header = lines.next().expect("a header").to_string();
    let ncols = header.split(',').count();
    let rows = lines
        .map(|l| {
            let cells: Vec<Option<f64>> = l
                .split(',')
                .map(|c| {
                    if c.is_empty() {
                        None
                    } else {
                        let v: f64 = c.parse().unwrap_or_else(|_| panic!("cell '{c}' in '{l}'"));
                        assert!(v.is_finite());
                        Some(v)
                    }
                })
                .collect();
            assert_eq!(cells.len(), ncols, "row '{l}'");
            cells
        })
        .collect();
    (header, rows)
}

fn header_for(nb: usize) -> String {
    let mut h = String::from("k,xd,y,e,u,u_ff,u_fb,u_ad,e1,v");
    for i in 1..=nb {
        h.push_str(&format!(",theta_hat_{i}"));
    }
    h.push_str(",V,dV");
    h
}

const SUMMARY_KEYS: [&str; 10] = [
    "outcome",
    "behaviour",
    "tail_rms_error",
    "growth_rate",
    "steps",
    "diverged_at",
    "rms_error",
    "max_abs_error",
    "theta_hat_final",
    "lyapunov_increases",
];

fn check_summary_shape(v: &Value) {
    let obj = v.as_object().expect("a JSON object");
    let mut keys: Vec<&str> = obj.keys().map(|s| s.as_str()).collect();
    keys.sort();
    let mut want = SUMMARY_KEYS.to_vec();
    want.sort();
    assert_eq!(keys, want, "{v}");
}

/// The library's run of a spec (what the binary must have written).
fn library_rows(spec: &ScenarioSpec) -> Vec<OwnedRow> {
    let sc = Scenario::from_spec(spec, &|_, _, _| unreachable!()).unwrap();
    let mut t = VecTrace::default();
    run(&sc, &mut t).unwrap();
    t.0
}

fn paper_spec(file: &str, law: &str) -> ScenarioSpec {
    match file {
        "s1.toml" => dtfel::paper::s1(law),
        "s2.toml" => dtfel::paper::s2(law),
        "s3.toml" => dtfel::paper::s3(law),
        _ => unreachable!(),
    }
}

// ---------------------------------------------------------------------------
// Files and their content

#[test]
fn simulate_writes_trace_summary_and_plots() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            shipped("s1.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    // Exactly the four files, no temporaries.
    assert_eq!(
        listing(&out),
        ["plot.png", "plot.svg", "summary.json", "trace.csv"]
    );
    // The human summary on stdout, not JSON.
    assert!(serde_json::from_str::<Value>(&stdout).is_err());
    assert!(stdout.contains("S1"), "{stdout}");
    assert!(stdout.contains("completed"), "{stdout}");

    let (header, rows) = read_trace(&out.join("trace.csv"));
    assert_eq!(header, "k,xd,y,e,u,u_ff,u_fb,u_ad,e1,v,theta_hat_1,V,dV");
    assert_eq!(header, header_for(1));
    assert_eq!(rows.len(), 1000);
    // The rows are the library's run of the same spec, value for value.
    let lib = library_rows(&dtfel::paper::s1("composite"));
    for (r, l) in rows.iter().zip(&lib) {
        assert_eq!(r[0], Some(l.k as f64));
        let want = [
            Some(l.xd),
            Some(l.y),
            Some(l.e),
            Some(l.u),
            Some(l.u_ff),
            Some(l.u_fb),
            Some(l.u_ad),
            l.e1,
            l.v,
            Some(l.theta_hat[0]),
            l.lyapunov,
            l.lyapunov_change,
        ];
        assert_eq!(&r[1..], &want[..], "row {}", l.k);
        // e = y - x_d, recomputed.
        assert_eq!(r[3].unwrap(), r[2].unwrap() - r[1].unwrap());
    }
    // S1's d = "paper" is only PR: no certificate, V and dV empty.
    assert!(rows.iter().all(|r| r[11].is_none() && r[12].is_none()));

    let s = read_json(&out.join("summary.json"));
    check_summary_shape(&s);
    assert_eq!(s["outcome"], "completed");
    assert_eq!(s["behaviour"], "converged");
    assert_eq!(s["steps"], 1000);
    assert!(s["diverged_at"].is_null());
    assert!(s["lyapunov_increases"].is_null());
    let e: Vec<f64> = rows.iter().map(|r| r[3].unwrap()).collect();
    let rms = (e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64).sqrt();
    let max = e.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    assert!((s["rms_error"].as_f64().unwrap() - rms).abs() <= 1e-12 * rms);
    assert_eq!(s["max_abs_error"].as_f64().unwrap(), max);
    let th = s["theta_hat_final"].as_array().unwrap();
    assert_eq!(th.len(), 1);
    assert!((th[0].as_f64().unwrap() - 0.1).abs() < 1e-2);

    let svg = fs::read_to_string(out.join("plot.svg")).unwrap();
    assert!(svg.contains("<svg"));
    let png = fs::read(out.join("plot.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
}

/// Issue 11: S1 with composite at gains [0.52, -1.4667] completes 1000 steps
/// at |e| = 5.9e5 and diverges at k = 1033 when run longer; the summary kept
/// "completed" and said nothing else. `outcome` keeps its contract, and
/// `behaviour` says the error is growing, with its rate, on stdout too.
#[test]
fn completed_run_at_5_9e5_is_growing_not_fine() {
    let tmp = tempfile::tempdir().unwrap();
    let text = edit(
        &shipped_text("s1.toml"),
        "gains = [0.8, 1.0]",
        "gains = [0.52, -1.4666666666666668]",
    );
    let file = write(tmp.path(), "g.toml", &text);
    let out = tmp.path().join("o");
    let stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    let s = read_json(&out.join("summary.json"));
    assert_eq!(s["outcome"], "completed");
    assert!(s["max_abs_error"].as_f64().unwrap() > 1e5);
    assert_eq!(s["behaviour"], "growing", "{s}");
    assert!(s["growth_rate"].as_f64().unwrap() > 0.0);
    assert!(stdout.contains("behaviour   growing"), "{stdout}");
    let longer = write(
        tmp.path(),
        "l.toml",
        &edit(&text, "steps = 1000", "steps = 1100"),
    );
    let out2 = tmp.path().join("o2");
    run_ok(
        tmp.path(),
        &[
            "simulate",
            longer.to_str().unwrap(),
            "--out",
            out2.to_str().unwrap(),
        ],
    );
    let l = read_json(&out2.join("summary.json"));
    assert_eq!(l["outcome"], "diverged");
    assert_eq!(l["behaviour"], "diverged");
}

#[test]
fn json_prints_the_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            shipped("oracle-spr.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    let printed: Value = serde_json::from_str(&stdout).unwrap_or_else(|e| panic!("{e}: {stdout}"));
    check_summary_shape(&printed);
    assert_eq!(printed, read_json(&out.join("summary.json")));
    // The oracle with an SPR d has the monitor on: V never increased.
    assert_eq!(printed["lyapunov_increases"], 0);
    let (header, rows) = read_trace(&out.join("trace.csv"));
    assert_eq!(header, header_for(1));
    assert!(rows.iter().all(|r| r[11].is_some() && r[12].is_some()));
    // dV(k) = V(k+1) - V(k).
    for w in rows.windows(2) {
        let dv = w[0][12].unwrap();
        let diff = w[1][11].unwrap() - w[0][11].unwrap();
        assert!((dv - diff).abs() <= 1e-15 * w[0][11].unwrap().abs().max(1.0));
    }
}

#[test]
fn default_out_is_fresh_and_never_overwrites() {
    let tmp = tempfile::tempdir().unwrap();
    let src = tempfile::tempdir().unwrap();
    let cwd = tmp.path();
    // S1, shortened (the folder name comes from `name = "S1"`).
    let s1 = write(
        src.path(),
        "short.toml",
        &edit(&shipped_text("s1.toml"), "steps = 1000", "steps = 50"),
    );
    run_ok(cwd, &["simulate", s1.to_str().unwrap(), "--json"]);
    let first = listing(cwd);
    let dirs: Vec<&String> = first.iter().filter(|p| !p.contains('/')).collect();
    assert_eq!(dirs.len(), 1, "{first:?}");
    let d1 = cwd.join(dirs[0]);
    assert!(d1.is_dir());
    assert!(
        dirs[0].contains("S1"),
        "not named after the scenario: {}",
        dirs[0]
    );
    for f in ["trace.csv", "summary.json", "plot.svg", "plot.png"] {
        assert!(d1.join(f).is_file(), "{f}");
    }
    // Someone's file in the first folder, and the first trace, must survive.
    fs::write(d1.join("notes.txt"), "mine").unwrap();
    fs::write(d1.join("trace.csv"), "precious").unwrap();
    run_ok(cwd, &["simulate", s1.to_str().unwrap(), "--json"]);
    let top: Vec<String> = listing(cwd)
        .into_iter()
        .filter(|p| !p.contains('/'))
        .collect();
    assert_eq!(top.len(), 2, "{top:?}");
    assert_eq!(
        fs::read_to_string(d1.join("trace.csv")).unwrap(),
        "precious"
    );
    assert_eq!(fs::read_to_string(d1.join("notes.txt")).unwrap(), "mine");
    let d2 = top.iter().find(|p| cwd.join(p) != d1).unwrap();
    assert!(d2.contains("S1"), "{d2}");
    assert!(cwd.join(d2).join("trace.csv").is_file());
    // A plain file with the default name is not overwritten either.
    let tmp2 = tempfile::tempdir().unwrap();
    run_ok(tmp2.path(), &["simulate", s1.to_str().unwrap(), "--json"]);
    let name = listing(tmp2.path())
        .into_iter()
        .find(|p| !p.contains('/'))
        .unwrap();
    fs::remove_dir_all(tmp2.path().join(&name)).unwrap();
    fs::write(tmp2.path().join(&name), "a file").unwrap();
    run_ok(tmp2.path(), &["simulate", s1.to_str().unwrap(), "--json"]);
    assert_eq!(
        fs::read_to_string(tmp2.path().join(&name)).unwrap(),
        "a file"
    );
}

#[test]
fn output_every_writes_every_nth_row() {
    let tmp = tempfile::tempdir().unwrap();
    let text = format!("{}\n[output]\nevery = 10\n", shipped_text("s1.toml"));
    let f = write(tmp.path(), "every.toml", &text);
    let out = tmp.path().join("o");
    let stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    let (_, rows) = read_trace(&out.join("trace.csv"));
    assert_eq!(rows.len(), 100);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], Some((10 * i) as f64));
    }
    // Same rows as the full trace at those k; the summary still covers every step.
    let lib = library_rows(&dtfel::paper::s1("composite"));
    for r in &rows {
        let k = r[0].unwrap() as usize;
        assert_eq!(r[4], Some(lib[k].u));
        assert_eq!(r[10], Some(lib[k].theta_hat[0]));
    }
    let s: Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(s["steps"], 1000);
    let full = tmp.path().join("full");
    let full_stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            shipped("s1.toml").to_str().unwrap(),
            "--out",
            full.to_str().unwrap(),
            "--json",
        ],
    );
    let sf: Value = serde_json::from_str(&full_stdout).unwrap();
    assert_eq!(s, sf, "the summary depends on [output] every");
}

#[test]
fn diverged_run_exits_0_with_a_clean_trace() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    let stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            shipped("s2.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    );
    let s: Value = serde_json::from_str(&stdout).unwrap();
    check_summary_shape(&s);
    assert_eq!(s["outcome"], "diverged");
    let at = s["diverged_at"].as_u64().expect("diverged_at");
    assert!(at < 60, "diverged at {at}");
    // read_trace rejects NaN/inf text and non-finite cells.
    let (header, rows) = read_trace(&out.join("trace.csv"));
    assert_eq!(header, header_for(1));
    assert!(!rows.is_empty());
    assert_eq!(s["steps"].as_u64().unwrap(), rows.len() as u64);
    assert!(rows.iter().all(|r| r[0].unwrap() < at as f64));
    for x in ["rms_error", "max_abs_error"] {
        assert!(s[x].as_f64().unwrap().is_finite(), "{x}");
    }
    assert!(out.join("plot.svg").is_file() && out.join("plot.png").is_file());
    // Without --json: a readable line saying so.
    let out2 = tmp.path().join("o2");
    let human = run_ok(
        tmp.path(),
        &[
            "simulate",
            shipped("s2.toml").to_str().unwrap(),
            "--out",
            out2.to_str().unwrap(),
        ],
    );
    assert!(human.contains("diverged"), "{human}");
}

// ---------------------------------------------------------------------------
// Shipped scenarios

#[test]
fn paper_scenario_files_are_the_paper_specs() {
    for file in ["s1.toml", "s2.toml", "s3.toml"] {
        let spec: ScenarioSpec = toml::from_str(&shipped_text(file)).unwrap();
        let law = spec.controller.law.as_str();
        assert_eq!(spec, paper_spec(file, law), "{file}");
        assert_eq!(law, "composite", "{file}");
    }
}

#[test]
fn every_shipped_scenario_runs() {
    let mut files: Vec<PathBuf> = fs::read_dir(scenarios_dir())
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 6, "S1-S3 and at least three more: {files:?}");
    let tmp = tempfile::tempdir().unwrap();
    // One thread per file (each is a separate process anyway).
    let mut laws: Vec<String> = std::thread::scope(|sc| {
        let handles: Vec<_> = files
            .iter()
            .map(|f| {
                let tmp = tmp.path();
                sc.spawn(move || {
                    let stem = f.file_stem().unwrap().to_str().unwrap().to_string();
                    let out = tmp.join(&stem);
                    let stdout = run_ok(
                        tmp,
                        &[
                            "simulate",
                            f.to_str().unwrap(),
                            "--out",
                            out.to_str().unwrap(),
                            "--json",
                        ],
                    );
                    let s: Value = serde_json::from_str(&stdout).unwrap();
                    let want = if stem == "s2" {
                        "diverged"
                    } else {
                        "completed"
                    };
                    assert_eq!(s["outcome"], want, "{stem}");
                    let text = fs::read_to_string(f).unwrap();
                    if dtfel::sim::scenario_family(&text) == dtfel::sim::ScenarioFamily::Channels {
                        // A normal-form plant with channels (tested in cli_channels).
                        let spec =
                            dtfel::sim::spec::ChannelScenarioSpec::from_toml_str(&text).unwrap();
                        assert_eq!(s["steps"].as_u64(), Some(spec.steps), "{stem}");
                        return spec.controller.law.to_string();
                    }
                    if dtfel::sim::plant_kind_of(&text)
                        != dtfel::sim::spec::PlantKindSpec::NormalForm
                    {
                        // A discrete or continuous plant: its own columns, states last.
                        let spec =
                            dtfel::sim::spec::GeneralScenarioSpec::from_toml_str(&text).unwrap();
                        assert_eq!(s["steps"].as_u64(), Some(spec.steps), "{stem}");
                        let (header, _) = read_trace(&out.join("trace.csv"));
                        let states = spec.plant.states.iter().map(|n| format!("state_{n}"));
                        assert!(
                            header.ends_with(&states.collect::<Vec<_>>().join(",")),
                            "{stem}"
                        );
                        return spec.controller.law.to_string();
                    }
                    let spec: ScenarioSpec = toml::from_str(&text).unwrap();
                    if want == "completed" {
                        assert_eq!(s["steps"].as_u64(), Some(spec.steps), "{stem}");
                    }
                    let (header, _) = read_trace(&out.join("trace.csv"));
                    // Basis families count as the functions they expand to.
                    let nb = dtfel::plant::basis::expand(
                        "basis",
                        spec.controller.basis.as_ref().unwrap_or(&spec.plant.basis),
                    )
                    .unwrap()
                    .len();
                    assert_eq!(header, header_for(nb), "{stem}");
                    spec.controller.law.to_string()
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    laws.sort();
    laws.dedup();
    assert!(laws.len() >= 4, "the shipped scenarios show only {laws:?}");
}

// ---------------------------------------------------------------------------
// Bad scenario files

/// Runs `simulate FILE` (default output folder, and `--out` below the working
/// directory) and checks: exit 2, one line on stderr containing every `needle`,
/// no panic, nothing on stdout, nothing written.
fn assert_rejected(name: &str, file: &Path, needles: &[&str]) {
    let cwd = tempfile::tempdir().unwrap();
    let out = cwd.path().join("out");
    for args in [
        vec!["simulate", file.to_str().unwrap()],
        vec![
            "simulate",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--json",
        ],
    ] {
        let o = run_in(cwd.path(), &args);
        assert_eq!(
            o.code,
            Some(2),
            "{name}: exit {:?}, stderr {}",
            o.code,
            o.stderr
        );
        assert!(!o.stderr.contains("panicked"), "{name}: {}", o.stderr);
        assert!(!o.stderr.contains("internal error"), "{name}: {}", o.stderr);
        let lines: Vec<&str> = o.stderr.lines().collect();
        assert_eq!(
            lines.len(),
            1,
            "{name}: stderr is not one line: {:?}",
            o.stderr
        );
        for n in needles {
            assert!(
                lines[0].contains(n),
                "{name}: '{}' does not mention '{n}'",
                lines[0]
            );
        }
        assert!(o.stdout.is_empty(), "{name}: stdout {:?}", o.stdout);
        assert_eq!(
            listing(cwd.path()),
            Vec::<String>::new(),
            "{name}: files left behind"
        );
    }
}

fn rejected_text(name: &str, text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let f = write(dir.path(), "bad.toml", text);
    assert_rejected(name, &f, needles);
}

fn s1() -> String {
    shipped_text("s1.toml")
}

/// S1 with two basis functions (for matrix/list gammas).
fn s1_two_basis() -> String {
    let t = edit(
        &s1(),
        "basis = [\"sin(u1)\"]",
        "basis = [\"sin(u1)\", \"x1\"]",
    );
    edit(&t, "theta = [0.1]", "theta = [0.1, 0.0]")
}

#[test]
fn the_edited_base_scenarios_are_valid() {
    // The catalogue below edits these; as they are, they parse and validate.
    for text in [s1(), s1_two_basis()] {
        let spec: ScenarioSpec = toml::from_str(&text).unwrap();
        Scenario::from_spec(&spec, &|_, _, _| unreachable!()).unwrap();
    }
}

#[test]
fn wrong_types() {
    rejected_text(
        "gamma = \"x\"",
        &edit(&s1(), "gamma = 0.1", "gamma = \"x\""),
        &["controller.gamma"],
    );
    rejected_text(
        "steps = \"ten\"",
        &edit(&s1(), "steps = 1000", "steps = \"ten\""),
        &["steps"],
    );
    rejected_text(
        "steps = -1",
        &edit(&s1(), "steps = 1000", "steps = -1"),
        &["steps"],
    );
    rejected_text(
        "order = 1.5",
        &edit(&s1(), "order = 1", "order = 1.5"),
        &["plant.order"],
    );
    rejected_text(
        "basis as a string",
        &edit(&s1(), "basis = [\"sin(u1)\"]", "basis = \"sin(u1)\""),
        &["plant.basis"],
    );
    rejected_text(
        "gains as a string",
        &edit(&s1(), "gains = [0.8, 1.0]", "gains = \"0.8 1.0\""),
        &["controller.gains"],
    );
    rejected_text(
        "d = true",
        &edit(&s1(), "d = \"paper\"", "d = true"),
        &["controller.d"],
    );
    rejected_text(
        "d = \"foo\"",
        &edit(&s1(), "d = \"paper\"", "d = \"foo\""),
        &["controller.d"],
    );
    rejected_text(
        "aux = 1",
        &format!("{}\naux = 1\n", s1()),
        &["controller.aux"],
    );
    rejected_text(
        "missing steps",
        &edit(&s1(), "steps = 1000", ""),
        &["steps"],
    );
    rejected_text(
        "unknown reference kind",
        &edit(&s1(), "kind = \"sine\"", "kind = \"triangle\""),
        &["reference"],
    );
}

#[test]
fn wrong_lengths() {
    rejected_text(
        "theta with 2 values for 1 basis",
        &edit(&s1(), "theta = [0.1]", "theta = [0.1, 0.2]"),
        &["plant.theta"],
    );
    rejected_text(
        "plant.initial wrong length",
        &edit(&s1(), "initial = [0.0]", "initial = [0.0, 1.0]"),
        &["plant.initial"],
    );
    rejected_text(
        "gamma list of 1 for 2 basis",
        &edit(&s1_two_basis(), "gamma = 0.1", "gamma = [0.1]"),
        &["controller.gamma"],
    );
    rejected_text(
        "gamma 1x1 matrix for 2 basis",
        &edit(&s1_two_basis(), "gamma = 0.1", "gamma = [[0.1]]"),
        &["controller.gamma"],
    );
    rejected_text(
        "theta0 wrong length",
        &format!("{}\ntheta0 = [0.0, 0.0]\n", s1()),
        &["controller.theta0"],
    );
}

#[test]
fn non_finite_values() {
    rejected_text(
        "gamma = nan",
        &edit(&s1(), "gamma = 0.1", "gamma = nan"),
        &["controller.gamma"],
    );
    rejected_text(
        "gains = [inf, 1]",
        &edit(&s1(), "gains = [0.8, 1.0]", "gains = [inf, 1]"),
        &["controller.gains"],
    );
    rejected_text(
        "alpha = -inf",
        &edit(&s1(), "law = \"composite\"", "law = \"fel\"\nalpha = -inf"),
        &["controller.alpha"],
    );
    rejected_text(
        "theta = [nan]",
        &edit(&s1(), "theta = [0.1]", "theta = [nan]"),
        &["plant.theta"],
    );
    rejected_text(
        "initial = [inf]",
        &edit(&s1(), "initial = [0.0]", "initial = [inf]"),
        &["plant.initial"],
    );
    rejected_text(
        "amplitude = nan",
        &edit(&s1(), "amplitude = 0.5", "amplitude = nan"),
        &["disturbance.amplitude"],
    );
    rejected_text(
        "d = inf",
        &edit(&s1(), "d = \"paper\"", "d = inf"),
        &["controller.d"],
    );
}

#[test]
fn gamma_not_positive_definite() {
    rejected_text(
        "gamma = -1",
        &edit(&s1(), "gamma = 0.1", "gamma = -1"),
        &["controller.gamma", "positive definite"],
    );
    rejected_text(
        "gamma = 0",
        &edit(&s1(), "gamma = 0.1", "gamma = 0"),
        &["controller.gamma", "positive definite"],
    );
    rejected_text(
        "gamma = [[1, 2], [2, 1]]",
        &edit(&s1_two_basis(), "gamma = 0.1", "gamma = [[1, 2], [2, 1]]"),
        // eigenvalues 3 and -1
        &["controller.gamma", "positive definite", "-1"],
    );
    rejected_text(
        "gamma = [1, -2]",
        &edit(&s1_two_basis(), "gamma = 0.1", "gamma = [1, -2]"),
        &["controller.gamma"],
    );
    rejected_text(
        "gamma not symmetric",
        &edit(&s1_two_basis(), "gamma = 0.1", "gamma = [[1, 0.5], [0, 1]]"),
        &["controller.gamma", "symmetric"],
    );
}

#[test]
fn gains_and_feedthrough() {
    let order2 = edit(
        &edit(&s1(), "order = 1", "order = 2"),
        "initial = [0.0]",
        "initial = [0.0, 0.0]",
    );
    rejected_text(
        "gains fewer than order",
        &edit(&order2, "gains = [0.8, 1.0]", "gains = [0.5]"),
        &["controller.gains"],
    );
    rejected_text(
        "no gains",
        &edit(&s1(), "gains = [0.8, 1.0]", "gains = []"),
        &["controller.gains"],
    );
    rejected_text(
        "d = paper with A + I singular",
        &edit(&s1(), "gains = [0.8, 1.0]", "gains = [2, 3]"),
        &["controller.d", "singular"],
    );
    rejected_text(
        "fel with zero gains",
        &edit(
            &edit(&s1(), "gains = [0.8, 1.0]", "gains = [0, 0]"),
            "law = \"composite\"",
            "law = \"fel\"",
        ),
        &["controller.gains"],
    );
}

#[test]
fn bad_expressions_give_their_position() {
    let known = "-0.5*x1 +";
    let t = edit(
        &s1(),
        "known = \"-0.5*x1\"",
        &format!("known = \"{known}\""),
    );
    let pos = known.find('+').unwrap() + 1;
    rejected_text(
        "known = \"-0.5*x1 +\"",
        &t,
        &["plant.known", &format!("position {pos}")],
    );
    // x3 for order 2.
    let order2 = edit(
        &edit(&s1(), "order = 1", "order = 2"),
        "initial = [0.0]",
        "initial = [0.0, 0.0]",
    );
    let known = "-0.5*x3";
    let pos = known.find("x3").unwrap() + 1;
    let t = edit(
        &order2,
        "known = \"-0.5*x1\"",
        &format!("known = \"{known}\""),
    );
    rejected_text(
        "x3 for order 2",
        &t,
        &["plant.known", "x3", &format!("position {pos}")],
    );
    // In the basis, and in the controller's own basis.
    let t = edit(&s1(), "basis = [\"sin(u1)\"]", "basis = [\"sin(u1\"]");
    rejected_text(
        "unbalanced parenthesis",
        &t,
        &["plant.basis[0]", "position"],
    );
    let t = format!("{}\nbasis = [\"foo(u1)\"]\n", s1());
    rejected_text(
        "unknown function in controller.basis",
        &t,
        &["controller.basis[0]", "foo"],
    );
    rejected_text(
        "unknown name z",
        &edit(&s1(), "known = \"-0.5*x1\"", "known = \"-0.5*z\""),
        &["plant.known", "'z'"],
    );
}

#[test]
fn bad_signals() {
    rejected_text(
        "zero period",
        &edit(&s1(), "period = 100", "period = 0"),
        &["reference.period"],
    );
    rejected_text(
        "negative period",
        &edit(&s1(), "period = 100", "period = -5"),
        &["reference.period"],
    );
    rejected_text(
        "start > end",
        &edit(&s1(), "start = 400", "start = 460"),
        &["disturbance.start"],
    );
    rejected_text(
        "zero steps",
        &edit(&s1(), "steps = 1000", "steps = 0"),
        &["steps"],
    );
    rejected_text(
        "every = 0",
        &format!("{}\n[output]\nevery = 0\n", s1()),
        &["output.every"],
    );
    rejected_text(
        "order = 0",
        &edit(&s1(), "order = 1", "order = 0"),
        &["plant.order"],
    );
}

#[test]
fn unknown_fields_and_laws() {
    rejected_text(
        "[plant] colour = 1",
        &edit(&s1(), "order = 1", "order = 1\ncolour = 1"),
        &["plant", "colour"],
    );
    rejected_text(
        "top-level typo",
        &edit(&s1(), "steps = 1000", "steps = 1000\nstepz = 3"),
        &["stepz"],
    );
    rejected_text(
        "[controller] gama",
        &format!("{}\ngama = 0.2\n", s1()),
        &["controller", "gama"],
    );
    rejected_text(
        "[disturbance] width",
        &edit(&s1(), "end = 450", "end = 450\nwidth = 3"),
        &["disturbance", "width"],
    );
    rejected_text(
        "unknown law",
        &edit(&s1(), "law = \"composite\"", "law = \"magic\""),
        &["controller.law", "magic"],
    );
}

#[test]
fn mu_outside_0_2() {
    let ng = edit(
        &s1(),
        "law = \"composite\"",
        "law = \"normalized-gradient\"",
    );
    for mu in ["2.0", "0", "-0.5", "3"] {
        rejected_text(
            &format!("mu = {mu}"),
            &format!("{ng}\nmu = {mu}\n"),
            &["controller.mu"],
        );
    }
    // mu for a law that has none.
    rejected_text(
        "mu for composite",
        &format!("{}\nmu = 0.5\n", s1()),
        &["controller.mu"],
    );
}

#[test]
fn not_a_scenario_file() {
    rejected_text(
        "TOML syntax error",
        &edit(&s1(), "steps = 1000", "steps = = 1000"),
        &["bad.toml", "line"],
    );
    rejected_text(
        "unterminated string",
        &edit(&s1(), "law = \"composite\"", "law = \"composite"),
        &["line"],
    );
    rejected_text("empty file", "", &["empty"]);
    rejected_text("only whitespace", " \n\n\t\n", &["empty"]);
    let dir = tempfile::tempdir().unwrap();
    let bin = dir.path().join("binary.toml");
    fs::write(&bin, b"\x7fELF\x02\x01\x01\x00\x00\x00\xff\xfe").unwrap();
    assert_rejected("binary file", &bin, &["binary.toml"]);
    let latin1 = dir.path().join("latin1.toml");
    fs::write(&latin1, b"name = \"caf\xe9\"\nsteps = 10\n").unwrap();
    assert_rejected("not UTF-8", &latin1, &["latin1.toml"]);
    assert_rejected(
        "missing file",
        &dir.path().join("nope.toml"),
        &["nope.toml"],
    );
    assert_rejected(
        "a directory",
        dir.path(),
        &[dir.path().file_name().unwrap().to_str().unwrap()],
    );
}

/// A projection box that excludes `theta0` is a configuration error; it must be
/// refused before anything is written, naming `controller.projection`.
#[test]
fn projection_excluding_theta0_is_refused_up_front() {
    let t = format!(
        "{}\n[controller.projection]\nmin = [0.5]\nmax = [1.0]\n",
        s1()
    );
    rejected_text("projection excludes theta0", &t, &["controller.projection"]);
    let t = format!(
        "{}\n[controller.projection]\nmin = [inf]\nmax = [inf]\n",
        s1()
    );
    rejected_text("projection [inf, inf]", &t, &["controller.projection"]);
}

/// Issue 11: a constant reference took only `value` and a constant
/// disturbance only `amplitude`; the same thing now takes either name (old
/// files keep working), and both at once is refused.
#[test]
fn constant_reference_and_disturbance_take_value_or_amplitude() {
    let tmp = tempfile::tempdir().unwrap();
    let base = edit(
        &s1(),
        "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
        "kind = \"constant\"\nNAME = 0.5",
    );
    let base = edit(
        &base,
        "kind = \"pulse\"\namplitude = 0.5\nstart = 400\nend = 450",
        "kind = \"constant\"\nWNAME = 0.25",
    );
    let mut traces = Vec::new();
    for (r, w) in [
        ("value", "amplitude"),
        ("amplitude", "value"),
        ("amplitude", "amplitude"),
    ] {
        let text = base.replace("WNAME", w).replace("NAME", r);
        let f = write(tmp.path(), &format!("{r}-{w}.toml"), &text);
        let out = tmp.path().join(format!("o-{r}-{w}"));
        run_ok(
            tmp.path(),
            &[
                "simulate",
                f.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
        );
        traces.push(fs::read_to_string(out.join("trace.csv")).unwrap());
    }
    assert_eq!(traces[0], traces[1]);
    assert_eq!(traces[0], traces[2]);
    // x_d = 0.5 throughout, so the reference column says which field was read.
    let (_, rows) = read_trace(&tmp.path().join("o-value-amplitude/trace.csv"));
    assert!(rows.iter().all(|r| r[1] == Some(0.5)));
    let both = base
        .replace("WNAME", "amplitude")
        .replace("NAME = 0.5", "value = 0.5\namplitude = 0.5");
    rejected_text("value and amplitude", &both, &["reference"]);
}

/// Issue 11: `simulate` did not say when the gains themselves are unstable.
#[test]
fn simulate_prints_the_spectral_radius_and_warns_when_not_schur() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("s2");
    let stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            shipped("s2.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    // Gains [3, 2]: z^2 + 2 z + 3, |z| = sqrt(3).
    assert!(stdout.contains("spectral radius 1.7320508"), "{stdout}");
    assert!(stdout.contains("warning: not Schur"), "{stdout}");
    let out = tmp.path().join("s1");
    let stdout = run_ok(
        tmp.path(),
        &[
            "simulate",
            shipped("s1.toml").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
    );
    // Gains [0.8, 1.0]: |z| = sqrt(0.8).
    assert!(stdout.contains("spectral radius 0.894427"), "{stdout}");
    assert!(
        stdout.contains("(Schur)") && !stdout.contains("warning"),
        "{stdout}"
    );
}

// ---------------------------------------------------------------------------
// Found by the usability audit (issues 11 and 12)

/// S1 with `old` replaced by `new` (which must occur), without the composite
/// law's `alpha` line when there is one.
fn s1_with(replacements: &[(&str, &str)]) -> String {
    let mut t = shipped_text("s1.toml");
    for (old, new) in replacements {
        assert!(t.contains(old), "{old}");
        t = t.replacen(old, new, 1);
    }
    t
}

/// A run that diverged at its first step (a non-finite input at k = 0)
/// reported `"rms_error": 0` and `"max_abs_error": 0`, numbers that claim
/// perfect tracking. With no step before the divergence they are null.
#[test]
fn a_run_diverged_at_its_first_step_reports_no_error_statistics() {
    let tmp = tempfile::tempdir().unwrap();
    let text = s1_with(&[
        (
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"constant\"\nvalue = 1000",
        ),
        ("gains = [0.8, 1.0]", "gains = [1e306, 1e306]"),
        ("d = \"paper\"", "d = 1.0"),
    ]);
    fs::write(tmp.path().join("d0.toml"), text).unwrap();
    let s: Value = serde_json::from_str(&run_ok(
        tmp.path(),
        &["simulate", "d0.toml", "--out", "o", "--json"],
    ))
    .unwrap();
    assert_eq!(s["diverged_at"], 0, "{s}");
    assert_eq!(s["steps"], 0, "{s}");
    assert!(s["rms_error"].is_null(), "{s}");
    assert!(s["max_abs_error"].is_null(), "{s}");
    let file: Value =
        serde_json::from_str(&fs::read_to_string(tmp.path().join("o/summary.json")).unwrap())
            .unwrap();
    assert_eq!(file, s);
    // One step before the divergence: a number again (the error of that step).
    let text = s1_with(&[("gains = [0.8, 1.0]", "gains = [0.8, 1e5]")]);
    fs::write(tmp.path().join("d1.toml"), text).unwrap();
    let s: Value = serde_json::from_str(&run_ok(
        tmp.path(),
        &["simulate", "d1.toml", "--out", "o1", "--json"],
    ))
    .unwrap();
    assert_eq!(s["outcome"], "diverged", "{s}");
    assert!(s["steps"].as_u64().unwrap() >= 1, "{s}");
    assert!(s["rms_error"].as_f64().is_some(), "{s}");
}

/// The undefined-`d` message of `simulate` gave no hint, where `gains` said
/// what to use: both now give the same advice, each in its own spelling.
#[test]
fn undefined_d_in_a_scenario_gives_the_same_hint_as_gains() {
    let tmp = tempfile::tempdir().unwrap();
    let text = s1_with(&[("gains = [0.8, 1.0]", "gains = [0.0, 1.0]")]);
    fs::write(tmp.path().join("u.toml"), text).unwrap();
    let sim = run_in(tmp.path(), &["simulate", "u.toml", "--out", "o"]);
    assert_eq!(sim.code, Some(2), "{}", sim.stderr);
    let gains = run_in(tmp.path(), &["gains", "--gains", "0 1"]);
    assert_eq!(gains.code, Some(2), "{}", gains.stderr);
    let hint = |line: &str| {
        let h = line.trim().split("; ").last().unwrap().to_string();
        h.split(" (see '").next().unwrap().to_string()
    };
    let from_gains = hint(&gains.stderr)
        .replace("--d spr", "d = \"spr\"")
        .replace("--d", "d");
    assert!(sim.stderr.contains("controller.d"), "{}", sim.stderr);
    assert_eq!(hint(&sim.stderr), from_gains, "{}", sim.stderr);
    assert!(from_gains.starts_with("use a number for d"), "{from_gains}");
    assert_eq!(listing(tmp.path()), ["u.toml"]);
}
