//! The one executor every search, sweep and study flight of this crate evaluates through
//! (docs/tuning.md §11): a [`Search`] proposes batches of points, the executor ([`execute`]) evaluates each
//! batch in parallel on a [`Problem`] with exact pruning, tells the search the results, reports
//! to an [`Observer`] and stops with a [`Termination`] (data, not control flow).
//!
//! # Exact pruning
//!
//! A candidate's flight is stopped once its lower bound of J ([`crate::CostWeights::lower_bound`])
//! exceeds the **stop threshold** of its batch, fixed before the batch starts (so no candidate's
//! fate depends on thread timing: the same result for any `jobs`):
//!
//! - `keep` = k: the k-th lowest J among the completed candidates of the earlier batches (the
//!   incumbent for k = 1; the k kept for a study's Pareto flights);
//! - a search that selects the μ best of each batch ([`Search::selects`], CMA-ES) also needs the
//!   μ-th lowest J of the batch; its stop threshold is the larger of the k-th lowest and the
//!   search's own estimate ([`Search::threshold_hint`]: for CMA-ES the μ-th lowest J of its
//!   previous generation; none at the first generation of a run, which is flown unpruned).
//!
//! After the batch, any pruned candidate whose bound is not above the thresholds that decide the
//! selection — the k-th lowest completed J over every batch so far, the μ-th lowest J of this
//! batch — is flown again, whole, until none is left; a flight is deterministic, so that flight is
//! the one an unpruned search makes. A candidate that stays pruned has J ≥ bound > threshold: k
//! completed candidates (μ of the batch) are strictly better, so it is in no kept set and changes
//! no selection. For a fixed list (LHS, random, grid) the k-th lowest only falls, so nothing is
//! ever flown again.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::cost::Evaluation;
use crate::error::{Result, TuneError};

/// Candidates of one batch of a fixed list when pruning (the thresholds are those at its start).
pub const PRUNE_BATCH: usize = 16;

/// What the executor evaluates: one point at a time, stopped above `threshold` or when `stop` is
/// raised (`None`: interrupted, nothing to record).
pub trait Problem: Sync {
    /// Evaluates point `index` at `values` (see the trait docs).
    fn evaluate(
        &self,
        index: usize,
        values: &[f64],
        threshold: f64,
        stop: &AtomicBool,
    ) -> Option<Evaluation>;
}

/// A search: it proposes batches and learns from their results.
pub trait Search {
    /// The next batch of points (each a value per dimension), or `None` when the search is over.
    fn ask(&mut self) -> Option<Vec<Vec<f64>>>;
    /// The evaluated batch, in the order it was asked (a pruned candidate's cost is its bound).
    fn tell(&mut self, batch: &[Evaluation]);
    /// How many of each batch's lowest J the search uses in full (0: none, the candidates are
    /// fixed in advance).
    fn selects(&self) -> usize {
        0
    }
    /// For a search that selects ([`Search::selects`]): the J it expects the μ-th best of the next
    /// batch to beat (e.g. the μ-th lowest of its previous generation), the batch's stop threshold
    /// (`None`: no pruning in that batch, e.g. at the first generation of a run).
    fn threshold_hint(&self) -> Option<f64> {
        None
    }
    /// Why [`Search::ask`] returned `None` (for the record).
    fn finished(&self) -> String {
        "every candidate evaluated".into()
    }
}

/// Progress of an execution.
pub trait Observer {
    /// After each batch: the evaluations so far (in candidate order) and the batch's range.
    fn batch(&mut self, all: &[Evaluation], batch: std::ops::Range<usize>);
}

/// An observer that sees nothing.
pub struct Silent;

impl Observer for Silent {
    fn batch(&mut self, _: &[Evaluation], _: std::ops::Range<usize>) {}
}

/// Why an execution ended.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case", tag = "kind", content = "reason")]
pub enum Termination {
    /// The search had nothing more to propose (a fixed list is done, or the search converged).
    Finished(String),
    /// The evaluation budget is spent.
    Budget,
    /// The stop flag was raised: the candidates evaluated before it are kept.
    Interrupted,
}

