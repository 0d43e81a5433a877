//! The elevator value δe⁻ the control-oriented model uses in f_γ (spec `fahv-model.md` §4).
//!
//! Shared by every controller built on the nominal model (`hsv-smpc`, `hsv-baselines`), so that a
//! comparison of control laws uses the same model.

/// The elevator value δe⁻ used in f_γ (spec §4).
///
/// Feeding the last applied δe into f_γ closes a fast positive loop through the elevator's lift
/// (spec §4), so the model uses a fixed value (by default the trim elevator at the initial
/// condition) or a slow low-pass of the applied elevator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ElevatorReference {
    /// A fixed δe⁻ \[rad\].
    Fixed(f64),
    /// A first-order low-pass of the applied δe with time constant `tau` \[s\] (≳ 30 s),
    /// starting at `value` \[rad\].
    LowPass {
        /// Time constant \[s\].
        tau: f64,
        /// Current value \[rad\].
        value: f64,
    },
}

impl ElevatorReference {
    /// The current δe⁻ \[rad\].
    pub fn value(&self) -> f64 {
        match *self {
            ElevatorReference::Fixed(v) => v,
            ElevatorReference::LowPass { value, .. } => value,
        }
    }

    /// Sets the current value of the low-pass (a fixed δe⁻ is left as it is).
    pub fn set_value(&mut self, v: f64) {
        if let ElevatorReference::LowPass { value, .. } = self {
            *value = v;
        }
    }

    /// Advances the low-pass over `dt` \[s\] toward the `applied` elevator \[rad\] (no-op when fixed).
    pub fn advance(&mut self, dt: f64, applied: f64) {
        if let ElevatorReference::LowPass { tau, value } = self {
            *value += (applied - *value) * (dt / *tau).min(1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_stays_and_low_pass_converges() {
        let mut f = ElevatorReference::Fixed(0.2);
        let mut l = ElevatorReference::LowPass {
            tau: 1.0,
            value: 0.0,
        };
        for _ in 0..10_000 {
            f.advance(1e-3, 1.0);
            l.advance(1e-3, 1.0);
        }
        assert!((f.value() - 0.2).abs() < 1e-15);
        // 10 s = 10 τ: within e^-10 of the input
        assert!((l.value() - 1.0).abs() < 1e-4, "{}", l.value());
    }
}
