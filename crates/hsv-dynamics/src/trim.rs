//! Level-cruise trim (spec §3): given V and h, solve V̇ = γ̇ = q̇ = 0 with γ = q = 0 and the elastic
//! states at rest (η̇i = 0, ηi = Ni/ωi²) for α, δe, φ, by Newton's method on the analytic partials of
//! `hsv-aero` (chain rule through the static deflection η(α, δe)).

use hsv_aero::{AeroState, CoefficientScaling, Forces, forces_and_partials};
use hsv_core::Command;
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use crate::plant::{FahvState, idx};
use hsv_aero::Vehicle;

/// A level-cruise trim point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trim {
    /// Velocity V \[ft/s\].
    pub v: f64,
    /// Altitude h \[ft\].
    pub h: f64,
    /// Angle of attack α \[rad\].
    pub alpha: f64,
    /// Elevator δe \[rad\].
    pub delta_e: f64,
    /// Fuel equivalence ratio φ \[-\].
    pub phi: f64,
    /// Static elastic deflections η1..η3 \[-\].
    pub eta: [f64; 3],
    /// Residual (V̇ \[ft/s²\], γ̇ \[rad/s\], q̇ \[rad/s²\]) at the solution.
    pub residual: [f64; 3],
    /// Newton iterations used.
    pub iterations: usize,
}

impl Trim {
    /// The full 11-state vector at trim.
    pub fn state(&self) -> FahvState {
        trim_state(self.v, self.h, self.alpha, &self.eta)
    }
    /// The trim input.
    pub fn input(&self) -> Command {
        Command {
            phi: self.phi,
            delta_e: self.delta_e,
        }
    }
}

/// The state of level flight at (V, h, α) with elastic states at rest at `eta`.
pub fn trim_state(v: f64, h: f64, alpha: f64, eta: &[f64; 3]) -> FahvState {
    let mut x = [0.0; 11];
    x[idx::V] = v;
    x[idx::H] = h;
    x[idx::ALPHA] = alpha;
    for i in 0..3 {
        x[idx::ETA[i]] = eta[i];
    }
    x
}

/// Why a trim failed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrimError {
    /// The flight condition is not a finite positive speed and finite altitude.
    #[error(
        "trim condition invalid: velocity {v} ft/s, altitude {h} ft (need finite, velocity > 0)"
    )]
    InvalidCondition {
        /// V \[ft/s\].
        v: f64,
        /// h \[ft\].
        h: f64,
    },
    /// Newton's method did not converge.
    #[error(
        "trim did not converge at velocity {v} ft/s, altitude {h} ft after {iterations} iterations (scaled residual {residual:.3e})"
    )]
    NotConverged {
        /// V \[ft/s\].
        v: f64,
        /// h \[ft\].
        h: f64,
        /// Iterations used.
        iterations: usize,
        /// Scaled residual norm at the last iterate.
        residual: f64,
    },
}

