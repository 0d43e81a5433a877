//! `hsv report [--manifest scenarios/report.toml] [--out docs] [--quick] [--jobs J]`: runs every
//! case × method of the manifest, and writes the paper's tables (paper §5, Tables 4–6, with the
//! paper's values beside ours) and figures (Figures 2–13) as `OUT/results.md`,
//! `OUT/results.json` and `OUT/figures/figN-….{svg,png}`.
//!
//! Reproducible: the output depends only on the manifest, the scenarios and the code (no dates, no
//! wall times in the generated files; runs are deterministic and seeded). `--quick` shortens every
//! run to 450 s (still covering the 300–400 s windows of Cases 2–3) and the seed study to three
//! seeds, for CI.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use anyhow::{Context, Result};
use clap::Args;
use hsv_report::{Table, figures, markdown_table, render};
use hsv_scenario::{Metrics, RunOutput, Settings, Termination, load_scenario};
use serde::{Deserialize, Serialize};

use crate::plots::trace_table;

/// Arguments of `hsv report`.
#[derive(Args)]
pub struct ReportArgs {
    /// The report manifest.
    #[arg(long, default_value = "scenarios/report.toml")]
    pub manifest: PathBuf,
    /// Output folder: results.md, results.json and figures/ go there.
    #[arg(long, default_value = "docs")]
    pub out: PathBuf,
    /// Reduced mode for CI: 450 s runs, three seeds in the seed study.
    #[arg(long)]
    pub quick: bool,
    /// Threads (default: available parallelism); the output does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
}

/// A method: a label and how it changes the case's scenario.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct MethodFile {
    /// Legend and table label.
    label: String,
    /// `--set` overrides applied to the case's scenario.
    #[serde(default)]
    set: Vec<String>,
    /// A scenario of the method's own per case id (replaces the case's scenario).
    #[serde(default)]
    scenarios: BTreeMap<String, PathBuf>,
    /// A scenario whose control tables (`[controller]`, `[observer]`) replace the case's own in
    /// every case (`hsv_tune::procedure::compose`): the same controller on every case's plant.
    #[serde(default)]
    control: Option<PathBuf>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct FigureSpec {
    /// The paper's figure number.
    number: u32,
    /// What the figure shows.
    kind: FigureKind,
}

/// The figure kinds of a manifest (`kind = "…"`); any other is rejected when the manifest is read,
/// with its line and these names.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
enum FigureKind {
    /// `figures::velocity_tracking`.
    Velocity,
    /// `figures::altitude_tracking`.
    Altitude,
    /// `figures::sliding_surfaces`.
    Surfaces,
    /// `figures::inputs`.
    Inputs,
    /// `figures::disturbance_estimates`.
    Estimates,
}

/// The manifest's name of the kind (also part of the figure's file name).
impl std::fmt::Display for FigureKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::Velocity => "velocity",
            Self::Altitude => "altitude",
            Self::Surfaces => "surfaces",
            Self::Inputs => "inputs",
            Self::Estimates => "estimates",
        })
    }
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct PaperRow {
    method: String,
    rmse_e_v_ft_s: Option<f64>,
    rmse_e_h_ft: Option<f64>,
    rms_s_h: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct CaseFile {
    id: String,
    title: String,
    scenario: PathBuf,
    /// `--set` overrides that make the case of its scenario (a variant without a file of its own:
    /// actuators, a control period, noise), applied before every method's.
    #[serde(default)]
    set: Vec<String>,
    paper_table: Option<u32>,
    methods: Vec<String>,
    #[serde(default)]
    figure_methods: Vec<String>,
    #[serde(default)]
    figures: Vec<FigureSpec>,
    #[serde(default)]
    paper: Vec<PaperRow>,
    #[serde(default)]
    notes: String,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct SeedSpread {
    case: String,
    method: String,
    seeds: Vec<u64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "kebab-case")]
struct Manifest {
    methods: BTreeMap<String, MethodFile>,
    cases: Vec<CaseFile>,
    seed_spread: Option<SeedSpread>,
}

/// One run to make.
struct Job {
    case: usize,
    method: String,
    seed: Option<u64>,
    scenario: PathBuf,
    control: Option<PathBuf>,
    set: Vec<String>,
    keep_trace: bool,
}

/// What a run gave.
struct Done {
    metrics: Metrics,
    termination: Termination,
    t_final: f64,
    table: Option<Table>,
}

#[derive(Serialize)]
struct RunRecord<'a> {
    case: &'a str,
    method: &'a str,
    label: &'a str,
    seed: Option<u64>,
    termination: String,
    ended_at_s: f64,
    metrics: hsv_scenario::metrics::MetricsRecord,
}

