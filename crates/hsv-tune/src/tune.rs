//! Fixed-budget search: N candidates sampled up front ([`crate::sample`]), evaluated in parallel,
//! scored by the one cost ([`crate::cost`]), kept in full in a [`TuneRecord`].
//!
//! There is deliberately no adaptive or local refinement: with every candidate fixed before the first
//! run, a study is reproducible from (scenario, `--set` overrides, box, method, N, seed) alone, its
//! result does not depend on the number of threads, and two controllers tuned with the same budget
//! and box are tuned equally hard.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use serde::Serialize;

use crate::cost::CostWeights;
use crate::error::{Result, TuneError};
use crate::sample::{SearchMethod, search_for};
use crate::search::{Bar, ExecOptions, Observer, PRUNE_BATCH, Termination, execute};
use crate::space::{Dim, ParamSpec};
use crate::study::{Evaluation, Study, scale_bases, stderr_is_terminal};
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
    /// Position in `candidates` of the best (lowest cost; the first of equals; its candidate index
    /// too, except in an interrupted record, which may miss some).
    pub best: usize,
    /// With [`tune_widening`]: the earlier rounds, each widened into the next (empty otherwise).
    pub widenings: Vec<Widening>,
    /// With [`tune_widening`]: why the widening stopped (`None` otherwise).
    pub widen_stop: Option<String>,
    /// Why the search ended (budget spent, list done, interrupted).
    pub termination: Termination,
    /// Flight time simulated by this round's search \[s\] (re-flights of pruned candidates
    /// included).
    pub simulated_s: f64,
    /// Pruned candidates flown again whole because they could still be selected.
    pub reflown: usize,
}

/// How close to a box edge a value counts as on it: 2 % of the box, in the parameter's scale (ln for
/// a log parameter, the value otherwise).
pub const EDGE_FRACTION: f64 = 0.02;

/// Which end of a box dimension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Side {
    /// `lo`.
    Low,
    /// `hi`.
    High,
}

impl Side {
    /// `low` or `high`.
    pub fn label(self) -> &'static str {
        match self {
            Side::Low => "low",
            Side::High => "high",
        }
    }
}

/// A value within [`EDGE_FRACTION`] of an edge of its box dimension.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Edge {
    /// The dimension's key.
    pub key: String,
    /// Which edge.
    pub side: Side,
    /// The value.
    pub value: f64,
    /// The edge (`lo` or `hi`).
    pub bound: f64,
    /// Distance to the edge as a fraction of the box, in the parameter's scale \[-\].
    pub distance: f64,
    /// Whether the scale is ln (a log parameter).
    pub log: bool,
}

impl std::fmt::Display for Edge {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} = {} at the {} edge {} ({:.2} % of the box in {} scale)",
            self.key,
            self.value,
            self.side.label(),
            self.bound,
            100.0 * self.distance,
            if self.log { "log" } else { "linear" }
        )
    }
}

/// Every value of `values` within [`EDGE_FRACTION`] of an edge of its dimension of `space`.
pub fn edges(space: &[ParamSpec], values: &[f64]) -> Vec<Edge> {
    let mut out = Vec::new();
    for (p, &x) in space.iter().zip(values) {
        let u = p.to_unit(x);
        let (side, distance, bound) = if u <= 0.5 {
            (Side::Low, u, p.lo)
        } else {
            (Side::High, 1.0 - u, p.hi)
        };
        if distance.is_finite() && distance <= EDGE_FRACTION {
            out.push(Edge {
                key: p.key.clone(),
                side,
                value: x,
                bound,
                distance: distance.max(0.0),
                log: p.log,
            });
        }
    }
    out
}

