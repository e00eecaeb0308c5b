//! Output files: atomic writes, CSV and JSON.
//!
//! Every file is written whole or not at all: the bytes go to a temporary file in
//! the target's directory, which is flushed, synced and then renamed over the
//! target. On any error (or panic) the temporary file is removed.
//!
//! # Error classification
//!
//! Every error returned by this module is an [`OutputError`] (at the top of the
//! `anyhow` chain). The binary maps it to exit status 1 (I/O or internal
//! failure) with either
//!
//! ```ignore
//! if err.downcast_ref::<output::OutputError>().is_some() { /* exit 1 */ }
//! // or, robust to `.context(..)` added by callers:
//! if output::is_output_error(&err) { /* exit 1 */ }
//! ```
//!
//! The figure module wraps its errors in [`OutputError`] too. One exception:
//! an error returned by the closure given to [`write_atomic_with`] is passed
//! through unchanged apart from added context (so a usage error found while
//! streaming keeps its class); I/O errors in it are still seen by
//! [`is_output_error`].

// The commands adopt this API step by step; unit tests use all of it.
#![cfg_attr(not(test), allow(dead_code))]

use std::error::Error as StdError;
use std::ffi::OsString;
use std::fmt;
use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use anyhow::Result;
use serde::Serialize;

/// An I/O (or rendering) failure while producing an output file: exit status 1.
#[derive(Debug)]
pub struct OutputError {
    /// The file or directory concerned.
    pub path: PathBuf,
    /// What was being done, e.g. "write", "create directory".
    pub action: &'static str,
    /// The underlying cause.
    pub source: Box<dyn StdError + Send + Sync + 'static>,
}

impl OutputError {
    /// Wrap any error as an output failure on `path`.
    pub fn new(
        action: &'static str,
        path: &Path,
        source: impl Into<Box<dyn StdError + Send + Sync + 'static>>,
    ) -> Self {
        Self {
            path: path.to_path_buf(),
            action,
            source: source.into(),
        }
    }

    /// Wrap an `anyhow::Error` as an output failure on `path`, unless it already is one.
    pub fn wrap(action: &'static str, path: &Path, err: anyhow::Error) -> anyhow::Error {
        if err.downcast_ref::<OutputError>().is_some() {
            err
        } else {
            let boxed: Box<dyn StdError + Send + Sync + 'static> = err.into();
            anyhow::Error::new(OutputError::new(action, path, boxed))
        }
    }
}

impl fmt::Display for OutputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "cannot {} {}: {}",
            self.action,
            self.path.display(),
            self.source
        )
    }
}

impl StdError for OutputError {
    fn source(&self) -> Option<&(dyn StdError + 'static)> {
        Some(self.source.as_ref())
    }
}

/// True when `err` (or anything in its chain) is an [`OutputError`] or an
/// `io::Error`: the caller should exit with status 1.
pub fn is_output_error(err: &anyhow::Error) -> bool {
    err.chain()
        .any(|e| e.is::<OutputError>() || e.is::<io::Error>())
}

fn out_err(
    action: &'static str,
    path: &Path,
    e: impl Into<Box<dyn StdError + Send + Sync>>,
) -> anyhow::Error {
    anyhow::Error::new(OutputError::new(action, path, e))
}

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// A reserved temporary file beside `target`; renamed over it by [`commit`](Self::commit),
/// removed on drop otherwise.
///
/// The temporary keeps the target's extension (`.name.tmp-PID-N.png`) so encoders
/// that choose the format from the file name work.
#[derive(Debug)]
pub struct PendingFile {
    tmp: PathBuf,
    target: PathBuf,
    done: bool,
}

