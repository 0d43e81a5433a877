//! The closed-loop linearisation tool (spec `fahv-model.md` §7; `hsv_scenario::closed_loop`): the
//! controller snapshot it relies on is exact, the tuned gains are stable at both trims, and a gain
//! the simulation shows diverging is flagged unstable.

use hsv_scenario::closed_loop::{linearize_closed_loop, start_and_end};
use hsv_scenario::runner::build_controller;
use hsv_scenario::{Settings, load_scenario, workspace_root};

fn case1(overrides: &[&str]) -> Settings {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load_scenario(&workspace_root().join("scenarios/case1-nominal.toml"), &o).expect("scenario")
}

use hsv_testkit::{commands_over, first_different_command, wandering_measurement as measurement};

#[test]
fn save_then_load_state_reproduces_the_commands_for_every_observer_kind() {
    for kind in ["none", "elm", "rbf", "eso"] {
        let sets: Vec<String> = ["v", "gamma", "alpha", "q"]
            .iter()
            .map(|c| format!("observer.{c}.kind={kind}"))
            .collect();
        let s = case1(&sets.iter().map(String::as_str).collect::<Vec<_>>());
        let mut c = build_controller(&s).unwrap();
        for k in 0..500 {
            let (r, y) = measurement(k);
            c.control(1e-3, &r, &y);
        }
        let mut snap = Vec::new();
        c.save_state(&mut snap).unwrap();
        let first = commands_over(500..800, |r, y| c.control(1e-3, r, y));
        // a fresh controller (never stepped) restored from the snapshot
        let mut fresh = build_controller(&s).unwrap();
        let mut input = snap.as_slice();
        fresh.load_state(&mut input).unwrap();
        assert!(input.is_empty(), "{kind}: {} values left", input.len());
        let again = commands_over(500..800, |r, y| fresh.control(1e-3, r, y));
        assert_eq!(first_different_command(&first, &again), None, "{kind}");
        // a state vector that is too short is an error, not a panic
        let mut short = &snap[..snap.len() / 2];
        assert!(fresh.load_state(&mut short).is_err() || kind == "none");
    }
}

#[test]
fn case1_gains_are_stable_at_both_trims_on_an_exact_equilibrium() {
    let s = case1(&[]);
    for l in start_and_end(&s).unwrap() {
        assert!(l.residual < 1e-9, "residual {}", l.residual);
        assert!(l.is_stable(), "spectral radius {}", l.spectral_radius());
        // 11 plant states + 2 held inputs + the SMPC's 1 + 5 + 9 states
        assert_eq!(l.dim, 28);
    }
}

#[test]
fn a_flight_path_integral_gain_that_diverges_in_simulation_is_flagged_unstable() {
    // with c_gamma = 0.8 at the gains of the tracking cost (docs/tuning.md §2, pinned in
    // tests/fixtures/) the run leaves the envelope at t = 3.0 s (|alpha| > 20 deg)
    let fixture = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/case1-nominal-tracking-cost.toml");
    let s = load_scenario(&fixture, &["controller.smpc.gamma.c=0.8".to_string()]).unwrap();
    let l = linearize_closed_loop(&s, s.trim.v, s.trim.h, 0.0).unwrap();
    assert!(!l.is_stable(), "spectral radius {}", l.spectral_radius());
    // the growing mode is the oscillatory alpha/q/elevator-lift mode near 8 rad/s
    let m = l.modes[0];
    let lam = m.lambda.unwrap();
    assert!(lam.re > 0.0 && (5.0..12.0).contains(&lam.im.abs()), "{lam}");
}
