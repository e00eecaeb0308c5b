//! Command-line arguments (clap derive). The interface is documented in the
//! README and docs/scenario-format.md; scripts depend on it.

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;

/// Discrete-time feedback error learning: exact analysis, simulation, reproduction.
#[derive(Debug, Parser)]
#[command(name = "dtfel", version, about, long_about = None, after_help = crate::limits::help_text())]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Exact PR/SPR test of H(z) = num/den, with a KYP certificate.
    Spr(SprArgs),
    /// Analyse one gain vector, or classify a (Kp, Kd) grid into regions.
    Gains(GainsArgs),
    /// Simulate a scenario file: trace, summary and plot.
    Simulate(SimulateArgs),
    /// Reproduce the paper's figures and compute its errata (report.md, report.html).
    Reproduce(ReproduceArgs),
    /// Simulate a scenario at every point of a (Kp, Kd) grid of its two gains (of one channel: --channel).
    Sweep(SweepArgs),
    /// Design gains that satisfy a requirement with the largest margin.
    Design(DesignArgs),
    /// Simulate a scenario over a grid or random samples of any of its numeric fields.
    Study(StudyArgs),
    /// Join the shard folders of a sweep or study into what one unsharded run writes.
    Merge(MergeArgs),
}

/// `dtfel study`.
#[derive(Debug, Args)]
#[command(after_help = OUTCOME_RULES)]
pub struct StudyArgs {
    /// The scenario file.
    pub scenario: PathBuf,
    /// A field and its values: FIELD=LO:HI:N (grid), FIELD~U(LO,HI) or FIELD~N(MU,SD) (random).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "FIELD=LO:HI:N",
        required = true
    )]
    pub vary: Vec<String>,
    /// Number of random samples (random fields only).
    #[arg(long, value_name = "N")]
    pub samples: Option<u64>,
    /// Seed of the random samples.
    #[arg(long, value_name = "S", default_value_t = 0)]
    pub seed: u64,
    /// The flags shared with `dtfel sweep`.
    #[command(flatten)]
    pub run: BatchArgs,
}

/// The flags `dtfel sweep` and `dtfel study` share: the outcome tolerance,
/// the shard, the threads and where the files go.
#[derive(Debug, Args)]
pub struct BatchArgs {
    /// A run has converged when the RMS error over its last quarter is at most
    /// this times the RMS of the reference there (and is not growing).
    #[arg(
        long,
        default_value_t = 1e-2,
        value_name = "X",
        allow_hyphen_values = true
    )]
    pub tol: f64,
    /// Compute only the points whose index is I mod N (a shard folder for `dtfel merge`).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Worker threads (default: all cores; at most 4 x the cores).
    #[arg(long, value_name = "N")]
    pub threads: Option<usize>,
    /// Allow more than 4 threads per core.
    #[arg(long)]
    pub threads_unchecked: bool,
    /// Output folder (default: a new folder under the current directory).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into an existing folder that is not empty, replacing its files of the same names.
    #[arg(long)]
    pub force: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `dtfel merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard folders (any order; every shard of one run exactly once).
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into an existing folder that is not empty, replacing its files of the same names.
    #[arg(long)]
    pub force: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `dtfel design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// Number of error taps m (1..8).
    #[arg(long, value_name = "1..8")]
    pub taps: usize,
    /// Feedthrough d: "paper", "spr" (d* + 0.1) or a number.
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "spr",
        value_name = "paper|spr|X"
    )]
    pub d: String,
    /// What the gains must satisfy.
    #[arg(long, default_value = "spr", value_name = "schur|pr|spr")]
    pub require: String,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// The text of [`OUTCOME_RULES`] as a literal (for `concat!`).
macro_rules! outcome_rules {
    () => {
        "\
Outcomes (K steps, w = floor(K/4); tail = RMS of e = y - x_d over the last w steps,
prev = RMS over the w steps before; r = RMS of x_d over the last w steps, 1 if zero):
  diverged   |y| passed the divergence limit or a value became non-finite (step given)
  undefined  the scenario is undefined at these gains (d = paper, A + I singular), or K < 8
  converged  tail <= TOL * r (TOL = 0.01 unless --tol) and not growing
  bounded    tail <= 10 * r and not growing
  growing    neither: tail > 1.2 * prev (and > 1e-12 * r), or tail > 10 * r;
             growth rate ln(tail/prev)/w per step reported
Growth slower than ln(1.2)/w per step is not resolved by a run of K steps: run longer.
See docs/scenario-format.md, \"Outcomes\"."
    };
}

/// The outcome rules, as `simulate --help` and `sweep --help` print them
/// (the same words as the library's `dtfel::sim::outcome` and
/// docs/scenario-format.md).
pub const OUTCOME_RULES: &str = outcome_rules!();

