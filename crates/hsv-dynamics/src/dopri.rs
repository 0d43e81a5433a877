//! Dormand–Prince 5(4) embedded Runge–Kutta integration with adaptive steps (Hairer, Nørsett &
//! Wanner, *Solving ODEs I*, §II.4–5), used as the reference solution for RK4's convergence check.

use hsv_core::{Plant, StateVector};
use thiserror::Error;

/// Why the adaptive integration failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum DopriError {
    /// The step size fell below the minimum (stiffness, a singularity or a non-finite state).
    #[error("dopri5: step size underflow at t = {t} s")]
    StepUnderflow {
        /// Time reached \[s\].
        t: f64,
    },
    /// The interval runs backwards or is not finite (this integrator only steps forward).
    #[error("dopri5: interval [{t0}, {t1}] s is not a finite forward interval")]
    BadInterval {
        /// Start \[s\].
        t0: f64,
        /// End \[s\].
        t1: f64,
    },
    /// Too many steps.
    #[error("dopri5: more than {max_steps} steps before t = {t} s")]
    TooManySteps {
        /// Time reached \[s\].
        t: f64,
        /// The limit.
        max_steps: usize,
    },
}

const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
/// Fifth-order weights (= last row of A, FSAL).
const B5: [f64; 7] = [
    35.0 / 384.0,
    0.0,
    500.0 / 1113.0,
    125.0 / 192.0,
    -2187.0 / 6784.0,
    11.0 / 84.0,
    0.0,
];
/// Fourth-order weights.
const B4: [f64; 7] = [
    5179.0 / 57600.0,
    0.0,
    7571.0 / 16695.0,
    393.0 / 640.0,
    -92097.0 / 339200.0,
    187.0 / 2100.0,
    1.0 / 40.0,
];

/// Integrates `plant` from (t0, x0) to t1 with the input held, to relative tolerance `rtol` and
/// absolute tolerance `atol` per component.
pub fn dopri5<P: Plant>(
    plant: &P,
    t0: f64,
    x0: &P::State,
    u: &P::Input,
    t1: f64,
    rtol: f64,
    atol: f64,
) -> Result<P::State, DopriError> {
    if !(t0.is_finite() && t1.is_finite() && t1 >= t0) {
        return Err(DopriError::BadInterval { t0, t1 });
    }
    let max_steps = 10_000_000;
    let mut t = t0;
    let mut x = *x0;
    let mut h = ((t1 - t0) / 100.0).abs().max(1e-12);
    let mut steps = 0;
    while t < t1 {
        if steps > max_steps {
            return Err(DopriError::TooManySteps { t, max_steps });
        }
        steps += 1;
        h = h.min(t1 - t);
        let mut k: Vec<P::State> = Vec::with_capacity(7);
        for s in 0..7 {
            let mut xs = x;
            for (j, kj) in k.iter().enumerate() {
                if A[s][j] != 0.0 {
                    xs = xs.axpy(h * A[s][j], kj);
                }
            }
            k.push(plant.derivative(t + C[s] * h, &xs, u));
        }
        let mut x5 = x;
        let mut x4 = x;
        for s in 0..7 {
            x5 = x5.axpy(h * B5[s], &k[s]);
            x4 = x4.axpy(h * B4[s], &k[s]);
        }
        let (a, b5, b4) = (x.as_slice(), x5.as_slice(), x4.as_slice());
        let mut err: f64 = 0.0;
        for i in 0..a.len() {
            let sc = atol + rtol * a[i].abs().max(b5[i].abs());
            err = err.max(((b5[i] - b4[i]) / sc).abs());
        }
        if !err.is_finite() {
            h *= 0.1;
        } else if err <= 1.0 {
            t += h;
            x = x5;
            h *= (0.9 * err.powf(-0.2)).clamp(0.2, 5.0);
        } else {
            h *= (0.9 * err.powf(-0.2)).clamp(0.1, 1.0);
        }
        if h < 1e-14 * (1.0 + t.abs()) {
            return Err(DopriError::StepUnderflow { t });
        }
    }
    Ok(x)
}
