//! The custom-observer example flies Case 2 (600 s) with the user's NDO registered as
//! `kind = "ndo"`, beside SMPC alone: it completes, and in V and q at L = 5/T it improves the
//! velocity tracking of SMPC alone. Measured with the SMPC of the tuning study (docs/tuning.md §10):
//! e_V RMSE 0.000903 ft/s alone, 0.000583 with the NDO (0.65×); asserted: below 0.8× (with the
//! earlier, softer SMPC gains it was below 0.5×).

use hsv_example_custom_observer::{fly, registry};
use hsv_scenario::workspace_root;

fn set(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

#[test]
fn the_ndo_is_a_kind_of_the_registry_and_flies_case_2() {
    registry()
        .install()
        .expect("first registry of this test process");
    let path = workspace_root().join("scenarios/case2-uncertainty.toml");
    let alone = fly(&path, &[]).unwrap();
    let ndo = fly(
        &path,
        &set(&[
            "observer.v.kind=ndo",
            "observer.v.bandwidth-per-horizon=5",
            "observer.q.kind=ndo",
            "observer.q.bandwidth-per-horizon=5",
        ]),
    )
    .unwrap();
    assert_eq!(alone.termination.kind(), "completed");
    assert_eq!(ndo.termination.kind(), "completed", "{:?}", ndo.termination);
    let (a, n) = (alone.metrics.rmse_e_v_ft_s, ndo.metrics.rmse_e_v_ft_s);
    eprintln!("Case 2 e_V RMSE: SMPC alone {a:.6} ft/s, SMPC + NDO (V, q) {n:.6} ft/s");
    assert!(n.is_finite() && n < 0.8 * a, "NDO {n} vs alone {a}");
    assert!(ndo.metrics.rmse_e_h_ft < 1.0, "{}", ndo.metrics.rmse_e_h_ft);
    // its parameters are checked like the built-ins' (key, range, line)
    let err = fly(
        &path,
        &set(&["observer.q.kind=ndo", "observer.q.bandwith-per-horizon=5"]),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("observer.q.bandwith-per-horizon")
            && err.contains("did you mean `bandwidth-per-horizon`"),
        "{err}"
    );
    let err = fly(
        &path,
        &set(&["observer.q.kind=ndo", "observer.q.bandwidth-per-horizon=-1"]),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("key `observer.q.bandwidth-per-horizon`: expected 0.001 to 1000"),
        "{err}"
    );
    let err = fly(&path, &set(&["observer.q.kind=nd"]))
        .unwrap_err()
        .to_string();
    assert!(err.contains("did you mean `ndo`?"), "{err}");
}
