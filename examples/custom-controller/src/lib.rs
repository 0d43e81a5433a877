//! A researcher's own controller, written outside hsv's crates and registered as controller kind
//! `"pid"`: a PI cascade on the decoupled chain of the SMPC (paper Figure 1; spec `fahv-model.md`
//! §4–5), flown, tuned, swept and reported by hsv's own tools (`docs/extending.md`, "A controller").
//!
//! # The laws
//!
//! Each channel of the nominal control-oriented model (spec §4, paper Eq. 4–8), as
//! [`ControlModel`] gives it, is ż = f + g·u + D with D the lumped disturbance unknown to the
//! controller. With the error e = z − z_d \[unit of z\] each step is a PI law on e through the
//! inverse of the nominal model:
//!
//! ```text
//! u = (ż_d − f − k_p e − k_i ∫e dt) / g      ⇒      ė = −k_p e − k_i ∫e dt + D
//! ```
//!
//! so on the nominal model the error poles are the roots of s² + k_p s + k_i, and a constant D is
//! rejected by the integral. k_p \[1/s\] and k_i \[1/s²\] in every channel; the channels:
//!
//! | step | z \[unit\] | u | f, g |
//! |---|---|---|---|
//! | velocity | V \[ft/s\] | φ \[-\] | `velocity` at the applied δe: f_V \[ft/s²\], g_V \[ft/s² per unit φ\] |
//! | altitude 1 | h \[ft\] | γ_d \[rad\] | ḣ = Vγ: f = 0, g = V \[ft/s per rad\], ż_d = ḣ_d |
//! | altitude 2 | γ \[rad\] | α_d \[rad\] | `flight_path` at δe⁻: f_γ \[rad/s\], g_γ \[1/s\] |
//! | altitude 3 | α \[rad\] | q_d \[rad/s\] | `angle_of_attack` at δe⁻: f_α \[rad/s\], g_α = 1 |
//! | altitude 4 | q \[rad/s\] | δe \[rad\] | `pitch` at the applied φ: f_q \[rad/s²\], g_q \[rad/s² per rad\] |
//!
//! The velocity step uses ż_d = V̇_d of the reference filter; the derivatives γ̇_d, α̇_d, q̇_d of the
//! virtual commands come from one arctangent tracking differentiator each (paper Eq. 56, `hsv-td`),
//! read from `[controller.pid.td.gamma|alpha|q]` exactly as the built-in kinds read theirs. δe⁻ is
//! the scenario's `controller.elevator-reference` ([`BuildContext::elevator_reference`]); the model
//! is [`BuildContext::nominal_model`], never the truth plant. There is no derivative gain: the model
//! inversion sets ė itself, so a k_d would only rescale k_p and k_i by 1/(1 + k_d).
//!
//! **Anti-windup** (conditional integration): while the engine would clip φ
//! ([`hsv_core::InputLimits`]), ∫e_V holds; while it would clip δe, the four altitude integrals hold.
//! The command returned is the law's own; the engine saturates it.
//!
//! **Relation to the SMPC.** With R = 0 the SMPC laws (Eq. 24, 37, 42, 48, 54) are this law with
//! k_p = c + 1/T and k_i = c/T (poles −c and −1/T, always real). The PI cascade also reaches complex
//! error poles (k_p² < 4 k_i), has no control weight R and has the anti-windup above.
//!
//! # Using it
//!
//! `src/main.rs` is the whole CLI with this kind: `cargo run --release -p
//! hsv-example-custom-controller -- sim examples/custom-controller/case1-pid.toml` (or `tune`,
//! `sweep`, `report`, `closed-loop`, … — every `hsv` command). `[controller] kind = "pid"` with
//! `[controller.pid.v|h|gamma|alpha|q]` `k-p`, `k-i` (all required), the `td` tables and
//! `bumpless-start` (default false; true presets the integrals so that the first command is the
//! applied input, what `hsv closed-loop` uses).
//!
//! The gains of `case1-pid.toml` and `case2-pid.toml` were found by `hsv tune` through the registry,
//! with the cost and procedure of `docs/tuning.md` (§3) on Case 1, from the workspace root (13 s;
//! best J = 0.0588, candidate 144 of 256; the record is `case1-pid.tuned.search.csv`; `README.md`):
//!
//! ```text
//! cargo run --release -p hsv-example-custom-controller -- tune examples/custom-controller/case1-pid.toml \
//!   --method lhs --budget 256 --seed 1 \
//!   --param controller.pid.v.k-p=3:100:log      --param controller.pid.v.k-i=3:1000:log \
//!   --param controller.pid.h.k-p=0.3:5:log      --param controller.pid.h.k-i=0.03:10:log \
//!   --param controller.pid.gamma.k-p=0.2:5:log  --param controller.pid.gamma.k-i=0.01:3:log \
//!   --param controller.pid.alpha.k-p=0.3:10:log --param controller.pid.alpha.k-i=0.03:3:log \
//!   --param controller.pid.q.k-p=20:300:log     --param controller.pid.q.k-i=30:3000:log \
//!   --out examples/custom-controller/case1-pid.tuned.toml
//! ```

