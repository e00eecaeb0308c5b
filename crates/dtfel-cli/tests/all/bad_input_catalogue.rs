//! The bad-input catalogue (issue 6, part 3): malformed command lines,
//! scenario files and expressions, as one table. Every case runs in a fresh
//! directory and must
//!
//! * exit with status 2 (bad usage, configuration or input) or 1 (an I/O
//!   failure: an output directory that cannot be used),
//! * print one line of at most [`MAX_MESSAGE`] characters, starting `dtfel: error:`,
//!   on stderr that names the field or argument, and nothing on stdout,
//! * never panic, and
//! * leave no file behind (the directory holds exactly what the case put there).
//!
//! Missing and unreadable *input* files are bad input (status 2, naming the
//! file); an output directory that cannot be created or written is an I/O
//! failure (status 1). To add a case, add a line to [`catalogue`].

use assert_cmd::Command;
use std::fs;
use std::path::{Path, PathBuf};

/// A scenario that runs (S1 shortened), the base that the scenario cases edit.
const BASE: &str = r#"name = "base"
steps = 20

[plant]
order = 1
known = "-0.5*x1"
basis = ["sin(u1)"]
theta = [0.1]
initial = [0.0]

[reference]
kind = "sine"
amplitude = 1.0
period = 100

[disturbance]
kind = "pulse"
amplitude = 0.5
start = 4
end = 8

[controller]
law = "composite"
gains = [0.8, 1.0]
d = "paper"
gamma = 0.1
"#;

