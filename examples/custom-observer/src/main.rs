//! A researcher's own disturbance observer, plugged into the paper's SMPC loop through the
//! `hsv_core::Observer` trait, and run on Case 2 beside the built-in ones — the way a user extends
//! hsv without touching the library crates.
//!
//! The observer is the classic nonlinear disturbance observer (NDO) of W.-H. Chen, "Disturbance
//! observer based control for nonlinear systems", IEEE/ASME Trans. Mechatronics 9(4), 2004, for a
//! channel ż = f + g·u + D (spec `fahv-model.md` §4):
//!
//!   D̂ = p + L·z,   ṗ = −L·p − L·(L·z + f + g·u)   ⇒   dD̂/dt = L·(D − D̂),
//!
//! a first-order lag of the true lumped disturbance with bandwidth L [rad/s]. The controller hands
//! every observer the channel's `ChannelSignals`: here `z` (the measured channel state) and
//! `model_rate` (= f + g·u of the nominal model at the applied input).
//!
//! What it shows on Case 2: an NDO in the V and q channels cuts the velocity RMSE about 4× at
//! L = 5/T; in every channel it destabilises the loop (see the comment in `main`).
//!
//! Run: `cargo run --release -p hsv-example-custom-observer [-- SCENARIO]` (default
//! `scenarios/case2-uncertainty.toml`).

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use hsv_core::{BoxedChannelObserver, ChannelSignals, NoObserver, Observer};
use hsv_dynamics::NominalModel;
use hsv_scenario::runner::build_controller;
use hsv_scenario::settings::ControllerChoice;
use hsv_scenario::{Settings, load_scenario, run_with, workspace_root};
use hsv_smpc::{ElevatorReference, SmpcController};

/// The NDO of one channel (module docs).
struct Ndo {
    /// Observer bandwidth L [rad/s].
    l: f64,
    /// Internal state p [unit of D].
    p: f64,
    /// Whether p has been initialised (D̂ = 0 on the first update).
    set: bool,
}

impl Ndo {
    fn new(l: f64) -> Self {
        Ndo {
            l,
            p: 0.0,
            set: false,
        }
    }
}

impl Observer for Ndo {
    type Input = ChannelSignals;
    type Estimate = f64;
    fn update(&mut self, dt: f64, i: &ChannelSignals) -> f64 {
        if !self.set {
            self.p = -self.l * i.z;
            self.set = true;
        }
        let d_hat = self.p + self.l * i.z;
        self.p += dt * (-self.l * d_hat - self.l * i.model_rate);
        self.p + self.l * i.z
    }
    fn reset(&mut self) {
        self.set = false;
    }
}

/// SMPC with an NDO in the channels `on` (V, γ, α, q), bandwidth L_z = k / T_z (T_z the channel's
/// SMPC horizon), and no observer in the others.
fn smpc_with_ndo(s: &Settings, k: f64, on: [bool; 4]) -> Result<SmpcController<NominalModel>> {
    let ControllerChoice::Smpc {
        params,
        elevator_low_pass_tau,
    } = &s.controller
    else {
        bail!("{}: the example needs an SMPC scenario", s.name);
    };
    let t = [params.v, params.gamma, params.alpha, params.q].map(|g| g.t_pred);
    let mut i = 0;
    let observers: [BoxedChannelObserver; 4] = t.map(|t| {
        i += 1;
        if on[i - 1] {
            Box::new(Ndo::new(k / t)) as BoxedChannelObserver
        } else {
            Box::new(NoObserver)
        }
    });
    let eref = match elevator_low_pass_tau {
        None => ElevatorReference::Fixed(s.trim.delta_e),
        Some(tau) => ElevatorReference::LowPass {
            tau: *tau,
            value: s.trim.delta_e,
        },
    };
    Ok(SmpcController::new(
        NominalModel::new(s.vehicle.clone()),
        params,
        observers,
        eref,
    )?)
}

fn main() -> Result<()> {
    let path = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("scenarios/case2-uncertainty.toml"));
    let load = |set: &[String]| {
        load_scenario(&path, set).with_context(|| format!("loading {}", path.display()))
    };
    println!(
        "{:<22} {:>12} {:>12} {:>10}  ended",
        "observer", "e_V [ft/s]", "e_h [ft]", "RMS s_h"
    );
    let mut rows = Vec::new();
    for kind in ["none", "elm", "rbf", "eso"] {
        let set: Vec<String> = ["v", "gamma", "alpha", "q"]
            .iter()
            .map(|c| format!("observer.{c}.kind={kind}"))
            .collect();
        let s = load(&set)?;
        let mut c = build_controller(&s)?;
        rows.push((format!("built-in {kind}"), run_with(&s, c.as_mut())));
    }
    let s = load(&[])?;
    // In the flight-path channel a model-based observer tracks D_γ, which holds the elevator lift
    // q̄S·CL_δe·(δe − δe⁻)/(mV): estimating it quickly feeds δe back into α_d, the fast positive
    // loop of spec §4, and the "all" rows leave the envelope within seconds (the built-in ESO
    // does the same at its default bandwidth). V and q are safe.
    for (name, on) in [("V,q", [true, false, false, true]), ("all", [true; 4])] {
        for k in [1.0, 5.0] {
            let mut c = smpc_with_ndo(&s, k, on)?;
            rows.push((format!("NDO {name} L={k}/T"), run_with(&s, &mut c)));
        }
    }
    for (label, out) in &rows {
        let m = &out.metrics;
        println!(
            "{label:<22} {:>12.6} {:>12.6} {:>10.4}  {}",
            m.rmse_e_v_ft_s,
            m.rmse_e_h_ft,
            m.rms_s_h_ft.unwrap_or(f64::NAN),
            out.termination.reason()
        );
    }
    Ok(())
}