use hsv_core::{
    Affine, Channel, ChannelTelemetry, Command, ControlModel, ControlTelemetry, Controller,
    ElevatorReference, InputLimits, Measurement, Reference, StateNotExposed, take_state,
};
use hsv_scenario::td::{TdSetFile, td_set};
use hsv_scenario::{
    BoxedFahvController, BuildContext, BuildError, Checks, ControllerKind, Registry,
    ScenarioContext,
};
use hsv_td::{Differentiator, DifferentiatorParams};
use serde::Deserialize;

/// One channel's PI gains (`[controller.pid.<channel>]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct PiGains {
    /// Proportional gain k_p \[1/s\].
    pub k_p: f64,
    /// Integral gain k_i \[1/s²\].
    pub k_i: f64,
}

/// `[controller.pid]` as read from the file.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct PidFile {
    /// Velocity \[ft/s\].
    pub v: PiGains,
    /// Altitude \[ft\].
    pub h: PiGains,
    /// Flight-path angle \[rad\].
    pub gamma: PiGains,
    /// Angle of attack \[rad\].
    pub alpha: PiGains,
    /// Pitch rate \[rad/s\].
    pub q: PiGains,
    /// Differentiators of γ_d, α_d, q_d.
    #[serde(default)]
    pub td: TdSetFile,
    /// Preset the integrals so that the first command is the applied input (default false).
    #[serde(default)]
    pub bumpless_start: bool,
}

/// The validated parameters.
#[derive(Debug, Clone, PartialEq)]
pub struct PidParams {
    /// Gains of V, h, γ, α, q.
    pub gains: [PiGains; 5],
    /// Differentiators of γ_d, α_d, q_d.
    pub td: [DifferentiatorParams; 3],
    /// See [`PidFile::bumpless_start`].
    pub bumpless_start: bool,
}

/// The PI cascade (module docs) on a nominal model `M`.
pub struct Pid<M> {
    model: M,
    params: PidParams,
    /// ∫e dt of V, h, γ, α, q \[unit of z · s\].
    integral: [f64; 5],
    td: [Box<dyn Differentiator + Send>; 3],
    elevator_ref: ElevatorReference,
    elevator_ref0: ElevatorReference,
    limits: InputLimits,
    started: bool,
    telemetry: ControlTelemetry,
}

impl<M: ControlModel> Pid<M> {
    /// The controller; fails on invalid differentiator parameters.
    pub fn new(
        model: M,
        params: &PidParams,
        elevator_ref: ElevatorReference,
        limits: InputLimits,
    ) -> Result<Self, hsv_td::TdError> {
        let [g, a, q] = params.td.map(|p| p.build());
        Ok(Pid {
            model,
            params: params.clone(),
            integral: [0.0; 5],
            td: [g?, a?, q?],
            elevator_ref,
            elevator_ref0: elevator_ref,
            limits,
            started: false,
            telemetry: ControlTelemetry::default(),
        })
    }
}

/// One PI step: u = (ż_d − f − k_p e − k_i ∫e)/g; with `preset`, ∫e is first set so that u = `u_now`.
fn pi(
    k: PiGains,
    int: &mut f64,
    preset: bool,
    e: f64,
    aff: Affine,
    zd_dot: f64,
    u_now: f64,
) -> f64 {
    let free = zd_dot - aff.f - k.k_p * e;
    if preset && k.k_i > 0.0 {
        *int = (free - aff.g * u_now) / k.k_i;
    }
    (free - k.k_i * *int) / aff.g
}

impl<M: ControlModel> Controller for Pid<M> {
    type Reference = Reference;
    type Measurement = Measurement;
    type Command = Command;

    fn name(&self) -> String {
        "pid".into()
    }

