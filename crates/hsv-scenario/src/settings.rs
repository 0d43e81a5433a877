//! Validated settings: a scenario file checked key by key and across keys, every problem reported
//! together, each naming its key (and line, where the file is known).

use std::path::{Path, PathBuf};

use hsv_aero::{CoefficientScaling, Vehicle};
use hsv_baselines::{PpcBscParams, TsmcParams};
use hsv_core::{Channel, InputLimits, RigidState};
use hsv_sim::Envelope;
use hsv_dynamics::{
    DisturbanceShape, DisturbanceTerm, DisturbedChannel, NominalModel, Perturbations,
    ScalingWindow, Trim, trim,
};
use hsv_observers::{ObserverKind, ObserverParams};
use hsv_smpc::{ChannelGains, SmpcParams};
use hsv_td::{DifferentiatorParams, TdParams};

use crate::error::{LoadError, Problem, locate_key};
use crate::file::{self, ScenarioFile};
use crate::vehicle::load_vehicle;

/// The reference filter of spec §6.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceSettings {
    /// V_c [ft/s].
    pub v_command: f64,
    /// h_c [ft].
    pub h_command: f64,
    /// ω [rad/s].
    pub omega: f64,
    /// ζ [-].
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

/// The controller's kind as spelled in scenario files.
pub fn controller_label(c: &ControllerChoice) -> &'static str {
    match c {
        ControllerChoice::Smpc { .. } => "smpc",
        ControllerChoice::Tsmc { .. } => "tsmc",
        ControllerChoice::PpcBsc { .. } => "ppc-bsc",
        ControllerChoice::OpenLoop { .. } => "open-loop",
    }
}

/// Which controller runs.
#[derive(Debug, Clone, PartialEq)]
#[allow(clippy::large_enum_variant)] // one value per run; boxing buys nothing
pub enum ControllerChoice {
    /// The paper's SMPC, with the elevator reference of f_γ.
    Smpc {
        /// Gains.
        params: SmpcParams,
        /// `None`: fixed at the trim elevator; `Some(τ)`: low-pass with time constant τ [s].
        elevator_low_pass_tau: Option<f64>,
    },
    /// Terminal sliding mode control (`hsv-baselines`).
    Tsmc {
        /// Gains.
        params: TsmcParams,
        /// As for [`ControllerChoice::Smpc`].
        elevator_low_pass_tau: Option<f64>,
    },
    /// Prescribed performance control with backstepping (`hsv-baselines`).
    PpcBsc {
        /// Gains.
        params: PpcBscParams,
        /// As for [`ControllerChoice::Smpc`].
        elevator_low_pass_tau: Option<f64>,
    },
    /// Trim input plus elevator pulses (t_start [s], t_end [s], amplitude [rad]).
    OpenLoop {
        /// Pulses.
        elevator_steps: Vec<(f64, f64, f64)>,
    },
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
    /// Duration [s].
    pub t_final: f64,
    /// Plant step [s].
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
    /// Controller.
    pub controller: ControllerChoice,
    /// Observers for V, γ, α, q.
    pub observers: [ObserverParams; 4],
    /// Truth-plant perturbations.
    pub perturbations: Perturbations,
    /// Standard deviations of the measurement noise, each in its component's unit (V ft/s, γ rad,
    /// h ft, α rad, q rad/s; all 0: no noise, no random draw; see [`hsv_sim::MeasurementNoise`]).
    pub noise: RigidState,
}

impl Settings {
    /// The interval in which the truth plant is perturbed: from the first window's start to the last
    /// window's end, capped at t-final [s]. `None` for a nominal scenario.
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

pub(crate) struct Checker<'a> {
    text: Option<&'a str>,
    /// The parsed document, to tell given keys from defaulted ones.
    doc: Option<&'a toml::Table>,
    problems: Vec<Problem>,
}

