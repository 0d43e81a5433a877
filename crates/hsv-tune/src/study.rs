//! The part shared by searches and sweeps: a scenario prepared once, one evaluation per point, and the
//! parallel map that evaluates a list of points in order.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;

use hsv_scenario::file::apply_overrides;
use hsv_scenario::{LoadError, Problem, parse_scenario};

use crate::cost::{CostWeights, MetricsSummary, Outcome, Verdict};
use crate::error::{Result, TuneError};
use crate::feasibility::{Floors, candidate_verdict};
use crate::flight::Stopped;
use crate::search::{Bar, ExecOptions, FixedList, PRUNE_BATCH, execute};
use crate::space::{Dim, toml_number};

pub use crate::cost::Evaluation;

/// Whether stderr is a terminal (progress bars are drawn only then).
pub fn stderr_is_terminal() -> bool {
    std::io::stderr().is_terminal()
}

/// A scenario read once: its text, and the types of the values at the study's keys.
pub(crate) struct Study {
    path: PathBuf,
    text: String,
    base_overrides: Vec<String>,
    dims: Vec<Dim>,
    /// Per dimension and target: the scenario holds an integer there (what a sweep axis follows,
    /// [`Dim::is_integer`]).
    integer: Vec<Vec<bool>>,
    /// Per dimension and target: the scenario's value there (the base of a `:scale` dimension; 1
    /// otherwise).
    bases: Vec<Vec<f64>>,
    weights: CostWeights,
    /// Judge every completed run against these floors ([`crate::feasibility`]; `None`: no check).
    floors: Option<Floors>,
}

