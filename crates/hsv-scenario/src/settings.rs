//! Validated settings: a scenario file checked key by key and across keys, every problem reported
//! together, each naming its key (and line, where the file is known).

use std::path::{Path, PathBuf};

use hsv_actuators::{Actuators, ElevatorActuator, ThrottleActuator};
use hsv_aero::{CoefficientScaling, Vehicle};
use hsv_core::{Channel, InputLimits, RigidState};
use hsv_dynamics::{
    DisturbanceShape, DisturbanceTerm, DisturbedChannel, Perturbations, ScalingWindow, Trim, trim,
};
use hsv_sim::Envelope;

use crate::checks::{Checks, num};
use crate::error::{LoadError, Problem, locate_key};
use crate::file::{self, ScenarioFile};
use crate::parse::Source;
use crate::registry::{
    ControllerSpec, ObserverContext, ObserverSpec, PlantSpec, Registry, ScenarioContext,
};
use crate::vehicle::load_vehicle;

/// The reference filter of spec §6.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSettings {
    /// V_c \[ft/s\].
    pub v_command: f64,
    /// h_c \[ft\].
    pub h_command: f64,
    /// ω \[rad/s\].
    pub omega: f64,
    /// ζ \[-\].
    pub zeta: f64,
}

/// Offsets added to the initial trim state (named: the state, the offsets and the noise each
/// have their own order otherwise).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InitialOffsets {
    /// Added to V \[ft/s\].
    pub v: f64,
    /// Added to h \[ft\].
    pub h: f64,
    /// Added to α \[rad\].
    pub alpha: f64,
    /// Added to γ \[rad\].
    pub gamma: f64,
}

/// A fully validated scenario.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Scenario name.
    pub name: String,
    /// The scenario file, if loaded from one.
    pub path: Option<PathBuf>,
    /// Vehicle file path.
    pub vehicle_path: PathBuf,
    /// Vehicle (nominal data; the truth plant applies `perturbations`).
    pub vehicle: Vehicle,
    /// Seed of the run's one random source.
    pub seed: u64,
    /// Duration \[s\].
    pub t_final: f64,
    /// Plant step \[s\].
    pub dt: f64,
    /// Plant steps per control period.
    pub control_every: usize,
    /// Plant steps per recorded trace row.
    pub record_every: usize,
    /// Initial trim.
    pub trim: Trim,
    /// Offsets added to the trim state.
    pub offsets: InitialOffsets,
    /// Reference filter.
    pub reference: ReferenceSettings,
    /// Input limits (radians inside).
    pub limits: InputLimits,
    /// Envelope (radians inside).
    pub envelope: Envelope,
    /// The truth plant's kind and parameters (`[plant]`, default `fahv`).
    pub plant: PlantSpec,
    /// The controller's kind and parameters (`[controller]`).
    pub controller: ControllerSpec,
    /// δe⁻ of f_γ: `None` for the trim elevator, `Some(τ)` for a low-pass of time constant τ \[s\].
    pub elevator_low_pass_tau: Option<f64>,
    /// The observers of V, γ, α, q (`[observer.*]`).
    pub observers: [ObserverSpec; 4],
    /// Truth-plant perturbations.
    pub perturbations: Perturbations,
    /// Standard deviations of the measurement noise, each in its component's unit (V ft/s, γ rad,
    /// h ft, α rad, q rad/s; all 0: no noise, no random draw; see [`hsv_sim::MeasurementNoise`]).
    pub noise: RigidState,
    /// The actuators of `[actuator.elevator]` and `[actuator.throttle]` (none: the inputs act at
    /// once, as in the paper).
    pub actuators: Actuators,
    /// The paths between controller and plant that the engine owns (`[actuator]` delay and gains,
    /// `[sensor]` delay and bias): see [`EnginePaths`].
    pub paths: EnginePaths,
}

/// The input and sensor paths of the engine (`hsv_sim::InputPath`, `hsv_sim::SensorPath`), each off
/// at its default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EnginePaths {
    /// Transport delay of the saturated command, in control periods (`actuator.delay-s`).
    pub input_delay_steps: usize,
    /// Factors on the φ and δe the plant receives \[-\] (`actuator.phi-gain`, `actuator.delta-e-gain`).
    pub input_gain: hsv_core::Command,
    /// Measurement delay, in control periods (`sensor.delay-s`).
    pub sensor_delay_steps: usize,
    /// Bias on the measured rigid state, each in its component's unit (V ft/s, γ rad, h ft, α rad,
    /// q rad/s; `[sensor.bias]`).
    pub sensor_bias: RigidState,
}

impl Default for EnginePaths {
    fn default() -> Self {
        EnginePaths {
            input_delay_steps: 0,
            input_gain: hsv_sim::UNIT_GAIN,
            sensor_delay_steps: 0,
            sensor_bias: RigidState::default(),
        }
    }
}

impl Settings {
    /// The interval in which the truth plant is perturbed: from the first window's start to the last
    /// window's end, capped at t-final \[s\]. `None` for a nominal scenario.
    pub fn perturbed_window(&self) -> Option<(f64, f64)> {
        let p = &self.perturbations;
        let starts = p
            .scaling
            .iter()
            .map(|w| w.t_start)
            .chain(p.disturbances.iter().map(|d| d.t_start));
        let ends = p
            .scaling
            .iter()
            .map(|w| w.t_end)
            .chain(p.disturbances.iter().map(|d| d.t_end));
        let t0 = starts.fold(f64::INFINITY, f64::min);
        let t1 = ends.fold(f64::NEG_INFINITY, f64::max).min(self.t_final);
        (t0.is_finite() && t1 > t0).then_some((t0, t1))
    }
}

