//! The SMPC laws against values computed by hand, and the sliding-surface dynamics they produce.
//!
//! Spec `fahv-model.md` §5 (paper §3.2–3.3) gives the laws, for errors e_z = z − z_d and PI
//! surfaces s_z = e_z + c_z ∫e_z dt:
//! - velocity, paper Eq. 24: φ = −(T_V² g_V² + R_V)⁻¹ T_V g_V [s_V + T_V (f_V + D̂_V − V̇_d + c_V e_V)]
//! - altitude step 1, Eq. 37: γ_d = V⁻¹ (−s_h/T_h + ḣ_d − c_h e_h)
//! - step 2, Eq. 42: α_d = g_γ⁻¹ (−s_γ/T_γ − f_γ − D̂_γ + γ̇_d − c_γ e_γ)
//! - step 3, Eq. 48: q_d = g_α⁻¹ (−s_α/T_α − f_α − D̂_α + α̇_d − c_α e_α)
//! - step 4, Eq. 54: δe = −(T_q² g_q² + R_q)⁻¹ T_q g_q [s_q + T_q (f_q + D̂_q − q̇_d + c_q e_q)]
//!
//! The nominal model of spec §4 (paper Eq. 4–8) reaches the laws only through
//! [`hsv_core::ControlModel`]; here it is [`Lin`], a hand-made model with linear f and constant g,
//! so that every expected value below is a few lines of arithmetic, written out beside it. The
//! disturbance estimates come from [`Const`], an observer that returns a fixed D̂.
//!
//! With R = 0 the closed loop of a surface on an exact model without disturbance is ṡ = −s/T
//! (paper Eq. 61–65, and s(t) = s(0) e^{−t/T} of Eq. 75): checked for the V and q laws by
//! simulating their channels. The stability condition R ≤ T²g² (paper §4.1–4.2) and the parameter
//! checks are checked on [`SmpcParams`].

use approx::{assert_abs_diff_eq, assert_relative_eq};
use hsv_core::{
    Affine, BoxedChannelObserver, Channel, ChannelSignals, Command, ControlModel, Controller,
    ElevatorReference, Measurement, NoObserver, Observer, Reference, RigidState, StateNotExposed,
};
use hsv_smpc::{AltitudeSmpc, ChannelGains, SmpcController, SmpcError, SmpcParams, VelocitySmpc};
use hsv_td::{DifferentiatorParams, TdParams};

/// The hand-made control-oriented model (spec §4 form ż = f + g·u, coefficients chosen for
/// arithmetic, not for a vehicle):
/// - f_V = 1 + 2 δe − 0.01 (V − 1000) \[ft/s²\], g_V = 4 \[ft/s² per unit φ\]
/// - f_γ = 0.1 δe⁻ − 0.5 γ \[rad/s\], g_γ = 0.5 \[1/s\]
/// - f_α = −f_γ − g_γ α, g_α = 1 (the trait's default, spec §4)
/// - f_q = φ − 2 α − q \[rad/s²\], g_q = −5 \[rad/s² per rad\]
struct Lin;

impl ControlModel for Lin {
    fn velocity(&self, x: &RigidState, delta_e: f64) -> Affine {
        Affine {
            f: 1.0 + 2.0 * delta_e - 0.01 * (x.v - 1000.0),
            g: 4.0,
        }
    }
    fn flight_path(&self, x: &RigidState, delta_e_ref: f64) -> Affine {
        Affine {
            f: 0.1 * delta_e_ref - 0.5 * x.gamma,
            g: 0.5,
        }
    }
    fn pitch(&self, x: &RigidState, phi: f64) -> Affine {
        Affine {
            f: phi - 2.0 * x.alpha - x.q,
            g: -5.0,
        }
    }
    fn gravity(&self) -> f64 {
        32.174
    }
}

/// An observer whose estimate is the constant D̂ it holds (and that has no state).
struct Const(f64);

impl Observer for Const {
    type Input = ChannelSignals;
    type Estimate = f64;
    fn update(&mut self, _dt: f64, _input: &ChannelSignals) -> f64 {
        self.0
    }
    fn reset(&mut self) {}
    fn save_state(&self, _out: &mut Vec<f64>) -> Result<(), StateNotExposed> {
        Ok(())
    }
    fn load_state(&mut self, _input: &mut &[f64]) -> Result<(), StateNotExposed> {
        Ok(())
    }
}

