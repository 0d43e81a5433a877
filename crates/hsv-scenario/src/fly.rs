//! Flying a closed loop of any plant type to its end: the parts every loop of a scenario shares
//! ([`LoopParts`]), where the trace goes ([`Sink`]), and [`fly_plant`], the one generic function
//! a plant kind of the registry is flown by (static dispatch inside, `hsv_sim::Simulation`).

use std::path::Path;
use std::time::Instant;

use hsv_core::{BoxedFahvController, Command, FlightController, FlightPlant, Reference};
use hsv_sim::{
    MeasurementNoise, MemoryTrace, NoRecorder, Outcome, Recorder, ReferenceFilter,
    ReferenceGenerator, SimConfig, Simulation,
};

use crate::error::RunError;
use crate::record::{CsvTrace, RunOutput};

/// The parts of a scenario's loop other than the plant.
pub struct LoopParts {
    /// The controller.
    pub controller: BoxedFahvController,
    /// The reference generator.
    pub reference: ReferenceFilter,
    /// The input held before the first control step (the trim input).
    pub u0: Command,
    /// The engine settings.
    pub config: SimConfig,
    /// Measurement noise, if any.
    pub noise: Option<MeasurementNoise>,
}

/// Where a run's trace goes.
#[derive(Debug, Clone, Copy)]
pub enum Sink<'a> {
    /// Nowhere (the metrics are still computed): what tune, sweep and campaign flights use.
    None,
    /// Into [`RunOutput::trace`].
    Memory,
    /// Streamed to this CSV file (written under a temporary name, renamed when complete).
    Csv(&'a Path),
}

/// An operating point of the closed-loop linearisation (the state comes from the plant kind).
#[derive(Debug, Clone, Copy)]
pub struct PointAt {
    /// The reference held there.
    pub reference: Reference,
    /// Time at which the plant is taken \[s\].
    pub t: f64,
    /// Settling time \[s\].
    pub settle_s: f64,
}

/// Runs a closed loop to its end with `recorder`; returns the outcome and the wall time \[s\].
pub fn run_timed<P: FlightPlant, C: FlightController, R: ReferenceGenerator>(
    sim: &mut Simulation<P, C, R>,
    recorder: &mut impl Recorder<P::State>,
) -> (Outcome<P::State>, f64) {
    let start = Instant::now();
    let outcome = sim.run(recorder);
    (outcome, start.elapsed().as_secs_f64())
}

/// Flies `plant` from `x0` with `parts` to the end of the run.
pub fn fly_plant<P: FlightPlant>(
    plant: P,
    x0: P::State,
    parts: LoopParts,
    sink: Sink<'_>,
) -> Result<RunOutput, RunError> {
    let mut sim = Simulation::new(
        plant,
        parts.controller,
        parts.reference,
        x0,
        parts.u0,
        parts.config,
    )
    .with_noise(parts.noise);
    let columns = sim.columns();
    let (outcome, wall, trace) = match sink {
        Sink::None => {
            let (o, w) = run_timed(&mut sim, &mut NoRecorder);
            (o, w, MemoryTrace::new(columns, 0))
        }
        Sink::Memory => {
            let rows = sim.config().steps / sim.config().record_every.max(1) + 2;
            let mut trace = MemoryTrace::new(columns, rows);
            let (o, w) = run_timed(&mut sim, &mut trace);
            (o, w, trace)
        }
        Sink::Csv(path) => {
            let mut file = CsvTrace::create(path, &columns)?;
            let (o, w) = run_timed(&mut sim, &mut file);
            file.finish()?;
            (o, w, MemoryTrace::new(columns, 0))
        }
    };
    let name = sim.controller().name();
    Ok(RunOutput::from_outcome(
        sim.plant(),
        outcome,
        name,
        trace,
        wall,
    ))
}
