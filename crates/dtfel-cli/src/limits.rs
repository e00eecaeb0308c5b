//! The limits the command line enforces, each with its reason: one table,
//! printed by `dtfel --help` and kept in `docs/limits.md` (a test checks
//! that the two agree).

use crate::exit::usage;
use anyhow::Result;

/// Most points a `gains` grid may have without `--points-unchecked`.
pub const MAX_GRID_POINTS: u64 = 10_000_000;

/// Most points a `sweep` may have without `--points-unchecked` (each point
/// is a whole simulation).
pub const MAX_SWEEP_POINTS: u64 = 4_000_000;

/// Worker threads per core allowed without `--threads-unchecked`.
pub const THREADS_PER_CORE: usize = 4;

// The input-file limits (scenario 16 MiB, CSV 256 MiB) live with the reading
// they bound, in dtfel-files (shared with the Python package).

/// One row of the limits table: what is limited, the limit, why, and what lifts it.
pub struct Limit {
    /// What is limited.
    pub what: &'static str,
    /// The limit.
    pub limit: &'static str,
    /// Why.
    pub reason: &'static str,
    /// The flag that lifts it, if any.
    pub lifted_by: &'static str,
}

/// The table (`docs/limits.md` holds the same rows).
pub const TABLE: &[Limit] = &[
    Limit {
        what: "gains grid points (Kp x Kd)",
        limit: "10^7",
        reason: "each axis alone is capped; 10^8 points take minutes, gigabytes of memory and a CSV of gigabytes",
        lifted_by: "--points-unchecked",
    },
    Limit {
        what: "sweep grid points",
        limit: "4 x 10^6",
        reason: "every point is a full simulation",
        lifted_by: "--points-unchecked",
    },
    Limit {
        what: "--threads",
        limit: "4 x the cores",
        reason: "more threads than that only add overhead (200000 threads ran for minutes)",
        lifted_by: "--threads-unchecked",
    },
    Limit {
        what: "trace.csv size",
        limit: "the free space where it is written",
        reason: "refused before the run when steps / output.every rows of the widest row would not fit; above 1 GB the bound is printed",
        lifted_by: "",
    },
    Limit {
        what: "scenario file",
        limit: "16 MiB, a regular file",
        reason: "a device (/dev/zero) would be read until memory runs out, a FIFO would block forever",
        lifted_by: "",
    },
    Limit {
        what: "CSV reference file",
        limit: "256 MiB, a regular file",
        reason: "as for the scenario file",
        lifted_by: "",
    },
    Limit {
        what: "coefficient and gain lists",
        limit: "200 values",
        reason: "higher degrees take minutes to analyse",
        lifted_by: "",
    },
    Limit {
        what: "design --taps",
        limit: "1..8",
        reason: "the search grows exponentially with the taps",
        lifted_by: "",
    },
    Limit {
        what: "user text echoed in messages",
        limit: "200 characters, then an ellipsis; control characters escaped",
        reason: "a message stays one readable line",
        lifted_by: "",
    },
    Limit {
        what: "scenario name in folder names and titles",
        limit: "64 characters in a folder name (letters, digits, . _ - only), 200 in a plot title",
        reason: "a file name has at most 255 bytes; rendering a 10^7-character title took 48 s",
        lifted_by: "",
    },
];

/// The table as text for `--help`.
pub fn help_text() -> String {
    let mut s = String::from("Limits (see docs/limits.md):\n");
    for l in TABLE {
        s.push_str(&format!("  {}: {}", l.what, l.limit));
        if !l.lifted_by.is_empty() {
            s.push_str(&format!(" (lifted by {})", l.lifted_by));
        }
        s.push_str(&format!("\n      {}\n", l.reason));
    }
    s
}

/// Refuses a grid of more than `max` points unless `unchecked`.
pub fn grid_points(nkp: usize, nkd: usize, max: u64, unchecked: bool) -> Result<()> {
    let points = nkp as u64 * nkd as u64;
    if points > max && !unchecked {
        return Err(usage(format!(
            "--kp/--kd: {nkp} x {nkd} = {points} points, more than {max}; give --points-unchecked to run it anyway"
        )));
    }
    Ok(())
}

/// The number of cores (1 when it cannot be told).
pub fn cores() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// Checks `--threads`: at least 1, at most [`THREADS_PER_CORE`] x the cores
/// unless `unchecked`; the default is the number of cores.
/// `--threads-unchecked` alone is refused: without `--threads` it would have
/// no effect (the default is within the limit).
pub fn threads(requested: Option<usize>, unchecked: bool) -> Result<usize> {
    let cores = cores();
    match requested {
        None if unchecked => Err(usage(
            "--threads-unchecked: only with --threads N (alone it has no effect: the default, one thread per core, is within the limit)",
        )),
        None => Ok(cores),
        Some(0) => Err(usage("--threads: must be at least 1")),
        Some(n) if n > THREADS_PER_CORE * cores && !unchecked => Err(usage(format!(
            "--threads: {n} is more than {THREADS_PER_CORE} x the {cores} cores; give --threads-unchecked to use them anyway"
        ))),
        Some(n) => Ok(n),
    }
}
