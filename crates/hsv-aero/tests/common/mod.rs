//! Shared test data: the two vehicles of spec `fahv-model.md` §2.1–2.4 read from the shipped files
//! `vehicles/parker2007-rigid.toml` and `vehicles/fahv-representative.toml`, and a canard variant
//! with made-up (non-zero) canard data.
//!
//! The vehicle file format is defined by `crates/hsv-scenario/src/vehicle.rs`, whose loader
//! `crates/hsv-scenario/tests/model_reference.rs` checks against the spec's reference values (§6.2).
//! The tests of `hsv-aero` cannot use that loader (`hsv-scenario` depends on `hsv-aero`), and this
//! file is also compiled into the tests of `hsv-dynamics` (`hsv-dynamics/tests/common/mod.rs`
//! includes it by path), which have no TOML parser. So it reads the files itself, with a reader of
//! the TOML subset they are written in: `key = number` and `key = "string"` lines, `[table]` and
//! `[[elastic-mode]]` headers, `#` comments. Any other line, a repeated, missing or unknown key, or
//! a value of the wrong type panics with the file and line: a file is read whole or not at all.
#![allow(dead_code)] // each test binary uses a different subset

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hsv_aero::{AeroCoefficients, Atmosphere, Canard, ElasticMode, ThrustCoefficients, Vehicle};

/// `parker2007-rigid`: spec §2.1–2.3, no canard, three inert elastic modes.
pub fn rigid() -> Vehicle {
    read_vehicle("parker2007-rigid")
}

/// `fahv-representative`: the rigid body of §2.1–2.3 plus the representative elastic block of §2.4.
pub fn representative() -> Vehicle {
    read_vehicle("fahv-representative")
}

/// `fahv-representative` with a canard interconnect: spec §1 has no sourced canard data, so these
/// numbers are invented (of plausible size and of both signs) only to exercise the k_ec terms.
pub fn canard(k_ec: f64) -> Vehicle {
    Vehicle {
        name: "fahv-canard-test".into(),
        canard: Canard {
            k_ec,
            cl_dc: 0.35,
            cd_dc: 1.5e-3,
            cd_dc2: 0.6,
            cm_dc: 0.9,
        },
        ..representative()
    }
}

/// The path of `vehicles/<name>.toml` (every crate of the workspace sits in `crates/<crate>/`).
pub fn vehicle_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../vehicles")
        .join(format!("{name}.toml"))
}

/// Reads `vehicles/<name>.toml` ([`read_vehicle_file`]).
pub fn read_vehicle(name: &str) -> Vehicle {
    read_vehicle_file(&vehicle_path(name))
}

/// Reads a vehicle file into a [`Vehicle`] as `hsv_scenario::load_vehicle` does (absent `[canard]`
/// keys are zero, absent elastic modes inert), without its range checks.
pub fn read_vehicle_file(path: &Path) -> Vehicle {
    let mut f = VehicleFile::read(path);
    assert!(
        f.modes <= 3,
        "{}: {} [[elastic-mode]] tables, at most 3 are supported",
        f.path.display(),
        f.modes
    );
    let mut modes = [ElasticMode::INERT; 3];
    for (i, m) in modes.iter_mut().enumerate().take(f.modes) {
        let mut n = |key: &str| f.number(&format!("elastic-mode[{i}].{key}"));
        *m = ElasticMode {
            omega: n("omega-rad-s"),
            zeta: n("zeta"),
            n_alpha2: n("n-alpha2"),
            n_alpha: n("n-alpha"),
            n_0: n("n-0"),
            n_de: n("n-de"),
            cl_eta: n("cl-eta"),
            cd_eta: n("cd-eta"),
            cm_eta: n("cm-eta"),
            ct_eta: n("ct-eta"),
        };
    }
    let vehicle = Vehicle {
        name: f.string("name"),
        mass: f.number("mass.m-slug-per-ft"),
        iyy: f.number("mass.iyy-slug-ft2-per-ft"),
        s_ref: f.number("geometry.s-ft2-per-ft"),
        c_bar: f.number("geometry.c-bar-ft"),
        z_t: f.number("geometry.z-t-ft"),
        gravity: f.number("environment.g-ft-s2"),
        atmosphere: Atmosphere {
            rho0: f.number("atmosphere.rho0-slug-ft3"),
            h0: f.number("atmosphere.h0-ft"),
            scale_height: f.number("atmosphere.scale-height-ft"),
        },
        aero: AeroCoefficients {
            cl0: f.number("aero.cl0"),
            cl_alpha: f.number("aero.cl-alpha"),
            cl_de: f.number("aero.cl-de"),
            cd0: f.number("aero.cd0"),
            cd_alpha: f.number("aero.cd-alpha"),
            cd_alpha2: f.number("aero.cd-alpha2"),
            cd_de: f.number("aero.cd-de"),
            cd_de2: f.number("aero.cd-de2"),
            cm0: f.number("aero.cm0"),
            cm_alpha: f.number("aero.cm-alpha"),
            cm_alpha2: f.number("aero.cm-alpha2"),
            cm_de: f.number("aero.cm-de"),
        },
        canard: Canard {
            k_ec: f.number_or_zero("canard.k-ec"),
            cl_dc: f.number_or_zero("canard.cl-dc"),
            cd_dc: f.number_or_zero("canard.cd-dc"),
            cd_dc2: f.number_or_zero("canard.cd-dc2"),
            cm_dc: f.number_or_zero("canard.cm-dc"),
        },
        thrust: ThrustCoefficients {
            beta: std::array::from_fn(|i| f.number(&format!("thrust.beta{}", i + 1))),
        },
        modes,
    };
    f.finish();
    vehicle
}