/// Loads a scenario file with `--set` overrides and validates it with the installed registry
/// ([`Registry::installed`]: hsv's kinds unless a user's registry was installed).
pub fn load_scenario(path: &Path, overrides: &[String]) -> Result<Settings, LoadError> {
    load_scenario_with(Registry::installed(), path, overrides)
}

/// [`load_scenario`] with a given registry.
pub fn load_scenario_with(
    registry: &Registry,
    path: &Path,
    overrides: &[String],
) -> Result<Settings, LoadError> {
    let text = crate::parse::read_input_text(path)?;
    parse_scenario_with(registry, &text, path, overrides)
}

/// Parses and validates scenario text with the installed registry ([`Registry::installed`]);
/// `path` locates the vehicle file and names the file in errors.
pub fn parse_scenario(
    text: &str,
    path: &Path,
    overrides: &[String],
) -> Result<Settings, LoadError> {
    parse_scenario_with(Registry::installed(), text, path, overrides)
}

/// [`parse_scenario`] with a given registry.
pub fn parse_scenario_with(
    registry: &Registry,
    text: &str,
    path: &Path,
    overrides: &[String],
) -> Result<Settings, LoadError> {
    let invalid = |problems| LoadError::Invalid {
        path: path.to_path_buf(),
        problems,
    };
    let source = Source::new(Some(text), overrides);
    let doc = crate::parse::document(text, overrides).map_err(invalid)?;
    let file: ScenarioFile = match crate::parse::deserialize_table(doc.clone(), "", &source) {
        Ok(f) => f,
        Err(mut problems) => {
            // the components' tables are read on their own: report their shape problems too
            problems.extend(component_shapes(registry, &doc, &source));
            return Err(invalid(problems));
        }
    };
    let base = path.parent().unwrap_or(Path::new("."));
    let vehicle_path = base.join(&file.vehicle);
    let vehicle = load_vehicle(&vehicle_path).map_err(|e| match e {
        LoadError::Io { source, .. } => invalid(vec![Problem {
            key: "vehicle".into(),
            location: locate_key(text, "vehicle"),
            message: format!("cannot read {}: {source}", vehicle_path.display()),
            structural: false,
        }]),
        other => other,
    })?;
    let name = file.name.clone().unwrap_or_else(|| {
        path.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scenario".into())
    });
    let mut c = Checks::new(Some(text), Some(&doc)).with_overrides(overrides);
    let origin = Origin {
        path,
        name,
        vehicle_path,
        vehicle,
    };
    validate(registry, &source, file, &mut c, origin)
}

/// The shape (structural) problems of the component tables of a document whose other sections
/// have structural problems of their own.
fn component_shapes(registry: &Registry, doc: &toml::Table, source: &Source<'_>) -> Vec<Problem> {
    let mut out = Vec::new();
    let table = |v: Option<&toml::Value>| v.and_then(|v| v.as_table()).cloned();
    if let Some(mut ctl) = table(doc.get("controller"))
        && let Some(kind) = ctl.get("kind").and_then(|k| k.as_str()).map(str::to_string)
        && let Some(t) = table(ctl.remove(&kind).as_ref())
    {
        out.extend(
            registry
                .controllers
                .shape(&kind, t, &format!("controller.{kind}"), source),
        );
    }
    if let Some(obs) = table(doc.get("observer")) {
        for (ch, v) in obs {
            if let Some(mut t) = table(Some(&v)) {
                let kind = match t.remove("kind") {
                    Some(toml::Value::String(k)) => k,
                    _ => "none".into(),
                };
                out.extend(
                    registry
                        .observers
                        .shape(&kind, t, &format!("observer.{ch}"), source),
                );
            }
        }
    }
    if let Some(mut t) = table(doc.get("plant")) {
        let kind = match t.remove("kind") {
            Some(toml::Value::String(k)) => k,
            _ => "fahv".into(),
        };
        out.extend(registry.plants.shape(&kind, t, "plant", source));
    }
    out
}

/// Takes the string `kind` out of a component table (`default` when absent).
fn take_kind(
    t: &mut toml::Table,
    key: &str,
    default: Option<&str>,
    c: &mut Checks,
) -> Option<String> {
    match t.remove("kind") {
        Some(toml::Value::String(k)) => Some(k),
        Some(other) => {
            c.push_structural(
                key,
                format!("invalid type: {}, expected a string", other.type_str()),
            );
            None
        }
        None => match default {
            Some(d) => Some(d.to_string()),
            None => {
                c.push_structural(key, "missing required key `kind`".into());
                None
            }
        },
    }
}

