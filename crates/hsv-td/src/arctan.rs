//! The arctangent tracking differentiator (paper Eq. 56; spec `fahv-model.md` §5, §7).
//!
//! ```text
//! ẋ1 = x2
//! ẋ2 = −r² [ a1·atan(b1 (x1 − v)) + a2·atan(b2 x2 / r) ]        v̂̇ = x2
//! ```
//! x1 tracks the input v and x2 estimates v̇. All five parameters are > 0 (paper, below Eq. 56).
//!
//! # Linear regime and the defaults
//! For small arguments atan(y) ≈ y and the TD is the linear second-order filter
//! ẍ1 + a2 b2 r ẋ1 + a1 b1 r² (x1 − v) = 0, i.e.
//! x1/v = ωn²/(s² + 2ζωn s + ωn²), x2/v = s·x1/v, with ωn = r√(a1 b1) and ζ = a2 b2 / (2√(a1 b1)).
//! Spec §7: for the virtual commands γ_d, α_d, q_d the tracking error |x1 − v| is 1e-4–1e-2 rad, so
//! |b1 (x1 − v)| ≪ 1 and, since their rates are far below r/b2, |b2 x2 / r| ≪ 1 too: the TD *is* that
//! linear filter (the atan terms deviate from linear by y²/3 < 1e-4 relative). The defaults
//! (r = 20 rad/s, a1 = b1 = 1, a2 = 1, b2 = 2) make it critically damped (a2 b2 = 2√(a1 b1), ζ = 1)
//! with a double pole at −r: x2/v = s r²/(s + r)². Its steady-state lag on a ramp is 2/r = 0.1 s in
//! x1 and zero in x2; on a sine of frequency ω the derivative is attenuated by r²/(r² + ω²) and
//! delayed by 2·atan(ω/r). 20 rad/s is an order of magnitude above the γ and α loops (≲ 1 and a few
//! rad/s, spec §7); the closed loop is sensitive to the α-channel TD's r, so scenarios tune it.
//!
//! Beyond the linear regime the atan terms bound the acceleration by r²(a1 + a2)π/2. With a2 ≤ a1 a
//! ramp of any slope k is tracked with x2 → k and x1 − v → −tan(a2·atan(b2 k/r)/a1)/b1, which is
//! exactly −b2 k/(b1 r) when a1 = a2.
//!
//! # Integration
//! v is interpolated linearly between the previous and the new sample (crate docs). Two
//! integrators, chosen per update:
//!
//! **The exponential integrator (the tracking regime).** Write Eq. 56 in the error coordinate
//! z = (x1 − v(t), x2), with m = (v − v_prev)/dt the input's slope over the step, u = b1 z₁ and
//! w = b2 x2 / r:
//!
//! ```text
//! ż = A z − m e₁ + N(z) e₂,   A = [[0, 1], [−k1, −k2]],  k1 = r² a1 b1,  k2 = r a2 b2,
//! N = −r² [ a1 (atan u − u) + a2 (atan w − w) ]      (the nonlinear remainder, O(y³))
//! ```
//!
//! The linear part and the ramp are integrated exactly (e^{Ah} and its integrals, from the
//! exponential of an augmented matrix, once per step length), and N by the second-order
//! exponential Runge–Kutta scheme ETD2RK (Cox & Matthews 2002, J. Comput. Phys. 176: N taken
//! linear over the step between its values at the start and at the predicted end): two
//! evaluations of the remainder (`hsv_math::atan_remainder`, a short series that is exactly 0
//! below 2⁻²⁶) instead of RK4's four stages of two `atan` each. Its local error is that of the
//! linear interpolation of N, h³N''/12: relative to the step's scale h·r²(a1\|u\| + a2\|w\|) it is
//! ≈ Δ²/4 with Δ = max(\|Δu\|, \|Δw\|, y ρh), Δu and Δw the changes over the step (predictor) and
//! y the largest \|u\|, \|w\| (the second term is N's own Jacobian, ≤ r²y²). An update takes it
//! where y ≤ 1/16 and Δ²/4 is at most the larger of [`EXPONENTIAL_ERROR_FLOOR`] (10⁻¹⁰) and
//! RK4's own estimate (ρh)⁴/120 on its sub-steps; otherwise RK4 takes the step. In the tracking
//! regime of spec §7 (y = 10⁻⁴–10⁻² at 1 ms) that is nearly every update; the test
//! `exponential_steps_stay_within_their_error_estimate` checks the estimate against a 512-sub-step
//! reference over r = 0.2–200 rad/s, y = 10⁻⁵–0.2 and dt = 0.1 ms–0.1 s. Where the TD is exactly
//! linear (N = 0) the scheme is exact, whatever the step.
//!
//! **RK4 (everywhere else).** Classical RK4. The Jacobian's eigenvalues satisfy λ² + p λ + q = 0
//! with p ≤ r a2 b2 and q ≤ r² a1 b1 (atan′ ≤ 1), so |λ| ≤ ρ = r·max(a2 b2, √(a1 b1)). A step is
//! split into n = ⌈ρ·dt / [`SUBSTEP_STIFFNESS`]⌉ sub-steps (ρh ≤ 0.25: RK4's relative error on
//! e^{λh} is below 1e-5 per sub-step; one sub-step for the defaults at dt ≤ 6 ms). n is capped at
//! [`MAX_SUBSTEPS`]: beyond ρ·dt = 256 accuracy degrades, and beyond ρ·dt ≈ 2850 (RK4's stability
//! limit 2.785 per sub-step) the integration is unstable — for the defaults that is dt > 70 s, far
//! outside any control period. [`ArctanTd::rk4_only`] makes every update RK4 (the reference).

