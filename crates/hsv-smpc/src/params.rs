//! SMPC gains (unchecked → checked) and the stability condition of paper §4.2 (R ≤ T²g²).

use hsv_core::{Channel, ControlModel, RigidState};
use hsv_td::{DifferentiatorParams, TdError};
use thiserror::Error;

/// Errors of SMPC parameters.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SmpcError {
    /// A gain outside its range.
    #[error("smpc {channel}.{field}: expected {expected}, found {found}")]
    InvalidParam {
        /// Channel name (v, h, gamma, alpha, q).
        channel: &'static str,
        /// Field name.
        field: &'static str,
        /// The admissible range.
        expected: &'static str,
        /// The value found.
        found: f64,
    },
    /// The weight R violates the stability condition R ≤ T²g² (paper §4.2) at the initial condition.
    #[error(
        "smpc {channel}.r = {r:.6e} violates the stability condition r <= T^2 g^2 = {limit:.6e} at the initial condition (over by a factor {ratio:.3})"
    )]
    Stability {
        /// Channel name (v or q).
        channel: &'static str,
        /// R found.
        r: f64,
        /// T²g² at the initial condition.
        limit: f64,
        /// R / (T²g²).
        ratio: f64,
    },
    /// A differentiator parameter is invalid.
    #[error("smpc {channel} differentiator: {source}")]
    Differentiator {
        /// Channel name (gamma, alpha, q).
        channel: &'static str,
        /// The cause.
        source: TdError,
    },
}

/// Gains of one channel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChannelGains {
    /// Integral coefficient c_z \[1/s\] (> 0).
    pub c: f64,
    /// Prediction horizon T_z \[s\] (> 0).
    pub t_pred: f64,
    /// Control weight R_z \[input unit⁻²\] (≥ 0; used by the V and q channels only).
    pub r: f64,
}

/// Parameters of the whole SMPC (paper Table 3, lost; defaults follow `docs/tuning.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SmpcParams {
    /// Velocity channel.
    pub v: ChannelGains,
    /// Altitude (step 1).
    pub h: ChannelGains,
    /// Flight-path angle (step 2).
    pub gamma: ChannelGains,
    /// Angle of attack (step 3).
    pub alpha: ChannelGains,
    /// Pitch rate (step 4).
    pub q: ChannelGains,
    /// Differentiators for γ_d, α_d, q_d.
    pub td: [DifferentiatorParams; 3],
    /// Bumpless start (beyond the paper, default off): at the first step the integrals of s_V, s_γ,
    /// s_α, s_q are preset so that the laws reproduce the measured α, q and the applied φ, δe —
    /// the controller takes over a trimmed flight without a jump. Off: integrals start at zero
    /// (the paper), and the model mismatch at t = 0 produces an initial transient.
    pub bumpless_start: bool,
}

impl SmpcParams {
    /// Channel gains by channel.
    pub fn gains(&self, c: Channel) -> &ChannelGains {
        match c {
            Channel::V => &self.v,
            Channel::H => &self.h,
            Channel::Gamma => &self.gamma,
            Channel::Alpha => &self.alpha,
            Channel::Q => &self.q,
        }
    }

    /// Checks ranges: c > 0, T > 0, R ≥ 0, all finite; the differentiators' parameters.
    pub fn check(&self) -> Result<(), SmpcError> {
        for ch in Channel::ALL {
            let g = self.gains(ch);
            let bad = |field, expected, found| SmpcError::InvalidParam {
                channel: ch.name(),
                field,
                expected,
                found,
            };
            if !(g.c.is_finite() && g.c > 0.0) {
                return Err(bad("c", "a finite value > 0 [1/s]", g.c));
            }
            if !(g.t_pred.is_finite() && g.t_pred > 0.0) {
                return Err(bad("t", "a finite value > 0 [s]", g.t_pred));
            }
            if !(g.r.is_finite() && g.r >= 0.0) {
                return Err(bad("r", "a finite value >= 0", g.r));
            }
        }
        for (i, name) in ["gamma", "alpha", "q"].into_iter().enumerate() {
            self.td[i]
                .check()
                .map_err(|source| SmpcError::Differentiator {
                    channel: name,
                    source,
                })?;
        }
        Ok(())
    }

    /// Every violation of the stability condition R ≤ T²g² (paper §4.2) among the V and q channels
    /// at `x0` with inputs (φ0, δe0), in channel order (V, q); empty when both hold.
    pub fn stability_violations(
        &self,
        model: &impl ControlModel,
        x0: &RigidState,
        phi0: f64,
        delta_e0: f64,
    ) -> Vec<SmpcError> {
        let g_v = model.velocity(x0, delta_e0).g;
        let g_q = model.pitch(x0, phi0).g;
        [("v", &self.v, g_v), ("q", &self.q, g_q)]
            .into_iter()
            .filter_map(|(name, gains, g)| {
                let limit = gains.t_pred * gains.t_pred * g * g;
                (gains.r > limit).then_some(SmpcError::Stability {
                    channel: name,
                    r: gains.r,
                    limit,
                    ratio: gains.r / limit,
                })
            })
            .collect()
    }
}