/// `[controller]`: the kind, the shared keys, the kind's own table.
fn read_controller(
    registry: &Registry,
    table: &toml::Table,
    source: &Source<'_>,
    ctx: &ScenarioContext<'_>,
    c: &mut Checks,
) -> (Option<ControllerSpec>, Option<f64>) {
    let mut t = table.clone();
    let kind = take_kind(&mut t, "controller.kind", None, c);
    let kind_table = match kind.as_deref().and_then(|k| t.remove(k)) {
        Some(toml::Value::Table(kt)) => Some(kt),
        Some(other) => {
            let k = kind.as_deref().unwrap_or_default();
            c.push_structural(
                &format!("controller.{k}"),
                format!("invalid type: {}, expected a table", other.type_str()),
            );
            None
        }
        None => None,
    };
    // tables of the other registered kinds have no effect (an unknown kind is reported alone)
    let known = kind
        .as_deref()
        .is_some_and(|k| registry.controller_kinds().contains(&k));
    for other in registry.controller_kinds() {
        if t.remove(other).is_some() && known {
            c.push(
                &format!("controller.{other}"),
                format!(
                    "a [controller.{other}] table needs controller.kind = \"{other}\", found `{}`",
                    kind.as_deref().unwrap_or("?")
                ),
            );
        }
    }
    // the shared keys (the kind was taken out: put it back for the struct)
    if let Some(k) = &kind {
        t.insert("kind".into(), toml::Value::String(k.clone()));
    }
    let common = match crate::parse::deserialize_table::<file::ControllerCommonFile>(
        t,
        "controller",
        source,
    ) {
        Ok(f) => Some(f),
        Err(p) => {
            c.extend(p);
            None
        }
    };
    let tau = common.as_ref().and_then(|f| match f.elevator_reference {
        file::ElevatorReferenceKind::Trim => {
            c.unused(
                "controller",
                &["elevator-reference-tau-s"],
                "with elevator-reference = \"trim\"",
            );
            None
        }
        file::ElevatorReferenceKind::LowPass => {
            c.positive(
                "controller.elevator-reference-tau-s",
                f.elevator_reference_tau_s,
            );
            Some(f.elevator_reference_tau_s)
        }
    });
    let Some(kind) = kind else {
        return (None, tau);
    };
    if kind_table.is_none()
        && registry
            .controllers
            .get(&kind)
            .is_some_and(|e| e.table_required)
    {
        c.push(
            &format!("controller.{kind}"),
            format!("controller.kind = \"{kind}\" needs a [controller.{kind}] table"),
        );
        return (None, tau);
    }
    let prefix = format!("controller.{kind}");
    let table = kind_table.unwrap_or_default();
    let spec = registry
        .controllers
        .read(&kind, "controller.kind", "controller", c, |read, c| {
            read(table, &prefix, source, ctx, c)
        });
    (spec, tau)
}

/// `[observer.v|gamma|alpha|q]`.
fn read_observers(
    registry: &Registry,
    f: &file::ObserversFile,
    controller: Option<&ControllerSpec>,
    source: &Source<'_>,
    c: &mut Checks,
) -> [Option<ObserverSpec>; 4] {
    let tables = [
        ("v", Channel::V, &f.v),
        ("gamma", Channel::Gamma, &f.gamma),
        ("alpha", Channel::Alpha, &f.alpha),
        ("q", Channel::Q, &f.q),
    ];
    tables.map(|(name, channel, table)| {
        let mut t = table.clone().unwrap_or_default();
        let kind_key = format!("observer.{name}.kind");
        let kind = take_kind(&mut t, &kind_key, Some("none"), c)?;
        if let Some(ctl) = controller.filter(|ctl| !ctl.uses_observers())
            && kind != "none" {
                c.push(
                    &kind_key,
                    format!(
                        "controller.kind = \"{}\" uses no disturbance observer: expected `none`, found `{kind}`",
                        ctl.kind()
                    ),
                );
            }
        let horizon = controller
            .and_then(|ctl| ctl.horizon(channel))
            .unwrap_or_else(|| hsv_elm::nominal_prediction_horizon(channel));
        let ctx = ObserverContext { channel, horizon };
        let prefix = format!("observer.{name}");
        registry
            .observers
            .read(&kind, &kind_key, "observer", c, |read, c| {
                read(t, &prefix, source, &ctx, c)
            })
    })
}

/// `[plant]` (default `kind = "fahv"`).
fn read_plant(
    registry: &Registry,
    table: Option<&toml::Table>,
    source: &Source<'_>,
    ctx: &ScenarioContext<'_>,
    c: &mut Checks,
) -> Option<PlantSpec> {
    let mut t = table.cloned().unwrap_or_default();
    let kind = take_kind(&mut t, "plant.kind", Some("fahv"), c)?;
    registry
        .plants
        .read(&kind, "plant.kind", "plant", c, |read, c| {
            read(t, "plant", source, ctx, c)
        })
}

/// Where a scenario came from and the vehicle it flies: what [`validate`] builds the settings from
/// besides the file.
struct Origin<'a> {
    /// The scenario file (names the file in errors).
    path: &'a Path,
    /// The scenario's name (the output folder `results/<name>`).
    name: String,
    /// The vehicle file.
    vehicle_path: PathBuf,
    /// The vehicle read from it.
    vehicle: Vehicle,
}

/// `[run]` in plant steps.
struct RunSteps {
    /// Whether `run.dt-s` is valid.
    dt_ok: bool,
    /// The plant step \[s\] (1 ms when `run.dt-s` is invalid, to check the periods against).
    dt: f64,
    /// Plant steps per control period.
    control_every: usize,
    /// Plant steps per recorded trace row.
    record_every: usize,
}

/// What the sections' checks and the registry's readers built, each part missing after a problem.
struct Parts {
    /// `[run]` in plant steps.
    steps: RunSteps,
    /// The trim at the initial condition.
    trim: Option<Trim>,
    /// `[controller]`.
    controller: Option<ControllerSpec>,
    /// δe⁻ of f_γ (`None`: the trim elevator).
    elevator_low_pass_tau: Option<f64>,
    /// `[observer.*]`.
    observers: [Option<ObserverSpec>; 4],
    /// `[plant]`.
    plant: Option<PlantSpec>,
    /// `[[uncertainty]]` and `[[disturbance]]`.
    perturbations: Perturbations,
    /// `[actuator.elevator]` and `[actuator.throttle]`.
    actuators: Actuators,
    /// `[actuator]` and `[sensor]`: the engine's paths.
    paths: EnginePaths,
}

