//! Campaign outputs: `flights.csv` (one row per flown flight, in index order) and `summary.json`
//! (quantiles, success rate, worst and failed flights with their re-run commands), both written
//! atomically (temporary file + rename, `hsv_scenario::output::write_atomic`), the summary last.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hsv_scenario::output::write_atomic;
use serde::{Deserialize, Serialize};

use crate::error::CampaignError;
use crate::flight::{FlightRow, METRIC_COLUMNS, Outcome};
use crate::spec::Campaign;

/// The CSV header of a campaign: index, seed, sampled values, termination, t_end_s, metrics, reason.
pub fn columns(c: &Campaign) -> Vec<String> {
    let mut h = vec!["index".to_string(), "seed".to_string()];
    h.extend(c.parameters.iter().map(|p| p.column.clone()));
    h.push("termination".into());
    h.push("t_end_s".into());
    h.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
    h.push("reason".into());
    h
}

/// p5, p50, p95 and max of one figure over the successful flights.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Quantiles {
    /// 5th percentile.
    pub p5: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// The p-quantile (0 ≤ p ≤ 1) of sorted values, linear between order statistics (Hyndman–Fan
/// type 7, numpy's default); NaN when empty.
pub use hsv_math::quantile_sorted as quantile;

/// A flight singled out in the summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlightRef {
    /// Index.
    pub index: usize,
    /// Seed.
    pub seed: u64,
    /// Termination kind.
    pub termination: String,
    /// Why it ended.
    pub reason: String,
    /// RMSE of e_h \[ft\].
    pub rmse_e_h_ft: f64,
    /// Runs it alone.
    pub command: String,
}

/// `summary.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CampaignSummary {
    /// Format version of this file.
    pub format_version: u32,
    /// Campaign name.
    pub campaign: String,
    /// Campaign file.
    pub campaign_file: String,
    /// Base scenario file.
    pub scenario_file: String,
    /// Command-line `--set` overrides (after the file's `set`).
    pub extra_overrides: Vec<String>,
    /// Fingerprint of the campaign file, the scenario and the overrides.
    pub fingerprint: String,
    /// Campaign seed.
    pub seed: u64,
    /// Flights in the whole campaign.
    pub runs: usize,
    /// `i/N` for a shard, `null` for a whole (or merged) campaign.
    pub shard: Option<String>,
    /// Flights this run was to fly.
    pub flights_planned: usize,
    /// Flights flown (rows in flights.csv).
    pub flights_done: usize,
    /// Stopped by Ctrl-C before every planned flight ran.
    pub interrupted: bool,
    /// Every flight of the whole campaign is present.
    pub complete: bool,
    /// Successful flights: completed, no envelope exit, no non-finite value.
    pub successes: usize,
    /// successes / flights_done.
    pub success_rate: f64,
    /// Quantiles of each metric column over the successful flights.
    pub quantiles: BTreeMap<String, Quantiles>,
    /// The 5 successful flights with the largest RMSE of e_h.
    pub worst: Vec<FlightRef>,
    /// Every unsuccessful flight.
    pub failed: Vec<FlightRef>,
    /// Worker threads (`null` after a merge).
    pub jobs: Option<usize>,
    /// Wall-clock time of the flights \[s\] (`null` after a merge).
    pub wall_time_s: Option<f64>,
}

/// What a run (or a merge) knows besides its rows.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Campaign seed.
    pub seed: u64,
    /// Flights in the whole campaign.
    pub runs: usize,
    /// `i/N`, when sharded.
    pub shard: Option<String>,
    /// Flights planned.
    pub planned: usize,
    /// Interrupted by Ctrl-C.
    pub interrupted: bool,
    /// Threads.
    pub jobs: Option<usize>,
    /// Wall time \[s\].
    pub wall_time_s: Option<f64>,
}