impl PendingFile {
    /// Reserve (create, empty) a fresh temporary file in `target`'s directory.
    pub fn new(target: &Path) -> Result<Self> {
        let name = target.file_name().ok_or_else(|| {
            out_err(
                "write",
                target,
                io::Error::new(io::ErrorKind::InvalidInput, "the path has no file name"),
            )
        })?;
        let dir = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let ext = target.extension().map(|e| e.to_os_string());
        let pid = std::process::id();
        let mut last_err = None;
        for _ in 0..100 {
            let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
            let mut tmp_name = OsString::from(".");
            tmp_name.push(name);
            tmp_name.push(format!(".tmp-{pid}-{n}"));
            if let Some(ext) = &ext {
                tmp_name.push(".");
                tmp_name.push(ext);
            }
            let tmp = dir.join(tmp_name);
            match OpenOptions::new().write(true).create_new(true).open(&tmp) {
                Ok(_) => {
                    return Ok(Self {
                        tmp,
                        target: target.to_path_buf(),
                        done: false,
                    });
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last_err = Some(e),
                Err(e) => return Err(out_err("write", target, e)),
            }
        }
        Err(out_err(
            "write",
            target,
            last_err.unwrap_or_else(|| io::Error::other("no free temporary file name")),
        ))
    }

    /// The temporary file's path (exists, initially empty).
    pub fn temp_path(&self) -> &Path {
        &self.tmp
    }

    /// Open the temporary file for writing (truncating it).
    pub fn open(&self) -> Result<File> {
        File::create(&self.tmp).map_err(|e| out_err("write", &self.target, e))
    }

    /// Sync the temporary file's contents to disk (done by [`commit`](Self::commit) too).
    pub fn sync(&self) -> Result<()> {
        let f = OpenOptions::new()
            .write(true)
            .open(&self.tmp)
            .map_err(|e| out_err("write", &self.target, e))?;
        f.sync_all().map_err(|e| out_err("write", &self.target, e))
    }

    /// Sync and rename the temporary over the target.
    pub fn commit(mut self) -> Result<()> {
        self.sync()?;
        fs::rename(&self.tmp, &self.target).map_err(|e| out_err("write", &self.target, e))?;
        self.done = true;
        // Best effort: make the rename durable. A file of a live staging
        // folder is made durable by the folder's one sync when its
        // transaction commits ([`OutputDir::commit`]), not a sync a file.
        if let Some(dir) = self.target.parent() {
            let dir = if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            };
            if !in_live_staging(dir) {
                if let Ok(d) = File::open(dir) {
                    let _ = d.sync_all();
                }
            }
        }
        Ok(())
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = fs::remove_file(&self.tmp);
        }
    }
}

/// Write `bytes` to `path` atomically (whole or not at all).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomic_with(path, |w| {
        w.write_all(bytes)?;
        Ok(())
    })
}

/// Stream into `path` atomically: `f` writes to a buffered writer on a temporary
/// file, which is renamed over `path` only if `f` and the flush succeed.
///
/// With `csv`: `write_atomic_with(p, |w| { let mut c = csv::Writer::from_writer(w); ..; c.flush()?; Ok(()) })`
/// (call `flush` before returning so its errors are seen).
pub fn write_atomic_with<F>(path: &Path, f: F) -> Result<()>
where
    F: FnOnce(&mut dyn Write) -> Result<()>,
{
    let pending = PendingFile::new(path)?;
    let file = pending.open()?;
    let mut w = BufWriter::new(file);
    f(&mut w).map_err(|e| e.context(format!("cannot write {}", path.display())))?;
    let file = w
        .into_inner()
        .map_err(|e| out_err("write", path, e.into_error()))?;
    drop(file);
    // The commit syncs the file before its rename (once: a second fsync of
    // the same file costs a journal commit on some filesystems).
    pending.commit()
}

/// Write `value` as pretty JSON with a trailing newline, atomically.
pub fn write_json<T: Serialize + ?Sized>(path: &Path, value: &T) -> Result<()> {
    let mut bytes = serde_json::to_vec_pretty(value).map_err(|e| out_err("write", path, e))?;
    bytes.push(b'\n');
    write_atomic(path, &bytes)
}

/// Write CSV rows (`header` then `rows`) atomically.
pub fn write_csv<I, R>(path: &Path, header: &[&str], rows: I) -> Result<()>
where
    I: IntoIterator<Item = R>,
    R: IntoIterator,
    R::Item: AsRef<[u8]>,
{
    write_atomic_with(path, |w| {
        let mut c = csv::Writer::from_writer(w);
        c.write_record(header)?;
        for r in rows {
            c.write_record(r)?;
        }
        c.flush()?;
        Ok(())
    })
}

/// Create `dir` (and parents) if missing; an error if it exists as a non-directory.
pub fn prepare_out_dir(dir: &Path) -> Result<()> {
    match fs::metadata(dir) {
        Ok(m) if m.is_dir() => Ok(()),
        Ok(_) => Err(out_err(
            "use output directory",
            dir,
            io::Error::new(
                io::ErrorKind::AlreadyExists,
                "it exists and is not a directory",
            ),
        )),
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            fs::create_dir_all(dir).map_err(|e| out_err("create directory", dir, e))
        }
        Err(e) => Err(out_err("use output directory", dir, e)),
    }
}

