//! Case 1 end to end (spec `fahv-model.md` §6–7; paper §5, Table 4): the SMPC closed loop on the truth
//! plant, its accuracy, its end state, its independence of the step, and the sliding-surface law
//! ṡ = −s/T it is derived from (paper Eq. 61–65).

use hsv_aero::CoefficientScaling;
use hsv_dynamics::{idx, trim};
use hsv_scenario::{RunOutput, Settings, Termination, load_scenario, run, workspace_root};

fn case1(overrides: &[&str]) -> Settings {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load_scenario(&workspace_root().join("scenarios/case1-nominal.toml"), &o).expect("scenario")
}

fn column(out: &RunOutput, name: &str) -> impl Iterator<Item = f64> {
    out.column(name).expect("column").into_iter()
}

#[test]
fn case1_smpc_alone_meets_table4_and_ends_on_the_final_trim() {
    let s = case1(&[]);
    let out = run(&s).unwrap();
    let m = &out.metrics;
    eprintln!(
        "case 1 SMPC: rmse e_V {:.6} ft/s, e_h {:.6} ft, rms s_h {:.6}, sat phi {:.4}, de {:.4}",
        m.rmse_e_v_ft_s,
        m.rmse_e_h_ft,
        m.rms_s_h_ft.unwrap_or(f64::NAN),
        m.phi.saturated_fraction,
        m.delta_e_deg.saturated_fraction
    );
    assert_eq!(out.termination, Termination::Completed);
    // paper Table 4, SMPC: 0.0048 ft/s and 0.5751 ft (measured with the gains of docs/tuning.md:
    // 0.001215 ft/s and 0.2641 ft)
    assert!(m.rmse_e_v_ft_s <= 0.0048, "e_V rmse {}", m.rmse_e_v_ft_s);
    assert!(m.rmse_e_h_ft <= 0.5751, "e_h rmse {}", m.rmse_e_h_ft);
    // no saturation chatter: the commands stay inside the limits
    assert!(m.phi.saturated_fraction < 1e-3 && m.delta_e_deg.saturated_fraction < 1e-3);
    // end state: the level trim at 8820 ft/s, 86000 ft (spec §7: α = 1.09004°, δe = 11.43803°,
    // φ = 0.282160), checked against our own trim solver and the spec's figures
    let x = &out.final_state;
    let t = trim(&s.vehicle, &CoefficientScaling::NOMINAL, 8820.0, 86000.0).unwrap();
    assert!((x[idx::V] - 8820.0).abs() < 1e-2, "V {}", x[idx::V]);
    assert!((x[idx::H] - 86000.0).abs() < 1e-2, "h {}", x[idx::H]);
    assert!((x[idx::ALPHA] - t.alpha).to_degrees().abs() < 1e-3);
    assert!((out.final_input.delta_e - t.delta_e).to_degrees().abs() < 1e-3);
    assert!((out.final_input.phi - t.phi).abs() < 1e-4);
    assert!((t.alpha.to_degrees() - 1.09004).abs() < 1e-4);
    assert!((t.delta_e.to_degrees() - 11.43803).abs() < 1e-4);
    assert!((t.phi - 0.282160).abs() < 1e-5);
}

#[test]
fn case1_figures_do_not_depend_on_the_step() {
    let ra = run(&case1(&[])).unwrap();
    let rb = run(&case1(&["run.dt-s=0.0005", "run.record-period-s=0.01"])).unwrap();
    assert_eq!(ra.termination, Termination::Completed);
    assert_eq!(rb.termination, Termination::Completed);
    let (a, b) = (ra.metrics, rb.metrics);
    for (name, x, y) in [
        ("rmse e_V", a.rmse_e_v_ft_s, b.rmse_e_v_ft_s),
        ("rmse e_h", a.rmse_e_h_ft, b.rmse_e_h_ft),
        (
            "rms s_h",
            a.rms_s_h_ft.unwrap_or(f64::NAN),
            b.rms_s_h_ft.unwrap_or(f64::NAN),
        ),
        ("max e_h", a.max_abs_e_h_ft, b.max_abs_e_h_ft),
    ] {
        let rel = (x - y).abs() / y.abs();
        eprintln!("{name}: dt=1ms {x:.6e}, dt=0.5ms {y:.6e}, rel diff {rel:.2e}");
        assert!(rel < 0.05, "{name}: {x} vs {y}");
    }
}

