//! The tuning procedure of `docs/tuning.md` §10 as one reproducible study (`hsv tune-study
//! MANIFEST`): every method tuned by the same searches, from several seeds, and every seed's result
//! flown on every case, so that a ranking can be stated with its spread.
//!
//! A manifest (`scenarios/tuning.toml`) names
//! - the **cases** (id, scenario): the plant, references and perturbations;
//! - the **methods**: the case a method is tuned on (`tuned-on`), where its control tables come
//!   from (`control`: a scenario whose `[controller]` and `[observer]` tables replace the case's;
//!   the case's own when absent), `--set` overrides, the search box (`params`, the `hsv tune
//!   --param` syntax, brace groups and `:scale` included), and optionally `on-seeds-of`: another
//!   method whose seed-k best each of its seed-k runs has set under its own box (the observers on
//!   the SMPC's seeds);
//! - the procedure: `seeds`, `budget`, `method` (lhs), `cost` (smooth), `widen`, `max-widenings`,
//!   `pareto`.
//!
//! Per method:
//! 1. **Box.** With `widen = true` the first seed's search is [`tune_widening`](crate::tune::tune_widening): its edges move out
//!    until no best value sits on one, a physical limit holds them, or `max-widenings` is reached.
//!    Its last box is the method's box.
//! 2. **Seeds.** Every further seed is one [`tune_with`](crate::tune::tune_with) search of `budget` candidates in that box
//!    (the first seed's last round is its search in that box, so it is not repeated).
//! 3. **Flights.** Each seed's best candidate is flown on every case (its control tables put into
//!    the case's scenario: [`compose`]); on the case it was tuned on its search run is that flight.
//!    With `pareto = true` every candidate that completed its search run is flown on the other cases
//!    too, for the tracking-against-smoothness figures.
//!
//! Everything is a fixed function of the manifest, the scenarios and the code: the candidates are
//! drawn before any run and the result does not depend on the number of threads.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::cost::{CostKind, MetricsSummary};
use crate::error::{Result, TuneError};
use crate::feasibility::Floors;
use crate::sample::SearchMethod;
use crate::space::ParamSpec;
use crate::study::{Evaluation, Study};
use crate::tune::{
    Control, TuneOptions, TuneRecord, tune_controlled, tune_widening_controlled,
    write_tuned_scenario,
};
use crate::write::write_atomic;

/// The tables of a scenario that say how it is controlled; [`compose`] moves these.
pub const CONTROL_TABLES: [&str; 2] = ["controller", "observer"];

/// A case of a manifest.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct CaseEntry {
    /// Short id (`case1`).
    pub id: String,
    /// Title for tables.
    pub title: String,
    /// The case's scenario (relative to the manifest).
    pub scenario: PathBuf,
    /// `--set` overrides that make the case of the scenario (e.g. actuators, a control period,
    /// noise: a variant of a case without a file of its own), applied before the method's.
    #[serde(default)]
    pub set: Vec<String>,
}

/// A method of a manifest.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct MethodEntry {
    /// Short id (`tsmc-sign`), also the output folder's name.
    pub id: String,
    /// Label for tables and legends.
    pub label: String,
    /// The case it is tuned on (an id of `cases`).
    pub tuned_on: String,
    /// A scenario whose control tables replace the case's (relative to the manifest).
    #[serde(default)]
    pub control: Option<PathBuf>,
    /// `--set` overrides every run of the method gets (after the control tables).
    #[serde(default)]
    pub set: Vec<String>,
    /// The search box, `hsv tune --param` syntax.
    pub params: Vec<String>,
    /// Which figure the method is drawn in (methods of one group share a Pareto figure).
    #[serde(default = "default_group")]
    pub group: String,
    /// The id of a method earlier in the manifest, with the same control tables, on whose seeds
    /// this one sits: its seed-k search (and every flight of it) has that method's seed-k best
    /// set before its own `set` and box. The observers on the SMPC use it, so that each observer
    /// seed carries the SMPC's tuning luck as well as its own (none: the scenario's values).
    #[serde(default)]
    pub on_seeds_of: Option<String>,
}

fn default_group() -> String {
    "controllers".into()
}

/// A tuning-study manifest (module docs).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Manifest {
    /// One search per seed and method.
    pub seeds: Vec<u64>,
    /// Candidates per search.
    pub budget: usize,
    /// `lhs`, `random` or `cmaes`.
    #[serde(default = "default_method")]
    pub method: String,
    /// Exact pruning of the searches (default true): a candidate's flight stops once it cannot
    /// be among the kept (the best and the `pareto-per-seed` lowest J; no pruning with
    /// `pareto-per-seed = 0`, which keeps every completed candidate).
    #[serde(default = "yes")]
    pub prune: bool,
    /// `smooth` or `tracking`.
    #[serde(default = "default_cost")]
    pub cost: String,
    /// Widen the first seed's box until no best value sits on an edge.
    #[serde(default = "yes")]
    pub widen: bool,
    /// At most this many widenings.
    #[serde(default = "default_widenings")]
    pub max_widenings: usize,
    /// Fly completed candidates on the other cases too (the Pareto figures).
    #[serde(default)]
    pub pareto: bool,
    /// Per seed, the Pareto data keeps at most this many completed candidates, lowest J on the
    /// tuning case first (0: all of them): the tuning case's cloud, and with `pareto` the
    /// candidates flown on the other cases. The searches prune above the kept set (0: no pruning).
    #[serde(default)]
    pub pareto_per_seed: usize,
    /// Judge every completed candidate of the searches against the floors of
    /// [`crate::feasibility`] (no limit cycle, delay margin ≥ 2 control periods, disk margin
    /// α ≥ 2/3 at each input): an infeasible candidate costs J + F_inf, ranks after every feasible
    /// one and is counted per seed (default false: the paper's reproduction has no floors).
    #[serde(default)]
    pub feasibility: bool,
    /// The cases.
    pub cases: Vec<CaseEntry>,
    /// The methods.
    pub methods: Vec<MethodEntry>,
    /// Named variants of every case (`--variant NAME`): the same study on changed cases.
    #[serde(default)]
    pub variants: BTreeMap<String, Variant>,
}

