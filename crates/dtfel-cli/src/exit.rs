//! Exit statuses and error reporting: one line on stderr, never a panic message.

use std::process;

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
    let msg = format!("{e:#}").replace('\n', " ");
    eprintln!("dtfel: error: {msg}");
    process::exit(code);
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
            eprintln!(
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
            eprintln!("dtfel: error: {line} (see 'dtfel --help')");
            process::exit(2);
        }
    }
}

/// A panic is a bug: report it on one line, exit 1.
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let msg = if let Some(s) = info.payload().downcast_ref::<&str>() {
            (*s).to_string()
        } else if let Some(s) = info.payload().downcast_ref::<String>() {
            s.clone()
        } else {
            "unknown".into()
        };
        let loc = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        eprintln!("dtfel: internal error: {msg}{loc} (please report this)");
        process::exit(1);
    }));
}