/// A file a case puts in its directory before running.
enum Setup {
    /// A text file.
    Text(&'static str, String),
    /// A file with these bytes.
    Bytes(&'static str, Vec<u8>),
    /// An empty directory.
    Dir(&'static str),
    /// A FIFO (named pipe): reading it would block.
    Fifo(&'static str),
    /// An empty folder on a read-only file system: as root a read-only
    /// tmpfs mounted there (permissions do not stop root), otherwise a
    /// folder of mode 555. Skipped where neither can be made.
    ReadOnlyDir(&'static str),
}

/// Unmounts (or makes writable again) on drop, so the temporary folder can go.
struct Restore(PathBuf, bool);

impl Drop for Restore {
    fn drop(&mut self) {
        if self.1 {
            let _ = std::process::Command::new("umount").arg(&self.0).status();
        } else {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let _ = fs::set_permissions(&self.0, fs::Permissions::from_mode(0o755));
            }
        }
    }
}

fn is_root() -> bool {
    std::process::Command::new("id")
        .arg("-u")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
        .unwrap_or(false)
}

/// Makes `p` (an empty folder) read-only; None where that cannot be done.
fn make_read_only(p: &Path) -> Option<Restore> {
    if is_root() {
        let st = std::process::Command::new("mount")
            .args(["-t", "tmpfs", "-o", "ro,size=1m", "tmpfs"])
            .arg(p)
            .stderr(std::process::Stdio::null())
            .status();
        if matches!(st, Ok(s) if s.success()) {
            return Some(Restore(p.to_path_buf(), true));
        }
        return None;
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        fs::set_permissions(p, fs::Permissions::from_mode(0o555)).ok()?;
        Some(Restore(p.to_path_buf(), false))
    }
    #[cfg(not(unix))]
    None
}

struct Case {
    name: String,
    setup: Vec<Setup>,
    args: Vec<String>,
    code: i32,
    /// Words the message must contain (the field or argument, the file).
    words: Vec<String>,
}

fn case(name: &str, args: &[&str], code: i32, words: &[&str]) -> Case {
    Case {
        name: name.to_string(),
        setup: Vec::new(),
        args: args.iter().map(|s| s.to_string()).collect(),
        code,
        words: words.iter().map(|s| s.to_string()).collect(),
    }
}

impl Case {
    fn with(mut self, s: Setup) -> Self {
        self.setup.push(s);
        self
    }
}

/// `dtfel simulate bad.toml --out out` on a scenario file with this text.
fn scenario_text(name: &str, text: String, words: &[&str]) -> Case {
    let mut w = vec!["bad.toml"];
    w.extend_from_slice(words);
    case(name, &["simulate", "bad.toml", "--out", "out"], 2, &w).with(Setup::Text("bad.toml", text))
}

/// The base scenario with `old` replaced by `new` (which must occur).
fn edited(name: &str, old: &str, new: &str, words: &[&str]) -> Case {
    assert!(
        BASE.contains(old),
        "{name}: '{old}' is not in the base scenario"
    );
    scenario_text(name, BASE.replacen(old, new, 1), words)
}

/// The base scenario with `extra` appended (it lands in `[controller]`).
fn appended(name: &str, extra: &str, words: &[&str]) -> Case {
    scenario_text(name, format!("{BASE}{extra}\n"), words)
}

/// An expression placed in a field of the base scenario.
fn expression(name: &str, field: &str, expr: &str, words: &[&str]) -> Case {
    let quoted = format!("{expr:?}");
    let text = match field {
        "plant.known" => BASE.replacen("known = \"-0.5*x1\"", &format!("known = {quoted}"), 1),
        "plant.basis[0]" => {
            BASE.replacen("basis = [\"sin(u1)\"]", &format!("basis = [{quoted}]"), 1)
        }
        "controller.basis[0]" => format!("{BASE}basis = [{quoted}]\n"),
        "reference.expr" => BASE.replacen(
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            &format!("kind = \"expr\"\nexpr = {quoted}"),
            1,
        ),
        "disturbance.expr" => BASE.replacen(
            "kind = \"pulse\"\namplitude = 0.5\nstart = 4\nend = 8",
            &format!("kind = \"expr\"\nexpr = {quoted}"),
            1,
        ),
        other => panic!("no slot for {other}"),
    };
    let mut w = vec![field];
    w.extend_from_slice(words);
    scenario_text(name, text, &w)
}

fn grid(out: &str) -> Vec<&str> {
    vec!["gains", "--kp", "-1:1:3", "--kd", "0:1:3", "--out", out]
}

/// The catalogue.
fn catalogue() -> Vec<Case> {
    let base = || Setup::Text("s.toml", BASE.to_string());
    let long_den = vec!["1"; 1000].join(" ");
    let deep_parens = format!("{}x1{}", "(".repeat(5000), ")".repeat(5000));
    let deep_arrays = format!("{}1{}", "[".repeat(5000), "]".repeat(5000));
    let many_gains = vec!["0.1"; 20_000].join(" ");
    let long_expr = vec!["x1"; 20_000].join(" + ") + " +";
    vec![
        // ---------------------------------------------------------- command lines
        case("no command", &[], 2, &["command"]),
        case("unknown command", &["frobnicate"], 2, &["frobnicate"]),
        case(
            "unknown option",
            &["spr", "--num", "1", "--den", "1 0.5", "--bogus"],
            2,
            &["--bogus"],
        ),
        case("spr without --den", &["spr", "--num", "1"], 2, &["--den"]),
        case(
            "spr: not a number",
            &["spr", "--num", "1 x", "--den", "1 0.5"],
            2,
            &["--num", "'x'"],
        ),
        case(
            "spr: hex is not a number",
            &["spr", "--num", "0x10", "--den", "1 0.5"],
            2,
            &["--num"],
        ),
        case(
            "spr: NaN",
            &["spr", "--num", "nan", "--den", "1 0.5"],
            2,
            &["--num", "not finite"],
        ),
        case(
            "spr: inf",
            &["spr", "--num", "1", "--den", "1 inf"],
            2,
            &["--den", "not finite"],
        ),
        case(
            "spr: 1e400 overflows",
            &["spr", "--num", "1e400", "--den", "1 0.5"],
            2,
            &["--num", "not finite"],
        ),
        case(
            "spr: empty list",
            &["spr", "--num", "", "--den", "1 0.5"],
            2,
            &["--num", "no numbers"],
        ),
        case(
            "spr: only separators",
            &["spr", "--num", " , ,", "--den", "1 0.5"],
            2,
            &["--num"],
        ),
        case(
            "spr: leading zero",
            &["spr", "--num", "1", "--den", "0 1 0.5"],
            2,
            &["--den", "leading"],
        ),
        case(
            "spr: zero denominator",
            &["spr", "--num", "1", "--den", "0"],
            2,
            &["--den"],
        ),
        case(
            "spr: improper",
            &["spr", "--num", "1 2 3", "--den", "1 0.5"],
            2,
            &["--num", "degree"],
        ),
        case("gains: empty", &["gains", "--gains", ""], 2, &["--gains"]),
        case(
            "gains: NaN gain",
            &["gains", "--gains", "0.8 nan"],
            2,
            &["--gains", "not finite"],
        ),
        case(
            "gains: huge count",
            &["gains", "--gains", &many_gains],
            2,
            &["--gains", "20000 values"],
        ),
        case(
            "gains: bad --d",
            &["gains", "--gains", "0.8 1", "--d", "bogus"],
            2,
            &["--d"],
        ),
        case(
            "gains: infinite --d",
            &["gains", "--gains", "0.8 1", "--d", "inf"],
            2,
            &["--d"],
        ),
        case(
            "gains: --kp without --kd",
            &["gains", "--kp", "0:1:3"],
            2,
            &["--kd"],
        ),
        case(
            "gains: --gains with --kp",
            &["gains", "--gains", "1", "--kp", "0:1:3", "--kd", "0:1:3"],
            2,
            &["--gains"],
        ),
        case(
            "gains: range without N",
            &["gains", "--kp", "0:1", "--kd", "0:1:3"],
            2,
            &["--kp"],
        ),
        case(
            "gains: negative N",
            &["gains", "--kp", "0:1:-3", "--kd", "0:1:3"],
            2,
            &["--kp"],
        ),
        case(
            "gains: zero N",
            &["gains", "--kp", "0:1:0", "--kd", "0:1:3"],
            2,
            &["--kp"],
        ),
        case(
            "gains: huge N",
            &["gains", "--kp", "0:1:99999999999", "--kd", "0:1:3"],
            2,
            &["--kp"],
        ),
        case(
            "gains: NaN bound",
            &["gains", "--kp", "nan:1:3", "--kd", "0:1:3"],
            2,
            &["--kp"],
        ),
        case(
            "gains: fractional N",
            &["gains", "--kp", "0:1:2.5", "--kd", "0:1:3"],
            2,
            &["--kp"],
        ),
        case("simulate without a file", &["simulate"], 2, &["SCENARIO"]),
        case(
            "simulate: missing file",
            &["simulate", "missing.toml"],
            2,
            &["missing.toml"],
        ),
        case(
            "simulate: a directory as the file",
            &["simulate", "adir"],
            2,
            &["adir"],
        )
        .with(Setup::Dir("adir")),
        case(
            "simulate: the file's folder is a regular file",
            &["simulate", "afile/s.toml"],
            2,
            &["afile/s.toml", "Not a directory"],
        )
        .with(Setup::Text("afile", BASE.to_string())),
        // Unreadable and unwritable for real, root included (CI runs as
        // root, where a mode-000 file stays readable): /proc/self/mem is a
        // regular file whose read fails (EIO) for everyone; a read-only file
        // system (a tmpfs mounted read-only as root, a mode-555 folder
        // otherwise) refuses the output.
        case(
            "simulate: a file whose read fails (/proc/self/mem)",
            &["simulate", "/proc/self/mem", "--out", "o"],
            2,
            &["/proc/self/mem", "cannot read"],
        ),
        case(
            "simulate: --out on a read-only file system",
            &["simulate", "s.toml", "--out", "ro/run"],
            1,
            &["ro/run"],
        )
        .with(base())
        .with(Setup::ReadOnlyDir("ro")),
        case(
            "gains grid: --out is a read-only empty folder",
            &grid("ro"),
            1,
            &["cannot write to output directory ro"],
        )
        .with(Setup::ReadOnlyDir("ro")),
        case(
            "simulate: two files",
            &["simulate", "s.toml", "t.toml"],
            2,
            &["t.toml"],
        )
        .with(base()),
        case(
            "spr: too many coefficients",
            &["spr", "--num", "1", "--den", &long_den],
            2,
            &["--den", "at most"],
        ),
        case(
            "gains: a word in the list",
            &["gains", "--gains", "0.8,abc"],
            2,
            &["--gains", "'abc'"],
        ),
        // ---------------------------------------------------------- issue 12: limits
        case(
            "gains grid: 10^8 points",
            &[
                "gains",
                "--kp",
                "0:1:10000",
                "--kd",
                "0:1:10000",
                "--out",
                "o",
            ],
            2,
            &["--kp/--kd", "100000000", "--points-unchecked"],
        ),
        case(
            "sweep: 200000 threads",
            &[
                "sweep",
                "s.toml",
                "--kp",
                "0:1:2",
                "--kd",
                "0:1:2",
                "--threads",
                "200000",
                "--out",
                "o",
            ],
            2,
            &["--threads", "200000", "--threads-unchecked"],
        )
        .with(base()),
        // A flag with no effect is refused: without --threads the default
        // (one thread per core) is within the limit.
        case(
            "sweep: --threads-unchecked without --threads",
            &[
                "sweep",
                "s.toml",
                "--kp",
                "0:1:2",
                "--kd",
                "0:1:2",
                "--threads-unchecked",
                "--out",
                "o",
            ],
            2,
            &["--threads-unchecked", "--threads N", "dtfel sweep --help"],
        )
        .with(base()),
        case(
            "study: --threads-unchecked without --threads",
            &[
                "study",
                "s.toml",
                "--vary",
                "controller.gamma=0.1:0.2:2",
                "--threads-unchecked",
                "--out",
                "o",
            ],
            2,
            &["--threads-unchecked", "--threads N", "dtfel study --help"],
        )
        .with(base()),
        // d undefined for the gains: the hint names only what is defined.
        edited(
            "simulate: d = paper with a pole at z = -1",
            "gains = [0.8, 1.0]",
            "gains = [0.0, 1.0]",
            &[
                "controller.d",
                "use a number for d",
                "d = \"spr\" is undefined too",
            ],
        ),
        case(
            "gains: --d spr with a pole at z = -1",
            &["gains", "--gains", "0 1", "--d", "spr"],
            2,
            &["--d", "use a number for --d", "dtfel gains --help"],
        ),
        case(
            "sweep: more points than the limit",
            &[
                "sweep", "s.toml", "--kp", "0:1:3000", "--kd", "0:1:3000", "--out", "o",
            ],
            2,
            &["--kp/--kd", "9000000"],
        )
        .with(base()),
        case(
            "simulate: a device as the scenario",
            &["simulate", "/dev/zero", "--out", "o"],
            2,
            &["/dev/zero", "not a regular file"],
        ),
        case(
            "simulate: a FIFO as the scenario",
            &["simulate", "pipe.toml", "--out", "o"],
            2,
            &["pipe.toml", "not a regular file"],
        )
        .with(Setup::Fifo("pipe.toml")),
        case(
            "simulate: a scenario file over 16 MiB",
            &["simulate", "big.toml", "--out", "o"],
            2,
            &["big.toml", "bytes"],
        )
        .with(Setup::Text(
            "big.toml",
            format!("{BASE}# {}\n", "x".repeat(17 << 20)),
        )),
        edited(
            "CSV reference: a device",
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"csv\"\nfile = \"/dev/zero\"",
            &["reference.file", "not a regular file"],
        ),
        edited(
            "CSV reference: a FIFO",
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"csv\"\nfile = \"pipe.csv\"",
            &["reference.file", "pipe.csv", "not a regular file"],
        )
        .with(Setup::Fifo("pipe.csv")),
        edited(
            "trace larger than the free space",
            "steps = 20",
            "steps = 10000000000\n[output]\nevery = 1",
            &["steps", "free"],
        ),
        appended(
            "a 200 KB unknown key",
            &format!("{} = 1", "k".repeat(200_000)),
            &["unknown field", "…"],
        ),
        case(
            "simulate: --out not empty without --force",
            &["simulate", "s.toml", "--out", "full"],
            2,
            &["--out full", "not empty", "--force"],
        )
        .with(base())
        .with(Setup::Dir("full"))
        .with(Setup::Text("full/keep.txt", "x".into())),
        case(
            "gains grid: --out not empty without --force",
            &["gains", "--kp", "0:1:3", "--kd", "0:1:3", "--out", "full"],
            2,
            &["--out full", "--force"],
        )
        .with(Setup::Dir("full"))
        .with(Setup::Text("full/keep.txt", "x".into())),
        case(
            "sweep: --out not empty without --force",
            &[
                "sweep", "s.toml", "--kp", "0:1:2", "--kd", "0:1:2", "--out", "full",
            ],
            2,
            &["--out full", "--force"],
        )
        .with(base())
        .with(Setup::Dir("full"))
        .with(Setup::Text("full/keep.txt", "x".into())),
        case(
            "reproduce: --out not empty without --force",
            &["reproduce", "--out", "full"],
            2,
            &["--out full", "--force"],
        )
        .with(Setup::Dir("full"))
        .with(Setup::Text("full/keep.txt", "x".into())),
        case(
            "gains: --force without a grid",
            &["gains", "--gains", "0.8 1", "--force"],
            2,
            &["--force"],
        ),
        case(
            "spr: an empty coefficient",
            &["spr", "--num", "1,0.5,,0.3", "--den", "1 0.5 0.1 0.2"],
            2,
            &["--num", "empty"],
        ),
        edited(
            "runtime non-finite reference (sine of period 1e-320)",
            "period = 100",
            "period = 1e-320",
            &["reference.period", "1e-320"],
        ),
        edited(
            "CSV reference: too few values (steps + n needed)",
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"csv\"\nfile = \"r.csv\"",
            &[
                "reference.file",
                "has 20 values; 21 are needed (20 steps plus the preview of 1)",
            ],
        )
        .with(Setup::Text("r.csv", "0.5\n".repeat(20))),
        edited(
            "CSV reference: a first row with a word is data, not a header",
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"csv\"\nfile = \"r.csv\"",
            &["reference.file", "r.csv", "line 1: 'x' is not a number"],
        )
        .with(Setup::Text(
            "r.csv",
            format!("x,1\n{}", "0.5,1\n".repeat(30)),
        )),
        edited(
            "CSV reference: line numbers count blank lines",
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"csv\"\nfile = \"r.csv\"",
            &["reference.file", "line 4: 'oops' is not a number"],
        )
        .with(Setup::Text(
            "r.csv",
            format!("1\n\n2\noops\n{}", "0.5\n".repeat(30)),
        )),
        case(
            "simulate: --threads does not belong to simulate (points to its --help)",
            &["simulate", "s.toml", "--threads", "2"],
            2,
            &["--threads", "dtfel simulate --help"],
        )
        .with(base()),
        // ---------------------------------------------------------- output directories (I/O: 1)
        case(
            "simulate: --out is a file",
            &["simulate", "s.toml", "--out", "afile"],
            1,
            &["afile"],
        )
        .with(base())
        .with(Setup::Text("afile", String::new())),
        case(
            "simulate: --out under a file",
            &["simulate", "s.toml", "--out", "afile/sub"],
            1,
            &["afile/sub"],
        )
        .with(base())
        .with(Setup::Text("afile", String::new())),
        case("gains grid: --out is a file", &grid("afile"), 1, &["afile"])
            .with(Setup::Text("afile", String::new())),
        case(
            "gains grid: --out under a file",
            &grid("afile/sub"),
            1,
            &["afile/sub"],
        )
        .with(Setup::Text("afile", String::new())),
        case(
            "reproduce: --out under a file",
            &["reproduce", "--out", "afile/r"],
            1,
            &["afile/r"],
        )
        .with(Setup::Text("afile", String::new())),
        case(
            "sweep: --out under a file",
            &[
                "sweep", "s.toml", "--kp", "0:1:2", "--kd", "0:1:2", "--out", "afile/s",
            ],
            1,
            &["afile/s"],
        )
        .with(base())
        .with(Setup::Text("afile", String::new())),
        // ---------------------------------------------------------- scenario files: not TOML
        scenario_text("empty file", String::new(), &["empty"]),
        scenario_text("only whitespace", " \n\t\n".into(), &["empty"]),
        case(
            "binary data",
            &["simulate", "bad.toml"],
            2,
            &["bad.toml", "binary"],
        )
        .with(Setup::Bytes(
            "bad.toml",
            b"\x7fELF\x02\x01\x01\x00\x00\x00\xff\xfe".to_vec(),
        )),
        case(
            "not UTF-8",
            &["simulate", "bad.toml"],
            2,
            &["bad.toml", "UTF-8"],
        )
        .with(Setup::Bytes(
            "bad.toml",
            b"name = \"caf\xe9\"\nsteps = 10\n".to_vec(),
        )),
        edited(
            "TOML syntax error",
            "steps = 20",
            "steps = = 20",
            &["line 2"],
        ),
        edited(
            "unterminated string",
            "law = \"composite\"",
            "law = \"composite",
            &["line"],
        ),
        scenario_text(
            "deeply nested arrays",
            BASE.replacen("theta = [0.1]", &format!("theta = {deep_arrays}"), 1),
            &["line"],
        ),
        // ---------------------------------------------------------- scenario files: keys
        edited(
            "duplicate key",
            "steps = 20",
            "steps = 20\nsteps = 30",
            &["duplicate key 'steps'", "line 3"],
        ),
        edited(
            "duplicate section",
            "[controller]",
            "[plant]\norder = 1\n[controller]",
            &["'plant'"],
        ),
        edited(
            "unknown field",
            "order = 1",
            "order = 1\ncolour = \"red\"",
            &["plant", "colour"],
        ),
        appended("unknown section", "[frobnicate]\nx = 1", &["frobnicate"]),
        edited("missing steps", "steps = 20\n", "", &["steps"]),
        edited("missing [plant]", "[plant]\norder = 1\n", "", &["plant"]),
        // ---------------------------------------------------------- scenario files: types and counts
        edited(
            "steps is a string",
            "steps = 20",
            "steps = \"twenty\"",
            &["steps"],
        ),
        edited("steps is a float", "steps = 20", "steps = 20.5", &["steps"]),
        edited("negative steps", "steps = 20", "steps = -1", &["steps"]),
        edited("zero steps", "steps = 20", "steps = 0", &["steps"]),
        edited(
            "huge steps",
            "steps = 20",
            "steps = 10000000000000",
            &["steps"],
        ),
        edited(
            "steps beyond i64",
            "steps = 20",
            "steps = 18446744073709551616",
            &["line 2"],
        ),
        edited("order zero", "order = 1", "order = 0", &["plant.order"]),
        edited(
            "negative order",
            "order = 1",
            "order = -1",
            &["plant.order"],
        ),
        edited(
            "huge order",
            "order = 1",
            "order = 1000000",
            &["plant.order"],
        ),
        edited(
            "theta too long",
            "theta = [0.1]",
            "theta = [0.1, 0.2]",
            &["plant.theta"],
        ),
        edited(
            "theta NaN",
            "theta = [0.1]",
            "theta = [nan]",
            &["plant.theta", "not finite"],
        ),
        edited(
            "theta of strings",
            "theta = [0.1]",
            "theta = [\"a\"]",
            &["plant.theta"],
        ),
        edited(
            "initial inf",
            "initial = [0.0]",
            "initial = [inf]",
            &["plant.initial"],
        ),
        edited(
            "initial too long",
            "initial = [0.0]",
            "initial = [0.0, 1.0]",
            &["plant.initial"],
        ),
        edited(
            "basis not a list",
            "basis = [\"sin(u1)\"]",
            "basis = \"sin(u1)\"",
            &["plant.basis"],
        ),
        edited(
            "divergence limit negative",
            "steps = 20",
            "steps = 20\ndivergence_limit = -5",
            &["divergence_limit"],
        ),
        edited(
            "reference kind unknown",
            "kind = \"sine\"",
            "kind = \"sawtooth\"",
            &["reference", "sawtooth"],
        ),
        edited(
            "reference period zero",
            "period = 100",
            "period = 0",
            &["reference"],
        ),
        edited(
            "reference period NaN",
            "period = 100",
            "period = nan",
            &["reference"],
        ),
        edited(
            "reference csv missing",
            "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
            "kind = \"csv\"\nfile = \"nope.csv\"",
            &["reference.file", "nope.csv"],
        ),
        case(
            "reference csv not numbers",
            &["simulate", "bad.toml", "--out", "out"],
            2,
            &["reference.file", "line 2"],
        )
        .with(Setup::Text("ref.csv", "xd\nabc\n".into()))
        .with(Setup::Text(
            "bad.toml",
            BASE.replacen(
                "kind = \"sine\"\namplitude = 1.0\nperiod = 100",
                "kind = \"csv\"\nfile = \"ref.csv\"",
                1,
            ),
        )),
        edited(
            "pulse without end",
            "end = 8\n",
            "",
            &["disturbance", "end"],
        ),
        edited(
            "disturbance amplitude inf",
            "amplitude = 0.5",
            "amplitude = inf",
            &["disturbance"],
        ),
        edited(
            "law unknown",
            "law = \"composite\"",
            "law = \"magic\"",
            &["controller.law", "magic"],
        ),
        edited(
            "no gains",
            "gains = [0.8, 1.0]",
            "gains = []",
            &["controller.gains"],
        ),
        edited(
            "nine gains",
            "gains = [0.8, 1.0]",
            "gains = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1, 0.1]",
            &["controller.gains"],
        ),
        edited(
            "gain NaN",
            "gains = [0.8, 1.0]",
            "gains = [nan, 1.0]",
            &["controller.gains"],
        ),
        edited(
            "gains of strings",
            "gains = [0.8, 1.0]",
            "gains = [\"a\", 1.0]",
            &["controller.gains"],
        ),
        edited(
            "gamma negative",
            "gamma = 0.1",
            "gamma = -1",
            &["controller.gamma"],
        ),
        edited(
            "gamma ragged",
            "gamma = 0.1",
            "gamma = [[1.0, 2.0], [3.0]]",
            &["controller.gamma"],
        ),
        edited(
            "gamma a string",
            "gamma = 0.1",
            "gamma = \"big\"",
            &["controller.gamma"],
        ),
        edited(
            "d unknown",
            "d = \"paper\"",
            "d = \"optimal\"",
            &["controller.d"],
        ),
        edited("d NaN", "d = \"paper\"", "d = nan", &["controller.d"]),
        edited(
            "alpha inf",
            "law = \"composite\"",
            "law = \"fel\"\nalpha = inf",
            &["controller.alpha"],
        ),
        // A field with no effect is refused: composite uses alpha only with aux = true.
        appended(
            "alpha without a u_ad term",
            "alpha = -1.0",
            &["controller.alpha", "no effect", "aux = true"],
        ),
        appended("mu out of range", "mu = 3.0", &["controller.mu"]),
        appended(
            "leakage out of range",
            "leakage = 2.0",
            &["controller.leakage"],
        ),
        appended(
            "dead zone negative",
            "dead_zone = -1.0",
            &["controller.dead_zone"],
        ),
        appended(
            "u_limits one value",
            "u_limits = [1.0]",
            &["controller.u_limits"],
        ),
        appended(
            "u_limits empty",
            "u_limits = [2.0, 1.0]",
            &["controller.u_limits"],
        ),
        appended(
            "projection wrong length",
            "projection = { min = [0.0, 0.0], max = [1.0, 1.0] }",
            &["controller.projection"],
        ),
        appended(
            "theta0 wrong length",
            "theta0 = [0.0, 0.0]",
            &["controller.theta0"],
        ),
        appended(
            "output every zero",
            "[output]\nevery = 0",
            &["output.every"],
        ),
        // ---------------------------------------------------------- expressions
        expression(
            "expression ends early",
            "plant.known",
            "x1 +",
            &["position 4"],
        ),
        expression(
            "state beyond the order",
            "plant.known",
            "x2",
            &["'x2'", "position 1"],
        ),
        expression("unknown function", "plant.basis[0]", "foo(u1)", &["'foo'"]),
        // Found by the scenario fuzzer (session 2): a start beyond the
        // divergence limit made a "completed" run with an infinite RMS error.
        edited(
            "initial state beyond the divergence limit",
            "initial = [0.0]",
            "initial = [-1e308]",
            &["plant.initial", "divergence limit"],
        ),
        // Also from the fuzzer: a reference of amplitude 1e308 (finite) gave a
        // "completed" run with an infinite RMS error.
        edited(
            "reference beyond the divergence limit",
            "amplitude = 1.0\nperiod = 100",
            "amplitude = -1e308\nperiod = 100",
            &["reference", "divergence limit"],
        ),
        expression(
            "reference expression beyond the divergence limit",
            "reference.expr",
            "10^(k/2)",
            &["k = 13", "divergence limit"],
        ),
        // Values that are not finite at some step: a scenario error naming the
        // step, not a divergence of the loop.
        expression(
            "reference NaN before k = 10",
            "reference.expr",
            "sqrt(k - 10)",
            &["NaN", "k = 0"],
        ),
        expression(
            "disturbance infinite at k = 3",
            "disturbance.expr",
            "1/(k - 3)",
            &["inf", "k = 3"],
        ),
        expression(
            "number overflows",
            "plant.known",
            "1e400*x1",
            &["not finite", "position 1"],
        ),
        expression(
            "function without parentheses",
            "plant.known",
            "sin x1",
            &["'sin'", "position 1"],
        ),
        expression(
            "unclosed parenthesis",
            "plant.known",
            "(((x1",
            &["unclosed", "position"],
        ),
        expression(
            "unmatched parenthesis",
            "plant.known",
            "x1)",
            &["unmatched", "position 3"],
        ),
        expression(
            "unexpected character",
            "plant.known",
            "x1 # 2",
            &["'#'", "position 4"],
        ),
        expression("empty expression", "plant.known", "", &["empty"]),
        expression("lag too large", "plant.known", "y65", &["'y65'"]),
        expression(
            "nested too deeply",
            "plant.known",
            &deep_parens,
            &["nested too deeply"],
        ),
        expression(
            "very long, ends early",
            "plant.known",
            &long_expr,
            &["position"],
        ),
        expression(
            "state in a reference",
            "reference.expr",
            "x1 + k",
            &["'x1'"],
        ),
        expression(
            "two operators",
            "disturbance.expr",
            "k +* 2",
            &["position 4"],
        ),
        expression(
            "two operands",
            "controller.basis[0]",
            "u1 u2",
            &["position 4"],
        ),
        edited(
            "expression not a string",
            "known = \"-0.5*x1\"",
            "known = 5",
            &["plant.known"],
        ),
        general(
            "mass matrix of the wrong shape",
            r#"mass = [["1", "0"], ["0", "ml2"]]"#,
            r#"mass = [["1", "0"], ["0"]]"#,
            &["plant.mass", "2 x 2"],
        ),
        general(
            "unknown name in rates",
            "tau - mgl*sin(th)",
            "tau - mgl*sin(phi)",
            &["plant.rates[1]", "phi"],
        ),
        general(
            "outputs and inputs differ in number",
            r#"outputs = ["th"]"#,
            r#"outputs = ["th", "w"]"#,
            &["plant.outputs", "2 outputs for 1 inputs"],
        ),
        general(
            "a channel's gains missing",
            "gains = [0.0]",
            "gains = [[0.0], [1.0]]",
            &["controller.gains", "2 gain lists for 1 channels"],
        ),
        general(
            "normal-form law on a continuous plant",
            r#"law = "fixed""#,
            r#"law = "composite""#,
            &["controller.law", "normal form"],
        ),
        // ------------------------------- normal-form plants with channels
        channels(
            "channels: fewer references than channels",
            "[[reference]]\nkind = \"square\"\namplitude = 0.5\nperiod = 50\n",
            "",
            &["reference", "1 given for 2 channels"],
        ),
        channels(
            "channels: a channel's gains missing",
            "gains = [[0.8, 1.0], [0.5, 0.6]]",
            "gains = [[0.8, 1.0]]",
            &["controller.gains", "channel 2 has no gains"],
        ),
        channels(
            "channels: one gain list for two channels",
            "gains = [[0.8, 1.0], [0.5, 0.6]]",
            "gains = [0.8, 1.0]",
            &["controller.gains", "one list for 2 channels"],
        ),
        channels(
            "channels: known parts and order differ in number",
            "order = [1, 1]",
            "order = [1, 1, 1]",
            &["plant.known", "2 given for 3 channels"],
        ),
        channels(
            "channels: a feedthrough per channel, one too many",
            "d = \"spr\"",
            "d = [\"spr\", 0.5, 0.5]",
            &["controller.d", "3 given for 2 channels"],
        ),
        channels(
            "channels: a channel that does not exist",
            "cos(u2[k-1])",
            "cos(u3[k-1])",
            &["plant.basis[1][1]", "u3[k-1]"],
        ),
        channels(
            "channels: an output beyond the channel's state",
            "\"-0.3*y2[k]\"",
            "\"-0.3*y2[k+1]\"",
            &["plant.known[1]", "y2[k+1]"],
        ),
        channels(
            "channels: basis rows of different lengths",
            "[\"0\", \"cos(u2[k-1])\"]",
            "[\"cos(u2[k-1])\"]",
            &["plant.basis[1]", "same N"],
        ),
        channels(
            "channels: augmented-fel with two channels",
            "law = \"composite\"",
            "law = \"augmented-fel\"",
            &["controller.law", "one channel"],
        ),
    ]
}

/// A two-channel normal-form plant that runs, the base of the channel cases.
const CHANNELS: &str = r#"steps = 20
[plant]
order = [1, 1]
known = ["-0.5*y1[k] + 0.2*y2[k]", "-0.3*y2[k]"]
basis = [["sin(u1[k-1])", "y1[k]*y2[k]"], ["0", "cos(u2[k-1])"]]
theta = [0.1, 0.2]
[[reference]]
kind = "sine"
period = 100
[[reference]]
kind = "square"
amplitude = 0.5
period = 50
[controller]
law = "composite"
gains = [[0.8, 1.0], [0.5, 0.6]]
d = "spr"
"#;

/// The channel base scenario with `old` replaced by `new`.
fn channels(name: &str, old: &str, new: &str, words: &[&str]) -> Case {
    assert!(CHANNELS.contains(old), "{name}: '{old}' is not in the base");
    scenario_text(name, CHANNELS.replacen(old, new, 1), words)
}

/// A continuous pendulum that runs, the base of the general-plant cases.
const GENERAL: &str = r#"steps = 20
[plant]
kind = "continuous"
dt = 0.01
states = ["th", "w"]
inputs = ["tau"]
outputs = ["th"]
params = { ml2 = 0.5, mgl = 4.905 }
mass = [["1", "0"], ["0", "ml2"]]
rates = ["w", "tau - mgl*sin(th)"]
[controller]
law = "fixed"
relative_degree = 1
gains = [0.0]
feedforward = "0.3*sin(2*t)"
"#;

/// The general base scenario with `old` replaced by `new`.
fn general(name: &str, old: &str, new: &str, words: &[&str]) -> Case {
    assert!(GENERAL.contains(old), "{name}: '{old}' is not in the base");
    scenario_text(name, GENERAL.replacen(old, new, 1), words)
}

// ---------------------------------------------------------------- the runner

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

/// The longest message a bad input may get, in characters.
const MAX_MESSAGE: usize = 300;

/// Runs one case; `Err` describes what went wrong.
fn run_case(c: &Case) -> Result<bool, String> {
    let dir = tempfile::tempdir().unwrap();
    let root: PathBuf = dir.path().to_path_buf();
    // Dropped before `dir`: unmounted before the folder is removed.
    let mut restore = Vec::new();
    for s in &c.setup {
        match s {
            Setup::Text(n, t) => fs::write(root.join(n), t).unwrap(),
            Setup::Bytes(n, b) => fs::write(root.join(n), b).unwrap(),
            Setup::Dir(n) => fs::create_dir(root.join(n)).unwrap(),
            Setup::Fifo(n) => {
                let st = std::process::Command::new("mkfifo")
                    .arg(root.join(n))
                    .status();
                if !matches!(st, Ok(s) if s.success()) {
                    return Ok(false);
                }
            }
            Setup::ReadOnlyDir(n) => {
                fs::create_dir(root.join(n)).unwrap();
                match make_read_only(&root.join(n)) {
                    Some(r) => restore.push(r),
                    None => return Ok(false),
                }
            }
        }
    }
    let before = listing(&root);
    let o = Command::cargo_bin("dtfel")
        .unwrap()
        .current_dir(&root)
        .args(&c.args)
        .timeout(std::time::Duration::from_secs(120))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut problems = Vec::new();
    if o.status.code() != Some(c.code) {
        problems.push(format!("exit {:?}, expected {}", o.status.code(), c.code));
    }
    if stderr.contains("panicked")
        || stderr.contains("internal error")
        || stderr.contains("RUST_BACKTRACE")
    {
        problems.push("a panic".into());
    }
    let lines = stderr.lines().count();
    if lines != 1 {
        problems.push(format!("{lines} lines on stderr"));
    }
    if !stderr.starts_with("dtfel: error:") {
        problems.push("stderr does not start with 'dtfel: error:'".into());
    }
    // "A couple of hundred characters": the longest message of the
    // catalogue names a field and lists the allowed names of two channels.
    let chars = stderr.trim_end().chars().count();
    if chars > MAX_MESSAGE {
        problems.push(format!("a message of {chars} characters"));
    }
    for w in &c.words {
        if !stderr.contains(w.as_str()) {
            problems.push(format!("no '{w}' in the message"));
        }
    }
    if !stdout.is_empty() {
        problems.push(format!(
            "output on stdout: {}",
            stdout.chars().take(200).collect::<String>()
        ));
    }
    let after = listing(&root);
    if after != before {
        let left: Vec<&String> = after.iter().filter(|p| !before.contains(p)).collect();
        problems.push(format!("files left behind: {left:?}"));
    }
    if problems.is_empty() {
        Ok(true)
    } else {
        Err(format!(
            "{}: {}\n    args: {:?}\n    stderr: {}",
            c.name,
            problems.join("; "),
            c.args
                .iter()
                .map(|a| if a.len() > 60 {
                    format!("{}...", &a[..60])
                } else {
                    a.clone()
                })
                .collect::<Vec<_>>(),
            stderr.trim().chars().take(400).collect::<String>()
        ))
    }
}

#[test]
fn the_catalogue_has_at_least_40_cases() {
    assert!(catalogue().len() >= 40, "{} cases", catalogue().len());
}

#[test]
fn every_bad_input_is_refused_cleanly() {
    let cases = catalogue();
    let mut failures = Vec::new();
    let mut skipped = Vec::new();
    for c in &cases {
        match run_case(c) {
            Ok(true) => {}
            Ok(false) => skipped.push(c.name.clone()),
            Err(e) => failures.push(e),
        }
    }
    if !skipped.is_empty() {
        eprintln!("skipped (not applicable here): {skipped:?}");
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}