/// A variant of every case of a manifest (e.g. `realistic`: actuators, a slower control rate and
/// sensor noise): its overrides follow each case's own `set`.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
pub struct Variant {
    /// Appended to each case's title.
    pub title: String,
    /// `--set` overrides applied to every case (default none: a variant may change only what the
    /// searches judge, e.g. `feasibility`).
    #[serde(default)]
    pub set: Vec<String>,
    /// The control tables of methods without a `control` of their own (relative to the manifest):
    /// e.g. the SMPC retuned on this variant, under the observers tuned on it.
    #[serde(default)]
    pub control: Option<PathBuf>,
    /// Overrides the manifest's `pareto` for this variant.
    #[serde(default)]
    pub pareto: Option<bool>,
    /// Overrides the manifest's `feasibility` for this variant.
    #[serde(default)]
    pub feasibility: Option<bool>,
}

fn default_method() -> String {
    "lhs".into()
}
fn default_cost() -> String {
    "smooth".into()
}
fn yes() -> bool {
    true
}
fn default_widenings() -> usize {
    crate::tune::MAX_WIDENINGS
}

impl Manifest {
    /// Reads and checks a manifest with the scenario layer's reader and checker: every structural
    /// problem (unknown key with a suggestion, wrong type, missing key) located at its line, then
    /// the values (at least one seed, a budget, known method and cost, distinct ids, `tuned-on` a
    /// case id, parsable search boxes) checked at their keys — all problems at once.
    pub fn load(path: &Path) -> Result<Self> {
        let text = hsv_scenario::parse::read_input_text(path)?;
        let invalid = |problems| hsv_scenario::LoadError::Invalid {
            path: path.to_path_buf(),
            problems,
        };
        let (m, doc): (Manifest, toml::Table) =
            hsv_scenario::parse::deserialize_all(&text, &[]).map_err(invalid)?;
        let mut c = hsv_scenario::Checks::new(Some(&text), Some(&doc));
        if m.seeds.is_empty() {
            c.push("seeds", "is empty: give at least one seed".into());
        }
        if m.budget == 0 {
            c.push("budget", "must be at least 1".into());
        }
        if let Err(e) = m.search_method() {
            c.push("method", e);
        }
        if let Err(e) = m.cost_kind() {
            c.push("cost", e);
        }
        let mut ids = std::collections::BTreeMap::new();
        for (i, case) in m.cases.iter().enumerate() {
            if let Some(first) = ids.insert(case.id.as_str(), i) {
                c.push(
                    &format!("cases[{i}].id"),
                    format!("duplicate case id `{}` (also cases[{first}].id)", case.id),
                );
            }
        }
        let known = m
            .cases
            .iter()
            .map(|c| c.id.as_str())
            .collect::<Vec<_>>()
            .join(", ");
        let mut mids = std::collections::BTreeMap::new();
        for (i, me) in m.methods.iter().enumerate() {
            if let Some(first) = mids.insert(me.id.as_str(), i) {
                c.push(
                    &format!("methods[{i}].id"),
                    format!("duplicate method id `{}` (also methods[{first}].id)", me.id),
                );
            }
            if !ids.contains_key(me.tuned_on.as_str()) {
                c.push(
                    &format!("methods[{i}].tuned-on"),
                    format!("`{}` is not a case id (cases: {known})", me.tuned_on),
                );
            }
            if me.params.is_empty() {
                c.push(
                    &format!("methods[{i}].params"),
                    format!("method `{}` has an empty search box", me.id),
                );
            }
            for (j, p) in me.params.iter().enumerate() {
                if let Err(e) = ParamSpec::parse(p) {
                    c.push(&format!("methods[{i}].params[{j}]"), e.to_string());
                }
            }
            if let Some(problem) = m.on_seeds_problem(i) {
                c.push(&format!("methods[{i}].on-seeds-of"), problem);
            }
        }
        if !c.problems().is_empty() {
            return Err(invalid(c.take_problems()).into());
        }
        Ok(m)
    }

