//! Reference generators: what the controller is asked to track (spec `fahv-model.md` §6.1).
//!
//! The paper's command is a step in V and h shaped by the second-order filter
//! ω²/(s² + 2ζωs + ω²) ([`ReferenceFilter`]); [`ConstantReference`] holds a trim point (the
//! closed-loop linearisation uses it). A user's own reference is any [`ReferenceGenerator`].

use hsv_core::{Reference, StateVector};

/// Produces the commanded trajectory; advanced by the engine with the plant's step.
pub trait ReferenceGenerator {
    /// The reference (values and derivatives) at the current time.
    fn reference(&self) -> Reference;
    /// Advances by `dt` \[s\].
    fn advance(&mut self, dt: f64);
}

/// The reference filter ω²/(s² + 2ζωs + ω²) for V and h (spec §6.1), integrated by RK4 with the
/// plant's step.
#[derive(Debug, Clone, Copy)]
pub struct ReferenceFilter {
    omega: f64,
    zeta: f64,
    command: [f64; 2],
    /// \[V_d, V̇_d, h_d, ḣ_d\].
    state: [f64; 4],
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
        }
    }
    fn accel(&self, x: f64, xd: f64, c: f64) -> f64 {
        self.omega * self.omega * (c - x) - 2.0 * self.zeta * self.omega * xd
    }
    fn deriv(&self, s: &[f64; 4]) -> [f64; 4] {
        [
            s[1],
            self.accel(s[0], s[1], self.command[0]),
            s[3],
            self.accel(s[2], s[3], self.command[1]),
        ]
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
        let s = self.state;
        let k1 = self.deriv(&s);
        let k2 = self.deriv(&s.axpy(0.5 * dt, &k1));
        let k3 = self.deriv(&s.axpy(0.5 * dt, &k2));
        let k4 = self.deriv(&s.axpy(dt, &k3));
        self.state = s
            .axpy(dt / 6.0, &k1)
            .axpy(dt / 3.0, &k2)
            .axpy(dt / 3.0, &k3)
            .axpy(dt / 6.0, &k4);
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