use crate::{Differentiator, TdError, positive};

/// Largest ρ·h per RK4 sub-step, ρ the TD's stiffness bound (module docs).
pub const SUBSTEP_STIFFNESS: f64 = 0.25;

/// The exponential integrator's error floor: it takes a step where its estimated local error,
/// relative to the step's change of x2, is at most this or RK4's estimate (module docs).
pub const EXPONENTIAL_ERROR_FLOOR: f64 = 1e-10;

/// The larger of a and b (b if either is NaN).
#[inline(always)]
fn larger(a: f64, b: f64) -> f64 {
    if a > b { a } else { b }
}

/// Most sub-steps per `update` (bounds the work per control step).
pub const MAX_SUBSTEPS: usize = 1024;

/// Parameters of the arctangent TD, paper Eq. 56 (unchecked; see [`TdParams::check`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TdParams {
    /// Speed factor r [1/s] (default 20): the linear bandwidth is r√(a1 b1).
    pub r: f64,
    /// Position gain a1 [-] (default 1).
    pub a1: f64,
    /// Position slope b1 [1/unit of v] (default 1): the TD is linear while |b1 (x1 − v)| ≪ 1.
    pub b1: f64,
    /// Damping gain a2 [-] (default 1); a2 ≤ a1 lets ramps of any slope be tracked.
    pub a2: f64,
    /// Damping slope b2 [-] (default 2): a2 b2 = 2√(a1 b1) is critical damping.
    pub b2: f64,
}

impl Default for TdParams {
    /// r = 20 rad/s, a1 = b1 = 1, a2 = 1, b2 = 2: critically damped, double pole at −20 rad/s.
    fn default() -> Self {
        TdParams {
            r: 20.0,
            a1: 1.0,
            b1: 1.0,
            a2: 1.0,
            b2: 2.0,
        }
    }
}

impl TdParams {
    /// Validates: every field finite and > 0.
    pub fn check(&self) -> Result<CheckedTdParams, TdError> {
        positive("r", self.r)?;
        positive("a1", self.a1)?;
        positive("b1", self.b1)?;
        positive("a2", self.a2)?;
        positive("b2", self.b2)?;
        Ok(CheckedTdParams(*self))
    }

    /// Natural frequency of the linear regime ωn = r√(a1 b1) [rad/s].
    pub fn linear_natural_frequency(&self) -> f64 {
        self.r * (self.a1 * self.b1).sqrt()
    }

