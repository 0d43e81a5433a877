//! A researcher's own plant, registered as a plant kind and flown by the paper's SMPC on Case 1 —
//! the way a user extends hsv with a vehicle model without touching its crates
//! (`docs/extending.md`, "A plant").
//!
//! The plant is the FAHV of `hsv-dynamics` (spec `fahv-model.md` §3) behind a first-order elevator
//! actuator: the controller commands δe, the vehicle feels δe_act,
//!
//!   δe_act' = (δe − δe_act)/τ,
//!
//! a twelfth state after the FAHV's eleven ([`LaggedFahv`]). The fuel ratio φ acts without lag.
//! The controllers still measure the five rigid-body states only and know nothing of the lag: to
//! them it is one more part of the lumped disturbance (spec §4).
//!
//! In a scenario: `[plant] kind = "fahv-actuator-lag"`, `tau-s = 0.05` (the actuator starts at the
//! trim elevator).
//!
//! Run: `cargo run --release -p hsv-example-custom-plant` (the Case 1 table below);
//! `tests/example.rs` flies it and checks its numbers. Case 1, 600 s, the SMPC with the gains
//! tuned on the lag-free FAHV (`docs/tuning.md`), largest lag |δe − δe_act| after the first 10 s,
//! spectral radius of the linearised closed loop at the start trim (`hsv closed-loop`):
//!
//! | plant         | RMSE e_V \[ft/s\] | RMSE e_h \[ft\] | lag     | radius   | ended               |
//! |---------------|-------------------|-----------------|---------|----------|---------------------|
//! | FAHV, no lag  | 0.000494        | 0.108940      | –       | 0.999914 | completed           |
//! | τ = 0.02 s    | 0.000742        | 0.108935      | 0.0012° | 0.999914 | completed           |
//! | τ = 0.05 s    | 0.001788        | 0.108916      | 0.0031° | 0.999914 | completed           |
//! | τ = 0.07 s    | 0.053427        | 0.120717      | 11.25°  | 0.999953 | completed, δe saturated 3 % |
//! | τ = 0.1 s     | 0.655601        | 12.714923     | –       | 1.002235 | α envelope, t = 4.3 s |
//!
//! The pitch loop's horizon is T_q = 0.08 s: an actuator as slow as that makes a lightly damped
//! pair (τ = 0.07 s, a limit cycle through the δe limits) and then an unstable one (τ = 0.1 s),
//! which the closed-loop linearisation predicts.

use std::path::Path;

use anyhow::Context;

use hsv_core::{Command, ControlModel, FlightPlant, Plant, RigidState};
use hsv_dynamics::{FahvPlant, FahvState, NominalModelRef, idx, rigid};
use hsv_scenario::settings::parse_scenario_with;
use hsv_scenario::{
    BuildError, Checks, PlantContext, PlantKind, Registry, RunOutput, ScenarioContext, Settings,
};
use serde::Deserialize;

/// Index of δe_act \[rad\] in the [`LaggedFahv`] state (after the FAHV's [`idx`] states).
pub const DELTA_E_ACT: usize = 11;

/// The state: the FAHV's eleven ([`idx`]) and δe_act \[rad\].
pub type LaggedState = [f64; 12];

/// The FAHV with a first-order elevator actuator (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct LaggedFahv {
    /// The FAHV it wraps (vehicle and scheduled perturbations).
    pub fahv: FahvPlant,
    /// Actuator time constant τ \[s\].
    pub tau: f64,
}

impl LaggedFahv {
    /// The FAHV part of a state.
    pub fn fahv_state(x: &LaggedState) -> FahvState {
        std::array::from_fn(|i| x[i])
    }
    /// A state from the FAHV's and the actuator position \[rad\].
    pub fn state(x: &FahvState, delta_e_act: f64) -> LaggedState {
        std::array::from_fn(|i| if i < DELTA_E_ACT { x[i] } else { delta_e_act })
    }
    /// What the vehicle feels: φ as commanded, the elevator where the actuator is.
    pub fn actual(x: &LaggedState, u: &Command) -> Command {
        Command {
            phi: u.phi,
            delta_e: x[DELTA_E_ACT],
        }
    }
}

impl Plant for LaggedFahv {
    type State = LaggedState;
    type Input = Command;
    fn derivative(&self, t: f64, x: &LaggedState, u: &Command) -> LaggedState {
        let dx = self
            .fahv
            .derivative(t, &Self::fahv_state(x), &Self::actual(x, u));
        let lag = (u.delta_e - x[DELTA_E_ACT]) / self.tau;
        Self::state(&dx, lag)
    }
}

