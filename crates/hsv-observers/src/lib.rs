//! The baseline disturbance observers the paper compares its ELM against (paper §5, "SMPC + RBF" and
//! "SMPC + ESO"; spec `fahv-model.md` §5). A scenario selects each loop's observer by its kind in
//! the registry of `hsv-scenario` (`builtin::observers`).
//!
//! - [`RbfObserver`]: the RBF neural-network adaptive observer of the sliding-mode literature the
//!   paper cites (its ref. \[12\]): Gaussian features on fixed centres, the same adaptation law as the
//!   ELM (it is the same [`hsv_elm::AdaptiveLinearObserver`] core with another feature map).
//! - [`Eso`]: the linear extended state observer with Gao's bandwidth parametrisation (paper
//!   ref. \[21\]), the one model-based observer here: it reads the measured state and the nominal
//!   model rate instead of the error and the surface.
//!
//! The per-channel defaults share the error scales and nominal prediction horizons of `hsv-elm`
//! ([`hsv_elm::channel_error_scale`], [`hsv_elm::nominal_prediction_horizon`]).

mod eso;
mod rbf;

pub use eso::{Eso, EsoParams};
pub use rbf::{
    CheckedRbfParams, GaussianFeatures, RbfObserver, RbfParams, critical_learning_rate_of,
    feature_norm_sq_at_zero,
};

/// Errors of this crate: a parameter outside its range (the run cannot start).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObserverError {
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

impl From<hsv_elm::ElmError> for ObserverError {
    fn from(e: hsv_elm::ElmError) -> Self {
        match e {
            hsv_elm::ElmError::InvalidParam {
                field,
                expected,
                found,
            } => ObserverError::InvalidParam {
                field,
                expected,
                found,
            },
        }
    }
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn positive(field: &'static str, value: f64) -> Result<f64, ObserverError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(ObserverError::InvalidParam {
            field,
            expected: "a finite value > 0",
            found: value,
        })
    }
}