    /// Damping ratio of the linear regime ζ = a2 b2 / (2√(a1 b1)) [-].
    pub fn linear_damping_ratio(&self) -> f64 {
        self.a2 * self.b2 / (2.0 * (self.a1 * self.b1).sqrt())
    }

    /// Bound ρ = r·max(a2 b2, √(a1 b1)) [1/s] on the magnitude of the Jacobian's eigenvalues.
    pub fn stiffness(&self) -> f64 {
        self.r * (self.a2 * self.b2).max((self.a1 * self.b1).sqrt())
    }
}

/// [`TdParams`] that passed [`TdParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckedTdParams(TdParams);

impl CheckedTdParams {
    /// The validated parameters.
    pub fn get(&self) -> &TdParams {
        &self.0
    }
}

/// The arctangent tracking differentiator of Eq. 56 (module docs).
#[derive(Debug, Clone)]
pub struct ArctanTd {
    p: TdParams,
    r2: f64,
    b2_over_r: f64,
    rho: f64,
    /// r² a1 b1 and r a2 b2: the linear part's stiffness and damping [1/s², 1/s].
    k1: f64,
    k2: f64,
    /// The exponential integrator's coefficients for the last step length.
    ex: Exponential,
    rk4_only: bool,
    x1: f64,
    x2: f64,
    v_prev: f64,
    set: bool,
}

/// The exponential integrator's coefficients for one step length h (module docs), from the
/// exponential of the augmented matrix h·[[A, I, 0], [0, 0, I], [0, 0, 0]] (2 × 2 blocks), whose
/// first block row is [e^{Ah}, ∫₀ʰ e^{Aσ} dσ, ∫₀ʰ e^{Aσ}(h − σ) dσ].
#[derive(Debug, Clone, Copy)]
struct Exponential {
    /// The step length h these are for \[s\] (NaN: none computed yet).
    h: f64,
    /// e^{Ah}, row-major: \[-, s; 1/s, -\].
    phi: [f64; 4],
    /// ∫₀ʰ e^{Aσ} dσ · e₁ \[s, -\]: the response to a constant rate of the error coordinate.
    d0: [f64; 2],
    /// ∫₀ʰ e^{Aσ} dσ · e₂ \[s², s\]: to a constant acceleration.
    g0: [f64; 2],
    /// (1/h) ∫₀ʰ e^{Aσ}(h − σ) dσ · e₂ \[s², s\]: to an acceleration growing linearly from 0 to 1
    /// over the step.
    g1: [f64; 2],
    /// ρh, the TD's stiffness bound times the step \[-\].
    rho_h: f64,
    /// The largest change of u or w over the step, and of y·ρh, for which a step takes this
    /// integrator \[-\] (module docs).
    limit: f64,
}

impl Exponential {
    const NONE: Exponential = Exponential {
        h: f64::NAN,
        phi: [0.0; 4],
        d0: [0.0; 2],
        g0: [0.0; 2],
        g1: [0.0; 2],
        rho_h: 0.0,
        limit: 0.0,
    };

    /// The coefficients of A = [[0, 1], [−k1, −k2]] over h > 0 (finite), by [`hsv_math::expm`].
    fn new(k1: f64, k2: f64, h: f64, rho_h: f64, limit: f64) -> Exponential {
        const N: usize = 6;
        let mut m = [[0.0_f64; N]; N];
        m[0][1] = h;
        m[1][0] = -k1 * h;
        m[1][1] = -k2 * h;
        for i in 0..4 {
            m[i][i + 2] = h;
        }
        let e = hsv_math::expm(&m);
        Exponential {
            h,
            phi: [e[0][0], e[0][1], e[1][0], e[1][1]],
            d0: [e[0][2], e[1][2]],
            g0: [e[0][3], e[1][3]],
            g1: [e[0][5] / h, e[1][5] / h],
            rho_h,
            limit,
        }
    }
}

