//! Reference generators: what the controller is asked to track (spec `fahv-model.md` §6.1).
//!
//! The paper's command is a step in V and h shaped by the second-order filter
//! ω²/(s² + 2ζωs + ω²) ([`ReferenceFilter`]); [`ConstantReference`] holds a trim point (the
//! closed-loop linearisation uses it). A user's own reference is any [`ReferenceGenerator`].

use hsv_core::Reference;

/// Produces the commanded trajectory; advanced by the engine with the plant's step.
pub trait ReferenceGenerator {
    /// The reference (values and derivatives) at the current time.
    fn reference(&self) -> Reference;
    /// Advances by `dt` \[s\].
    fn advance(&mut self, dt: f64);
}

/// The reference filter ω²/(s² + 2ζωs + ω²) for V and h (spec §6.1), advanced exactly with the
/// plant's step: the filter is linear and its command constant, so each step is the transition
/// matrix e^{A dt} of A = [[0, 1], [−ω², −2ζω]] applied to (x − command, ẋ) (computed once per
/// step length by [`hsv_math::expm`]; RK4 did the same to 10⁻²⁰ relative at ω dt = 3·10⁻⁵, at
/// four times the cost).
#[derive(Debug, Clone, Copy)]
pub struct ReferenceFilter {
    omega: f64,
    zeta: f64,
    command: [f64; 2],
    /// \[V_d, V̇_d, h_d, ḣ_d\].
    state: [f64; 4],
    /// The step length `phi` is for \[s\] (NaN: none yet), and e^{A dt} row-major \[-, s; 1/s, -\].
    dt: f64,
    phi: [f64; 4],
}

impl ReferenceFilter {
    /// A filter at rest at (`v0` \[ft/s\], `h0` \[ft\]) driven toward (`v_c` \[ft/s\], `h_c` \[ft\]),
    /// natural frequency `omega` \[rad/s\], damping `zeta` \[-\].
    pub fn new(omega: f64, zeta: f64, v0: f64, h0: f64, v_c: f64, h_c: f64) -> Self {
        ReferenceFilter {
            omega,
            zeta,
            command: [v_c, h_c],
            state: [v0, 0.0, h0, 0.0],
            dt: f64::NAN,
            phi: [1.0, 0.0, 0.0, 1.0],
        }
    }
    fn accel(&self, x: f64, xd: f64, c: f64) -> f64 {
        self.omega * self.omega * (c - x) - 2.0 * self.zeta * self.omega * xd
    }
}

impl ReferenceGenerator for ReferenceFilter {
    fn reference(&self) -> Reference {
        let s = &self.state;
        Reference {
            v: s[0],
            v_dot: s[1],
            v_ddot: self.accel(s[0], s[1], self.command[0]),
            h: s[2],
            h_dot: s[3],
            h_ddot: self.accel(s[2], s[3], self.command[1]),
        }
    }
    fn advance(&mut self, dt: f64) {
        if self.dt.to_bits() != dt.to_bits() {
            let (w, z) = (self.omega, self.zeta);
            let e = hsv_math::expm(&[[0.0, dt], [-w * w * dt, -2.0 * z * w * dt]]);
            self.phi = [e[0][0], e[0][1], e[1][0], e[1][1]];
            self.dt = dt;
        }
        let p = &self.phi;
        for (i, c) in self.command.iter().enumerate() {
            let (x, xd) = (self.state[2 * i] - c, self.state[2 * i + 1]);
            self.state[2 * i] = c + (p[0] * x + p[1] * xd);
            self.state[2 * i + 1] = p[2] * x + p[3] * xd;
        }
    }
}

/// A reference that never moves.
#[derive(Debug, Clone, Copy, Default)]
pub struct ConstantReference(pub Reference);

impl ReferenceGenerator for ConstantReference {
    fn reference(&self) -> Reference {
        self.0
    }
    fn advance(&mut self, _dt: f64) {}
}

impl<T: ReferenceGenerator + ?Sized> ReferenceGenerator for Box<T> {
    fn reference(&self) -> Reference {
        (**self).reference()
    }
    fn advance(&mut self, dt: f64) {
        (**self).advance(dt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The underdamped step response x(t) = c − (c − x₀) e^{−ζωt} (cos ω_d t + ζ/√(1−ζ²) sin ω_d t),
    /// ω_d = ω√(1 − ζ²), and its derivative, at 1 ms steps and at one 100 s step alike.
    #[test]
    fn the_filter_is_the_exact_step_response() {
        let (w, z, v0, vc, h0, hc): (f64, f64, f64, f64, f64, f64) =
            (0.03, 0.95, 7846.4, 8820.0, 85000.0, 86000.0);
        let exact = |t: f64, x0: f64, c: f64| {
            let wd = w * (1.0 - z * z).sqrt();
            let k = z / (1.0 - z * z).sqrt();
            let e = (-z * w * t).exp();
            let x = c - (c - x0) * e * ((wd * t).cos() + k * (wd * t).sin());
            let xd = (c - x0) * e * (w * w / wd) * (wd * t).sin();
            (x, xd)
        };
        let mut fine = ReferenceFilter::new(w, z, v0, h0, vc, hc);
        let mut coarse = fine;
        for _ in 0..100_000 {
            fine.advance(1e-3);
        }
        coarse.advance(100.0);
        for f in [fine, coarse] {
            let r = f.reference();
            let ((v, vd), (h, hd)) = (exact(100.0, v0, vc), exact(100.0, h0, hc));
            approx::assert_relative_eq!(r.v, v, max_relative = 1e-13);
            approx::assert_relative_eq!(r.h, h, max_relative = 1e-13);
            approx::assert_relative_eq!(r.v_dot, vd, max_relative = 1e-9);
            approx::assert_relative_eq!(r.h_dot, hd, max_relative = 1e-9);
        }
    }

    #[test]
    fn the_filter_settles_on_the_command_with_zero_rates() {
        let mut f = ReferenceFilter::new(0.03, 0.95, 7846.4, 85000.0, 8820.0, 86000.0);
        for _ in 0..600_000 {
            f.advance(1e-3);
        }
        let r = f.reference();
        approx::assert_abs_diff_eq!(r.v, 8820.0, epsilon = 1e-3);
        approx::assert_abs_diff_eq!(r.h, 86000.0, epsilon = 1e-3);
        approx::assert_abs_diff_eq!(r.v_dot, 0.0, epsilon = 1e-5);
        approx::assert_abs_diff_eq!(r.h_ddot, 0.0, epsilon = 1e-6);
    }
}