/// How the executor runs.
#[derive(Debug, Clone, Copy)]
pub struct ExecOptions<'a> {
    /// Threads (≥ 1; the result does not depend on it).
    pub jobs: usize,
    /// Keep the k best exact (k ≥ 1 prunes; 0: no pruning).
    pub keep: usize,
    /// At most this many evaluations.
    pub budget: usize,
    /// Raised to stop (between and inside flights).
    pub stop: &'a AtomicBool,
}

/// What an execution produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Execution {
    /// Every evaluated candidate, in candidate order.
    pub evaluations: Vec<Evaluation>,
    /// Why it ended.
    pub termination: Termination,
    /// Flight time simulated, re-flights included \[s\].
    pub simulated_s: f64,
    /// Candidates flown again whole after being pruned.
    pub reflown: usize,
}

/// The k-th lowest of `costs` (k ≥ 1), or +∞ when there are fewer.
fn kth_lowest(mut costs: Vec<f64>, k: usize) -> f64 {
    if k == 0 || costs.len() < k {
        return f64::INFINITY;
    }
    costs.sort_by(f64::total_cmp);
    costs[k - 1]
}

/// The J of the completed, unpruned, not failed evaluations (what the k kept are chosen from).
fn completed_costs<'a>(e: impl Iterator<Item = &'a Evaluation>) -> Vec<f64> {
    e.filter(|e| !e.pruned() && !e.cost.failed && e.outcome.completed())
        .map(|e| e.cost.total)
        .collect()
}

/// The executor's own pool for `jobs` > 1 threads (`None`: one thread flies in the calling thread).
fn thread_pool(jobs: usize) -> Result<Option<rayon::ThreadPool>> {
    let pool = if jobs > 1 {
        Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(jobs)
                .build()
                .map_err(|e| TuneError::ThreadPool {
                    jobs,
                    reason: e.to_string(),
                })?,
        )
    } else {
        None
    };
    Ok(pool)
}

/// The stop threshold of a batch, fixed before it starts (module docs; +∞ with `keep` = 0: no
/// pruning).
fn batch_threshold(all: &[Evaluation], search: &dyn Search, keep: usize, mu: usize) -> f64 {
    if keep == 0 {
        f64::INFINITY
    } else {
        let k = kth_lowest(completed_costs(all.iter()), keep);
        if mu > 0 {
            search.threshold_hint().map_or(f64::INFINITY, |h| h.max(k))
        } else {
            k
        }
    }
}

/// The bound up to which a pruned candidate of `batch` could still be selected: the larger of the
/// k-th lowest completed J over every batch so far and, for a search that selects μ, the μ-th
/// lowest exact J of the batch.
fn selection_threshold(all: &[Evaluation], batch: &[Evaluation], keep: usize, mu: usize) -> f64 {
    let k = kth_lowest(completed_costs(all.iter().chain(batch.iter())), keep);
    let m = if mu > 0 {
        let exact: Vec<f64> = batch
            .iter()
            .filter(|e| !e.pruned())
            .map(|e| e.cost.total)
            .collect();
        kth_lowest(exact, mu)
    } else {
        f64::NEG_INFINITY
    };
    k.max(m)
}