/// D̂_V, D̂_γ, D̂_α, D̂_q of the law tests.
const D_HAT: [f64; 4] = [0.3, 0.002, -0.01, 0.05];

/// δe⁻ of f_γ \[rad\], fixed; the applied δe is 0.1 rad, so a law that mixes them up shows.
const DE_REF: f64 = 0.2;

fn observers(d_hat: [f64; 4]) -> [BoxedChannelObserver; 4] {
    d_hat.map(|d| Box::new(Const(d)) as BoxedChannelObserver)
}

fn gains(c: f64, t_pred: f64, r: f64) -> ChannelGains {
    ChannelGains { c, t_pred, r }
}

/// The gains of the law tests: T_V g_V = 2 and T_V² g_V² + R_V = 5; T_q g_q = −0.5 and
/// T_q² g_q² + R_q = 0.5.
fn law_params(td: DifferentiatorParams) -> SmpcParams {
    SmpcParams {
        v: gains(0.25, 0.5, 1.0),
        h: gains(0.2, 5.0, 0.0),
        gamma: gains(0.4, 2.0, 0.0),
        alpha: gains(1.0, 0.5, 0.0),
        q: gains(2.0, 0.1, 0.25),
        td: [td; 3],
        bumpless_start: false,
    }
}

/// The state, inputs and reference of the law tests.
///
/// x = (V, γ, h, α, q) = (1000 ft/s, 0.01 rad, 500 ft, 0.05 rad, 0.02 rad/s), applied φ = 0.3 and
/// δe = 0.1 rad; V_d = 1002 ft/s, V̇_d = 0.5 ft/s², h_d = 510 ft, ḣ_d = 4 ft/s (the second
/// derivatives are not used by the laws and are set to values that would show if they were). At
/// this point the model gives
/// - f_V = 1 + 2·0.1 − 0 = 1.2
/// - f_γ = 0.1·0.2 − 0.5·0.01 = 0.015
/// - f_α = −0.015 − 0.5·0.05 = −0.04
/// - f_q = 0.3 − 2·0.05 − 0.02 = 0.18
fn law_point() -> (Reference, Measurement) {
    let r = Reference {
        v: 1002.0,
        v_dot: 0.5,
        v_ddot: 70.0,
        h: 510.0,
        h_dot: 4.0,
        h_ddot: 90.0,
    };
    let y = Measurement {
        t: 3.0,
        x: RigidState {
            v: 1000.0,
            gamma: 0.01,
            h: 500.0,
            alpha: 0.05,
            q: 0.02,
        },
        u_applied: Command {
            phi: 0.3,
            delta_e: 0.1,
        },
    };
    (r, y)
}

const TOL: f64 = 1e-12;

