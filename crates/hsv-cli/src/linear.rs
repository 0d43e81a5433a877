//! `hsv trim` and `hsv linearize`.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;
use hsv_aero::{CoefficientScaling, Vehicle};
use hsv_core::Command as Input;
use hsv_dynamics::{FahvPlant, idx, linearize, trim};
use hsv_scenario::linear::{Cplx, report_of_linearization, trim_report};
use hsv_scenario::load_vehicle;

/// Arguments of `hsv trim`.
#[derive(Args)]
pub struct TrimArgs {
    /// Vehicle file.
    #[arg(long)]
    vehicle: PathBuf,
    /// Velocity [ft/s].
    #[arg(long)]
    velocity: f64,
    /// Altitude [ft].
    #[arg(long)]
    altitude: f64,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// `hsv trim`.
pub fn trim_cmd(a: TrimArgs) -> Result<ExitCode> {
    let veh = load_vehicle(&a.vehicle)?;
    let rep = trim_report(&veh, a.velocity, a.altitude)?;
    if a.json {
        hsv_scenario::outln!("{}", serde_json::to_string_pretty(&rep)?);
    } else {
        hsv_scenario::outln!(
            "trim of {} at V = {} ft/s, h = {} ft",
            rep.vehicle,
            a.velocity,
            a.altitude
        );
        hsv_scenario::outln!("  alpha   = {:.6} deg", rep.alpha_deg);
        hsv_scenario::outln!("  delta_e = {:.6} deg", rep.delta_e_deg);
        hsv_scenario::outln!("  phi     = {:.6}", rep.phi);
        hsv_scenario::outln!(
            "  eta     = [{:.6}, {:.6}, {:.6}]",
            rep.eta[0],
            rep.eta[1],
            rep.eta[2]
        );
        hsv_scenario::outln!(
            "  residual (dV/dt, dgamma/dt, dq/dt) = ({:.2e}, {:.2e}, {:.2e}); max |dx/dt| = {:.2e}; {} Newton iterations",
            rep.residual[0],
            rep.residual[1],
            rep.residual[2],
            rep.max_abs_state_derivative,
            rep.iterations
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// Arguments of `hsv linearize`.
#[derive(Args)]
pub struct LinearizeArgs {
    /// Vehicle file.
    #[arg(long)]
    vehicle: PathBuf,
    /// Velocity [ft/s] (trim point, or the V of --state when omitted there).
    #[arg(long)]
    velocity: f64,
    /// Altitude [ft].
    #[arg(long)]
    altitude: f64,
    /// Linearize at the level trim (default when --state is not given).
    #[arg(long)]
    at_trim: bool,
    /// Full state, 11 comma-separated values in the order v,gamma,h,alpha,q,eta1,eta1_dot,eta2,eta2_dot,eta3,eta3_dot [ft, ft/s, rad, rad/s].
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    state: Option<Vec<f64>>,
    /// Input phi,delta_e [-, rad].
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    input: Option<Vec<f64>>,
    /// A scenario whose `[actuator.*]` augment the plant: A and B of the FAHV behind its actuators
    /// (states after the FAHV's: delta_e_act, delta_e_act_rate, phi_act; inputs the commands).
    #[arg(long)]
    scenario: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// The augmented Jacobians of the FAHV behind actuators at rest on the input.
struct Augmented {
    u: Input,
}

impl hsv_actuators::ActuatedVisitor for Augmented {
    type Output = (nalgebra::DMatrix<f64>, nalgebra::DMatrix<f64>, Vec<f64>);
    fn visit<const N: usize>(
        self,
        plant: hsv_actuators::ActuatedFahv<N>,
        x0: [f64; N],
    ) -> Self::Output {
        let (a, b) = hsv_actuators::jacobians(&plant, 0.0, &x0, &self.u);
        (a, b, x0.to_vec())
    }
}

fn fmt_c(c: &Cplx) -> String {
    if c.im.abs() < 1e-12 {
        format!("{:.6}", c.re)
    } else {
        format!(
            "{:.6} {} {:.6}i",
            c.re,
            if c.im < 0.0 { "-" } else { "+" },
            c.im.abs()
        )
    }
}

/// The operating point of `hsv linearize`: the given --state and --input, or the level trim.
fn operating_point(a: &LinearizeArgs, veh: &Vehicle) -> Result<([f64; 11], Input)> {
    let point = match (&a.state, &a.input) {
        (Some(s), Some(i)) if !a.at_trim => {
            if s.len() != 11 {
                bail!(
                    "--state needs 11 values (state order {:?}), found {}",
                    idx::NAMES,
                    s.len()
                );
            }
            if i.len() != 2 {
                bail!(
                    "--input needs 2 values (phi, delta_e [rad]), found {}",
                    i.len()
                );
            }
            if s.iter().chain(i).any(|v| !v.is_finite()) {
                bail!("--state and --input values must be finite");
            }
            let mut x = [0.0; 11];
            x.copy_from_slice(s);
            (
                x,
                Input {
                    phi: i[0],
                    delta_e: i[1],
                },
            )
        }
        (None, None) => {
            let t = trim(veh, &CoefficientScaling::NOMINAL, a.velocity, a.altitude)
                .context("trimming for --at-trim")?;
            (t.state(), t.input())
        }
        _ => bail!("give both --state and --input, or neither (then the trim point is used)"),
    };
    Ok(point)
}

/// `hsv linearize`.
pub fn linearize_cmd(a: LinearizeArgs) -> Result<ExitCode> {
    let veh = load_vehicle(&a.vehicle)?;
    let (x, u) = operating_point(&a, &veh)?;
    let plant = FahvPlant::nominal(veh.clone());
    let mut names: Vec<&'static str> = idx::NAMES.to_vec();
    let (lin_a, lin_b, state) = match &a.scenario {
        None => {
            let lin = linearize(&plant, 0.0, &x, &u);
            (lin.a, lin.b, x.to_vec())
        }
        Some(path) => {
            let s = hsv_scenario::load_scenario(path, &[])?;
            if !s.actuators.any() {
                bail!(
                    "{} has no [actuator.elevator] or [actuator.throttle]",
                    path.display()
                );
            }
            names.extend(s.actuators.names());
            hsv_actuators::with_actuated(plant, s.actuators, &x, &u, Augmented { u })?
        }
    };
    let lin = hsv_dynamics::Linearization { a: lin_a, b: lin_b };
    let rep = report_of_linearization(&veh.name, names.clone(), &lin, state, &u);
    if a.json {
        hsv_scenario::outln!("{}", serde_json::to_string_pretty(&rep)?);
        return Ok(ExitCode::SUCCESS);
    }
    hsv_scenario::outln!(
        "linearization of {} (state order: {})",
        rep.vehicle,
        names.join(", ")
    );
    hsv_scenario::outln!("input order: phi, delta_e [rad]; units ft, ft/s, rad, rad/s");
    hsv_scenario::outln!("A =");
    for r in &rep.a {
        hsv_scenario::outln!(
            "  {}",
            r.iter()
                .map(|v| format!("{v:>11.4e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    hsv_scenario::outln!("B =");
    for r in &rep.b {
        hsv_scenario::outln!(
            "  {}",
            r.iter()
                .map(|v| format!("{v:>11.4e}"))
                .collect::<Vec<_>>()
                .join(" ")
        );
    }
    hsv_scenario::outln!("eigenvalues:");
    for e in &rep.eigenvalues {
        hsv_scenario::outln!("  {}", fmt_c(e));
    }
    let zh = (rep.relative_degree_delta_e_to_h, &rep.zeros_delta_e_to_h);
    let zv = (rep.relative_degree_phi_to_v, &rep.zeros_phi_to_v);
    for (name, z) in [("delta_e -> h", zh), ("phi -> V", zv)] {
        match z {
            (Some(r), zs) => {
                hsv_scenario::outln!("zeros of {name} (relative degree {r}):");
                for e in zs {
                    hsv_scenario::outln!("  {}", fmt_c(e));
                }
            }
            (None, _) => hsv_scenario::outln!("{name}: output does not depend on input"),
        }
    }
    Ok(ExitCode::SUCCESS)
}
