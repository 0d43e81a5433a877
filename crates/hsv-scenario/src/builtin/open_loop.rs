//! `kind = "open-loop"`: the trim input plus scripted elevator pulses (a doublet, say), for
//! open-loop checks of the plant (spec §3).

use hsv_core::{BoxedFahvController, Command, Controller, Measurement, Reference};
use serde::Deserialize;

use crate::BuildError;
use crate::checks::Checks;
use crate::registry::{BuildContext, ControllerKind, ScenarioContext};

/// `[controller.open-loop]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct OpenLoopFile {
    /// Elevator steps added to the trim elevator.
    #[serde(default)]
    pub elevator_step: Vec<StepFile>,
}

/// A rectangular pulse.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct StepFile {
    /// Start \[s\].
    pub t_start_s: f64,
    /// End \[s\].
    pub t_end_s: f64,
    /// Amplitude \[deg\].
    pub amplitude_deg: f64,
}

/// A pulse: t_start \[s\], t_end \[s\], amplitude \[rad\].
pub type Pulse = (f64, f64, f64);

/// The open-loop kind.
#[derive(Debug, Clone, Copy)]
pub struct OpenLoopKind;

impl ControllerKind for OpenLoopKind {
    type File = OpenLoopFile;
    type Params = Vec<Pulse>;
    fn validate(o: OpenLoopFile, ctx: &ScenarioContext<'_>, c: &mut Checks) -> Option<Vec<Pulse>> {
        let steps = o
            .elevator_step
            .iter()
            .enumerate()
            .map(|(n, s)| {
                let k = |x: &str| format!("elevator-step[{n}].{x}");
                c.finite(&k("t-start-s"), s.t_start_s);
                c.finite(&k("t-end-s"), s.t_end_s);
                if s.t_start_s.is_finite() && s.t_end_s.is_finite() {
                    c.window(
                        &k("t-start-s"),
                        &k("t-end-s"),
                        s.t_start_s,
                        s.t_end_s,
                        ctx.t_final,
                    );
                }
                c.range(&k("amplitude-deg"), s.amplitude_deg, -20.0, 20.0, "deg");
                (s.t_start_s, s.t_end_s, s.amplitude_deg.to_radians())
            })
            .collect();
        Some(steps)
    }
    fn build(
        steps: &Vec<Pulse>,
        ctx: &mut BuildContext<'_>,
    ) -> Result<BoxedFahvController, BuildError> {
        Ok(Box::new(OpenLoop {
            trim: ctx.trim.input(),
            steps: steps.clone(),
        }))
    }
}

/// Trim input plus scripted elevator pulses.
struct OpenLoop {
    trim: Command,
    steps: Vec<Pulse>,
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