impl<'a> RunRecord<'a> {
    fn new(manifest: &'a Manifest, j: &'a Job, d: &Done) -> Self {
        RunRecord {
            case: &manifest.cases[j.case].id,
            method: &j.method,
            label: &manifest.methods[&j.method].label,
            seed: j.seed,
            termination: d.termination.reason(),
            ended_at_s: d.termination.time(d.t_final),
            metrics: (&d.metrics).into(),
        }
    }
}

const QUICK_T_FINAL_S: f64 = 450.0;
const QUICK_SEEDS: usize = 3;
/// Figures show every n-th recorded row (0.1 s at the default 0.01 s record period).
const FIGURE_DECIMATION: usize = 10;

/// Reads a report manifest with the scenario layer's reader and checker: every structural problem
/// (unknown key with a suggestion, wrong type, unknown figure kind) located at its line, and the
/// cross-references (methods of a case, the seed spread) checked at their keys, all together.
fn load_manifest(path: &Path) -> Result<Manifest> {
    let text = hsv_scenario::parse::read_input_text(path)?;
    let invalid = |problems| hsv_scenario::LoadError::Invalid {
        path: path.to_path_buf(),
        problems,
    };
    let (m, doc): (Manifest, toml::Table) =
        hsv_scenario::parse::deserialize_all(&text, &[]).map_err(invalid)?;
    let mut c = hsv_scenario::Checks::new(Some(&text), Some(&doc));
    let known = m.methods.keys().cloned().collect::<Vec<_>>().join(", ");
    let mut ids: BTreeMap<&str, usize> = BTreeMap::new();
    let mut numbers: BTreeMap<u32, (usize, usize)> = BTreeMap::new();
    for (i, case) in m.cases.iter().enumerate() {
        // the id is part of the figures' file names
        c.path_component(&format!("cases[{i}].id"), &case.id);
        if let Some(first) = ids.insert(&case.id, i) {
            c.push(
                &format!("cases[{i}].id"),
                format!("duplicate case id `{}` (also cases[{first}].id)", case.id),
            );
        }
        for (j, f) in case.figures.iter().enumerate() {
            if let Some((fi, fj)) = numbers.insert(f.number, (i, j)) {
                c.push(
                    &format!("cases[{i}].figures[{j}].number"),
                    format!(
                        "duplicate figure number {} (also cases[{fi}].figures[{fj}].number)",
                        f.number
                    ),
                );
            }
        }
        for (j, id) in case.methods.iter().enumerate() {
            if case.methods[..j].contains(id) {
                c.push(
                    &format!("cases[{i}].methods"),
                    format!("case `{}` names method `{id}` twice", case.id),
                );
            }
            if !m.methods.contains_key(id) {
                c.push(
                    &format!("cases[{i}].methods"),
                    format!(
                        "case `{}` names method `{id}`, which is not in [methods] (known: {known})",
                        case.id
                    ),
                );
            }
        }
        for id in &case.figure_methods {
            if !case.methods.contains(id) {
                c.push(
                    &format!("cases[{i}].figure-methods"),
                    format!(
                        "case `{}`: figure method `{id}` is not among the case's methods",
                        case.id
                    ),
                );
            }
        }
    }
    if let Some(s) = &m.seed_spread {
        let ok = m
            .cases
            .iter()
            .any(|c| c.id == s.case && c.methods.contains(&s.method));
        if !ok {
            c.push(
                "seed-spread",
                format!(
                    "names case `{}` / method `{}`, not a run of the manifest",
                    s.case, s.method
                ),
            );
        }
    }
    if !c.problems().is_empty() {
        return Err(invalid(c.take_problems()).into());
    }
    Ok(m)
}

/// A method of a manifest's case: its label, scenario and overrides.
pub(crate) struct CaseMethod {
    /// Legend and table label.
    pub(crate) label: String,
    /// The scenario (the case's, or the method's own).
    pub(crate) scenario: PathBuf,
    /// `--set` overrides.
    pub(crate) set: Vec<String>,
    /// The scenario whose control tables replace the scenario's own.
    pub(crate) control: Option<PathBuf>,
}