/// A fresh controller: every integral is zero, so s_z = e_z, and every differentiator is unset, so
/// its first output is γ̇_d = α̇_d = q̇_d = 0 (`hsv-td` crate docs). V̇_d comes from the reference.
#[test]
fn each_law_at_the_first_step_matches_the_hand_computed_value() {
    let (r, y) = law_point();
    let p = law_params(DifferentiatorParams::Arctan(TdParams::default()));
    let mut ctl =
        SmpcController::new(Lin, &p, observers(D_HAT), ElevatorReference::Fixed(DE_REF)).unwrap();
    let u = ctl.control(0.01, &r, &y);
    let tel = ctl.telemetry();

    // Eq. 24: e_V = 1000 − 1002 = −2 = s_V;
    // φ = −(2/5) [−2 + 0.5 (1.2 + 0.3 − 0.5 + 0.25·(−2))] = −(2/5)(−2 + 0.25) = 0.7
    assert_relative_eq!(tel.get(Channel::V).surface, -2.0, max_relative = TOL);
    assert_relative_eq!(u.phi, 0.7, max_relative = TOL);

    // Eq. 37: e_h = 500 − 510 = −10 = s_h; γ_d = (10/5 + 4 − 0.2·(−10))/1000 = 8/1000 = 0.008
    assert_relative_eq!(tel.get(Channel::H).surface, -10.0, max_relative = TOL);
    assert_relative_eq!(tel.get(Channel::Gamma).command, 0.008, max_relative = TOL);

    // Eq. 42: e_γ = 0.01 − 0.008 = 0.002 = s_γ, γ̇_d = 0;
    // α_d = 2 (−0.002/2 − 0.015 − 0.002 + 0 − 0.4·0.002) = 2·(−0.0188) = −0.0376
    assert_relative_eq!(tel.get(Channel::Gamma).surface, 0.002, max_relative = TOL);
    assert_abs_diff_eq!(tel.get(Channel::Gamma).command_dot, 0.0);
    assert_relative_eq!(tel.get(Channel::Alpha).command, -0.0376, max_relative = TOL);

    // Eq. 48: e_α = 0.05 + 0.0376 = 0.0876 = s_α, α̇_d = 0;
    // q_d = −0.0876/0.5 + 0.04 + 0.01 + 0 − 0.0876 = −0.2128
    assert_relative_eq!(tel.get(Channel::Alpha).surface, 0.0876, max_relative = TOL);
    assert_relative_eq!(tel.get(Channel::Q).command, -0.2128, max_relative = TOL);

    // Eq. 54: e_q = 0.02 + 0.2128 = 0.2328 = s_q, q̇_d = 0; −T_q g_q/(T_q² g_q² + R_q) = 0.5/0.5 = 1;
    // δe = 0.2328 + 0.1 (0.18 + 0.05 − 0 + 2·0.2328) = 0.2328 + 0.06956 = 0.30236
    assert_relative_eq!(tel.get(Channel::Q).surface, 0.2328, max_relative = TOL);
    assert_relative_eq!(u.delta_e, 0.30236, max_relative = TOL);

    // the two loops on their own give the same commands
    let mut v = VelocitySmpc::new(p.v, Box::new(Const(D_HAT[0])), false);
    assert_relative_eq!(v.step(0.01, &Lin, &r, &y), 0.7, max_relative = TOL);
    let [_, og, oa, oq] = observers(D_HAT);
    let mut h = AltitudeSmpc::new(&p, [og, oa, oq], ElevatorReference::Fixed(DE_REF)).unwrap();
    assert_relative_eq!(h.step(0.01, &Lin, &r, &y), 0.30236, max_relative = TOL);
}