/// Make `name` safe as a single path component: keep `[A-Za-z0-9._-]`, map the rest to `_`.
fn sanitize(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' || c == '.' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let s = s.trim_matches('.').to_string();
    if s.is_empty() { "run".to_string() } else { s }
}

/// Longest scenario-derived part of a default folder name (a file name may
/// have at most 255 bytes).
const MAX_NAME_PART: usize = 64;

fn candidate(base_name: &str, n: u64) -> String {
    let b: String = sanitize(base_name).chars().take(MAX_NAME_PART).collect();
    if n <= 1 {
        format!("dtfel-out-{b}")
    } else {
        format!("dtfel-out-{b}-{n}")
    }
}

fn exists(p: &Path) -> bool {
    // symlink_metadata: a dangling symlink counts as existing.
    fs::symlink_metadata(p).is_ok()
}

/// A new relative folder name `dtfel-out-<name>`, `dtfel-out-<name>-2`, … that
/// does not exist yet in the current directory. `name` is sanitised to one path
/// component. The directory is not created (see [`create_fresh_out_dir`] for a
/// race-free variant).
pub fn fresh_out_dir(base_name: &str) -> PathBuf {
    let mut n = 1u64;
    loop {
        let c = PathBuf::from(candidate(base_name, n));
        if !exists(&c) {
            return c;
        }
        n += 1;
    }
}

/// As [`fresh_out_dir`], under `parent` (returns `parent/dtfel-out-..`).
pub fn fresh_out_dir_in(parent: &Path, base_name: &str) -> PathBuf {
    let mut n = 1u64;
    loop {
        let c = parent.join(candidate(base_name, n));
        if !exists(&c) {
            return c;
        }
        n += 1;
    }
}

/// Create and return a fresh `dtfel-out-<name>[-N]` directory under `parent`,
/// race-free (`create_dir` fails if another process took the name; the next is tried).
pub fn create_fresh_out_dir(parent: &Path, base_name: &str) -> Result<PathBuf> {
    let mut n = 1u64;
    loop {
        let c = if parent.as_os_str().is_empty() || parent == Path::new(".") {
            PathBuf::from(candidate(base_name, n))
        } else {
            parent.join(candidate(base_name, n))
        };
        match fs::create_dir(&c) {
            Ok(()) => return Ok(c),
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => n += 1,
            Err(e) => return Err(out_err("create directory", &c, e)),
        }
        if n > 1_000_000 {
            return Err(out_err(
                "create directory",
                &c,
                io::Error::other("too many existing output directories"),
            ));
        }
    }
}

// ---------------------------------------------------------------------------
// The output transaction: one per command.

/// Where a transaction's files go when it commits.
#[derive(Debug)]
enum Dest {
    /// No `--out`: a new `dtfel-out-<base>[-N]` folder in `parent`, its name
    /// chosen at commit time.
    Fresh { parent: PathBuf, base: String },
    /// `--out` naming a path that does not exist (yet).
    New { target: PathBuf, force: bool },
    /// `--out` naming an existing folder (empty, or not empty with `--force`):
    /// its files are replaced as a set.
    Existing { target: PathBuf },
}

/// The staging folders of the transactions in progress: what a signal, a panic
/// or a fatal error removes before the process exits. The mutex is also held
/// for the whole of a commit, so a signal waits until the files are in place.
pub static STAGING: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Set once the process has begun to exit because of a signal or a fatal
/// error: other threads then stop reporting errors of their own.
static ABORTING: AtomicBool = AtomicBool::new(false);

/// Prefix of the staging folders (hidden, so a listing shows complete
/// results only).
pub const STAGING_PREFIX: &str = ".dtfel-tmp-";

/// Whether `dir` is the staging folder of a transaction in progress. Never
/// waits: when the lock is taken (a commit, or the process exiting) the
/// answer is no, and the caller syncs as it would outside a transaction.
fn in_live_staging(dir: &Path) -> bool {
    match STAGING.try_lock() {
        Ok(g) => g.iter().any(|p| p == dir),
        Err(std::sync::TryLockError::Poisoned(p)) => p.into_inner().iter().any(|p| p == dir),
        Err(std::sync::TryLockError::WouldBlock) => false,
    }
}

fn staging_lock() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    STAGING.lock().unwrap_or_else(|p| p.into_inner())
}

