//! The decoupled structure both baselines share with the SMPC (paper Figure 1, §3.2–3.3; spec
//! `fahv-model.md` §4–5): a velocity loop on φ, and the altitude backstepping chain
//! h → γ_d → α_d → q_d → δe, each step written on the nominal model ż = f + g·u of
//! [`hsv_core::ControlModel`] as
//!
//! ```text
//! u = g⁻¹ (ż_d − f + v(e)),      e = z − z_d,
//! ```
//!
//! so the closed loop of each error is ė = v(e) + D with D the lumped disturbance (spec §4). A
//! [`ChannelLaw`] supplies the stabilising rate v(e); that is the only thing the baselines change.
//! - velocity: z = V, u = φ, (f, g) = `ControlModel::velocity` at the applied δe;
//! - step 1: z = h, u = γ_d, ḣ = Vγ (f = 0, g = V; spec §4);
//! - step 2: z = γ, u = α_d, (f, g) = `ControlModel::flight_path` at the elevator reference δe⁻;
//! - step 3: z = α, u = q_d, (f, g) = `ControlModel::angle_of_attack` at δe⁻;
//! - step 4: z = q, u = δe, (f, g) = `ControlModel::pitch` at the applied φ.
//!
//! ż_d of the virtual commands γ_d, α_d, q_d comes from one tracking differentiator each (paper
//! Eq. 56, `hsv-td`), exactly as in `hsv-smpc`; δe⁻ is the shared [`ElevatorReference`]. The
//! command is compared with the [`InputLimits`] and the laws are told which inputs would be clipped so they can hold their integrators (conditional-integration anti-windup); the
//! velocity laws are told about φ, the four altitude-chain laws about δe. The command returned is
//! the law's own (the runner saturates it and counts the saturation).
//!
//! **State snapshot** ([`Controller::save_state`], for the closed-loop linearisation of
//! `hsv closed-loop`): \[the laws' integrals in channel order V, h, γ, α, q (each law says which it
//! has: [`ChannelLaw::save_state`]), δe⁻, the three differentiators' states (3 × 3)\]. The laws may be
//! time-varying through t (PPC-BSC's funnel ρ(t)); t is not a state. After
//! [`Controller::load_state`] the laws' time is **frozen** at the elapsed time of the controller's
//! last step before the first load (the time it had reached) until [`Controller::reset`], so the
//! sampled closed loop is a time-invariant map and its linearisation is the frozen-time
//! linearisation at that time. A run that never loads a state is not affected.

use hsv_core::{
    Channel, ChannelTelemetry, Command, ControlModel, ControlTelemetry, Controller,
    ElevatorReference, InputLimits, Measurement, Reference, StateNotExposed, take_state,
};
use hsv_td::{Differentiator, DifferentiatorParams};

use crate::error::BaselineError;

/// What a channel law needs each control step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LawInput {
    /// Time since the controller's first step \[s\].
    pub t: f64,
    /// Control period \[s\].
    pub dt: f64,
    /// Tracking error e = z − z_d [unit of z].
    pub e: f64,
}

/// The stabilising part of one channel's law.
pub trait ChannelLaw {
    /// The controller's label (its scenario `kind`).
    const NAME: &'static str;
    /// The rate v(e) [unit of z per s] the error should follow (ė = v + D), for this step.
    /// Does not advance internal states (see [`ChannelLaw::advance`]).
    fn rate(&mut self, input: &LawInput) -> f64;
    /// Advances internal states (integrals) over the step; `clipped` tells whether the input this
    /// channel finally drives was clipped by the limits in this step.
    fn advance(&mut self, input: &LawInput, clipped: bool);
    /// The channel's surface or equivalent error variable of the last [`ChannelLaw::rate`] call, for
    /// the trace's `s_*` column [unit documented by the law].
    fn surface(&self) -> f64;
    /// Returns internal states to their initial values.
    fn reset(&mut self);
    /// Appends the law's continuous state (integrals that move) to `out` (default: not exposed).
    fn save_state(&self, _out: &mut Vec<f64>) -> Result<(), StateNotExposed> {
        Err(StateNotExposed(std::any::type_name::<Self>()))
    }
    /// Restores the state written by [`ChannelLaw::save_state`] from the front of `input`,
    /// advancing it (default: not exposed).
    fn load_state(&mut self, _input: &mut &[f64]) -> Result<(), StateNotExposed> {
        Err(StateNotExposed(std::any::type_name::<Self>()))
    }
}

