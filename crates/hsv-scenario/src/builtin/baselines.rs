//! `kind = "tsmc"` and `kind = "ppc-bsc"`: the paper's baselines of `hsv-baselines` (terminal
//! sliding mode control; prescribed performance control with backstepping), their
//! `[controller.tsmc]` and `[controller.ppc-bsc]` tables and validation (see `docs/baselines.md`
//! and `docs/scenarios.md`).
//!
//! Every key is optional and defaults to `TsmcParams::default()` / `PpcBscParams::default()`; a
//! tuned scenario writes them all. Range problems come from the parameters' own `problems()` and are
//! reported at their key (`controller.tsmc.h.eta`, ...), all together.

use hsv_baselines::{BaselineError, PpcBsc, PpcBscParams, Switching, Tsmc, TsmcGains, TsmcParams};
use serde::Deserialize;

use crate::checks::Checks;
use crate::registry::{BuildContext, ControllerKind, ScenarioContext};
use crate::td::{TdSetFile, td_set};
use crate::{BoxedFahvController, BuildError};

/// `[controller.tsmc]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", default)]
pub struct TsmcFile {
    /// Exponent p of sig^p, 0 < p ≤ 1 (default 0.6).
    pub exponent: Option<f64>,
    /// `"boundary-layer"` (default) or `"sign"`.
    pub switching: Option<String>,
    /// Half-width δ of the linear zone of sig^p \[e/e_ref, dimensionless\], 0 ≤ δ ≤ 10 (default 0:
    /// none).
    pub linear_zone: Option<f64>,
    /// Velocity channel \[ft/s\].
    pub v: TsmcChannelFile,
    /// Altitude \[ft\].
    pub h: TsmcChannelFile,
    /// Flight-path angle \[rad\].
    pub gamma: TsmcChannelFile,
    /// Angle of attack \[rad\].
    pub alpha: TsmcChannelFile,
    /// Pitch rate \[rad/s\].
    pub q: TsmcChannelFile,
    /// Differentiators of γ_d, α_d, q_d.
    pub td: TdSetFile,
}

/// One TSMC channel; units: \[z\] is the channel's unit (ft/s, ft, rad, rad, rad/s).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", default)]
pub struct TsmcChannelFile {
    /// Linear surface gain a \[1/s\].
    pub a: Option<f64>,
    /// Terminal surface gain b \[1/s\].
    pub b: Option<f64>,
    /// Reaching gain k \[1/s\].
    pub k: Option<f64>,
    /// Switching gain η \[z/s\].
    pub eta: Option<f64>,
    /// Boundary-layer width Φ \[z\].
    pub boundary: Option<f64>,
    /// Error scale e_ref of the fractional power \[z\].
    pub error_scale: Option<f64>,
}

/// `[controller.ppc-bsc]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", default)]
pub struct PpcBscFile {
    /// Velocity funnel \[ft/s\].
    pub v: PerformanceFile,
    /// Altitude funnel \[ft\].
    pub h: PerformanceFile,
    /// Flight-path step.
    pub gamma: BacksteppingFile,
    /// Angle-of-attack step.
    pub alpha: BacksteppingFile,
    /// Pitch-rate step.
    pub q: BacksteppingFile,
    /// Differentiators of γ_d, α_d, q_d.
    pub td: TdSetFile,
}

/// A funnel-constrained channel.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", default)]
pub struct PerformanceFile {
    /// Feedback gain k \[1/s\].
    pub k: Option<f64>,
    /// ρ0 \[channel unit\].
    pub rho0: Option<f64>,
    /// ρ∞ \[channel unit\].
    pub rho_inf: Option<f64>,
    /// Decay rate l \[1/s\].
    pub decay_per_s: Option<f64>,
    /// Integral gain k_i \[1/s²\] (default 0: no integral action).
    pub ki: Option<f64>,
}

/// A backstepping step.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case", default)]
pub struct BacksteppingFile {
    /// Feedback gain k \[1/s\].
    pub k: Option<f64>,
}

/// Pushes every problem of a baseline's parameters at its key (relative to the controller's
/// table); differentiator problems are skipped (`td_params` reported them at their own keys).
fn push_problems(c: &mut Checks, problems: Vec<BaselineError>) {
    for p in problems {
        if let BaselineError::InvalidParam { channel, field, .. } = &p {
            let key = if *channel == "all" {
                field.to_string()
            } else {
                format!("{channel}.{field}")
            };
            c.push(&key, p.to_string());
        }
    }
}