    /// What is wrong with the `on-seeds-of` of method `i`, if anything: it must name a method
    /// earlier in the manifest (so that its seeds' bests exist when this one runs) with the same
    /// control tables (its values are keys of those tables).
    fn on_seeds_problem(&self, i: usize) -> Option<String> {
        let me = &self.methods[i];
        let base_id = me.on_seeds_of.as_ref()?;
        let Some(b) = self.methods[..i].iter().find(|x| &x.id == base_id) else {
            let earlier: Vec<&str> = self.methods[..i].iter().map(|x| x.id.as_str()).collect();
            return Some(format!(
                "`{base_id}` is not a method earlier in the manifest (earlier: {})",
                if earlier.is_empty() {
                    "none".to_string()
                } else {
                    earlier.join(", ")
                }
            ));
        };
        (b.control != me.control).then(|| {
            let show = |c: &Option<PathBuf>| {
                c.as_ref().map_or("the case's own".to_string(), |p| {
                    format!("`{}`", p.display())
                })
            };
            format!(
                "`{base_id}` has control tables {} and `{}` has {}: a method sits only on the \
                 seeds of one with the same control tables",
                show(&b.control),
                me.id,
                show(&me.control)
            )
        })
    }

    /// The search method.
    pub fn search_method(&self) -> std::result::Result<SearchMethod, String> {
        match self.method.as_str() {
            "lhs" => Ok(SearchMethod::LatinHypercube),
            "random" => Ok(SearchMethod::Random),
            "cmaes" => Ok(SearchMethod::Cmaes),
            o => Err(format!(
                "method = `{o}`: expected `lhs`, `random` or `cmaes`"
            )),
        }
    }

    /// The cost.
    pub fn cost_kind(&self) -> std::result::Result<CostKind, String> {
        match self.cost.as_str() {
            "smooth" => Ok(CostKind::Smooth),
            "tracking" => Ok(CostKind::Tracking),
            o => Err(format!("cost = `{o}`: expected `smooth` or `tracking`")),
        }
    }
}

/// The text of `case` with the control tables ([`CONTROL_TABLES`]) of `control` in place of its own
/// (a table `control` lacks is removed), and the vehicle path made absolute so that the text loads
/// from any folder. `control = None` keeps the case's own tables.
pub fn compose(case: &Path, control: Option<&Path>) -> Result<String> {
    compose_with(case, control, &[])
}

/// [`compose`], then the `--set` overrides `case_set` applied to the text (a case variant).
pub fn compose_with(case: &Path, control: Option<&Path>, case_set: &[String]) -> Result<String> {
    let read = |p: &Path| -> Result<toml::Table> {
        let text = std::fs::read_to_string(p).map_err(|e| TuneError::io(p, e))?;
        toml::from_str(&text).map_err(|e| TuneError::Toml {
            path: p.to_path_buf(),
            message: e.message().trim().to_string(),
        })
    };
    let mut doc = read(case)?;
    if let Some(c) = control {
        let from = read(c)?;
        for t in CONTROL_TABLES {
            match from.get(t) {
                Some(v) => {
                    doc.insert(t.to_string(), v.clone());
                }
                None => {
                    doc.remove(t);
                }
            }
        }
    }
    hsv_scenario::file::apply_overrides(&mut doc, case_set)
        .map_err(|m| TuneError::Study(format!("{}: {m}", case.display())))?;
    if let Some(toml::Value::String(v)) = doc.get("vehicle") {
        let dir = case.parent().unwrap_or(Path::new("."));
        let vehicle = dir.join(v);
        let vehicle = vehicle
            .canonicalize()
            .map_err(|e| TuneError::io(&vehicle, e))?;
        doc.insert(
            "vehicle".into(),
            toml::Value::String(vehicle.to_string_lossy().into_owned()),
        );
    }
    toml::to_string(&doc).map_err(|e| TuneError::Toml {
        path: case.to_path_buf(),
        message: e.to_string(),
    })
}

/// One flight of a tuned configuration on a case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Flight {
    /// The case id.
    pub case: String,
    /// The cost J of the flight (same weights as the search).
    pub cost: f64,
    /// Termination kind (`completed`, `envelope`, …).
    pub termination: String,
    /// Its metrics (`None` when it never ran).
    pub metrics: Option<MetricsSummary>,
}

impl Flight {
    /// The flight of `e` on `case`, with the run's J: without the F_inf of an infeasible
    /// candidate (a table's cells are the runs' J; whether a best meets the floors is its seed's
    /// `feasible`), so that flights judged and not judged compare alike.
    fn of(case: &str, e: &Evaluation, weights: &crate::cost::CostWeights) -> Self {
        Flight {
            case: case.to_string(),
            cost: e.cost.run_total(weights),
            termination: e.outcome.termination.clone(),
            metrics: e.outcome.metrics,
        }
    }
}