/// Checks a scenario file section by section and across sections: its settings, or every problem.
fn validate(
    registry: &Registry,
    source: &Source<'_>,
    f: ScenarioFile,
    c: &mut Checks,
    origin: Origin<'_>,
) -> Result<Settings, LoadError> {
    // the name becomes the output folder `results/<name>`: one path component
    c.path_component("name", &origin.name);
    let steps = f.run.check(c);
    f.initial.check(c);
    f.reference.check(c);
    f.limits.check(c);
    f.envelope.check(c);
    // trim at the initial condition (needed for the stability check and the initial state)
    let trim_result = initial_trim(c, &origin.vehicle, &f.initial, &f.limits);
    if let Some(t) = &trim_result {
        envelope_contains_start(c, t, &f.initial, &f.reference, &f.envelope);
    }
    // [controller], [observer.*], [plant]: the registry's kinds
    let ctx = ScenarioContext {
        vehicle: &origin.vehicle,
        trim: trim_result.as_ref(),
        dt: steps.dt,
        t_final: f.run.t_final_s,
        limits: f.limits.input_limits(),
    };
    let (controller, elevator_low_pass_tau) =
        read_controller(registry, &f.controller, source, &ctx, c);
    let observers = read_observers(registry, &f.observer, controller.as_ref(), source, c);
    let plant = read_plant(registry, f.plant.as_ref(), source, &ctx, c);
    let perturbations = perturbations(c, &f.uncertainty, &f.disturbance, f.run.t_final_s);
    f.noise.check(c);
    // [actuator], [sensor]
    let period = steps.dt * steps.control_every as f64;
    let (actuators, paths) = actuators_and_paths(c, &f.actuator, &f.sensor, &f.limits, period);
    actuators_wrap_fahv(c, &actuators, plant.as_ref());
    if steps.dt_ok {
        let vehicle_modes = plant.as_ref().is_some_and(|p| p.kind() == "fahv");
        step_inside_rk4_region(
            c,
            steps.dt,
            vehicle_modes.then_some(&origin.vehicle),
            &actuators,
        );
    }
    if !c.problems().is_empty() {
        return Err(invalid_once(c, origin.path));
    }
    let parts = Parts {
        steps,
        trim: trim_result,
        controller,
        elevator_low_pass_tau,
        observers,
        plant,
        perturbations,
        actuators,
        paths,
    };
    Ok(parts.into_settings(&f, origin))
}

/// The error of the file at `path` with the problems found, each once (a problem two readers found
/// — a missing kind: the kind's reader and the shared keys' — is reported once).
fn invalid_once(c: &mut Checks, path: &Path) -> LoadError {
    let mut seen = std::collections::HashSet::new();
    let mut problems = c.take_problems();
    problems.retain(|p| seen.insert((p.key.clone(), p.message.clone())));
    LoadError::Invalid {
        path: path.to_path_buf(),
        problems,
    }
}

impl Parts {
    /// The settings of file `f` from `origin`, once the checks found no problem (every part present).
    fn into_settings(self, f: &ScenarioFile, origin: Origin<'_>) -> Settings {
        let (r, i, rf, e, nf) = (&f.run, &f.initial, &f.reference, &f.envelope, &f.noise);
        let trim = self.trim.expect("trim present when no problem was found");
        Settings {
            name: origin.name,
            path: Some(origin.path.to_path_buf()),
            vehicle_path: origin.vehicle_path,
            vehicle: origin.vehicle,
            seed: f.seed,
            t_final: r.t_final_s,
            dt: self.steps.dt,
            control_every: self.steps.control_every,
            record_every: self.steps.record_every,
            trim,
            offsets: InitialOffsets {
                v: i.velocity_offset_ft_s,
                h: i.altitude_offset_ft,
                alpha: i.alpha_offset_deg.to_radians(),
                gamma: i.gamma_offset_deg.to_radians(),
            },
            reference: ReferenceSettings {
                v_command: rf.velocity_command_ft_s,
                h_command: rf.altitude_command_ft,
                omega: rf.omega_rad_s,
                zeta: rf.zeta,
            },
            limits: f.limits.input_limits(),
            envelope: Envelope {
                v: (e.velocity_min_ft_s, e.velocity_max_ft_s),
                h: (e.altitude_min_ft, e.altitude_max_ft),
                alpha_abs: e.alpha_max_abs_deg.to_radians(),
                gamma_abs: e.gamma_max_abs_deg.to_radians(),
                q_abs: e.q_max_abs_deg_s.to_radians(),
            },
            plant: self.plant.expect("plant present when no problem was found"),
            controller: self
                .controller
                .expect("controller present when no problem was found"),
            elevator_low_pass_tau: self.elevator_low_pass_tau,
            observers: self
                .observers
                .map(|o| o.expect("observers present when no problem was found")),
            perturbations: self.perturbations,
            noise: RigidState {
                v: nf.v_ft_s,
                gamma: nf.gamma_deg.to_radians(),
                h: nf.h_ft,
                alpha: nf.alpha_deg.to_radians(),
                q: nf.q_deg_s.to_radians(),
            },
            actuators: self.actuators,
            paths: self.paths,
        }
    }
}

impl file::RunFile {
    /// `[run]`: a positive duration and step (at most 0.05 s), periods of whole steps no longer
    /// than the run, a run of whole steps (at most 1e9 of them).
    fn check(&self, c: &mut Checks) -> RunSteps {
        let r = self;
        c.positive("run.t-final-s", r.t_final_s);
        let dt_ok = c.positive("run.dt-s", r.dt_s);
        if dt_ok && r.dt_s > 0.05 {
            c.push(
                "run.dt-s",
                format!(
                    "expected at most 0.05 s (the largest plant step hsv integrates), found {}",
                    r.dt_s
                ),
            );
        }
        let dt = if dt_ok { r.dt_s } else { 1e-3 };
        let control_every =
            c.multiple("run.control-period-s", r.control_period_s.unwrap_or(dt), dt);
        let record_every = c.multiple("run.record-period-s", r.record_period_s, dt);
        periods_inside_run(c, r);
        // the run ends at a whole number of steps: t-final must be one
        if dt_ok && r.t_final_s.is_finite() && r.t_final_s > 0.0 && r.t_final_s / dt <= 1e9 {
            c.multiple("run.t-final-s", r.t_final_s, dt);
        }
        if r.t_final_s.is_finite() && r.t_final_s / dt > 1e9 {
            c.push(
                "run.t-final-s",
                format!(
                    "expected at most 1e9 steps of dt, found {} (t-final-s = {})",
                    num(r.t_final_s / dt),
                    num(r.t_final_s)
                ),
            );
        }
        RunSteps {
            dt_ok,
            dt,
            control_every,
            record_every,
        }
    }
}

