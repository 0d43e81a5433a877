//! The integrators against exact solutions (spec `fahv-model.md` §3: the runner integrates the truth
//! plant with the classical RK4 of `hsv-core`; `hsv-dynamics`' adaptive Dormand–Prince 5(4)
//! [`dopri5`] is the reference it is checked against, so both must be right on their own):
//!
//! - [`dopri5`] on ẋ = −λx, on a harmonic oscillator and on ẋ = cos t (explicit time) reaches the
//!   exact solution to its tolerance; a blow-up ends in an error, not a hang;
//! - [`Rk4`] has order 4 on the oscillator (error ratio 2⁴ = 16 when dt halves) and on ẋ = cos t.
//!
//! Tolerance of the adaptive checks: the step control keeps each local error below
//! atol + rtol·|x|; for these smooth problems the global error stays of that order times the number
//! of characteristic times integrated (contractive decay: ≈ the local tolerance; oscillator: grows
//! linearly with the number of periods). The asserted bounds are stated at each test with the
//! measured values.

use hsv_core::{Integrator, Plant, Rk4};
use hsv_dynamics::{DopriError, dopri5};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;

/// ẋ = −λx.
struct Decay {
    lambda: f64,
}

impl Plant for Decay {
    type State = [f64; 1];
    type Input = ();
    fn derivative(&self, _t: f64, x: &[f64; 1], _u: &()) -> [f64; 1] {
        [-self.lambda * x[0]]
    }
}

/// ẍ = −ω²x as [x, ẋ]; from [1, 0] the solution is [cos ωt, −ω sin ωt].
struct Oscillator {
    omega: f64,
}

impl Plant for Oscillator {
    type State = [f64; 2];
    type Input = ();
    fn derivative(&self, _t: f64, x: &[f64; 2], _u: &()) -> [f64; 2] {
        [x[1], -self.omega * self.omega * x[0]]
    }
}

impl Oscillator {
    /// Exact state at t from [1, 0] at 0.
    fn exact(&self, t: f64) -> [f64; 2] {
        let w = self.omega;
        [(w * t).cos(), -w * (w * t).sin()]
    }
}

/// ẋ = cos t (depends on t only: checks that the stages see the right times).
struct Forced;

impl Plant for Forced {
    type State = [f64; 1];
    type Input = ();
    fn derivative(&self, t: f64, _x: &[f64; 1], _u: &()) -> [f64; 1] {
        [t.cos()]
    }
}

/// ẋ = x², x(0) = 1: x = 1/(1 − t) blows up at t = 1.
struct BlowUp;

impl Plant for BlowUp {
    type State = [f64; 1];
    type Input = ();
    fn derivative(&self, _t: f64, x: &[f64; 1], _u: &()) -> [f64; 1] {
        [x[0] * x[0]]
    }
}

/// Max-norm of the difference of two states.
fn max_err(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (p - q).abs())
        .fold(0.0, f64::max)
}

/// ẋ = −x from 1 over [0, 1]: the error against e⁻¹ is below 10·rtol for rtol = 1e-6, 1e-8, 1e-10
/// (atol = rtol/100), and falls as the tolerance falls (measured 9.6e-8, 8.0e-10, 7.8e-12).
#[test]
fn dopri5_decay_reaches_exact_solution() {
    let exact = (-1.0f64).exp();
    let mut last = f64::INFINITY;
    for rtol in [1e-6, 1e-8, 1e-10] {
        let x = dopri5(
            &Decay { lambda: 1.0 },
            0.0,
            &[1.0],
            &(),
            1.0,
            rtol,
            rtol / 100.0,
        )
        .expect("dopri5");
        let err = (x[0] - exact).abs();
        eprintln!("dopri5 decay: rtol {rtol:e}, error {err:.3e}");
        assert!(err < 10.0 * rtol, "rtol {rtol}: error {err}");
        assert!(err < last, "error did not fall with the tolerance");
        last = err;
    }
}

/// Harmonic oscillator ω = 2 rad/s over [0, 10] s (≈ 3.2 periods) from [1, 0]: error in x and ẋ
/// below 100·rtol (the oscillator is not contractive: local errors accumulate over the periods);
/// measured 9.1e-10 at rtol = 1e-10, 8.8e-8 at 1e-8. Energy ẋ² + ω²x² is conserved to the same order.
#[test]
fn dopri5_oscillator_reaches_exact_solution() {
    let osc = Oscillator { omega: 2.0 };
    for rtol in [1e-8, 1e-10] {
        let x = dopri5(&osc, 0.0, &[1.0, 0.0], &(), 10.0, rtol, rtol).expect("dopri5");
        let err = max_err(&x, &osc.exact(10.0));
        eprintln!("dopri5 oscillator: rtol {rtol:e}, error {err:.3e}");
        assert!(err < 100.0 * rtol, "rtol {rtol}: error {err}");
        let energy = x[1] * x[1] + 4.0 * x[0] * x[0];
        assert!((energy - 4.0).abs() < 1000.0 * rtol, "energy {energy}");
    }
}

/// ẋ = cos t from t0 = 1 to 7: x = sin t − sin 1. The stages are evaluated at t + c_i h.
#[test]
fn dopri5_uses_stage_times() {
    let x = dopri5(&Forced, 1.0, &[0.0], &(), 7.0, 1e-11, 1e-11).expect("dopri5");
    let exact = 7.0f64.sin() - 1.0f64.sin();
    assert!((x[0] - exact).abs() < 1e-9, "{} vs {exact}", x[0]);
}

