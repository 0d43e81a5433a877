//! Parameter checks name the controller, channel, field, range and value; scenario files report them
//! at their keys, all together.

use hsv_baselines::{BaselineError, PpcBscParams, TsmcParams};
use hsv_scenario::{LoadError, load_scenario, workspace_root};

#[test]
fn defaults_are_valid() {
    TsmcParams::default().check().unwrap();
    PpcBscParams::default().check().unwrap();
}

#[test]
fn tsmc_errors_name_channel_field_range_and_value() {
    let mut p = TsmcParams::default();
    p.h.b = -1.0;
    assert_eq!(
        p.check().unwrap_err().to_string(),
        "tsmc h.b: expected a finite value > 0 [1/s], found -1"
    );
    let p = TsmcParams {
        exponent: 1.5,
        ..TsmcParams::default()
    };
    assert_eq!(
        p.check().unwrap_err(),
        BaselineError::InvalidParam {
            controller: "tsmc",
            channel: "all",
            field: "exponent",
            expected: "0 < p <= 1",
            found: 1.5
        }
    );
    let mut p = TsmcParams::default();
    p.q.boundary = f64::NAN;
    p.gamma.eta = -0.1;
    let problems: Vec<String> = p.problems().iter().map(|e| e.to_string()).collect();
    assert_eq!(problems.len(), 2, "{problems:?}");
    assert!(problems[0].starts_with("tsmc gamma.eta:"), "{problems:?}");
    assert!(problems[1].contains("q.boundary") && problems[1].contains("NaN"));
}

#[test]
fn ppc_errors_name_channel_field_range_and_value() {
    let mut p = PpcBscParams::default();
    p.h.performance.rho0 = 1.0; // below rho-inf = 2
    assert_eq!(
        p.check().unwrap_err().to_string(),
        "ppc-bsc h.rho0: expected a finite value >= rho-inf [channel unit], found 1"
    );
    let mut p = PpcBscParams {
        k_alpha: 0.0,
        ..PpcBscParams::default()
    };
    p.v.performance.decay = f64::INFINITY;
    let problems: Vec<String> = p.problems().iter().map(|e| e.to_string()).collect();
    assert_eq!(
        problems,
        [
            "ppc-bsc v.decay-per-s: expected a finite value >= 0 [1/s], found inf",
            "ppc-bsc alpha.k: expected a finite value > 0 [1/s], found 0"
        ]
    );
}

fn load_err(file: &str, overrides: &[&str]) -> String {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    match load_scenario(&workspace_root().join("scenarios").join(file), &o) {
        Err(e @ LoadError::Invalid { .. }) => e.to_string(),
        other => panic!("expected an invalid scenario, got {other:?}"),
    }
}

#[test]
fn scenario_problems_are_reported_at_their_keys() {
    let e = load_err(
        "case1-tsmc.toml",
        &[
            "controller.tsmc.h.eta=-1.0",
            "controller.tsmc.switching=\"relay\"",
            "controller.tsmc.exponent=0.0",
        ],
    );
    for needle in [
        "controller.tsmc.h.eta",
        "expected a finite value >= 0",
        "controller.tsmc.switching",
        "expected one of boundary-layer, sign, found `relay`",
        "controller.tsmc.exponent",
    ] {
        assert!(e.contains(needle), "missing `{needle}` in:\n{e}");
    }
    let e = load_err(
        "case1-ppc-bsc.toml",
        &[
            "controller.ppc-bsc.q.k=-3.0",
            "controller.ppc-bsc.h.rho-inf=0.0",
        ],
    );
    assert!(e.contains("controller.ppc-bsc.q.k"), "{e}");
    assert!(e.contains("controller.ppc-bsc.h.rho-inf"), "{e}");
    let e = load_err("case1-tsmc.toml", &["controller.tsmc.linear-zone=-1.0"]);
    assert!(
        e.contains("controller.tsmc.linear-zone")
            && e.contains("0 <= delta <= 10")
            && e.contains("-1"),
        "{e}"
    );
    let e = load_err(
        "case1-ppc-bsc.toml",
        &[
            "controller.ppc-bsc.h.ki=-0.5",
            "controller.ppc-bsc.v.ki=inf",
        ],
    );
    assert!(
        e.contains("controller.ppc-bsc.h.ki") && e.contains(">= 0 [1/s^2], found -0.5"),
        "{e}"
    );
    assert!(
        e.contains("controller.ppc-bsc.v.ki") && e.contains("found inf"),
        "{e}"
    );
}

/// The variants' keys reach the parameters.
#[test]
fn variant_keys_are_read() {
    let load = |file: &str, o: &str| {
        load_scenario(
            &workspace_root().join("scenarios").join(file),
            &[o.to_string()],
        )
        .unwrap()
    };
    let s = load("case1-tsmc.toml", "controller.tsmc.linear-zone=0.25");
    let p = s.controller.params::<TsmcParams>().unwrap();
    assert!((p.linear_zone - 0.25).abs() < 1e-15);
    let s = load("case1-ppc-bsc.toml", "controller.ppc-bsc.v.ki=0.3");
    let p = s.controller.params::<PpcBscParams>().unwrap();
    assert!((p.v.ki - 0.3).abs() < 1e-15);
    assert_eq!(p.h.ki.to_bits(), 0.0f64.to_bits());
    let s = load("case1-ppc-bsc.toml", "controller.ppc-bsc.h.ki=0.1");
    let p = s.controller.params::<PpcBscParams>().unwrap();
    assert!((p.h.ki - 0.1).abs() < 1e-15);
}

#[test]
fn unknown_keys_tables_of_another_kind_and_observers_are_rejected() {
    let e = load_err("case1-tsmc.toml", &["controller.tsmc.h.gain=1.0"]);
    assert!(e.contains("unknown key `gain`"), "{e}");
    let e = load_err("case1-ppc-bsc.toml", &["controller.tsmc.h.k=1.0"]);
    assert!(
        e.contains("controller.tsmc") && e.contains("needs controller.kind"),
        "{e}"
    );
    let e = load_err("case1-tsmc.toml", &["observer.gamma.kind=\"elm\""]);
    assert!(
        e.contains("observer.gamma.kind") && e.contains("no disturbance observer"),
        "{e}"
    );
}
