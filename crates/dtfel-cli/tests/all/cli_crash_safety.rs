//! Crash safety of the output (issue 12): a signal, a full disk or a
//! concurrent run never leaves a partial or mixed set of files.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn bin() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_dtfel"))
}

/// S1, with `steps` and trace decimation `every`.
fn scenario(name: &str, steps: u64, every: u64, gains: &str) -> String {
    format!(
        r#"name = "{name}"
steps = {steps}

[plant]
order = 1
known = "-0.5*x1"
basis = ["sin(u1)"]
theta = [0.1]

[reference]
kind = "sine"
amplitude = 1.0
period = 100

[controller]
law = "composite"
gains = [{gains}]
d = "paper"
gamma = 0.1

[output]
every = {every}
"#
    )
}

/// Every path under `dir`, hidden ones included, sorted.
fn listing(dir: &Path) -> Vec<String> {
    fn walk(base: &Path, d: &Path, out: &mut Vec<String>) {
        let Ok(rd) = fs::read_dir(d) else { return };
        for e in rd {
            let p = e.unwrap().path();
            out.push(p.strip_prefix(base).unwrap().display().to_string());
            if p.is_dir() {
                walk(base, &p, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out);
    out.sort();
    out
}

/// Waits until `dir` holds a staging folder (the run has started writing).
fn wait_for_staging(dir: &Path, child: &mut Child) {
    let t0 = Instant::now();
    loop {
        let started = fs::read_dir(dir).unwrap().any(|e| {
            e.unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with(".dtfel-tmp-")
        });
        if started {
            return;
        }
        if let Some(st) = child.try_wait().unwrap() {
            panic!("the run ended early: {st}");
        }
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "the run never started"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn kill(pid: u32, sig: &str) {
    let st = Command::new("kill")
        .args([&format!("-{sig}"), &pid.to_string()])
        .status()
        .unwrap();
    assert!(st.success());
}

#[test]
fn a_killed_run_leaves_no_file_and_no_folder() {
    for (sig, code) in [("INT", 130), ("TERM", 143), ("HUP", 129)] {
        let d = tempfile::tempdir().unwrap();
        fs::write(
            d.path().join("long.toml"),
            scenario("long", 1_000_000_000, 10_000, "0.8, 1.0"),
        )
        .unwrap();
        let work = d.path().join("work");
        fs::create_dir(&work).unwrap();
        for out in [Some("run"), None] {
            let mut cmd = Command::new(bin());
            cmd.current_dir(&work)
                .args(["simulate", "../long.toml"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped());
            if let Some(o) = out {
                cmd.args(["--out", o]);
            }
            let mut child = cmd.spawn().unwrap();
            wait_for_staging(&work, &mut child);
            std::thread::sleep(Duration::from_millis(300));
            kill(child.id(), sig);
            let o = child.wait_with_output().unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(code), "SIG{sig}: {stderr}");
            assert!(stderr.contains(&format!("SIG{sig}")), "{stderr}");
            assert!(o.stdout.is_empty());
            assert_eq!(
                listing(&work),
                Vec::<String>::new(),
                "SIG{sig}, --out {out:?}"
            );
        }
    }
}

/// Unmounts on drop.
struct Mount(PathBuf);

impl Drop for Mount {
    fn drop(&mut self) {
        let _ = Command::new("umount").arg(&self.0).status();
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

#[test]
fn a_full_disk_stops_the_run_at_once_and_leaves_nothing() {
    if !is_root() {
        eprintln!("skipped: mounting a small tmpfs needs root");
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let mnt = d.path().join("mnt");
    fs::create_dir(&mnt).unwrap();
    let st = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64m", "tmpfs"])
        .arg(&mnt)
        .status();
    if !matches!(st, Ok(s) if s.success()) {
        eprintln!("skipped: cannot mount a tmpfs here ({st:?})");
        return;
    }
    let _guard = Mount(mnt.clone());
    // 10^5 trace rows: fits (under 33 MB at the widest), written over seconds.
    fs::write(
        d.path().join("long.toml"),
        scenario("long", 1_000_000_000, 10_000, "0.8, 1.0"),
    )
    .unwrap();
    let mut child = Command::new(bin())
        .current_dir(&mnt)
        .args(["simulate", "../long.toml", "--out", "run"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    wait_for_staging(&mnt, &mut child);
    std::thread::sleep(Duration::from_millis(300));
    // Another process fills the disk.
    let filler = mnt.join("filler");
    {
        use std::io::Write;
        let mut f = fs::File::create(&filler).unwrap();
        let block = vec![7u8; 1 << 16];
        while f.write_all(&block).is_ok() {}
        let _ = f.flush();
    }
    let full = Instant::now();
    let status = loop {
        if let Some(st) = child.try_wait().unwrap() {
            break st;
        }
        assert!(
            full.elapsed() < Duration::from_secs(30),
            "the run goes on after the disk filled"
        );
        std::thread::sleep(Duration::from_millis(10));
    };
    let took = full.elapsed();
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(status.code(), Some(1), "{stderr}");
    assert!(
        took < Duration::from_secs(1),
        "exited {took:?} after the disk filled"
    );
    assert!(
        stderr.contains("trace.csv") && stderr.contains("No space left"),
        "{stderr}"
    );
    assert!(
        !stderr.contains("Custom {") && !stderr.contains("kind:"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert_eq!(listing(&mnt), vec!["filler".to_string()]);
}

#[test]
fn forty_concurrent_runs_give_forty_distinct_complete_folders() {
    let d = tempfile::tempdir().unwrap();
    fs::write(
        d.path().join("s.toml"),
        scenario("same", 300, 1, "0.8, 1.0"),
    )
    .unwrap();
    let children: Vec<Child> = (0..40)
        .map(|_| {
            Command::new(bin())
                .current_dir(d.path())
                .args(["simulate", "s.toml"])
                .stdout(Stdio::piped())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut printed = Vec::new();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let out = String::from_utf8_lossy(&o.stdout).into_owned();
        let wrote = out
            .lines()
            .find_map(|l| l.strip_prefix("wrote"))
            .expect("a 'wrote' line")
            .trim()
            .split('/')
            .next()
            .unwrap()
            .to_string();
        printed.push(wrote);
    }
    let mut folders: Vec<String> = fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "s.toml")
        .collect();
    folders.sort();
    assert_eq!(folders.len(), 40, "{folders:?}");
    printed.sort();
    assert_eq!(printed, folders, "each run printed its own folder");
    for f in &folders {
        assert!(f.starts_with("dtfel-out-same"), "{f}");
        let mut files = listing(&d.path().join(f));
        files.sort();
        assert_eq!(
            files,
            ["plot.png", "plot.svg", "summary.json", "trace.csv"],
            "{f}"
        );
        let s: serde_json::Value =
            serde_json::from_slice(&fs::read(d.path().join(f).join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(s["steps"], 300);
    }
}

#[test]
fn two_forced_runs_into_one_folder_leave_one_consistent_set() {
    let d = tempfile::tempdir().unwrap();
    fs::write(
        d.path().join("a.toml"),
        scenario("runAAA", 4000, 1, "0.8, 1.0"),
    )
    .unwrap();
    fs::write(
        d.path().join("b.toml"),
        scenario("runBBB", 3000, 1, "0.5, 0.9"),
    )
    .unwrap();
    let out = d.path().join("shared");
    for round in 0..4 {
        let spawn = |f: &str| {
            Command::new(bin())
                .current_dir(d.path())
                .args(["simulate", f, "--out", "shared", "--force"])
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        };
        let (a, b) = (spawn("a.toml"), spawn("b.toml"));
        for c in [a, b] {
            let o = c.wait_with_output().unwrap();
            assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        }
        assert_eq!(
            listing(&out),
            ["plot.png", "plot.svg", "summary.json", "trace.csv"],
            "round {round}"
        );
        let s: serde_json::Value =
            serde_json::from_slice(&fs::read(out.join("summary.json")).unwrap()).unwrap();
        let steps = s["steps"].as_u64().unwrap();
        let rows = fs::read_to_string(out.join("trace.csv"))
            .unwrap()
            .lines()
            .count() as u64
            - 1;
        assert_eq!(
            rows, steps,
            "round {round}: trace and summary of different runs"
        );
        let svg = fs::read_to_string(out.join("plot.svg")).unwrap();
        let name = if steps == 4000 { "runAAA" } else { "runBBB" };
        let other = if steps == 4000 { "runBBB" } else { "runAAA" };
        assert!(
            svg.contains(name) && !svg.contains(other),
            "round {round}: the plot of the other run"
        );
    }
}

#[test]
fn out_that_is_not_empty_needs_force_and_keeps_other_files() {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("s.toml"), scenario("s", 50, 1, "0.8, 1.0")).unwrap();
    let out = d.path().join("o");
    fs::create_dir(&out).unwrap();
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let run = |extra: &[&str]| {
        Command::new(bin())
            .current_dir(d.path())
            .args(["simulate", "s.toml", "--out", "o"])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = run(&[]);
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--out") && e.contains("--force"), "{e}");
    assert_eq!(listing(&out), ["notes.txt"]);
    let o = run(&["--force"]);
    assert!(o.status.success());
    assert_eq!(
        listing(&out),
        [
            "notes.txt",
            "plot.png",
            "plot.svg",
            "summary.json",
            "trace.csv"
        ]
    );
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    // An empty folder is used as it is.
    let empty = d.path().join("e");
    fs::create_dir(&empty).unwrap();
    let o = Command::new(bin())
        .current_dir(d.path())
        .args(["simulate", "s.toml", "--out", "e"])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert_eq!(listing(&empty).len(), 4);
}

#[test]
fn a_long_or_odd_name_is_cut_and_escaped() {
    let d = tempfile::tempdir().unwrap();
    let long = "n".repeat(300);
    fs::write(d.path().join("s.toml"), scenario(&long, 50, 1, "0.8, 1.0")).unwrap();
    let o = Command::new(bin())
        .current_dir(d.path())
        .args(["simulate", "s.toml"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let folder = fs::read_dir(d.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .find(|n| n.starts_with("dtfel-out-"))
        .unwrap();
    assert!(folder.len() <= 80, "{folder}");
    // Control characters never reach the terminal.
    let odd = "a\\u001b[31mred\\u0007";
    fs::write(d.path().join("t.toml"), scenario(odd, 50, 1, "0.8, 1.0")).unwrap();
    let o = Command::new(bin())
        .current_dir(d.path())
        .args(["simulate", "t.toml", "--out", "t"])
        .output()
        .unwrap();
    assert!(o.status.success());
    assert!(!o.stdout.iter().any(|&b| b == 0x1b || b == 0x07));
    // A ten-million-character name: the plot title is cut.
    let huge = "h".repeat(10_000_000);
    fs::write(d.path().join("h.toml"), scenario(&huge, 50, 1, "0.8, 1.0")).unwrap();
    let o = Command::new(bin())
        .current_dir(d.path())
        .args(["simulate", "h.toml", "--out", "h", "--json"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = fs::read_to_string(d.path().join("h/plot.svg")).unwrap();
    assert!(!svg.contains(&"h".repeat(300)), "the title is not cut");
}

/// Waits for `child` at most `limit`; kills it and fails if it is still running.
fn exits_within(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let t0 = Instant::now();
    loop {
        if let Some(st) = child.try_wait().unwrap() {
            return st;
        }
        if t0.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("dtfel still running after {limit:?}: it hangs");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// The exit paths once hung for good when stderr's reader had gone
/// (`dtfel ... 2>&1 | true`): the error line's `eprintln!` panicked, and the
/// panic hook, seeing the abort already under way, parked the only thread
/// that would have exited. An error, and a signal, must still end the process.
#[test]
fn an_exit_with_stderr_closed_does_not_hang() {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("bad.toml"), "steps = \"many\"\n").unwrap();
    let mut child = Command::new(bin())
        .current_dir(d.path())
        .args(["simulate", "bad.toml", "--out", "o"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    let st = exits_within(&mut child, Duration::from_secs(20));
    assert_eq!(st.code(), Some(2));

    fs::write(
        d.path().join("long.toml"),
        scenario("long", 1_000_000_000, 10_000, "0.8, 1.0"),
    )
    .unwrap();
    let work = d.path().join("work");
    fs::create_dir(&work).unwrap();
    let mut child = Command::new(bin())
        .current_dir(&work)
        .args(["simulate", "../long.toml", "--out", "run"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stderr.take());
    wait_for_staging(&work, &mut child);
    kill(child.id(), "TERM");
    let st = exits_within(&mut child, Duration::from_secs(20));
    assert_eq!(st.code(), Some(143));
    assert_eq!(listing(&work), Vec::<String>::new());
}

/// A panic in the middle of a command (a bug) left its files: the panic
/// hook must remove the staging folder before the process exits, whatever
/// thread panics. `DTFEL_INTERNAL_PANIC_AT` makes the binary panic at a
/// named point after some of its files are written: in `simulate` after
/// trace.csv and summary.json (before the plot), in a rayon worker of the
/// `gains` grid, in `reproduce` after its figures.
#[test]
fn a_panic_mid_command_leaves_no_file_and_no_folder() {
    let d = tempfile::tempdir().unwrap();
    fs::write(d.path().join("s.toml"), scenario("p", 2000, 1, "0.8, 1.0")).unwrap();
    let cases: [(&str, Vec<&str>); 3] = [
        ("simulate:before-plot", vec!["simulate", "../s.toml"]),
        (
            "gains:regions-csv-worker",
            vec!["gains", "--kp", "0:1:50", "--kd", "0:1:50"],
        ),
        ("reproduce:after-figures", vec!["reproduce"]),
    ];
    for (point, args) in &cases {
        // No --out, a new --out, and an existing --out with --force whose
        // old files must survive untouched.
        for out in [None, Some("new/run"), Some("old")] {
            let work = d.path().join("work");
            let _ = fs::remove_dir_all(&work);
            fs::create_dir(&work).unwrap();
            fs::create_dir(work.join("old")).unwrap();
            fs::write(work.join("old/summary.json"), "old").unwrap();
            fs::write(work.join("old/regions.csv"), "old").unwrap();
            let before = listing(&work);
            let mut cmd = Command::new(bin());
            cmd.current_dir(&work)
                .args(args)
                .env("DTFEL_INTERNAL_PANIC_AT", point);
            if let Some(o) = out {
                cmd.args(["--out", o]);
                if o == "old" {
                    cmd.arg("--force");
                }
            }
            let o = cmd.output().unwrap();
            let stderr = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(1), "{point} {out:?}: {stderr}");
            // (reproduce prints its progress on stderr first.)
            let last = stderr.lines().last().unwrap_or_default();
            assert!(
                last.starts_with("dtfel: internal error: deliberate panic at"),
                "{stderr}"
            );
            assert_eq!(stderr.matches("dtfel:").count(), 1, "{stderr}");
            assert!(!stderr.contains("RUST_BACKTRACE"), "{stderr}");
            assert_eq!(listing(&work), before, "{point}, --out {out:?}");
            assert_eq!(
                fs::read_to_string(work.join("old/summary.json")).unwrap(),
                "old"
            );
        }
    }
}

/// Only SIGKILL can leave a staging folder (no handler runs). The next run
/// that stages in the same folder removes it: its name carries the dead
/// owner's PID and its lock is free. A live run's folder (its PID alive, or
/// its lock held), a folder not named by this scheme and a regular file of
/// that name are left alone.
#[test]
fn a_sigkilled_runs_staging_folder_is_removed_by_the_next_run() {
    let d = tempfile::tempdir().unwrap();
    fs::write(
        d.path().join("long.toml"),
        scenario("long", 1_000_000_000, 10_000, "0.8, 1.0"),
    )
    .unwrap();
    let work = d.path().join("work");
    fs::create_dir(&work).unwrap();
    let mut child = Command::new(bin())
        .current_dir(&work)
        .args(["simulate", "../long.toml", "--out", "run"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    wait_for_staging(&work, &mut child);
    std::thread::sleep(Duration::from_millis(300));
    let pid = child.id();
    kill(pid, "KILL");
    child.wait().unwrap();
    let left = listing(&work);
    assert_eq!(left.len(), 2, "{left:?}");
    let stale = work.join(&left[0]);
    assert!(
        left[0].starts_with(&format!(".dtfel-tmp-{pid}-")) && left[1].starts_with(&left[0]),
        "{left:?}"
    );
    // Folders the cleanup must not touch.
    let mine = work.join(format!(".dtfel-tmp-{}-keep01", std::process::id()));
    let foreign = work.join(".dtfel-tmp-notours");
    let file = work.join(format!(".dtfel-tmp-{pid}-afile0"));
    let locked = work.join(format!(".dtfel-tmp-{pid}-locked"));
    for p in [&mine, &foreign, &locked] {
        fs::create_dir(p).unwrap();
    }
    fs::write(&file, "x").unwrap();
    // flock(1) holds the lock of `locked` while its child sleeps.
    let holder = Command::new("flock")
        .arg("-x")
        .arg(&locked)
        .args(["sleep", "30"])
        .spawn();
    let mut holder = holder.ok();
    if holder.is_some() {
        std::thread::sleep(Duration::from_millis(200));
    }
    let o = Command::new(bin())
        .current_dir(&work)
        .args(["gains", "--kp", "0:1:3", "--kd", "0:1:3", "--out", "g"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        !stale.exists(),
        "the killed run's staging folder is still there"
    );
    for p in [&mine, &foreign, &file] {
        assert!(p.exists(), "{} was removed", p.display());
    }
    match holder.as_mut() {
        Some(h) => {
            assert!(locked.exists(), "a locked staging folder was removed");
            let _ = h.kill();
            let _ = h.wait();
        }
        None => eprintln!("flock(1) not available: the held-lock case was not run"),
    }
    assert!(work.join("g/regions.csv").is_file());
}