/// One round of [`tune_widening`] that was widened into the next.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Widening {
    /// The round, from 1.
    pub round: usize,
    /// The round's box.
    pub space: Vec<ParamSpec>,
    /// Its best candidate's cost.
    pub best_cost: f64,
    /// Its best candidate's values.
    pub best_values: Vec<f64>,
    /// The best values on an edge (why it was widened).
    pub edges: Vec<Edge>,
    /// What changed, one line per edge (widened, or held at a physical limit and why).
    pub changes: Vec<String>,
    /// Every candidate of the round.
    pub candidates: Vec<Evaluation>,
    /// Flight time the round simulated \[s\] (re-flights of pruned candidates included).
    pub simulated_s: f64,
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

    /// The best candidate's values within [`EDGE_FRACTION`] of an edge of the box.
    pub fn edges(&self) -> Vec<Edge> {
        edges(&self.space, &self.best().values)
    }

    /// Flight time simulated by this search and its earlier widening rounds \[s\].
    pub fn simulated_total_s(&self) -> f64 {
        self.simulated_s + self.widenings.iter().map(|w| w.simulated_s).sum::<f64>()
    }

    /// Number of candidates whose flight was stopped by its bound ([`crate::PRUNED`]).
    pub fn pruned(&self) -> usize {
        self.candidates.iter().filter(|e| e.pruned()).count()
    }

    /// Number of completed candidates that missed a feasibility floor (0 without floors).
    pub fn infeasible(&self) -> usize {
        self.candidates.iter().filter(|e| e.cost.infeasible).count()
    }

    /// Number of candidates that ran to t-final.
    pub fn completed(&self) -> usize {
        self.candidates
            .iter()
            .filter(|e| e.outcome.completed())
            .count()
    }

    /// The record as CSV text: one row per candidate (index, one column per key, the cost and its
    /// terms, termination, metrics, the cost's name and definition, the candidate's values on an
    /// edge of the box (`on_edge`, `key:low;key:high`), reason).
    pub fn csv(&self) -> String {
        record_csv(&self.space, &self.candidates, &self.weights)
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

/// How a search runs beyond its [`TuneOptions`]: exact pruning and the stop flag.
#[derive(Debug, Clone)]
pub struct Control {
    /// Stop a candidate's flight once it cannot be among the `keep` best (exact pruning,
    /// [`crate::search`]; the selection is the same as without).
    pub prune: bool,
    /// How many of the lowest J must stay exact (1: the best; a study keeps its Pareto flights').
    pub keep: usize,
    /// Raised to stop: the candidates evaluated before it are kept in the record.
    pub stop: Arc<AtomicBool>,
    /// Judge every completed candidate against these floors ([`crate::feasibility`]): an
    /// infeasible one costs J + F_inf ([`crate::CostWeights::infeasible`]). `None`: no check.
    pub floors: Option<crate::feasibility::Floors>,
}

impl Default for Control {
    /// Pruning on, keep 1, a flag nobody raises.
    fn default() -> Self {
        Control {
            prune: true,
            keep: 1,
            stop: Arc::new(AtomicBool::new(false)),
            floors: None,
        }
    }
}

impl Control {
    /// No pruning (every candidate flown to its end), a flag nobody raises.
    pub fn unpruned() -> Self {
        Control {
            prune: false,
            ..Control::default()
        }
    }
}

/// Searches `space` with every candidate flown to its end ([`Control::unpruned`]: the record holds
/// every candidate's final J, as the library always gave it; `hsv tune` and the study prune, with
/// the same best). See [`tune_controlled`].
pub fn tune_with(
    scenario: &Path,
    base_overrides: &[String],
    space: &[ParamSpec],
    options: &TuneOptions,
) -> Result<TuneRecord> {
    tune_controlled(
        scenario,
        base_overrides,
        space,
        options,
        &Control::unpruned(),
    )
}

/// Searches `space`: `budget` candidates of `options.method` (drawn up front for random and LHS;
/// generation by generation for CMA-ES), each run on `scenario` with `base_overrides` then its
/// own values as `--set` overrides, on `jobs` threads, scored by the one cost, through the
/// executor ([`crate::search::execute`]) with `control`'s pruning and stop flag.
///
/// Errors, before the first run, only when the study cannot start: an empty box, a zero budget, or
/// a scenario that is unusable whatever the candidate ([`TuneError::Scenario`]: unreadable, an
/// unknown key or kind, a wrong type, a missing key, or a value the fixed `base_overrides` make
/// invalid; checked at the box's corners and centre). Candidates that are rejected (out of a
/// validated range, beyond a stability bound) or diverge are recorded with the failure cost.
/// Interrupted before any candidate finished: an error.
pub fn tune_controlled(
    scenario: &Path,
    base_overrides: &[String],
    space: &[ParamSpec],
    options: &TuneOptions,
    control: &Control,
) -> Result<TuneRecord> {
    let mut bar = Bar::new(options.budget, "tune", options.progress);
    tune_observed(scenario, base_overrides, space, options, control, &mut bar)
}

/// [`tune_controlled`] with `observer` in place of the progress bar: it sees every finished batch
/// of the executor (and may raise `control.stop`, say).
pub fn tune_observed(
    scenario: &Path,
    base_overrides: &[String],
    space: &[ParamSpec],
    options: &TuneOptions,
    control: &Control,
    observer: &mut dyn Observer,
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
    let keys = space.iter().map(ParamSpec::dim).collect();
    // probes: the box's low corner, centre and high corner
    let probes: Vec<Vec<f64>> = [0.0, 0.5, 1.0]
        .iter()
        .map(|&u| space.iter().map(|p| p.at_unit(u)).collect())
        .collect();
    let study = Study::new(scenario, base_overrides, keys, &probes, options.weights)?
        .with_floors(control.floors);
    let batch = if control.prune {
        PRUNE_BATCH
    } else {
        usize::MAX
    };
    let mut search = search_for(space, options.method, options.budget, options.seed, batch);
    let exec = execute(
        &study,
        search.as_mut(),
        ExecOptions {
            jobs: options.jobs,
            keep: if control.prune {
                control.keep.max(1)
            } else {
                0
            },
            budget: options.budget,
            stop: &control.stop,
        },
        observer,
    )?;
    if exec.evaluations.is_empty() {
        return Err(TuneError::Study(
            "interrupted before any candidate was evaluated".into(),
        ));
    }
    // a position in the record (an interrupted record may miss some indices)
    let best = exec
        .evaluations
        .iter()
        .enumerate()
        .min_by(|(_, a), (_, b)| {
            a.cost
                .total
                .total_cmp(&b.cost.total)
                .then(a.index.cmp(&b.index))
        })
        .map_or(0, |(i, _)| i);
    Ok(TuneRecord {
        scenario: scenario.to_path_buf(),
        base_overrides: base_overrides.to_vec(),
        space: space.to_vec(),
        method: options.method,
        budget: options.budget,
        seed: options.seed,
        weights: options.weights,
        candidates: exec.evaluations,
        best,
        widenings: Vec::new(),
        widen_stop: None,
        termination: exec.termination,
        simulated_s: exec.simulated_s,
        reflown: exec.reflown,
    })
}

/// The CSV of one search's candidates in `space` (see [`TuneRecord::csv`]).
fn record_csv(space: &[ParamSpec], candidates: &[Evaluation], weights: &CostWeights) -> String {
    let keys: Vec<String> = space.iter().map(|p| p.key.clone()).collect();
    let on_edge = |e: &Evaluation| {
        edges(space, &e.values)
            .iter()
            .map(|x| format!("{}:{}", x.key, x.side.label()))
            .collect::<Vec<_>>()
            .join(";")
    };
    evaluations_csv(&keys, candidates, weights, Some(&on_edge))
}

/// The default maximum number of widenings of [`tune_widening`] (`hsv tune --widen`).
pub const MAX_WIDENINGS: usize = 4;

/// [`tune_with`], then, while the best candidate completed and has values within [`EDGE_FRACTION`]
/// of an edge, widens those edges and searches again with the same budget, method and seed, at most
/// `max_widenings` times. Returns the last round's record, with the earlier rounds in
/// [`TuneRecord::widenings`] and the reason it stopped in [`TuneRecord::widen_stop`].
///
/// An edge is moved by the box's span in the parameter's scale: `lo/(hi/lo)` or `hi·(hi/lo)` for a
/// log parameter, `lo − (hi − lo)` or `hi + (hi − lo)` otherwise. A **physical limit** is where the
/// scenario validation rejects the value (the best candidate with only that key moved): the new edge
/// is then the furthest valid value toward the proposed one (bisection), and an edge that cannot move
/// by more than [`EDGE_FRACTION`] of the box is held. The widening stops when no best value sits on an
/// edge, when every edge value is held at a physical limit, when no candidate completed, or after
/// `max_widenings` widenings.
pub fn tune_widening(
    scenario: &Path,
    base_overrides: &[String],
    space: &[ParamSpec],
    options: &TuneOptions,
    max_widenings: usize,
) -> Result<TuneRecord> {
    tune_widening_controlled(
        scenario,
        base_overrides,
        space,
        options,
        max_widenings,
        &Control::unpruned(),
    )
}

/// [`tune_widening`] with `control`'s pruning and stop flag (an interrupted round ends the
/// widening: its record is the result).
pub fn tune_widening_controlled(
    scenario: &Path,
    base_overrides: &[String],
    space: &[ParamSpec],
    options: &TuneOptions,
    max_widenings: usize,
    control: &Control,
) -> Result<TuneRecord> {
    let mut space = space.to_vec();
    let mut history: Vec<Widening> = Vec::new();
    loop {
        let mut record = tune_controlled(scenario, base_overrides, &space, options, control)?;
        let found = record.edges();
        let listed = || {
            found
                .iter()
                .map(|e| format!("{} ({})", e.key, e.side.label()))
                .collect::<Vec<_>>()
                .join(", ")
        };
        let mut stop = if record.termination == Termination::Interrupted {
            Some("interrupted: this round's candidates so far are the result".to_string())
        } else if !record.best().outcome.completed() {
            Some("no candidate completed the run: no best value to widen toward".to_string())
        } else if found.is_empty() {
            Some(format!(
                "no best value within {} % of a box edge after {} widening(s)",
                100.0 * EDGE_FRACTION,
                history.len()
            ))
        } else if history.len() >= max_widenings {
            Some(format!(
                "the maximum of {max_widenings} widening(s) was reached; still on an edge: {}",
                listed()
            ))
        } else {
            None
        };
        let mut next = Vec::new();
        let mut changes = Vec::new();
        if stop.is_none() {
            let keys = space.iter().map(ParamSpec::dim).collect();
            let study = Study::new(scenario, base_overrides, keys, &[], options.weights)?;
            let (widened, lines, moved) = widen(&study, &space, &record.best().values, &found);
            if moved == 0 {
                stop = Some(format!(
                    "physical limit: every edge value is held by the scenario validation: {}",
                    lines.join("; ")
                ));
            }
            next = widened;
            changes = lines;
        }
        if let Some(reason) = stop {
            record.widenings = history;
            record.widen_stop = Some(reason);
            return Ok(record);
        }
        history.push(Widening {
            round: history.len() + 1,
            space: space.clone(),
            best_cost: record.best().cost.total,
            best_values: record.best().values.clone(),
            edges: found,
            changes,
            candidates: record.candidates,
            simulated_s: record.simulated_s,
        });
        space = next;
    }
}

/// The box with the edges of `found` moved (see [`tune_widening`]), one line per edge, and how many
/// edges moved.
fn widen(
    study: &Study,
    space: &[ParamSpec],
    best: &[f64],
    found: &[Edge],
) -> (Vec<ParamSpec>, Vec<String>, usize) {
    let mut out = space.to_vec();
    let mut lines = Vec::new();
    let mut moved = 0;
    for e in found {
        let Some(i) = space.iter().position(|p| p.key == e.key) else {
            continue;
        };
        let p = &space[i];
        // work in the parameter's scale: s = ln x for a log parameter
        let (to, from): (Scale, Scale) = if p.log {
            (f64::ln, f64::exp)
        } else {
            (|x| x, |x| x)
        };
        let span = to(p.hi) - to(p.lo);
        let (edge, target) = match e.side {
            Side::Low => (to(p.lo), to(p.lo) - span),
            Side::High => (to(p.hi), to(p.hi) + span),
        };
        let rejection = |s: f64| {
            let mut values = best.to_vec();
            values[i] = from(s);
            study.rejection(&values)
        };
        let (reached, why) = match rejection(target) {
            None => (target, None),
            Some(why) => {
                // the furthest valid value between the edge and the target
                let (mut good, mut bad) = (edge, target);
                for _ in 0..48 {
                    let mid = 0.5 * (good + bad);
                    if rejection(mid).is_none() {
                        good = mid;
                    } else {
                        bad = mid;
                    }
                }
                (good, Some(why))
            }
        };
        let side = e.side.label();
        if (reached - edge).abs() <= EDGE_FRACTION * span {
            lines.push(format!(
                "{}: {side} edge {} held (physical limit: {})",
                p.key,
                p_bound(p, e.side),
                why.as_deref().unwrap_or("no valid value beyond it")
            ));
            continue;
        }
        let value = from(reached);
        match e.side {
            Side::Low => out[i].lo = value,
            Side::High => out[i].hi = value,
        }
        moved += 1;
        lines.push(match why {
            None => format!(
                "{}: {side} edge {} -> {value} (by the box span, {} scale)",
                p.key,
                p_bound(p, e.side),
                if p.log { "log" } else { "linear" }
            ),
            Some(why) => format!(
                "{}: {side} edge {} -> {value} (limited by the scenario validation: {why})",
                p.key,
                p_bound(p, e.side)
            ),
        });
    }
    (out, lines, moved)
}

/// A map into or out of a parameter's scale.
type Scale = fn(f64) -> f64;

fn p_bound(p: &ParamSpec, side: Side) -> f64 {
    match side {
        Side::Low => p.lo,
        Side::High => p.hi,
    }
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

/// The record's best as the `--set` overrides its flight had beyond the record's base
/// overrides: one per scenario key of the box, a `:scale` group's factor times the scenario's
/// value there, an integer key rounded — what the search flew (`scenario` is the searched one).
pub fn best_overrides(scenario: &Path, record: &TuneRecord) -> Result<Vec<String>> {
    let dims = record.space.iter().map(ParamSpec::dim).collect();
    let study = Study::new(scenario, &record.base_overrides, dims, &[], record.weights)?;
    Ok(study
        .overrides(&record.best().values)
        .split_off(record.base_overrides.len()))
}

/// Writes the tuned scenario: `original` with `best` set at their dotted keys, to `out`, and the whole
/// record to `out` with extension `.search.csv`.
///
/// - A dimension declared `:int` is written as an integer, every other as a float (whatever the
///   original holds at the key).
/// - The `vehicle` path is rewritten relative to `out`'s folder, so the file loads from where it is.
/// - `name` becomes `<name>-tuned` (when the original names itself), so `hsv sim` on the tuned file
///   does not write over the original's results.
/// - The `--set` overrides the search ran with are applied (before the tuned values), so the file
///   is the configuration that was evaluated; the header lists them too.
/// - A header comment records the method, budget, seed, overrides, search box, the cost's name and
///   definition with its weights, the best candidate's cost terms and metrics, its values on a box
///   edge ([`edge_report`]) and, after [`tune_widening`], every widening and why it stopped; the
///   original's leading comments follow it.
/// - After [`tune_widening`] the earlier rounds' records are written beside it too
///   ([`round_csv_path`]).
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
    let assigned = assignments(&doc, best, &record.space).map_err(|m| toml_err(out, m))?;
    let integers: Vec<String> = record
        .space
        .iter()
        .filter(|p| p.int)
        .flat_map(|p| p.dim().targets)
        .collect();
    for (key, x) in &assigned {
        let value = if integers.contains(key) {
            toml::Value::Integer(x.round() as i64)
        } else {
            toml::Value::Float(*x)
        };
        set(&mut doc, key, value).map_err(|m| toml_err(out, m))?;
    }
    let body = toml::to_string(&doc).map_err(|e| toml_err(out, e.to_string()))?;
    let contents = format!(
        "{}{}{body}",
        header(original, out, best, &assigned, record),
        original_comments(&text)
    );

    // validate before putting it in place
    hsv_scenario::parse_scenario(&contents, out, &[])?;
    let search_csv = search_csv_path(out);
    record.to_csv(&search_csv)?;
    write_round_records(out, record)?;
    write_atomic(out, contents.as_bytes())?;
    Ok(TunedFiles {
        scenario: out.to_path_buf(),
        search_csv,
    })
}

/// The lines that report the best candidate's edges and, after [`tune_widening`], each widening and
/// why it stopped (printed by `hsv tune` and written in the tuned scenario's header).
pub fn edge_report(record: &TuneRecord) -> Vec<String> {
    let mut out = Vec::new();
    let found = record.edges();
    if found.is_empty() {
        out.push(format!(
            "Edges: no best value within {} % of a box edge (in its scale).",
            100.0 * EDGE_FRACTION
        ));
    } else {
        out.push(format!(
            "Edges: {} best value(s) within {} % of a box edge (in its scale):",
            found.len(),
            100.0 * EDGE_FRACTION
        ));
        for e in &found {
            out.push(format!("  {e}"));
        }
    }
    if let Some(stop) = &record.widen_stop {
        out.push(format!(
            "Widening (--widen): {} widening(s), {} round(s) of {} candidates, seed {} each:",
            record.widenings.len(),
            record.widenings.len() + 1,
            record.budget,
            record.seed
        ));
        for w in &record.widenings {
            let edges: Vec<String> = w
                .edges
                .iter()
                .map(|e| format!("{} ({})", e.key, e.side.label()))
                .collect();
            out.push(format!(
                "  round {}: best J = {:.6} on the edge of {}; box {}",
                w.round,
                w.best_cost,
                edges.join(", "),
                w.space
                    .iter()
                    .map(|p| p.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            ));
            for c in &w.changes {
                out.push(format!("    {c}"));
            }
        }
        out.push(format!(
            "  round {} (this result): best J = {:.6}; box {}",
            record.widenings.len() + 1,
            record.best().cost.total,
            record
                .space
                .iter()
                .map(|p| p.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        ));
        out.push(format!("  stopped: {stop}"));
    }
    out
}

/// The search-record path of an earlier widening round beside a tuned scenario:
/// `out` with extension `round<K>.search.csv`.
pub fn round_csv_path(out: &Path, round: usize) -> PathBuf {
    out.with_extension(format!("round{round}.search.csv"))
}

/// Writes the search record of every earlier widening round of `record` ([`round_csv_path`]);
/// returns their paths.
pub fn write_round_records(out: &Path, record: &TuneRecord) -> Result<Vec<PathBuf>> {
    let mut paths = Vec::new();
    for w in &record.widenings {
        let path = round_csv_path(out, w.round);
        write_atomic(
            &path,
            record_csv(&w.space, &w.candidates, &record.weights).as_bytes(),
        )?;
        paths.push(path);
    }
    Ok(paths)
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

/// The scenario keys and values of the dimensions' values `best` (a brace group expanded; a
/// `:scale` dimension times the number at each key of `doc`), in order.
pub fn assignments(
    doc: &toml::Table,
    best: &[(String, f64)],
    space: &[ParamSpec],
) -> std::result::Result<Vec<(String, f64)>, String> {
    let mut out = Vec::new();
    for (key, x) in best {
        let dim = space
            .iter()
            .find(|p| &p.key == key)
            .map_or_else(|| Dim::new(key, false), ParamSpec::dim);
        let bases = scale_bases(doc, &dim)?;
        for (t, base) in dim.targets.iter().zip(bases) {
            out.push((t.clone(), if dim.scale { base * x } else { *x }));
        }
    }
    Ok(out)
}

/// The header's lines on the best candidate: its J and terms, how it ended, and its metrics.
fn best_lines(b: &Evaluation) -> Vec<String> {
    let mut lines = vec![format!(
        "Best: candidate {} with J = {:.6} (velocity {:.6}, altitude {:.6}, saturation {:.6}, delta_e rate {:.6}, phi rate {:.6}), {}: {}",
        b.index,
        b.cost.total,
        b.cost.velocity,
        b.cost.altitude,
        b.cost.saturation,
        b.cost.delta_e_rate,
        b.cost.phi_rate,
        b.outcome.termination,
        b.outcome.reason
    )];
    if let Some(m) = &b.outcome.metrics {
        lines.push(format!(
            "  RMSE e_V = {:.6} ft/s, RMSE e_h = {:.6} ft, RMS s_h = {:.6} ft, max |e_V| = {:.6} ft/s, max |e_h| = {:.6} ft,",
            m.rmse_e_v_ft_s, m.rmse_e_h_ft, m.rms_s_h_ft, m.max_abs_e_v_ft_s, m.max_abs_e_h_ft
        ));
        lines.push(format!(
            "  phi saturated {:.4} %, delta_e saturated {:.4} % of control steps.",
            100.0 * m.phi_saturated_fraction,
            100.0 * m.delta_e_saturated_fraction
        ));
        lines.push(format!(
            "  RMS delta_e rate = {:.6} deg/s, RMS phi rate = {:.6} 1/s.",
            m.rms_delta_e_rate_deg_s, m.rms_phi_rate_per_s
        ));
    }
    lines
}

/// The header's lines naming the search records beside the tuned file `out`.
fn record_lines(out: &Path, record: &TuneRecord) -> Vec<String> {
    let csv = search_csv_path(out);
    let csv_name = csv.file_name().map_or_else(
        || csv.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );
    let mut lines = vec![format!(
        "Every candidate (one row each): {csv_name}, beside this file."
    )];
    if !record.widenings.is_empty() {
        let first = round_csv_path(out, 1);
        let name = first.file_name().map_or_else(
            || first.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        lines.push(format!(
            "Earlier widening rounds: {} (K = 1..{}), beside this file.",
            name.replace("round1.", "roundK."),
            record.widenings.len()
        ));
    }
    lines
}

fn header(
    original: &Path,
    out: &Path,
    best: &[(String, f64)],
    assigned: &[(String, f64)],
    record: &TuneRecord,
) -> String {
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
    let placement = match record.method {
        SearchMethod::Cmaes => "generation by generation",
        SearchMethod::Random | SearchMethod::LatinHypercube => "fixed, all sampled up front",
    };
    line(format!(
        "Search: method {}, budget {} candidates ({placement}), seed {}; {} of {} completed, {} pruned (exact pruning: stopped once they could not be the best).",
        record.method,
        record.budget,
        record.seed,
        record.completed(),
        record.candidates.len(),
        record.pruned()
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
    for l in best_lines(b) {
        line(l);
    }
    for l in edge_report(record) {
        line(l);
    }
    line("Tuned values:".into());
    for (k, x) in best {
        line(format!("  {k} = {x}"));
    }
    if assigned.len() != best.len() || assigned.iter().zip(best).any(|(a, b)| a.0 != b.0) {
        line(
            "Written at the scenario keys (brace groups expanded, :scale factors applied):".into(),
        );
        for (k, x) in assigned {
            line(format!("  {k} = {x}"));
        }
    }
    for l in record_lines(out, record) {
        line(l);
    }
    h
}