impl CaseMethod {
    /// The method's settings on its case, with `extra` overrides after its own.
    pub(crate) fn load(&self, extra: &[String]) -> Result<Settings> {
        let mut set = self.set.clone();
        set.extend_from_slice(extra);
        load_method(&self.scenario, self.control.as_deref(), &set)
    }
}

/// A case's scenario with a method's control tables (when it has them) and overrides.
pub(crate) fn load_method(
    scenario: &Path,
    control: Option<&Path>,
    set: &[String],
) -> Result<Settings> {
    match control {
        None => Ok(load_scenario(scenario, set)?),
        Some(c) => {
            let text = hsv_tune::procedure::compose(scenario, Some(c))?;
            hsv_scenario::parse_scenario(&text, scenario, set).with_context(|| {
                format!(
                    "{} with the controller and observers of {}",
                    scenario.display(),
                    c.display()
                )
            })
        }
    }
}

/// The methods of case `case_id` of the manifest at `path`, in the case's order.
pub(crate) fn case_methods(path: &Path, case_id: &str) -> Result<Vec<CaseMethod>> {
    let m = load_manifest(path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let Some(c) = m.cases.iter().find(|c| c.id == case_id) else {
        anyhow::bail!("{} has no case `{case_id}`", path.display());
    };
    Ok(c.methods
        .iter()
        .map(|id| {
            let method = &m.methods[id];
            CaseMethod {
                label: method.label.clone(),
                scenario: base.join(method.scenarios.get(&c.id).unwrap_or(&c.scenario)),
                set: [c.set.clone(), method.set.clone()].concat(),
                control: method.control.as_ref().map(|p| base.join(p)),
            }
        })
        .collect())
}

fn jobs_of(m: &Manifest, base: &Path, quick: bool) -> Vec<Job> {
    let mut jobs = Vec::new();
    for (ci, c) in m.cases.iter().enumerate() {
        for id in &c.methods {
            let method = &m.methods[id];
            let scenario = method.scenarios.get(&c.id).unwrap_or(&c.scenario);
            jobs.push(Job {
                case: ci,
                method: id.clone(),
                seed: None,
                scenario: base.join(scenario),
                control: method.control.as_ref().map(|p| base.join(p)),
                set: [c.set.clone(), method.set.clone()].concat(),
                keep_trace: c.figure_methods.contains(id) && !c.figures.is_empty(),
            });
        }
    }
    if let Some(s) = &m.seed_spread {
        let ci = m.cases.iter().position(|c| c.id == s.case).unwrap_or(0);
        let method = &m.methods[&s.method];
        let n = if quick {
            QUICK_SEEDS.min(s.seeds.len())
        } else {
            s.seeds.len()
        };
        for &seed in &s.seeds[..n] {
            let mut set = [m.cases[ci].set.clone(), method.set.clone()].concat();
            set.push(format!("seed={seed}"));
            jobs.push(Job {
                case: ci,
                method: s.method.clone(),
                seed: Some(seed),
                scenario: base.join(
                    method
                        .scenarios
                        .get(&s.case)
                        .unwrap_or(&m.cases[ci].scenario),
                ),
                control: method.control.as_ref().map(|p| base.join(p)),
                set,
                keep_trace: false,
            });
        }
    }
    if quick {
        for j in &mut jobs {
            j.set.push(format!("run.t-final-s={QUICK_T_FINAL_S}"));
        }
    }
    jobs
}

fn run_job(job: &Job) -> Result<(Settings, RunOutput, Option<Table>)> {
    let s = load_method(&job.scenario, job.control.as_deref(), &job.set)?;
    let out = hsv_scenario::run(&s)
        .with_context(|| format!("building the controller of {}", job.scenario.display()))?;
    let table = if job.keep_trace {
        Some(decimate(&trace_table(&out)?, FIGURE_DECIMATION)?)
    } else {
        None
    };
    Ok((s, out, table))
}

fn decimate(t: &Table, every: usize) -> Result<Table> {
    let cols: Vec<Vec<f64>> = t
        .names()
        .iter()
        .map(|n| {
            t.column(n)
                .map(|c| c.iter().step_by(every).copied().collect())
        })
        .collect::<Result<_, _>>()?;
    Ok(Table::from_columns(t.names().to_vec(), cols)?)
}

/// Flies the jobs on `threads` threads, printing each run as it ends; a job a signal stopped before
/// it began is `None`.
fn run_jobs(manifest: &Manifest, jobs: &[Job], threads: usize) -> Vec<Option<Result<Done>>> {
    let next = AtomicUsize::new(0);
    let finished = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<Done>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    std::thread::scope(|sc| {
        for _ in 0..threads {
            sc.spawn(|| {
                loop {
                    if crate::interrupt::requested() {
                        break;
                    }
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(i) else { break };
                    let t0 = Instant::now();
                    let r = run_job(job).map(|(s, out, table)| Done {
                        metrics: out.metrics.clone(),
                        termination: out.termination.clone(),
                        t_final: s.t_final,
                        table,
                    });
                    let k = finished.fetch_add(1, Ordering::Relaxed) + 1;
                    eprintln!(
                        "  [{k:>2}/{}] {} {}{} ({:.1} s)",
                        jobs.len(),
                        manifest.cases[job.case].id,
                        manifest.methods[&job.method].label,
                        job.seed.map(|s| format!(" seed {s}")).unwrap_or_default(),
                        t0.elapsed().as_secs_f64()
                    );
                    results.lock().expect("no worker panics")[i] = Some(r);
                }
            });
        }
    });
    results.into_inner().expect("no worker panics")
}

/// Renders the figures of every case into `out/figures`: the files written.
fn write_figures(
    out: &Path,
    manifest: &Manifest,
    jobs: &[Job],
    results: &[Done],
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out.join("figures"))
        .with_context(|| format!("creating {}", out.display()))?;
    let mut figure_files = Vec::new();
    for (ci, c) in manifest.cases.iter().enumerate() {
        let runs: Vec<(&str, &Table)> = c
            .figure_methods
            .iter()
            .filter_map(|id| {
                jobs.iter()
                    .zip(results)
                    .find(|(j, _)| j.case == ci && j.seed.is_none() && &j.method == id)
                    .and_then(|(_, d)| d.table.as_ref())
                    .map(|t| (manifest.methods[id].label.as_str(), t))
            })
            .collect();
        for f in &c.figures {
            let fig = match f.kind {
                FigureKind::Velocity => figures::velocity_tracking(&runs)?,
                FigureKind::Altitude => figures::altitude_tracking(&runs)?,
                FigureKind::Surfaces => figures::sliding_surfaces(&runs)?,
                FigureKind::Inputs => figures::inputs(&runs)?,
                FigureKind::Estimates => figures::disturbance_estimates(&runs)?,
            };
            let stem = out
                .join("figures")
                .join(format!("fig{:02}-{}-{}", f.number, c.id, f.kind));
            let fig = titled(fig, f.number, &c.title);
            figure_files.extend(render(&fig, &stem)?);
        }
    }
    Ok(figure_files)
}