/// `sweep --help`'s notes: the outcome rules and what a sweep of several channels does.
pub const SWEEP_HELP: &str = concat!(
    outcome_rules!(),
    "

Channels: on a scenario with p >= 2 channels (a normal-form plant with order a
list, or a discrete or continuous plant), --channel I sweeps channel I's gains
[K1, K2] = [Kp, Kd] with the other channels as the file gives them; a point's
outcome is the worst of its channels' (converged < bounded < growing <
undefined < diverged), its rms_tail and growth_rate that channel's. A
normal-form channel's exact regions are drawn with its own d; a discrete or
continuous plant gets none (its errors are measured outputs, not the normal
form's error model), and summary.json leaves out the two counts against the
PR region."
);

/// `dtfel sweep`.
#[derive(Debug, Args)]
#[command(after_help = SWEEP_HELP)]
pub struct SweepArgs {
    /// The scenario file (two error taps; per channel with --channel).
    pub scenario: PathBuf,
    /// Grid over Kp = K1: LO:HI:N.
    #[arg(long, allow_hyphen_values = true, value_name = "LO:HI:N")]
    pub kp: String,
    /// Grid over Kd = K2: LO:HI:N.
    #[arg(long, allow_hyphen_values = true, value_name = "LO:HI:N")]
    pub kd: String,
    /// Sweep the gains of channel I (1..p, as in y_I) of a scenario with p >= 2
    /// channels: controller.gains[I-1] = [Kp, Kd], the other channels as the file
    /// gives them; needed there, refused on a one-channel scenario.
    #[arg(long, value_name = "I")]
    pub channel: Option<usize>,
    /// Allow a grid of more points than the limit (see docs/limits.md).
    #[arg(long)]
    pub points_unchecked: bool,
    /// The flags shared with `dtfel study`.
    #[command(flatten)]
    pub run: BatchArgs,
}

/// `dtfel reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Output folder (default: a new folder `dtfel-out-reproduce` under the current directory).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into an existing folder that is not empty, replacing its files of the same names.
    #[arg(long)]
    pub force: bool,
}

/// `dtfel simulate`.
#[derive(Debug, Args)]
#[command(after_help = OUTCOME_RULES)]
pub struct SimulateArgs {
    /// The scenario file (TOML; see scenarios/).
    pub scenario: PathBuf,
    /// Output folder (default: a new folder under the current directory, named after the scenario).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into an existing folder that is not empty, replacing its files of the same names.
    #[arg(long)]
    pub force: bool,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `dtfel spr`.
#[derive(Debug, Args)]
pub struct SprArgs {
    /// Numerator coefficients, descending powers of z (spaces or commas): "B0 B1 ..";
    /// at most 200, finite.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "COEFFS",
        required_unless_present = "batch"
    )]
    pub num: Option<String>,
    /// Denominator coefficients, descending powers of z: "A0 A1 .."; at most 200, finite.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "COEFFS",
        required_unless_present = "batch"
    )]
    pub den: Option<String>,
    /// Print one JSON object instead of a table.
    #[arg(long, conflicts_with = "batch")]
    pub json: bool,
    /// Analyse many systems in one process: FILE (or - for stdin) holds one
    /// JSON object {"num": [..], "den": [..]} a line; one JSON object a line
    /// is written (to --batch-out, default - for stdout) in the same order,
    /// as `--json` prints it plus "line"; a bad line gives
    /// {"line": N, "error": ".."} in its place (exit 0; stderr counts them).
    /// At most 1000000 lines of at most 65536 bytes.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["num", "den"])]
    pub batch: Option<String>,
    /// Where the batch's results go: a file (written whole or not at all) or - (stdout).
    #[arg(long, value_name = "FILE", requires = "batch", default_value = "-")]
    pub batch_out: String,
}

/// `dtfel gains`.
#[derive(Debug, Args)]
pub struct GainsArgs {
    /// One gain vector "K1 .. Km" (K1 multiplies the oldest error sample); at most 200 gains.
    #[arg(long, allow_hyphen_values = true, value_name = "GAINS", conflicts_with_all = ["kp", "kd"])]
    pub gains: Option<String>,
    /// Grid over Kp = K1: LO:HI:N (N points, ends included; N at most 100000;
    /// LO, HI within -1e300..1e300). At most 10^7 points in all (Kp x Kd)
    /// unless --points-unchecked.
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "LO:HI:N",
        requires = "kd"
    )]
    pub kp: Option<String>,
    /// Grid over Kd = K2: LO:HI:N (as --kp).
    #[arg(
        long,
        allow_hyphen_values = true,
        value_name = "LO:HI:N",
        requires = "kp"
    )]
    pub kd: Option<String>,
    /// Feedthrough d: "paper" (eq. 20), "spr" (d* + 0.1) or a number.
    #[arg(
        long,
        allow_hyphen_values = true,
        default_value = "paper",
        value_name = "paper|spr|X"
    )]
    pub d: String,
    /// Output folder for the grid (default: a new folder under the current directory).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write into an existing folder that is not empty, replacing its files of the same names.
    #[arg(long)]
    pub force: bool,
    /// Allow a grid of more than 10^7 points (see docs/limits.md).
    #[arg(long)]
    pub points_unchecked: bool,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
}