impl CampaignSummary {
    /// The summary of `rows` (in index order).
    pub fn new(c: &Campaign, info: &RunInfo, rows: &[FlightRow]) -> Self {
        let ok: Vec<&FlightRow> = rows.iter().filter(|r| r.outcome.success()).collect();
        let mut quantiles = BTreeMap::new();
        for (i, name) in METRIC_COLUMNS.iter().enumerate() {
            let mut v: Vec<f64> = ok
                .iter()
                .map(|r| r.outcome.metrics[i])
                .filter(|x| x.is_finite())
                .collect();
            v.sort_by(f64::total_cmp);
            quantiles.insert(
                name.to_string(),
                Quantiles {
                    p5: quantile(&v, 0.05),
                    p50: quantile(&v, 0.5),
                    p95: quantile(&v, 0.95),
                    max: v.last().copied().unwrap_or(f64::NAN),
                },
            );
        }
        let reference = |r: &FlightRow| FlightRef {
            index: r.index,
            seed: r.seed,
            termination: r.outcome.termination.clone(),
            reason: r.outcome.reason.clone(),
            rmse_e_h_ft: r.outcome.metrics[1],
            command: c.rerun_command(&c.flight(info.seed, r.index)),
        };
        let mut worst = ok.clone();
        worst.sort_by(|a, b| {
            b.outcome.metrics[1]
                .total_cmp(&a.outcome.metrics[1])
                .then(a.index.cmp(&b.index))
        });
        let worst = worst.into_iter().take(5).map(&reference).collect();
        let failed = rows
            .iter()
            .filter(|r| !r.outcome.success())
            .map(reference)
            .collect();
        let indices: std::collections::BTreeSet<usize> = rows.iter().map(|r| r.index).collect();
        CampaignSummary {
            format_version: 1,
            campaign: c.name.clone(),
            campaign_file: c.path.display().to_string(),
            scenario_file: c.scenario_path.display().to_string(),
            extra_overrides: c.extra_overrides.clone(),
            fingerprint: c.fingerprint.clone(),
            seed: info.seed,
            runs: info.runs,
            shard: info.shard.clone(),
            flights_planned: info.planned,
            flights_done: rows.len(),
            interrupted: info.interrupted,
            complete: indices.len() == info.runs && (0..info.runs).all(|i| indices.contains(&i)),
            successes: ok.len(),
            success_rate: if rows.is_empty() {
                f64::NAN
            } else {
                ok.len() as f64 / rows.len() as f64
            },
            quantiles,
            worst,
            failed,
            jobs: info.jobs,
            wall_time_s: info.wall_time_s,
        }
    }
}

fn number(x: f64) -> String {
    // shortest round-trip form: reading a row back gives the same f64
    format!("{x}")
}

/// Writes `flights.csv` then `summary.json` into `dir` (created if needed).
pub fn write_outputs(
    dir: &Path,
    c: &Campaign,
    info: &RunInfo,
    rows: &[FlightRow],
) -> Result<(PathBuf, PathBuf, CampaignSummary), CampaignError> {
    std::fs::create_dir_all(dir).map_err(|e| CampaignError::io(dir, e))?;
    let csv_path = dir.join("flights.csv");
    let summary_path = dir.join("summary.json");
    let header = columns(c);
    write_atomic(&csv_path, |w| {
        let mut cw = csv::Writer::from_writer(w);
        cw.write_record(&header).map_err(std::io::Error::other)?;
        for r in rows {
            let mut rec = vec![r.index.to_string(), r.seed.to_string()];
            rec.extend(r.values.iter().map(|v| number(*v)));
            rec.push(r.outcome.termination.clone());
            rec.push(number(r.outcome.t_end_s));
            rec.extend(r.outcome.metrics.iter().map(|v| number(*v)));
            rec.push(r.outcome.reason.clone());
            cw.write_record(&rec).map_err(std::io::Error::other)?;
        }
        cw.flush()
    })
    .map_err(|e| CampaignError::io(&csv_path, e))?;
    let summary = CampaignSummary::new(c, info, rows);
    write_atomic(&summary_path, |w| {
        serde_json::to_writer_pretty(&mut *w, &summary).map_err(std::io::Error::other)?;
        std::io::Write::write_all(w, b"\n")
    })
    .map_err(|e| CampaignError::io(&summary_path, e))?;
    Ok((csv_path, summary_path, summary))
}

