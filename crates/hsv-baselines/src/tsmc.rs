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
//! **Linear zone** (variant; key `controller.tsmc.linear-zone`, δ ≥ 0, default 0). The local gain
//! of sig^p, p |x|^(p−1), grows without bound as x → 0, and in discrete time (and with the lumped
//! disturbance) that unbounded gain near e = 0 drives a limit cycle. The usual remedy, in the
//! piecewise (continuous, "saturated") terminal surfaces of the non-singular TSM literature (see
//! the survey of Yu, Feng & Man 2021, "Terminal sliding mode control – an overview", IEEE Open
//! Journal of the Industrial Electronics Society 2), is a linear piece around the origin: every
//! sig^p above is replaced by
//!
//! ```text
//! sig_δ^p(x) = δ^(p−1) x        for |x| < δ
//!            = |x|^p sign(x)    for |x| ≥ δ
//! ```
//!
//! with δ in units of e/e_ref (one value for all channels, like p). sig_δ^p is odd, continuous at
//! |x| = δ (both pieces equal δ^p sign x there), and its slope is bounded by δ^(p−1); inside the zone
//! the surface is the linear (PI) surface of gain b δ^(p−1), outside it is the terminal one. Finite
//! time convergence holds down to the zone, exponential convergence inside it. δ = 0 is exactly the
//! law above (the same floating-point operations: the zone test |x| < 0 never holds).
//!
//! The integral σ is held while the input the channel drives is clipped (anti-windup, see
//! [`crate::chain`]). Telemetry `s_*` is s [unit of z]. No disturbance observer: D̂ = 0.

use hsv_core::{ControlModel, ElevatorReference, InputLimits, StateNotExposed, take_state};
use hsv_td::DifferentiatorParams;

use crate::chain::{ChannelLaw, Decoupled, LawInput, sig};

/// The largest admissible linear zone δ (in units of e/e_ref): beyond it the zone would swallow
/// every error of the order of e_ref and the law would be a linear PI law with a tiny gain.
pub const LINEAR_ZONE_MAX: f64 = 10.0;

