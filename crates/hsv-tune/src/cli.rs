//! Command-line arguments and entry points of `hsv tune` and `hsv sweep` (the `hsv` binary of
//! `hsv-cli` mounts them as subcommands).

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;

use anyhow::{Context, Result, bail};
use clap::Args;

use crate::cost::CostKind;
use crate::sample::SearchMethod;
use crate::search::Termination;
use crate::space::{GridSpec, ParamSpec};
use crate::study::{Evaluation, stderr_is_terminal};
use crate::sweep::{SweepOptions, SweepRecord, sweep_with};
use crate::tune::{
    Control, MAX_WIDENINGS, TuneOptions, TuneRecord, edge_report, tune_controlled,
    tune_widening_controlled, write_round_records, write_tuned_scenario,
};

/// Arguments of `hsv tune`.
///
/// Search methods (`--method`): `lhs` (Latin hypercube, the default), `random` (independent
/// uniform draws) — both fixed lists of `--budget` candidates drawn up front — and `cmaes`
/// (CMA-ES with IPOP restarts in the box's unit coordinates, generation by generation, `--budget`
/// candidates in all). Every method is deterministic for a seed, whatever `--jobs`.
///
/// Exact pruning (on unless `--no-prune`): a candidate's flight stops as soon as a lower bound of
/// its final J exceeds the best J known when its batch started; it is recorded as `pruned` with
/// that bound and the time it was stopped. The best candidate is the one the unpruned search
/// finds (docs/tuning.md §11).
#[derive(Debug, Clone, Args)]
#[command(
    after_help = "Search methods (--method): lhs (Latin hypercube, the default), random, cmaes \
                  (CMA-ES with IPOP restarts). Exact pruning (on unless --no-prune): a candidate's \
                  flight stops once a lower bound of its J exceeds the threshold of its batch (the \
                  best J known when the batch started; for CMA-ES also the J its selection needs); \
                  it is recorded as `pruned` with that bound and the time it stopped. The best \
                  candidate is the one the unpruned search finds. Exit status: 0; 1 when no \
                  candidate completed its run; 130 when interrupted (every finished candidate is \
                  in the search record, no tuned scenario is written). docs/tuning.md §11"
)]
pub struct TuneArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// A dimension of the search box, e.g. --param controller.smpc.h.t-s=2:30:log (repeatable).
    #[arg(long = "param", value_name = "KEY=LO:HI[:log]", required = true, value_parser = parse_param)]
    pub params: Vec<ParamSpec>,
    /// Number of candidates, all evaluated.
    #[arg(long, default_value_t = 64)]
    pub budget: usize,
    /// Search method: lhs (Latin hypercube), random, or cmaes (CMA-ES with IPOP restarts).
    #[arg(long, value_enum, default_value_t = SearchMethod::LatinHypercube)]
    pub method: SearchMethod,
    /// Fly every candidate to its end (no exact pruning; the selection is the same either way).
    #[arg(long)]
    pub no_prune: bool,
    /// Judge every completed candidate against the flight floors (no limit cycle, delay margin ≥ 2
    /// control periods, disk margin α ≥ 2/3 at each input; docs/tuning.md §12): a candidate that
    /// misses one costs J + 10⁵ and ranks after every one that meets them.
    #[arg(long)]
    pub feasibility: bool,
    /// Seed of the candidate generator.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Threads (default: available parallelism); the result does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override a scenario key for every candidate, e.g. --set run.t-final-s=60 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Tuned scenario to write (default: results/tune/STEM.tuned.toml, STEM the scenario file
    /// stem); the search record goes beside it with extension .search.csv.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Rows of the table of best candidates.
    #[arg(long, default_value_t = 5)]
    pub show: usize,
    /// The cost: `smooth` (tracking, saturation and RMS input rates) or `tracking` (the first
    /// tuning's cost, without the rate terms); docs/tuning.md.
    #[arg(long, value_enum, default_value_t = CostKind::Smooth)]
    pub cost: CostKind,
    /// While a best value sits within 2 % of a box edge, widen that edge by the box's span (in its
    /// scale) and search again with the same budget and seed, up to --max-widenings times or a value
    /// the scenario validation rejects.
    #[arg(long)]
    pub widen: bool,
    /// Most widenings with --widen.
    #[arg(long, default_value_t = MAX_WIDENINGS, requires = "widen")]
    pub max_widenings: usize,
}