impl Checker<'_> {
    pub(crate) fn push(&mut self, key: &str, message: String) {
        let location = self.text.and_then(|t| locate_key(t, key));
        self.problems.push(Problem {
            key: key.to_string(),
            location,
            message,
            structural: false,
        });
    }
    /// Whether the file (after `--set`) gives this key; false when the document is unknown.
    fn given(&self, key: &str) -> bool {
        self.doc.is_some_and(|d| crate::parse::is_given(d, key))
    }
    /// Rejects each of `keys` (relative to `table`) that the file gives although it has no effect.
    fn unused(&mut self, table: &str, keys: &[&str], why: &str) {
        for k in keys {
            let key = format!("{table}.{k}");
            if self.given(&key) {
                self.push(&key, format!("has no effect {why}; remove it"));
            }
        }
    }
    /// An enumerated string: one of `options`, with a suggestion for a near miss.
    fn one_of(&mut self, key: &str, found: &str, options: &[&str]) {
        self.push(key, crate::parse::one_of_message(found, options));
    }
    fn finite(&mut self, key: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.push(key, format!("expected a finite number, found {}", num(v)));
            false
        }
    }
    fn positive(&mut self, key: &str, v: f64) -> bool {
        if v.is_finite() && v > 0.0 {
            true
        } else {
            self.push(
                key,
                format!("expected a finite number > 0, found {}", num(v)),
            );
            false
        }
    }
    fn range(&mut self, key: &str, v: f64, lo: f64, hi: f64, unit: &str) -> bool {
        if v.is_finite() && v >= lo && v <= hi {
            true
        } else {
            self.push(
                key,
                format!("expected {lo} to {hi} {unit}, found {}", num(v)),
            );
            false
        }
    }
    /// `k` plant steps of `dt` make `period`, k ≥ 1 whole.
    fn multiple(&mut self, key: &str, period: f64, dt: f64) -> usize {
        if !(period.is_finite() && period > 0.0 && dt > 0.0) {
            self.push(
                key,
                format!("expected a finite number > 0, found {}", num(period)),
            );
            return 1;
        }
        let k = (period / dt).round();
        if k < 1.0 || ((k * dt - period) / period).abs() > 1e-9 {
            self.push(
                key,
                format!(
                    "expected a whole multiple of run.dt-s = {dt}, found {}",
                    num(period)
                ),
            );
            return 1;
        }
        k as usize
    }
}

