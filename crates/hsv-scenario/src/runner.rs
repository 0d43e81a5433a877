//! A scenario's closed loop: the pieces of a [`Settings`] as engine parts ([`plant`],
//! [`build_controller`], [`reference`], [`config`], [`noise`], [`initial_state`]), assembled into
//! an `hsv_sim::Simulation` by [`simulation`], and run by [`run`] (trace in memory) or
//! [`run_recorded`] (any recorder, e.g. the streaming CSV writer of [`crate::output`]).
//!
//! The loop itself — control, saturate, hold, integrate, record, terminate — is the engine's
//! (`hsv_sim::Simulation::step`); this module only builds its parts from validated settings.
//! A user who replaces one part (a controller of their own, say) takes the others from here
//! ([`run_with`]).

use std::time::Instant;

use hsv_baselines::{BaselineError, PpcBsc, Tsmc};
use hsv_core::{
    BoxedChannelObserver, BoxedFahvController, Command, Controller, FlightController, FlightPlant,
    Measurement, Reference, RigidState,
};

use hsv_core::{ElevatorReference, InputLimits};
use hsv_dynamics::{FahvPlant, FahvState, NominalModel, idx};
use hsv_sim::{
    MeasurementNoise, MemoryTrace, Metrics, Outcome, Recorder, ReferenceFilter, SimConfig,
    Simulation,
};
use hsv_smpc::{SmpcController, SmpcError};

use crate::settings::{ControllerChoice, Settings};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

pub use hsv_sim::{NOISE_SEED_SALT, Termination};

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// Trace column names (`hsv_sim::trace_columns`; empty when no trace was kept).
    pub columns: Vec<String>,
    /// Trace rows, `columns.len()` values each, row-major (empty when no trace was kept).
    pub trace: Vec<f64>,
    /// Metrics.
    pub metrics: Metrics,
    /// How it ended.
    pub termination: Termination,
    /// Names of the plant's states.
    pub state_names: Vec<String>,
    /// Last finite state of the plant, in `state_names` order.
    pub final_state: Vec<f64>,
    /// Its rigid-body part.
    pub final_rigid: RigidState,
    /// Time of the last finite state \[s\].
    pub final_time: f64,
    /// Last applied input.
    pub final_input: Command,
    /// Plant steps taken.
    pub steps: usize,
    /// The controller that flew (its [`Controller::name`]).
    pub controller: String,
    /// Wall-clock time of the loop \[s\].
    pub wall_time_s: f64,
}

impl RunOutput {
    /// Number of trace rows.
    pub fn rows(&self) -> usize {
        self.trace.len() / self.columns.len().max(1)
    }
    /// The values of the named trace column (`None`: no such column).
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.columns.iter().position(|c| c == name)?;
        Some(
            self.trace
                .chunks_exact(self.columns.len())
                .map(|r| r[i])
                .collect(),
        )
    }

    /// The record of an engine outcome of plant `plant`.
    pub fn from_outcome<P: FlightPlant>(
        plant: &P,
        outcome: Outcome<P::State>,
        controller: String,
        trace: MemoryTrace,
        wall_time_s: f64,
    ) -> Self {
        use hsv_core::StateVector;
        RunOutput {
            columns: trace.columns,
            trace: trace.data,
            metrics: outcome.metrics,
            termination: outcome.termination,
            state_names: plant.state_names(),
            final_state: outcome.final_state.as_slice().to_vec(),
            final_rigid: plant.rigid(&outcome.final_state),
            final_time: outcome.final_time,
            final_input: outcome.final_input,
            steps: outcome.steps,
            controller,
            wall_time_s,
        }
    }
}

/// The names of the FAHV trace columns, in order (see `docs/outputs.md`).
pub fn trace_columns() -> Vec<String> {
    let names: Vec<String> = idx::NAMES.iter().map(|s| s.to_string()).collect();
    hsv_sim::trace_columns(&names, true)
}

/// Trim input plus scripted elevator pulses.
struct OpenLoop {
    trim: Command,
    steps: Vec<(f64, f64, f64)>,
}

impl Controller for OpenLoop {
    type Reference = Reference;
    type Measurement = Measurement;
    type Command = Command;
    fn name(&self) -> String {
        "open-loop".into()
    }
    fn control(&mut self, _dt: f64, _r: &Reference, y: &Measurement) -> Command {
        let extra: f64 = self
            .steps
            .iter()
            .filter(|(a, b, _)| y.t >= *a && y.t <= *b)
            .map(|s| s.2)
            .sum();
        Command {
            phi: self.trim.phi,
            delta_e: self.trim.delta_e + extra,
        }
    }
}

