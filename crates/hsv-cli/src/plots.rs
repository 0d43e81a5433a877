//! The paper's per-run figures (Figures 2–5 for Case 1; 6–13 for the observer cases) from a run's
//! trace, rendered as SVG and PNG with `hsv-report`.

use std::path::{Path, PathBuf};

use anyhow::Result;
use hsv_report::{Table, figures, render};
use hsv_scenario::RunOutput;

/// The in-memory trace of a run as a report table.
pub fn trace_table(out: &RunOutput) -> Result<Table> {
    let width = out.columns.len();
    let rows = out.rows();
    let mut cols: Vec<Vec<f64>> = (0..width).map(|_| Vec::with_capacity(rows)).collect();
    for row in out.trace.chunks_exact(width.max(1)) {
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(*v);
        }
    }
    Ok(Table::from_columns(out.columns.clone(), cols)?)
}

/// Renders tracking, sliding-surface, input and disturbance-estimate figures of one run into
/// `dir/figures/`; returns the files written. Each figure is rendered into a temporary folder
/// beside `figures/` and renamed into place when complete, so no figure is ever half-written
/// under its final name.
pub fn run_figures(label: &str, table: &Table, dir: &Path) -> Result<Vec<PathBuf>> {
    let fig_dir = dir.join("figures");
    std::fs::create_dir_all(&fig_dir)?;
    let tmp = dir.join(format!(".figures.tmp-{}", std::process::id()));
    std::fs::create_dir_all(&tmp)?;
    let result = render_all(label, table, &tmp).and_then(|files| {
        files
            .into_iter()
            .map(|f| {
                let name = f.file_name().map(ToOwned::to_owned).unwrap_or_default();
                let dest = fig_dir.join(name);
                std::fs::rename(&f, &dest)?;
                Ok(dest)
            })
            .collect::<Result<Vec<_>>>()
    });
    let _ = std::fs::remove_dir_all(&tmp);
    result
}

fn render_all(label: &str, table: &Table, fig_dir: &Path) -> Result<Vec<PathBuf>> {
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