/// Arguments of `hsv sweep`.
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// A grid axis, n evenly spaced values from a to b, e.g. --param controller.smpc.h.t-s=2:10:9
    /// (once or twice).
    #[arg(long = "param", value_name = "KEY=A:B:N", required = true, value_parser = parse_grid)]
    pub params: Vec<GridSpec>,
    /// Threads (default: available parallelism); the result does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Override a scenario key for every point (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// CSV to write (default: results/sweep/STEM.KEYS.csv, STEM the scenario file stem, KEYS the
    /// last two segments of each key).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The cost: `smooth` (tracking, saturation and RMS input rates) or `tracking` (without the
    /// rate terms); docs/tuning.md.
    #[arg(long, value_enum, default_value_t = CostKind::Smooth)]
    pub cost: CostKind,
}

fn parse_param(s: &str) -> Result<ParamSpec, crate::TuneError> {
    ParamSpec::parse(s)
}

fn parse_grid(s: &str) -> Result<GridSpec, crate::TuneError> {
    GridSpec::parse(s)
}

fn jobs(j: Option<usize>) -> usize {
    j.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

fn stem(p: &Path) -> String {
    p.file_stem()
        .map_or_else(|| "scenario".into(), |s| s.to_string_lossy().into_owned())
}

/// The last two segments of a key (`controller.smpc.h.t-s` → `h.t-s`), for narrow tables.
pub fn short_key(key: &str) -> String {
    let parts: Vec<&str> = key.split('.').collect();
    parts[parts.len().saturating_sub(2)..].join(".")
}

fn ended(e: &Evaluation) -> String {
    if e.outcome.completed() {
        "completed".to_string()
    } else {
        format!("{}@{:.1}s", e.outcome.termination, e.outcome.t_end_s)
    }
}

/// A table of evaluations: index, cost, termination, RMSE e_V, e_h, RMS s_h, saturation, RMS input
/// rates, values.
pub fn evaluation_table(keys: &[String], rows: &[&Evaluation], rank: bool) -> String {
    let mut s = String::new();
    let widths: Vec<usize> = keys.iter().map(|k| short_key(k).len().max(10)).collect();
    let ended_width = rows
        .iter()
        .map(|e| ended(e).len())
        .max()
        .unwrap_or(0)
        .max(9);
    if rank {
        s.push_str(&format!("{:>4} ", "rank"));
    }
    s.push_str(&format!(
        "{:>5} {:>12} {:<ew$} {:>12} {:>11} {:>11} {:>7} {:>7} {:>9} {:>9}",
        "cand",
        "cost J",
        "ended",
        "rmse_eV",
        "rmse_eh",
        "rms_sh",
        "sat_phi",
        "sat_de",
        "rms_phi'",
        "rms_de'",
        ew = ended_width
    ));
    for (k, w) in keys.iter().zip(&widths) {
        s.push_str(&format!(" {:>w$}", short_key(k)));
    }
    s.push('\n');
    for (r, e) in rows.iter().enumerate() {
        if rank {
            s.push_str(&format!("{:>4} ", r + 1));
        }
        let nan = f64::NAN;
        let (ev, eh, sh, sp, sd, rp, rd) = match &e.outcome.metrics {
            Some(m) => (
                m.rmse_e_v_ft_s,
                m.rmse_e_h_ft,
                m.rms_s_h_ft,
                m.phi_saturated_fraction,
                m.delta_e_saturated_fraction,
                m.rms_phi_rate_per_s,
                m.rms_delta_e_rate_deg_s,
            ),
            None => (nan, nan, nan, nan, nan, nan, nan),
        };
        let cost = if e.cost.total.abs() < 1e5 {
            format!("{:.5}", e.cost.total)
        } else {
            format!("{:.5e}", e.cost.total)
        };
        s.push_str(&format!(
            "{:>5} {:>12} {:<ew$} {:>12.4e} {:>11.4e} {:>11.4e} {:>6.2}% {:>6.2}% {:>9.4} {:>9.4}",
            e.index,
            cost,
            ended(e),
            ev,
            eh,
            sh,
            100.0 * sp,
            100.0 * sd,
            rp,
            rd,
            ew = ended_width
        ));
        for (x, w) in e.values.iter().zip(&widths) {
            s.push_str(&format!(" {:>w$.5}", x));
        }
        s.push('\n');
    }
    s
}

/// Standard output that stops printing, quietly, once its reader has gone (`hsv tune … | head -1`:
/// a write fails with [`std::io::ErrorKind::BrokenPipe`]); any other write error is an error. The
/// commands write their files before they print, so a closed pipe loses nothing but the text.
#[derive(Debug, Default)]
pub struct Stdout {
    gone: bool,
}

impl Stdout {
    /// A standard output whose reader is (so far) there.
    pub fn new() -> Self {
        Stdout::default()
    }

    /// Whether the reader has gone (nothing more is printed).
    pub fn gone(&self) -> bool {
        self.gone
    }

    /// Prints `text` as it is (nothing once the reader has gone).
    pub fn print(&mut self, text: &str) -> Result<()> {
        use std::io::Write;
        if self.gone {
            return Ok(());
        }
        let mut out = std::io::stdout().lock();
        match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
            Ok(()) => Ok(()),
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => {
                self.gone = true;
                Ok(())
            }
            Err(e) => Err(e).context("writing to standard output"),
        }
    }

    /// Prints `text` and a newline.
    pub fn line(&mut self, text: &str) -> Result<()> {
        self.print(&format!("{text}\n"))
    }
}