/// Removes a folder and everything in it, retrying while another thread of
/// this process may still be creating files in it.
fn remove_tree(p: &Path) {
    for _ in 0..50 {
        match fs::remove_dir_all(p) {
            Ok(()) => return,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return,
            Err(_) => std::thread::sleep(std::time::Duration::from_millis(2)),
        }
    }
}

/// Removes every staging folder of this process. Called on the way out by a
/// signal, a panic or an error (`process::exit` runs no destructors).
/// Returns holding the lock, so no commit can start afterwards.
pub fn abort_all() {
    ABORTING.store(true, Ordering::SeqCst);
    // Wait for a commit in progress (it holds the lock briefly); a panic
    // inside a commit holds it for good, so give up after a while.
    let t0 = std::time::Instant::now();
    let mut g = loop {
        match STAGING.try_lock() {
            Ok(g) => break g,
            Err(std::sync::TryLockError::Poisoned(p)) => break p.into_inner(),
            Err(std::sync::TryLockError::WouldBlock) => {
                if t0.elapsed() > std::time::Duration::from_secs(5) {
                    return;
                }
                std::thread::sleep(std::time::Duration::from_millis(1));
            }
        }
    };
    for p in g.drain(..) {
        remove_tree(&p);
    }
    // Keep the lock until the process exits: no commit may start now.
    std::mem::forget(g);
}

/// True once [`abort_all`] has begun: the caller should not report an error
/// of its own (it is most likely a consequence of the removal).
pub fn aborting() -> bool {
    ABORTING.load(Ordering::SeqCst)
}

/// Installs handlers for SIGINT, SIGTERM and SIGHUP: the output in progress is
/// removed and the process exits with 128 + the signal number (130, 143, 129).
pub fn install_signal_handlers() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                let name = match sig {
                    SIGINT => "SIGINT",
                    SIGTERM => "SIGTERM",
                    _ => "SIGHUP",
                };
                abort_all();
                crate::exit::say!(
                    "dtfel: interrupted by {name}; the unfinished output was removed"
                );
                std::process::exit(128 + sig);
            }
        });
}

/// The output of one command, written whole or not at all.
///
/// Files are written into a fresh hidden staging folder ([`dir`](Self::dir))
/// beside the target (inside it when the target folder exists, so the
/// final renames stay on one file system); [`commit`](Self::commit) moves
/// them into place only when all are complete. Dropping the transaction, an
/// error leaving `main`, a signal or a panic removes the staging folder.
///
/// * No `--out`: the staging folder is renamed to a new
///   `dtfel-out-<name>[-N]` in the current directory; the name is taken
///   without replacing anything (`renameat2(RENAME_NOREPLACE)`), so
///   concurrent runs get distinct folders.
/// * `--out DIR` that does not exist: the staging folder is renamed to it
///   (missing parents are created at commit).
/// * `--out DIR` that exists: refused unless it is empty or `--force` is
///   given; then each new file replaces the file of that name, as a set: all
///   new files are complete before the first rename, the renames run under
///   an exclusive lock on `DIR` (concurrent runs into one folder commit one
///   after the other), and a failed rename puts the old files back. Other
///   files in `DIR` are left alone.
#[derive(Debug)]
pub struct OutputDir {
    staging: PathBuf,
    dest: Dest,
    done: bool,
    /// The open staging folder, holding its `flock` (see [`remove_stale_staging`]).
    _lock: File,
}

/// Entries of `dir` other than staging folders (of this or another run).
fn real_entries(dir: &Path) -> io::Result<Vec<OsString>> {
    let mut v = Vec::new();
    for e in fs::read_dir(dir)? {
        let name = e?.file_name();
        if !name.to_string_lossy().starts_with(STAGING_PREFIX) {
            v.push(name);
        }
    }
    Ok(v)
}

fn not_dir_error(action: &'static str, p: &Path) -> anyhow::Error {
    out_err(
        action,
        p,
        io::Error::new(
            io::ErrorKind::AlreadyExists,
            "it exists and is not a directory",
        ),
    )
}