/// `hsv report`.
pub fn report_cmd(a: ReportArgs) -> Result<ExitCode> {
    let start = Instant::now();
    let manifest = load_manifest(&a.manifest)?;
    let base = a.manifest.parent().unwrap_or(Path::new(".")).to_path_buf();
    let jobs = jobs_of(&manifest, &base, a.quick);
    // every scenario must load before anything runs or is written
    for j in &jobs {
        load_method(&j.scenario, j.control.as_deref(), &j.set).with_context(|| {
            format!(
                "case `{}`, method `{}`",
                manifest.cases[j.case].id, j.method
            )
        })?;
    }
    // one report at a time into a folder
    let _lock = hsv_scenario::output::lock_output_dir(&a.out)
        .with_context(|| format!("writing the report into {}", a.out.display()))?;
    let threads = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, jobs.len().max(1));
    eprintln!(
        "report: {} runs on {threads} threads{}",
        jobs.len(),
        if a.quick { " (quick mode)" } else { "" }
    );
    let results = run_jobs(&manifest, &jobs, threads);
    if results.iter().any(Option::is_none) {
        // stopped by a signal: the finished runs' metrics are kept beside the report, which is
        // left as it was
        return write_interrupted(&a.out, &manifest, &jobs, results);
    }
    let results: Vec<Done> = results
        .into_iter()
        .zip(&jobs)
        .map(|(r, j)| {
            r.expect("every job ran").with_context(|| {
                format!(
                    "case `{}`, method `{}`",
                    manifest.cases[j.case].id, j.method
                )
            })
        })
        .collect::<Result<_>>()?;

    let figure_files = write_figures(&a.out, &manifest, &jobs, &results)?;
    let md = markdown(
        &manifest,
        &a.manifest.display().to_string(),
        &jobs,
        &results,
        a.quick,
    );
    let records: Vec<RunRecord> = jobs
        .iter()
        .zip(&results)
        .map(|(j, d)| RunRecord::new(&manifest, j, d))
        .collect();
    let json = serde_json::to_string_pretty(&records)?;
    // the marked sections (`hsv tune-study … --results …`, `hsv margins --manifest … --results …`)
    // are kept across reports
    let mut md = md;
    let old = std::fs::read_to_string(a.out.join("results.md")).unwrap_or_default();
    for kept in marked_sections(&old) {
        md.push('\n');
        md.push_str(&kept);
    }
    for (name, text) in [("results.json", &json), ("results.md", &md)] {
        let path = a.out.join(name);
        hsv_scenario::output::write_atomic(&path, |w| w.write_all(text.as_bytes()))
            .with_context(|| format!("writing {}", path.display()))?;
    }
    // the partial record of an interrupted report is superseded
    let partial = a.out.join(INTERRUPTED_RECORD);
    match std::fs::remove_file(&partial) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
            return Err(e).with_context(|| format!("removing {}", partial.display()));
        }
        _ => {}
    }
    eprintln!(
        "report: {} runs, {} figure files, {} and {} written in {:.1} s",
        jobs.len(),
        figure_files.len(),
        a.out.join("results.md").display(),
        a.out.join("results.json").display(),
        start.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// The file an interrupted report writes the metrics of its finished runs to (in `--out`).
const INTERRUPTED_RECORD: &str = "results.interrupted.json";

/// An interrupted report: the finished runs' records (the form of `results.json`) go to
/// `OUT/results.interrupted.json`, `results.md`, `results.json` and the figures are left as they
/// were; exit code [`crate::interrupt::EXIT_INTERRUPTED`].
fn write_interrupted(
    out: &Path,
    manifest: &Manifest,
    jobs: &[Job],
    results: Vec<Option<Result<Done>>>,
) -> Result<ExitCode> {
    let done: Vec<(&Job, Done)> = jobs
        .iter()
        .zip(results)
        .filter_map(|(j, r)| Some((j, r?)))
        .map(|(j, r)| {
            r.with_context(|| {
                format!(
                    "case `{}`, method `{}`",
                    manifest.cases[j.case].id, j.method
                )
            })
            .map(|d| (j, d))
        })
        .collect::<Result<_>>()?;
    let records: Vec<RunRecord> = done
        .iter()
        .map(|(j, d)| RunRecord::new(manifest, j, d))
        .collect();
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let path = out.join(INTERRUPTED_RECORD);
    let json = serde_json::to_string_pretty(&records)?;
    hsv_scenario::output::write_atomic(&path, |w| w.write_all(json.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))?;
    eprintln!(
        "report: INTERRUPTED after {} of {} runs: their metrics in {}; results.md, results.json and the figures are unchanged",
        records.len(),
        jobs.len(),
        path.display()
    );
    Ok(ExitCode::from(crate::interrupt::EXIT_INTERRUPTED))
}

fn titled(mut fig: hsv_report::Figure, number: u32, case: &str) -> hsv_report::Figure {
    fig.title = format!("Figure {number} — {case}: {}", fig.title);
    fig
}

fn sci(v: impl Into<Option<f64>>) -> String {
    v.into().map_or_else(|| "–".into(), hsv_report::number)
}

fn pct(f: f64) -> String {
    format!("{:.2} %", 100.0 * f)
}

fn ended(d: &Done) -> String {
    match &d.termination {
        Termination::Completed => "completed".into(),
        t => format!("{} at {:.1} s", t.kind(), t.time(d.t_final)),
    }
}

/// The rows of a case's table: one per method's run on case `ci` (not the seed study's).
fn case_rows(m: &Manifest, ci: usize, jobs: &[Job], results: &[Done]) -> Vec<Vec<String>> {
    let mut rows = Vec::new();
    for (j, d) in jobs.iter().zip(results) {
        if j.case != ci || j.seed.is_some() {
            continue;
        }
        let e = &d.metrics.estimation;
        let est = |i: usize| {
            if e[i].rmse_window.is_some() {
                format!("{} / {}", sci(e[i].rmse), sci(e[i].rmse_window))
            } else {
                sci(e[i].rmse)
            }
        };
        rows.push(vec![
            m.methods[&j.method].label.clone(),
            sci(d.metrics.rmse_e_v_ft_s),
            sci(d.metrics.rmse_e_h_ft),
            sci(d.metrics.rms_s_h_ft),
            sci(d.metrics.max_abs_e_h_ft),
            pct(d.metrics.phi.saturated_fraction),
            pct(d.metrics.delta_e_deg.saturated_fraction),
            sci(d.metrics.phi.rms_rate),
            sci(d.metrics.delta_e_deg.rms_rate),
            ended(d),
            est(0),
            est(1),
            est(2),
            est(3),
        ]);
    }
    rows
}

/// The paper's values of a case as a table (nothing when the case has none).
fn push_paper_values(s: &mut String, c: &CaseFile) {
    if !c.paper.is_empty() {
        let _ = writeln!(
            s,
            "\nThe paper's values (its vehicle data differ from ours):\n"
        );
        let opt = |v: Option<f64>| v.map_or("–".to_string(), sci);
        let rows: Vec<Vec<String>> = c
            .paper
            .iter()
            .map(|p| {
                vec![
                    p.method.clone(),
                    opt(p.rmse_e_v_ft_s),
                    opt(p.rmse_e_h_ft),
                    opt(p.rms_s_h),
                ]
            })
            .collect();
        s.push_str(&markdown_table(
            &["method (paper)", "RMSE e_V", "RMSE e_h", "RMS s_h"],
            &rows,
        ));
    }
}

/// The seed study's section: mean, spread and range of its metrics over the seeds.
fn push_seed_spread(s: &mut String, m: &Manifest, sp: &SeedSpread, jobs: &[Job], results: &[Done]) {
    let vals: Vec<&Done> = jobs
        .iter()
        .zip(results)
        .filter(|(j, _)| j.seed.is_some())
        .map(|(_, d)| d)
        .collect();
    let seeds: Vec<String> = jobs
        .iter()
        .filter_map(|j| j.seed.map(|x| x.to_string()))
        .collect();
    let stat = |f: &dyn Fn(&Done) -> Option<f64>| {
        let x: Vec<f64> = vals.iter().map(|d| f(d).unwrap_or(f64::NAN)).collect();
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0);
        let (lo, hi) = x
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        vec![sci(mean), sci(var.sqrt()), sci(lo), sci(hi)]
    };
    let _ = writeln!(
        s,
        "## Seed spread: {} on {}, seeds {}\n\nThe seed draws the ELM's input weights and biases \
         (one ChaCha8 stream, channel order V, γ, α, q); everything else is fixed.\n",
        m.methods[&sp.method].label,
        sp.case,
        seeds.join(", ")
    );
    let mut rows = Vec::new();
    for (name, f) in [
        (
            "RMSE e_V [ft/s]",
            &(|d: &Done| Some(d.metrics.rmse_e_v_ft_s)) as &dyn Fn(&Done) -> Option<f64>,
        ),
        ("RMSE e_h [ft]", &|d: &Done| Some(d.metrics.rmse_e_h_ft)),
        ("RMS s_h", &|d: &Done| d.metrics.rms_s_h_ft),
        ("est. RMSE D_V [ft/s²]", &|d: &Done| {
            d.metrics.estimation[0].rmse
        }),
        ("est. RMSE D_γ [rad/s]", &|d: &Done| {
            d.metrics.estimation[1].rmse
        }),
    ] {
        let mut r = vec![name.to_string()];
        r.extend(stat(f));
        rows.push(r);
    }
    s.push_str(&markdown_table(
        &["metric", "mean", "std", "min", "max"],
        &rows,
    ));
    s.push('\n');
}

