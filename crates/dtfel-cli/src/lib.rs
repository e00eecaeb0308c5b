//! The `dtfel` command-line tool: analysis, simulation and reproduction of
//! discrete-time feedback error learning (see the workspace README).
//!
//! Exit status: 0 on success, 2 for bad usage, configuration or input (one
//! line on stderr naming the field or argument), 1 for I/O or internal failure.
//!
//! A library only so that the binary (`src/main.rs`, which calls [`main`]) and
//! the unit tests (`tests/all/internals`, through `test_support`) share one
//! compilation: a bin crate's unit-test harness would compile all of it again.

mod cli;
mod cmd;
mod exit;
mod figures;
mod limits;
mod output;
mod parse;
mod progress;
mod scenario_file;
#[doc(hidden)]
pub mod test_support;

use clap::Parser;

/// The `dtfel` binary: parses the command line, runs the command, exits.
pub fn main() {
    exit::install_panic_hook();
    output::install_signal_handlers();
    let cli = match cli::Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => exit::clap_error(e),
    };
    let result = match cli.command {
        cli::Command::Spr(args) => cmd::spr::run(&args),
        cli::Command::Gains(args) => cmd::gains::run(&args),
        cli::Command::Simulate(args) => cmd::simulate::run_cmd(&args),
        cli::Command::Reproduce(args) => cmd::reproduce::run_cmd(&args),
        cli::Command::Sweep(args) => cmd::sweep::run_cmd(&args),
        cli::Command::Design(args) => cmd::design::run_cmd(&args),
        cli::Command::Study(args) => cmd::study::run_cmd(&args),
        cli::Command::Merge(args) => cmd::merge::run_cmd(&args),
    };
    if let Err(e) = result {
        exit::fail(e);
    }
}
