//! Prescribed performance control with backstepping (PPC-BSC) on the decoupled structure
//! ([`crate::chain`]).
//!
//! The tracked errors e_V and e_h are kept inside a shrinking funnel, following Bechlioulis &
//! Rovithakis (2008, "Robust adaptive control of feedback linearizable MIMO nonlinear systems with
//! prescribed performance", IEEE TAC 53(9)) as applied to air-breathing hypersonic vehicles by Bu
//! Xiangwei and co-workers (e.g. Bu et al. 2015, "Novel prescribed performance neural control of a
//! flexible air-breathing hypersonic vehicle with unknown initial errors", ISA Transactions 59):
//!
//! ```text
//! performance function   ρ(t) = (ρ0 − ρ∞) e^{−l t} + ρ∞,     −ρ(t) < e(t) < ρ(t)
//! error transformation   ξ = e/ρ,   ε = atanh ξ = ½ ln((1 + ξ)/(1 − ξ))
//!                        ε̇ = (ė − e ρ̇/ρ) / (ρ (1 − ξ²))
//! law                    v(e) = e ρ̇/ρ − k ρ ε                            (ė = v + D)
//! ```
//!
//! so that ε̇ = −k ε/(1 − ξ²) + D/(ρ(1 − ξ²)): near e = 0 the law is the linear feedback −k e, and the
//! feedback grows without bound as |e| → ρ (a barrier), which keeps e inside the funnel as long as the
//! input is not saturated. ε bounded ⇔ |e| < ρ: the transformed error is the channel's `s_*` telemetry
//! (dimensionless) for V and h.
//!
//! The remaining steps (γ, α, q) are plain backstepping, v(e) = −k e, with the virtual-command
//! derivatives from the tracking differentiators instead of analytic derivatives (command-filtered
//! backstepping; the cross-coupling terms of textbook backstepping are left out, as in the dynamic
//! surface and TD-based designs for this vehicle class). No disturbance observer, no integral action.
//!
//! **Guard** (|e| ≥ ρ): outside the funnel atanh is undefined. The argument is clamped to
//! |ξ| ≤ 1 − [`FUNNEL_GUARD`], so ε stays finite (|ε| ≤ atanh(1 − 1e-6) ≈ 7.25) and the law keeps
//! pushing back at its strongest; every such step is counted ([`PpcLaw::violations`],
//! [`PpcBsc::funnel_violations`]) and visible in the trace as |s_v| or |s_h| at that bound. The funnel
//! can be left only when an input saturates or the model mismatch exceeds what the gains reject.
//! Time t counts from the controller's first step (after [`hsv_core::Controller::reset`]), so the
//! funnel starts at ρ0 whatever the scenario's clock.

use hsv_core::{Channel, ControlModel, ElevatorReference, InputLimits};
use hsv_td::DifferentiatorParams;

use crate::chain::{ChannelLaw, Decoupled, LawInput};
use crate::error::{BaselineError, non_negative, positive, require};

/// The transformation argument is clamped to |e/ρ| ≤ 1 − `FUNNEL_GUARD` (module docs).
pub const FUNNEL_GUARD: f64 = 1e-6;

/// A performance function ρ(t) = (ρ0 − ρ∞) e^{−l t} + ρ∞ [unit of e].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerformanceFunction {
    /// ρ0 [unit of e] (> ρ∞; should exceed |e(0)|).
    pub rho0: f64,
    /// ρ∞ [unit of e] (> 0).
    pub rho_inf: f64,
    /// Decay rate l \[1/s\] (≥ 0).
    pub decay: f64,
}

impl PerformanceFunction {
    /// ρ(t) and ρ̇(t).
    pub fn at(&self, t: f64) -> (f64, f64) {
        let x = (self.rho0 - self.rho_inf) * (-self.decay * t.max(0.0)).exp();
        (x + self.rho_inf, -self.decay * x)
    }
}

/// Gains of a performance-constrained channel (V or h).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerformanceGains {
    /// Feedback gain k \[1/s\] (> 0).
    pub k: f64,
    /// The funnel.
    pub performance: PerformanceFunction,
}

/// Parameters of the whole PPC-BSC.
///
/// Defaults (before tuning; `docs/baselines.md`): gains of the order of the SMPC's effective loop
/// gains, funnels from 5 ft/s and 20 ft down to 0.05 ft/s and 2 ft with l = 0.05 1/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PpcBscParams {
    /// Velocity: k 1 1/s, ρ0 5 ft/s, ρ∞ 0.05 ft/s, l 0.05 1/s.
    pub v: PerformanceGains,
    /// Altitude: k 0.2 1/s, ρ0 20 ft, ρ∞ 2 ft, l 0.05 1/s.
    pub h: PerformanceGains,
    /// Flight-path gain k_γ \[1/s\] (default 0.5).
    pub k_gamma: f64,
    /// Angle-of-attack gain k_α \[1/s\] (default 0.6).
    pub k_alpha: f64,
    /// Pitch-rate gain k_q \[1/s\] (default 5).
    pub k_q: f64,
    /// Differentiators of γ_d, α_d, q_d (default: the arctangent TD, r = 20).
    pub td: [DifferentiatorParams; 3],
}