fn markdown(m: &Manifest, manifest: &str, jobs: &[Job], results: &[Done], quick: bool) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "# Results\n\n*Generated by `cargo xtask report` (`hsv report`) from `{manifest}`; \
         do not edit by hand.{}*\n",
        if quick {
            " Quick mode: 450 s runs, three seeds — not the published figures."
        } else {
            ""
        }
    );
    let _ = writeln!(
        s,
        "Vehicle `fahv-representative`, RK4 at the scenario's dt (1 ms), control period = dt, trace \
         at 100 Hz. RMSE of e_V [ft/s] and e_h [ft] over the run, RMS of s_h (the chattering \
         measure of paper Table 4), saturated fraction of control steps, RMS rate of the applied inputs \
         (φ̇ [1/s], δė [deg/s]: input chattering), and estimation RMSE \
         D̂ − D per channel (V [ft/s²], γ, α [rad/s], q [rad/s²]; whole run / perturbed window). \
         Gains and observer parameters: docs/tuning.md.\n"
    );
    for (ci, c) in m.cases.iter().enumerate() {
        let _ = writeln!(s, "## {}\n", c.title);
        if let Some(t) = c.paper_table {
            let _ = writeln!(s, "Paper Table {t} analogue.\n");
        }
        let rows = case_rows(m, ci, jobs, results);
        s.push_str(&markdown_table(
            &[
                "method",
                "RMSE e_V",
                "RMSE e_h",
                "RMS s_h",
                "max |e_h|",
                "φ sat.",
                "δe sat.",
                "RMS φ̇",
                "RMS δė",
                "ended",
                "est. D_V",
                "est. D_γ",
                "est. D_α",
                "est. D_q",
            ],
            &rows,
        ));
        push_paper_values(&mut s, c);
        if !c.notes.trim().is_empty() {
            let _ = writeln!(s, "\n{}", c.notes.trim());
        }
        for f in &c.figures {
            let stem = format!("fig{:02}-{}-{}", f.number, c.id, f.kind);
            let _ = writeln!(
                s,
                "\n**Figure {}** ({}): ![Figure {}](figures/{stem}.png)",
                f.number, f.kind, f.number
            );
        }
        s.push('\n');
    }
    if let Some(sp) = &m.seed_spread {
        push_seed_spread(&mut s, m, sp, jobs, results);
    }
    s
}

