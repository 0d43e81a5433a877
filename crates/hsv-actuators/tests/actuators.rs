//! The actuator models against their analytic responses, and their invariants as properties.

use hsv_actuators::{ElevatorActuator, ThrottleActuator};
use hsv_core::{Integrator, Plant, Rk4};
use proptest::prelude::*;

/// The elevator alone as a plant: state (δ, ρ), input the command δe_c.
struct Elevator(ElevatorActuator);
impl Plant for Elevator {
    type State = [f64; 2];
    type Input = f64;
    fn derivative(&self, _t: f64, x: &[f64; 2], u: &f64) -> [f64; 2] {
        let (a, b) = self.0.derivative(x[0], x[1], *u);
        [a, b]
    }
}

/// The throttle alone: state φ_a, input φ_c.
struct Throttle(ThrottleActuator);
impl Plant for Throttle {
    type State = [f64; 1];
    type Input = f64;
    fn derivative(&self, _t: f64, x: &[f64; 1], u: &f64) -> [f64; 1] {
        [self.0.derivative(x[0], *u)]
    }
}

fn elevator(omega: f64, zeta: f64, rate_deg_s: f64) -> ElevatorActuator {
    ElevatorActuator {
        omega,
        zeta,
        rate_limit: rate_deg_s.to_radians(),
        position: (-20f64.to_radians(), 20f64.to_radians()),
    }
}

/// The unit step response of ω²/(s² + 2ζωs + ω²), underdamped (ζ < 1).
fn second_order_step(omega: f64, zeta: f64, t: f64) -> f64 {
    let wd = omega * (1.0 - zeta * zeta).sqrt();
    let phi = zeta.acos();
    1.0 - (-zeta * omega * t).exp() / (1.0 - zeta * zeta).sqrt() * (wd * t + phi).sin()
}

fn fly<P: Plant<Input = f64>>(p: &P, x0: P::State, u: f64, dt: f64, n: usize) -> Vec<P::State> {
    let mut x = x0;
    let mut out = vec![x];
    for k in 0..n {
        x = Rk4.step(p, k as f64 * dt, &x, &u, dt);
        out.push(x);
    }
    out
}

#[test]
fn elevator_step_response_matches_the_analytic_second_order_response() {
    // a small step (1 milliradian) keeps the rate limit (60 deg/s) inactive: the linear actuator
    for (omega, zeta) in [(50.0, 0.7), (30.0, 0.3), (80.0, 0.9)] {
        let a = elevator(omega, zeta, 60.0);
        let step = 1e-3;
        let dt = 1e-3;
        let xs = fly(&Elevator(a), [0.0, 0.0], step, dt, 1000);
        for (k, x) in xs.iter().enumerate() {
            let want = step * second_order_step(omega, zeta, k as f64 * dt);
            assert!(
                (x[0] - want).abs() < 1e-6 * step,
                "omega {omega}, zeta {zeta}, t = {} s: {} vs {want}",
                k as f64 * dt,
                x[0]
            );
        }
    }
}

#[test]
fn throttle_step_response_is_the_first_order_lag() {
    let t = ThrottleActuator {
        tau: 0.1,
        rate_limit: 10.0,
        range: (0.0, 1.0),
    };
    let dt = 1e-3;
    // 0.2 → 0.25: the initial rate 0.5/s is below the limit
    let xs = fly(&Throttle(t), [0.2], 0.25, dt, 1000);
    for (k, x) in xs.iter().enumerate() {
        let want = 0.25 - 0.05 * (-(k as f64) * dt / 0.1).exp();
        assert!((x[0] - want).abs() < 1e-9, "t = {}", k as f64 * dt);
    }
}

#[test]
fn a_large_elevator_step_is_rate_limited_then_settles() {
    // 10 deg at 60 deg/s: at least 1/6 s of travel
    let a = elevator(50.0, 0.7, 60.0);
    let xs = fly(&Elevator(a), [0.0, 0.0], 10f64.to_radians(), 1e-3, 2000);
    let reached = xs
        .iter()
        .position(|x| x[0] >= 0.99 * 10f64.to_radians())
        .unwrap();
    assert!(
        reached as f64 * 1e-3 >= 0.99 * 10.0 / 60.0 - 1e-9,
        "{reached}"
    );
    assert!((xs.last().unwrap()[0] - 10f64.to_radians()).abs() < 1e-6);
}

proptest! {
    #![proptest_config(hsv_testkit::config(hsv_testkit::cases(64)))]

    /// Under any command sequence, the sampled elevator position never moves faster than the rate
    /// limit, and the deflection felt stays within the position limits.
    #[test]
    fn prop_elevator_rate_and_position_limits_hold(
        omega in 5.0f64..200.0,
        zeta in 0.05f64..2.0,
        rate_deg_s in 5.0f64..200.0,
        cmds in proptest::collection::vec(-40.0f64..40.0, 1..20),
    ) {
        let a = elevator(omega, zeta, rate_deg_s);
        let p = Elevator(a);
        let dt = 1e-3;
        let mut x = [0.0, 0.0];
        for c in cmds {
            for k in 0..50 {
                let next = Rk4.step(&p, k as f64 * dt, &x, &c.to_radians(), dt);
                // the rate bound, plus the rounding of the position it is added to
                let ulps = 4.0 * f64::EPSILON * x[0].abs().max(1.0);
                prop_assert!((next[0] - x[0]).abs() <= a.rate_limit * dt * (1.0 + 1e-12) + ulps);
                let felt = a.output(next[0]);
                prop_assert!(felt >= a.position.0 && felt <= a.position.1);
                x = next;
            }
        }
    }

    /// The fuel-ratio lag never moves faster than its rate limit, and moves toward the command.
    #[test]
    fn prop_throttle_rate_limit_and_direction(
        tau in 0.005f64..5.0,
        rate in 0.01f64..20.0,
        phi0 in 0.0f64..1.0,
        cmd in -0.5f64..1.5,
    ) {
        let t = ThrottleActuator { tau, rate_limit: rate, range: (0.0, 1.0) };
        let p = Throttle(t);
        let dt = 1e-3;
        let target = cmd.clamp(0.0, 1.0);
        let mut x = [phi0];
        for k in 0..200 {
            let next = Rk4.step(&p, k as f64 * dt, &x, &cmd, dt);
            // the rate bound, plus the rounding of φ it is added to (found by this property:
            // φ = 0.96 moving at 0.01 /s changes by 1e-5 ± 1.1e-16)
            let ulps = 4.0 * f64::EPSILON * x[0].abs().max(1.0);
            prop_assert!((next[0] - x[0]).abs() <= rate * dt * (1.0 + 1e-12) + ulps);
            // never overshoots the target (a first-order lag is monotone)
            prop_assert!((next[0] - target) * (x[0] - target) >= -1e-15);
            x = next;
        }
    }
}