/// A zero-length interval returns the initial state.
#[test]
fn dopri5_zero_interval_is_identity() {
    let x = dopri5(
        &Oscillator { omega: 3.0 },
        2.0,
        &[0.3, -0.7],
        &(),
        2.0,
        1e-9,
        1e-9,
    )
    .expect("dopri5");
    assert!(max_err(&x, &[0.3, -0.7]) < 1e-300);
}

/// ẋ = x² through its singularity at t = 1 ends in an error (step underflow or too many steps), not
/// in a value and not in a hang. The step control may cross the pole by a hair before the step size
/// underflows (measured: stops at t = 1 + 1.8e-9), so the stop is asserted in (0.99, 1.01).
#[test]
fn dopri5_blow_up_is_an_error() {
    let r = dopri5(&BlowUp, 0.0, &[1.0], &(), 2.0, 1e-8, 1e-8);
    match r {
        Err(DopriError::StepUnderflow { t }) | Err(DopriError::TooManySteps { t, .. }) => {
            assert!(t > 0.99 && t < 1.01, "stopped at t = {t}");
        }
        Err(e @ DopriError::BadInterval { .. }) => panic!("unexpected: {e}"),
        Ok(x) => panic!("integrated through a singularity: {x:?}"),
    }
}

/// Integrating backwards (t1 < t0) must either integrate (x(0) = e¹ for ẋ = −x from x(1) = 1) or
/// report an error (it reports `DopriError::BadInterval`).
#[test]
fn dopri5_backward_interval_integrates_or_errs() {
    let r = dopri5(&Decay { lambda: 1.0 }, 1.0, &[1.0], &(), 0.0, 1e-10, 1e-12);
    if let Ok(x) = r {
        let e = 1.0f64.exp();
        assert!(
            (x[0] - e).abs() < 1e-8,
            "backward integration returned {x:?}, exact e = {e}"
        );
    }
}

/// Proptest configuration: the default (256 cases, or `PROPTEST_CASES`), with failing cases saved
/// beside this file (`integrators.proptest-regressions`).
fn config() -> ProptestConfig {
    ProptestConfig {
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    /// ẋ = −λx over random intervals [t0, t0 + T] (t0 ∈ [−10, 10], T ∈ [1e-3, 50], λ ∈ [0.1, 5]):
    /// `dopri5` returns Ok (it lands on t1) with error < 1e-9 at rtol 1e-10, atol 1e-12
    /// (measured ≤ 8e-12 over 1e5 samples).
    #[test]
    fn prop_dopri5_decay_any_interval(
        t0 in -10.0f64..10.0,
        span in 1e-3f64..50.0,
        lambda in 0.1f64..5.0,
    ) {
        let t1 = t0 + span;
        let x = dopri5(&Decay { lambda }, t0, &[1.0], &(), t1, 1e-10, 1e-12);
        prop_assert!(x.is_ok(), "{x:?}");
        let exact = (-lambda * (t1 - t0)).exp();
        let err = (x.unwrap()[0] - exact).abs();
        prop_assert!(err < 1e-9, "error {err:e}");
    }
}

/// RK4 with fixed step dt from t0 over n steps.
fn rk4<P: Plant>(plant: &P, t0: f64, x0: &P::State, u: &P::Input, dt: f64, n: usize) -> P::State {
    let mut x = *x0;
    for i in 0..n {
        x = Rk4.step(plant, t0 + i as f64 * dt, &x, u, dt);
    }
    x
}

/// RK4 on the oscillator (ω = 1 rad/s, [0, 10] s): halving dt from 0.1 to 0.05 to 0.025 s divides the
/// error by 2⁴ = 16 (asserted within [15, 17]; measured 16.38, 16.20); the error at dt = 0.1 s is
/// below 1e-4 (measured 7.3e-6, about (ω dt)⁴/120 per unit time).
#[test]
fn rk4_is_fourth_order_on_oscillator() {
    let osc = Oscillator { omega: 1.0 };
    let exact = osc.exact(10.0);
    let err = |dt: f64| {
        let n = (10.0 / dt).round() as usize;
        max_err(&rk4(&osc, 0.0, &[1.0, 0.0], &(), dt, n), &exact)
    };
    let (e1, e2, e3) = (err(0.1), err(0.05), err(0.025));
    let (r1, r2) = (e1 / e2, e2 / e3);
    eprintln!("rk4 oscillator errors {e1:.3e} {e2:.3e} {e3:.3e}, ratios {r1:.3} {r2:.3}");
    assert!(e1 < 1e-4, "error at dt = 0.1: {e1}");
    assert!((15.0..17.0).contains(&r1), "ratio {r1}");
    assert!((15.0..17.0).contains(&r2), "ratio {r2}");
}

/// RK4 on ẋ = cos t from t0 = 1 (it reduces to Simpson's rule, fourth order when the stages see
/// t, t + dt/2, t + dt): error ratio 16 when dt halves.
#[test]
fn rk4_is_fourth_order_with_explicit_time() {
    let exact = 7.0f64.sin() - 1.0f64.sin();
    let err = |dt: f64| {
        let n = (6.0 / dt).round() as usize;
        (rk4(&Forced, 1.0, &[0.0], &(), dt, n)[0] - exact).abs()
    };
    let (e1, e2) = (err(0.2), err(0.1));
    let r = e1 / e2;
    assert!((15.0..17.0).contains(&r), "errors {e1:e} {e2:e}, ratio {r}");
}