/// The shared velocity loop and altitude chain around five channel laws (V, h, γ, α, q).
pub struct Decoupled<M, L> {
    model: M,
    /// V, h, γ, α, q.
    laws: [L; 5],
    /// Differentiators of γ_d, α_d, q_d.
    td: [Box<dyn Differentiator + Send>; 3],
    elevator_ref: ElevatorReference,
    elevator_ref0: ElevatorReference,
    limits: InputLimits,
    t0: Option<f64>,
    /// Elapsed time of the last step \[s\] (0 before the first).
    t_last: f64,
    /// The laws' time \[s\] after a [`Controller::load_state`] (module docs).
    frozen_t: Option<f64>,
    telemetry: ControlTelemetry,
}

impl<M: ControlModel, L: ChannelLaw> Decoupled<M, L> {
    /// Builds the structure; `laws` are for V, h, γ, α, q in that order, `td` the differentiator
    /// parameters of γ_d, α_d, q_d. `controller` names the controller in errors.
    pub fn from_laws(
        controller: &'static str,
        model: M,
        laws: [L; 5],
        td: &[DifferentiatorParams; 3],
        elevator_ref: ElevatorReference,
        limits: InputLimits,
    ) -> Result<Self, BaselineError> {
        check_limits(controller, &limits)?;
        let build = |i: usize, channel: &'static str| {
            td[i]
                .build()
                .map_err(|source| BaselineError::Differentiator {
                    controller,
                    channel,
                    source,
                })
        };
        Ok(Decoupled {
            model,
            laws,
            td: [build(0, "gamma")?, build(1, "alpha")?, build(2, "q")?],
            elevator_ref,
            elevator_ref0: elevator_ref,
            limits,
            t0: None,
            t_last: 0.0,
            frozen_t: None,
            telemetry: ControlTelemetry::default(),
        })
    }

    /// The channel law of `c`.
    pub fn law(&self, c: Channel) -> &L {
        &self.laws[c.index()]
    }
}

fn check_limits(controller: &'static str, l: &InputLimits) -> Result<(), BaselineError> {
    for (field, (lo, hi)) in [("limits.phi", l.phi), ("limits.delta-e", l.delta_e)] {
        if !(lo.is_finite() && hi.is_finite() && lo < hi) {
            return Err(BaselineError::InvalidParam {
                controller,
                channel: "all",
                field,
                expected: "finite lo < hi",
                found: hi - lo,
            });
        }
    }
    Ok(())
}

impl<M: ControlModel, L: ChannelLaw> Controller for Decoupled<M, L> {
    type Reference = Reference;
    type Measurement = Measurement;
    type Command = Command;

    fn name(&self) -> String {
        L::NAME.into()
    }

    fn control(&mut self, dt: f64, r: &Reference, y: &Measurement) -> Command {
        let x = &y.x;
        let t0 = *self.t0.get_or_insert(y.t);
        let t = self.frozen_t.unwrap_or(y.t - t0);
        self.t_last = t;
        let de_ref = self.elevator_ref.value();
        let input = |e| LawInput { t, dt, e };
        let [lv, lh, lg, la, lq] = &mut self.laws;

        // velocity loop
        let in_v = input(x.v - r.v);
        let m = self
            .model
            .channels(x, y.u_applied.delta_e, de_ref, y.u_applied.phi);
        let aff_v = m.velocity;
        let phi = (r.v_dot - aff_v.f + lv.rate(&in_v)) / aff_v.g;

        // step 1: ḣ = Vγ
        let in_h = input(x.h - r.h);
        let gamma_d = (r.h_dot + lh.rate(&in_h)) / x.v;
        // step 2
        let gamma_d_dot = self.td[0].update(dt, gamma_d);
        let in_g = input(x.gamma - gamma_d);
        let aff_g = m.flight_path;
        let alpha_d = (gamma_d_dot - aff_g.f + lg.rate(&in_g)) / aff_g.g;
        // step 3
        let alpha_d_dot = self.td[1].update(dt, alpha_d);
        let in_a = input(x.alpha - alpha_d);
        let aff_a = m.angle_of_attack;
        let q_d = (alpha_d_dot - aff_a.f + la.rate(&in_a)) / aff_a.g;
        // step 4
        let q_d_dot = self.td[2].update(dt, q_d);
        let in_q = input(x.q - q_d);
        let aff_q = m.pitch;
        let delta_e = (q_d_dot - aff_q.f + lq.rate(&in_q)) / aff_q.g;

        // the runner saturates (and counts saturation): return the law's command, use the clipped
        // flags only to hold the integrators
        let cmd = Command { phi, delta_e };
        let (_, [phi_clipped, de_clipped]) = self.limits.clip(cmd);
        lv.advance(&in_v, phi_clipped);
        for (law, i) in [(lh, &in_h), (lg, &in_g), (la, &in_a), (lq, &in_q)] {
            law.advance(i, de_clipped);
        }
        self.elevator_ref.advance(dt, y.u_applied.delta_e);

        let laws = &self.laws;
        let tel = |c: Channel, command, command_dot, e| ChannelTelemetry {
            command,
            command_dot,
            error: e,
            surface: laws[c.index()].surface(),
            estimate: 0.0,
        };
        self.telemetry.channels = [
            tel(Channel::V, r.v, r.v_dot, in_v.e),
            tel(Channel::H, r.h, r.h_dot, in_h.e),
            tel(Channel::Gamma, gamma_d, gamma_d_dot, in_g.e),
            tel(Channel::Alpha, alpha_d, alpha_d_dot, in_a.e),
            tel(Channel::Q, q_d, q_d_dot, in_q.e),
        ];
        cmd
    }