/// Runs `search` on `problem` (module docs).
pub fn execute(
    problem: &dyn Problem,
    search: &mut dyn Search,
    options: ExecOptions<'_>,
    observer: &mut dyn Observer,
) -> Result<Execution> {
    if options.jobs == 0 {
        return Err(TuneError::Study("jobs must be at least 1".into()));
    }
    // one thread: the calling thread flies the batch itself (no pool of its own, so that searches
    // run side by side on an outer pool, as the study's seeds do, never nest one pool in another)
    let pool = thread_pool(options.jobs)?;
    let mut all: Vec<Evaluation> = Vec::new();
    let mut simulated_s = 0.0;
    let mut reflown = 0;
    let one = |&(i, ref p): &(usize, Vec<f64>), threshold: f64| -> Option<Evaluation> {
        if options.stop.load(Ordering::Relaxed) {
            return None;
        }
        problem.evaluate(i, p, threshold, options.stop)
    };
    let fly = |points: &[(usize, Vec<f64>)], threshold: f64| -> Vec<Option<Evaluation>> {
        match &pool {
            Some(pool) => pool.install(|| points.par_iter().map(|x| one(x, threshold)).collect()),
            None => points.iter().map(|x| one(x, threshold)).collect(),
        }
    };
    let termination = loop {
        if options.stop.load(Ordering::Relaxed) {
            break Termination::Interrupted;
        }
        if all.len() >= options.budget {
            break Termination::Budget;
        }
        let Some(mut points) = search.ask() else {
            break Termination::Finished(search.finished());
        };
        // asked after `ask`: a search may change its selection size between batches (a restart)
        let mu = search.selects();
        points.truncate(options.budget - all.len());
        let start = all.len();
        let indexed: Vec<(usize, Vec<f64>)> = points
            .into_iter()
            .enumerate()
            .map(|(j, p)| (start + j, p))
            .collect();
        let threshold = batch_threshold(&all, &*search, options.keep, mu);
        let flown = fly(&indexed, threshold);
        if flown.iter().any(Option::is_none) {
            // interrupted: keep what finished, in order
            all.extend(flown.into_iter().flatten());
            break Termination::Interrupted;
        }
        let mut batch: Vec<Evaluation> = flown.into_iter().flatten().collect();
        simulated_s += batch.iter().map(|e| e.simulated_s).sum::<f64>();
        // fly again whole every pruned candidate that could still be selected
        loop {
            let needed = selection_threshold(&all, &batch, options.keep, mu);
            let again: Vec<(usize, Vec<f64>)> = batch
                .iter()
                .filter(|e| e.pruned() && e.cost.total <= needed)
                .map(|e| (e.index, indexed[e.index - start].1.clone()))
                .collect();
            if again.is_empty() {
                break;
            }
            let redone = fly(&again, f64::INFINITY);
            if redone.iter().any(Option::is_none) {
                all.extend(batch);
                return Ok(Execution {
                    evaluations: all,
                    termination: Termination::Interrupted,
                    simulated_s,
                    reflown,
                });
            }
            for e in redone.into_iter().flatten() {
                simulated_s += e.simulated_s;
                reflown += 1;
                let slot = e.index - start;
                batch[slot] = e;
            }
        }
        search.tell(&batch);
        all.extend(batch);
        observer.batch(&all, start..all.len());
    };
    Ok(Execution {
        evaluations: all,
        termination,
        simulated_s,
        reflown,
    })
}

/// A list of points fixed in advance (LHS, random, a grid, the flights of a study), asked in
/// batches of `batch`.
pub struct FixedList {
    points: Vec<Vec<f64>>,
    next: usize,
    batch: usize,
}

impl FixedList {
    /// The list, in batches of `batch` (≥ 1; the whole list in one batch with `usize::MAX`).
    pub fn new(points: Vec<Vec<f64>>, batch: usize) -> Self {
        FixedList {
            points,
            next: 0,
            batch: batch.max(1),
        }
    }
}

impl Search for FixedList {
    fn ask(&mut self) -> Option<Vec<Vec<f64>>> {
        if self.next >= self.points.len() {
            return None;
        }
        let end = self.next.saturating_add(self.batch).min(self.points.len());
        let out = self.points[self.next..end].to_vec();
        self.next = end;
        Some(out)
    }
    fn tell(&mut self, _batch: &[Evaluation]) {}
}

/// A progress bar on stderr (hidden when `show` is false), with the best J so far.
pub struct Bar {
    bar: indicatif::ProgressBar,
}

impl Bar {
    /// A bar of `len` steps labelled `label`.
    pub fn new(len: usize, label: &str, show: bool) -> Self {
        use indicatif::{ProgressBar, ProgressStyle};
        let bar = if show {
            let style = ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} {elapsed_precise} eta {eta} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
            ProgressBar::new(len as u64)
                .with_style(style)
                .with_prefix(label.to_string())
        } else {
            ProgressBar::hidden()
        };
        Bar { bar }
    }
}

impl Observer for Bar {
    fn batch(&mut self, all: &[Evaluation], batch: std::ops::Range<usize>) {
        self.bar.inc(batch.len() as u64);
        let best = all
            .iter()
            .filter(|e| !e.pruned())
            .map(|e| e.cost.total)
            .fold(f64::INFINITY, f64::min);
        let pruned = all.iter().filter(|e| e.pruned()).count();
        self.bar
            .set_message(format!("best J = {best:.4}, {pruned} pruned"));
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