/// Rigid vehicle, exact model knowledge in the V channel (the nominal f_V + g_V φ is exact there)
/// and R = 0: the velocity surface obeys ṡ_V = −s_V/T_V, up to the one known term of the decoupled
/// design: the V law evaluates the drag at the elevator applied over the previous step, while the
/// plant flies the new one, so ṡ_V + s_V/T_V = f_V(δe_k) − f_V(δe_{k−1}). In the q channel the model
/// is exact too, so ṡ_q + s_q/T_q equals the TD's derivative error q̇_d,TD − q̇_d.
#[test]
fn sliding_surfaces_obey_the_derived_law_on_the_rigid_vehicle() {
    // at the SMPC gains of the tracking cost (tests/fixtures/; the derivation does not depend on
    // them, the forward-difference tolerance below was set at them)
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/case1-nominal-tracking-cost.toml");
    let o: Vec<String> = [
        "vehicle=../../../../vehicles/parker2007-rigid.toml",
        "run.t-final-s=4",
        "run.record-period-s=0.001",
        "initial.velocity-offset-ft-s=2",
        "controller.smpc.v.lambda=0",
        "controller.smpc.q.lambda=0",
    ]
    .map(String::from)
    .to_vec();
    let s = hsv_scenario::load_scenario(&fixture, &o).unwrap();
    let out = run(&s).unwrap();
    assert_eq!(out.termination, Termination::Completed);
    let dt = 0.001;
    let params = s
        .controller
        .params::<hsv_smpc::SmpcParams>()
        .expect("an smpc scenario");
    let (t_v, t_q) = (params.v.t_pred, params.q.t_pred);
    let model = hsv_dynamics::NominalModel::new(s.vehicle.clone());
    let state = |name: &str| -> Vec<f64> { column(&out, name).collect() };
    let (v, gam, h, al, q, de) = (
        state("v"),
        state("gamma"),
        state("h"),
        state("alpha"),
        state("q"),
        state("delta_e"),
    );
    let sv: Vec<f64> = column(&out, "s_v").collect();
    let sq: Vec<f64> = column(&out, "s_q").collect();
    let qd: Vec<f64> = column(&out, "q_cmd").collect();
    let qd_td: Vec<f64> = column(&out, "q_cmd_dot").collect();
    let (mut worst_v, mut scale_v, mut worst_q, mut scale_q) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    let mut max_lag = 0.0f64;
    for k in 2..sv.len() - 2 {
        // ṡ over one control step (forward difference matches the one-step law, Euler integral)
        let ds_v = (sv[k + 1] - sv[k]) / dt;
        let x = hsv_core::RigidState {
            v: v[k],
            gamma: gam[k],
            h: h[k],
            alpha: al[k],
            q: q[k],
        };
        let lag = hsv_core::ControlModel::velocity(&model, &x, de[k]).f
            - hsv_core::ControlModel::velocity(&model, &x, de[k - 1]).f;
        worst_v = worst_v.max((ds_v + sv[k] / t_v - lag).abs());
        max_lag = max_lag.max(lag.abs());
        scale_v = scale_v.max((sv[k] / t_v).abs());
        let ds_q = (sq[k + 1] - sq[k]) / dt;
        let td_err = qd_td[k] - (qd[k + 1] - qd[k]) / dt;
        worst_q = worst_q.max((ds_q + sq[k] / t_q - td_err).abs());
        scale_q = scale_q.max((sq[k] / t_q).abs());
    }
    eprintln!(
        "V: max |ṡ + s/T − lag| = {worst_v:.3e} (|s/T| up to {scale_v:.3e}, lag term up to {max_lag:.3e}); q: {worst_q:.3e} (scale {scale_q:.3e})"
    );
    // without the lag term the residual is as large as the lag itself (≈ 4e-2 here); with it, what
    // remains is the O(dt) error of the one-step forward difference
    assert!(
        worst_v < 0.05 * (scale_v + max_lag),
        "V channel: {worst_v} vs {scale_v} + {max_lag}"
    );
    assert!(
        worst_q < 0.05 * scale_q,
        "q channel: {worst_q} vs {scale_q}"
    );
}

#[test]
fn gains_out_of_range_and_unstable_weights_are_rejected_with_the_key() {
    let path = workspace_root().join("scenarios/case1-nominal.toml");
    let err = load_scenario(&path, &["controller.smpc.h.t-s=-3".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("controller.smpc.h.t-s") && err.contains("-3"),
        "{err}"
    );
    let err = load_scenario(&path, &["controller.smpc.v.lambda=2".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("controller.smpc.v.lambda") && err.contains("stability"),
        "{err}"
    );
    let err = load_scenario(&path, &["controller.smpc.q.c=nan".into()])
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("controller.smpc.q.c") && err.contains("NaN"),
        "{err}"
    );
}
