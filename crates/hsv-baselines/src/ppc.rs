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
//! surface and TD-based designs for this vehicle class). No disturbance observer.
//!
//! **Integral action** (variant; keys `controller.ppc-bsc.v.ki`, `controller.ppc-bsc.h.ki`, k_i ≥ 0,
//! default 0). Without it a constant lumped disturbance D leaves the steady error e ≈ D/k (ε̇ = 0 at
//! k ρ ε = D), the altitude offset of Case 1. With k_i > 0 the V and h channels add the integral
//! ζ of their error:
//!
//! ```text
//! ζ̇ = e,   ζ(0) = 0 [unit of e · s]
//! v(e) = e ρ̇/ρ − k ρ ε − k_i ζ                                           (ė = v + D)
//! ```
//!
//! so that near e = 0 the channel is the PI loop ë + k ė + k_i e = Ḋ (stable for k, k_i > 0; well
//! damped for k_i ≲ k²/4) and a constant D is rejected with zero steady error — the standard
//! integral augmentation of a backstepping step (the integrator added to the tracking error; see
//! Skjetne & Fossen 2004, "On integral control in backstepping: analysis of different techniques",
//! Proc. American Control Conference, for this and the alternatives). ζ is held while the input the
//! channel drives is clipped (φ for V, δe for h), the conditional-integration anti-windup of the
//! TSMC's σ ([`crate::chain`]). **The integral takes no part in the funnel guarantee**: the barrier
//! acts on e only, and −k_i ζ enters the transformed dynamics like a disturbance; a bounded ζ keeps
//! the barrier argument valid (the barrier term grows without bound as |e| → ρ, the integral term
//! does not), but a large k_i ζ can make the error approach the funnel boundary, and the integral can
//! overshoot. k_i = 0 is exactly the law above (the term is not formed).
//!
//! **Guard** (|e| ≥ ρ): outside the funnel atanh is undefined. The argument is clamped to
//! |ξ| ≤ 1 − [`FUNNEL_GUARD`], so ε stays finite (|ε| ≤ atanh(1 − 1e-6) ≈ 7.25) and the law keeps
//! pushing back at its strongest; every such step is counted ([`PpcLaw::violations`],
//! [`PpcBsc::funnel_violations`]) and visible in the trace as |s_v| or |s_h| at that bound. The funnel
//! can be left only when an input saturates or the model mismatch exceeds what the gains reject.
//! Time t counts from the controller's first step (after [`hsv_core::Controller::reset`]), so the
//! funnel starts at ρ0 whatever the scenario's clock.

use hsv_core::{
    Channel, ControlModel, ElevatorReference, InputLimits, StateNotExposed, take_state,
};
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
    /// Integral gain k_i \[1/s²\] (≥ 0; default 0, no integral action; module docs).
    pub ki: f64,
}