/// The exit code of `hsv tune` when its stop flag was raised (SIGTERM, Ctrl-C): 128 + SIGINT, as
/// `hsv campaign` (docs/outputs.md).
pub const EXIT_INTERRUPTED: u8 = 130;

/// `hsv tune`: search, write the tuned scenario and the search record, then print the best
/// candidates.
///
/// Exit code 0 when the best candidate completed the run, 1 when none did (the record is written
/// anyway; the tuned scenario is not), [`EXIT_INTERRUPTED`] when interrupted. See
/// [`tune_cmd_with`].
pub fn tune_cmd(args: TuneArgs) -> Result<ExitCode> {
    tune_cmd_with(args, Arc::new(AtomicBool::new(false)))
}

/// How a search ended, for what `hsv tune` writes and prints.
enum Ending {
    Interrupted(PathBuf),
    NoneCompleted(PathBuf),
    Tuned(crate::tune::TunedFiles),
}

/// Writes the files of a finished search: the search record when it was interrupted or nothing
/// completed, else the tuned scenario with its records.
fn write_ending(args: &TuneArgs, out: &Path, record: &TuneRecord) -> Result<Ending> {
    let ending = if record.termination == Termination::Interrupted {
        let csv = crate::tune::search_csv_path(out);
        record.to_csv(&csv)?;
        write_round_records(out, record)?;
        Ending::Interrupted(csv)
    } else if !record.best().outcome.completed() {
        let csv = crate::tune::search_csv_path(out);
        record.to_csv(&csv)?;
        write_round_records(out, record)?;
        Ending::NoneCompleted(csv)
    } else {
        Ending::Tuned(
            write_tuned_scenario(&args.scenario, out, &record.best_values(), record)
                .with_context(|| format!("writing {}", out.display()))?,
        )
    };
    Ok(ending)
}

