//! The RBF neural-network adaptive observer (spec `fahv-model.md` §5 baselines; the RBF-NN
//! observers of the sliding-mode literature the paper cites as its ref. \[12\]).
//!
//! ```text
//! h_i(e) = exp(−(e − c_i)² / (2 width²)),   c_i evenly spaced over [−e_range, e_range]
//! D̂ = Ŵ·h,   Ŵ̇ = η (s h − σ Ŵ)   (optional projection ‖Ŵ‖ ≤ W_max)
//! ```
//! The adaptation is the ELM's (paper Eq. 13, same sign and Lyapunov argument, see `hsv-elm`): both
//! observers are [`AdaptiveLinearObserver`]s and differ only in the feature map — fixed, localised
//! Gaussian bumps here, random global sigmoids in the ELM. Discretisation as in
//! [`hsv_elm::adaptive`]. Errors far outside [−e_range, e_range] make every h_i ≈ 0: the estimate
//! then fades and adaptation stalls, the RBF's known limited responsiveness.
//!
//! # Defaults
//! n = 11 centres over ±2·e_ref with width e_ref (e_ref = [`hsv_elm::channel_error_scale`]):
//! spacing 0.4·e_ref, so neighbouring bumps overlap and D̂ is smooth in e. The learning rate is the
//! critical-damping value of ṡ = −s/T + D − D̂ computed as for the ELM but with the exact
//! ‖h(0)‖² = Σ exp(−c_i²/width²) ≈ 4.42 of these centres: η = 1/(4T²‖h(0)‖²)
//! ([`RbfParams::critical_learning_rate`]), T the channel's [`hsv_elm::nominal_prediction_horizon`].

use crate::ObserverError;
use hsv_core::{Channel, ChannelSignals, Observer};
use hsv_elm::{
    Adaptation, AdaptiveLinearObserver, CheckedAdaptation, FeatureMap, channel_error_scale,
    nominal_prediction_horizon,
};

/// Largest number of centres accepted (guards against absurd allocations).
const MAX_CENTRES: usize = 1 << 16;

/// Parameters of the RBF observer (unchecked; see [`RbfParams::check`]). `Default` gives the
/// velocity channel's values ([`RbfParams::per_channel_defaults`]`(Channel::V)`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RbfParams {
    /// Number of centres n [-] (default 11; 1 ≤ n ≤ 65536).
    pub centres: usize,
    /// Half-range of the centres [unit of e] (default 2·e_ref, 2 ft/s for V; > 0).
    pub e_range: f64,
    /// Gaussian width [unit of e] (default e_ref, 1 ft/s for V; > 0).
    pub width: f64,
    /// The adaptation of the weights Ŵ (default [`Adaptation::new`]`(η)` with the critical
    /// learning rate η = 1/(4T²‖h(0)‖²) ≈ 0.0565 \[1/s²\] for V with T = 1 s
    /// ([`RbfParams::critical_learning_rate`]), W0 = 0, no leakage, no projection of ‖Ŵ‖).
    pub adaptation: Adaptation,
}

impl Default for RbfParams {
    fn default() -> Self {
        RbfParams::per_channel_defaults(Channel::V)
    }
}

impl RbfParams {
    /// Documented defaults for one channel (module docs): 11 centres over ±2·e_ref, width e_ref,
    /// W0 = 0, no leakage or projection, η critical at the channel's nominal horizon.
    pub fn per_channel_defaults(channel: Channel) -> RbfParams {
        RbfParams::for_channel(channel, nominal_prediction_horizon(channel))
    }

    /// The per-channel defaults with η critical for the controller's own horizon `t_pred` \[s\].
    pub fn for_channel(channel: Channel, t_pred: f64) -> RbfParams {
        let e_ref = channel_error_scale(channel);
        let mut p = RbfParams {
            centres: 11,
            e_range: 2.0 * e_ref,
            width: e_ref,
            adaptation: Adaptation::new(0.0),
        };
        p.adaptation.learning_rate = p.critical_learning_rate(t_pred);
        p
    }

    /// The i-th centre c_i = −e_range + 2·e_range·i/(n − 1) (0 when n = 1) [unit of e].
    pub fn centre(&self, i: usize) -> f64 {
        if self.centres <= 1 {
            0.0
        } else {
            -self.e_range + 2.0 * self.e_range * i as f64 / (self.centres - 1) as f64
        }
    }

    /// ‖h(0)‖² = Σ exp(−c_i²/width²) [-].
    pub fn feature_norm_sq_at_zero(&self) -> f64 {
        let centres: Vec<f64> = (0..self.centres).map(|i| self.centre(i)).collect();
        feature_norm_sq_at_zero(&centres, self.width)
    }

    /// Critical-damping learning rate 1/(4T²‖h(0)‖²) [1/s²] for horizon `t_pred` = T \[s\]
    /// (`hsv-elm` crate docs); NaN when T is not finite and > 0 or ‖h(0)‖² is not positive.
    pub fn critical_learning_rate(&self, t_pred: f64) -> f64 {
        critical_learning_rate_of(self.feature_norm_sq_at_zero(), t_pred)
    }

    /// Validates every field; errors name the field, the expected range and the value found.
    pub fn check(&self) -> Result<CheckedRbfParams, ObserverError> {
        if !(1..=MAX_CENTRES).contains(&self.centres) {
            return Err(ObserverError::InvalidParam {
                field: "centres",
                expected: "an integer in 1..=65536",
                found: self.centres as f64,
            });
        }
        crate::positive("e_range", self.e_range)?;
        crate::positive("width", self.width)?;
        let adaptation = self.adaptation.check(self.centres)?;
        Ok(CheckedRbfParams {
            params: *self,
            adaptation,
        })
    }
}

