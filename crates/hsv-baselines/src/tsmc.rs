//! Terminal sliding mode control on the decoupled structure ([`crate::chain`]).
//!
//! Per channel z ∈ {V, h, γ, α, q}, with e = z − z_d and the error scale e_ref (to keep the fractional
//! power dimensionally sound: sig^p is taken of e/e_ref):
//!
//! ```text
//! surface   s = e + σ,   σ̇ = a e + b e_ref sig^p(e/e_ref),   σ(0) = 0
//! reaching  ṡ = −k s − η sw(s)
//! law       v(e) = −a e − b e_ref sig^p(e/e_ref) − k s − η sw(s)        (ė = v + D)
//! ```
//!
//! with sig^p(x) = |x|^p sign(x), 0 < p ≤ 1, and sw(s) = sign(s) or the boundary layer sat(s/Φ).
//! On s = 0 the error obeys ė = −a e − b e_ref sig^p(e/e_ref): for 0 < p < 1 it reaches zero in finite
//! time — the terminal attractor of the fast terminal sliding mode of Yu & Man (2002, "Fast terminal
//! sliding-mode control design for nonlinear dynamical systems", IEEE TCAS-I 49(2)), with a = 0 the
//! plain terminal attractor. Writing the terminal term inside an integral (an integral terminal
//! sliding surface, as in the integral-sliding-mode designs that start on the surface, s(0) = e(0))
//! keeps the law **nonsingular**: it never differentiates sig^p, which is the singularity of plain TSM
//! that Feng, Yu & Man (2002, "Non-singular terminal sliding mode control of rigid manipulators",
//! Automatica 38(12)) remove in the second-order case. The reaching law is the constant-plus-
//! proportional rate of Gao & Hung (1993, IEEE TIE 40(1)); the boundary layer is Slotine's
//! (Slotine & Li 1991, *Applied Nonlinear Control*, §7.3). With sign switching and a discrete
//! control period the surface chatters (amplitude ≈ η·dt per channel, amplified down the chain):
//! this is the chattering the paper blames for TSMC's error (paper §5, Table 4).
//!
//! The integral σ is held while the input the channel drives is clipped (anti-windup, see
//! [`crate::chain`]). Telemetry `s_*` is s [unit of z]. No disturbance observer: D̂ = 0.

use hsv_core::{ControlModel, ElevatorReference, InputLimits};
use hsv_td::DifferentiatorParams;

use crate::chain::{ChannelLaw, Decoupled, LawInput, sig};
use crate::error::{BaselineError, non_negative, positive, require};

/// How the switching term sw(s) is formed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Switching {
    /// sw(s) = sign(s) (sign(0) = 0): ideal sliding, chattering in discrete time.
    Sign,
    /// sw(s) = sat(s/Φ): continuous inside the layer |s| ≤ Φ (default).
    BoundaryLayer,
}

/// Gains of one TSMC channel (units: \[z\] is the channel's unit — ft/s, ft, rad, rad, rad/s).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TsmcGains {
    /// Linear surface gain a \[1/s\] (≥ 0; the "fast" term of fast TSM).
    pub a: f64,
    /// Terminal surface gain b \[1/s\] (> 0).
    pub b: f64,
    /// Proportional reaching gain k \[1/s\] (> 0).
    pub k: f64,
    /// Switching gain η \[z/s\] (≥ 0); the reaching condition asks η ≥ sup |D| of the channel.
    pub eta: f64,
    /// Boundary-layer width Φ \[z\] (> 0; used with [`Switching::BoundaryLayer`]).
    pub boundary: f64,
    /// Error scale e_ref \[z\] (> 0) of the fractional power.
    pub error_scale: f64,
}

impl TsmcGains {
    const fn new(a: f64, b: f64, k: f64, eta: f64, boundary: f64, error_scale: f64) -> Self {
        TsmcGains {
            a,
            b,
            k,
            eta,
            boundary,
            error_scale,
        }
    }
}