/// One seed's search of a method.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SeedResult {
    /// The seed.
    pub seed: u64,
    /// Index of its best candidate.
    pub best_index: usize,
    /// Its best cost on the tuning case.
    pub best_cost: f64,
    /// Candidates that completed the tuning case (a pruned candidate did not).
    pub completed: usize,
    /// Candidates whose flight was stopped by its lower bound of J (exact pruning).
    #[serde(default)]
    pub pruned: usize,
    /// Flight time its search simulated, widening rounds included \[s\].
    #[serde(default)]
    pub simulated_s: f64,
    /// Completed candidates of its search (the last round) that missed a feasibility floor (0
    /// without a feasibility check).
    #[serde(default)]
    pub infeasible: usize,
    /// Whether its best meets every floor (`None` without a feasibility check, or when the best
    /// did not complete).
    #[serde(default)]
    pub feasible: Option<bool>,
    /// The floors its best misses (empty when feasible or unjudged).
    #[serde(default)]
    pub violations: Vec<String>,
    /// The best values, per box dimension.
    pub values: Vec<(String, f64)>,
    /// The best as `--set` overrides beyond the method's `set`: those of the seed it sits on
    /// (`on-seeds-of`), then one per scenario key of its box (a `:scale` group resolved).
    #[serde(default)]
    pub settings: Vec<String>,
    /// The best values within 2 % of an edge (`key (low|high)`).
    pub edges: Vec<String>,
    /// The best candidate flown on every case, in the manifest's case order.
    pub flights: Vec<Flight>,
}

/// One candidate's point in a Pareto figure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParetoPoint {
    /// Seed of its search.
    pub seed: u64,
    /// Candidate index.
    pub index: usize,
    /// RMSE e_h \[ft\].
    pub rmse_e_h_ft: f64,
    /// RMSE e_V \[ft/s\].
    pub rmse_e_v_ft_s: f64,
    /// RMS δe rate \[deg/s\].
    pub rms_delta_e_rate_deg_s: f64,
    /// RMS φ rate \[1/s\].
    pub rms_phi_rate_per_s: f64,
    /// Its cost on the case.
    pub cost: f64,
}

/// A method's whole result.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MethodResult {
    /// Manifest id.
    pub id: String,
    /// Label.
    pub label: String,
    /// Figure group.
    pub group: String,
    /// The case it was tuned on.
    pub tuned_on: String,
    /// The method on whose seeds it sits (`on-seeds-of`), if any.
    #[serde(default)]
    pub on_seeds_of: Option<String>,
    /// The box as given.
    pub initial_box: Vec<String>,
    /// The box every seed searched (after widening).
    pub final_box: Vec<String>,
    /// The widening lines of the first seed ([`crate::edge_report`]).
    pub widening: Vec<String>,
    /// Per seed, in manifest order.
    pub seeds: Vec<SeedResult>,
    /// The seed whose best has the lowest cost on the tuning case.
    pub best_seed: u64,
    /// The tuned scenario of that best (relative to the output folder).
    pub tuned_scenario: PathBuf,
    /// Per case id: every completed candidate's point (empty without `pareto`, except the tuning
    /// case, which always has its candidates).
    pub pareto: BTreeMap<String, Vec<ParetoPoint>>,
}

/// The record of a study (`study.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StudyRecord {
    /// The manifest file.
    pub manifest: PathBuf,
    /// The manifest's procedure and cases.
    pub seeds: Vec<u64>,
    /// Candidates per search.
    pub budget: usize,
    /// Search method.
    pub method: String,
    /// Whether the searches pruned (exact pruning).
    #[serde(default)]
    pub prune: bool,
    /// The feasibility floors the searches applied (`None`: no check).
    #[serde(default)]
    pub floors: Option<Floors>,
    /// The cost's name.
    pub cost: String,
    /// The cost's definition line.
    pub cost_definition: String,
    /// The variant of the cases, if any.
    pub variant: Option<String>,
    /// The cases, in order (with the variant's overrides and title).
    pub cases: Vec<CaseEntry>,
    /// The methods that ran, in manifest order.
    pub methods: Vec<MethodResult>,
}

/// How to run a study.
#[derive(Debug, Clone)]
pub struct StudyOptions {
    /// Output folder.
    pub out: PathBuf,
    /// Threads.
    pub jobs: usize,
    /// Progress bars.
    pub progress: bool,
    /// A line on stderr after each search and before each batch of flights.
    pub log: bool,
    /// Only these method ids (all when empty).
    pub only: Vec<String>,
    /// The manifest's variant to run (`None`: the cases as they are).
    pub variant: Option<String>,
}

/// Runs the study of the manifest at `path` (module docs) and writes, under `options.out`:
/// `<method>/seed<k>.search.csv` (and the first seed's widening rounds), `<method>/<method>.tuned.toml`
/// (the best over the seeds, with its search record in the header), the composed scenarios
/// `<method>/on-<case>.toml`, and `study.json`. With `options.only`, the other methods' results of
/// an earlier `study.json` in the folder are kept (in manifest order).
///
/// The steps, each its own function: the variant (`apply_variant`), then per method the box
/// search and the seeds (`search_seeds`), the flights and Pareto data (`fly_cases`), and the
/// record (`write_record`).
pub fn run_study(path: &Path, options: &StudyOptions) -> Result<StudyRecord> {
    let mut m = Manifest::load(path)?;
    if let Some(v) = &options.variant {
        apply_variant(&mut m, path, v)?;
    }
    let base = path.parent().unwrap_or(Path::new("."));
    for id in &options.only {
        if !m.methods.iter().any(|x| &x.id == id) {
            return Err(TuneError::Study(format!(
                "--only {id}: no such method in {}",
                path.display()
            )));
        }
    }
    std::fs::create_dir_all(&options.out).map_err(|e| TuneError::io(&options.out, e))?;
    let mut methods: Vec<MethodResult> = Vec::new();
    for me in &m.methods {
        if !options.only.is_empty() && !options.only.contains(&me.id) {
            continue;
        }
        let seed_sets = match &me.on_seeds_of {
            Some(b) => seed_settings(&m, options, &methods, &me.id, b)?,
            None => BTreeMap::new(),
        };
        methods.push(run_method(&m, base, me, options, seed_sets)?);
    }
    write_record(&m, path, options, methods)
}

