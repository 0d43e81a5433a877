//! Fixed-step integration of a [`Plant`]: the classical fourth-order Runge–Kutta
//! method the runner uses (spec `fahv-model.md` §3; error O(dt⁴), checked against an adaptive
//! Dormand–Prince integrator in `hsv-dynamics`' tests).

use crate::Plant;

/// A state vector the integrators can combine: x + a·y, finiteness, max-norm.
pub trait StateVector: Copy {
    /// Returns `self + a * other`.
    fn axpy(&self, a: f64, other: &Self) -> Self;
    /// True when every component is finite.
    fn is_finite(&self) -> bool;
    /// The component-wise values, in state order.
    fn as_slice(&self) -> &[f64];
    /// The component-wise values, mutable (to set a state from a vector, e.g. in a linearisation).
    fn as_mut_slice(&mut self) -> &mut [f64];
}

impl<const N: usize> StateVector for [f64; N] {
    fn axpy(&self, a: f64, other: &Self) -> Self {
        let mut out = *self;
        for (o, y) in out.iter_mut().zip(other) {
            *o += a * y;
        }
        out
    }
    fn is_finite(&self) -> bool {
        self.iter().all(|x| x.is_finite())
    }
    fn as_slice(&self) -> &[f64] {
        self
    }
    fn as_mut_slice(&mut self) -> &mut [f64] {
        self
    }
}

/// A one-step method advancing a plant from t to t + dt with the input held (zero-order hold).
pub trait Integrator {
    /// Returns x(t + dt).
    fn step<P: Plant>(
        &mut self,
        plant: &P,
        t: f64,
        x: &P::State,
        u: &P::Input,
        dt: f64,
    ) -> P::State;
}

/// The classical fourth-order Runge–Kutta method.
#[derive(Debug, Clone, Copy, Default)]
pub struct Rk4;

impl Integrator for Rk4 {
    fn step<P: Plant>(
        &mut self,
        plant: &P,
        t: f64,
        x: &P::State,
        u: &P::Input,
        dt: f64,
    ) -> P::State {
        let k1 = plant.derivative(t, x, u);
        let k2 = plant.derivative(t + 0.5 * dt, &x.axpy(0.5 * dt, &k1), u);
        let k3 = plant.derivative(t + 0.5 * dt, &x.axpy(0.5 * dt, &k2), u);
        let k4 = plant.derivative(t + dt, &x.axpy(dt, &k3), u);
        x.axpy(dt / 6.0, &k1)
            .axpy(dt / 3.0, &k2)
            .axpy(dt / 3.0, &k3)
            .axpy(dt / 6.0, &k4)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Decay;
    impl Plant for Decay {
        type State = [f64; 1];
        type Input = f64;
        fn derivative(&self, _t: f64, x: &[f64; 1], u: &f64) -> [f64; 1] {
            [-x[0] + u]
        }
    }

    #[test]
    fn rk4_is_fourth_order_on_linear_decay() {
        let err = |dt: f64| {
            let mut x = [1.0];
            let n = (1.0 / dt).round() as usize;
            for i in 0..n {
                x = Rk4.step(&Decay, i as f64 * dt, &x, &0.0, dt);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }
}