/// Reads `flights.csv` of a campaign whose header is `header`.
pub fn read_rows(path: &Path, header: &[String]) -> Result<Vec<FlightRow>, CampaignError> {
    let bad = |message: String| CampaignError::Merge {
        path: path.to_path_buf(),
        message,
    };
    let mut rd = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let found: Vec<String> = rd
        .headers()
        .map_err(|e| bad(e.to_string()))?
        .iter()
        .map(str::to_string)
        .collect();
    if found != header {
        return Err(bad(format!(
            "columns {found:?} differ from the campaign's {header:?}"
        )));
    }
    let n_values = header.len() - 4 - METRIC_COLUMNS.len() - 1;
    let mut rows = Vec::new();
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let f = |i: usize| -> Result<f64, CampaignError> {
            rec[i].parse::<f64>().map_err(|_| {
                bad(format!(
                    "row {}: column {} = `{}` is not a number",
                    line + 2,
                    header[i],
                    &rec[i]
                ))
            })
        };
        let int = |i: usize| -> Result<u64, CampaignError> {
            rec[i].parse::<u64>().map_err(|_| {
                bad(format!(
                    "row {}: column {} = `{}` is not an integer",
                    line + 2,
                    header[i],
                    &rec[i]
                ))
            })
        };
        let values = (0..n_values).map(|k| f(2 + k)).collect::<Result<_, _>>()?;
        let m0 = 2 + n_values + 2;
        let mut metrics = [0.0; 7];
        for (k, m) in metrics.iter_mut().enumerate() {
            *m = f(m0 + k)?;
        }
        rows.push(FlightRow {
            index: int(0)? as usize,
            seed: int(1)?,
            values,
            outcome: Outcome {
                termination: rec[2 + n_values].to_string(),
                t_end_s: f(2 + n_values + 1)?,
                metrics,
                reason: rec[m0 + 7].to_string(),
            },
        });
    }
    Ok(rows)
}

/// The part of a `summary.json` a merge needs (the rest is recomputed from the rows; quantiles
/// may be `null`, which serde_json writes for NaN).
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct SummaryMeta {
    /// Format version.
    pub format_version: u32,
    /// Campaign name.
    pub campaign: String,
    /// Campaign file.
    pub campaign_file: String,
    /// Command-line overrides.
    pub extra_overrides: Vec<String>,
    /// Fingerprint.
    pub fingerprint: String,
    /// Campaign seed.
    pub seed: u64,
    /// Flights in the whole campaign.
    pub runs: usize,
    /// `i/N` or null.
    pub shard: Option<String>,
    /// Stopped by Ctrl-C.
    pub interrupted: bool,
}

/// Reads the merge-relevant part of a `summary.json`.
pub fn read_summary(path: &Path) -> Result<SummaryMeta, CampaignError> {
    let text = std::fs::read_to_string(path).map_err(|e| CampaignError::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| CampaignError::Merge {
        path: path.to_path_buf(),
        message: format!("not a campaign summary: {e}"),
    })
}

/// RMSE e_V \[ft/s\] and RMSE e_h \[ft\] of the successful flights of a `flights.csv` (columns found by
/// name, so any campaign's file reads): the samples of the campaign figures.
pub fn read_success_rmse(path: &Path) -> Result<(Vec<f64>, Vec<f64>), CampaignError> {
    let bad = |message: String| CampaignError::Merge {
        path: path.to_path_buf(),
        message,
    };
    let mut rd = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let header = rd.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(format!("no column `{name}`")))
    };
    let (it, iv, ih) = (
        col("termination")?,
        col("rmse_e_v_ft_s")?,
        col("rmse_e_h_ft")?,
    );
    let (mut ev, mut eh) = (Vec::new(), Vec::new());
    for (line, rec) in rd.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |i: usize| {
            rec[i]
                .parse::<f64>()
                .map_err(|_| bad(format!("row {}: `{}` is not a number", line + 2, &rec[i])))
        };
        let (v, h) = (num(iv)?, num(ih)?);
        if &rec[it] == "completed" && v.is_finite() && h.is_finite() {
            ev.push(v);
            eh.push(h);
        }
    }
    Ok((ev, eh))
}