/// A section of docs/results.md that another command writes between two markers (replaced on
/// each run of that command) and `hsv report` keeps: `<!-- NAME:begin … -->` … `<!-- NAME:end -->`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct Section {
    /// Begin marker.
    pub(crate) begin: String,
    /// End marker.
    pub(crate) end: String,
}

impl Section {
    fn named(name: &str, by: &str) -> Self {
        Section {
            begin: format!("<!-- {name}:begin ({by}; kept by hsv report) -->"),
            end: format!("<!-- {name}:end -->"),
        }
    }

    /// The margins section (`hsv margins --manifest … --results …`).
    pub(crate) fn margins() -> Self {
        Self::named("margins", "hsv margins --manifest")
    }

    /// The tuning-study section (`hsv tune-study … --results …`), one per variant.
    pub(crate) fn tuning(variant: Option<&str>) -> Self {
        match variant {
            None => Self::named("tuning", "hsv tune-study"),
            Some(v) => Self::named(
                &format!("tuning-{v}"),
                &format!("hsv tune-study --variant {v}"),
            ),
        }
    }
}

/// Every marked section of a results text, in order of appearance (what `hsv report` keeps).
pub(crate) fn marked_sections(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut from = 0;
    while let Some(i) = text[from..].find("<!-- ") {
        let start = from + i;
        let rest = &text[start + 5..];
        let name_end = rest.find(':').unwrap_or(0);
        let name = &rest[..name_end];
        let valid = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            && rest[name_end..].starts_with(":begin");
        if valid {
            let end = format!("<!-- {name}:end -->");
            if let Some(j) = text[start..].find(&end) {
                let stop = start + j + end.len();
                out.push(format!("{}\n", &text[start..stop]));
                from = stop;
                continue;
            }
        }
        from = start + 5;
    }
    out
}