/// Every term of every law: the integrals and the differentiators' states are loaded through
/// [`Controller::load_state`] (layout: ∫e_V, then ∫e_h, ∫e_γ, ∫e_α, ∫e_q, δe⁻, and the three
/// differentiator states). The differentiators are first-order filters with τ = dt/1000: for a
/// filter at rest at the previous sample p, `update` returns ((z_d − p)/dt)(1 − e^{−dt/τ}) (exact
/// for a ramp, `hsv-td/src/first_order.rs`), and e^{−1000} = 0 in f64, so ż_d = (z_d − p)/dt. The
/// previous samples are chosen for γ̇_d = 0.02, α̇_d = −0.1, q̇_d = 0.5.
#[test]
fn each_law_with_integrals_and_command_rates_matches_the_hand_computed_value() {
    let (r, y) = law_point();
    let dt = 0.1;
    let p = law_params(DifferentiatorParams::FirstOrder { tau: dt / 1000.0 });
    let mut ctl =
        SmpcController::new(Lin, &p, observers(D_HAT), ElevatorReference::Fixed(DE_REF)).unwrap();
    // previous samples p_z = z_d − ż_d·dt with the z_d computed below
    let (p_gamma, p_alpha, p_q) = (0.0078 - 0.02 * dt, 0.00164 + 0.1 * dt, -0.19108 - 0.5 * dt);
    #[rustfmt::skip]
    let state = [
        2.0,                          // ∫e_V
        5.0, 0.001, -0.002, 0.003,    // ∫e_h, ∫e_γ, ∫e_α, ∫e_q
        DE_REF,                       // δe⁻
        p_gamma, p_gamma, 0.0,        // TD γ_d: x, last sample
        p_alpha, p_alpha, 0.0,        // TD α_d
        p_q, p_q, 0.0,                // TD q_d
    ];
    let mut input = &state[..];
    ctl.load_state(&mut input).unwrap();
    assert!(input.is_empty());
    let u = ctl.control(dt, &r, &y);
    let tel = ctl.telemetry();
    // ż_d = (z_d − x)/τ divides the rounding error of z_d (~1e-18) by τ = 1e-4, and each step's
    // ż_d divides the error of its z_d, inherited from the step before, by dt: ~1e-12 at q̇_d
    let tol = 1e-10;

    // Eq. 24: e_V = −2, s_V = −2 + 0.25·2 = −1.5;
    // φ = −(2/5) [−1.5 + 0.5 (1.2 + 0.3 − 0.5 + 0.25·(−2))] = −(2/5)(−1.5 + 0.25) = 0.5
    assert_relative_eq!(tel.get(Channel::V).surface, -1.5, max_relative = tol);
    assert_relative_eq!(u.phi, 0.5, max_relative = tol);

    // Eq. 37: e_h = −10, s_h = −10 + 0.2·5 = −9; γ_d = (9/5 + 4 − 0.2·(−10))/1000 = 0.0078
    assert_relative_eq!(tel.get(Channel::H).surface, -9.0, max_relative = tol);
    assert_relative_eq!(tel.get(Channel::Gamma).command, 0.0078, max_relative = tol);

    // Eq. 42: e_γ = 0.01 − 0.0078 = 0.0022, s_γ = 0.0022 + 0.4·0.001 = 0.0026, γ̇_d = 0.02;
    // α_d = 2 (−0.0026/2 − 0.015 − 0.002 + 0.02 − 0.4·0.0022) = 2·0.00082 = 0.00164
    assert_relative_eq!(tel.get(Channel::Gamma).surface, 0.0026, max_relative = tol);
    assert_relative_eq!(
        tel.get(Channel::Gamma).command_dot,
        0.02,
        max_relative = tol
    );
    assert_relative_eq!(tel.get(Channel::Alpha).command, 0.00164, max_relative = tol);

    // Eq. 48: e_α = 0.05 − 0.00164 = 0.04836, s_α = 0.04836 + 1·(−0.002) = 0.04636, α̇_d = −0.1;
    // q_d = −0.04636/0.5 + 0.04 + 0.01 − 0.1 − 0.04836 = −0.19108
    assert_relative_eq!(tel.get(Channel::Alpha).surface, 0.04636, max_relative = tol);
    assert_relative_eq!(
        tel.get(Channel::Alpha).command_dot,
        -0.1,
        max_relative = tol
    );
    assert_relative_eq!(tel.get(Channel::Q).command, -0.19108, max_relative = tol);

    // Eq. 54: e_q = 0.02 + 0.19108 = 0.21108, s_q = 0.21108 + 2·0.003 = 0.21708, q̇_d = 0.5;
    // δe = 1·[0.21708 + 0.1 (0.18 + 0.05 − 0.5 + 2·0.21108)] = 0.21708 + 0.015216 = 0.232296
    assert_relative_eq!(tel.get(Channel::Q).surface, 0.21708, max_relative = tol);
    assert_relative_eq!(tel.get(Channel::Q).command_dot, 0.5, max_relative = tol);
    assert_relative_eq!(u.delta_e, 0.232296, max_relative = tol);

    // the estimates reach the trace as given
    for (ch, d) in [Channel::V, Channel::Gamma, Channel::Alpha, Channel::Q]
        .into_iter()
        .zip(D_HAT)
    {
        assert_relative_eq!(tel.get(ch).estimate, d, max_relative = TOL);
    }
}