/// Parameters of the whole TSMC.
///
/// Defaults (the starting point of the tuning, `docs/baselines.md`): b and k from the SMPC's Case 1
/// gains (b = c_z, k = 1/T_z: with p = 1 and η = 0 the surface and reaching law are then the SMPC's
/// PI surface and horizon), a = 0, p = 0.6; η of the size of the lumped disturbances |D| of the SMPC's
/// Case 1 run (the reaching condition η ≥ sup |D|); Φ such that the layer's own gain η/Φ is
/// 1 1/s (V), 0.2 1/s (h, γ, α) and 2 1/s (q), inside the bandwidth limits of spec §7; e_ref of the
/// order of each channel's error in that run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TsmcParams {
    /// Velocity \[ft/s\]: a 0, b 3.8, k 0.5, η 0.15 ft/s², Φ 0.15 ft/s, e_ref 0.1 ft/s.
    pub v: TsmcGains,
    /// Altitude \[ft\]: a 0, b 0.1, k 0.15, η 0.01 ft/s, Φ 0.05 ft, e_ref 1 ft.
    pub h: TsmcGains,
    /// Flight-path angle \[rad\]: a 0, b 0.2, k 0.26, η 1.5e-3 rad/s, Φ 7.5e-3 rad, e_ref 2e-3 rad.
    pub gamma: TsmcGains,
    /// Angle of attack \[rad\]: a 0, b 0.27, k 0.36, η 1.5e-3 rad/s, Φ 7.5e-3 rad, e_ref 3e-3 rad.
    pub alpha: TsmcGains,
    /// Pitch rate \[rad/s\]: a 0, b 2.1, k 3.3, η 5e-3 rad/s², Φ 2.5e-3 rad/s, e_ref 1e-2 rad/s.
    pub q: TsmcGains,
    /// Exponent p of sig^p, 0 < p ≤ 1 (default 0.6 = 3/5; p = 1 is a linear PI surface).
    pub exponent: f64,
    /// Switching function (default boundary layer).
    pub switching: Switching,
    /// Differentiators of γ_d, α_d, q_d (default: the arctangent TD, r = 20).
    pub td: [DifferentiatorParams; 3],
}

impl Default for TsmcParams {
    fn default() -> Self {
        TsmcParams {
            v: TsmcGains::new(0.0, 3.8, 0.5, 0.15, 0.15, 0.1),
            h: TsmcGains::new(0.0, 0.1, 0.15, 0.01, 0.05, 1.0),
            gamma: TsmcGains::new(0.0, 0.2, 0.26, 1.5e-3, 7.5e-3, 2e-3),
            alpha: TsmcGains::new(0.0, 0.27, 0.36, 1.5e-3, 7.5e-3, 3e-3),
            q: TsmcGains::new(0.0, 2.1, 3.3, 5e-3, 2.5e-3, 1e-2),
            exponent: 0.6,
            switching: Switching::BoundaryLayer,
            td: [DifferentiatorParams::default(); 3],
        }
    }
}

const NAME: &str = "tsmc";