/// Parameters of the whole PPC-BSC.
///
/// Defaults (before tuning; `docs/baselines.md`): gains of the order of the SMPC's effective loop
/// gains, funnels from 5 ft/s and 20 ft down to 0.05 ft/s and 2 ft with l = 0.05 1/s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PpcBscParams {
    /// Velocity: k 1 1/s, ρ0 5 ft/s, ρ∞ 0.05 ft/s, l 0.05 1/s, k_i 0.
    pub v: PerformanceGains,
    /// Altitude: k 0.2 1/s, ρ0 20 ft, ρ∞ 2 ft, l 0.05 1/s, k_i 0.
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
            ki: 0.0,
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
            out.extend(
                require(
                    non_negative(g.ki),
                    NAME,
                    ch,
                    "ki",
                    "a finite value >= 0 [1/s^2]",
                    g.ki,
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
    /// k_i \[1/s²\] (0 for the backstepping steps).
    ki: f64,
    /// ζ, the integral of e \[unit of e · s\].
    zeta: f64,
    surface: f64,
    violations: u64,
}

impl PpcLaw {
    /// A funnel-constrained channel.
    pub fn funnel(g: PerformanceGains) -> Self {
        PpcLaw {
            k: g.k,
            performance: Some(g.performance),
            ki: g.ki,
            zeta: 0.0,
            surface: f64::NAN,
            violations: 0,
        }
    }
    /// A plain backstepping step v = −k e.
    pub fn backstepping(k: f64) -> Self {
        PpcLaw {
            k,
            performance: None,
            ki: 0.0,
            zeta: 0.0,
            surface: f64::NAN,
            violations: 0,
        }
    }
    /// Control steps at which |e| ≥ (1 − [`FUNNEL_GUARD`]) ρ (the guard acted) since the last reset.
    pub fn violations(&self) -> u64 {
        self.violations
    }
    /// The error integral ζ \[unit of e · s\] (stays 0 while k_i = 0).
    pub fn integral(&self) -> f64 {
        self.zeta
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
        let v = i.e * rho_dot / rho - self.k * rho * eps;
        // k_i = 0: the term is not formed, so the law is the one without integral bit for bit
        if self.ki > 0.0 {
            v - self.ki * self.zeta
        } else {
            v
        }
    }
    fn advance(&mut self, i: &LawInput, clipped: bool) {
        if self.ki > 0.0 && !clipped {
            self.zeta += i.e * i.dt;
        }
    }
    fn surface(&self) -> f64 {
        self.surface
    }
    /// \[ζ\] \[unit of e · s\] when k_i > 0, else nothing (ζ does not move then: an exposed constant
    /// would be a spurious eigenvalue 1 of the linearisation).
    fn save_state(&self, out: &mut Vec<f64>) -> Result<(), StateNotExposed> {
        if self.ki > 0.0 {
            out.push(self.zeta);
        }
        Ok(())
    }
    fn load_state(&mut self, input: &mut &[f64]) -> Result<(), StateNotExposed> {
        if self.ki > 0.0 {
            self.zeta = take_state(input, 1, "PpcLaw")?[0];
        }
        Ok(())
    }
    fn reset(&mut self) {
        self.zeta = 0.0;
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

#[cfg(test)]
mod tests {
    use super::*;

    fn gains(ki: f64) -> PerformanceGains {
        PerformanceGains {
            k: 0.5,
            performance: PerformanceFunction {
                rho0: 10.0,
                rho_inf: 1.0,
                decay: 0.1,
            },
            ki,
        }
    }

    fn input(t: f64, e: f64) -> LawInput {
        LawInput { t, dt: 0.01, e }
    }

    #[test]
    fn zero_integral_gain_is_the_funnel_law_bit_for_bit() {
        let mut a = PpcLaw::funnel(gains(0.0));
        for (k, e) in [3.0, -0.0, 0.0, -2.5, 9.9, -11.0].into_iter().enumerate() {
            let i = input(0.01 * k as f64, e);
            let (rho, rho_dot) = gains(0.0).performance.at(i.t);
            let bound = 1.0 - FUNNEL_GUARD;
            let eps = (e / rho).clamp(-bound, bound).atanh();
            let reference = e * rho_dot / rho - 0.5 * rho * eps;
            assert_eq!(a.rate(&i).to_bits(), reference.to_bits(), "e {e}");
            a.advance(&i, false);
            assert_eq!(a.integral().to_bits(), 0.0f64.to_bits());
        }
    }

    #[test]
    fn integral_follows_the_error_and_is_held_while_clipped() {
        let mut with = PpcLaw::funnel(gains(0.2));
        let mut without = PpcLaw::funnel(gains(0.0));
        let i = input(0.0, 2.0);
        let v0 = without.rate(&i);
        assert_eq!(with.rate(&i).to_bits(), v0.to_bits(), "ζ(0) = 0");
        with.advance(&i, false);
        assert!((with.integral() - 0.02).abs() < 1e-15, "ζ = e dt");
        with.advance(&i, true);
        assert!((with.integral() - 0.02).abs() < 1e-15, "held while clipped");
        // v = (law without integral) − k_i ζ
        let v = with.rate(&i);
        assert!((v - (v0 - 0.2 * 0.02)).abs() < 1e-15, "{v} vs {v0}");
        with.reset();
        assert_eq!(with.integral().to_bits(), 0.0f64.to_bits());
    }

    #[test]
    fn integral_gain_range_is_checked() {
        let mut p = PpcBscParams::default();
        p.h.ki = -0.5;
        assert_eq!(
            p.check().unwrap_err().to_string(),
            "ppc-bsc h.ki: expected a finite value >= 0 [1/s^2], found -0.5"
        );
        p.h.ki = 0.3;
        p.v.ki = f64::NAN;
        assert!(
            p.check()
                .unwrap_err()
                .to_string()
                .starts_with("ppc-bsc v.ki:")
        );
        p.v.ki = 0.0;
        p.check().unwrap();
    }
}