/// Bumpless start (beyond the paper): the first step presets the integrals so that the laws
/// return the measured α, q and the applied φ, δe (here with R_V, R_q ≠ 0 and no observer).
#[test]
fn a_bumpless_start_reproduces_the_measured_and_applied_values() {
    let (r, y) = law_point();
    let p = SmpcParams {
        bumpless_start: true,
        ..law_params(DifferentiatorParams::Arctan(TdParams::default()))
    };
    let mut ctl = SmpcController::new(
        Lin,
        &p,
        [(); 4].map(|_| Box::new(NoObserver) as BoxedChannelObserver),
        ElevatorReference::Fixed(DE_REF),
    )
    .unwrap();
    let u = ctl.control(0.01, &r, &y);
    let tel = ctl.telemetry();
    assert_relative_eq!(u.phi, 0.3, max_relative = TOL);
    assert_relative_eq!(u.delta_e, 0.1, max_relative = TOL);
    assert_relative_eq!(tel.get(Channel::Alpha).command, 0.05, max_relative = TOL);
    assert_relative_eq!(tel.get(Channel::Q).command, 0.02, max_relative = TOL);
    // step 1 has no integral to preset: γ_d is Eq. 37 with s_h = e_h, 0.008 as above
    assert_relative_eq!(tel.get(Channel::Gamma).command, 0.008, max_relative = TOL);
}

/// One RK4 step of ż = rate(z) over `dt` (the input held).
fn rk4(z: f64, dt: f64, rate: impl Fn(f64) -> f64) -> f64 {
    let k1 = rate(z);
    let k2 = rate(z + 0.5 * dt * k1);
    let k3 = rate(z + 0.5 * dt * k2);
    let k4 = rate(z + dt * k3);
    z + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
}

/// Checks s_k = s(k·dt) against s(0) e^{−t/T} at t = T, 2T, …, 5T.
///
/// Tolerance (discretisation error). Per control step the law sets ṡ = −s_k/T at the sample, the
/// input is held over the step (the plant is integrated by RK4, exact to ~1e-15 here) and the
/// integral is advanced by explicit Euler after the command. For f constant over the step this
/// gives exactly s_{k+1} = (1 − h) s_k, h = dt/T, and (1 − h)^k / e^{−kh} = exp(k (ln(1 − h) + h))
/// ≈ 1 − k h²/2: after t = nT (k = n/h) the sampled surface lies below the exponential by n·h/2
/// relative (2.5e-3 at 5T for h = 1e-3). The drift's change within a step, ∂f/∂z·ż·dt²/2 per
/// step, moves s off the discrete solution s(0)(1 − h)^k by a relative error of order
/// |∂f/∂z|·(dt/2)·∫|ż|/|s| dt: about 4e-5 for V (|∂f/∂V| = 0.01, and ż includes V̇_d = 0.5 while s
/// has decayed to 0.014) and 8e-5 for q (|∂f/∂q| = 1) at 5T. So the test asserts
/// |s/(s(0)(1 − h)^k) − 1| ≤ 3e-4 and |s/(s(0) e^{−t/T}) − 1| ≤ n·h/2 + 3e-4. A 1 % error in the
/// effective T moves the ratio at 5T by 5 %: far outside either.
fn assert_exponential_decay(s: &[f64], h: f64, steps_per_t: usize) {
    let s0 = s[0];
    assert!(s0.abs() > 1e-3, "s(0) = {s0}");
    for n in 1..=5 {
        let k = n * steps_per_t;
        let discrete = s[k] / (s0 * (1.0 - h).powi(k as i32)) - 1.0;
        let exponential = s[k] / (s0 * (-(k as f64) * h).exp()) - 1.0;
        let euler = n as f64 * h / 2.0;
        assert!(
            discrete.abs() <= 3e-4 && exponential.abs() <= euler + 3e-4,
            "t = {n}T: s/(s0 (1-h)^k) - 1 = {discrete:.3e}, s/(s0 e^(-t/T)) - 1 = {exponential:.3e} \
             (Euler alone: -{euler:.2e})"
        );
    }
}

/// Gains of the decay tests: R = 0 in V and q, c > 1/T (paper §4.3); the other channels are not
/// excited.
fn decay_params() -> SmpcParams {
    SmpcParams {
        v: gains(4.0, 0.5, 0.0),
        h: gains(0.2, 5.0, 0.0),
        gamma: gains(0.4, 2.0, 0.0),
        alpha: gains(1.0, 0.5, 0.0),
        q: gains(20.0, 0.1, 0.0),
        td: [DifferentiatorParams::Arctan(TdParams::default()); 3],
        bumpless_start: false,
    }
}