impl file::InitialFile {
    /// `[initial]`: the flight condition inside the FAHV's range, finite offsets, small angles.
    fn check(&self, c: &mut Checks) {
        let i = self;
        c.range(
            "initial.velocity-ft-s",
            i.velocity_ft_s,
            1000.0,
            20000.0,
            "ft/s",
        );
        c.range("initial.altitude-ft", i.altitude_ft, 0.0, 200000.0, "ft");
        c.finite("initial.velocity-offset-ft-s", i.velocity_offset_ft_s);
        c.finite("initial.altitude-offset-ft", i.altitude_offset_ft);
        c.range(
            "initial.alpha-offset-deg",
            i.alpha_offset_deg,
            -10.0,
            10.0,
            "deg",
        );
        c.range(
            "initial.gamma-offset-deg",
            i.gamma_offset_deg,
            -10.0,
            10.0,
            "deg",
        );
    }
}

impl file::ReferenceFile {
    /// `[reference]`: the commands inside the FAHV's range, a positive ω and ζ.
    fn check(&self, c: &mut Checks) {
        let rf = self;
        c.range(
            "reference.velocity-command-ft-s",
            rf.velocity_command_ft_s,
            1000.0,
            20000.0,
            "ft/s",
        );
        c.range(
            "reference.altitude-command-ft",
            rf.altitude_command_ft,
            0.0,
            200000.0,
            "ft",
        );
        c.positive("reference.omega-rad-s", rf.omega_rad_s);
        c.positive("reference.zeta", rf.zeta);
    }
}

impl file::LimitsFile {
    /// `[limits]`: each limit in range, each minimum below its maximum.
    fn check(&self, c: &mut Checks) {
        let l = self;
        c.range(
            "limits.phi-min",
            l.phi_min,
            0.0,
            PHI_LIMIT_MAX,
            "(fuel-to-air ratio)",
        );
        c.range(
            "limits.phi-max",
            l.phi_max,
            0.0,
            PHI_LIMIT_MAX,
            "(fuel-to-air ratio)",
        );
        c.range(
            "limits.delta-e-min-deg",
            l.delta_e_min_deg,
            -90.0,
            90.0,
            "deg",
        );
        c.range(
            "limits.delta-e-max-deg",
            l.delta_e_max_deg,
            -90.0,
            90.0,
            "deg",
        );
        if l.phi_min >= l.phi_max {
            c.push(
                "limits.phi-max",
                format!(
                    "expected phi-max > phi-min = {}, found {}",
                    l.phi_min, l.phi_max
                ),
            );
        }
        if l.delta_e_min_deg >= l.delta_e_max_deg {
            c.push(
                "limits.delta-e-max-deg",
                format!(
                    "expected delta-e-max-deg > delta-e-min-deg = {}, found {}",
                    l.delta_e_min_deg, l.delta_e_max_deg
                ),
            );
        }
    }

    /// The input limits (δe in radians).
    fn input_limits(&self) -> InputLimits {
        InputLimits {
            phi: (self.phi_min, self.phi_max),
            delta_e: (
                self.delta_e_min_deg.to_radians(),
                self.delta_e_max_deg.to_radians(),
            ),
        }
    }
}

impl file::EnvelopeFile {
    /// `[envelope]`: finite bounds, each minimum below its maximum, the angle bounds in range.
    fn check(&self, c: &mut Checks) {
        let e = self;
        for (k, v) in [
            ("envelope.velocity-min-ft-s", e.velocity_min_ft_s),
            ("envelope.velocity-max-ft-s", e.velocity_max_ft_s),
            ("envelope.altitude-min-ft", e.altitude_min_ft),
            ("envelope.altitude-max-ft", e.altitude_max_ft),
        ] {
            c.finite(k, v);
        }
        if e.velocity_min_ft_s >= e.velocity_max_ft_s {
            c.push(
                "envelope.velocity-max-ft-s",
                "expected velocity-max-ft-s > velocity-min-ft-s".into(),
            );
        }
        if e.altitude_min_ft >= e.altitude_max_ft {
            c.push(
                "envelope.altitude-max-ft",
                "expected altitude-max-ft > altitude-min-ft".into(),
            );
        }
        c.range(
            "envelope.alpha-max-abs-deg",
            e.alpha_max_abs_deg,
            0.0,
            90.0,
            "deg",
        );
        c.range(
            "envelope.gamma-max-abs-deg",
            e.gamma_max_abs_deg,
            0.0,
            90.0,
            "deg",
        );
        c.positive("envelope.q-max-abs-deg-s", e.q_max_abs_deg_s);
    }
}