/// Creates this run's staging folder `.dtfel-tmp-<PID>-<random>` in
/// `parent` and locks it (an exclusive `flock` held until the process ends,
/// however it ends), after removing the stale staging folders there.
fn make_staging(parent: &Path, shown: &Path) -> Result<(PathBuf, File)> {
    let parent = if parent.as_os_str().is_empty() {
        Path::new(".")
    } else {
        parent
    };
    remove_stale_staging(parent);
    // (tempfile's error names the staging path, which the user never chose:
    // keep only the system's reason.)
    let t = tempfile::Builder::new()
        .prefix(&format!("{STAGING_PREFIX}{}-", std::process::id()))
        .tempdir_in(parent)
        .map_err(|e| {
            let e = e
                .raw_os_error()
                .map(io::Error::from_raw_os_error)
                .unwrap_or_else(|| io::Error::new(e.kind(), e.kind().to_string()));
            out_err("write to output directory", shown, e)
        })?;
    let dir = t.keep();
    let lock = File::open(&dir)
        .and_then(|f| {
            rustix::fs::flock(&f, rustix::fs::FlockOperation::NonBlockingLockExclusive)
                .map_err(io::Error::from)?;
            Ok(f)
        })
        .map_err(|e| {
            let _ = fs::remove_dir(&dir);
            out_err("write to output directory", shown, e)
        })?;
    Ok((dir, lock))
}

/// The owner's PID in a staging folder's name `.dtfel-tmp-<PID>-<random>`
/// (None for any other name, e.g. the PID-less names of older versions or a
/// user's file that merely starts with the prefix).
pub fn staging_owner(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(STAGING_PREFIX)?;
    let (pid, random) = rest.split_once('-')?;
    let valid = !pid.is_empty()
        && pid.bytes().all(|b| b.is_ascii_digit())
        && !random.is_empty()
        && random.bytes().all(|b| b.is_ascii_alphanumeric());
    if !valid {
        return None;
    }
    pid.parse().ok().filter(|&p| p > 0)
}

/// True when no process with this PID exists (`kill(pid, 0)` fails with
/// ESRCH; a process of another user answers EPERM and counts as alive).
fn process_is_gone(pid: u32) -> bool {
    let Some(pid) = i32::try_from(pid)
        .ok()
        .and_then(rustix::process::Pid::from_raw)
    else {
        return false;
    };
    matches!(
        rustix::process::test_kill_process(pid),
        Err(rustix::io::Errno::SRCH)
    )
}

/// Removes the staging folders in `dir` left by runs that were killed
/// without a chance to clean up (SIGKILL, a power cut). A folder is removed
/// only when all of these hold, so a live run's folder is never touched:
/// its name is `.dtfel-tmp-<PID>-<random>` ([`staging_owner`]), it is a
/// folder and not a symlink, no process has that PID, and its lock can be
/// taken (every run holds an exclusive `flock` on its folder until it ends;
/// this also covers a PID seen from another PID namespace). A PID reused by
/// an unrelated process keeps the folder until that process ends: a leak,
/// never a removal of live data. Best effort: failures are ignored.
pub fn remove_stale_staging(dir: &Path) -> usize {
    let Ok(rd) = fs::read_dir(dir) else {
        return 0;
    };
    let mut removed = 0;
    for e in rd.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(staging_owner) else {
            continue;
        };
        if pid == std::process::id() || !process_is_gone(pid) {
            continue;
        }
        let p = e.path();
        match fs::symlink_metadata(&p) {
            Ok(m) if m.is_dir() => {}
            _ => continue,
        }
        let Ok(f) = File::open(&p) else { continue };
        if rustix::fs::flock(&f, rustix::fs::FlockOperation::NonBlockingLockExclusive).is_err() {
            continue;
        }
        if fs::remove_dir_all(&p).is_ok() {
            removed += 1;
        }
        drop(f);
    }
    removed
}