fn no_observers() -> [BoxedChannelObserver; 4] {
    [(); 4].map(|_| Box::new(NoObserver) as BoxedChannelObserver)
}

/// Eq. 24 with R_V = 0 on V̇ = f_V + g_V φ (the model itself, no disturbance): ṡ_V = −s_V/T_V
/// (paper Eq. 61), s_V(t) = s_V(0) e^{−t/T_V} (Eq. 75). V_d is a ramp, 1002 + 0.5 t ft/s, so V̇_d
/// enters the law; V starts 2 ft/s below it (s_V(0) = e_V(0) = −2).
#[test]
fn the_velocity_surface_decays_as_exp_minus_t_over_t() {
    let p = decay_params();
    let t_v = p.v.t_pred;
    let h = 1e-3;
    let dt = h * t_v;
    let steps_per_t = 1000;
    let mut ctl =
        SmpcController::new(Lin, &p, no_observers(), ElevatorReference::Fixed(DE_REF)).unwrap();
    let delta_e = 0.1;
    let mut x = RigidState {
        v: 1000.0,
        gamma: 0.0,
        h: 500.0,
        alpha: 0.0,
        q: 0.0,
    };
    let mut phi = 0.3;
    let mut s = Vec::new();
    for k in 0..=5 * steps_per_t {
        let t = k as f64 * dt;
        let r = Reference {
            v: 1002.0 + 0.5 * t,
            v_dot: 0.5,
            h: 500.0,
            ..Reference::default()
        };
        let y = Measurement {
            t,
            x,
            u_applied: Command { phi, delta_e },
        };
        phi = ctl.control(dt, &r, &y).phi;
        s.push(ctl.telemetry().get(Channel::V).surface);
        let g_v = Lin.velocity(&x, delta_e).g;
        x.v = rk4(x.v, dt, |v| {
            Lin.velocity(&RigidState { v, ..x }, delta_e).f + g_v * phi
        });
    }
    assert_relative_eq!(s[0], -2.0, max_relative = TOL);
    assert_exponential_decay(&s, h, steps_per_t);
}