/// The trim at the initial condition of `i` (`None` when that is not finite or has no trim, a
/// problem at `initial` then), a problem when it lies outside the input limits `l`.
fn initial_trim(
    c: &mut Checks,
    vehicle: &Vehicle,
    i: &file::InitialFile,
    l: &file::LimitsFile,
) -> Option<Trim> {
    let trim_result = if i.velocity_ft_s.is_finite() && i.altitude_ft.is_finite() {
        match trim(
            vehicle,
            &CoefficientScaling::NOMINAL,
            i.velocity_ft_s,
            i.altitude_ft,
        ) {
            Ok(t) => Some(t),
            Err(err) => {
                c.push("initial", format!("{err}"));
                None
            }
        }
    } else {
        None
    };
    if let Some(t) = &trim_result {
        let inside = |v: f64, (lo, hi): (f64, f64)| v >= lo && v <= hi;
        if !inside(t.phi, (l.phi_min, l.phi_max))
            || !inside(
                t.delta_e.to_degrees(),
                (l.delta_e_min_deg, l.delta_e_max_deg),
            )
        {
            c.push(
                "initial",
                format!(
                    "the initial trim (phi = {:.4}, delta-e = {:.3} deg) lies outside the input limits",
                    t.phi,
                    t.delta_e.to_degrees()
                ),
            );
        }
    }
    trim_result
}

/// `[[uncertainty]]` then `[[disturbance]]`, each checked against a run of `t_final` \[s\]: the
/// truth plant's perturbations.
fn perturbations(
    c: &mut Checks,
    uncertainty: &[file::UncertaintyFile],
    disturbance: &[file::DisturbanceFile],
    t_final: f64,
) -> Perturbations {
    let mut perturbations = Perturbations::default();
    for (n, u) in uncertainty.iter().enumerate() {
        perturbations.scaling.push(u.check(c, n, t_final));
    }
    for (n, d) in disturbance.iter().enumerate() {
        perturbations.disturbances.push(d.check(c, n, t_final));
    }
    perturbations
}

impl file::UncertaintyFile {
    /// `uncertainty[n]`: a window inside a run of `t_final` \[s\], factors in [0, 10]; its scaling.
    fn check(&self, c: &mut Checks, n: usize, t_final: f64) -> ScalingWindow {
        let u = self;
        let key = |k: &str| format!("uncertainty[{n}].{k}");
        c.window(
            &key("t-start-s"),
            &key("t-end-s"),
            u.t_start_s,
            u.t_end_s,
            t_final,
        );
        for (k, v) in [
            ("lift", u.lift),
            ("drag", u.drag),
            ("thrust", u.thrust),
            ("moment", u.moment),
        ] {
            c.range(&key(k), v, 0.0, 10.0, "(factor)");
        }
        ScalingWindow {
            t_start: u.t_start_s,
            t_end: u.t_end_s,
            scale: CoefficientScaling {
                lift: u.lift,
                drag: u.drag,
                thrust: u.thrust,
                moment: u.moment,
            },
        }
    }
}

impl file::DisturbanceFile {
    /// `disturbance[n]`: a window inside a run of `t_final` \[s\], finite values, no key its shape
    /// does not use; its term.
    fn check(&self, c: &mut Checks, n: usize, t_final: f64) -> DisturbanceTerm {
        let d = self;
        let key = |k: &str| format!("disturbance[{n}].{k}");
        c.window(
            &key("t-start-s"),
            &key("t-end-s"),
            d.t_start_s,
            d.t_end_s,
            t_final,
        );
        let channel = match d.channel {
            file::DisturbedChannelFile::V => DisturbedChannel::V,
            file::DisturbedChannelFile::Gamma => DisturbedChannel::Gamma,
            file::DisturbedChannelFile::Q => DisturbedChannel::Q,
        };
        c.finite(&key("scale"), d.scale);
        c.finite(&key("amplitude"), d.amplitude);
        c.finite(&key("omega-rad-s"), d.omega_rad_s);
        c.finite(&key("phase-rad"), d.phase_rad);
        c.finite(&key("slope"), d.slope);
        let shape = match d.shape {
            file::ShapeKind::Constant => DisturbanceShape::Constant {
                value: d.scale * d.amplitude,
            },
            file::ShapeKind::Sine => DisturbanceShape::Sine {
                amplitude: d.scale * d.amplitude,
                omega: d.omega_rad_s,
                phase: d.phase_rad,
            },
            file::ShapeKind::Ramp => DisturbanceShape::Ramp {
                slope: d.scale * d.slope,
            },
        };
        let unused: &[&str] = match d.shape {
            file::ShapeKind::Constant => &["omega-rad-s", "phase-rad", "slope"],
            file::ShapeKind::Sine => &["slope"],
            file::ShapeKind::Ramp => &["amplitude", "omega-rad-s", "phase-rad"],
        };
        c.unused(
            &format!("disturbance[{n}]"),
            unused,
            &format!("for shape `{}`", d.shape.name()),
        );
        DisturbanceTerm {
            channel,
            t_start: d.t_start_s,
            t_end: d.t_end_s,
            shape,
        }
    }
}

impl file::NoiseFile {
    /// `[noise]`: each standard deviation finite and at least 0.
    fn check(&self, c: &mut Checks) {
        let nf = self;
        for (k, v) in [
            ("noise.v-ft-s", nf.v_ft_s),
            ("noise.gamma-deg", nf.gamma_deg),
            ("noise.h-ft", nf.h_ft),
            ("noise.alpha-deg", nf.alpha_deg),
            ("noise.q-deg-s", nf.q_deg_s),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                c.push(
                    k,
                    format!("expected a finite standard deviation >= 0, found {v}"),
                );
            }
        }
    }
}

/// `[actuator.elevator]` and `[actuator.throttle]` wrap the FAHV: a problem for another plant.
fn actuators_wrap_fahv(c: &mut Checks, actuators: &Actuators, plant: Option<&PlantSpec>) {
    if actuators.any() && plant.is_some_and(|p| p.kind() != "fahv") {
        c.push(
            "actuator",
            format!(
                "[actuator.elevator] and [actuator.throttle] wrap the FAHV (plant.kind = \"fahv\"), found plant.kind = \"{}\"",
                plant.map(|p| p.kind()).unwrap_or_default()
            ),
        );
    }
}

