//! Scenario files → validated settings → a run → metrics and outputs.
//!
//! Architecture invariant: this crate (and those above it) is the only one that knows files, serde,
//! TOML, wall-clock time and threads. Everything below it is pure computation.

pub mod baselines;
pub mod closed_loop;
pub mod error;
pub mod file;
pub mod metrics;
pub mod output;
pub mod parse;
pub mod runner;
pub mod settings;
pub mod vehicle;

pub use error::{LoadError, Problem};
pub use metrics::Metrics;
pub use runner::{
    RunOutput, Termination, build_controller, initial_state, run, run_with, simulation,
    simulation_with, trace_columns,
};
pub use settings::{Settings, load_scenario, parse_scenario};
pub use vehicle::{load_vehicle, parse_vehicle};

/// The workspace root (for tests and tools that find `vehicles/` and `scenarios/`).
pub fn workspace_root() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .unwrap_or_else(|_| std::path::PathBuf::from("."))
}
