//! Helpers shared by the baselines' integration tests.

use hsv_scenario::{RunOutput, Settings, load_scenario, trace_columns, workspace_root};

/// A scenario of `scenarios/` on the rigid `parker2007-rigid` vehicle, shortened to `t_final` \[s\],
/// with `extra` overrides.
pub fn settings(file: &str, t_final: f64, extra: &[&str]) -> Settings {
    let mut o = vec![
        "vehicle=\"../vehicles/parker2007-rigid.toml\"".to_string(),
        format!("run.t-final-s={t_final}"),
    ];
    o.extend(extra.iter().map(|s| s.to_string()));
    load_scenario(&workspace_root().join("scenarios").join(file), &o).unwrap()
}

/// One column of a run's trace, by name.
pub fn column(out: &RunOutput, name: &str) -> Vec<f64> {
    let cols = trace_columns();
    let i = cols.iter().position(|c| c == name).unwrap();
    out.trace.chunks(cols.len()).map(|row| row[i]).collect()
}