impl OutputDir {
    /// Starts the transaction, checking the target before anything is
    /// computed. `out` is the user's `--out` (None: a fresh folder named after
    /// `base`), `force` the user's `--force`.
    pub fn begin(out: Option<&Path>, force: bool, base: &str) -> Result<Self> {
        let (parent_for_staging, dest) = match out {
            None => (
                PathBuf::from("."),
                Dest::Fresh {
                    parent: PathBuf::from("."),
                    base: base.to_string(),
                },
            ),
            Some(target) => match fs::metadata(target) {
                Ok(m) if m.is_dir() => {
                    let entries = real_entries(target)
                        .map_err(|e| out_err("use output directory", target, e))?;
                    if !entries.is_empty() && !force {
                        return Err(crate::exit::usage(format!(
                            "--out {}: the folder exists and is not empty ({} entries); give --force to replace its files, or choose another folder",
                            crate::exit::shown_path(target),
                            entries.len()
                        )));
                    }
                    (
                        target.to_path_buf(),
                        Dest::Existing {
                            target: target.to_path_buf(),
                        },
                    )
                }
                Ok(_) => return Err(not_dir_error("use output directory", target)),
                Err(e) if e.kind() == io::ErrorKind::NotFound => {
                    // Stage in the nearest existing ancestor; it must be a folder.
                    let mut anc = target.parent();
                    let base_dir = loop {
                        match anc {
                            None => break PathBuf::from("."),
                            Some(a) if a.as_os_str().is_empty() => break PathBuf::from("."),
                            Some(a) => match fs::metadata(a) {
                                Ok(m) if m.is_dir() => break a.to_path_buf(),
                                Ok(_) => {
                                    return Err(out_err(
                                        "create directory",
                                        target,
                                        io::Error::new(
                                            io::ErrorKind::NotADirectory,
                                            format!("{} is not a directory", a.display()),
                                        ),
                                    ));
                                }
                                Err(e) if e.kind() == io::ErrorKind::NotFound => {
                                    anc = a.parent();
                                }
                                Err(e) => return Err(out_err("create directory", target, e)),
                            },
                        }
                    };
                    (
                        base_dir,
                        Dest::New {
                            target: target.to_path_buf(),
                            force,
                        },
                    )
                }
                Err(e) => return Err(out_err("use output directory", target, e)),
            },
        };
        let shown = out.unwrap_or(Path::new("."));
        // Register under the lock, so a signal arriving now removes it.
        let mut g = staging_lock();
        let (staging, lock) = make_staging(&parent_for_staging, shown)?;
        g.push(staging.clone());
        drop(g);
        Ok(Self {
            staging,
            dest,
            done: false,
            _lock: lock,
        })
    }

    /// The folder to write this command's files into (the staging folder).
    pub fn dir(&self) -> &Path {
        &self.staging
    }

    /// Moves the files into place; returns the folder that now holds them.
    pub fn commit(mut self) -> Result<PathBuf> {
        let mut g = staging_lock();
        let result = self.commit_locked();
        g.retain(|p| p != &self.staging);
        drop(g);
        if result.is_ok() {
            self.done = true;
        }
        result
    }

    fn commit_locked(&self) -> Result<PathBuf> {
        // The staging folder's entries (its files skipped their own folder
        // syncs) durable before the folder is renamed into place; replacing
        // an existing folder's files syncs that folder instead.
        if !matches!(self.dest, Dest::Existing { .. }) {
            if let Ok(d) = File::open(&self.staging) {
                let _ = d.sync_all();
            }
        }
        match &self.dest {
            Dest::Fresh { parent, base } => {
                let mut n = 1u64;
                loop {
                    let c = if parent == Path::new(".") {
                        PathBuf::from(candidate(base, n))
                    } else {
                        parent.join(candidate(base, n))
                    };
                    match rename_noreplace(&self.staging, &c) {
                        Ok(()) => {
                            sync_parent(&c);
                            return Ok(c);
                        }
                        Err(e) if exists(&c) || e.kind() == io::ErrorKind::AlreadyExists => n += 1,
                        Err(e) => return Err(out_err("create directory", &c, e)),
                    }
                    if n > 1_000_000 {
                        return Err(out_err(
                            "create directory",
                            &c,
                            io::Error::other("too many existing output directories"),
                        ));
                    }
                }
            }
            Dest::New { target, force } => {
                if let Some(p) = target.parent().filter(|p| !p.as_os_str().is_empty()) {
                    fs::create_dir_all(p).map_err(|e| out_err("create directory", target, e))?;
                }
                match rename_noreplace(&self.staging, target) {
                    Ok(()) => {
                        sync_parent(target);
                        Ok(target.clone())
                    }
                    Err(_) if target.is_dir() => {
                        // Created meanwhile (by a concurrent run).
                        let empty = real_entries(target).map(|v| v.is_empty()).unwrap_or(false);
                        if *force || empty {
                            replace_set(&self.staging, target)?;
                            Ok(target.clone())
                        } else {
                            Err(out_err(
                                "write to output directory",
                                target,
                                io::Error::new(
                                    io::ErrorKind::AlreadyExists,
                                    "another process created it meanwhile (give --force to replace its files)",
                                ),
                            ))
                        }
                    }
                    Err(e) => Err(out_err("create directory", target, e)),
                }
            }
            Dest::Existing { target } => {
                replace_set(&self.staging, target)?;
                Ok(target.clone())
            }
        }
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.done {
            let mut g = staging_lock();
            remove_tree(&self.staging);
            g.retain(|p| p != &self.staging);
        }
    }
}

