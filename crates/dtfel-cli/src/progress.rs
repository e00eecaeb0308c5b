//! Progress bars on stderr, shown only when stderr is a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::cell::Cell;
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// A progress bar of `len` steps, hidden unless stderr is a terminal.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(len);
    pb.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb.set_message(what.to_string());
    pb
}

/// A progress bar that appears only once its task has run for `delay`
/// (short runs print nothing), and only on a terminal.
pub struct Delayed {
    pb: ProgressBar,
    start: Instant,
    delay: Duration,
    terminal: bool,
    shown: Cell<bool>,
}

impl Delayed {
    /// A bar of `len` steps labelled `what`, shown after `delay`.
    pub fn new(len: u64, what: &str, delay: Duration) -> Self {
        let terminal = std::io::stderr().is_terminal();
        let pb = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
        pb.set_style(
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        pb.set_message(what.to_string());
        Self {
            pb,
            start: Instant::now(),
            delay,
            terminal,
            shown: Cell::new(false),
        }
    }

    /// Moves the bar to `pos`.
    pub fn set_position(&self, pos: u64) {
        if !self.terminal {
            return;
        }
        if !self.shown.get() && self.start.elapsed() >= self.delay {
            self.pb.set_draw_target(ProgressDrawTarget::stderr());
            self.shown.set(true);
        }
        self.pb.set_position(pos);
    }

    /// Removes the bar from the terminal.
    pub fn finish_and_clear(&self) {
        self.pb.finish_and_clear();
    }
}
