//! src/output.rs

use dtfel_cli::test_support::output::*;
use std::fs::{self, File};
use std::io;
use std::path::Path;

fn leftovers(dir: &Path) -> Vec<String> {
    fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".tmp-"))
        .collect()
}

#[test]
fn atomic_write_creates_and_replaces() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.txt");
    write_atomic(&p, b"one").unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"one");
    write_atomic(&p, b"two, longer").unwrap();
    assert_eq!(fs::read(&p).unwrap(), b"two, longer");
    assert!(leftovers(d.path()).is_empty());
}

#[test]
fn failing_writer_leaves_old_file_and_no_temp() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("a.csv");
    write_atomic(&p, b"old").unwrap();
    let err = write_atomic_with(&p, |w| {
        w.write_all(b"partial")?;
        anyhow::bail!("boom")
    })
    .unwrap_err();
    assert!(err.to_string().contains("a.csv"), "{err}");
    assert_eq!(err.root_cause().to_string(), "boom");
    // An I/O error raised inside the closure is classified as output failure.
    let err = write_atomic_with(&p, |_w| Err(io::Error::other("disk full").into())).unwrap_err();
    assert!(is_output_error(&err));
    assert_eq!(fs::read(&p).unwrap(), b"old");
    assert!(leftovers(d.path()).is_empty());
}

#[test]
fn panicking_writer_removes_temp() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("x.bin");
    let r = std::panic::catch_unwind(|| {
        let _ = write_atomic_with(&p, |_w| panic!("inside"));
    });
    assert!(r.is_err());
    assert!(!p.exists());
    assert!(leftovers(d.path()).is_empty());
}

#[test]
fn missing_directory_is_an_output_error() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("nope").join("a.json");
    let err = write_json(&p, &serde_json::json!({"a": 1})).unwrap_err();
    assert!(err.downcast_ref::<OutputError>().is_some());
    assert!(!d.path().join("nope").exists());
    // Context added by a caller keeps the classification.
    let err = err.context("while writing the summary");
    assert!(is_output_error(&err));
}

#[test]
fn target_is_a_directory() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("sub");
    fs::create_dir(&p).unwrap();
    assert!(write_atomic(&p, b"x").is_err());
    assert!(leftovers(d.path()).is_empty());
    assert!(write_atomic(Path::new("/"), b"x").is_err());
}

#[test]
fn json_is_pretty_with_newline() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("s.json");
    write_json(&p, &serde_json::json!({"points": 4, "schur": [1, 2]})).unwrap();
    let s = fs::read_to_string(&p).unwrap();
    assert!(s.ends_with("}\n"));
    assert!(s.contains("\n  \"points\": 4"));
    let v: serde_json::Value = serde_json::from_str(&s).unwrap();
    assert_eq!(v["points"], 4);
}

#[test]
fn csv_streaming() {
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("r.csv");
    write_atomic_with(&p, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(["kp", "kd"])?;
        c.serialize((0.5, 1.0))?;
        c.flush()?;
        Ok(())
    })
    .unwrap();
    assert_eq!(fs::read_to_string(&p).unwrap(), "kp,kd\n0.5,1.0\n");
    let q = d.path().join("q.csv");
    write_csv(&q, &["a", "b"], vec![vec!["1", "2"], vec!["3", "4"]]).unwrap();
    assert_eq!(fs::read_to_string(&q).unwrap(), "a,b\n1,2\n3,4\n");
}

#[test]
fn prepare_dir_cases() {
    let d = tempfile::tempdir().unwrap();
    let nested = d.path().join("a").join("b");
    prepare_out_dir(&nested).unwrap();
    assert!(nested.is_dir());
    prepare_out_dir(&nested).unwrap();
    let f = d.path().join("file");
    fs::write(&f, b"x").unwrap();
    let err = prepare_out_dir(&f).unwrap_err();
    assert!(is_output_error(&err));
    assert!(prepare_out_dir(&f.join("below")).is_err());
}

#[test]
fn fresh_dirs_never_collide() {
    let d = tempfile::tempdir().unwrap();
    let a = fresh_out_dir_in(d.path(), "S1");
    assert_eq!(a, d.path().join("dtfel-out-S1"));
    fs::create_dir(&a).unwrap();
    let b = fresh_out_dir_in(d.path(), "S1");
    assert_eq!(b, d.path().join("dtfel-out-S1-2"));
    fs::write(&b, b"file, not dir").unwrap();
    assert_eq!(
        fresh_out_dir_in(d.path(), "S1"),
        d.path().join("dtfel-out-S1-3")
    );
    let c = create_fresh_out_dir(d.path(), "S1").unwrap();
    assert_eq!(c, d.path().join("dtfel-out-S1-3"));
    assert!(c.is_dir());
    // Unsafe names stay one component.
    let e = fresh_out_dir_in(d.path(), "../x/y");
    assert_eq!(e.parent().unwrap(), d.path());
    assert_eq!(
        fresh_out_dir_in(d.path(), ""),
        d.path().join("dtfel-out-run")
    );
    // The cwd variant is relative and does not exist.
    let r = fresh_out_dir("zz-unlikely-name-for-test");
    assert!(r.is_relative() && !r.exists());
    assert!(r.to_string_lossy().starts_with("dtfel-out-zz-unlikely"));
}