impl Default for PpcBscParams {
    fn default() -> Self {
        let perf = |k, rho0, rho_inf, decay| PerformanceGains {
            k,
            performance: PerformanceFunction {
                rho0,
                rho_inf,
                decay,
            },
        };
        PpcBscParams {
            v: perf(1.0, 5.0, 0.05, 0.05),
            h: perf(0.2, 20.0, 2.0, 0.05),
            k_gamma: 0.5,
            k_alpha: 0.6,
            k_q: 5.0,
            td: [DifferentiatorParams::default(); 3],
        }
    }
}

const NAME: &str = "ppc-bsc";

impl PpcBscParams {
    /// Checks every range; the error names the channel, field, range and value (the first problem
    /// of [`Self::problems`]).
    pub fn check(&self) -> Result<(), BaselineError> {
        self.problems().into_iter().next().map_or(Ok(()), Err)
    }

    /// Every range problem, in field order (empty when the parameters are valid).
    pub fn problems(&self) -> Vec<BaselineError> {
        let mut out = Vec::new();
        for (ch, g) in [("v", &self.v), ("h", &self.h)] {
            let p = &g.performance;
            out.extend(
                require(
                    positive(g.k),
                    NAME,
                    ch,
                    "k",
                    "a finite value > 0 [1/s]",
                    g.k,
                )
                .err(),
            );
            out.extend(
                require(
                    positive(p.rho_inf),
                    NAME,
                    ch,
                    "rho-inf",
                    "a finite value > 0 [channel unit]",
                    p.rho_inf,
                )
                .err(),
            );
            out.extend(
                require(
                    p.rho0.is_finite() && p.rho0 >= p.rho_inf,
                    NAME,
                    ch,
                    "rho0",
                    "a finite value >= rho-inf [channel unit]",
                    p.rho0,
                )
                .err(),
            );
            out.extend(
                require(
                    non_negative(p.decay),
                    NAME,
                    ch,
                    "decay-per-s",
                    "a finite value >= 0 [1/s]",
                    p.decay,
                )
                .err(),
            );
        }
        for (ch, k) in [
            ("gamma", self.k_gamma),
            ("alpha", self.k_alpha),
            ("q", self.k_q),
        ] {
            out.extend(require(positive(k), NAME, ch, "k", "a finite value > 0 [1/s]", k).err());
        }
        out.extend(crate::chain::differentiator_problems(NAME, &self.td));
        out
    }
}

/// One channel of the PPC-BSC: the funnel law (V, h) or plain backstepping (γ, α, q).
#[derive(Debug, Clone, Copy)]
pub struct PpcLaw {
    k: f64,
    performance: Option<PerformanceFunction>,
    surface: f64,
    violations: u64,
}

impl PpcLaw {
    /// A funnel-constrained channel.
    pub fn funnel(g: PerformanceGains) -> Self {
        PpcLaw {
            k: g.k,
            performance: Some(g.performance),
            surface: f64::NAN,
            violations: 0,
        }
    }
    /// A plain backstepping step v = −k e.
    pub fn backstepping(k: f64) -> Self {
        PpcLaw {
            k,
            performance: None,
            surface: f64::NAN,
            violations: 0,
        }
    }
    /// Control steps at which |e| ≥ (1 − [`FUNNEL_GUARD`]) ρ (the guard acted) since the last reset.
    pub fn violations(&self) -> u64 {
        self.violations
    }
}

impl ChannelLaw for PpcLaw {
    const NAME: &'static str = "ppc-bsc";
    fn rate(&mut self, i: &LawInput) -> f64 {
        let Some(p) = self.performance else {
            self.surface = i.e;
            return -self.k * i.e;
        };
        let (rho, rho_dot) = p.at(i.t);
        let xi_raw = i.e / rho;
        let bound = 1.0 - FUNNEL_GUARD;
        // NaN stays NaN (and so does the command: the runner records a non-finite command)
        if xi_raw.abs() > bound {
            self.violations += 1;
        }
        let xi = xi_raw.clamp(-bound, bound);
        let eps = xi.atanh();
        self.surface = eps;
        i.e * rho_dot / rho - self.k * rho * eps
    }
    fn advance(&mut self, _i: &LawInput, _clipped: bool) {}
    fn surface(&self) -> f64 {
        self.surface
    }
    fn reset(&mut self) {
        self.surface = f64::NAN;
        self.violations = 0;
    }
}

/// The PPC-BSC controller: funnel laws on V and h, backstepping on γ, α, q.
pub type PpcBsc<M> = Decoupled<M, PpcLaw>;

impl<M: ControlModel> Decoupled<M, PpcLaw> {
    /// Builds the PPC-BSC after [`PpcBscParams::check`].
    pub fn new(
        model: M,
        params: &PpcBscParams,
        elevator_ref: ElevatorReference,
        limits: InputLimits,
    ) -> Result<Self, BaselineError> {
        params.check()?;
        Decoupled::from_laws(
            NAME,
            model,
            [
                PpcLaw::funnel(params.v),
                PpcLaw::funnel(params.h),
                PpcLaw::backstepping(params.k_gamma),
                PpcLaw::backstepping(params.k_alpha),
                PpcLaw::backstepping(params.k_q),
            ],
            &params.td,
            elevator_ref,
            limits,
        )
    }

    /// Guard activations [V, h] since the last reset (module docs).
    pub fn funnel_violations(&self) -> [u64; 2] {
        [
            self.law(Channel::V).violations(),
            self.law(Channel::H).violations(),
        ]
    }
}