/// A value of the TOML subset.
enum Value {
    Number(f64),
    String(String),
}

/// A vehicle file's values by dotted key (`aero.cl0`, `elastic-mode[1].zeta`), each with its line;
/// the readers remove what they take, so that [`VehicleFile::finish`] finds the unknown keys.
struct VehicleFile {
    path: PathBuf,
    values: BTreeMap<String, (usize, Value)>,
    /// The number of `[[elastic-mode]]` tables.
    modes: usize,
}

impl VehicleFile {
    fn read(path: &Path) -> Self {
        let text = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
        let mut f = Self {
            path: path.to_path_buf(),
            values: BTreeMap::new(),
            modes: 0,
        };
        let mut table = String::new();
        for (i, raw) in text.lines().enumerate() {
            let line_no = i + 1;
            let at = || format!("{}:{line_no}", path.display());
            let line = strip_comment(raw).trim();
            if line.is_empty() {
                continue;
            }
            if line == "[[elastic-mode]]" {
                table = format!("elastic-mode[{}]", f.modes);
                f.modes += 1;
            } else if let Some(name) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
                assert!(
                    is_bare_key(name),
                    "{}: table header `{line}` is outside the subset read here",
                    at()
                );
                table = name.to_string();
            } else {
                let (key, value) = line
                    .split_once('=')
                    .unwrap_or_else(|| panic!("{}: not `key = value`: `{line}`", at()));
                let key = key.trim();
                assert!(is_bare_key(key), "{}: key `{key}` is not a bare key", at());
                let value = parse_value(value.trim()).unwrap_or_else(|| {
                    panic!(
                        "{}: value of `{key}` is not a number or a plain string",
                        at()
                    )
                });
                let dotted = if table.is_empty() {
                    key.to_string()
                } else {
                    format!("{table}.{key}")
                };
                let previous = f.values.insert(dotted.clone(), (line_no, value));
                assert!(previous.is_none(), "{}: `{dotted}` given twice", at());
            }
        }
        f
    }

    fn take(&mut self, key: &str) -> Option<(usize, Value)> {
        self.values.remove(key)
    }

    /// The number at `key`; panics when it is missing or not a number.
    fn number(&mut self, key: &str) -> f64 {
        match self.take(key) {
            Some((_, Value::Number(v))) => v,
            Some((line, Value::String(_))) => {
                panic!(
                    "{}:{line}: `{key}` is a string, expected a number",
                    self.path.display()
                )
            }
            None => panic!("{}: missing `{key}`", self.path.display()),
        }
    }

    /// The number at `key`, or 0 when it is absent.
    fn number_or_zero(&mut self, key: &str) -> f64 {
        if self.values.contains_key(key) {
            self.number(key)
        } else {
            0.0
        }
    }

    /// The string at `key`; panics when it is missing or not a string.
    fn string(&mut self, key: &str) -> String {
        match self.take(key) {
            Some((_, Value::String(s))) => s,
            Some((line, Value::Number(_))) => {
                panic!(
                    "{}:{line}: `{key}` is a number, expected a string",
                    self.path.display()
                )
            }
            None => panic!("{}: missing `{key}`", self.path.display()),
        }
    }

    /// Panics on any key no reader took.
    fn finish(self) {
        let unknown: Vec<String> = self
            .values
            .iter()
            .map(|(k, (line, _))| format!("`{k}` (line {line})"))
            .collect();
        assert!(
            unknown.is_empty(),
            "{}: unknown keys {}",
            self.path.display(),
            unknown.join(", ")
        );
    }
}

/// The line without its `#` comment (a `#` inside a string is kept).
fn strip_comment(line: &str) -> &str {
    let mut in_string = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => in_string = !in_string,
            '#' if !in_string => return &line[..i],
            _ => {}
        }
    }
    line
}

fn is_bare_key(key: &str) -> bool {
    !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
}

/// A decimal number (TOML's `_` separators allowed) or a string without escapes.
fn parse_value(v: &str) -> Option<Value> {
    if let Some(s) = v.strip_prefix('"').and_then(|s| s.strip_suffix('"')) {
        return (!s.contains(['"', '\\'])).then(|| Value::String(s.to_string()));
    }
    let digits = v.replace('_', "");
    let plain = digits
        .chars()
        .all(|c| c.is_ascii_digit() || matches!(c, '+' | '-' | '.' | 'e' | 'E'));
    if !plain {
        return None; // inf, nan, hex, dates, arrays, …: not in a vehicle file
    }
    digits.parse().ok().map(Value::Number)
}
