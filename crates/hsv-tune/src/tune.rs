//! Fixed-budget search: N candidates sampled up front ([`crate::sample`]), evaluated in parallel,
//! scored by the one cost ([`crate::cost`]), kept in full in a [`TuneRecord`].
//!
//! There is deliberately no adaptive or local refinement: with every candidate fixed before the first
//! run, a study is reproducible from (scenario, `--set` overrides, box, method, N, seed) alone, its
//! result does not depend on the number of threads, and two controllers tuned with the same budget
//! and box are tuned equally hard.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::cost::CostWeights;
use crate::error::{Result, TuneError};
use crate::sample::{SearchMethod, candidates};
use crate::space::ParamSpec;
use crate::study::{Evaluation, Study, lookup, stderr_is_terminal};
use crate::write::{evaluations_csv, parent_dir, relative_path, write_atomic};

/// Everything of a search but the scenario and the box.
#[derive(Debug, Clone, PartialEq)]
pub struct TuneOptions {
    /// Number of candidates N (every one is evaluated).
    pub budget: usize,
    /// Seed of the candidate generator.
    pub seed: u64,
    /// How the candidates are placed.
    pub method: SearchMethod,
    /// Threads evaluating candidates (≥ 1; does not change the result).
    pub jobs: usize,
    /// The cost's constants.
    pub weights: CostWeights,
    /// Draw a progress bar on stderr.
    pub progress: bool,
}

impl Default for TuneOptions {
    /// Budget 64, LHS, seed 1, one thread, default weights, progress when stderr is a terminal.
    fn default() -> Self {
        TuneOptions {
            budget: 64,
            seed: 1,
            method: SearchMethod::LatinHypercube,
            jobs: 1,
            weights: CostWeights::default(),
            progress: stderr_is_terminal(),
        }
    }
}

/// The whole record of a search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TuneRecord {
    /// The scenario file.
    pub scenario: PathBuf,
    /// `--set` overrides every candidate ran with (before its own values).
    pub base_overrides: Vec<String>,
    /// The search box.
    pub space: Vec<ParamSpec>,
    /// The method.
    pub method: SearchMethod,
    /// N.
    pub budget: usize,
    /// The seed.
    pub seed: u64,
    /// The cost's constants.
    pub weights: CostWeights,
    /// Every candidate, in candidate order.
    pub candidates: Vec<Evaluation>,
    /// Index of the best (lowest cost; the first of equals) candidate.
    pub best: usize,
}

impl TuneRecord {
    /// The best candidate.
    pub fn best(&self) -> &Evaluation {
        &self.candidates[self.best]
    }

    /// The best candidate's values at their keys.
    pub fn best_values(&self) -> Vec<(String, f64)> {
        self.space
            .iter()
            .map(|p| p.key.clone())
            .zip(self.best().values.iter().copied())
            .collect()
    }

    /// Candidates from lowest to highest cost (ties in candidate order).
    pub fn ranked(&self) -> Vec<&Evaluation> {
        let mut r: Vec<&Evaluation> = self.candidates.iter().collect();
        r.sort_by(|a, b| {
            a.cost
                .total
                .total_cmp(&b.cost.total)
                .then(a.index.cmp(&b.index))
        });
        r
    }

    /// Number of candidates that ran to t-final.
    pub fn completed(&self) -> usize {
        self.candidates
            .iter()
            .filter(|e| e.outcome.completed())
            .count()
    }

    /// The record as CSV text: one row per candidate (index, one column per key, the cost and its
    /// terms, termination, metrics, reason).
    pub fn csv(&self) -> String {
        let keys: Vec<String> = self.space.iter().map(|p| p.key.clone()).collect();
        evaluations_csv(&keys, &self.candidates)
    }

    /// Writes [`TuneRecord::csv`] to `path` atomically.
    pub fn to_csv(&self, path: &Path) -> Result<()> {
        write_atomic(path, self.csv().as_bytes())
    }
}

/// Searches `space` with `budget` candidates on `scenario`, with default cost weights and a progress
/// bar when stderr is a terminal. See [`tune_with`].
pub fn tune(
    scenario: &Path,
    base_overrides: &[String],
    space: &[ParamSpec],
    budget: usize,
    seed: u64,
    method: SearchMethod,
    jobs: usize,
) -> Result<TuneRecord> {
    tune_with(
        scenario,
        base_overrides,
        space,
        &TuneOptions {
            budget,
            seed,
            method,
            jobs,
            ..TuneOptions::default()
        },
    )
}

