//! The test reader of the shipped vehicle files (`tests/common`): it reads `vehicles/*.toml` whole,
//! and a key it does not know, or a missing one, fails instead of being skipped or defaulted.

mod common;

use hsv_aero::ElasticMode;

/// A temporary copy of `vehicles/fahv-representative.toml` with `extra` appended.
fn variant(tag: &str, extra: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(common::vehicle_path("fahv-representative")).unwrap();
    let path = std::env::temp_dir().join(format!(
        "hsv-aero-vehicle-{}-{tag}.toml",
        std::process::id()
    ));
    std::fs::write(&path, format!("{text}\n{extra}\n")).unwrap();
    path
}

#[test]
fn the_shipped_vehicle_files_read_whole_and_pass_the_checks() {
    let rigid = common::rigid();
    let representative = common::representative();
    assert_eq!(rigid.name, "parker2007-rigid");
    assert_eq!(representative.name, "fahv-representative");
    assert_eq!(rigid.modes, [ElasticMode::INERT; 3]);
    assert!(
        representative
            .modes
            .iter()
            .all(|m| *m != ElasticMode::INERT)
    );
    // the rigid part is the same data in both files (fahv-representative.toml's header)
    assert_eq!(
        rigid,
        hsv_aero::Vehicle {
            name: rigid.name.clone(),
            modes: rigid.modes,
            ..representative.clone()
        }
    );
    for v in [rigid, representative, common::canard(-1.3)] {
        assert_eq!(v.check(), Ok(()), "{}", v.name);
    }
}

#[test]
fn a_canard_table_is_read() {
    let path = variant(
        "canard",
        "[canard]\nk-ec = -0.5\ncl-dc = 0.25 # a comment\n",
    );
    let v = common::read_vehicle_file(&path);
    let _ = std::fs::remove_file(&path);
    assert_eq!(
        (v.canard.k_ec, v.canard.cl_dc, v.canard.cm_dc),
        (-0.5, 0.25, 0.0)
    );
}

#[test]
#[should_panic(expected = "unknown keys `canard.k-ecc`")]
fn an_unknown_key_fails() {
    let path = variant("unknown", "[canard]\nk-ecc = 1.0\n");
    let r = std::panic::catch_unwind(|| common::read_vehicle_file(&path));
    let _ = std::fs::remove_file(&path);
    std::panic::resume_unwind(r.unwrap_err());
}

#[test]
#[should_panic(expected = "missing `thrust.beta8`")]
fn a_missing_key_fails() {
    let text = std::fs::read_to_string(common::vehicle_path("parker2007-rigid")).unwrap();
    let path = std::env::temp_dir().join(format!(
        "hsv-aero-vehicle-{}-missing.toml",
        std::process::id()
    ));
    let cut: String = text
        .lines()
        .filter(|l| !l.starts_with("beta8"))
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(&path, cut).unwrap();
    let r = std::panic::catch_unwind(|| common::read_vehicle_file(&path));
    let _ = std::fs::remove_file(&path);
    std::panic::resume_unwind(r.unwrap_err());
}
