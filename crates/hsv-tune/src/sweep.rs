//! Parameter studies on a one- or two-parameter grid (`KEY=a:b:n`, n linear points each).
//!
//! Grid order is row-major: for two axes, the first axis is the outer (slow) index and the second
//! the inner one, so point k = i·n₂ + j holds (a₁ᵢ, a₂ⱼ). Every point is scored by the same cost as a
//! search ([`crate::cost`]), and the data go to a CSV (plots are another crate's job).

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::cost::CostWeights;
use crate::error::{Result, TuneError};
use crate::space::GridSpec;
use crate::study::{Evaluation, Study, stderr_is_terminal};
use crate::write::{evaluations_csv, write_atomic};

/// Everything of a sweep but the scenario and the grid.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOptions {
    /// Threads evaluating points (≥ 1; does not change the result).
    pub jobs: usize,
    /// The cost's constants.
    pub weights: CostWeights,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

impl Default for SweepOptions {
    /// One thread, default weights, progress when stderr is a terminal.
    fn default() -> Self {
        SweepOptions {
            jobs: 1,
            weights: CostWeights::default(),
            progress: stderr_is_terminal(),
        }
    }
}

/// The whole record of a sweep.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepRecord {
    /// The scenario file.
    pub scenario: PathBuf,
    /// `--set` overrides every point ran with (before its own values).
    pub base_overrides: Vec<String>,
    /// The axes (one or two).
    pub grid: Vec<GridSpec>,
    /// The cost's constants.
    pub weights: CostWeights,
    /// Every point, in grid order (module docs).
    pub points: Vec<Evaluation>,
}

impl SweepRecord {
    /// Points per axis.
    pub fn shape(&self) -> Vec<usize> {
        self.grid.iter().map(|g| g.n).collect()
    }

    /// The point at grid indices (one per axis).
    pub fn at(&self, indices: &[usize]) -> Option<&Evaluation> {
        if indices.len() != self.grid.len()
            || indices.iter().zip(&self.grid).any(|(&i, g)| i >= g.n)
        {
            return None;
        }
        let k = indices
            .iter()
            .zip(&self.grid)
            .fold(0, |k, (&i, g)| k * g.n + i);
        self.points.get(k)
    }

    /// The record as CSV text: one row per grid point, columns as in a search record.
    pub fn csv(&self) -> String {
        let keys: Vec<String> = self.grid.iter().map(|g| g.key.clone()).collect();
        evaluations_csv(&keys, &self.points, &self.weights, None)
    }

    /// Writes [`SweepRecord::csv`] to `path` atomically.
    pub fn to_csv(&self, path: &Path) -> Result<()> {
        write_atomic(path, self.csv().as_bytes())
    }
}

/// The grid's points in grid order.
pub fn grid_points(grid: &[GridSpec]) -> Vec<Vec<f64>> {
    let mut points: Vec<Vec<f64>> = vec![Vec::new()];
    for g in grid {
        let values = g.values();
        points = points
            .into_iter()
            .flat_map(|p| {
                values.iter().map(move |&v| {
                    let mut q = p.clone();
                    q.push(v);
                    q
                })
            })
            .collect();
    }
    points
}

/// Sweeps a one- or two-parameter grid on `jobs` threads with default weights (progress bar when
/// stderr is a terminal). See [`sweep_with`].
pub fn sweep(
    scenario: &Path,
    base_overrides: &[String],
    grid: &[GridSpec],
    jobs: usize,
) -> Result<SweepRecord> {
    sweep_with(
        scenario,
        base_overrides,
        grid,
        &SweepOptions {
            jobs,
            ..SweepOptions::default()
        },
    )
}

/// Runs every point of the grid on `scenario` (with `base_overrides` first) and scores it.
///
/// A scenario that is unusable whatever the point (unreadable, an unknown key or kind, a wrong
/// type, a missing key, a value the fixed `base_overrides` make invalid; checked at the grid's first
/// and last points) is an error before the first run; a point the validation rejects is scored as
/// `invalid`.
pub fn sweep_with(
    scenario: &Path,
    base_overrides: &[String],
    grid: &[GridSpec],
    options: &SweepOptions,
) -> Result<SweepRecord> {
    if grid.is_empty() || grid.len() > 2 {
        return Err(TuneError::Study(format!(
            "a sweep takes one or two --param KEY=a:b:n axes, found {}",
            grid.len()
        )));
    }
    let keys = grid.iter().map(GridSpec::dim).collect();
    // probes: the first and the last point of the grid
    let probes = [
        grid.iter().map(|g| g.a).collect(),
        grid.iter().map(|g| g.b).collect(),
    ];
    let study = Study::new(scenario, base_overrides, keys, &probes, options.weights)?;
    let points = grid_points(grid);
    let evaluated = study.evaluate_all(&points, options.jobs, options.progress, "sweep")?;
    Ok(SweepRecord {
        scenario: scenario.to_path_buf(),
        base_overrides: base_overrides.to_vec(),
        grid: grid.to_vec(),
        weights: options.weights,
        points: evaluated,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_order_is_row_major() {
        let g = [
            GridSpec::parse("a=0:1:2").unwrap(),
            GridSpec::parse("b=10:30:3").unwrap(),
        ];
        let p = grid_points(&g);
        assert_eq!(p.len(), 6);
        let flat: Vec<(i64, i64)> = p.iter().map(|v| (v[0] as i64, v[1] as i64)).collect();
        assert_eq!(
            flat,
            vec![(0, 10), (0, 20), (0, 30), (1, 10), (1, 20), (1, 30)]
        );
    }
}
