//! Malformed vehicle files get an error naming the file, the line and the key (spec §2; issue
//! "foundation": unknown key, missing key, a non-number, a negative mass).

use std::path::Path;

use hsv_scenario::{parse_vehicle, workspace_root};

fn good() -> String {
    std::fs::read_to_string(workspace_root().join("vehicles/fahv-representative.toml")).unwrap()
}

fn err(text: &str) -> String {
    parse_vehicle(text, Path::new("bad.toml"))
        .unwrap_err()
        .to_string()
}

fn line_of(text: &str, needle: &str) -> usize {
    text.lines().position(|l| l.contains(needle)).unwrap() + 1
}

#[test]
fn unknown_key_is_named_with_its_line() {
    let t = good().replace("cl0 = -0.018714", "cl0 = -0.018714\ncl00 = 1.0");
    let e = err(&t);
    let line = line_of(&t, "cl00");
    assert!(
        e.contains("bad.toml") && e.contains("cl00") && e.contains(&format!(":{line}:")),
        "{e}"
    );
}

#[test]
fn missing_key_is_named() {
    let t = good().replace("cm-de = -1.2897\n", "");
    let e = err(&t);
    assert!(e.contains("bad.toml") && e.contains("cm-de"), "{e}");
}

#[test]
fn non_number_is_named_with_its_line() {
    let t = good().replace("cd0 = 0.010131", "cd0 = \"small\"");
    let e = err(&t);
    let line = line_of(&t, "cd0 =");
    assert!(
        e.contains("bad.toml") && e.contains(&format!(":{line}:")),
        "{e}"
    );
}

#[test]
fn negative_mass_is_named_with_key_and_line() {
    let t = good().replace("m-slug-per-ft = 300.0", "m-slug-per-ft = -300.0");
    let e = err(&t);
    let line = line_of(&t, "m-slug-per-ft");
    assert!(
        e.contains("bad.toml")
            && e.contains("mass.m-slug-per-ft")
            && e.contains(&format!(":{line}:"))
            && e.contains("-300"),
        "{e}"
    );
}

#[test]
fn bad_mode_frequency_is_located_in_its_array_entry() {
    let t = good().replace("omega-rad-s = 53.92", "omega-rad-s = 0.0");
    let e = err(&t);
    let line = line_of(&t, "omega-rad-s = 0.0");
    assert!(
        e.contains("elastic-mode[1].omega-rad-s") && e.contains(&format!(":{line}:")),
        "{e}"
    );
}