/// `[actuator]` and `[sensor]`: the actuators (ω > 0, ζ > 0, rate limits > 0, time constant > 0,
/// position limits inside the input limits) and the engine's paths (delays of whole control
/// periods of `period` \[s\], finite gains, finite biases).
fn actuators_and_paths(
    c: &mut Checks,
    a: &file::ActuatorFile,
    sn: &file::SensorFile,
    l: &file::LimitsFile,
    period: f64,
) -> (Actuators, EnginePaths) {
    let elevator = a.elevator.as_ref().map(|e| {
        c.positive("actuator.elevator.omega-rad-s", e.omega_rad_s);
        c.positive("actuator.elevator.zeta", e.zeta);
        c.positive("actuator.elevator.rate-limit-deg-s", e.rate_limit_deg_s);
        let lo = e.position_min_deg.unwrap_or(l.delta_e_min_deg);
        let hi = e.position_max_deg.unwrap_or(l.delta_e_max_deg);
        c.range("actuator.elevator.position-min-deg", lo, -90.0, 90.0, "deg");
        c.range("actuator.elevator.position-max-deg", hi, -90.0, 90.0, "deg");
        if lo >= hi {
            c.push(
                "actuator.elevator.position-max-deg",
                format!("expected position-max-deg > position-min-deg = {lo}, found {hi}"),
            );
        }
        ElevatorActuator {
            omega: e.omega_rad_s,
            zeta: e.zeta,
            rate_limit: e.rate_limit_deg_s.to_radians(),
            position: (lo.to_radians(), hi.to_radians()),
        }
    });
    let throttle = a.throttle.as_ref().map(|t| {
        c.positive("actuator.throttle.tau-s", t.tau_s);
        c.positive("actuator.throttle.rate-limit-per-s", t.rate_limit_per_s);
        ThrottleActuator {
            tau: t.tau_s,
            rate_limit: t.rate_limit_per_s,
            range: (l.phi_min, l.phi_max),
        }
    });
    c.range("actuator.phi-gain", a.phi_gain, 0.0, 100.0, "(factor)");
    c.range(
        "actuator.delta-e-gain",
        a.delta_e_gain,
        0.0,
        100.0,
        "(factor)",
    );
    let b = &sn.bias;
    for (k, v) in [
        ("sensor.bias.v-ft-s", b.v_ft_s),
        ("sensor.bias.gamma-deg", b.gamma_deg),
        ("sensor.bias.h-ft", b.h_ft),
        ("sensor.bias.alpha-deg", b.alpha_deg),
        ("sensor.bias.q-deg-s", b.q_deg_s),
    ] {
        c.finite(k, v);
    }
    let paths = EnginePaths {
        input_delay_steps: c.whole_periods(
            "actuator.delay-s",
            a.delay_s,
            period,
            "run.control-period-s",
        ),
        input_gain: hsv_core::Command {
            phi: a.phi_gain,
            delta_e: a.delta_e_gain,
        },
        sensor_delay_steps: c.whole_periods(
            "sensor.delay-s",
            sn.delay_s,
            period,
            "run.control-period-s",
        ),
        sensor_bias: RigidState {
            v: b.v_ft_s,
            gamma: b.gamma_deg.to_radians(),
            h: b.h_ft,
            alpha: b.alpha_deg.to_radians(),
            q: b.q_deg_s.to_radians(),
        },
    };
    (Actuators { elevator, throttle }, paths)
}