/// Writes a section into a results file: replaces the marked section, or appends it.
pub(crate) fn write_section(path: &Path, section: &Section, text: &str) -> Result<()> {
    let old = std::fs::read_to_string(path).unwrap_or_default();
    let (begin, end) = (section.begin.as_str(), section.end.as_str());
    let new = match (old.find(begin), old.find(end)) {
        (Some(a), Some(b)) if b > a => {
            let rest = &old[b + end.len()..];
            let rest = rest.strip_prefix('\n').unwrap_or(rest);
            format!("{}{text}{rest}", &old[..a])
        }
        _ if old.is_empty() || old.ends_with('\n') => format!("{old}\n{text}"),
        _ => format!("{old}\n\n{text}"),
    };
    hsv_scenario::output::write_atomic(path, |w| w.write_all(new.as_bytes()))
        .with_context(|| format!("writing {}", path.display()))
}

/// The marked section of a results file, if any (what `hsv report` keeps).
#[cfg(test)]
pub(crate) fn existing_section(path: &Path, section: &Section) -> Option<String> {
    let old = std::fs::read_to_string(path).ok()?;
    let a = old.find(&section.begin)?;
    let b = old[a..].find(&section.end)? + a;
    Some(format!("{}\n", &old[a..b + section.end.len()]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("hsv-report-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn the_repository_manifest_loads_and_every_scenario_of_it_validates() {
        let root = hsv_scenario::workspace_root();
        let path = root.join("scenarios/report.toml");
        let m = load_manifest(&path).unwrap();
        let jobs = jobs_of(&m, &root.join("scenarios"), true);
        assert!(jobs.len() >= 12, "{} runs", jobs.len());
        for j in &jobs {
            load_method(&j.scenario, j.control.as_deref(), &j.set)
                .unwrap_or_else(|e| panic!("{} / {}: {e}", m.cases[j.case].id, j.method));
        }
    }

    #[test]
    fn a_manifest_naming_an_unknown_method_is_rejected_with_the_name() {
        let p = write(
            "bad-method.toml",
            "[methods.smpc]\nlabel = \"SMPC\"\n\n[[cases]]\nid = \"c1\"\ntitle = \"t\"\n\
             scenario = \"x.toml\"\nmethods = [\"smpc\", \"smcp-elm\"]\n",
        );
        let e = load_manifest(&p).unwrap_err().to_string();
        assert!(e.contains("`smcp-elm`") && e.contains("known: smpc"), "{e}");
    }

    #[test]
    fn a_manifest_with_duplicate_ids_or_figure_numbers_or_a_path_as_id_is_rejected_with_every_problem()
     {
        let case = |id: &str, number: u32| {
            format!(
                "[[cases]]\nid = \"{id}\"\ntitle = \"t\"\nscenario = \"x.toml\"\nmethods = [\"smpc\"]\n\
                 figure-methods = [\"smpc\"]\nfigures = [{{ number = {number}, kind = \"velocity\" }}]\n\n"
            )
        };
        let text = format!(
            "[methods.smpc]\nlabel = \"SMPC\"\n\n{}{}{}",
            case("c1", 2),
            case("c1", 2),
            case("../x", 3)
        );
        let p = write("duplicates.toml", &text);
        let e = load_manifest(&p).unwrap_err().to_string();
        assert!(
            e.contains("key `cases[1].id`: duplicate case id `c1` (also cases[0].id)"),
            "{e}"
        );
        assert!(
            e.contains("key `cases[1].figures[0].number`: duplicate figure number 2 (also cases[0].figures[0].number)"),
            "{e}"
        );
        assert!(
            e.contains("key `cases[2].id`: expected one file or folder name")
                && e.contains("`../x`"),
            "{e}"
        );
    }

    #[test]
    fn a_manifest_with_an_unknown_key_is_rejected_with_its_line() {
        let p = write(
            "bad-key.toml",
            "[methods.smpc]\nlabel = \"SMPC\"\nlabels = \"x\"\n\n[[cases]]\nid = \"c1\"\n\
             title = \"t\"\nscenario = \"x.toml\"\nmethods = [\"smpc\"]\n",
        );
        let e = load_manifest(&p).unwrap_err().to_string();
        assert!(e.contains(":3:") && e.contains("labels"), "{e}");
    }

    #[test]
    fn a_manifest_with_an_unknown_figure_kind_is_rejected_with_its_line_and_the_kinds() {
        let p = write(
            "bad-figure-kind.toml",
            "[methods.smpc]\nlabel = \"SMPC\"\n\n[[cases]]\nid = \"c1\"\ntitle = \"t\"\n\
             scenario = \"x.toml\"\nmethods = [\"smpc\"]\nfigure-methods = [\"smpc\"]\n\
             figures = [\n    { number = 2, kind = \"velocity\" },\n    \
             { number = 3, kind = \"altitute\" },\n]\n",
        );
        let e = load_manifest(&p).unwrap_err().to_string();
        let at = format!("{}:12:", p.display());
        assert!(e.starts_with(&at), "`{at}` first: {e}");
        assert!(e.contains("`altitute`"), "{e}");
        assert!(e.contains("did you mean `altitude`?"), "{e}");
        for kind in ["velocity", "altitude", "surfaces", "inputs", "estimates"] {
            assert!(e.contains(kind), "{kind} listed: {e}");
        }
    }

    #[test]
    fn figure_kind_names_are_the_manifest_names() {
        for kind in [
            FigureKind::Velocity,
            FigureKind::Altitude,
            FigureKind::Surfaces,
            FigureKind::Inputs,
            FigureKind::Estimates,
        ] {
            let spec: FigureSpec =
                toml::from_str(&format!("number = 1\nkind = \"{kind}\"")).unwrap();
            assert_eq!(spec.kind, kind);
        }
    }
}