/// Why a controller could not be built from validated settings.
#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    /// SMPC parameters.
    #[error(transparent)]
    Smpc(#[from] SmpcError),
    /// Observer parameters.
    #[error(transparent)]
    Observer(#[from] hsv_observers::ObserverError),
    /// TSMC or PPC-BSC parameters.
    #[error(transparent)]
    Baseline(#[from] BaselineError),
}

/// δe⁻ of f_γ: the trim elevator, fixed or as the start of a low-pass of time constant `tau` [s].
fn elevator_reference(s: &Settings, tau: Option<f64>) -> ElevatorReference {
    match tau {
        None => ElevatorReference::Fixed(s.trim.delta_e),
        Some(tau) => ElevatorReference::LowPass {
            tau,
            value: s.trim.delta_e,
        },
    }
}

/// The scenario's input limits as the control laws see them.
fn input_limits(s: &Settings) -> InputLimits {
    s.limits
}

/// The observers of V, γ, α, q, drawing their random weights in that order from one generator
/// seeded with the scenario's seed (design invariant: one random source).
pub fn build_observers(s: &Settings) -> Result<[BoxedChannelObserver; 4], BuildError> {
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let [a, b, c, d] = &s.observers;
    Ok([
        a.build(&mut rng)?,
        b.build(&mut rng)?,
        c.build(&mut rng)?,
        d.build(&mut rng)?,
    ])
}

/// Builds the controller a scenario names.
pub fn build_controller(s: &Settings) -> Result<BoxedFahvController, BuildError> {
    Ok(match &s.controller {
        ControllerChoice::Smpc {
            params,
            elevator_low_pass_tau,
        } => {
            let observers = build_observers(s)?;
            Box::new(SmpcController::new(
                NominalModel::new(s.vehicle.clone()),
                params,
                observers,
                elevator_reference(s, *elevator_low_pass_tau),
            )?)
        }
        ControllerChoice::Tsmc {
            params,
            elevator_low_pass_tau,
        } => Box::new(Tsmc::new(
            NominalModel::new(s.vehicle.clone()),
            params,
            elevator_reference(s, *elevator_low_pass_tau),
            input_limits(s),
        )?),
        ControllerChoice::PpcBsc {
            params,
            elevator_low_pass_tau,
        } => Box::new(PpcBsc::new(
            NominalModel::new(s.vehicle.clone()),
            params,
            elevator_reference(s, *elevator_low_pass_tau),
            input_limits(s),
        )?),
        ControllerChoice::OpenLoop { elevator_steps } => Box::new(OpenLoop {
            trim: s.trim.input(),
            steps: elevator_steps.clone(),
        }),
    })
}

/// The initial state: trim plus offsets.
pub fn initial_state(s: &Settings) -> FahvState {
    let mut x = s.trim.state();
    x[idx::V] += s.offsets.v;
    x[idx::H] += s.offsets.h;
    x[idx::ALPHA] += s.offsets.alpha;
    x[idx::GAMMA] += s.offsets.gamma;
    x
}

/// The truth plant of a scenario: its vehicle with the scheduled perturbations (Cases 2, 3).
pub fn plant(s: &Settings) -> FahvPlant {
    FahvPlant {
        vehicle: s.vehicle.clone(),
        perturbations: s.perturbations.clone(),
    }
}

/// The reference filter of spec §6.1 from the initial state toward the commands.
pub fn reference(s: &Settings) -> ReferenceFilter {
    let x = initial_state(s);
    ReferenceFilter::new(
        s.reference.omega,
        s.reference.zeta,
        x[idx::V],
        x[idx::H],
        s.reference.v_command,
        s.reference.h_command,
    )
}

/// The engine settings of a scenario.
pub fn config(s: &Settings) -> SimConfig {
    SimConfig {
        dt: s.dt,
        control_every: s.control_every,
        record_every: s.record_every,
        steps: (s.t_final / s.dt).round() as usize,
        limits: s.limits,
        envelope: s.envelope,
        delta_e_ref: s.trim.delta_e,
        metrics_window: s.perturbed_window(),
        t0: 0.0,
    }
}

/// The measurement noise of a scenario (`None` without a `[noise]` section).
pub fn noise(s: &Settings) -> Option<MeasurementNoise> {
    MeasurementNoise::new(s.noise, s.seed)
}

/// The FAHV closed loop of a scenario with the given controller.
pub type FahvSimulation<C> = Simulation<FahvPlant, C, ReferenceFilter>;

/// The closed loop of a scenario with the given controller (a user's own, say): the scenario's
/// plant, reference, engine settings and noise around it, at the initial state with the trim input.
pub fn simulation_with<C: FlightController>(s: &Settings, controller: C) -> FahvSimulation<C> {
    Simulation::new(
        plant(s),
        controller,
        reference(s),
        initial_state(s),
        s.trim.input(),
        config(s),
    )
    .with_noise(noise(s))
}

/// The closed loop a scenario names.
pub fn simulation(s: &Settings) -> Result<FahvSimulation<BoxedFahvController>, BuildError> {
    Ok(simulation_with(s, build_controller(s)?))
}

/// Runs a scenario with the controller it names, the trace kept in memory.
pub fn run(s: &Settings) -> Result<RunOutput, BuildError> {
    let mut controller = build_controller(s)?;
    Ok(run_with(s, controller.as_mut()))
}

/// Runs a scenario with a given controller (a user's own, say), the trace kept in memory.
pub fn run_with(s: &Settings, controller: &mut FlightControllerDyn) -> RunOutput {
    let mut sim = simulation_with(s, controller);
    let mut trace = MemoryTrace::new(sim.columns(), (sim.config().steps / s.record_every) + 2);
    let (outcome, wall) = run_timed(&mut sim, &mut trace);
    RunOutput::from_outcome(sim.plant(), outcome, sim.controller().name(), trace, wall)
}

/// A controller as [`run_with`] takes it, unsized.
pub type FlightControllerDyn =
    dyn Controller<Reference = Reference, Measurement = Measurement, Command = Command>;

/// Runs a closed loop to its end with `recorder`; returns the outcome and the wall time \[s\].
pub fn run_timed<P: FlightPlant, C: FlightController, R: hsv_sim::ReferenceGenerator>(
    sim: &mut Simulation<P, C, R>,
    recorder: &mut impl Recorder<P::State>,
) -> (Outcome<P::State>, f64) {
    let start = Instant::now();
    let outcome = sim.run(recorder);
    (outcome, start.elapsed().as_secs_f64())
}