impl ArctanTd {
    /// A new, unset TD (its first update starts at rest on its input).
    pub fn new(params: CheckedTdParams) -> Self {
        let p = params.0;
        ArctanTd {
            p,
            r2: p.r * p.r,
            b2_over_r: p.b2 / p.r,
            rho: p.stiffness(),
            k1: p.r * p.r * p.a1 * p.b1,
            k2: p.r * p.a2 * p.b2,
            ex: Exponential::NONE,
            rk4_only: false,
            x1: 0.0,
            x2: 0.0,
            v_prev: 0.0,
            set: false,
        }
    }

    /// Validates `params` and builds an unset TD.
    pub fn try_new(params: &TdParams) -> Result<Self, TdError> {
        Ok(Self::new(params.check()?))
    }

    /// The parameters.
    pub fn params(&self) -> &TdParams {
        &self.p
    }

    /// This TD with every update on RK4 sub-steps, the exponential integrator never used (the
    /// reference of the accuracy tests and of `docs/performance.md`).
    pub fn rk4_only(mut self) -> Self {
        self.rk4_only = true;
        self
    }

    /// The nonlinear remainder of Eq. 56's acceleration, −r²[a1 (atan u − u) + a2 (atan w − w)],
    /// at u = b1 (x1 − v), w = b2 x2 / r \[unit of v/s²\].
    #[inline]
    fn remainder(&self, u: f64, w: f64) -> f64 {
        -self.r2
            * (self.p.a1 * hsv_math::atan_remainder(u) + self.p.a2 * hsv_math::atan_remainder(w))
    }

    /// The largest max(\|Δu\|, \|Δw\|, y ρ dt) for which an update over `dt` takes the exponential
    /// integrator: its error estimate (module docs) max(\|Δu\|, \|Δw\|, y ρ dt)²/4 at most the larger
    /// of [`EXPONENTIAL_ERROR_FLOOR`] and RK4's (ρ h)⁴/120 on its sub-steps h.
    pub fn exponential_limit(&self, dt: f64) -> f64 {
        let rho_h = self.rho * dt / self.substeps(dt) as f64;
        let rk4 = rho_h.powi(4) / 120.0;
        2.0 * rk4.max(EXPONENTIAL_ERROR_FLOOR).sqrt()
    }

    /// One update by the exponential integrator (module docs), or `None` where the TD is too far
    /// from its linear regime for it (then RK4 takes the step). `dt` is finite and > 0.
    #[inline]
    fn exponential_update(&mut self, dt: f64, v: f64) -> Option<(f64, f64)> {
        if self.rk4_only {
            return None;
        }
        if self.ex.h.to_bits() != dt.to_bits() {
            let limit = self.exponential_limit(dt);
            self.ex = Exponential::new(self.k1, self.k2, dt, self.rho * dt, limit);
        }
        let v0 = self.v_prev;
        let m = (v - v0) / dt;
        let (e1, x2) = (self.x1 - v0, self.x2);
        let (u0, w0) = (self.p.b1 * e1, self.b2_over_r * x2);
        // (a NaN passes these tests and propagates into x1, x2, as it does through RK4; `larger`
        // is one instruction where f64::max, which must return the number beside a NaN, is four)
        let y0 = larger(u0.abs(), w0.abs());
        if y0 > hsv_math::ATAN_FAST_LIMIT {
            return None;
        }
        let n0 = self.remainder(u0, w0);
        let c = &self.ex;
        // z = (x1 − v(t), x2): ż = A z − m e₁ + N e₂
        let p1 = c.phi[0] * e1 + c.phi[1] * x2 - c.d0[0] * m + c.g0[0] * n0;
        let p2 = c.phi[2] * e1 + c.phi[3] * x2 - c.d0[1] * m + c.g0[1] * n0;
        let (u1, w1) = (self.p.b1 * p1, self.b2_over_r * p2);
        let y = larger(y0, larger(u1.abs(), w1.abs()));
        let change = larger(larger((u1 - u0).abs(), (w1 - w0).abs()), y * c.rho_h);
        if y > hsv_math::ATAN_FAST_LIMIT || change > c.limit {
            return None;
        }
        let dn = self.remainder(u1, w1) - n0;
        Some((v + (p1 + c.g1[0] * dn), p2 + c.g1[1] * dn))
    }