/// TSMC parameters from the file (defaults for omitted keys), every problem pushed.
fn tsmc_params(f: &TsmcFile, c: &mut Checks) -> TsmcParams {
    let d = TsmcParams::default();
    let ch = |g: &TsmcChannelFile, d: TsmcGains| TsmcGains {
        a: g.a.unwrap_or(d.a),
        b: g.b.unwrap_or(d.b),
        k: g.k.unwrap_or(d.k),
        eta: g.eta.unwrap_or(d.eta),
        boundary: g.boundary.unwrap_or(d.boundary),
        error_scale: g.error_scale.unwrap_or(d.error_scale),
    };
    let switching = match f.switching.as_deref() {
        None | Some("boundary-layer") => Switching::BoundaryLayer,
        Some("sign") => Switching::Sign,
        Some(other) => {
            c.push(
                "switching",
                format!("expected one of boundary-layer, sign, found `{other}`"),
            );
            d.switching
        }
    };
    let p = TsmcParams {
        v: ch(&f.v, d.v),
        h: ch(&f.h, d.h),
        gamma: ch(&f.gamma, d.gamma),
        alpha: ch(&f.alpha, d.alpha),
        q: ch(&f.q, d.q),
        exponent: f.exponent.unwrap_or(d.exponent),
        switching,
        linear_zone: f.linear_zone.unwrap_or(d.linear_zone),
        td: td_set("td", &f.td, c),
    };
    push_problems(c, p.problems());
    p
}

/// PPC-BSC parameters from the file (defaults for omitted keys), every problem pushed.
fn ppc_bsc_params(f: &PpcBscFile, c: &mut Checks) -> PpcBscParams {
    let d = PpcBscParams::default();
    let perf = |g: &PerformanceFile, mut d: hsv_baselines::PerformanceGains| {
        d.k = g.k.unwrap_or(d.k);
        d.performance.rho0 = g.rho0.unwrap_or(d.performance.rho0);
        d.performance.rho_inf = g.rho_inf.unwrap_or(d.performance.rho_inf);
        d.performance.decay = g.decay_per_s.unwrap_or(d.performance.decay);
        d.ki = g.ki.unwrap_or(d.ki);
        d
    };
    let p = PpcBscParams {
        v: perf(&f.v, d.v),
        h: perf(&f.h, d.h),
        k_gamma: f.gamma.k.unwrap_or(d.k_gamma),
        k_alpha: f.alpha.k.unwrap_or(d.k_alpha),
        k_q: f.q.k.unwrap_or(d.k_q),
        td: td_set("td", &f.td, c),
    };
    push_problems(c, p.problems());
    p
}

/// The TSMC kind.
#[derive(Debug, Clone, Copy)]
pub struct TsmcKind;

impl ControllerKind for TsmcKind {
    type File = TsmcFile;
    type Params = TsmcParams;
    fn validate(f: TsmcFile, _ctx: &ScenarioContext<'_>, c: &mut Checks) -> Option<TsmcParams> {
        Some(tsmc_params(&f, c))
    }
    fn build(
        params: &TsmcParams,
        ctx: &mut BuildContext<'_>,
    ) -> Result<BoxedFahvController, BuildError> {
        Ok(Box::new(Tsmc::new(
            ctx.nominal_model(),
            params,
            ctx.elevator_reference,
            ctx.limits,
        )?))
    }
}

/// The PPC-BSC kind.
#[derive(Debug, Clone, Copy)]
pub struct PpcBscKind;

impl ControllerKind for PpcBscKind {
    type File = PpcBscFile;
    type Params = PpcBscParams;
    fn validate(f: PpcBscFile, _ctx: &ScenarioContext<'_>, c: &mut Checks) -> Option<PpcBscParams> {
        Some(ppc_bsc_params(&f, c))
    }
    fn build(
        params: &PpcBscParams,
        ctx: &mut BuildContext<'_>,
    ) -> Result<BoxedFahvController, BuildError> {
        Ok(Box::new(PpcBsc::new(
            ctx.nominal_model(),
            params,
            ctx.elevator_reference,
            ctx.limits,
        )?))
    }
}
