//! `kind = "smpc"`: the paper's decoupled sliding mode predictive controller (`hsv-smpc`; paper
//! §3.2–3.3, Eq. 14–55; spec `fahv-model.md` §5) with the `[observer.*]` disturbance observers.
//!
//! `[controller.smpc]` holds per channel c \[1/s\] and T \[s\], a control weight on V and q given
//! as `r` or as `lambda` (R = λ T² g² at the initial condition, paper §4.3), the differentiators
//! and `bumpless-start`. The stability condition R ≤ T² g² (spec §4.1–4.2) is checked at the
//! initial trim.

use hsv_core::{Channel, ControlModel};
use hsv_smpc::{ChannelGains, SmpcController, SmpcParams};
use serde::Deserialize;

use crate::checks::Checks;
use crate::registry::{BuildContext, ControllerKind, ScenarioContext};
use crate::td::{TdSetFile, td_set};
use crate::{BoxedFahvController, BuildError};

/// `[controller.smpc]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct SmpcFile {
    /// Velocity channel.
    pub v: GainsFile,
    /// Altitude channel.
    pub h: GainsFile,
    /// Flight-path channel.
    pub gamma: GainsFile,
    /// Angle-of-attack channel.
    pub alpha: GainsFile,
    /// Pitch-rate channel.
    pub q: GainsFile,
    /// Differentiators of γ_d, α_d, q_d.
    #[serde(default)]
    pub td: TdSetFile,
    /// Preset the integrals so the laws start on the trim input (default false: the paper's zero).
    #[serde(default)]
    pub bumpless_start: bool,
}

/// One channel's gains.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct GainsFile {
    /// Integral coefficient c \[1/s\].
    pub c: f64,
    /// Prediction horizon T \[s\].
    pub t_s: f64,
    /// Control weight R (V and q channels; give `r` or `lambda`, not both).
    #[serde(default)]
    pub r: Option<f64>,
    /// R as a fraction of T²g² at the initial condition (paper §4.3: 0.01 ≤ λ ≤ 0.1).
    #[serde(default)]
    pub lambda: Option<f64>,
}

/// The SMPC kind.
#[derive(Debug, Clone, Copy)]
pub struct Smpc;

fn gains(
    name: &str,
    g: &GainsFile,
    weighted: bool,
    ctx: &ScenarioContext<'_>,
    c: &mut Checks,
) -> ChannelGains {
    let key = |k: &str| format!("{name}.{k}");
    c.range(&key("c"), g.c, 1e-6, 1e3, "1/s");
    c.range(&key("t-s"), g.t_s, 1e-4, 1e3, "s");
    let r = match (g.r, g.lambda, weighted) {
        (Some(_), Some(_), _) => {
            c.push(&key("lambda"), "give either r or lambda, not both".into());
            0.0
        }
        (None, None, _) => 0.0,
        (r, _, false) => {
            let given = if r.is_some() { "r" } else { "lambda" };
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
            match ctx.trim {
                Some(t) => {
                    let model = hsv_dynamics::NominalModelRef(ctx.vehicle);
                    let x0 = hsv_dynamics::rigid(&t.state());
                    let gg = if name == "v" {
                        model.velocity(&x0, t.delta_e).g
                    } else {
                        model.pitch(&x0, t.phi).g
                    };
                    l * g.t_s * g.t_s * gg * gg
                }
                None => 0.0,
            }
        }
    };
    ChannelGains {
        c: g.c,
        t_pred: g.t_s,
        r,
    }
}

impl ControllerKind for Smpc {
    type File = SmpcFile;
    type Params = SmpcParams;
    const TABLE_REQUIRED: bool = true;
    const USES_OBSERVERS: bool = true;

    fn validate(s: SmpcFile, ctx: &ScenarioContext<'_>, c: &mut Checks) -> Option<SmpcParams> {
        let params = SmpcParams {
            v: gains("v", &s.v, true, ctx, c),
            h: gains("h", &s.h, false, ctx, c),
            gamma: gains("gamma", &s.gamma, false, ctx, c),
            alpha: gains("alpha", &s.alpha, false, ctx, c),
            q: gains("q", &s.q, true, ctx, c),
            td: td_set("td", &s.td, c),
            bumpless_start: s.bumpless_start,
        };
        if let Some(t) = ctx.trim {
            let model = hsv_dynamics::NominalModelRef(ctx.vehicle);
            let x0 = hsv_dynamics::rigid(&t.state());
            for e in params.stability_violations(&model, &x0, t.phi, t.delta_e) {
                let channel = match &e {
                    hsv_smpc::SmpcError::Stability { channel, .. } => *channel,
                    _ => "v",
                };
                let g = if channel == "v" { &s.v } else { &s.q };
                let leaf = if g.lambda.is_some() { "lambda" } else { "r" };
                c.push(&format!("{channel}.{leaf}"), e.to_string());
            }
        }
        Some(params)
    }

    fn build(
        params: &SmpcParams,
        ctx: &mut BuildContext<'_>,
    ) -> Result<BoxedFahvController, BuildError> {
        let observers = ctx.take_observers()?;
        Ok(Box::new(SmpcController::new(
            ctx.nominal_model(),
            params,
            observers,
            ctx.elevator_reference,
        )?))
    }

    fn horizon(params: &SmpcParams, channel: Channel) -> Option<f64> {
        Some(params.gains(channel).t_pred)
    }

    fn at_equilibrium(params: &SmpcParams) -> SmpcParams {
        SmpcParams {
            bumpless_start: true,
            ..*params
        }
    }
}