/// Residual and Jacobian of (V̇, γ̇, q̇) with respect to (α, δe, φ) at level flight.
fn residual_and_jacobian(
    veh: &Vehicle,
    k: &CoefficientScaling,
    v: f64,
    h: f64,
    z: &Vector3<f64>,
) -> (Vector3<f64>, Matrix3<f64>, [f64; 3]) {
    let (alpha, delta_e, phi) = (z[0], z[1], z[2]);
    // static deflection and its sensitivities: η = N/ω², N linear in the data
    let base = AeroState {
        v,
        h,
        alpha,
        delta_e,
        phi,
        eta: [0.0; 3],
    };
    let (f0, p0) = forces_and_partials(veh, k, &base);
    let mut eta = [0.0; 3];
    let mut deta_da = [0.0; 3];
    let mut deta_dde = [0.0; 3];
    for (i, m) in veh.modes.iter().enumerate() {
        let w2 = m.omega * m.omega;
        eta[i] = f0.n[i] / w2;
        deta_da[i] = p0.d_alpha.n[i] / w2;
        deta_dde[i] = p0.d_delta_e.n[i] / w2;
    }
    let (f, p) = forces_and_partials(veh, k, &AeroState { eta, ..base });
    // ∂(L, D, T, M)/∂η_i
    let qs = f.qbar * veh.s_ref;
    let d_eta = |i: usize| -> Forces {
        let m = &veh.modes[i];
        let dt = k.thrust * qs * m.ct_eta;
        Forces {
            qbar: 0.0,
            lift: k.lift * qs * m.cl_eta,
            drag: k.drag * qs * m.cd_eta,
            thrust: dt,
            moment: veh.z_t * dt + k.moment * qs * veh.c_bar * m.cm_eta,
            n: [0.0; 3],
        }
    };
    let total = |direct: &Forces, sens: &[f64; 3]| -> [f64; 4] {
        let mut out = [direct.lift, direct.drag, direct.thrust, direct.moment];
        for (i, s) in sens.iter().enumerate() {
            let de = d_eta(i);
            out[0] += de.lift * s;
            out[1] += de.drag * s;
            out[2] += de.thrust * s;
            out[3] += de.moment * s;
        }
        out
    };
    let da = total(&p.d_alpha, &deta_da);
    let dde = total(&p.d_delta_e, &deta_dde);
    let dphi = total(&p.d_phi, &[0.0; 3]);

    let (m, g, iyy) = (veh.mass, veh.gravity, veh.iyy);
    let (sa, ca) = alpha.sin_cos();
    let r = Vector3::new(
        (f.thrust * ca - f.drag) / m,
        (f.lift + f.thrust * sa) / (m * v) - g / v,
        f.moment / iyy,
    );
    let col = |d: &[f64; 4], alpha_col: bool| -> Vector3<f64> {
        let (dl, dd, dt, dm) = (d[0], d[1], d[2], d[3]);
        let extra_v = if alpha_col { -f.thrust * sa } else { 0.0 };
        let extra_g = if alpha_col { f.thrust * ca } else { 0.0 };
        Vector3::new(
            (dt * ca + extra_v - dd) / m,
            (dl + dt * sa + extra_g) / (m * v),
            dm / iyy,
        )
    };
    let jac = Matrix3::from_columns(&[col(&da, true), col(&dde, false), col(&dphi, false)]);
    (r, jac, eta)
}

/// Trims the vehicle in level cruise at `v` \[ft/s\], `h` \[ft\] with coefficient scaling `k`.
pub fn trim(veh: &Vehicle, k: &CoefficientScaling, v: f64, h: f64) -> Result<Trim, TrimError> {
    if !(v.is_finite() && v > 0.0 && h.is_finite()) {
        return Err(TrimError::InvalidCondition { v, h });
    }
    // residual scales: 1 ft/s², 1e-4 rad/s, 1e-4 rad/s² (comparable sizes for the stopping test)
    let scale = Vector3::new(1.0, 1e-4, 1e-4);
    let mut z = Vector3::new(0.02, 0.2, 0.3);
    let max_iter = 50;
    let mut last_res = f64::INFINITY;
    for it in 1..=max_iter {
        let (r, j, _) = residual_and_jacobian(veh, k, v, h, &z);
        let scaled = r.component_div(&scale).amax();
        if !scaled.is_finite() {
            break;
        }
        last_res = scaled;
        let Some(jinv) = j.try_inverse() else {
            break;
        };
        let mut step = jinv * r;
        // damp steps that would leave a sane neighbourhood (|Δα|, |Δδe| ≤ 0.2 rad, |Δφ| ≤ 1)
        let lim = step[0].abs() / 0.2 + step[1].abs() / 0.2 + step[2].abs();
        if lim > 1.0 {
            step /= lim;
        }
        z -= step;
        if step.amax() < 1e-14 || scaled < 1e-13 {
            let (r, _, eta) = residual_and_jacobian(veh, k, v, h, &z);
            return Ok(Trim {
                v,
                h,
                alpha: z[0],
                delta_e: z[1],
                phi: z[2],
                eta,
                residual: [r[0], r[1], r[2]],
                iterations: it,
            });
        }
    }
    Err(TrimError::NotConverged {
        v,
        h,
        iterations: max_iter,
        residual: last_res,
    })
}