impl Study {
    /// Reads the scenario and checks, before any run, that the study can run at all (see
    /// [`Study::check`]): `probes` are a few points of the study (each a value per key).
    pub(crate) fn new(
        path: &Path,
        base_overrides: &[String],
        dims: Vec<Dim>,
        probes: &[Vec<f64>],
        weights: CostWeights,
    ) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| TuneError::io(path, e))?;
        let mut seen = std::collections::BTreeSet::new();
        for d in &dims {
            for k in &d.targets {
                if !seen.insert(k.as_str()) {
                    return Err(TuneError::Study(format!("key `{k}` appears twice")));
                }
            }
        }
        let mut doc: toml::Table = toml::from_str(&text).map_err(|e| TuneError::Toml {
            path: path.to_path_buf(),
            message: e.message().trim().to_string(),
        })?;
        apply_overrides(&mut doc, base_overrides).map_err(TuneError::Study)?;
        let integer = dims
            .iter()
            .map(|d| {
                d.targets
                    .iter()
                    .map(|k| matches!(lookup(&doc, k), Some(toml::Value::Integer(_))))
                    .collect()
            })
            .collect();
        let bases = dims
            .iter()
            .map(|d| scale_bases(&doc, d))
            .collect::<std::result::Result<Vec<_>, String>>()
            .map_err(TuneError::Study)?;
        let study = Study {
            path: path.to_path_buf(),
            text,
            base_overrides: base_overrides.to_vec(),
            dims,
            integer,
            bases,
            weights,
            floors: None,
        };
        study.check(probes)?;
        Ok(study)
    }

    /// The study judging every completed run against `floors` (`None`: no feasibility check).
    pub(crate) fn with_floors(mut self, floors: Option<Floors>) -> Self {
        self.floors = floors;
        self
    }

    /// Stops the study before its first run when the scenario itself is unusable, with the
    /// scenario's own messages (file:line, key, suggestion: what `hsv sim` prints):
    ///
    /// - a structural problem (unknown key or kind, wrong type, missing key, unreadable file or
    ///   vehicle) at any probe point: no value of the study's keys can fix it;
    /// - a problem of the base scenario with the fixed overrides alone (what `hsv sim` with the same
    ///   `--set` reports) that is not at one of the study's keys and that every probe point still
    ///   has, word for word: the study's values do not touch it (e.g. `controller.kind = "nonsense"`,
    ///   `run.t-final-s = -1`), so every point would be rejected for it.
    ///
    /// Anything else is a property of the points, not of the scenario: a candidate out of a
    /// validated range or outside a stability bound (whose message carries the candidate's numbers)
    /// is scored as `invalid`, and the study goes on.
    fn check(&self, probes: &[Vec<f64>]) -> Result<()> {
        let invalid = |problems: Vec<Problem>| {
            TuneError::Scenario(LoadError::Invalid {
                path: self.path.clone(),
                problems,
            })
        };
        let mut at_probes: Vec<Vec<Problem>> = Vec::new();
        for p in probes {
            match parse_scenario(&self.text, &self.path, &self.overrides(p)) {
                Ok(_) => at_probes.push(Vec::new()),
                Err(e @ LoadError::Io { .. }) => return Err(e.into()),
                Err(e) => {
                    let fatal: Vec<Problem> = e
                        .problems()
                        .iter()
                        .filter(|p| p.structural || p.key.is_empty() || p.key == "vehicle")
                        .map(|p| self.hint_integer(p))
                        .collect();
                    if !fatal.is_empty() {
                        return Err(invalid(fatal));
                    }
                    at_probes.push(e.problems().to_vec());
                }
            }
        }
        match parse_scenario(&self.text, &self.path, &self.base_overrides) {
            Ok(_) => Ok(()),
            Err(e @ LoadError::Io { .. }) => Err(e.into()),
            Err(e) => {
                let persistent: Vec<Problem> = e
                    .problems()
                    .iter()
                    .filter(|p| {
                        !self.touches(&p.key)
                            && at_probes
                                .iter()
                                .all(|q| q.iter().any(|x| x.key == p.key && x.message == p.message))
                    })
                    .cloned()
                    .collect();
                if persistent.is_empty() {
                    Ok(())
                } else {
                    Err(invalid(persistent))
                }
            }
        }
    }

    /// `p`, with a hint when a real dimension's value was refused as a float where the scenario
    /// takes an integer.
    fn hint_integer(&self, p: &Problem) -> Problem {
        let real = self
            .dims
            .iter()
            .any(|d| d.integer == Some(false) && d.targets.contains(&p.key));
        let mut p = p.clone();
        if real && p.message.contains("floating point") {
            p.message.push_str(
                " (a search dimension is real unless declared whole: write it KEY=lo:hi:int)",
            );
        }
        p
    }

    /// Whether the study sets `key`, a table holding it, or a key inside it.
    fn touches(&self, key: &str) -> bool {
        let inside = |a: &str, b: &str| a.strip_prefix(b).is_some_and(|r| r.starts_with('.'));
        self.dims
            .iter()
            .flat_map(|d| &d.targets)
            .any(|k| k == key || inside(key, k) || inside(k, key))
    }

    /// The `--set` overrides of one point: the base overrides, then one per target key (a
    /// `:scale` dimension's value times the scenario's value there).
    pub(crate) fn overrides(&self, values: &[f64]) -> Vec<String> {
        let mut o = self.base_overrides.clone();
        for (((d, &x), ints), bases) in self
            .dims
            .iter()
            .zip(values)
            .zip(&self.integer)
            .zip(&self.bases)
        {
            let int = d.is_integer(ints);
            for (k, &base) in d.targets.iter().zip(bases) {
                let v = if d.scale { base * x } else { x };
                o.push(format!("{k}={}", toml_number(v, int)));
            }
        }
        o
    }

    /// Why the scenario validation rejects the point `values` (`None` when it loads). No run.
    pub(crate) fn rejection(&self, values: &[f64]) -> Option<String> {
        parse_scenario(&self.text, &self.path, &self.overrides(values))
            .err()
            .map(|e| one_line(&e.to_string()))
    }

    /// Evaluates every point (no pruning) through the executor ([`crate::search::execute`]) on
    /// `jobs` threads; results in the order of `points`.
    pub(crate) fn evaluate_all(
        &self,
        points: &[Vec<f64>],
        jobs: usize,
        progress: bool,
        label: &str,
    ) -> Result<Vec<Evaluation>> {
        let never = AtomicBool::new(false);
        let mut list = FixedList::new(points.to_vec(), PRUNE_BATCH.max(4 * jobs));
        let mut bar = Bar::new(points.len(), label, progress);
        let options = ExecOptions {
            jobs,
            keep: 0,
            budget: points.len(),
            stop: &never,
        };
        Ok(execute(self, &mut list, options, &mut bar)?.evaluations)
    }

    /// The feasibility verdict of a run that ended by itself: judged against the floors when there
    /// are floors and it completed, else unjudged.
    fn verdict(
        &self,
        settings: &hsv_scenario::Settings,
        termination: &str,
        metrics: &hsv_scenario::Metrics,
    ) -> Verdict {
        match self.floors {
            Some(floors) if termination == "completed" => {
                let f = candidate_verdict(settings, termination, metrics, floors);
                if f.feasible {
                    Verdict::Feasible
                } else {
                    Verdict::Infeasible {
                        violations: f.violations,
                    }
                }
            }
            _ => Verdict::Unjudged,
        }
    }

    /// Loads, flies and scores one point, stopping the flight once its lower bound of J exceeds
    /// `threshold` (a `pruned` outcome, [`crate::flight`]). `None` when `stop` was raised during
    /// the flight (nothing is recorded of it).
    pub(crate) fn evaluate_pruned(
        &self,
        index: usize,
        values: &[f64],
        threshold: f64,
        stop: &AtomicBool,
    ) -> Option<Evaluation> {
        // a dimension that sets integers is drawn as a whole number
        let values: Vec<f64> = values
            .iter()
            .zip(self.dims.iter().zip(&self.integer))
            .map(
                |(&x, (d, ints))| {
                    if d.is_integer(ints) { x.round() } else { x }
                },
            )
            .collect();
        let mut simulated_s = 0.0;
        let mut bound = None;
        let outcome = match parse_scenario(&self.text, &self.path, &self.overrides(&values)) {
            Err(e) => Outcome {
                termination: "invalid".into(),
                reason: one_line(&e.to_string()),
                t_end_s: 0.0,
                t_final_s: 0.0,
                metrics: None,
                feasibility: Verdict::Unjudged,
            },
            Ok(settings) => match crate::flight::fly(&settings, &self.weights, threshold, stop) {
                Err(e) => Outcome {
                    termination: "invalid".into(),
                    reason: one_line(&e.to_string()),
                    t_end_s: 0.0,
                    t_final_s: settings.t_final,
                    metrics: None,
                    feasibility: Verdict::Unjudged,
                },
                Ok(flown) => {
                    simulated_s = flown.simulated_s;
                    let out = flown.output;
                    let metrics = Some(MetricsSummary::from(&out.metrics));
                    match flown.stopped {
                        Some(Stopped::Interrupted) => return None,
                        Some(Stopped::Pruned {
                            t_s,
                            bound: b,
                            threshold,
                        }) => {
                            bound = Some(b);
                            Outcome {
                                termination: PRUNED.into(),
                                reason: format!(
                                    "stopped at t = {t_s:.3} s: lower bound of J {:.6} > threshold {threshold:.6}",
                                    b.total
                                ),
                                t_end_s: t_s,
                                t_final_s: settings.t_final,
                                metrics,
                                feasibility: Verdict::Unjudged,
                            }
                        }
                        None => {
                            let termination = out.termination.kind();
                            let feasibility = self.verdict(&settings, termination, &out.metrics);
                            Outcome {
                                termination: termination.into(),
                                reason: out.termination.reason(),
                                t_end_s: out.termination.time(settings.t_final),
                                t_final_s: settings.t_final,
                                metrics,
                                feasibility,
                            }
                        }
                    }
                }
            },
        };
        let cost = bound.unwrap_or_else(|| self.weights.cost(&outcome));
        Some(Evaluation {
            index,
            values,
            outcome,
            cost,
            simulated_s,
        })
    }
}