fn all_names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn a_transaction_is_all_or_nothing() {
    let d = tempfile::tempdir().unwrap();
    let target = d.path().join("a").join("b");
    // Dropped before the commit: nothing at all is left.
    {
        let tx = OutputDir::begin(Some(&target), false, "x").unwrap();
        fs::write(tx.dir().join("one.txt"), "1").unwrap();
        assert!(!target.exists());
    }
    assert!(all_names(d.path()).is_empty());
    // Committed: the folder and its parents appear with every file.
    let tx = OutputDir::begin(Some(&target), false, "x").unwrap();
    fs::write(tx.dir().join("one.txt"), "1").unwrap();
    fs::write(tx.dir().join("two.txt"), "2").unwrap();
    assert_eq!(tx.commit().unwrap(), target);
    assert_eq!(all_names(&target), ["one.txt", "two.txt"]);
    // Not empty: refused without --force, before anything is written.
    let e = OutputDir::begin(Some(&target), false, "x").unwrap_err();
    assert!(
        e.downcast_ref::<dtfel_cli::test_support::exit::UsageError>()
            .is_some()
    );
    assert!(e.to_string().contains("--force"), "{e}");
    // With --force: same-named files replaced as a set, others kept.
    fs::write(target.join("mine.txt"), "keep").unwrap();
    let tx = OutputDir::begin(Some(&target), true, "x").unwrap();
    fs::write(tx.dir().join("one.txt"), "new 1").unwrap();
    fs::write(tx.dir().join("three.txt"), "3").unwrap();
    tx.commit().unwrap();
    assert_eq!(
        all_names(&target),
        ["mine.txt", "one.txt", "three.txt", "two.txt"]
    );
    assert_eq!(fs::read_to_string(target.join("one.txt")).unwrap(), "new 1");
    assert_eq!(fs::read_to_string(target.join("mine.txt")).unwrap(), "keep");
    // An output path under a regular file is an I/O error at once.
    let e = OutputDir::begin(Some(&target.join("one.txt").join("c")), false, "x").unwrap_err();
    assert!(is_output_error(&e), "{e}");
    assert!(STAGING.lock().unwrap().is_empty());
}

#[test]
fn staging_names_carry_the_owner_pid() {
    assert_eq!(staging_owner(".dtfel-tmp-123-aB9xYz"), Some(123));
    for name in [
        ".dtfel-tmp-abcdef",
        ".dtfel-tmp-old",
        ".dtfel-tmp--x",
        ".dtfel-tmp-12-",
        ".dtfel-tmp-0-abc",
        ".dtfel-tmp-12-a/b",
        "dtfel-tmp-12-abc",
        ".dtfel-tmp-99999999999-abc",
    ] {
        assert_eq!(staging_owner(name), None, "{name}");
    }
    let d = tempfile::tempdir().unwrap();
    let tx = OutputDir::begin(Some(&d.path().join("o")), false, "x").unwrap();
    let name = tx.dir().file_name().unwrap().to_str().unwrap().to_string();
    assert_eq!(staging_owner(&name), Some(std::process::id()), "{name}");
    // Its owner (this process) is alive and holds the lock: never removed.
    assert_eq!(remove_stale_staging(d.path()), 0);
    assert!(tx.dir().is_dir());
}

#[test]
fn stale_staging_of_a_dead_process_is_removed_and_nothing_else() {
    let d = tempfile::tempdir().unwrap();
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let dead = child.id();
    child.wait().unwrap();
    let stale = d.path().join(format!(".dtfel-tmp-{dead}-aaaaaa"));
    fs::create_dir(&stale).unwrap();
    fs::write(stale.join("trace.csv"), "k\n0\n").unwrap();
    // Alive (pid 1), not ours, a file, a dead owner whose lock is held.
    let alive = d.path().join(".dtfel-tmp-1-bbbbbb");
    let other = d.path().join(".dtfel-tmp-cccccc");
    let file = d.path().join(format!(".dtfel-tmp-{dead}-dddddd"));
    let locked = d.path().join(format!(".dtfel-tmp-{dead}-eeeeee"));
    for p in [&alive, &other, &locked] {
        fs::create_dir(p).unwrap();
    }
    fs::write(&file, "x").unwrap();
    let held = File::open(&locked).unwrap();
    rustix::fs::flock(&held, rustix::fs::FlockOperation::LockExclusive).unwrap();
    // flock locks belong to the open file: another open of the folder
    // (as the cleaner makes) cannot take it while `held` is open.
    assert_eq!(remove_stale_staging(d.path()), 1);
    assert!(!stale.exists());
    for p in [&alive, &other, &file, &locked] {
        assert!(p.exists(), "{}", p.display());
    }
    drop(held);
    assert_eq!(remove_stale_staging(d.path()), 1);
    assert!(!locked.exists());
}

#[test]
fn sizes_for_messages() {
    assert_eq!(bytes(999), "999 B");
    assert_eq!(bytes(4_700_000_000), "4.7 GB");
    assert!(free_space(Path::new(".")).is_some());
}