    /// Number of RK4 sub-steps an update over `dt` \[s\] uses (module docs).
    pub fn substeps(&self, dt: f64) -> usize {
        let n = (self.rho * dt / SUBSTEP_STIFFNESS).ceil();
        if n.is_nan() || n < 1.0 {
            1
        } else if n >= MAX_SUBSTEPS as f64 {
            MAX_SUBSTEPS
        } else {
            n as usize
        }
    }

    #[inline]
    fn accel(&self, x1: f64, x2: f64, v: f64) -> f64 {
        -self.r2
            * (self.p.a1 * hsv_math::atan(self.p.b1 * (x1 - v))
                + self.p.a2 * hsv_math::atan(self.b2_over_r * x2))
    }
}

impl Differentiator for ArctanTd {
    fn update(&mut self, dt: f64, v: f64) -> f64 {
        if !self.set {
            self.reset(v);
            return self.x2;
        }
        // not (dt > 0 and finite): 0·dt is NaN for an infinite or NaN dt (one ordered compare instead of the
        // integer classification the compiler makes of is_finite)
        if dt <= 0.0 || (dt * 0.0).is_nan() {
            self.v_prev = v;
            return self.x2;
        }
        if let Some((x1, x2)) = self.exponential_update(dt, v) {
            self.x1 = x1;
            self.x2 = x2;
            self.v_prev = v;
            return x2;
        }
        let n = self.substeps(dt);
        let h = dt / n as f64;
        let v0 = self.v_prev;
        let slope = (v - v0) / dt;
        let (mut x1, mut x2) = (self.x1, self.x2);
        for j in 0..n {
            let ta = j as f64 * h;
            let va = v0 + slope * ta;
            let vm = v0 + slope * (ta + 0.5 * h);
            let vb = if j + 1 == n { v } else { v0 + slope * (ta + h) };
            let k1x = x2;
            let k1v = self.accel(x1, x2, va);
            let k2x = x2 + 0.5 * h * k1v;
            let k2v = self.accel(x1 + 0.5 * h * k1x, k2x, vm);
            let k3x = x2 + 0.5 * h * k2v;
            let k3v = self.accel(x1 + 0.5 * h * k2x, k3x, vm);
            let k4x = x2 + h * k3v;
            let k4v = self.accel(x1 + h * k3x, k4x, vb);
            x1 += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
            x2 += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        }
        self.x1 = x1;
        self.x2 = x2;
        self.v_prev = v;
        x2
    }

    fn value(&self) -> f64 {
        self.x1
    }

    fn derivative(&self) -> f64 {
        self.x2
    }

    fn reset(&mut self, v0: f64) {
        self.x1 = v0;
        self.x2 = 0.0;
        self.v_prev = v0;
        self.set = true;
    }

    fn clear(&mut self) {
        self.x1 = 0.0;
        self.x2 = 0.0;
        self.v_prev = 0.0;
        self.set = false;
    }

    fn state(&self) -> [f64; 3] {
        [self.x1, self.x2, self.v_prev]
    }