impl TsmcParams {
    /// The channels with their names, in order V, h, γ, α, q.
    pub fn channels(&self) -> [(&'static str, &TsmcGains); 5] {
        [
            ("v", &self.v),
            ("h", &self.h),
            ("gamma", &self.gamma),
            ("alpha", &self.alpha),
            ("q", &self.q),
        ]
    }

    /// Checks every range; the error names the channel, field, range and value (the first problem
    /// of [`Self::problems`]).
    pub fn check(&self) -> Result<(), BaselineError> {
        self.problems().into_iter().next().map_or(Ok(()), Err)
    }

    /// Every range problem, in field order (empty when the parameters are valid).
    pub fn problems(&self) -> Vec<BaselineError> {
        let mut out = Vec::new();
        for (ch, g) in self.channels() {
            out.extend(
                require(
                    non_negative(g.a),
                    NAME,
                    ch,
                    "a",
                    "a finite value >= 0 [1/s]",
                    g.a,
                )
                .err(),
            );
            out.extend(
                require(
                    positive(g.b),
                    NAME,
                    ch,
                    "b",
                    "a finite value > 0 [1/s]",
                    g.b,
                )
                .err(),
            );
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
                    non_negative(g.eta),
                    NAME,
                    ch,
                    "eta",
                    "a finite value >= 0 [channel unit/s]",
                    g.eta,
                )
                .err(),
            );
            out.extend(
                require(
                    positive(g.boundary),
                    NAME,
                    ch,
                    "boundary",
                    "a finite value > 0 [channel unit]",
                    g.boundary,
                )
                .err(),
            );
            out.extend(
                require(
                    positive(g.error_scale),
                    NAME,
                    ch,
                    "error-scale",
                    "a finite value > 0 [channel unit]",
                    g.error_scale,
                )
                .err(),
            );
        }
        let p = self.exponent;
        out.extend(
            require(
                p.is_finite() && p > 0.0 && p <= 1.0,
                NAME,
                "all",
                "exponent",
                "0 < p <= 1",
                p,
            )
            .err(),
        );
        out.extend(crate::chain::differentiator_problems(NAME, &self.td));
        out
    }
}

/// One channel of the TSMC (module docs).
#[derive(Debug, Clone, Copy)]
pub struct TsmcLaw {
    gains: TsmcGains,
    exponent: f64,
    switching: Switching,
    sigma: f64,
    surface: f64,
}

impl TsmcLaw {
    /// A channel law at rest (σ = 0).
    pub fn new(gains: TsmcGains, exponent: f64, switching: Switching) -> Self {
        TsmcLaw {
            gains,
            exponent,
            switching,
            sigma: 0.0,
            surface: f64::NAN,
        }
    }

    /// The surface's integrand a e + b e_ref sig^p(e/e_ref) \[z/s\].
    fn attractor(&self, e: f64) -> f64 {
        let g = &self.gains;
        g.a * e + g.b * g.error_scale * sig(e / g.error_scale, self.exponent)
    }

    fn switch(&self, s: f64) -> f64 {
        match self.switching {
            // f64::signum(0.0) is 1: the ideal relay has sign(0) = 0
            Switching::Sign => match s.partial_cmp(&0.0) {
                Some(std::cmp::Ordering::Greater) => 1.0,
                Some(std::cmp::Ordering::Less) => -1.0,
                _ => 0.0,
            },
            Switching::BoundaryLayer => (s / self.gains.boundary).clamp(-1.0, 1.0),
        }
    }
}

impl ChannelLaw for TsmcLaw {
    const NAME: &'static str = "tsmc";
    fn rate(&mut self, i: &LawInput) -> f64 {
        let s = i.e + self.sigma;
        self.surface = s;
        -self.attractor(i.e) - self.gains.k * s - self.gains.eta * self.switch(s)
    }
    fn advance(&mut self, i: &LawInput, clipped: bool) {
        if !clipped {
            self.sigma += self.attractor(i.e) * i.dt;
        }
    }
    fn surface(&self) -> f64 {
        self.surface
    }
    fn reset(&mut self) {
        self.sigma = 0.0;
        self.surface = f64::NAN;
    }
}

/// The TSMC controller: [`TsmcLaw`] in every channel of the decoupled structure.
pub type Tsmc<M> = Decoupled<M, TsmcLaw>;

impl<M: ControlModel> Decoupled<M, TsmcLaw> {
    /// Builds the TSMC after [`TsmcParams::check`].
    pub fn new(
        model: M,
        params: &TsmcParams,
        elevator_ref: ElevatorReference,
        limits: InputLimits,
    ) -> Result<Self, BaselineError> {
        params.check()?;
        let law = |g: &TsmcGains| TsmcLaw::new(*g, params.exponent, params.switching);
        let p = params;
        Decoupled::from_laws(
            NAME,
            model,
            [
                law(&p.v),
                law(&p.h),
                law(&p.gamma),
                law(&p.alpha),
                law(&p.q),
            ],
            &p.td,
            elevator_ref,
            limits,
        )
    }
}