/// Prints how the search ended (the files written, the best values, the edges): the exit code.
fn print_ending(stdout: &mut Stdout, ending: Ending, record: &TuneRecord) -> Result<ExitCode> {
    let best = record.best();
    match ending {
        Ending::Interrupted(csv) => {
            stdout.line(&format!(
                "interrupted: {} of {} candidates evaluated, kept in the search record {}; no tuned scenario written",
                record.candidates.len(),
                record.budget,
                csv.display()
            ))?;
            Ok(ExitCode::from(EXIT_INTERRUPTED))
        }
        Ending::NoneCompleted(csv) => {
            for l in edge_report(record) {
                stdout.line(&l)?;
            }
            stdout.line(&format!(
                "no candidate completed the run (best: {}); search record: {}",
                best.outcome.reason,
                csv.display()
            ))?;
            stdout.line("no tuned scenario written")?;
            Ok(ExitCode::from(1))
        }
        Ending::Tuned(files) => {
            stdout.line("best values:")?;
            for (k, x) in record.best_values() {
                stdout.line(&format!("  {k} = {x}"))?;
            }
            for l in edge_report(record) {
                stdout.line(&l)?;
            }
            stdout.line(&format!("tuned scenario  {}", files.scenario.display()))?;
            stdout.line(&format!("search record   {}", files.search_csv.display()))?;
            for w in &record.widenings {
                stdout.line(&format!(
                    "round {} record  {}",
                    w.round,
                    crate::tune::round_csv_path(&files.scenario, w.round).display()
                ))?;
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// [`tune_cmd`] with a stop flag (raised by a signal handler, say): once it is raised the flights
/// in progress stop, the candidates that finished before are written to the search record (every
/// one of them, pruned ones with their bound), no tuned scenario is written, the output's first
/// line says `interrupted` and the exit code is [`EXIT_INTERRUPTED`] (130).
///
/// Every file is written before anything is printed, and printing stops quietly when standard
/// output is a closed pipe ([`Stdout`]).
pub fn tune_cmd_with(args: TuneArgs, stop: Arc<AtomicBool>) -> Result<ExitCode> {
    let options = TuneOptions {
        budget: args.budget,
        seed: args.seed,
        method: args.method,
        jobs: jobs(args.jobs),
        progress: stderr_is_terminal(),
        weights: args.cost.weights(),
    };
    let control = Control {
        prune: !args.no_prune,
        keep: 1,
        stop: stop.clone(),
        floors: args
            .feasibility
            .then_some(crate::feasibility::Floors::DEFAULT),
    };
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("results/tune").join(format!("{}.tuned.toml", stem(&args.scenario)))
    });
    let started = std::time::Instant::now();
    let record = if args.widen {
        tune_widening_controlled(
            &args.scenario,
            &args.overrides,
            &args.params,
            &options,
            args.max_widenings,
            &control,
        )
    } else {
        tune_controlled(
            &args.scenario,
            &args.overrides,
            &args.params,
            &options,
            &control,
        )
    };
    let mut stdout = Stdout::new();
    let record = match record {
        Ok(r) => r,
        Err(e) if stop.load(std::sync::atomic::Ordering::Relaxed) => {
            // interrupted before any candidate finished: nothing to write
            stdout.line(&format!(
                "interrupted: no candidate of {} finished ({e})",
                args.scenario.display()
            ))?;
            return Ok(ExitCode::from(EXIT_INTERRUPTED));
        }
        Err(e) => return Err(e).with_context(|| format!("tuning {}", args.scenario.display())),
    };
    let wall = started.elapsed().as_secs_f64();
    // the files first: a reader that goes away early loses only text
    let ending = write_ending(&args, &out, &record)?;
    let keys: Vec<String> = args.params.iter().map(|p| p.key.clone()).collect();
    stdout.line(&format!(
        "{} {} with {} {} candidates (seed {}, {} threads) in {:.1} s: {} completed, {} pruned ({:.0} s of flight simulated)",
        if matches!(ending, Ending::Interrupted(_)) {
            "interrupted: tuned"
        } else {
            "tuned"
        },
        args.scenario.display(),
        record.candidates.len(),
        record.method,
        record.seed,
        options.jobs,
        wall,
        record.completed(),
        record.pruned(),
        record.simulated_s
    ))?;
    stdout.line(&format!("cost: {}", record.weights.describe()))?;
    let ranked = record.ranked();
    let shown: Vec<&Evaluation> = ranked.iter().take(args.show).copied().collect();
    stdout.print(&evaluation_table(&keys, &shown, true))?;
    print_ending(&mut stdout, ending, &record)
}

/// `hsv sweep`: evaluate a grid, print its metrics table, write a CSV. Exit code 0.
pub fn sweep_cmd(args: SweepArgs) -> Result<ExitCode> {
    sweep_to_csv(&args)?;
    Ok(ExitCode::SUCCESS)
}

/// Runs the sweep of `args`, prints its table and writes the CSV; returns the CSV's path.
pub fn sweep_to_csv(args: &SweepArgs) -> Result<PathBuf> {
    if args.params.len() > 2 {
        bail!(
            "a sweep takes one or two --param KEY=a:b:n, found {}",
            args.params.len()
        );
    }
    let options = SweepOptions {
        jobs: jobs(args.jobs),
        progress: stderr_is_terminal(),
        weights: args.cost.weights(),
    };
    let record: SweepRecord = sweep_with(&args.scenario, &args.overrides, &args.params, &options)
        .with_context(|| format!("sweeping {}", args.scenario.display()))?;
    let out = args.out.clone().unwrap_or_else(|| {
        let tail: Vec<String> = args.params.iter().map(|g| short_key(&g.key)).collect();
        PathBuf::from("results/sweep").join(format!(
            "{}.{}.csv",
            stem(&args.scenario),
            tail.join("__")
        ))
    });
    record
        .to_csv(&out)
        .with_context(|| format!("writing {}", out.display()))?;
    let keys: Vec<String> = args.params.iter().map(|g| g.key.clone()).collect();
    let rows: Vec<&Evaluation> = record.points.iter().collect();
    let mut stdout = Stdout::new();
    stdout.line(&format!(
        "swept {} over {} points ({}), {} completed",
        args.scenario.display(),
        record.points.len(),
        args.params
            .iter()
            .map(|g| g.to_string())
            .collect::<Vec<_>>()
            .join(" × "),
        record
            .points
            .iter()
            .filter(|e| e.outcome.completed())
            .count()
    ))?;
    stdout.line(&format!("cost: {}", record.weights.describe()))?;
    stdout.print(&evaluation_table(&keys, &rows, false))?;
    stdout.line(&format!("sweep record    {}", out.display()))?;
    Ok(out)
}
