//! Tracking differentiators: the derivative of a virtual command without differentiating it.
//!
//! The backstepping laws of spec `fahv-model.md` §5 (paper Eq. 42, 48, 54) need γ̇_d, α̇_d and q̇_d,
//! the derivatives of virtual commands that are only known sample by sample. This crate provides
//!
//! - [`ArctanTd`]: the arctangent tracking differentiator of the paper's Eq. 56 (spec §5, §7),
//! - [`FirstOrderDiff`]: the classical first-order filter of dynamic surface control (DSC),
//!   τẋ = v − x with derivative estimate (v − x)/τ, for comparison,
//!
//! both behind the small [`Differentiator`] trait, and [`DifferentiatorParams`], which builds either
//! one from configuration so that a scenario chooses by data, not by code.
//!
//! # Sampling convention (both differentiators)
//! `update(dt, v)` advances the state from the previous sample to this one with the input
//! *interpolated linearly* between the previous sample and `v` (a first-order hold). That is causal
//! (both samples are known when `update` is called) and exact for ramps, so a ramp's slope is
//! recovered without the half-step bias of holding either end sample.
//!
//! A new differentiator is *unset*: its first `update` sets x1 = v (x = v), x2 = 0 and returns 0, so a
//! virtual command that starts far from zero causes no start-up transient. [`Differentiator::reset`]
//! sets the state explicitly; [`Differentiator::clear`] returns it to unset.
//!
//! Steps with `dt` not finite or not positive do not integrate; they only record the sample.
//! Nothing here panics or allocates after construction.

mod arctan;
mod first_order;

pub use arctan::{
    ArctanTd, CheckedTdParams, EXPONENTIAL_ERROR_FLOOR, MAX_SUBSTEPS, SUBSTEP_STIFFNESS, TdParams,
};
pub use first_order::{DEFAULT_TAU, FirstOrderDiff};

/// Errors of this crate: a parameter outside its range (the run cannot start).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TdError {
    /// A parameter is outside its valid range or not finite.
    #[error("invalid {field}: expected {expected}, found {found}")]
    InvalidParam {
        /// The parameter's field name.
        field: &'static str,
        /// The valid range, in words.
        expected: &'static str,
        /// The value found.
        found: f64,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, TdError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(TdError::InvalidParam {
            field,
            expected: "a finite value > 0",
            found: value,
        })
    }
}

/// A differentiator: tracks a sampled signal v and estimates its derivative v̇.
pub trait Differentiator {
    /// Advances over `dt` \[s\] to the new sample `v` and returns the derivative estimate
    /// [unit of v per s].
    fn update(&mut self, dt: f64, v: f64) -> f64;
    /// The tracked value (x1 for the TD) [unit of v].
    fn value(&self) -> f64;
    /// The derivative estimate (x2 for the TD) [unit of v per s].
    fn derivative(&self) -> f64;
    /// Sets the state to rest at `v0`: value v0, derivative 0.
    fn reset(&mut self, v0: f64);
    /// Returns to the unset state: the next `update` starts at rest on its input.
    fn clear(&mut self);
    /// The continuous state (tracked value, derivative, last input sample), for analysis tools.
    fn state(&self) -> [f64; 3];
    /// Restores a state written by [`Differentiator::state`] (the differentiator counts as set).
    fn set_state(&mut self, state: [f64; 3]);
}

/// Which differentiator to use, with its parameters (a scenario picks one by configuration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DifferentiatorParams {
    /// The arctangent TD of Eq. 56.
    Arctan(TdParams),
    /// The first-order filter τẋ = v − x.
    FirstOrder {
        /// Filter time constant τ \[s\] (must be > 0; [`DEFAULT_TAU`] = 0.05 matches the default TD's
        /// bandwidth r = 20 rad/s).
        tau: f64,
    },
}

impl Default for DifferentiatorParams {
    /// The arctangent TD with [`TdParams::default`].
    fn default() -> Self {
        DifferentiatorParams::Arctan(TdParams::default())
    }
}

impl DifferentiatorParams {
    /// Validates the parameters without building.
    pub fn check(&self) -> Result<(), TdError> {
        match self {
            DifferentiatorParams::Arctan(p) => p.check().map(|_| ()),
            DifferentiatorParams::FirstOrder { tau } => positive("tau", *tau).map(|_| ()),
        }
    }

    /// Builds the chosen differentiator (unset, see the crate docs).
    pub fn build(&self) -> Result<Box<dyn Differentiator + Send>, TdError> {
        Ok(match self {
            DifferentiatorParams::Arctan(p) => Box::new(ArctanTd::new(p.check()?)),
            DifferentiatorParams::FirstOrder { tau } => Box::new(FirstOrderDiff::new(*tau)?),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn build_selects_the_variant() {
        let mut td = DifferentiatorParams::default().build().unwrap();
        let mut fo = DifferentiatorParams::FirstOrder { tau: 0.05 }
            .build()
            .unwrap();
        for d in [&mut td, &mut fo] {
            d.reset(0.0);
            let dt = 1e-3;
            let mut last = 0.0;
            for k in 1..=3000 {
                last = d.update(dt, 2.0 * k as f64 * dt);
            }
            assert_relative_eq!(last, 2.0, max_relative = 1e-6);
        }
    }

    #[test]
    fn build_rejects_bad_tau() {
        for tau in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let err = DifferentiatorParams::FirstOrder { tau }
                .build()
                .err()
                .unwrap();
            assert!(err.to_string().contains("tau"), "{err}");
        }
        let err = DifferentiatorParams::Arctan(TdParams {
            r: -2.0,
            ..TdParams::default()
        })
        .check()
        .unwrap_err();
        assert_eq!(
            err.to_string(),
            "invalid r: expected a finite value > 0, found -2"
        );
    }
}