fn sync_parent(p: &Path) {
    let dir = match p.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    if let Ok(d) = File::open(dir) {
        let _ = d.sync_all();
    }
}

/// `rename(from, to)` that fails if `to` exists (even as an empty folder).
fn rename_noreplace(from: &Path, to: &Path) -> io::Result<()> {
    #[cfg(any(target_os = "linux", target_os = "android"))]
    {
        use rustix::fs::{CWD, RenameFlags, renameat_with};
        match renameat_with(CWD, from, CWD, to, RenameFlags::NOREPLACE) {
            Ok(()) => return Ok(()),
            Err(e) if e == rustix::io::Errno::INVAL || e == rustix::io::Errno::NOSYS => {}
            Err(e) => return Err(e.into()),
        }
    }
    // Without RENAME_NOREPLACE: take the name with an exclusive mkdir, then
    // rename over that empty folder (which POSIX rename allows).
    fs::create_dir(to)?;
    fs::rename(from, to).inspect_err(|_| {
        let _ = fs::remove_dir(to);
    })
}

/// Moves every entry of `staging` into `target`, replacing same-named
/// entries as a set: under an exclusive lock on `target`; on a failure the
/// moved files are taken back and the old ones restored.
fn replace_set(staging: &Path, target: &Path) -> Result<()> {
    let lock = File::open(target).map_err(|e| out_err("use output directory", target, e))?;
    rustix::fs::flock(&lock, rustix::fs::FlockOperation::LockExclusive)
        .map_err(|e| out_err("lock output directory", target, io::Error::from(e)))?;
    let backup = staging.join(format!("{STAGING_PREFIX}old"));
    fs::create_dir(&backup).map_err(|e| out_err("write to output directory", target, e))?;
    let names: Vec<OsString> = fs::read_dir(staging)
        .and_then(|it| {
            it.map(|e| e.map(|e| e.file_name()))
                .collect::<io::Result<Vec<_>>>()
        })
        .map_err(|e| out_err("write to output directory", target, e))?
        .into_iter()
        .filter(|n| !n.to_string_lossy().starts_with(STAGING_PREFIX))
        .collect();
    // (name, had an old file)
    let mut moved: Vec<(OsString, bool)> = Vec::new();
    let mut failure = None;
    for n in &names {
        let dst = target.join(n);
        let had_old = exists(&dst);
        if had_old {
            if let Err(e) = fs::rename(&dst, backup.join(n)) {
                failure = Some((dst, e));
                break;
            }
        }
        if let Err(e) = fs::rename(staging.join(n), &dst) {
            if had_old {
                let _ = fs::rename(backup.join(n), &dst);
            }
            failure = Some((dst, e));
            break;
        }
        moved.push((n.clone(), had_old));
    }
    if let Some((p, e)) = failure {
        for (n, had_old) in moved.iter().rev() {
            let dst = target.join(n);
            let _ = fs::rename(&dst, staging.join(n));
            if *had_old {
                let _ = fs::rename(backup.join(n), &dst);
            }
        }
        return Err(out_err("write", &p, e));
    }
    if let Ok(d) = File::open(target) {
        let _ = d.sync_all();
    }
    remove_tree(staging);
    drop(lock);
    Ok(())
}

/// Bytes available to this user on the file system holding `dir` (None when
/// it cannot be told).
pub fn free_space(dir: &Path) -> Option<u64> {
    let st = rustix::fs::statvfs(dir).ok()?;
    Some(st.f_bavail.saturating_mul(st.f_frsize))
}

/// A size in bytes for messages: `512 B`, `3.2 MB`, `4.7 GB` (powers of 1000).
pub fn bytes(n: u64) -> String {
    const UNITS: [&str; 6] = ["kB", "MB", "GB", "TB", "PB", "EB"];
    if n < 1000 {
        return format!("{n} B");
    }
    let mut x = n as f64 / 1000.0;
    let mut u = 0;
    while x >= 1000.0 && u + 1 < UNITS.len() {
        x /= 1000.0;
        u += 1;
    }
    format!("{x:.1} {}", UNITS[u])
}
