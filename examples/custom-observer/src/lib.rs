//! A researcher's own disturbance observer, registered as an observer kind and flown in the
//! paper's SMPC loop on Case 2 beside the built-in ones — the way a user extends hsv without
//! touching its crates (`docs/extending.md`, "An observer").
//!
//! The observer is the classic nonlinear disturbance observer (NDO) of W.-H. Chen, "Disturbance
//! observer based control for nonlinear systems", IEEE/ASME Trans. Mechatronics 9(4), 2004, for a
//! channel ż = f + g·u + D (spec `fahv-model.md` §4):
//!
//!   D̂ = p + L·z,   ṗ = −L·p − L·(L·z + f + g·u)   ⇒   dD̂/dt = L·(D − D̂),
//!
//! a first-order lag of the true lumped disturbance with bandwidth L \[rad/s\]. The controller hands
//! every observer the channel's `ChannelSignals`: here `z` (the measured channel state) and
//! `model_rate` (= f + g·u of the nominal model at the applied input).
//!
//! In a scenario: `[observer.q] kind = "ndo"`, `bandwidth-per-horizon = 5` (L = 5/T_q).
//!
//! Run: `cargo run --release -p hsv-example-custom-observer [-- SCENARIO]` (default
//! `scenarios/case2-uncertainty.toml`); `tests/example.rs` flies it and checks its numbers.

use hsv_core::{BoxedChannelObserver, ChannelSignals, Observer};
use hsv_scenario::{
    BuildError, Checks, ObserverContext, ObserverKind, Registry, RunOutput, load_scenario, run,
};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;

/// The NDO of one channel (module docs).
pub struct Ndo {
    /// Observer bandwidth L \[rad/s\].
    l: f64,
    /// Internal state p \[unit of D\].
    p: f64,
    /// Whether p has been initialised (D̂ = 0 on the first update).
    set: bool,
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

/// `[observer.<channel>]` of `kind = "ndo"`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct NdoFile {
    /// L·T_z, the bandwidth in units of the channel's prediction horizon (default 1).
    #[serde(default = "one")]
    pub bandwidth_per_horizon: f64,
}

fn one() -> f64 {
    1.0
}

/// The NDO as an observer kind: its parameter is L \[rad/s\].
pub struct NdoKind;

impl ObserverKind for NdoKind {
    type File = NdoFile;
    type Params = f64;
    fn validate(f: NdoFile, ctx: &ObserverContext, c: &mut Checks) -> Option<f64> {
        c.range(
            "bandwidth-per-horizon",
            f.bandwidth_per_horizon,
            1e-3,
            1e3,
            "",
        );
        Some(f.bandwidth_per_horizon / ctx.horizon)
    }
    fn build(
        l: &f64,
        _ctx: &ObserverContext,
        _rng: &mut ChaCha8Rng,
    ) -> Result<BoxedChannelObserver, BuildError> {
        Ok(Box::new(Ndo {
            l: *l,
            p: 0.0,
            set: false,
        }))
    }
}

/// hsv's kinds plus the NDO.
pub fn registry() -> Registry {
    hsv_scenario::builtin::registry().observer::<NdoKind>("ndo")
}

/// `--set` overrides that put observer `kind` (with `extra` keys) in the channels `on`.
fn observers(kind: &str, on: &[&str], extra: &[&str]) -> Vec<String> {
    let mut set = Vec::new();
    for ch in on {
        set.push(format!("observer.{ch}.kind={kind}"));
        set.extend(extra.iter().map(|e| format!("observer.{ch}.{e}")));
    }
    set
}

/// The rows of the comparison: (label, `--set` overrides).
pub fn rows() -> Vec<(String, Vec<String>)> {
    let all = ["v", "gamma", "alpha", "q"];
    let mut rows: Vec<(String, Vec<String>)> = ["none", "elm", "rbf", "eso"]
        .iter()
        .map(|k| (format!("built-in {k}"), observers(k, &all, &[])))
        .collect();
    // In the flight-path channel a model-based observer tracks D_γ, which holds the elevator lift
    // q̄S·CL_δe·(δe − δe⁻)/(mV): estimating it quickly feeds δe back into α_d, the fast positive
    // loop of spec §4, and the "all" rows leave the envelope within seconds (the built-in ESO
    // does the same at its default bandwidth). V and q are safe.
    for (name, on) in [("V,q", &["v", "q"][..]), ("all", &all[..])] {
        for k in ["1", "5"] {
            let extra = [format!("bandwidth-per-horizon={k}")];
            let extra: Vec<&str> = extra.iter().map(String::as_str).collect();
            rows.push((format!("NDO {name} L={k}/T"), observers("ndo", on, &extra)));
        }
    }
    rows
}

/// Flies one row.
pub fn fly(path: &std::path::Path, set: &[String]) -> anyhow::Result<RunOutput> {
    let s = load_scenario(path, set)?;
    Ok(run(&s)?)
}
