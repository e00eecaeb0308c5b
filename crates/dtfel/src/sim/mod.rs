//! Simulation: scenarios, runs, traces, the Lyapunov monitor and the outcome
//! rules (docs/scenario-format.md, docs/theory.md).

pub mod channels;
pub mod csv_ref;
pub mod general;
pub mod laws;
pub mod outcome;
mod run;
pub mod scenario;
pub mod settings;
pub mod signal;
pub mod spec;
mod spec_toml;
pub mod sweep;

pub use channels::{ChannelRun, ChannelScenario, run_channels};
pub use general::{
    GeneralRow, GeneralRun, GeneralScenario, GeneralSink, GeneralSummary, GeneralSummaryOnly,
    GeneralVecTrace, NoGeneralTrace, TailStatistics, run_general,
};
pub use outcome::{Assessment, Behaviour, ErrorWindows, OutcomeRules, assess};
pub use run::{
    NoTrace, Outcome, OwnedRow, Run, RunInfo, Summary, SummaryOnly, TraceRow, TraceSink, VecTrace,
    run,
};
#[doc(hidden)]
pub use run::{run_interpreted, specialised};
pub use scenario::{ControllerConfig, LawKind, Scenario};
pub use signal::{Disturbance, Reference};
pub use spec::ScenarioSpec;
pub use spec_toml::{
    ScenarioFamily, parse_toml_table, plant_kind_of, plant_kind_of_table, scenario_family,
    scenario_family_of_table,
};
pub use sweep::{PointOutcome, SweepCounts, SweepMap, SweepPoint, sweep};
