//! Simulation (SPEC §3, §6): scenarios, runs, traces, the Lyapunov monitor.

pub mod csv_ref;
pub mod laws;
mod run;
pub mod scenario;
pub mod signal;
pub mod spec;
mod spec_toml;
pub mod sweep;

pub use run::{
    NoTrace, Outcome, OwnedRow, Run, RunInfo, Summary, TraceRow, TraceSink, VecTrace, run,
};
pub use scenario::{ControllerConfig, LawKind, Scenario};
pub use signal::{Disturbance, Reference};
pub use spec::ScenarioSpec;
pub use spec_toml::parse_toml_table;
pub use sweep::{PointOutcome, SweepCounts, SweepMap, SweepPoint, sweep};