    fn set_state(&mut self, state: [f64; 3]) {
        [self.x1, self.x2, self.v_prev] = state;
        self.set = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use std::f64::consts::PI;

    fn td(p: TdParams) -> ArctanTd {
        ArctanTd::try_new(&p).unwrap()
    }

    #[test]
    fn defaults_are_critically_damped() {
        let p = TdParams::default();
        assert_relative_eq!(p.linear_damping_ratio(), 1.0);
        assert_relative_eq!(p.linear_natural_frequency(), 20.0);
        assert_relative_eq!(p.stiffness(), 40.0);
    }

    #[test]
    fn first_update_starts_at_rest_on_the_input() {
        let mut d = td(TdParams::default());
        assert_relative_eq!(d.update(1e-3, 0.3), 0.0);
        assert_relative_eq!(d.value(), 0.3);
        d.clear();
        d.update(1e-3, -2.0);
        assert_relative_eq!(d.value(), -2.0);
    }

    #[test]
    fn constant_input_is_tracked_with_zero_derivative() {
        let mut d = td(TdParams::default());
        d.reset(0.0);
        let dt = 1e-3;
        for _ in 0..3000 {
            d.update(dt, 1.0);
        }
        // b1·1 = 1: the start is nonlinear, the end linear with a double pole at −20 rad/s.
        assert!((d.value() - 1.0).abs() < 1e-9, "{}", d.value());
        assert!(d.derivative().abs() < 1e-8, "{}", d.derivative());
    }

    #[test]
    fn ramp_slope_is_recovered_with_the_predicted_lag() {
        let p = TdParams::default();
        let mut d = td(p);
        d.reset(0.0);
        let (dt, k) = (1e-3, 0.05);
        let mut t = 0.0;
        for _ in 0..3000 {
            t += dt;
            d.update(dt, k * t);
        }
        // Transient (1 + r t)e^{−r t} ≈ 2e-24 after 3 s: only RK4's error remains.
        assert_relative_eq!(d.derivative(), k, max_relative = 1e-9);
        // a1 = a2: x1 − v → −b2 k/(b1 r) exactly, even outside the linear regime.
        assert_relative_eq!(
            d.value() - k * t,
            -p.b2 * k / (p.b1 * p.r),
            max_relative = 1e-6
        );
    }

    #[test]
    fn steep_ramp_lag_matches_the_nonlinear_formula() {
        // b2 k / r = 2·30/20 = 3: far outside the linear regime. Linearised about the steady state
        // the damping is r a2 b2 atan′(3) = 3.2/s: decay e^{−1.6 t}, 4e-11 after 15 s.
        let p = TdParams {
            a2: 0.8,
            ..TdParams::default()
        };
        let mut d = td(p);
        d.reset(0.0);
        let (dt, k) = (1e-3, 30.0);
        let mut t = 0.0;
        for _ in 0..15_000 {
            t += dt;
            d.update(dt, k * t);
        }
        let lag = -(p.a2 * (p.b2 * k / p.r).atan() / p.a1).tan() / p.b1;
        assert_relative_eq!(d.derivative(), k, max_relative = 1e-8);
        assert_relative_eq!(d.value() - k * t, lag, max_relative = 1e-6);
    }

    /// Linear-regime steady state: x2 = A ω |G| cos(ωt + ∠G), G(jω) = r²/(r + jω)², and the
    /// derivative error amplitude is A ω |G − 1| = A ω² √(ω² + 4r²)/(r² + ω²).
    #[test]
    fn sine_derivative_within_the_linear_filter_bound() {
        let p = TdParams::default();
        let (a, w) = (0.01, 2.0);
        let r = p.r;
        let g_mag = r * r / (r * r + w * w);
        let g_arg = -2.0 * (w / r).atan();
        let err_amp = a * w * w * (w * w + 4.0 * r * r).sqrt() / (r * r + w * w);
        let mut d = td(p);
        d.reset(0.0);
        let dt = 1e-3;
        let (mut max_err, mut max_dev) = (0.0_f64, 0.0_f64);
        for k in 1..=10_000 {
            let t = k as f64 * dt;
            let x2 = d.update(dt, a * (w * t).sin());
            if t > 2.0 + 2.0 * PI / w {
                max_err = max_err.max((x2 - a * w * (w * t).cos()).abs());
                max_dev = max_dev.max((x2 - a * w * g_mag * (w * t + g_arg).cos()).abs());
            }
        }
        // the bound: 1 % above the linear prediction (atan: < 1e-4 relative; hold: O(dt²))
        assert!(max_err <= 1.01 * err_amp, "{max_err} > {err_amp}");
        assert!(
            max_err >= 0.99 * err_amp,
            "{max_err} < {err_amp}: the lag analysis is off"
        );
        assert!(max_dev < 1e-3 * err_amp, "{max_dev}");
    }

    #[test]
    fn large_steps_are_sub_stepped_and_stay_accurate() {
        let p = TdParams::default();
        let d = td(p);
        assert_eq!(d.substeps(1e-3), 1);
        assert_eq!(d.substeps(0.04), 7);
        assert_eq!(d.substeps(1e9), MAX_SUBSTEPS);
        assert_eq!(d.substeps(f64::NAN), 1);
        // the same ramp sampled at 1 ms and at 50 ms ends at the same state
        let mut fine = td(p);
        let mut coarse = td(p);
        fine.reset(0.0);
        coarse.reset(0.0);
        for k in 1..=2000 {
            fine.update(1e-3, 0.1 * k as f64 * 1e-3);
        }
        for k in 1..=40 {
            coarse.update(0.05, 0.1 * k as f64 * 0.05);
        }
        assert_relative_eq!(fine.derivative(), coarse.derivative(), max_relative = 1e-6);
        assert_relative_eq!(fine.value(), coarse.value(), max_relative = 1e-6);
    }

    #[test]
    fn bad_dt_only_records_the_sample() {
        let mut d = td(TdParams::default());
        d.reset(1.0);
        for dt in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_relative_eq!(d.update(dt, 2.0), 0.0);
            assert_relative_eq!(d.value(), 1.0);
        }
    }