/// sig_δ^p(x): [`sig`] with a linear zone of half-width δ ≥ 0 (module docs): δ^(p−1) x for |x| < δ,
/// |x|^p sign(x) otherwise. Odd, continuous, slope ≤ δ^(p−1) for 0 < p ≤ 1 and δ > 0; for δ = 0
/// it is `sig(x, p)` bit for bit.
pub fn sig_linear_zone(x: f64, p: f64, delta: f64) -> f64 {
    if x.abs() < delta {
        delta.powf(p - 1.0) * x
    } else {
        sig(x, p)
    }
}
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
    /// Half-width δ of the linear zone of sig^p, in units of e/e_ref (dimensionless), 0 ≤ δ ≤
    /// [`LINEAR_ZONE_MAX`] (default 0: the plain terminal law; module docs).
    pub linear_zone: f64,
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
            linear_zone: 0.0,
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
        let d = self.linear_zone;
        out.extend(
            require(
                non_negative(d) && d <= LINEAR_ZONE_MAX,
                NAME,
                "all",
                "linear-zone",
                "a finite value in 0 <= delta <= 10 [e/e_ref, dimensionless]",
                d,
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
    linear_zone: f64,
    sigma: f64,
    surface: f64,
}

impl TsmcLaw {
    /// A channel law at rest (σ = 0); `linear_zone` is δ of [`TsmcParams::linear_zone`].
    pub fn new(gains: TsmcGains, exponent: f64, switching: Switching, linear_zone: f64) -> Self {
        TsmcLaw {
            gains,
            exponent,
            switching,
            linear_zone,
            sigma: 0.0,
            surface: f64::NAN,
        }
    }

    /// The surface's integrand a e + b e_ref sig_δ^p(e/e_ref) \[z/s\].
    fn attractor(&self, e: f64) -> f64 {
        let g = &self.gains;
        g.a * e
            + g.b
                * g.error_scale
                * sig_linear_zone(e / g.error_scale, self.exponent, self.linear_zone)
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
    /// \[σ\] \[z·s\].
    fn save_state(&self, out: &mut Vec<f64>) -> Result<(), StateNotExposed> {
        out.push(self.sigma);
        Ok(())
    }
    fn load_state(&mut self, input: &mut &[f64]) -> Result<(), StateNotExposed> {
        self.sigma = take_state(input, 1, "TsmcLaw")?[0];
        Ok(())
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
        let law =
            |g: &TsmcGains| TsmcLaw::new(*g, params.exponent, params.switching, params.linear_zone);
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

#[cfg(test)]
mod tests {
    use super::*;

    const P: [f64; 4] = [0.2, 0.5, 0.6, 1.0];
    const DELTA: [f64; 4] = [1e-3, 0.1, 1.0, 10.0];

    /// Relative closeness (the values compared are of order δ^p, never 0 here).
    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
    }

    #[test]
    fn linear_zone_is_continuous_at_plus_and_minus_delta() {
        for p in P {
            for d in DELTA {
                for x in [d, -d] {
                    let at = sig_linear_zone(x, p, d);
                    let inside = sig_linear_zone(x * (1.0 - 1e-12), p, d);
                    let outside = sig_linear_zone(x * (1.0 + 1e-12), p, d);
                    assert!(close(at, sig(x, p), 1e-14), "p {p} δ {d} x {x}");
                    assert!(
                        close(inside, at, 1e-9),
                        "p {p} δ {d} x {x}: {inside} vs {at}"
                    );
                    assert!(
                        close(outside, at, 1e-9),
                        "p {p} δ {d} x {x}: {outside} vs {at}"
                    );
                    // the linear piece reaches the terminal one exactly at the edge
                    assert!(close(d.powf(p - 1.0) * x, sig(x, p), 1e-14));
                }
            }
        }
    }

    #[test]
    fn linear_zone_slope_is_bounded_by_delta_to_the_p_minus_one() {
        for p in P {
            for d in DELTA {
                let bound = d.powf(p - 1.0);
                // difference quotients on a grid across the zone and well beyond it, and at the origin
                let n = 4000;
                let xs: Vec<f64> = (0..=n)
                    .map(|i| -3.0 * d + 6.0 * d * f64::from(i) / f64::from(n))
                    .collect();
                for w in xs.windows(2) {
                    let slope =
                        (sig_linear_zone(w[1], p, d) - sig_linear_zone(w[0], p, d)) / (w[1] - w[0]);
                    assert!(slope >= 0.0, "p {p} δ {d}: decreasing at {}", w[0]);
                    assert!(
                        slope <= bound * (1.0 + 1e-9),
                        "p {p} δ {d}: slope {slope} > {bound} at {}",
                        w[0]
                    );
                }
                let h = 1e-12 * d;
                let at0 = sig_linear_zone(h, p, d) / h;
                assert!(close(at0, bound, 1e-12), "p {p} δ {d}: {at0}");
            }
            // without the zone the slope at the origin is unbounded (p < 1): the limit cycle's cause
            if p < 1.0 {
                assert!(sig(1e-12, p) / 1e-12 > 1e3);
            }
        }
    }

    #[test]
    fn zero_zone_is_sig_bit_for_bit() {
        let xs = [
            -1e3,
            -2.5,
            -1e-9,
            -f64::MIN_POSITIVE,
            -0.0,
            0.0,
            5e-324,
            1e-300,
            0.3,
            7.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for p in P {
            for x in xs {
                assert_eq!(
                    sig_linear_zone(x, p, 0.0).to_bits(),
                    sig(x, p).to_bits(),
                    "x {x} p {p}"
                );
            }
            assert!(sig_linear_zone(f64::NAN, p, 0.0).is_nan());
        }
    }

    #[test]
    fn linear_zone_is_odd_and_outside_the_zone_unchanged() {
        for p in P {
            for d in DELTA {
                for k in 0..200 {
                    let x = 3.0 * d * f64::from(k) / 200.0;
                    let (plus, minus) = (sig_linear_zone(x, p, d), sig_linear_zone(-x, p, d));
                    assert_eq!(plus.to_bits(), (-minus).to_bits(), "p {p} δ {d} x {x}");
                    if x >= d {
                        assert_eq!(plus.to_bits(), sig(x, p).to_bits());
                    }
                }
            }
        }
        // p = 1: the zone changes nothing (δ^0 = 1)
        for x in [-2.0, -0.5, 0.25, 3.0] {
            assert!(close(sig_linear_zone(x, 1.0, 1.0), x, 1e-15));
        }
    }

    #[test]
    fn linear_zone_range_is_checked() {
        for (d, ok) in [
            (0.0, true),
            (0.5, true),
            (LINEAR_ZONE_MAX, true),
            (-1.0, false),
            (10.5, false),
            (f64::NAN, false),
            (f64::INFINITY, false),
        ] {
            let p = TsmcParams {
                linear_zone: d,
                ..TsmcParams::default()
            };
            assert_eq!(p.check().is_ok(), ok, "δ = {d}");
        }
        let p = TsmcParams {
            linear_zone: -1.0,
            ..TsmcParams::default()
        };
        assert_eq!(
            p.check().unwrap_err().to_string(),
            "tsmc all.linear-zone: expected a finite value in 0 <= delta <= 10 [e/e_ref, dimensionless], found -1"
        );
    }
}
