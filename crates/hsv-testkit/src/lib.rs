//! Test support for the workspace's tests (a dev-dependency only): proptest case counts (below) and
//! the counting global allocator of the allocation-free tests ([`CountingAlloc`], module `alloc`).
//!
//! Convention (`cargo xtask proptest`, docs/testing in README): property tests are named
//! `prop_*`, run a small number of cases in `cargo test` (CI), and many when the environment sets
//! `PROPTEST_CASES` (every property test) or `HSV_PARSER_CASES` (the parser tests only, which are
//! cheap enough for ≥ 100 000 cases).

mod alloc;

pub use alloc::{CountingAlloc, allocations, assert_counter_works};

use proptest::test_runner::{Config, FileFailurePersistence};

/// Cases to run: `PROPTEST_CASES` when set to a number, otherwise `default`.
pub fn cases(default: u32) -> u32 {
    env_cases("PROPTEST_CASES").unwrap_or(default)
}

/// Cases of the parser tests: `HSV_PARSER_CASES`, else `PROPTEST_CASES`, else `default`.
pub fn parser_cases(default: u32) -> u32 {
    env_cases("HSV_PARSER_CASES").unwrap_or_else(|| cases(default))
}

fn env_cases(var: &str) -> Option<u32> {
    std::env::var(var).ok()?.trim().parse().ok()
}

/// Whether two runs' values agree bit for bit, pairwise (as far as the shorter goes; compare the
/// lengths separately where they matter).
pub fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
}

/// A proptest configuration with `cases` cases, failing cases saved beside the test file
/// (`NAME.proptest-regressions`), and no forking.
pub fn config(cases: u32) -> Config {
    Config {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::WithSource(
            "proptest-regressions",
        ))),
        ..Config::default()
    }
}

/// A reference and a measurement at control step `k` (1 ms steps) near the Case 1 start trim that
/// wander smoothly, so that every integral, differentiator and observer weight of a controller moves:
/// the input of the state-snapshot tests (`save_state` / `load_state` reproduce the commands).
pub fn wandering_measurement(k: usize) -> (hsv_core::Reference, hsv_core::Measurement) {
    use hsv_core::{Command, Measurement, Reference, RigidState};
    let t = k as f64 * 1e-3;
    let w = (0.7 * t).sin();
    let r = Reference {
        v: 7846.4 + 0.5 * t,
        v_dot: 0.5,
        h: 85000.0 + 2.0 * t,
        h_dot: 2.0,
        ..Reference::default()
    };
    let y = Measurement {
        t,
        x: RigidState {
            v: 7846.4 + 0.3 * w,
            gamma: 1e-4 * w,
            h: 85000.0 + 0.1 * w,
            alpha: 0.0263 + 1e-3 * w,
            q: 1e-3 * (1.3 * t).cos(),
        },
        u_applied: Command {
            phi: 0.27 + 0.01 * w,
            delta_e: 0.216 + 0.01 * w,
        },
    };
    (r, y)
}

/// The commands `control` gives over the control steps `steps` of [`wandering_measurement`]
/// (`control(reference, measurement)`, one call per step, in order).
pub fn commands_over(
    steps: std::ops::Range<usize>,
    mut control: impl FnMut(&hsv_core::Reference, &hsv_core::Measurement) -> hsv_core::Command,
) -> Vec<hsv_core::Command> {
    steps
        .map(|k| {
            let (r, y) = wandering_measurement(k);
            control(&r, &y)
        })
        .collect()
}

/// The first index at which two command sequences differ in a bit (or in length), `None` if they
/// are the same bit for bit.
pub fn first_different_command(a: &[hsv_core::Command], b: &[hsv_core::Command]) -> Option<usize> {
    let same = |x: &hsv_core::Command, y: &hsv_core::Command| {
        x.phi.to_bits() == y.phi.to_bits() && x.delta_e.to_bits() == y.delta_e.to_bits()
    };
    a.iter()
        .zip(b)
        .position(|(x, y)| !same(x, y))
        .or((a.len() != b.len()).then(|| a.len().min(b.len())))
}

#[cfg(test)]
mod tests {
    #[test]
    fn config_carries_the_count() {
        assert_eq!(super::config(17).cases, 17);
    }
}