/// Per seed, the overrides of method `base_id`'s best of that seed (its `settings`), for method
/// `id` that sits on its seeds: from this run, or under `--only` from the folder's `study.json` of
/// the same variant and seeds.
fn seed_settings(
    m: &Manifest,
    options: &StudyOptions,
    ran: &[MethodResult],
    id: &str,
    base_id: &str,
) -> Result<BTreeMap<u64, Vec<String>>> {
    let json_path = options.out.join("study.json");
    let found = match ran.iter().find(|x| x.id == base_id) {
        Some(b) => Some(b.clone()),
        None => earlier_record(&json_path)?
            .filter(|old| old.variant == options.variant && old.seeds == m.seeds)
            .and_then(|old| old.methods.into_iter().find(|x| x.id == base_id)),
    };
    let Some(b) = found else {
        return Err(TuneError::Study(format!(
            "method `{id}` sits on the seeds of `{base_id}` (on-seeds-of), which has no result \
             here: run `{base_id}` first (add --only {base_id}), with the same variant and seeds \
             (in {})",
            json_path.display()
        )));
    };
    let mut sets = BTreeMap::new();
    for s in &b.seeds {
        if s.settings.is_empty() && !s.values.is_empty() {
            return Err(TuneError::Study(format!(
                "method `{id}` sits on the seeds of `{base_id}`, whose record in {} has no \
                 `settings` (written by an older hsv): run `{base_id}` again",
                json_path.display()
            )));
        }
        sets.insert(s.seed, s.settings.clone());
    }
    if let Some(k) = m.seeds.iter().find(|k| !sets.contains_key(k)) {
        return Err(TuneError::Study(format!(
            "method `{id}` sits on the seeds of `{base_id}`, which has no seed {k}"
        )));
    }
    Ok(sets)
}

/// The manifest with variant `v` applied: its overrides after each case's, its title, its
/// `pareto` and its control tables for the methods without their own.
fn apply_variant(m: &mut Manifest, path: &Path, v: &str) -> Result<()> {
    let Some(var) = m.variants.get(v).cloned() else {
        return Err(TuneError::Study(format!(
            "--variant {v}: {} has no [variants.{v}] (variants: {})",
            path.display(),
            if m.variants.is_empty() {
                "none".to_string()
            } else {
                m.variants.keys().cloned().collect::<Vec<_>>().join(", ")
            }
        )));
    };
    for c in &mut m.cases {
        c.set.extend(var.set.iter().cloned());
        c.title = format!("{} — {}", c.title, var.title);
    }
    if let Some(p) = var.pareto {
        m.pareto = p;
    }
    if let Some(f) = var.feasibility {
        m.feasibility = f;
    }
    if let Some(c) = &var.control {
        for me in &mut m.methods {
            if me.control.is_none() {
                me.control = Some(c.clone());
            }
        }
    }
    Ok(())
}

/// What the steps of one method share.
struct MethodRun<'a> {
    m: &'a Manifest,
    me: &'a MethodEntry,
    options: &'a StudyOptions,
    dir: PathBuf,
    /// The composed scenario of every case, in the manifest's order.
    on_case: Vec<PathBuf>,
    /// Index of the tuning case.
    ti: usize,
    weights: crate::cost::CostWeights,
    started: std::time::Instant,
    /// Per seed, the overrides of the seed it sits on (`on-seeds-of`; empty without one).
    seed_sets: BTreeMap<u64, Vec<String>>,
}

impl MethodRun<'_> {
    /// The overrides of every run of seed `seed`: the seed's own settings it sits on, then the
    /// method's `set`.
    fn overrides(&self, seed: u64) -> Vec<String> {
        let mut o = self.seed_sets.get(&seed).cloned().unwrap_or_default();
        o.extend(self.me.set.iter().cloned());
        o
    }

    fn say(&self, what: &str) {
        if self.options.log {
            eprintln!(
                "[{:7.1} s] {}: {what}",
                self.started.elapsed().as_secs_f64(),
                self.me.id
            );
        }
    }
}