impl FlightPlant for LaggedFahv {
    fn state_names(&self) -> Vec<String> {
        let mut names = self.fahv.state_names();
        names.push("delta_e_act".into());
        names
    }
    #[inline]
    fn rigid(&self, x: &LaggedState) -> RigidState {
        rigid(&Self::fahv_state(x))
    }
    /// The lumped disturbances as the controller's observers meet them: the truth rates (the FAHV's,
    /// at the actuator's δe_act) minus the nominal model's at the *applied command* u — the input
    /// the controller knows. Delegating to [`FahvPlant::lumped_disturbances`] at δe_act instead
    /// would compare truth and model at the same elevator and leave out the lag's own part,
    /// g_q·(δe_act − δe) in D_q (and the drag of δe_act − δe in D_V), which is exactly what an
    /// observer has to estimate on this plant.
    fn lumped_disturbances(
        &self,
        t: f64,
        x: &LaggedState,
        u: &Command,
        delta_e_ref: f64,
    ) -> Option<[f64; 4]> {
        let xf = Self::fahv_state(x);
        let dx = self.fahv.derivative(t, &xf, &Self::actual(x, u));
        let (r, m) = (rigid(&xf), NominalModelRef(&self.fahv.vehicle));
        Some([
            dx[idx::V] - m.velocity(&r, u.delta_e).eval(u.phi),
            dx[idx::GAMMA] - m.flight_path(&r, delta_e_ref).eval(r.alpha),
            dx[idx::ALPHA] - m.angle_of_attack(&r, delta_e_ref).eval(r.q),
            dx[idx::Q] - m.pitch(&r, u.phi).eval(u.delta_e),
        ])
    }
}

/// `[plant]` of `kind = "fahv-actuator-lag"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct LagFile {
    /// Actuator time constant τ \[s\] (default 0.05), from 2·`run.dt-s` (where RK4's one-step
    /// factor of the lag is within 0.04 % of e^(−dt/τ)) to 10 s.
    #[serde(default = "default_tau")]
    pub tau_s: f64,
}

fn default_tau() -> f64 {
    0.05
}

/// The lagged FAHV as a plant kind: its parameter is τ \[s\].
pub struct LagKind;

impl PlantKind for LagKind {
    type File = LagFile;
    type Params = f64;
    type Plant = LaggedFahv;
    fn validate(f: LagFile, ctx: &ScenarioContext<'_>, c: &mut Checks) -> Option<f64> {
        c.range("tau-s", f.tau_s, 2.0 * ctx.dt, 10.0, "s");
        Some(f.tau_s)
    }
    fn build(tau: &f64, ctx: &PlantContext) -> Result<(LaggedFahv, LaggedState), BuildError> {
        let plant = LaggedFahv {
            fahv: ctx.fahv.clone(),
            tau: *tau,
        };
        // at rest: the actuator at the trim elevator
        Ok((
            plant,
            LaggedFahv::state(&ctx.trim_state, ctx.trim_input.delta_e),
        ))
    }
}

/// hsv's kinds plus the lagged FAHV.
pub fn registry() -> Registry {
    hsv_scenario::builtin::registry().plant::<LagKind>("fahv-actuator-lag")
}

/// Loads a scenario with [`registry`] (no process-wide registry installed), `set` as `--set`.
pub fn load(path: &Path, set: &[String]) -> anyhow::Result<Settings> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    Ok(parse_scenario_with(&registry(), &text, path, set)?)
}

/// Flies a scenario (trace in memory).
pub fn fly(path: &Path, set: &[String]) -> anyhow::Result<RunOutput> {
    Ok(hsv_scenario::run(&load(path, set)?)?)
}

/// The largest |δe − δe_act| \[rad\] of a run's trace from time `from_s` \[s\] on (`None`: no
/// actuator column, or the run ended before `from_s`).
pub fn max_lag(out: &RunOutput, from_s: f64) -> Option<f64> {
    let (t, act, cmd) = (
        out.column("t")?,
        out.column("delta_e_act")?,
        out.column("delta_e")?,
    );
    let lag = (0..t.len()).filter(|&k| t[k] >= from_s);
    lag.map(|k| (act[k] - cmd[k]).abs()).reduce(f64::max)
}
