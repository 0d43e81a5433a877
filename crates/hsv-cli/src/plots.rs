//! The paper's per-run figures (Figures 2–5 for Case 1; 6–13 for the observer cases) from a run's
//! trace, rendered as SVG and PNG with `hsv-report`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use hsv_report::{Table, figures, render};
use hsv_scenario::RunOutput;
use hsv_scenario::runner::{TRACE_WIDTH, trace_columns};

/// The trace of a run as a report table.
pub fn trace_table(out: &RunOutput) -> Result<Table> {
    let names = trace_columns();
    let rows = out.rows();
    let mut cols: Vec<Vec<f64>> = (0..TRACE_WIDTH).map(|_| Vec::with_capacity(rows)).collect();
    for row in out.trace.chunks_exact(TRACE_WIDTH) {
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(*v);
        }
    }
    Ok(Table::from_columns(names, cols)?)
}

/// Renders tracking, sliding-surface, input and disturbance-estimate figures of one run into
/// `dir/figures/`; returns the files written.
pub fn run_figures(label: &str, table: &Table, dir: &Path) -> Result<Vec<PathBuf>> {
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir)?;
    let runs = [(label, table)];
    let mut written = Vec::new();
    for (stem, fig) in [
        ("velocity-tracking", figures::velocity_tracking(&runs)?),
        ("altitude-tracking", figures::altitude_tracking(&runs)?),
        ("sliding-surfaces", figures::sliding_surfaces(&runs)?),
        ("inputs", figures::inputs(&runs)?),
        (
            "disturbance-estimates",
            figures::disturbance_estimates(&runs)?,
        ),
    ] {
        written.extend(render(&fig, &fig_dir.join(stem))?);
    }
    Ok(written)
}
