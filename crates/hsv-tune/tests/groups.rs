//! Brace groups and `:scale` dimensions (`controller.tsmc.{v,h}.eta=0.1:10:log:scale`): a grouped
//! dimension runs exactly the scenario its expanded keys describe, and the tuned file carries the
//! expanded values. Short (10 s) Case 1 runs.

use std::path::PathBuf;

use hsv_tune::{
    CostWeights, ParamSpec, SearchMethod, TuneOptions, tune_with, write_tuned_scenario,
};

fn tsmc() -> PathBuf {
    hsv_scenario::workspace_root().join("scenarios/case1-tsmc.toml")
}

fn quiet(budget: usize) -> TuneOptions {
    TuneOptions {
        budget,
        seed: 3,
        method: SearchMethod::LatinHypercube,
        jobs: 2,
        weights: CostWeights::default(),
        progress: false,
    }
}

const CHANNELS: [&str; 5] = ["v", "h", "gamma", "alpha", "q"];

/// η of each channel in case1-tsmc.toml (the scale's base).
fn eta() -> [f64; 5] {
    let doc: toml::Table = toml::from_str(&std::fs::read_to_string(tsmc()).unwrap()).unwrap();
    CHANNELS.map(|c| doc["controller"]["tsmc"][c]["eta"].as_float().unwrap())
}

#[test]
fn a_scaled_group_runs_what_its_expanded_keys_describe() {
    let base = vec!["run.t-final-s=10.0".to_string()];
    let grouped =
        [ParamSpec::parse("controller.tsmc.{v,h,gamma,alpha,q}.eta=0.1:3:log:scale").unwrap()];
    let rec = tune_with(&tsmc(), &base, &grouped, &quiet(4)).unwrap();
    for cand in &rec.candidates {
        let f = cand.values[0];
        // the same run with the five keys written out
        let mut set = base.clone();
        for (c, eta) in CHANNELS.iter().zip(eta()) {
            set.push(format!("controller.tsmc.{c}.eta={:?}", eta * f));
        }
        let s = hsv_scenario::load_scenario(&tsmc(), &set).unwrap();
        let out = hsv_scenario::run_quiet(&s).unwrap();
        let m = cand.outcome.metrics.expect("ran");
        assert_eq!(
            m.rmse_e_h_ft.to_bits(),
            out.metrics.rmse_e_h_ft.to_bits(),
            "factor {f}"
        );
        assert_eq!(
            m.rmse_e_v_ft_s.to_bits(),
            out.metrics.rmse_e_v_ft_s.to_bits()
        );
    }
    // the factors differ between candidates, and so do the runs
    let first = rec.candidates[0].outcome.metrics.unwrap().rmse_e_h_ft;
    assert!(
        rec.candidates
            .iter()
            .any(|c| c.outcome.metrics.unwrap().rmse_e_h_ft.to_bits() != first.to_bits())
    );

    // the tuned file holds the expanded values, and loads to the same configuration
    let dir = std::env::temp_dir().join(format!("hsv-groups-{}", std::process::id()));
    let out = dir.join("t.tuned.toml");
    write_tuned_scenario(&tsmc(), &out, &rec.best_values(), &rec).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    let doc: toml::Table = toml::from_str(&text).unwrap();
    let f = rec.best().values[0];
    for (c, eta) in CHANNELS.iter().zip(eta()) {
        let v = doc["controller"]["tsmc"][*c]["eta"].as_float().unwrap();
        assert!(
            (v - eta * f).abs() <= 1e-15 * v.abs(),
            "{c}: {v} vs {}",
            eta * f
        );
    }
    assert!(text.contains("controller.tsmc.{v,h,gamma,alpha,q}.eta = "));
    assert!(text.contains("# Written at the scenario keys"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_tied_group_sets_one_value_at_every_key() {
    let base = vec!["run.t-final-s=5.0".to_string()];
    let tied = [ParamSpec::parse("controller.tsmc.{v,h}.a=0:0.5").unwrap()];
    let rec = tune_with(&tsmc(), &base, &tied, &quiet(2)).unwrap();
    let a = rec.candidates[1].values[0];
    let mut set = base.clone();
    set.push(format!("controller.tsmc.v.a={a:?}"));
    set.push(format!("controller.tsmc.h.a={a:?}"));
    let s = hsv_scenario::load_scenario(&tsmc(), &set).unwrap();
    let out = hsv_scenario::run_quiet(&s).unwrap();
    assert_eq!(
        rec.candidates[1]
            .outcome
            .metrics
            .unwrap()
            .rmse_e_h_ft
            .to_bits(),
        out.metrics.rmse_e_h_ft.to_bits()
    );
}

#[test]
fn a_scale_on_a_key_the_scenario_lacks_is_an_error_before_any_run() {
    let bad = [ParamSpec::parse("controller.tsmc.{v,h}.nope=0.1:3:log:scale").unwrap()];
    let e = tune_with(&tsmc(), &[], &bad, &quiet(2))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("controller.tsmc.v.nope") && e.contains(":scale"),
        "{e}"
    );
}
