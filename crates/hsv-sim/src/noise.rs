//! Measurement noise (scenario `[noise]`): the controller measures the rigid state plus a seeded
//! Gaussian draw; the plant, the metrics and the trace keep the true state.

use hsv_core::RigidState;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Zero-mean Gaussian measurement noise on the rigid state \[V, γ, h, α, q\] (scenario `[noise]`).
///
/// Drawn from its own `ChaCha8Rng`, seeded with `seed ^ NOISE_SEED_SALT`, so that the observers'
/// weights (drawn from the generator seeded with `seed`) do not change when noise is switched on.
/// Per control step, components in order V, γ, h, α, q, one standard normal each by the Box–Muller
/// transform of two 53-bit uniforms (the second variate is discarded: simple, and the draws of one
/// component do not depend on which others are on). A component with σ = 0 draws nothing; with every σ = 0
/// the runner does not create the generator at all, so noiseless runs are unchanged bit for bit.
#[derive(Debug, Clone)]
pub struct MeasurementNoise {
    /// σ of each component, in its units (V ft/s, γ rad, h ft, α rad, q rad/s).
    sigma: RigidState,
    rng: ChaCha8Rng,
}

/// XOR-ed into the scenario seed for the noise generator ("noise" in ASCII).
pub const NOISE_SEED_SALT: u64 = 0x006e_6f69_7365;

impl MeasurementNoise {
    /// The noise of standard deviations `sigma` (each in its component's unit: V ft/s, γ rad, h ft,
    /// α rad, q rad/s) drawn from the generator of `seed`; `None` when every σ is 0.
    pub fn new(sigma: RigidState, seed: u64) -> Option<Self> {
        let any = [sigma.v, sigma.gamma, sigma.h, sigma.alpha, sigma.q]
            .iter()
            .any(|s| *s > 0.0);
        any.then(|| MeasurementNoise {
            sigma,
            rng: ChaCha8Rng::seed_from_u64(seed ^ NOISE_SEED_SALT),
        })
    }
    fn unit(&mut self) -> f64 {
        use rand::Rng;
        (self.rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.unit(); // (0, 1]
        let u2 = self.unit();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
    /// The measured state: `x` plus one draw.
    pub fn apply(&mut self, x: RigidState) -> RigidState {
        let s = self.sigma;
        let mut y = x;
        // drawn in the order V, γ, h, α, q (the documented draw order)
        for (value, sigma) in [
            (&mut y.v, s.v),
            (&mut y.gamma, s.gamma),
            (&mut y.h, s.h),
            (&mut y.alpha, s.alpha),
            (&mut y.q, s.q),
        ] {
            if sigma > 0.0 {
                *value += sigma * self.normal();
            }
        }
        y
    }
}
