//! Shared test data for `hsv-dynamics`' integration tests: the vehicles of spec `fahv-model.md`
//! §2.1–2.4, taken from the single source `crates/hsv-aero/tests/common/mod.rs` (see its docs: the
//! shipped vehicle files are checked against the spec by `crates/hsv-scenario/tests/model_reference.rs`),
//! and the level-trim point of spec §6.1.
#![allow(dead_code)] // each test binary uses a different subset

#[path = "../../../hsv-aero/tests/common/mod.rs"]
mod vehicles;

pub use vehicles::*;

/// Trim speed of spec §6.1 [ft/s].
pub const V_TRIM: f64 = 7846.4;
/// Trim altitude of spec §6.1 [ft].
pub const H_TRIM: f64 = 85000.0;