    #[test]
    fn every_field_is_validated_by_name() {
        let base = TdParams::default();
        let cases: [(&str, TdParams); 5] = [
            ("r", TdParams { r: 0.0, ..base }),
            ("a1", TdParams { a1: -1.0, ..base }),
            (
                "b1",
                TdParams {
                    b1: f64::NAN,
                    ..base
                },
            ),
            (
                "a2",
                TdParams {
                    a2: f64::INFINITY,
                    ..base
                },
            ),
            ("b2", TdParams { b2: 0.0, ..base }),
        ];
        for (field, p) in cases {
            match p.check() {
                Err(TdError::InvalidParam { field: f, .. }) => assert_eq!(f, field),
                Ok(_) => panic!("{field} accepted"),
            }
        }
        assert!(base.check().is_ok());
    }

    /// e^{At} for the critically damped defaults: e^{−rt} [[1 + rt, t], [−r² t, 1 − rt]], and the
    /// integrals of it the input terms use (closed forms by integration by parts).
    #[test]
    fn exponential_coefficients_match_the_closed_form() {
        let r: f64 = 20.0;
        for h in [1e-4, 1e-3, 0.05, 3.0] {
            let c = Exponential::new(r * r, 2.0 * r, h, 2.0 * r * h, 0.0);
            let e = (-r * h).exp();
            let phi = [e * (1.0 + r * h), e * h, -e * r * r * h, e * (1.0 - r * h)];
            for (a, b) in c.phi.iter().zip(phi) {
                assert_relative_eq!(*a, b, max_relative = 1e-12, epsilon = 1e-14);
            }
            // (epsilon: at rh = 60 the exact e^{Ah} is 1e-24 and the nine squarings leave 1e-16)
            // ∫₀ʰ σ e^{−rσ} dσ and ∫₀ʰ (1 − rσ) e^{−rσ} dσ = h e^{−rh}
            // (1 − e^{−rh}(1 + rh))/r², written with expm1 against the cancellation at small rh
            let i1 = (-(-r * h).exp_m1() - r * h * e) / (r * r);
            assert_relative_eq!(c.g0[0], i1, max_relative = 1e-12, epsilon = 1e-14);
            assert_relative_eq!(c.g0[1], h * e, max_relative = 1e-12, epsilon = 1e-14);
            // ∫₀ʰ (1 + rσ) e^{−rσ} dσ = (2 − e^{−rh}(2 + rh))/r
            let d00 = (-2.0 * (-r * h).exp_m1() - r * h * e) / r;
            assert_relative_eq!(c.d0[0], d00, max_relative = 1e-12, epsilon = 1e-14);
            assert_relative_eq!(c.d0[1], -r * r * i1, max_relative = 1e-12, epsilon = 1e-14);
            // (1/h)∫₀ʰ (h − σ)(1 − rσ) e^{−rσ} dσ = (1/h)∫₀ʰ σ e^{−rσ} dσ
            assert_relative_eq!(c.g1[1], i1 / h, max_relative = 1e-12, epsilon = 1e-14);
        }
    }