/// One method through every step.
fn run_method(
    m: &Manifest,
    base: &Path,
    me: &MethodEntry,
    options: &StudyOptions,
    seed_sets: BTreeMap<u64, Vec<String>>,
) -> Result<MethodResult> {
    let dir = options.out.join(&me.id);
    std::fs::create_dir_all(&dir).map_err(|e| TuneError::io(&dir, e))?;
    let control = me.control.as_ref().map(|c| base.join(c));
    let mut on_case = Vec::new();
    for c in &m.cases {
        let text = compose_with(&base.join(&c.scenario), control.as_deref(), &c.set)?;
        let p = dir.join(format!("on-{}.toml", c.id));
        write_atomic(&p, text.as_bytes())?;
        on_case.push(p);
    }
    let run = MethodRun {
        m,
        me,
        options,
        dir,
        on_case,
        ti: m
            .cases
            .iter()
            .position(|c| c.id == me.tuned_on)
            .unwrap_or(0),
        weights: m.cost_kind().map_err(TuneError::Study)?.weights(),
        started: std::time::Instant::now(),
        seed_sets,
    };
    run.say("searching");
    let space: Vec<ParamSpec> = me
        .params
        .iter()
        .map(|p| ParamSpec::parse(p))
        .collect::<Result<_>>()?;
    let records = search_seeds(&run, &space)?;
    let best_seed_i = (0..records.len())
        .min_by(|&a, &b| {
            records[a]
                .best()
                .cost
                .total
                .total_cmp(&records[b].best().cost.total)
                .then(a.cmp(&b))
        })
        .unwrap_or(0);
    let best_rec = &records[best_seed_i];
    if best_rec.best().outcome.completed() {
        let tuned = run.dir.join(format!("{}.tuned.toml", me.id));
        write_tuned_scenario(
            &run.on_case[run.ti],
            &tuned,
            &best_rec.best_values(),
            best_rec,
        )?;
    }
    let (seeds, pareto) = fly_cases(&run, &records)?;
    Ok(MethodResult {
        id: me.id.clone(),
        label: me.label.clone(),
        group: me.group.clone(),
        tuned_on: me.tuned_on.clone(),
        on_seeds_of: me.on_seeds_of.clone(),
        initial_box: space.iter().map(ToString::to_string).collect(),
        final_box: records[0].space.iter().map(ToString::to_string).collect(),
        widening: crate::tune::edge_report(&records[0]),
        seeds,
        best_seed: best_rec.seed,
        tuned_scenario: PathBuf::from(&me.id).join(format!("{}.tuned.toml", me.id)),
        pareto,
    })
}

/// How many lowest-J completed candidates of each seed the study keeps (its Pareto data: the
/// tuning case's cloud, and with `pareto` the flights on the other cases): `pareto-per-seed`, or
/// every completed candidate (`None`) when it is 0.
fn kept_per_seed(m: &Manifest) -> Option<usize> {
    (m.pareto_per_seed > 0).then_some(m.pareto_per_seed)
}

/// `best J = …` of a search, with the floors its best misses when it is infeasible (its search
/// cost then holds J + F_inf).
fn best_of(r: &TuneRecord) -> String {
    let b = r.best();
    let j = b.cost.run_total(&r.weights);
    if b.cost.infeasible {
        format!(
            "best J = {j:.4} + F_inf, infeasible ({})",
            b.outcome.feasibility.violations()
        )
    } else {
        format!("best J = {j:.4}")
    }
}

/// `k/n completed, p pruned` of a search, and with floors how many completed candidates missed one.
fn counts_of(r: &TuneRecord, floors: bool) -> String {
    let mut s = format!(
        "{}/{} completed, {} pruned",
        r.completed(),
        r.candidates.len(),
        r.pruned()
    );
    if floors {
        s.push_str(&format!(", {} infeasible", r.infeasible()));
    }
    s
}

/// The floors of the manifest's feasibility check (`None` without one).
fn floors(m: &Manifest) -> Option<Floors> {
    m.feasibility.then_some(Floors::DEFAULT)
}

/// The kept candidates of one seed's search ([`kept_per_seed`]), lowest J first: the same with
/// and without pruning (a pruned candidate is never among them, docs/tuning.md §11); with a
/// feasibility check, the feasible ones among them (an infeasible candidate ranks after every
/// feasible one, so the feasible of the k lowest are the k lowest feasible, or all of them).
fn kept<'a>(m: &Manifest, r: &'a TuneRecord) -> Vec<&'a Evaluation> {
    r.ranked()
        .into_iter()
        .filter(|e| e.outcome.completed())
        .take(kept_per_seed(m).unwrap_or(usize::MAX))
        .filter(|e| !e.cost.infeasible)
        .collect()
}

