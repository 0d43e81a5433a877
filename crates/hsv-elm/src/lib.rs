//! The extreme-learning-machine (ELM) disturbance observer of the paper's §3.1 (Eq. 9–13; spec
//! `fahv-model.md` §5, §7), and the adaptive linear-in-the-weights core ([`adaptive`]) it shares
//! with the RBF observer of `hsv-observers`.
//!
//! # The observer (Eq. 9, 13)
//! ```text
//! D̂ = β̂·H,   H = σ(ω e + b) ∈ Rⁿ  (logistic σ(x) = 1/(1 + e^{−x}), element-wise)
//! β̂̇ = η s Hᵀ                      (Eq. 13; optional leakage and projection below)
//! ```
//! e is the channel's tracking error, s its sliding surface. The input weights ω and biases b are
//! drawn once, at construction, from the caller's seeded generator ([`ElmObserver::new`]) and never
//! trained: only the output weights β̂ adapt.
//!
//! # Why this sign (Lyapunov)
//! With the SMPC laws of spec §5 (R = 0) each channel's surface obeys ṡ = −s/T + D − D̂. Write the
//! disturbance as D = βH + τ (Eq. 10, τ the bounded approximation error) and β̃ = β − β̂. Then
//! V = s²/2 + β̃β̃ᵀ/(2η) has
//! V̇ = s(−s/T + β̃H + τ) − β̃β̂̇ᵀ/η = −s²/T + sτ   exactly when β̂̇ = η s Hᵀ,
//! negative outside |s| ≤ T·τ_N: s is ultimately bounded and β̂ bounded in the directions that matter.
//!
//! # Input scaling (spec §7)
//! The error inputs are tiny (1e-4–1e-2 rad in the γ, α channels). With ω ~ U(−1, 1) the products
//! ω e are ≈ 0, H ≈ σ(b) is a constant vector and the ELM degenerates to an adaptive integrator on
//! s: D̂ = (β̂·σ(b)) with d(β̂·σ(b))/dt = η‖σ(b)‖² s. So ω is scaled by 1/e_ref,
//! ω_i ~ U(−w, w)/e_ref, with e_ref ([`ElmParams::input_scale`]) of the order of the error's range
//! (1 ft/s, 0.01 rad, 0.01 rad, 0.1 rad/s for V, γ, α, q: [`channel_error_scale`]); b_i ~ U(−b_max,
//! b_max). Too small an e_ref lets β̂ drift during a disturbance and destabilise the loop afterwards;
//! [`Adaptation::leakage`] (σ-modification) and [`Adaptation::bound`] (projection) of
//! [`ElmParams::adaptation`] are the standard remedies, beyond the paper (both off by default).
//!
//! # Learning rate (spec §7)
//! Learning rates much above the critical-damping value of the loop ṡ = −s/T + D − D̂ oscillate,
//! then diverge. For slowly varying D and H, differentiating once:
//! ```text
//! s̈ ≈ −ṡ/T − β̂̇·H = −ṡ/T − η ‖H‖² s
//! ```
//! a second-order loop λ² + λ/T + η‖H‖² = 0, critically damped (double pole at −1/(2T)) when
//! η‖H‖² = 1/(4T²). Near e = 0, H_i = σ(b_i) ≈ 1/2, so ‖H‖² ≈ n/4 and
//! η_crit = 1/(n T²) ([`critical_learning_rate`]). The per-channel defaults use η_crit for the
//! channel's nominal prediction horizon ([`nominal_prediction_horizon`]).
//!
//! # Discretisation and randomness
//! See [`adaptive`] for the update (explicit Euler on β̂ with this step's s and H; implicit leakage).
//! ω_i and b_i are drawn neuron by neuron (ω_1, b_1, ω_2, b_2, …), each from one `next_u64()` of the
//! generator as u = (x >> 11)·2⁻⁵³ ∈ [0, 1), value = range·(2u − 1): the same generator state gives
//! bit-identical weights on every platform, and a larger n keeps the first neurons unchanged.

pub mod adaptive;
mod elm;

pub use adaptive::{Adaptation, AdaptiveLinearObserver, CheckedAdaptation, FeatureMap};
pub use elm::{CheckedElmParams, ElmObserver, ElmParams, SigmoidFeatures, critical_learning_rate};

use hsv_core::Channel;

/// Errors of this crate: a parameter outside its range (the run cannot start).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ElmError {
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

/// The error scale e_ref of a channel [unit of e] (spec §7): V 1 ft/s, h 1 ft, γ 0.01 rad,
/// α 0.01 rad, q 0.1 rad/s — the order of each tracking error's range. (The paper has no altitude
/// observer; 1 ft is the order of its altitude errors.)
pub fn channel_error_scale(channel: Channel) -> f64 {
    match channel {
        Channel::V => 1.0,
        Channel::H => 1.0,
        Channel::Gamma => 0.01,
        Channel::Alpha => 0.01,
        Channel::Q => 0.1,
    }
}

/// The prediction horizon T_z \[s\] the per-channel observer defaults are computed for: V 1 s,
/// h 2 s, γ 2 s, α 0.5 s, q 0.1 s. Spec §7: stable sets keep the h and γ loops at or below
/// 0.5–1 rad/s (T of a few seconds) with a fast q loop (T_q ≈ 0.1 s); α lies between. When a
/// controller uses other horizons, build the observer parameters with them
/// (e.g. [`ElmParams::for_channel`]).
pub fn nominal_prediction_horizon(channel: Channel) -> f64 {
    match channel {
        Channel::V => 1.0,
        Channel::H => 2.0,
        Channel::Gamma => 2.0,
        Channel::Alpha => 0.5,
        Channel::Q => 0.1,
    }
}
