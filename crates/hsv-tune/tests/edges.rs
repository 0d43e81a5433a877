//! The cost's two forms, edge reporting and `--widen`, on 5 s runs of Case 1 (budget 8).

use std::path::PathBuf;

use hsv_tune::{
    CostKind, ParamSpec, SearchMethod, Side, TuneOptions, tune_widening, tune_with,
    write_tuned_scenario,
};

fn case1() -> PathBuf {
    hsv_scenario::workspace_root().join("scenarios/case1-nominal.toml")
}

fn options(cost: CostKind) -> TuneOptions {
    TuneOptions {
        budget: 8,
        seed: 10,
        method: SearchMethod::LatinHypercube,
        jobs: 2,
        weights: cost.weights(),
        progress: false,
    }
}

fn short() -> Vec<String> {
    vec!["run.t-final-s=5.0".to_string()]
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("hsv-tune-edges-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn the_smooth_cost_adds_the_rate_terms_to_the_tracking_cost() {
    let space = [ParamSpec::parse("controller.smpc.v.t-s=0.5:1:log").unwrap()];
    let smooth = tune_with(&case1(), &short(), &space, &options(CostKind::Smooth)).unwrap();
    let tracking = tune_with(&case1(), &short(), &space, &options(CostKind::Tracking)).unwrap();
    let w = CostKind::Smooth.weights();
    assert_eq!(w, hsv_tune::CostWeights::default());
    assert_eq!(w.name(), "smooth");
    assert_eq!(CostKind::Tracking.weights().name(), "tracking");
    assert!(!w.describe().contains(','), "{}", w.describe());
    for (s, t) in smooth.candidates.iter().zip(&tracking.candidates) {
        assert!(s.outcome.completed(), "{}", s.outcome.reason);
        let m = s.outcome.metrics.unwrap();
        assert!(m.rms_delta_e_rate_deg_s > 0.0 && m.rms_phi_rate_per_s > 0.0);
        let d = w.w_delta_e_rate * m.rms_delta_e_rate_deg_s / w.delta_e_rate_ref_deg_s;
        let p = w.w_phi_rate * m.rms_phi_rate_per_s / w.phi_rate_ref_per_s;
        assert!((s.cost.delta_e_rate - d).abs() < 1e-12);
        assert!((s.cost.phi_rate - p).abs() < 1e-12);
        assert_eq!(t.cost.smoothness().to_bits(), 0f64.to_bits());
        assert!((s.cost.total - t.cost.total - d - p).abs() < 1e-9);
    }
    // the record names its cost, with its weights, in every row
    let csv = smooth.csv();
    let header = csv.lines().next().unwrap();
    for c in [
        "cost_delta_e_rate",
        "cost_phi_rate",
        "rms_delta_e_rate_deg_s",
        "rms_phi_rate_per_s",
        "cost_name",
        "cost_definition",
        "on_edge",
    ] {
        assert!(header.split(',').any(|h| h == c), "no column {c}: {header}");
    }
    let row = csv.lines().nth(1).unwrap();
    assert!(
        row.contains(",smooth,[smooth] J = rmse_e_v/0.0048"),
        "{row}"
    );
    assert!(row.contains("0.1*rms_delta_e_rate/0.72 deg/s"), "{row}");
    assert!(
        tracking
            .csv()
            .lines()
            .nth(1)
            .unwrap()
            .contains(",tracking,[tracking] J")
    );
}

#[test]
fn a_monotone_box_reports_its_edge_and_widen_moves_it_until_the_limit() {
    // e_V falls as T_V falls (docs/tuning.md §7): on 2–2.2 s the optimum is the low edge
    let space = [ParamSpec::parse("controller.smpc.v.t-s=2:2.2:log").unwrap()];
    let plain = tune_with(&case1(), &short(), &space, &options(CostKind::Smooth)).unwrap();
    let edges = plain.edges();
    assert_eq!(edges.len(), 1, "{edges:?}");
    assert_eq!(edges[0].key, "controller.smpc.v.t-s");
    assert_eq!(edges[0].side, Side::Low);
    assert!(edges[0].distance <= 0.02 && edges[0].log);
    let report = hsv_tune::edge_report(&plain).join("\n");
    assert!(report.contains("at the low edge 2 ("), "{report}");
    assert!(plain.widen_stop.is_none() && plain.widenings.is_empty());

    let widened = tune_widening(&case1(), &short(), &space, &options(CostKind::Smooth), 1).unwrap();
    assert_eq!(widened.widenings.len(), 1);
    let w = &widened.widenings[0];
    assert_eq!(w.space, space.to_vec());
    assert_eq!(w.candidates, plain.candidates);
    // moved down by the box's span factor 1.1 on the log scale
    assert!(
        (widened.space[0].lo - 2.0 / 1.1).abs() < 1e-12,
        "{:?}",
        widened.space
    );
    assert_eq!(widened.space[0].hi.to_bits(), 2.2f64.to_bits());
    assert!(
        w.changes[0].contains("low edge 2 -> 1.81818"),
        "{:?}",
        w.changes
    );
    assert!(widened.best().values[0] < 2.0);
    assert!(widened.best().cost.total < plain.best().cost.total);
    let stop = widened.widen_stop.as_deref().unwrap();
    assert!(stop.contains("maximum of 1 widening"), "{stop}");
    assert!(stop.contains("controller.smpc.v.t-s (low)"), "{stop}");

    // the header says which edges and why the widening stopped; earlier rounds are kept beside it
    let dir = temp_dir("widen");
    let out = dir.join("t.tuned.toml");
    write_tuned_scenario(&case1(), &out, &widened.best_values(), &widened).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    for needle in [
        "Cost: [smooth] J = ",
        "Edges: 1 best value(s) within 2 % of a box edge",
        "Widening (--widen): 1 widening(s), 2 round(s) of 8 candidates, seed 10 each:",
        "controller.smpc.v.t-s: low edge 2 -> 1.81818",
        "stopped: the maximum of 1 widening(s) was reached",
        "t.tuned.roundK.search.csv (K = 1..1)",
    ] {
        assert!(text.contains(needle), "header lacks {needle}:\n{text}");
    }
    let round1 = std::fs::read_to_string(dir.join("t.tuned.round1.search.csv")).unwrap();
    assert_eq!(round1.lines().count(), 9);
    assert!(round1.contains("controller.smpc.v.t-s:low"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn widening_stops_at_the_scenario_validation() {
    // e_V grows with λ: on 0.02–0.05 the best is the low edge; λ < 0 is rejected, so the edge moves
    // to the limit 0 and no further
    let space = [ParamSpec::parse("controller.smpc.v.lambda=0.02:0.05").unwrap()];
    let r = tune_widening(&case1(), &short(), &space, &options(CostKind::Smooth), 4).unwrap();
    let w = &r.widenings[0];
    assert_eq!(w.edges[0].side, Side::Low);
    assert!(
        w.changes[0].contains("limited by the scenario validation")
            && w.changes[0].contains("controller.smpc.v.lambda"),
        "{:?}",
        w.changes
    );
    let lo = r.widenings.get(1).map_or(r.space[0].lo, |w| w.space[0].lo);
    assert!((0.0..1e-9).contains(&lo), "{lo}");
    let stop = r.widen_stop.as_deref().unwrap();
    assert!(
        stop.contains("no best value within 2 % of a box edge") || stop.contains("physical limit"),
        "{stop}"
    );
    assert!(r.space[0].lo >= 0.0);
}
