//! Shared test data: the two vehicles of spec `fahv-model.md` §2.1–2.4 as [`hsv_aero::Vehicle`]
//! values, and a canard variant with made-up (non-zero) canard data.
//!
//! The integration tests of `hsv-aero` and `hsv-dynamics` cannot read the vehicle TOML files through
//! `hsv-scenario` (that crate depends on both: a dependency cycle), so the numbers are written out here
//! from the spec's tables. `crates/hsv-scenario/tests/model_reference.rs` checks the shipped files
//! `vehicles/parker2007-rigid.toml` and `vehicles/fahv-representative.toml` against the spec's
//! reference values (§6.2), and `hsv-dynamics/tests/plant.rs` checks these values against the same
//! trim table, so the two copies cannot drift apart unnoticed.
//!
//! This file is the single source: `hsv-dynamics/tests/common/mod.rs` includes it by path.
#![allow(dead_code)] // each test binary uses a different subset

use hsv_aero::{AeroCoefficients, Atmosphere, Canard, ElasticMode, ThrustCoefficients, Vehicle};

/// g [ft/s²] (spec, header).
pub const G: f64 = 32.174;

/// `parker2007-rigid`: spec §2.1–2.3, no canard, three inert elastic modes.
pub fn rigid() -> Vehicle {
    Vehicle {
        name: "parker2007-rigid".into(),
        // §2.1
        mass: 300.0,
        iyy: 5.0e5,
        s_ref: 17.0,
        c_bar: 17.0,
        z_t: 8.36,
        gravity: G,
        atmosphere: Atmosphere {
            rho0: 6.7429e-5,
            h0: 85000.0,
            scale_height: 21358.8,
        },
        // §2.2
        aero: AeroCoefficients {
            cl0: -0.018714,
            cl_alpha: 4.6773,
            cl_de: 0.76224,
            cd0: 0.010131,
            cd_alpha: -0.045315,
            cd_alpha2: 5.8224,
            cd_de: 2.7699e-4,
            cd_de2: 0.81993,
            cm0: 0.18979,
            cm_alpha: 2.1335,
            cm_alpha2: 6.2926,
            cm_de: -1.2897,
        },
        canard: Canard::default(),
        // §2.3, β1 … β8
        thrust: ThrustCoefficients {
            beta: [
                -3.7693e5, -3.7225e4, 2.6814e4, -1.7277e4, 3.5542e4, -2.4216e3, 6.3785e3, -1.0090e2,
            ],
        },
        modes: [ElasticMode::INERT; 3],
    }
}

/// One row of the spec §2.4 table: (ω, ζ, N^α², N^α, N⁰, N^δe, CL_η, CD_η, CM_η, CT_η).
#[allow(clippy::too_many_arguments)]
fn mode(
    omega: f64,
    zeta: f64,
    n_alpha2: f64,
    n_alpha: f64,
    n_0: f64,
    n_de: f64,
    cl_eta: f64,
    cd_eta: f64,
    cm_eta: f64,
    ct_eta: f64,
) -> ElasticMode {
    ElasticMode {
        omega,
        zeta,
        n_alpha2,
        n_alpha,
        n_0,
        n_de,
        cl_eta,
        cd_eta,
        cm_eta,
        ct_eta,
    }
}

/// `fahv-representative`: the rigid body of §2.1–2.3 plus the representative elastic block of §2.4.
pub fn representative() -> Vehicle {
    Vehicle {
        name: "fahv-representative".into(),
        modes: [
            mode(
                21.17, 0.02, 0.0, 0.30, 0.005, 0.02, 0.002, 0.0005, 0.0015, 0.001,
            ),
            mode(
                53.92, 0.02, 0.0, 0.20, 0.004, 0.02, 0.004, 0.001, 0.003, 0.002,
            ),
            mode(
                109.1, 0.02, 0.0, 0.10, 0.002, 0.01, 0.004, 0.001, 0.003, 0.002,
            ),
        ],
        ..rigid()
    }
}

/// `fahv-representative` with a canard interconnect: spec §1 has no sourced canard data, so these
/// numbers are invented (of plausible size and of both signs) only to exercise the k_ec terms.
pub fn canard(k_ec: f64) -> Vehicle {
    Vehicle {
        name: "fahv-canard-test".into(),
        canard: Canard {
            k_ec,
            cl_dc: 0.35,
            cd_dc: 1.5e-3,
            cd_dc2: 0.6,
            cm_dc: 0.9,
        },
        ..representative()
    }
}