/// The extent of classic RK4's region of absolute stability along the ray of direction `theta`
/// \[rad\] (π/2: the imaginary axis, π: the negative real axis): the smallest s > 0 where
/// |R(s·e^{iθ})| > 1, R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 (2√2 ≈ 2.828 on the imaginary axis,
/// ≈ 2.785 on the real one; spec fahv-model.md §5 integrates the plant with RK4 at `run.dt-s`).
pub fn rk4_stability_extent(theta: f64) -> f64 {
    let gain = |s: f64| {
        let (zr, zi) = (s * theta.cos(), s * theta.sin());
        // Horner in complex arithmetic: 1 + z(1 + z/2(1 + z/3(1 + z/4)))
        let (mut pr, mut pi) = (1.0, 0.0);
        for k in [4.0, 3.0, 2.0, 1.0] {
            let (r, i) = (zr * pr - zi * pi, zr * pi + zi * pr);
            pr = 1.0 + r / k;
            pi = i / k;
        }
        (pr * pr + pi * pi).sqrt()
    };
    const STEP: f64 = 1e-3;
    let mut s = STEP;
    while s < 8.0 && gain(s) <= 1.0 {
        s += STEP;
    }
    let (mut lo, mut hi) = (s - STEP, s);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if gain(mid) <= 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The largest plant step \[s\] at which RK4 is stable on the linear mode of natural frequency
/// `omega` \[rad/s\] and damping `zeta` \[-\] (eigenvalues ω(−ζ ± i√(1 − ζ²)); for ζ ≥ 1 the faster
/// real one, −ω(ζ + √(ζ² − 1))).
fn rk4_step_limit(omega: f64, zeta: f64) -> f64 {
    if zeta >= 1.0 {
        let rate = omega * (zeta + (zeta * zeta - 1.0).sqrt());
        rk4_stability_extent(std::f64::consts::PI) / rate
    } else {
        rk4_stability_extent(std::f64::consts::PI - zeta.max(0.0).acos()) / omega
    }
}

/// `run.dt-s` inside RK4's stability region for the fastest linear modes the plant integrates:
/// the vehicle's elastic modes (spec fahv-model.md §2.4; for the FAHV plant, `vehicle`) and the
/// actuators (elevator ω, ζ; throttle lag τ). A mode outside it would grow without bound
/// whatever the controller does, and the run would end as if the flight had failed. The problem
/// is at `run.dt-s` for a vehicle mode, at the actuator's key for an actuator.
fn step_inside_rk4_region(
    c: &mut Checks,
    dt: f64,
    vehicle: Option<&Vehicle>,
    actuators: &Actuators,
) {
    let rule = "classic RK4 is stable only while the mode's λ·dt stays inside its stability region, |λ·dt| <= 2√2 ≈ 2.83 on the imaginary axis";
    if let Some(v) = vehicle {
        let fastest = v
            .modes
            .iter()
            .enumerate()
            .filter(|(_, m)| m.omega.is_finite() && m.omega > 0.0 && m.zeta.is_finite())
            .map(|(i, m)| (i, m, rk4_step_limit(m.omega, m.zeta)))
            .min_by(|a, b| a.2.total_cmp(&b.2));
        if let Some((i, m, limit)) = fastest.filter(|f| dt > f.2) {
            c.push(
                "run.dt-s",
                format!(
                    "expected at most {} s for the vehicle's fastest mode, elastic mode {} (omega = {} rad/s, zeta = {}): {rule}; found {}",
                    num_sig(limit),
                    i + 1,
                    m.omega,
                    m.zeta,
                    num(dt)
                ),
            );
        }
    }
    if let Some(e) = &actuators.elevator
        && e.omega.is_finite()
        && e.omega > 0.0
        && e.zeta.is_finite()
        && e.zeta > 0.0
    {
        let limit = rk4_step_limit(e.omega, e.zeta);
        if dt > limit {
            // the largest ω this step integrates stably, at this damping
            let omega_max = e.omega * limit / dt;
            c.push(
                    "actuator.elevator.omega-rad-s",
                    format!(
                        "expected at most {} rad/s at run.dt-s = {dt} s and zeta = {}: the elevator's mode needs dt <= {} s ({rule}); found {}",
                        num_sig(omega_max),
                        e.zeta,
                        num_sig(limit),
                        num(e.omega)
                    ),
                );
        }
    }
    if let Some(t) = &actuators.throttle
        && t.tau.is_finite()
        && t.tau > 0.0
    {
        let limit = rk4_stability_extent(std::f64::consts::PI) * t.tau;
        if dt > limit {
            c.push(
                    "actuator.throttle.tau-s",
                    format!(
                        "expected at least {} s at run.dt-s = {dt} s: the engine lag's mode -1/tau needs dt <= 2.785·tau ({rule}); found {}",
                        num_sig(dt / rk4_stability_extent(std::f64::consts::PI)),
                        num(t.tau)
                    ),
                );
        }
    }
}

/// Four significant digits, for a derived limit in a message.
fn num_sig(v: f64) -> String {
    num(format!("{v:.3e}").parse::<f64>().unwrap_or(v))
}

/// Upper bound of the φ limits [-]: spec §5 saturates at 0 ≤ φ ≤ 1 and notes Case 3 would need
/// φ ≈ 1.5 at k = 1; 2 leaves room for such experiments and rejects typos like 10.
const PHI_LIMIT_MAX: f64 = 2.0;

/// The control and record periods are no longer than the run.
fn periods_inside_run(c: &mut Checks, r: &file::RunFile) {
    if !r.t_final_s.is_finite() {
        return;
    }
    let periods = [
        ("run.control-period-s", r.control_period_s),
        ("run.record-period-s", Some(r.record_period_s)),
    ];
    for (key, p) in periods {
        if let Some(p) = p.filter(|p| p.is_finite() && *p > r.t_final_s) {
            c.push(
                key,
                format!(
                    "expected at most run.t-final-s = {} s, found {p}",
                    r.t_final_s
                ),
            );
        }
    }
}

/// The initial state (trim plus offsets) and the commands lie inside the envelope: otherwise the
/// run would end at t = 0 or chase a reference it must leave the envelope to reach.
fn envelope_contains_start(
    c: &mut Checks,
    t: &Trim,
    i: &file::InitialFile,
    rf: &file::ReferenceFile,
    e: &file::EnvelopeFile,
) {
    let checks = [
        (
            "initial.velocity-offset-ft-s",
            "initial V (trim + offset)",
            i.velocity_ft_s + i.velocity_offset_ft_s,
            e.velocity_min_ft_s,
            e.velocity_max_ft_s,
            "ft/s",
        ),
        (
            "initial.altitude-offset-ft",
            "initial h (trim + offset)",
            i.altitude_ft + i.altitude_offset_ft,
            e.altitude_min_ft,
            e.altitude_max_ft,
            "ft",
        ),
        (
            "initial.alpha-offset-deg",
            "initial alpha (trim + offset)",
            t.alpha.to_degrees() + i.alpha_offset_deg,
            -e.alpha_max_abs_deg,
            e.alpha_max_abs_deg,
            "deg",
        ),
        (
            "initial.gamma-offset-deg",
            "initial gamma (offset)",
            i.gamma_offset_deg,
            -e.gamma_max_abs_deg,
            e.gamma_max_abs_deg,
            "deg",
        ),
        (
            "reference.velocity-command-ft-s",
            "velocity command",
            rf.velocity_command_ft_s,
            e.velocity_min_ft_s,
            e.velocity_max_ft_s,
            "ft/s",
        ),
        (
            "reference.altitude-command-ft",
            "altitude command",
            rf.altitude_command_ft,
            e.altitude_min_ft,
            e.altitude_max_ft,
            "ft",
        ),
    ];
    for (key, what, v, lo, hi, unit) in checks {
        if v.is_finite() && lo.is_finite() && hi.is_finite() && !(lo..=hi).contains(&v) {
            c.push(
                key,
                format!("{what} = {v} {unit} lies outside the envelope [{lo}, {hi}] {unit}"),
            );
        }
    }
}
