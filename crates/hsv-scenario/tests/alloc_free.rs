//! After warm-up, an engine step (`hsv_sim::Simulation::step`: SmpcController with each observer
//! kind, FahvPlant, RK4, with Case-2 scaling and a Case-3 disturbance active) allocates nothing
//! (ARCHITECTURE.md: the control step is allocation-free).

#[global_allocator]
static GLOBAL: hsv_testkit::CountingAlloc = hsv_testkit::CountingAlloc;

use hsv_scenario::{load_scenario, simulation, workspace_root};
use hsv_sim::NoRecorder;
use hsv_testkit::{allocations, assert_counter_works};

fn overrides(kind: &str) -> Vec<String> {
    let mut o: Vec<String> = ["v", "gamma", "alpha", "q"]
        .iter()
        .map(|c| format!("observer.{c}.kind={kind}"))
        .collect();
    if kind == "eso" {
        // the tuned bandwidths of scenarios/report.toml: at its default 5/T_γ the ESO in γ makes
        // the loop leave the envelope within 3 s (docs/tuning.md §6), which would end the run
        for (c, w) in [
            ("v", 82.5641),
            ("gamma", 0.497103),
            ("alpha", 0.300972),
            ("q", 163.255),
        ] {
            o.push(format!("observer.{c}.bandwidth-rad-s={w}"));
        }
    }
    // perturbed from t = 0.5 s so that the plant steps counted below take the perturbed paths
    o.push(
        "uncertainty=[{t-start-s = 0.5, lift = 0.85, drag = 1.15, thrust = 0.85, moment = 0.85}]"
            .into(),
    );
    o.push(
        "disturbance=[{channel = \"q\", t-start-s = 0.5, shape = \"sine\", amplitude = 0.001, omega-rad-s = 1.0}]"
            .into(),
    );
    o
}

#[test]
fn engine_steps_are_allocation_free_after_warm_up() {
    assert_counter_works();
    let path = workspace_root().join("scenarios/case1-nominal.toml");
    for kind in ["none", "elm", "rbf", "eso"] {
        let s = load_scenario(&path, &overrides(kind)).unwrap();
        // the engine's one step: control, saturation, hold, metrics, RK4, envelope, and every
        // 10th step a trace sample with the true lumped disturbances (discarded)
        let mut sim = simulation(&s).unwrap();
        for _ in 0..1000 {
            assert!(sim.step(&mut NoRecorder).is_none());
        }
        let n = allocations(|| {
            for _ in 0..2000 {
                std::hint::black_box(sim.step(&mut NoRecorder));
            }
        });
        assert_eq!(n, 0, "observer kind {kind}: {n} allocations in 2000 steps");
        assert_eq!(sim.steps_taken(), 3000, "{kind}: the loop ended early");
        assert!(sim.state().iter().all(|v| v.is_finite()), "{kind}");
    }
}