/// Searches `space`: draws `budget` candidates, runs each on `scenario` with `base_overrides` then
/// its own values as `--set` overrides, on `jobs` threads, and scores each by the one cost.
///
/// Errors, before the first run, only when the study cannot start: an empty box, a zero budget, or
/// a scenario that is unusable whatever the candidate ([`TuneError::Scenario`]: unreadable, an
/// unknown key or kind, a wrong type, a missing key, or a value the fixed `base_overrides` make
/// invalid; checked at the box's corners and centre). Candidates that are rejected (out of a
/// validated range, beyond a stability bound) or diverge are recorded with the failure cost.
pub fn tune_with(
    scenario: &Path,
    base_overrides: &[String],
    space: &[ParamSpec],
    options: &TuneOptions,
) -> Result<TuneRecord> {
    if space.is_empty() {
        return Err(TuneError::Study(
            "the search box is empty: give at least one --param".into(),
        ));
    }
    if options.budget == 0 {
        return Err(TuneError::Study(
            "the budget must be at least 1 candidate".into(),
        ));
    }
    let keys = space.iter().map(|p| p.key.clone()).collect();
    // probes: the box's low corner, centre and high corner
    let probes: Vec<Vec<f64>> = [0.0, 0.5, 1.0]
        .iter()
        .map(|&u| space.iter().map(|p| p.at_unit(u)).collect())
        .collect();
    let study = Study::new(scenario, base_overrides, keys, &probes, options.weights)?;
    let points = candidates(space, options.method, options.budget, options.seed);
    let evaluated = study.evaluate_all(&points, options.jobs, options.progress, "tune")?;
    let best = evaluated
        .iter()
        .min_by(|a, b| {
            a.cost
                .total
                .total_cmp(&b.cost.total)
                .then(a.index.cmp(&b.index))
        })
        .map_or(0, |e| e.index);
    Ok(TuneRecord {
        scenario: scenario.to_path_buf(),
        base_overrides: base_overrides.to_vec(),
        space: space.to_vec(),
        method: options.method,
        budget: options.budget,
        seed: options.seed,
        weights: options.weights,
        candidates: evaluated,
        best,
    })
}

/// The files [`write_tuned_scenario`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TunedFiles {
    /// The tuned scenario.
    pub scenario: PathBuf,
    /// The whole search record (`<out>` with extension `.search.csv`).
    pub search_csv: PathBuf,
}

/// The search-record path beside a tuned scenario: `out` with extension `search.csv`.
pub fn search_csv_path(out: &Path) -> PathBuf {
    out.with_extension("search.csv")
}

/// Writes the tuned scenario: `original` with `best` set at their dotted keys, to `out`, and the whole
/// record to `out` with extension `.search.csv`.
///
/// - Values keep the type the original holds at the key (an integer stays an integer; everything
///   else is written as a float).
/// - The `vehicle` path is rewritten relative to `out`'s folder, so the file loads from where it is.
/// - `name` becomes `<name>-tuned` (when the original names itself), so `hsv sim` on the tuned file
///   does not write over the original's results.
/// - The `--set` overrides the search ran with are applied (before the tuned values), so the file
///   is the configuration that was evaluated; the header lists them too.
/// - A header comment records the method, budget, seed, overrides, search box, cost definition and
///   the best candidate's cost and metrics; the original's leading comments follow it.
///
/// Both files are written atomically; the tuned scenario is validated before it is put in place.
pub fn write_tuned_scenario(
    original: &Path,
    out: &Path,
    best: &[(String, f64)],
    record: &TuneRecord,
) -> Result<TunedFiles> {
    let text = std::fs::read_to_string(original).map_err(|e| TuneError::io(original, e))?;
    let toml_err = |path: &Path, message: String| TuneError::Toml {
        path: path.to_path_buf(),
        message,
    };
    let mut doc: toml::Table =
        toml::from_str(&text).map_err(|e| toml_err(original, e.message().trim().to_string()))?;
    let out_dir = parent_dir(out);
    std::fs::create_dir_all(&out_dir).map_err(|e| TuneError::io(&out_dir, e))?;

    if let Some(toml::Value::String(v)) = doc.get("vehicle") {
        let vehicle = parent_dir(original).join(v);
        let vehicle = vehicle
            .canonicalize()
            .map_err(|e| TuneError::io(&vehicle, e))?;
        let dir = out_dir
            .canonicalize()
            .map_err(|e| TuneError::io(&out_dir, e))?;
        let new =
            relative_path(&dir, &vehicle).unwrap_or_else(|| vehicle.to_string_lossy().into_owned());
        doc.insert("vehicle".into(), toml::Value::String(new));
    }
    if let Some(toml::Value::String(name)) = doc.get("name") {
        let tuned = format!("{name}-tuned");
        doc.insert("name".into(), toml::Value::String(tuned));
    }
    hsv_scenario::file::apply_overrides(&mut doc, &record.base_overrides)
        .map_err(|m| toml_err(out, m))?;
    for (key, x) in best {
        let value = match lookup(&doc, key) {
            Some(toml::Value::Integer(_)) => toml::Value::Integer(x.round() as i64),
            _ => toml::Value::Float(*x),
        };
        set(&mut doc, key, value).map_err(|m| toml_err(out, m))?;
    }
    let body = toml::to_string(&doc).map_err(|e| toml_err(out, e.to_string()))?;
    let contents = format!(
        "{}{}{body}",
        header(original, out, best, record),
        original_comments(&text)
    );

    // validate before putting it in place
    hsv_scenario::parse_scenario(&contents, out, &[])?;
    let search_csv = search_csv_path(out);
    record.to_csv(&search_csv)?;
    write_atomic(out, contents.as_bytes())?;
    Ok(TunedFiles {
        scenario: out.to_path_buf(),
        search_csv,
    })
}