/// ‖h(0)‖² = Σ exp(−c_i²/width²) [-] of any centres c_i [unit of e] and width [unit of e].
pub fn feature_norm_sq_at_zero(centres: &[f64], width: f64) -> f64 {
    centres.iter().map(|c| (-(c / width).powi(2)).exp()).sum()
}

/// 1/(4T²‖h(0)‖²) [1/s²] from ‖h(0)‖² `h2` and the horizon `t_pred` = T \[s\]; NaN when either is
/// not finite and positive.
pub fn critical_learning_rate_of(h2: f64, t_pred: f64) -> f64 {
    if !(t_pred.is_finite() && t_pred > 0.0 && h2.is_finite() && h2 > 0.0) {
        return f64::NAN;
    }
    1.0 / (4.0 * t_pred * t_pred * h2)
}

/// [`RbfParams`] that passed [`RbfParams::check`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckedRbfParams {
    params: RbfParams,
    adaptation: CheckedAdaptation,
}

impl CheckedRbfParams {
    /// The validated parameters.
    pub fn get(&self) -> &RbfParams {
        &self.params
    }
}

/// Gaussian features h_i = exp(−(e − c_i)²/(2 width²)) on evenly spaced centres.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianFeatures {
    centres: Vec<f64>,
    inv_two_width_sq: f64,
}

impl GaussianFeatures {
    /// The centres c_i [unit of e].
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }
}

impl FeatureMap for GaussianFeatures {
    fn dim(&self) -> usize {
        self.centres.len()
    }
    fn eval(&self, e: f64, out: &mut [f64]) {
        // one vectorised loop (four lanes with AVX2, the same bits either way; hsv-math)
        hsv_math::gaussian_into(&self.centres, self.inv_two_width_sq, e, out);
    }
}

/// The RBF-NN adaptive disturbance observer (module docs).
#[derive(Debug, Clone)]
pub struct RbfObserver {
    params: RbfParams,
    core: AdaptiveLinearObserver<GaussianFeatures>,
}

impl RbfObserver {
    /// Builds the observer (deterministic: no random draws). The only allocations are here.
    pub fn new(params: &CheckedRbfParams) -> RbfObserver {
        let p = params.params;
        let features = GaussianFeatures {
            centres: (0..p.centres).map(|i| p.centre(i)).collect(),
            inv_two_width_sq: 1.0 / (2.0 * p.width * p.width),
        };
        RbfObserver {
            params: p,
            core: AdaptiveLinearObserver::new(features, params.adaptation),
        }
    }

    /// Validates `params` and builds the observer.
    pub fn try_new(params: &RbfParams) -> Result<RbfObserver, ObserverError> {
        Ok(Self::new(&params.check()?))
    }

    /// The observer on explicit centres c_i [unit of e] in place of the evenly spaced ones (a
    /// network from a paper or another implementation, reproduced exactly); `params.centres` must
    /// be their number, every centre finite. `e_range` is then unused.
    pub fn with_centres(
        params: &CheckedRbfParams,
        centres: &[f64],
    ) -> Result<RbfObserver, ObserverError> {
        let p = params.params;
        if centres.len() != p.centres {
            return Err(ObserverError::InvalidParam {
                field: "centre-positions",
                expected: "one centre per node (as many as `centres`)",
                found: centres.len() as f64,
            });
        }
        if let Some(&c) = centres.iter().find(|c| !c.is_finite()) {
            return Err(ObserverError::InvalidParam {
                field: "centre-positions",
                expected: "finite centres",
                found: c,
            });
        }
        let features = GaussianFeatures {
            centres: centres.to_vec(),
            inv_two_width_sq: 1.0 / (2.0 * p.width * p.width),
        };
        Ok(RbfObserver {
            params: p,
            core: AdaptiveLinearObserver::new(features, params.adaptation),
        })
    }

    /// The parameters.
    pub fn params(&self) -> &RbfParams {
        &self.params
    }

    /// The weights Ŵ [unit of D].
    pub fn weights(&self) -> &[f64] {
        self.core.weights()
    }

    /// The features h of the last update (h(0) before the first) [-].
    pub fn hidden_output(&self) -> &[f64] {
        self.core.hidden_output()
    }

    /// The last estimate D̂ [unit of D].
    pub fn estimate(&self) -> f64 {
        self.core.estimate()
    }

    /// The centres c_i [unit of e].
    pub fn centres(&self) -> &[f64] {
        self.core.features().centres()
    }

    /// One step with error `e` and surface `s` over `dt` \[s\]; returns D̂.
    pub fn step(&mut self, dt: f64, e: f64, s: f64) -> f64 {
        self.core.step(dt, e, s)
    }
}

impl Observer for RbfObserver {
    type Input = ChannelSignals;
    type Estimate = f64;
    fn update(&mut self, dt: f64, input: &ChannelSignals) -> f64 {
        self.core.step(dt, input.e, input.s)
    }
    /// Ŵ back to W0.
    fn reset(&mut self) {
        self.core.reset();
    }
    fn save_state(&self, out: &mut Vec<f64>) -> Result<(), hsv_core::StateNotExposed> {
        self.core.save_state(out)
    }
    fn load_state(&mut self, input: &mut &[f64]) -> Result<(), hsv_core::StateNotExposed> {
        self.core.load_state(input)
    }
}