    fn control(&mut self, dt: f64, r: &Reference, y: &Measurement) -> Command {
        let (x, u, m) = (&y.x, y.u_applied, &self.model);
        let de_ref = self.elevator_ref.value();
        let preset = self.params.bumpless_start && !self.started;
        self.started = true;
        let [kv, kh, kg, ka, kq] = self.params.gains;
        let [iv, ih, ig, ia, iq] = &mut self.integral;
        let [td_g, td_a, td_q] = &mut self.td;

        let e_v = x.v - r.v;
        let phi = pi(
            kv,
            iv,
            preset,
            e_v,
            m.velocity(x, u.delta_e),
            r.v_dot,
            u.phi,
        );
        let e_h = x.h - r.h;
        let vel = Affine { f: 0.0, g: x.v };
        let gamma_d = pi(kh, ih, preset, e_h, vel, r.h_dot, x.gamma);
        let gamma_d_dot = td_g.update(dt, gamma_d);
        let e_g = x.gamma - gamma_d;
        let fg = m.flight_path(x, de_ref);
        let alpha_d = pi(kg, ig, preset, e_g, fg, gamma_d_dot, x.alpha);
        let alpha_d_dot = td_a.update(dt, alpha_d);
        let e_a = x.alpha - alpha_d;
        let fa = m.angle_of_attack(x, de_ref);
        let q_d = pi(ka, ia, preset, e_a, fa, alpha_d_dot, x.q);
        let q_d_dot = td_q.update(dt, q_d);
        let e_q = x.q - q_d;
        let delta_e = pi(kq, iq, preset, e_q, m.pitch(x, u.phi), q_d_dot, u.delta_e);

        // telemetry: the surface column holds e + (k_i/k_p) ∫e [unit of z]
        let rows = [
            (r.v, r.v_dot, e_v),
            (r.h, r.h_dot, e_h),
            (gamma_d, gamma_d_dot, e_g),
            (alpha_d, alpha_d_dot, e_a),
            (q_d, q_d_dot, e_q),
        ];
        for (i, (command, command_dot, error)) in rows.into_iter().enumerate() {
            let k = self.params.gains[i];
            self.telemetry.channels[i] = ChannelTelemetry {
                command,
                command_dot,
                error,
                surface: error + k.k_i / k.k_p * self.integral[i],
                estimate: 0.0,
            };
        }
        // conditional integration: hold the integrals of the loops whose input is clipped
        let cmd = Command { phi, delta_e };
        let (_, [phi_clipped, de_clipped]) = self.limits.clip(cmd);
        for (i, (_, _, e)) in rows.into_iter().enumerate() {
            if !(if i == 0 { phi_clipped } else { de_clipped }) {
                self.integral[i] += e * dt;
            }
        }
        self.elevator_ref.advance(dt, u.delta_e);
        cmd
    }

    fn telemetry(&self) -> ControlTelemetry {
        self.telemetry
    }

    fn reset(&mut self) {
        self.integral = [0.0; 5];
        self.td.iter_mut().for_each(|t| t.clear());
        self.elevator_ref = self.elevator_ref0;
        self.started = false;
        self.telemetry = ControlTelemetry::default();
    }

    /// \[∫e of V, h, γ, α, q; δe⁻; the three TD states (value, derivative, last input)\].
    fn save_state(&self, out: &mut Vec<f64>) -> Result<(), StateNotExposed> {
        out.extend(self.integral);
        out.push(self.elevator_ref.value());
        self.td.iter().for_each(|t| out.extend(t.state()));
        Ok(())
    }

    fn load_state(&mut self, input: &mut &[f64]) -> Result<(), StateNotExposed> {
        let s = take_state(input, 15, "Pid")?;
        self.integral.copy_from_slice(&s[..5]);
        self.elevator_ref.set_value(s[5]);
        for (t, x) in self.td.iter_mut().zip(s[6..].chunks_exact(3)) {
            t.set_state([x[0], x[1], x[2]]);
        }
        self.started = true;
        Ok(())
    }
}

/// The PI cascade as a controller kind: `[controller] kind = "pid"` with `[controller.pid]`.
pub struct PidKind;

impl ControllerKind for PidKind {
    type File = PidFile;
    type Params = PidParams;
    const TABLE_REQUIRED: bool = true;

    fn validate(f: PidFile, _ctx: &ScenarioContext<'_>, c: &mut Checks) -> Option<PidParams> {
        let gains = [f.v, f.h, f.gamma, f.alpha, f.q];
        for (ch, k) in Channel::ALL.iter().zip(&gains) {
            c.range(&format!("{}.k-p", ch.name()), k.k_p, 1e-4, 1e4, "1/s");
            c.range(&format!("{}.k-i", ch.name()), k.k_i, 0.0, 1e6, "1/s^2");
        }
        Some(PidParams {
            gains,
            td: td_set("td", &f.td, c),
            bumpless_start: f.bumpless_start,
        })
    }

    fn build(p: &PidParams, ctx: &mut BuildContext<'_>) -> Result<BoxedFahvController, BuildError> {
        let pid = Pid::new(ctx.nominal_model(), p, ctx.elevator_reference, ctx.limits)
            .map_err(|e| BuildError::Other(format!("pid: differentiator: {e}")))?;
        Ok(Box::new(pid))
    }

    fn at_equilibrium(p: &PidParams) -> PidParams {
        PidParams {
            bumpless_start: true,
            ..p.clone()
        }
    }
}

/// hsv's kinds plus `"pid"`.
pub fn registry() -> Registry {
    hsv_scenario::builtin::registry().controller::<PidKind>("pid")
}