/// The box search (the first seed, widened) and every further seed's search in the final box;
/// each seed's record written as `seed<k>.search.csv`.
fn search_seeds(run: &MethodRun<'_>, space: &[ParamSpec]) -> Result<Vec<TuneRecord>> {
    let m = run.m;
    let tuning = &run.on_case[run.ti];
    let method = m.search_method().map_err(TuneError::Study)?;
    let opts = |seed| TuneOptions {
        budget: m.budget,
        seed,
        method,
        jobs: run.options.jobs,
        weights: run.weights,
        progress: run.options.progress,
    };
    // pruning keeps the kept set exact; keeping every completed candidate leaves nothing to prune
    let control = Control {
        prune: m.prune && kept_per_seed(m).is_some(),
        keep: kept_per_seed(m).unwrap_or(1),
        floors: floors(m),
        ..Control::default()
    };
    let first = if m.widen {
        tune_widening_controlled(
            tuning,
            &run.overrides(m.seeds[0]),
            space,
            &opts(m.seeds[0]),
            m.max_widenings,
            &control,
        )?
    } else {
        tune_controlled(
            tuning,
            &run.overrides(m.seeds[0]),
            space,
            &opts(m.seeds[0]),
            &control,
        )?
    };
    let final_space = first.space.clone();
    run.say(&format!(
        "seed {}: {} after {} widening(s), {}",
        first.seed,
        best_of(&first),
        first.widenings.len(),
        counts_of(&first, control.floors.is_some())
    ));
    // The other seeds search the final box side by side, each on its share of the threads: a
    // search's record does not depend on its thread count (tests), and whole searches in
    // parallel leave no core idle at the batch barriers of one search (docs/tuning.md §11).
    let rest = &m.seeds[1..];
    let jobs = run.options.jobs.max(1);
    let side_by_side = jobs.min(rest.len()).max(1);
    let search = |seed: u64| -> Result<TuneRecord> {
        let o = TuneOptions {
            jobs: (jobs / side_by_side).max(1),
            progress: run.options.progress && side_by_side == 1,
            ..opts(seed)
        };
        let r = tune_controlled(tuning, &run.overrides(seed), &final_space, &o, &control)?;
        run.say(&format!(
            "seed {seed}: {}, {}",
            best_of(&r),
            counts_of(&r, control.floors.is_some())
        ));
        Ok(r)
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(side_by_side)
        .build()
        .map_err(|e| TuneError::ThreadPool {
            jobs: side_by_side,
            reason: e.to_string(),
        })?;
    let searched: Vec<Result<TuneRecord>> =
        pool.install(|| rest.par_iter().map(|&seed| search(seed)).collect());
    let mut records: Vec<TuneRecord> = vec![first];
    for r in searched {
        records.push(r?);
    }
    for r in &records {
        r.to_csv(&run.dir.join(format!("seed{}.search.csv", r.seed)))?;
    }
    crate::tune::write_round_records(
        &run.dir.join(format!("seed{}.toml", m.seeds[0])),
        &records[0],
    )?;
    Ok(records)
}

/// Per case id, the Pareto points of a method.
type ParetoData = BTreeMap<String, Vec<ParetoPoint>>;

/// Every seed's best flown on every other case, the Pareto candidates with it, and the seeds'
/// results.
fn fly_cases(run: &MethodRun<'_>, records: &[TuneRecord]) -> Result<(Vec<SeedResult>, ParetoData)> {
    let (m, me) = (run.m, run.me);
    let dims = records[0]
        .space
        .iter()
        .map(ParamSpec::dim)
        .collect::<Vec<_>>();
    let mut pareto: ParetoData = BTreeMap::new();
    let tuning_points: Vec<ParetoPoint> = records
        .iter()
        .flat_map(|r| kept(m, r).into_iter().filter_map(move |e| point(r.seed, e)))
        .collect();
    pareto.insert(me.tuned_on.clone(), tuning_points);
    let mut flights_per_case: Vec<Vec<Evaluation>> = Vec::new();
    for (ci, c) in m.cases.iter().enumerate() {
        if ci == run.ti {
            flights_per_case.push(Vec::new());
            continue;
        }
        let bests: Vec<(u64, Vec<f64>)> = records
            .iter()
            .map(|r| (r.seed, r.best().values.clone()))
            .collect();
        run.say(&format!(
            "flying the {} seeds' best on {}",
            bests.len(),
            c.id
        ));
        flights_per_case.push(fly(run, ci, &dims, &bests, false)?);
        if m.pareto {
            pareto.insert(c.id.clone(), pareto_flights(run, ci, &dims, records)?);
        }
    }
    let seeds = records
        .iter()
        .enumerate()
        .map(|(si, r)| -> Result<SeedResult> {
            let flights = m
                .cases
                .iter()
                .enumerate()
                .map(|(ci, c)| {
                    if ci == run.ti {
                        Flight::of(&c.id, r.best(), &run.weights)
                    } else {
                        Flight::of(&c.id, &flights_per_case[ci][si], &run.weights)
                    }
                })
                .collect();
            Ok(SeedResult {
                seed: r.seed,
                best_index: r.best().index,
                best_cost: r.best().cost.total,
                completed: r.completed(),
                pruned: r.pruned(),
                simulated_s: r.simulated_total_s(),
                infeasible: r.infeasible(),
                feasible: r.best().outcome.feasibility.feasible(),
                violations: r.best().outcome.feasibility.violation_list().to_vec(),
                values: r.best_values(),
                settings: best_settings(run, r)?,
                edges: r
                    .edges()
                    .iter()
                    .map(|e| format!("{} ({})", e.key, e.side.label()))
                    .collect(),
                flights,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((seeds, pareto))
}

/// Flies `points` (a seed and a value per dimension `dims` each) on case `ci`, each with its
/// seed's overrides ([`MethodRun::overrides`]); results in the order of `points`. Points that share
/// their overrides (all of them, without `on-seeds-of`) are one study's parallel batch.
fn fly(
    run: &MethodRun<'_>,
    ci: usize,
    dims: &[crate::space::Dim],
    points: &[(u64, Vec<f64>)],
    progress: bool,
) -> Result<Vec<Evaluation>> {
    let mut groups: BTreeMap<Vec<String>, Vec<usize>> = BTreeMap::new();
    for (i, (seed, _)) in points.iter().enumerate() {
        groups.entry(run.overrides(*seed)).or_default().push(i);
    }
    let mut out: Vec<Option<Evaluation>> = vec![None; points.len()];
    for (overrides, idx) in &groups {
        let study = Study::new(&run.on_case[ci], overrides, dims.to_vec(), &[], run.weights)?;
        let pts: Vec<Vec<f64>> = idx.iter().map(|&i| points[i].1.clone()).collect();
        let label = &run.m.cases[ci].id;
        for (&i, e) in
            idx.iter()
                .zip(study.evaluate_all(&pts, run.options.jobs, progress, label)?)
        {
            out[i] = Some(e);
        }
    }
    Ok(out.into_iter().flatten().collect())
}

/// A seed's best as `--set` overrides beyond the method's `set` ([`SeedResult::settings`]).
fn best_settings(run: &MethodRun<'_>, r: &TuneRecord) -> Result<Vec<String>> {
    let mut o = run.seed_sets.get(&r.seed).cloned().unwrap_or_default();
    o.extend(crate::tune::best_overrides(&run.on_case[run.ti], r)?);
    Ok(o)
}

/// The `pareto-per-seed` lowest-J completed candidates of every seed flown on case `ci`.
fn pareto_flights(
    run: &MethodRun<'_>,
    ci: usize,
    dims: &[crate::space::Dim],
    records: &[TuneRecord],
) -> Result<Vec<ParetoPoint>> {
    let case = &run.m.cases[ci].id;
    let cands: Vec<(u64, usize, Vec<f64>)> = records
        .iter()
        .flat_map(|r| {
            kept(run.m, r)
                .into_iter()
                .map(move |e| (r.seed, e.index, e.values.clone()))
        })
        .collect();
    let pts: Vec<(u64, Vec<f64>)> = cands.iter().map(|x| (x.0, x.2.clone())).collect();
    run.say(&format!(
        "flying {} completed candidates on {case}",
        pts.len()
    ));
    let ev = fly(run, ci, dims, &pts, run.options.progress)?;
    Ok(ev
        .iter()
        .zip(&cands)
        .filter(|(e, _)| e.outcome.completed())
        .filter_map(|(e, x)| {
            point(
                x.0,
                &Evaluation {
                    index: x.1,
                    ..e.clone()
                },
            )
        })
        .collect())
}

/// The record of an earlier run at `json_path` (`None` when there is none; an error when it does
/// not read as one).
fn earlier_record(json_path: &Path) -> Result<Option<StudyRecord>> {
    let Ok(text) = std::fs::read_to_string(json_path) else {
        return Ok(None);
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| TuneError::Study(format!("reading {}: {e}", json_path.display())))
}

/// `study.json`: the methods that ran, with (under `only`) the others' results of an earlier run
/// kept, in manifest order.
fn write_record(
    m: &Manifest,
    path: &Path,
    options: &StudyOptions,
    mut methods: Vec<MethodResult>,
) -> Result<StudyRecord> {
    let kind = m.cost_kind().map_err(TuneError::Study)?;
    let json_path = options.out.join("study.json");
    if !options.only.is_empty() {
        if let Some(old) = earlier_record(&json_path)? {
            for o in old.methods {
                if !methods.iter().any(|x| x.id == o.id) {
                    methods.push(o);
                }
            }
        }
        let order = |id: &str| {
            m.methods
                .iter()
                .position(|x| x.id == id)
                .unwrap_or(usize::MAX)
        };
        methods.retain(|x| order(&x.id) != usize::MAX);
        methods.sort_by_key(|x| order(&x.id));
    }
    let record = StudyRecord {
        manifest: path.to_path_buf(),
        seeds: m.seeds.clone(),
        budget: m.budget,
        method: m.method.clone(),
        prune: m.prune,
        floors: floors(m),
        cost: kind.label().to_string(),
        cost_definition: kind.weights().describe(),
        variant: options.variant.clone(),
        cases: m.cases.clone(),
        methods,
    };
    let json =
        serde_json::to_string_pretty(&record).map_err(|e| TuneError::Study(e.to_string()))?;
    write_atomic(&json_path, json.as_bytes())?;
    Ok(record)
}

fn point(seed: u64, e: &Evaluation) -> Option<ParetoPoint> {
    let m = e.outcome.metrics?;
    Some(ParetoPoint {
        seed,
        index: e.index,
        rmse_e_h_ft: m.rmse_e_h_ft,
        rmse_e_v_ft_s: m.rmse_e_v_ft_s,
        rms_delta_e_rate_deg_s: m.rms_delta_e_rate_deg_s,
        rms_phi_rate_per_s: m.rms_phi_rate_per_s,
        cost: e.cost.total,
    })
}

/// The indices of the points of `(x, y)` not dominated by another (lower or equal in both, lower in
/// one), sorted by x: the Pareto front of minimising both.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..points.len())
        .filter(|&i| points[i].0.is_finite() && points[i].1.is_finite())
        .collect();
    idx.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best_y = f64::INFINITY;
    for i in idx {
        if points[i].1 < best_y {
            best_y = points[i].1;
            front.push(i);
        }
    }
    front
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_front_keeps_only_undominated_points() {
        let p = [
            (1.0, 5.0),
            (2.0, 3.0),
            (3.0, 4.0),
            (4.0, 1.0),
            (2.5, 3.0),
            (f64::NAN, 0.0),
        ];
        assert_eq!(pareto_front(&p), vec![0, 1, 3]);
        assert!(pareto_front(&[]).is_empty());
    }
}