/// Loads a scenario file with `--set` overrides and validates it.
pub fn load_scenario(path: &Path, overrides: &[String]) -> Result<Settings, LoadError> {
    let bytes = std::fs::read(path).map_err(|source| LoadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let text = crate::parse::utf8_text(&bytes).map_err(|p| LoadError::Invalid {
        path: path.to_path_buf(),
        problems: vec![p],
    })?;
    parse_scenario(text, path, overrides)
}

/// Parses and validates scenario text; `path` locates the vehicle file and names the file in errors.
pub fn parse_scenario(
    text: &str,
    path: &Path,
    overrides: &[String],
) -> Result<Settings, LoadError> {
    let invalid = |problems| LoadError::Invalid {
        path: path.to_path_buf(),
        problems,
    };
    let (file, doc): (ScenarioFile, toml::Table) =
        crate::parse::deserialize_all(text, overrides).map_err(invalid)?;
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
    validate(
        file,
        Some(text),
        Some(&doc),
        path,
        name,
        vehicle_path,
        vehicle,
    )
}

#[allow(clippy::too_many_arguments)]
fn validate(
    f: ScenarioFile,
    text: Option<&str>,
    doc: Option<&toml::Table>,
    path: &Path,
    name: String,
    vehicle_path: PathBuf,
    vehicle: Vehicle,
) -> Result<Settings, LoadError> {
    let mut c = Checker {
        text,
        doc,
        problems: Vec::new(),
    };
    // [run]
    let r = &f.run;
    c.positive("run.t-final-s", r.t_final_s);
    let dt_ok = c.positive("run.dt-s", r.dt_s);
    if dt_ok && r.dt_s > 0.05 {
        c.push(
            "run.dt-s",
            format!(
                "expected at most 0.05 s (RK4 on the 109 rad/s elastic mode), found {}",
                r.dt_s
            ),
        );
    }
    let dt = if dt_ok { r.dt_s } else { 1e-3 };
    let control_every = c.multiple("run.control-period-s", r.control_period_s.unwrap_or(dt), dt);
    let record_every = c.multiple("run.record-period-s", r.record_period_s, dt);
    periods_inside_run(&mut c, r);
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
    // [initial]
    let i = &f.initial;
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
    // [reference]
    let rf = &f.reference;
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
    // [limits]
    let l = &f.limits;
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
    // [envelope]
    let e = &f.envelope;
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

    // trim at the initial condition (needed for the stability check and the initial state)
    let trim_result = if i.velocity_ft_s.is_finite() && i.altitude_ft.is_finite() {
        match trim(
            &vehicle,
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

    if let Some(t) = &trim_result {
        envelope_contains_start(&mut c, t, i, rf, e);
    }

    // [controller]
    unused_controller_tables(&mut c, &f.controller);
    let controller = controller_choice(
        &f.controller,
        r.t_final_s,
        &mut c,
        &vehicle,
        trim_result.as_ref(),
    );
    crate::baselines::check_tables_and_observers(&f, &mut c);
    // [observer]
    let t_pred = |ch: Channel| match &controller {
        Some(ControllerChoice::Smpc { params, .. }) => params.gains(ch).t_pred,
        _ => hsv_elm::nominal_prediction_horizon(ch),
    };
    let observers = [
        observer_params("v", Channel::V, &f.observer.v, t_pred(Channel::V), &mut c),
        observer_params(
            "gamma",
            Channel::Gamma,
            &f.observer.gamma,
            t_pred(Channel::Gamma),
            &mut c,
        ),
        observer_params(
            "alpha",
            Channel::Alpha,
            &f.observer.alpha,
            t_pred(Channel::Alpha),
            &mut c,
        ),
        observer_params("q", Channel::Q, &f.observer.q, t_pred(Channel::Q), &mut c),
    ];
    // [[uncertainty]], [[disturbance]]
    let mut perturbations = Perturbations::default();
    for (n, u) in f.uncertainty.iter().enumerate() {
        let key = |k: &str| format!("uncertainty[{n}].{k}");
        window(
            &mut c,
            &key("t-start-s"),
            &key("t-end-s"),
            u.t_start_s,
            u.t_end_s,
            r.t_final_s,
        );
        for (k, v) in [
            ("lift", u.lift),
            ("drag", u.drag),
            ("thrust", u.thrust),
            ("moment", u.moment),
        ] {
            c.range(&key(k), v, 0.0, 10.0, "(factor)");
        }
        perturbations.scaling.push(ScalingWindow {
            t_start: u.t_start_s,
            t_end: u.t_end_s,
            scale: CoefficientScaling {
                lift: u.lift,
                drag: u.drag,
                thrust: u.thrust,
                moment: u.moment,
            },
        });
    }
    for (n, d) in f.disturbance.iter().enumerate() {
        let key = |k: &str| format!("disturbance[{n}].{k}");
        window(
            &mut c,
            &key("t-start-s"),
            &key("t-end-s"),
            d.t_start_s,
            d.t_end_s,
            r.t_final_s,
        );
        let channel = match d.channel.as_str() {
            "v" => Some(DisturbedChannel::V),
            "gamma" => Some(DisturbedChannel::Gamma),
            "q" => Some(DisturbedChannel::Q),
            other => {
                c.one_of(&key("channel"), other, &["v", "gamma", "q"]);
                None
            }
        };
        c.finite(&key("scale"), d.scale);
        c.finite(&key("amplitude"), d.amplitude);
        c.finite(&key("omega-rad-s"), d.omega_rad_s);
        c.finite(&key("phase-rad"), d.phase_rad);
        c.finite(&key("slope"), d.slope);
        let shape = match d.shape.as_str() {
            "constant" => Some(DisturbanceShape::Constant {
                value: d.scale * d.amplitude,
            }),
            "sine" => Some(DisturbanceShape::Sine {
                amplitude: d.scale * d.amplitude,
                omega: d.omega_rad_s,
                phase: d.phase_rad,
            }),
            "ramp" => Some(DisturbanceShape::Ramp {
                slope: d.scale * d.slope,
            }),
            other => {
                c.one_of(&key("shape"), other, &["constant", "sine", "ramp"]);
                None
            }
        };
        let unused: &[&str] = match d.shape.as_str() {
            "constant" => &["omega-rad-s", "phase-rad", "slope"],
            "sine" => &["slope"],
            "ramp" => &["amplitude", "omega-rad-s", "phase-rad"],
            _ => &[],
        };
        c.unused(
            &format!("disturbance[{n}]"),
            unused,
            &format!("for shape `{}`", d.shape),
        );
        if let (Some(channel), Some(shape)) = (channel, shape) {
            perturbations.disturbances.push(DisturbanceTerm {
                channel,
                t_start: d.t_start_s,
                t_end: d.t_end_s,
                shape,
            });
        }
    }

    // [noise]
    let nf = &f.noise;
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

    if !c.problems.is_empty() {
        return Err(LoadError::Invalid {
            path: path.to_path_buf(),
            problems: c.problems,
        });
    }
    let trim = trim_result.expect("trim present when no problem was found");
    Ok(Settings {
        name,
        path: Some(path.to_path_buf()),
        vehicle_path,
        vehicle,
        seed: f.seed,
        t_final: r.t_final_s,
        dt,
        control_every,
        record_every,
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
        limits: InputLimits {
            phi: (l.phi_min, l.phi_max),
            delta_e: (
                l.delta_e_min_deg.to_radians(),
                l.delta_e_max_deg.to_radians(),
            ),
        },
        envelope: Envelope {
            v: (e.velocity_min_ft_s, e.velocity_max_ft_s),
            h: (e.altitude_min_ft, e.altitude_max_ft),
            alpha_abs: e.alpha_max_abs_deg.to_radians(),
            gamma_abs: e.gamma_max_abs_deg.to_radians(),
            q_abs: e.q_max_abs_deg_s.to_radians(),
        },
        controller: controller.expect("controller present when no problem was found"),
        observers,
        perturbations,
        noise: RigidState {
            v: nf.v_ft_s,
            gamma: nf.gamma_deg.to_radians(),
            h: nf.h_ft,
            alpha: nf.alpha_deg.to_radians(),
            q: nf.q_deg_s.to_radians(),
        },
    })
}

fn window(c: &mut Checker, k0: &str, k1: &str, t0: f64, t1: f64, t_final: f64) {
    if !(t0.is_finite() && t0 >= 0.0) {
        c.push(k0, format!("expected a finite time >= 0 s, found {t0}"));
        return;
    }
    if t0.is_finite() && t_final.is_finite() && t0 >= t_final {
        c.push(
            k0,
            format!(
                "expected a start inside the run (before run.t-final-s = {t_final}), found {t0}"
            ),
        );
    }
    if t1.is_nan() || t1 <= t0 {
        c.push(
            k1,
            format!("expected an end after the start {t0} s, found {t1}"),
        );
    }
}

fn observer_params(
    name: &str,
    channel: Channel,
    o: &file::ObserverFile,
    t_pred: f64,
    c: &mut Checker,
) -> ObserverParams {
    let key = |k: &str| format!("observer.{name}.{k}");
    let Some(kind) = ObserverKind::from_name(&o.kind) else {
        c.one_of(&key("kind"), &o.kind, &["none", "elm", "rbf", "eso"]);
        return ObserverParams::None;
    };
    // keys that belong to another kind are an error, not silently ignored
    let given: [(&str, bool, &[ObserverKind]); 12] = [
        ("hidden", o.hidden.is_some(), &[ObserverKind::Elm]),
        (
            "learning-rate",
            o.learning_rate.is_some(),
            &[ObserverKind::Elm, ObserverKind::Rbf],
        ),
        ("input-scale", o.input_scale.is_some(), &[ObserverKind::Elm]),
        (
            "weight-range",
            o.weight_range.is_some(),
            &[ObserverKind::Elm],
        ),
        ("bias-range", o.bias_range.is_some(), &[ObserverKind::Elm]),
        ("beta0", o.beta0.is_some(), &[ObserverKind::Elm]),
        (
            "leakage",
            o.leakage.is_some(),
            &[ObserverKind::Elm, ObserverKind::Rbf],
        ),
        ("beta-bound", o.beta_bound.is_some(), &[ObserverKind::Elm]),
        ("centres", o.centres.is_some(), &[ObserverKind::Rbf]),
        ("e-range", o.e_range.is_some(), &[ObserverKind::Rbf]),
        ("width", o.width.is_some(), &[ObserverKind::Rbf]),
        (
            "bandwidth-rad-s",
            o.bandwidth_rad_s.is_some(),
            &[ObserverKind::Eso],
        ),
    ];
    for (k, present, kinds) in given {
        if present && !kinds.contains(&kind) {
            c.push(
                &key(k),
                format!("not a parameter of observer kind `{}`", kind.name()),
            );
        }
    }
    let p = match kind {
        ObserverKind::None => ObserverParams::None,
        ObserverKind::Elm => {
            let mut p = hsv_elm::ElmParams::for_channel(channel, t_pred);
            p.hidden = o.hidden.unwrap_or(p.hidden);
            // the documented default η = η_crit(n, T) follows an overridden n
            p.learning_rate = o
                .learning_rate
                .unwrap_or_else(|| hsv_elm::critical_learning_rate(p.hidden, t_pred));
            p.input_scale = o.input_scale.unwrap_or(p.input_scale);
            p.weight_range = o.weight_range.unwrap_or(p.weight_range);
            p.bias_range = o.bias_range.unwrap_or(p.bias_range);
            p.beta0 = o.beta0.unwrap_or(p.beta0);
            p.leakage = o.leakage.unwrap_or(p.leakage);
            p.beta_bound = o.beta_bound.or(p.beta_bound);
            ObserverParams::Elm(p)
        }
        ObserverKind::Rbf => {
            let mut p = hsv_observers::RbfParams::for_channel(channel, t_pred);
            p.centres = o.centres.unwrap_or(p.centres);
            p.e_range = o.e_range.unwrap_or(p.e_range);
            p.width = o.width.unwrap_or(p.width);
            // the documented default η = η_crit(centres, T) follows overridden centres and widths
            p.learning_rate = o
                .learning_rate
                .unwrap_or_else(|| p.critical_learning_rate(t_pred));
            p.leakage = o.leakage.unwrap_or(p.leakage);
            ObserverParams::Rbf(p)
        }
        ObserverKind::Eso => {
            let mut p = hsv_observers::EsoParams::for_channel(channel, t_pred);
            p.bandwidth = o.bandwidth_rad_s.unwrap_or(p.bandwidth);
            ObserverParams::Eso(p)
        }
    };
    if let Err(e) = p.check() {
        c.push(&format!("observer.{name}"), e.to_string());
    }
    p
}

pub(crate) fn td_params(key: &str, t: &file::TdFile, c: &mut Checker) -> DifferentiatorParams {
    match t.kind.as_str() {
        "arctan" => c.unused(key, &["tau-s"], "for the arctan differentiator"),
        "first-order" => c.unused(
            key,
            &["r", "a1", "b1", "a2", "b2"],
            "for the first-order differentiator",
        ),
        _ => {}
    }
    match t.kind.as_str() {
        "arctan" => {
            for (k, v) in [
                ("r", t.r),
                ("a1", t.a1),
                ("b1", t.b1),
                ("a2", t.a2),
                ("b2", t.b2),
            ] {
                c.positive(&format!("{key}.{k}"), v);
            }
            DifferentiatorParams::Arctan(TdParams {
                r: t.r,
                a1: t.a1,
                b1: t.b1,
                a2: t.a2,
                b2: t.b2,
            })
        }
        "first-order" => {
            c.positive(&format!("{key}.tau-s"), t.tau_s);
            DifferentiatorParams::FirstOrder { tau: t.tau_s }
        }
        other => {
            c.one_of(&format!("{key}.kind"), other, &["arctan", "first-order"]);
            DifferentiatorParams::default()
        }
    }
}

fn controller_choice(
    f: &file::ControllerFile,
    t_final: f64,
    c: &mut Checker,
    vehicle: &Vehicle,
    trim: Option<&Trim>,
) -> Option<ControllerChoice> {
    match f.kind.as_str() {
        "smpc" => {
            let Some(s) = &f.smpc else {
                c.push(
                    "controller.smpc",
                    "controller.kind = \"smpc\" needs a [controller.smpc] table".into(),
                );
                return None;
            };
            let model = NominalModel::new(vehicle.clone());
            let x0 = trim.map(|t| hsv_dynamics::rigid(&t.state()));
            let gains = |name: &str, g: &file::GainsFile, weighted: bool, c: &mut Checker| {
                let key = |k: &str| format!("controller.smpc.{name}.{k}");
                c.range(&key("c"), g.c, 1e-6, 1e3, "1/s");
                c.range(&key("t-s"), g.t_s, 1e-4, 1e3, "s");
                let r = match (g.r, g.lambda, weighted) {
                    (Some(_), Some(_), _) => {
                        c.push(&key("lambda"), "give either r or lambda, not both".into());
                        0.0
                    }
                    (None, None, _) => 0.0,
                    (r, lambda, false) => {
                        let given = if lambda.is_some() { "lambda" } else { "r" };
                        debug_assert!(r.is_some() || lambda.is_some());
                        c.push(
                            &key(given),
                            format!("channel {name} has no control weight (only v and q do)"),
                        );
                        0.0
                    }
                    (Some(r), None, true) => {
                        if !(r.is_finite() && r >= 0.0) {
                            c.push(
                                &key("r"),
                                format!("expected a finite number >= 0, found {r}"),
                            );
                        }
                        r
                    }
                    (None, Some(l), true) => {
                        if !(l.is_finite() && l >= 0.0) {
                            c.push(
                                &key("lambda"),
                                format!("expected a finite number >= 0, found {l}"),
                            );
                        }
                        // R = λ T² g² at the initial condition (paper §4.3)
                        match (&x0, trim) {
                            (Some(x0), Some(t)) => {
                                let gg = if name == "v" {
                                    hsv_core::ControlModel::velocity(&model, x0, t.delta_e).g
                                } else {
                                    hsv_core::ControlModel::pitch(&model, x0, t.phi).g
                                };
                                l * g.t_s * g.t_s * gg * gg
                            }
                            _ => 0.0,
                        }
                    }
                };
                ChannelGains {
                    c: g.c,
                    t_pred: g.t_s,
                    r,
                }
            };
            let params = SmpcParams {
                v: gains("v", &s.v, true, c),
                h: gains("h", &s.h, false, c),
                gamma: gains("gamma", &s.gamma, false, c),
                alpha: gains("alpha", &s.alpha, false, c),
                q: gains("q", &s.q, true, c),
                td: [
                    td_params("controller.smpc.td.gamma", &s.td.gamma, c),
                    td_params("controller.smpc.td.alpha", &s.td.alpha, c),
                    td_params("controller.smpc.td.q", &s.td.q, c),
                ],
                bumpless_start: s.bumpless_start,
            };
            if let (Some(x0), Some(t)) = (&x0, trim) {
                for e in params.stability_violations(&model, x0, t.phi, t.delta_e) {
                    let channel = match &e {
                        hsv_smpc::SmpcError::Stability { channel, .. } => *channel,
                        _ => "v",
                    };
                    let gains = if channel == "v" { &s.v } else { &s.q };
                    let leaf = if gains.lambda.is_some() {
                        "lambda"
                    } else {
                        "r"
                    };
                    c.push(&format!("controller.smpc.{channel}.{leaf}"), e.to_string());
                }
            }
            Some(ControllerChoice::Smpc {
                params,
                elevator_low_pass_tau: elevator_tau(f, c),
            })
        }
        "tsmc" => {
            let params = crate::baselines::tsmc_params(&f.tsmc.clone().unwrap_or_default(), c);
            Some(ControllerChoice::Tsmc {
                params,
                elevator_low_pass_tau: elevator_tau(f, c),
            })
        }
        "ppc-bsc" => {
            let params =
                crate::baselines::ppc_bsc_params(&f.ppc_bsc.clone().unwrap_or_default(), c);
            Some(ControllerChoice::PpcBsc {
                params,
                elevator_low_pass_tau: elevator_tau(f, c),
            })
        }
        "open-loop" => {
            let steps = f
                .open_loop
                .as_ref()
                .map(|o| {
                    o.elevator_step
                        .iter()
                        .enumerate()
                        .map(|(n, s)| {
                            let k =
                                |x: &str| format!("controller.open-loop.elevator-step[{n}].{x}");
                            c.finite(&k("t-start-s"), s.t_start_s);
                            c.finite(&k("t-end-s"), s.t_end_s);
                            if s.t_start_s.is_finite() && s.t_end_s.is_finite() {
                                window(
                                    c,
                                    &k("t-start-s"),
                                    &k("t-end-s"),
                                    s.t_start_s,
                                    s.t_end_s,
                                    t_final,
                                );
                            }
                            c.range(&k("amplitude-deg"), s.amplitude_deg, -20.0, 20.0, "deg");
                            (s.t_start_s, s.t_end_s, s.amplitude_deg.to_radians())
                        })
                        .collect()
                })
                .unwrap_or_default();
            Some(ControllerChoice::OpenLoop {
                elevator_steps: steps,
            })
        }
        other => {
            c.one_of("controller.kind", other, CONTROLLER_KINDS);
            None
        }
    }
}

/// The δe⁻ of f_γ: `None` for the trim elevator, `Some(τ)` for the low-pass.
fn elevator_tau(f: &file::ControllerFile, c: &mut Checker) -> Option<f64> {
    match f.elevator_reference.as_str() {
        "trim" => {
            c.unused(
                "controller",
                &["elevator-reference-tau-s"],
                "with elevator-reference = \"trim\"",
            );
            None
        }
        "low-pass" => {
            c.positive(
                "controller.elevator-reference-tau-s",
                f.elevator_reference_tau_s,
            );
            Some(f.elevator_reference_tau_s)
        }
        other => {
            c.one_of(
                "controller.elevator-reference",
                other,
                &["trim", "low-pass"],
            );
            None
        }
    }
}

/// The controller kinds a scenario may name.
const CONTROLLER_KINDS: &[&str] = &["smpc", "tsmc", "ppc-bsc", "open-loop"];

/// Upper bound of the φ limits [-]: spec §5 saturates at 0 ≤ φ ≤ 1 and notes Case 3 would need
/// φ ≈ 1.5 at k = 1; 2 leaves room for such experiments and rejects typos like 10.
const PHI_LIMIT_MAX: f64 = 2.0;

/// The control and record periods are no longer than the run.
fn periods_inside_run(c: &mut Checker, r: &file::RunFile) {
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
    c: &mut Checker,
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

/// Gain tables of a controller kind other than the chosen one are rejected, not ignored.
fn unused_controller_tables(c: &mut Checker, f: &file::ControllerFile) {
    if !CONTROLLER_KINDS.contains(&f.kind.as_str()) {
        return; // reported as an unknown kind
    }
    for (kind, table) in [("smpc", "smpc"), ("open-loop", "open-loop")] {
        if f.kind != kind {
            c.unused(
                "controller",
                &[table],
                &format!("with controller.kind = \"{}\"", f.kind),
            );
        }
    }
}

/// A number for a message: plain in [1e-4, 1e9), exponent form outside (1e300 is not 301 digits).
fn num(v: f64) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e9).contains(&v.abs()) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}
