//! Fair automatic tuning and parameter studies of hsv scenarios.
//!
//! "Fair" means: every controller and every method is judged by the **same cost** ([`cost`]), with
//! the **same fixed budget** of N evaluations of the **same search** from a seeded generator — a
//! Latin hypercube or random list drawn up front ([`sample`]), or CMA-ES generation by generation
//! ([`cmaes`]) — so a study is reproducible bit for bit from (scenario, `--set` overrides, search
//! box, method, N, seed) and independent of the number of threads (`jobs`). Every evaluation goes
//! through one executor ([`search`]: a [`Search`] over a [`Problem`], an [`Observer`], a
//! [`Termination`]), whose **exact pruning** stops a flight only once a lower bound of its J shows
//! it cannot be selected ([`CostWeights::lower_bound`], [`flight`]): the selection is the one of
//! the unpruned search (docs/tuning.md §11).
//!
//! # The cost
//!
//! ```text
//! J = rmse_e_V / e_V,ref + rmse_e_h / e_h,ref + w_sat · (sat_φ + sat_δe)
//!     + w_δ · RMS(δė) / δė_ref + w_φ · RMS(φ̇) / φ̇_ref
//! ```
//!
//! with e_V,ref = 0.0048 ft/s and e_h,ref = 0.5751 ft (the paper's Table 4 SMPC figures for Case 1,
//! used only as normalisers), w_sat = 10, sat_* the fraction of control steps with that input
//! clipped, and the input-smoothness terms with δė_ref = 0.72 deg/s, φ̇_ref = 0.097 1/s (the tuned
//! SMPC's Case 1 RMS input rates) and w_δ = w_φ = 0.1. That is the `smooth` form ([`CostKind`], the
//! default); the `tracking` form, the first tuning's cost, has w_δ = w_φ = 0 (`--cost tracking`). A run that does not complete, a candidate the scenario validation rejects and a run with
//! a non-finite metric cost J = 1e6 + 1e6·(1 − t_end/t_final): above every completed run, and lower
//! the longer the run survived. The constants are the fields of [`CostWeights`].
//!
//! # Pieces
//!
//! - [`ParamSpec`] (`KEY=lo:hi[:log]`): a dimension of a search box; [`GridSpec`] (`KEY=a:b:n`): an
//!   axis of a sweep. Keys are dotted scenario keys as `--set` takes them (`controller.smpc.h.t-s`).
//! - [`tune()`] / [`tune_with`] (every candidate flown whole) / [`tune_controlled`] (pruning, a
//!   stop flag) → [`TuneRecord`] (every candidate, its metrics, cost and termination, and the best); [`write_tuned_scenario`] writes the tuned scenario file and the `.search.csv`.
//!   [`TuneRecord::edges`] lists the best values within 2 % of a box edge; [`tune_widening`]
//!   (`hsv tune --widen`) widens those edges and searches again until none is left or a limit stops it.
//! - [`sweep()`] / [`sweep_with`] → [`SweepRecord`] on a one- or two-axis grid, [`SweepRecord::to_csv`].
//! - [`TuneArgs`] / [`tune_cmd`], [`SweepArgs`] / [`sweep_cmd`]: the `hsv tune` and `hsv sweep`
//!   subcommands.
//!
//! Gains of this vehicle have a narrow stable region (spec `fahv-model.md` §7: the h and γ loops
//! must stay slow); most of a wide box diverges, which is why failed candidates are cheap to
//! evaluate (they stop at the envelope) and ranked by how long they survived.
//!
//! Architecture: this crate sits above `hsv-scenario` and, like it, may use files and threads
//! (a local rayon pool per study, never the global one).

pub mod cli;
pub mod cmaes;
pub mod compare;
pub mod cost;
pub mod error;
pub mod feasibility;
pub mod flight;
pub mod procedure;
pub mod sample;
pub mod search;
pub mod space;
pub mod stats;
pub mod study;
pub mod sweep;
pub mod tune;
mod write;

pub use cli::{SweepArgs, TuneArgs, sweep_cmd, sweep_to_csv, tune_cmd, tune_cmd_with};
pub use cost::{Cost, CostKind, CostWeights, MetricsSummary, Outcome, Progress, Verdict};
pub use error::TuneError;
pub use sample::{SearchMethod, candidates, sample_unit};
pub use search::{ExecOptions, Execution, Observer, Problem, Search, Termination, execute};
pub use space::{Dim, GridSpec, ParamSpec};
pub use study::{Evaluation, PRUNED};
pub use sweep::{SweepOptions, SweepRecord, grid_points, sweep, sweep_with};
pub use tune::{
    Control, EDGE_FRACTION, Edge, MAX_WIDENINGS, Side, TuneOptions, TuneRecord, TunedFiles,
    Widening, edge_report, edges, round_csv_path, search_csv_path, tune, tune_controlled,
    tune_observed, tune_widening, tune_widening_controlled, tune_with, write_round_records,
    write_tuned_scenario,
};