fn set(doc: &mut toml::Table, key: &str, value: toml::Value) -> std::result::Result<(), String> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut table = doc;
    for p in &parts[..parts.len() - 1] {
        table = table
            .entry(p.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .ok_or_else(|| format!("cannot set `{key}`: `{p}` is not a table"))?;
    }
    table.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// The comment lines at the top of the original file, kept under the new header.
fn original_comments(text: &str) -> String {
    let lines: Vec<&str> = text
        .lines()
        .take_while(|l| l.trim_start().starts_with('#'))
        .collect();
    if lines.is_empty() {
        return String::new();
    }
    let mut s = String::from("#\n# The original file's header:\n");
    for l in lines {
        s.push_str(l);
        s.push('\n');
    }
    s.push('\n');
    s
}

fn header(original: &Path, out: &Path, best: &[(String, f64)], record: &TuneRecord) -> String {
    let b = record.best();
    let mut h = String::new();
    let mut line = |s: String| {
        h.push_str("# ");
        h.push_str(&s);
        h.push('\n');
    };
    line(format!(
        "Tuned by hsv tune (hsv-tune {}) from {}.",
        env!("CARGO_PKG_VERSION"),
        original.display()
    ));
    line(format!(
        "Search: method {}, budget {} candidates (fixed, all sampled up front), seed {}; {} of {} completed.",
        record.method,
        record.budget,
        record.seed,
        record.completed(),
        record.candidates.len()
    ));
    if record.base_overrides.is_empty() {
        line("Every candidate ran this file as it is apart from the tuned keys.".into());
    } else {
        line(format!(
            "Every candidate ran with --set {} (applied in this file).",
            record.base_overrides.join(" --set ")
        ));
    }
    line("Search box:".into());
    for p in &record.space {
        line(format!("  --param {p}"));
    }
    line(format!("Cost: {}", record.weights.describe()));
    line(format!(
        "Best: candidate {} with J = {:.6} (velocity {:.6}, altitude {:.6}, saturation {:.6}), {}: {}",
        b.index,
        b.cost.total,
        b.cost.velocity,
        b.cost.altitude,
        b.cost.saturation,
        b.outcome.termination,
        b.outcome.reason
    ));
    if let Some(m) = &b.outcome.metrics {
        line(format!(
            "  RMSE e_V = {:.6} ft/s, RMSE e_h = {:.6} ft, RMS s_h = {:.6} ft, max |e_V| = {:.6} ft/s, max |e_h| = {:.6} ft,",
            m.rmse_e_v_ft_s, m.rmse_e_h_ft, m.rms_s_h_ft, m.max_abs_e_v_ft_s, m.max_abs_e_h_ft
        ));
        line(format!(
            "  phi saturated {:.4} %, delta_e saturated {:.4} % of control steps.",
            100.0 * m.phi_saturated_fraction,
            100.0 * m.delta_e_saturated_fraction
        ));
    }
    line("Tuned values:".into());
    for (k, x) in best {
        line(format!("  {k} = {x}"));
    }
    let csv = search_csv_path(out);
    let csv_name = csv.file_name().map_or_else(
        || csv.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    line(format!(
        "Every candidate (one row each): {csv_name}, beside this file."
    ));
    h
}