    /// Where the rule takes the exponential integrator, its one-step error against a reference
    /// (RK4 over 512 sub-updates of the same linearly interpolated input) stays within twice its
    /// estimate, max(floor, RK4's), relative to the step's change of x2 (x1: times dt); and in the
    /// tracking regime at 1 ms (spec §7) the rule does take it.
    #[test]
    fn exponential_steps_stay_within_their_error_estimate() {
        let mut taken = 0;
        for r in [0.228, 2.0, 11.87, 28.5, 200.0] {
            let p = TdParams {
                r,
                ..TdParams::default()
            };
            for y in [1e-5, 1e-4, 1e-3, 3e-3, 1e-2, 3e-2, 6e-2, 0.2] {
                for dt in [1e-4, 1e-3, 1e-2, 0.1] {
                    let (v0, m) = (0.3, 0.01);
                    let mut ex = ArctanTd::try_new(&p).unwrap();
                    ex.set_state([v0 + y, 0.7 * y * r / p.b2, v0]);
                    let mut fine = ex.clone().rk4_only();
                    let n = 512;
                    for j in 1..=n {
                        fine.update(dt / n as f64, v0 + m * dt * j as f64 / n as f64);
                    }
                    // the scale of the step's change of x2: the linear acceleration's size times dt
                    let (u_end, w_end) = (p.b1 * (fine.x1 - v0 - m * dt), fine.x2 * p.b2 / r);
                    let d = dt
                        * r
                        * r
                        * (p.a1 * y.max(u_end.abs()) + p.a2 * (0.7 * y).max(w_end.abs()));
                    let rho_h = ex.rho * dt / ex.substeps(dt) as f64;
                    let estimate = (rho_h.powi(4) / 120.0).max(EXPONENTIAL_ERROR_FLOOR);
                    if let Some((x1, x2)) = ex.exponential_update(dt, v0 + m * dt) {
                        taken += 1;
                        let (e1, e2) = ((x1 - fine.x1).abs(), (x2 - fine.x2).abs());
                        // + the reference's own round-off over 512 sub-updates (x1 ≈ 0.3)
                        assert!(
                            e2 <= 2.0 * estimate * d + 1e-16 * r
                                && e1 <= 2.0 * estimate * d * dt + 1e-13,
                            "r {r} y {y} dt {dt}: error {e1:e}, {e2:e}, estimate {estimate:e}"
                        );
                    } else if dt <= 1e-3 && y <= 1e-4 {
                        panic!("r {r} y {y} dt {dt}: the rule declined the linear regime");
                    }
                }
            }
        }
        assert!(taken > 40, "{taken}");
    }

    /// The exponential integrator and RK4 agree over a whole tracking run in the linear regime
    /// (a sine of 0.01 rad at 2 rad/s through the defaults, 10 s at 1 ms).
    #[test]
    fn exponential_and_rk4_runs_agree() {
        let mut ex = td(TdParams::default());
        let mut rk = td(TdParams::default()).rk4_only();
        ex.reset(0.0);
        rk.reset(0.0);
        let mut max_dev = 0.0_f64;
        for k in 1..=10_000 {
            let v = 0.01 * (2.0 * k as f64 * 1e-3).sin();
            max_dev = max_dev.max((ex.update(1e-3, v) - rk.update(1e-3, v)).abs());
        }
        // the derivative's amplitude is 0.02 rad/s; RK4's own error on it is ≈ 1e-9 relative
        assert!(max_dev < 1e-10, "{max_dev}");
        assert!(
            max_dev > 0.0,
            "the two integrators gave identical bits: one path is not run"
        );
    }

    /// A NaN input propagates into the state on either integrator (the engine's finiteness check
    /// then stops the run), instead of being swallowed by the exponential path's tests.
    #[test]
    fn a_nan_input_propagates_on_both_integrators() {
        for rk4 in [false, true] {
            let mut d = td(TdParams::default());
            if rk4 {
                d = d.rk4_only();
            }
            d.reset(0.01);
            d.update(1e-3, 0.01);
            assert!(d.update(1e-3, f64::NAN).is_nan(), "rk4 only: {rk4}");
            assert!(d.value().is_nan(), "rk4 only: {rk4}");
        }
    }
}