    fn telemetry(&self) -> ControlTelemetry {
        self.telemetry
    }

    fn reset(&mut self) {
        for l in &mut self.laws {
            l.reset();
        }
        for td in &mut self.td {
            td.clear();
        }
        self.elevator_ref = self.elevator_ref0;
        self.t0 = None;
        self.t_last = 0.0;
        self.frozen_t = None;
        self.telemetry = ControlTelemetry::default();
    }

    /// \[law integrals (V, h, γ, α, q), δe⁻, TD states (3 × 3)\] (module docs).
    fn save_state(&self, out: &mut Vec<f64>) -> Result<(), StateNotExposed> {
        for l in &self.laws {
            l.save_state(out)?;
        }
        out.push(self.elevator_ref.value());
        for td in &self.td {
            out.extend_from_slice(&td.state());
        }
        Ok(())
    }

    /// Restores a [`Controller::save_state`] snapshot and freezes the laws' time (module docs).
    fn load_state(&mut self, input: &mut &[f64]) -> Result<(), StateNotExposed> {
        for l in &mut self.laws {
            l.load_state(input)?;
        }
        let v = take_state(input, 1 + 3 * self.td.len(), std::any::type_name::<Self>())?;
        self.elevator_ref.set_value(v[0]);
        for (td, x) in self.td.iter_mut().zip(v[1..].chunks_exact(3)) {
            td.set_state([x[0], x[1], x[2]]);
        }
        self.frozen_t.get_or_insert(self.t_last);
        Ok(())
    }
}

/// The check of the three virtual-command differentiators (γ_d, α_d, q_d) of a baseline's
/// parameters: one error per invalid differentiator, naming `controller` and the channel.
pub(crate) fn differentiator_problems<'a>(
    controller: &'static str,
    td: &'a [DifferentiatorParams; 3],
) -> impl Iterator<Item = BaselineError> + 'a {
    ["gamma", "alpha", "q"]
        .into_iter()
        .zip(td)
        .filter_map(move |(channel, p)| {
            p.check().err().map(|source| BaselineError::Differentiator {
                controller,
                channel,
                source,
            })
        })
}

/// sig^p(x) = |x|^p sign(x): the signed power of terminal sliding modes, odd in x and finite for
/// every finite x and p > 0 (no fractional power of a negative number).
pub fn sig(x: f64, p: f64) -> f64 {
    x.abs().powf(p).copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sig_is_odd_and_finite() {
        for x in [-3.0, -1e-9, 0.0, 2.5] {
            let s = sig(x, 0.6);
            assert!(s.is_finite());
            assert!((sig(-x, 0.6) + s).abs() < 1e-15);
        }
        assert!((sig(-8.0, 1.0 / 3.0) + 2.0).abs() < 1e-12);
        assert!((sig(0.25, 0.5) - 0.5).abs() < 1e-15);
    }
}