/// The termination of a candidate whose flight was stopped by its lower bound (exact pruning): its
/// `cost` is that bound and `t_end_s` the time it was stopped.
pub const PRUNED: &str = "pruned";

impl crate::search::Problem for Study {
    fn evaluate(
        &self,
        index: usize,
        values: &[f64],
        threshold: f64,
        stop: &AtomicBool,
    ) -> Option<Evaluation> {
        self.evaluate_pruned(index, values, threshold, stop)
    }
}

impl Evaluation {
    /// Whether the flight was stopped by its lower bound ([`PRUNED`]).
    pub fn pruned(&self) -> bool {
        self.outcome.termination == PRUNED
    }
}

/// Per target of `dim`: the number the scenario holds there when `dim` scales it (1 for a dimension
/// that sets its targets). Errors name the dimension and the key without a number.
pub(crate) fn scale_bases(doc: &toml::Table, dim: &Dim) -> std::result::Result<Vec<f64>, String> {
    dim.targets
        .iter()
        .map(|k| {
            if !dim.scale {
                return Ok(1.0);
            }
            match lookup(doc, k) {
                Some(toml::Value::Float(x)) => Ok(*x),
                Some(toml::Value::Integer(i)) => Ok(*i as f64),
                Some(_) => Err(format!(
                    "`{}`: a :scale dimension multiplies the scenario's number at each key, and `{k}` holds no number",
                    dim.label
                )),
                None => Err(format!(
                    "`{}`: a :scale dimension multiplies the scenario's number at each key, and the scenario has no `{k}` (write it in the file or with --set)",
                    dim.label
                )),
            }
        })
        .collect()
}

/// The value at a dotted key of a TOML table.
pub(crate) fn lookup<'a>(doc: &'a toml::Table, key: &str) -> Option<&'a toml::Value> {
    let mut parts = key.split('.');
    let mut v = doc.get(parts.next()?)?;
    for p in parts {
        v = v.as_table()?.get(p)?;
    }
    Some(v)
}

fn one_line(s: &str) -> String {
    s.lines().map(str::trim).collect::<Vec<_>>().join("; ")
}
