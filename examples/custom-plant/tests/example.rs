//! The custom-plant example flies Case 1 (600 s) with the SMPC on the user's 12-state plant, the
//! FAHV behind a first-order elevator actuator (τ = 0.05 s), registered as
//! `[plant] kind = "fahv-actuator-lag"`: it completes, its trace carries the actuator state, which
//! follows the applied command exactly as the first-order lag does, and its RMSEs stay within the
//! bounds below; the plant's table is checked like the built-ins', and `hsv closed-loop`
//! linearises the loop with the twelfth state.

use std::path::PathBuf;

use hsv_example_custom_plant::{DELTA_E_ACT, fly, load, max_lag};
use hsv_scenario::closed_loop::start_and_end;
use hsv_scenario::workspace_root;

fn scenario() -> PathBuf {
    workspace_root().join("examples/custom-plant/case1-actuator-lag.toml")
}

fn set(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

/// Bounds on the 600-s Case 1 RMSEs at τ = 0.05 s, about twice the measured e_V = 0.001788 ft/s,
/// e_h = 0.108916 ft (the lag-free FAHV with the same SMPC: 0.000494 ft/s, 0.108940 ft).
const E_V_BOUND_FT_S: f64 = 0.0036;
const E_H_BOUND_FT: f64 = 0.22;

#[test]
fn the_lagged_fahv_flies_case_1_with_the_smpc() {
    let out = fly(&scenario(), &[]).unwrap();
    assert_eq!(out.termination.kind(), "completed", "{:?}", out.termination);
    assert!((out.final_time - 600.0).abs() < 1e-9, "{}", out.final_time);
    assert_eq!(out.state_names.len(), 12);
    assert_eq!(out.state_names[DELTA_E_ACT], "delta_e_act");
    assert!(out.columns.iter().any(|c| c == "delta_e_act"));
    // It lags, never exactly on the applied command and never far behind it. The SMPC's first
    // command is 2.9° from the trim elevator the actuator starts at (measured largest lag 3.03° at
    // t = 0.01 s: bound 4°); after 10 s the largest lag is 0.0031° (bounds 0.0003° to 0.01°).
    let (all, settled) = (max_lag(&out, 0.0).unwrap(), max_lag(&out, 10.0).unwrap());
    eprintln!(
        "max |delta_e - delta_e_act| = {:.6} deg, after 10 s {:.6} deg",
        all.to_degrees(),
        settled.to_degrees()
    );
    assert!(all < 4f64.to_radians(), "{all}");
    assert!(
        settled > 3e-4f64.to_radians() && settled < 0.01f64.to_radians(),
        "{settled}"
    );
    let m = &out.metrics;
    eprintln!(
        "Case 1, tau = 0.05 s: e_V = {:.6} ft/s, e_h = {:.6} ft",
        m.rmse_e_v_ft_s, m.rmse_e_h_ft
    );
    assert!(m.rmse_e_v_ft_s.is_finite() && m.rmse_e_v_ft_s < E_V_BOUND_FT_S);
    assert!(m.rmse_e_h_ft.is_finite() && m.rmse_e_h_ft < E_H_BOUND_FT);
    // the lag costs velocity tracking (measured 3.6x the lag-free e_V)
    let plain = fly(&workspace_root().join("scenarios/case1-nominal.toml"), &[]).unwrap();
    assert!(m.rmse_e_v_ft_s > 2.0 * plain.metrics.rmse_e_v_ft_s);
}

/// Over each 1-ms plant step (recorded every step for 20 s) the actuator moves as the exact solution
/// of δe_act' = (δe − δe_act)/τ with δe held: δe_act(t + dt) = δe + (δe_act(t) − δe)·e^(−dt/τ).
/// The lag is decoupled from the other states, so RK4 applies to it its one-step factor, the Taylor
/// polynomial 1 − h + h²/2 − h³/6 + h⁴/24 of e^(−h) (h = dt/τ = 0.02), which differs from e^(−h) by
/// less than h⁵/120 = 2.7e-11 (alternating series): the tolerance is that times |δe_act − δe| plus
/// a few rounding units of the values (|δe| < 1 rad, 1e-15 rad).
#[test]
fn the_actuator_state_follows_the_first_order_lag_step_by_step() {
    let out = fly(
        &scenario(),
        &set(&["run.t-final-s=20", "run.record-period-s=0.001"]),
    )
    .unwrap();
    let (act, cmd) = (
        out.column("delta_e_act").unwrap(),
        out.column("delta_e").unwrap(),
    );
    let t = out.column("t").unwrap();
    assert_eq!(act.len(), 20_001);
    let (dt, tau) = (0.001, 0.05);
    let h: f64 = dt / tau;
    let mut worst: f64 = 0.0;
    for k in 0..act.len() - 1 {
        assert!((t[k + 1] - t[k] - dt).abs() < 1e-9);
        let exact = cmd[k] + (act[k] - cmd[k]) * (-h).exp();
        let tol = h.powi(5) / 120.0 * (act[k] - cmd[k]).abs() + 1e-15;
        let err = (act[k + 1] - exact).abs();
        assert!(err <= tol, "step {k}: error {err:e} > {tol:e}");
        worst = worst.max(err);
    }
    eprintln!("largest one-step deviation from the exact lag: {worst:e} rad");
}

#[test]
fn the_plant_table_is_checked_like_the_built_ins() {
    let err = fly(&scenario(), &set(&["plant.tau=0.1"]))
        .unwrap_err()
        .to_string();
    eprintln!("{err}");
    assert!(
        err.contains("plant.tau") && err.contains("did you mean `tau-s`"),
        "{err}"
    );
    let err = fly(&scenario(), &set(&["plant.tau-s=0.001"]))
        .unwrap_err()
        .to_string();
    eprintln!("{err}");
    assert!(
        err.contains("key `plant.tau-s`: expected 0.002 to 10 s"),
        "{err}"
    );
    let err = fly(&scenario(), &set(&["plant.kind=fahv-actuator-lga"]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("did you mean `fahv-actuator-lag`"), "{err}");
}

/// `hsv closed-loop` on the lagged plant: the stacked state has the plant's 12 states, the 2 held
/// inputs and the controller's states, one more than on the lag-free FAHV with the same SMPC
/// (measured: 29 and 28). At τ = 0.05 s the loop is stable at both trims (spectral radius 0.999914,
/// as without the lag); at τ = 0.1 s a complex pair leaves the unit circle (measured |μ| = 1.0022 at
/// the start trim), as the run shows by leaving the envelope at t = 4.3 s.
#[test]
fn the_closed_loop_linearises_with_the_actuator_state() {
    let lagged = load(&scenario(), &[]).unwrap();
    let plain = load(&workspace_root().join("scenarios/case1-nominal.toml"), &[]).unwrap();
    let [start, end] = start_and_end(&lagged).unwrap();
    let [p_start, p_end] = start_and_end(&plain).unwrap();
    for (l, p) in [(&start, &p_start), (&end, &p_end)] {
        eprintln!(
            "V = {} ft/s: dim {} (lag-free {}), spectral radius {:.6} (lag-free {:.6}), residual {:e}",
            l.v,
            l.dim,
            p.dim,
            l.spectral_radius(),
            p.spectral_radius(),
            l.residual
        );
        assert_eq!(l.dim, p.dim + 1);
        assert_eq!(l.modes.len(), l.dim);
        assert!(l.residual < 1e-6, "{}", l.residual);
        assert!(l.is_stable());
    }
    let slow = load(&scenario(), &set(&["plant.tau-s=0.1"])).unwrap();
    let [slow_start, _] = start_and_end(&slow).unwrap();
    eprintln!(
        "tau = 0.1 s: spectral radius {:.6}",
        slow_start.spectral_radius()
    );
    assert!(!slow_start.is_stable());
    let out = fly(&scenario(), &set(&["plant.tau-s=0.1"])).unwrap();
    assert_eq!(out.termination.kind(), "envelope", "{:?}", out.termination);
}