/// Eq. 54 with R_q = 0 on q̇ = f_q + g_q δe: ṡ_q = −s_q/T_q (paper Eq. 65). The outer loops sit on
/// their equilibrium so that q_d stays constant: h = h_d, ḣ_d = 0 and γ = 0 give s_h = 0 and
/// γ_d = 0 (Eq. 37), α = −f_γ/g_γ gives e_γ = s_γ = 0 and α_d = α (Eq. 42), so e_α = 0 and
/// q_d = −f_α = f_γ + g_γ α = 0 (Eq. 48) with α̇_d = q̇_d = 0 from the differentiators at rest. q starts
/// at 0.02 rad/s (s_q(0) = 0.02).
#[test]
fn the_pitch_rate_surface_decays_as_exp_minus_t_over_t() {
    let p = decay_params();
    let t_q = p.q.t_pred;
    let h = 1e-3;
    let dt = h * t_q;
    let steps_per_t = 1000;
    let mut ctl =
        SmpcController::new(Lin, &p, no_observers(), ElevatorReference::Fixed(DE_REF)).unwrap();
    let phi = 0.3;
    let mut x = RigidState {
        v: 1000.0,
        gamma: 0.0,
        h: 500.0,
        alpha: 0.0,
        q: 0.02,
    };
    let fg = Lin.flight_path(&x, DE_REF);
    x.alpha = -fg.f / fg.g;
    let r = Reference {
        v: 1000.0,
        h: 500.0,
        ..Reference::default()
    };
    let mut delta_e = 0.1;
    let mut s = Vec::new();
    for k in 0..=5 * steps_per_t {
        let y = Measurement {
            t: k as f64 * dt,
            x,
            u_applied: Command { phi, delta_e },
        };
        delta_e = ctl.control(dt, &r, &y).delta_e;
        let tel = ctl.telemetry();
        assert_abs_diff_eq!(tel.get(Channel::Alpha).error, 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(tel.get(Channel::Q).command, 0.0, epsilon = 1e-15);
        assert_abs_diff_eq!(tel.get(Channel::Q).command_dot, 0.0, epsilon = 1e-15);
        s.push(tel.get(Channel::Q).surface);
        let g_q = Lin.pitch(&x, phi).g;
        x.q = rk4(x.q, dt, |q| {
            Lin.pitch(&RigidState { q, ..x }, phi).f + g_q * delta_e
        });
    }
    assert_relative_eq!(s[0], 0.02, max_relative = TOL);
    assert_exponential_decay(&s, h, steps_per_t);
}

/// The stability condition R ≤ T²g² (paper §4.1–4.2) at a state: with the law gains, T_V² g_V² =
/// 0.25·16 = 4 and T_q² g_q² = 0.01·25 = 0.25.
#[test]
fn stability_violations_report_each_weight_above_t_squared_g_squared() {
    let (_, y) = law_point();
    let (x, u) = (y.x, y.u_applied);
    let mut p = law_params(DifferentiatorParams::default());
    p.v.r = 3.9;
    p.q.r = 0.2;
    assert!(
        p.stability_violations(&Lin, &x, u.phi, u.delta_e)
            .is_empty()
    );

    p.v.r = 5.0;
    p.q.r = 1.0;
    let found = p.stability_violations(&Lin, &x, u.phi, u.delta_e);
    assert_eq!(found.len(), 2, "{found:?}");
    for (e, (name, r, limit)) in found.iter().zip([("v", 5.0, 4.0), ("q", 1.0, 0.25)]) {
        match e {
            SmpcError::Stability {
                channel,
                r: r_found,
                limit: limit_found,
                ratio,
            } => {
                assert_eq!(*channel, name);
                assert_relative_eq!(*r_found, r, max_relative = TOL);
                assert_relative_eq!(*limit_found, limit, max_relative = TOL);
                assert_relative_eq!(*ratio, r / limit, max_relative = TOL);
            }
            other => panic!("expected a stability violation, found {other:?}"),
        }
    }

    // only the q weight over its limit: reported alone
    p.v.r = 1.0;
    let found = p.stability_violations(&Lin, &x, u.phi, u.delta_e);
    assert_eq!(found.len(), 1, "{found:?}");
    assert!(
        matches!(found[0], SmpcError::Stability { channel: "q", .. }),
        "{found:?}"
    );
}

/// A change that makes parameters invalid.
type Spoil = fn(&mut SmpcParams);

/// Out-of-range gains are errors naming channel, field and value; the controller is not built.
#[test]
fn invalid_gains_are_errors() {
    let ok = law_params(DifferentiatorParams::default());
    ok.check().unwrap();
    let cases: [(Spoil, &str, &str, f64); 4] = [
        (|p| p.h.c = 0.0, "h", "c", 0.0),
        (|p| p.gamma.t_pred = -1.0, "gamma", "t", -1.0),
        (|p| p.v.r = -0.5, "v", "r", -0.5),
        (|p| p.alpha.c = f64::INFINITY, "alpha", "c", f64::INFINITY),
    ];
    for (spoil, want_channel, want_field, want_found) in cases {
        let mut p = ok;
        spoil(&mut p);
        match p.check() {
            Err(SmpcError::InvalidParam {
                channel,
                field,
                found,
                ..
            }) => {
                assert_eq!((channel, field), (want_channel, want_field));
                assert_relative_eq!(found, want_found);
            }
            other => panic!("{want_channel}.{want_field}: expected InvalidParam, found {other:?}"),
        }
        let built = SmpcController::new(Lin, &p, no_observers(), ElevatorReference::Fixed(0.0));
        assert!(built.is_err(), "{want_channel}.{want_field}");
    }

    let mut p = ok;
    p.q.r = f64::NAN;
    assert!(
        matches!(p.check(), Err(SmpcError::InvalidParam { channel: "q", field: "r", found, .. }) if found.is_nan())
    );

    let mut p = ok;
    p.td[1] = DifferentiatorParams::FirstOrder { tau: 0.0 };
    assert!(matches!(
        p.check(),
        Err(SmpcError::Differentiator {
            channel: "alpha",
            ..
        })
    ));
}
