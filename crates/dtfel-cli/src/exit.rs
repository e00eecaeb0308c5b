//! Exit statuses and error reporting: one line on stderr, never a panic message.

use std::process;

/// `eprintln!` that never panics: when the reader of stderr has gone, the line
/// is dropped. The exit paths (errors, signals, the panic hook) write with it,
/// because a panic there, with the output already being removed, would leave
/// the process waiting for an exit that never comes.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}
pub(crate) use say;

/// An error in what the user gave (usage, configuration, input): exit status 2.
#[derive(Debug)]
pub struct UsageError(pub String);

impl std::fmt::Display for UsageError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// Shorthand: a usage error as an `anyhow::Error`.
pub fn usage(msg: impl Into<String>) -> anyhow::Error {
    anyhow::Error::new(UsageError(msg.into()))
}

/// Converts a library error, classifying it: input problems exit 2, numerical
/// failures exit 1.
pub fn from_lib(e: dtfel::Error) -> anyhow::Error {
    use dtfel::Error as E;
    match e {
        E::NotConverged(_) | E::IllConditioned(_) => anyhow::Error::new(e),
        other => usage(other.to_string()),
    }
}

/// Prints the error on one line and exits with 2 (usage) or 1 (anything else).
pub fn fail(e: anyhow::Error) -> ! {
    let code = if e.downcast_ref::<UsageError>().is_some() {
        2
    } else {
        1
    };
    if crate::output::aborting() {
        // A signal handler is removing the output and will exit; this error
        // is most likely a consequence of that.
        loop {
            std::thread::park();
        }
    }
    crate::output::abort_all();
    let mut line = tidy(&one_line(&e));
    // An argument's error points to the help of its command, where the
    // argument and its limits are described.
    if code == 2 && line.starts_with("--") && !line.contains("--help") {
        line.push_str(&format!(" (see '{}')", help_hint()));
    }
    crate::exit::say!("dtfel: error: {line}");
    process::exit(code);
}

/// Internal, for the crash-safety tests only: panics here when the
/// environment variable `DTFEL_INTERNAL_PANIC_AT` names `point` (read once).
/// A test sets it to check that a panic in the middle of a command leaves no
/// file and no folder; nobody else has a reason to set it.
#[track_caller]
pub fn panic_point(point: &str) {
    static AT: std::sync::OnceLock<Option<String>> = std::sync::OnceLock::new();
    let at = AT.get_or_init(|| std::env::var("DTFEL_INTERNAL_PANIC_AT").ok());
    if at.as_deref() == Some(point) {
        panic!("deliberate panic at '{point}' (DTFEL_INTERNAL_PANIC_AT is set)");
    }
}

// The message guard is the library's, so the Python package's errors read the same.
pub use dtfel::text::{MAX_LINE, cut, echo, shortest, tidy};

/// A path as echoed in messages (see [`echo`]).
pub fn shown_path(p: &std::path::Path) -> String {
    echo(&p.display().to_string())
}

/// The error and its causes on one line, `a: b: c`, skipping a cause whose
/// text is already in the message (errors that print their source themselves
/// would otherwise repeat it: "x: not a directory: not a directory").
pub fn one_line(e: &anyhow::Error) -> String {
    let mut msg = String::new();
    for cause in e.chain() {
        let text = cause.to_string();
        if text.is_empty() || msg.contains(&text) {
            continue;
        }
        if !msg.is_empty() {
            msg.push_str(": ");
        }
        msg.push_str(&text);
    }
    msg.replace('\n', " ")
}

/// Clap's errors: help and version print normally (exit 0); usage errors
/// print their first line only and exit 2.
pub fn clap_error(e: clap::Error) -> ! {
    use clap::error::ErrorKind;
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            let _ = e.print();
            process::exit(0);
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            crate::exit::say!(
                "dtfel: error: a command is required (spr, gains, simulate, reproduce, ...; see 'dtfel --help')"
            );
            process::exit(2);
        }
        _ => {
            let text = e.render().to_string();
            let mut parts = Vec::new();
            for l in text.lines() {
                let l = l.trim();
                if l.starts_with("Usage:") || l.starts_with("For more information") {
                    break;
                }
                if !l.is_empty() && !l.starts_with("tip:") {
                    parts.push(l.trim_start_matches("error: "));
                }
            }
            let line = if parts.is_empty() {
                "invalid arguments".to_string()
            } else {
                parts.join(" ")
            };
            crate::exit::say!("dtfel: error: {} (see '{}')", tidy(&line), help_hint());
            process::exit(2);
        }
    }
}

/// `dtfel SUB --help` when the command line names a sub-command, else
/// `dtfel --help`.
fn help_hint() -> String {
    use clap::CommandFactory;
    let cmd = crate::cli::Cli::command();
    let sub = std::env::args().skip(1).find(|a| !a.starts_with('-'));
    match sub {
        Some(s) if cmd.get_subcommands().any(|c| c.get_name() == s) => {
            format!("dtfel {s} --help")
        }
        _ => "dtfel --help".into(),
    }
}

/// A panic is a bug: report it on one line, exit 1.
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        if crate::output::aborting() {
            loop {
                std::thread::park();
            }
        }
        crate::output::abort_all();
        let msg = if let Some(s) = info.payload().downcast_ref::<&str>() {
            (*s).to_string()
        } else if let Some(s) = info.payload().downcast_ref::<String>() {
            s.clone()
        } else {
            "unknown".into()
        };
        // `println!` panics when the reader of stdout has gone (`dtfel ... |
        // head -1`): an I/O failure (exit 1), not a bug to report.
        if msg.starts_with("failed printing to stdout") && msg.contains("Broken pipe") {
            crate::exit::say!("dtfel: error: standard output closed early (broken pipe)");
            process::exit(1);
        }
        let loc = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        crate::exit::say!(
            "dtfel: internal error: {}{loc} (please report this)",
            cut(&msg, MAX_LINE)
        );
        process::exit(1);
    }));
}
