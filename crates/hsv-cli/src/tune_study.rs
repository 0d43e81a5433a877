//! `hsv tune-study MANIFEST [--out DIR] [--results docs/results.md] [--figures docs/figures]`: the
//! tuning procedure of `docs/tuning.md` §10 ([`hsv_tune::procedure`]), then its tables, its
//! verdicts ([`hsv_tune::compare`]: Mann–Whitney with Holm's correction within each table, the
//! Hodges–Lehmann shift with its 95 % interval, a TOST for equivalence) and its Pareto figures
//! (tracking error against input rate, every candidate) into a section of docs/results.md that
//! `hsv report` keeps. It warns when the seed count cannot resolve a table at the level.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result};
use clap::Args;
use hsv_report::{Figure, Panel, Series, render};
use hsv_tune::compare::{CompareOptions, Comparison, Verdict, compare, resolution_warning};
use hsv_tune::procedure::{
    MethodResult, SeedResult, StudyOptions, StudyRecord, pareto_front, run_study,
};
use hsv_tune::stats::quantile;

use crate::report::{Section, write_section};

/// Arguments of `hsv tune-study`.
#[derive(Args)]
pub struct TuneStudyArgs {
    /// The study manifest (e.g. scenarios/tuning.toml).
    manifest: PathBuf,
    /// Output folder (search records, tuned scenarios, study.json; default
    /// results/tune-study, or results/tune-study-VARIANT).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Run the manifest's variant of every case (`[variants.NAME]`, e.g. `realistic`).
    #[arg(long)]
    variant: Option<String>,
    /// Threads (default: available parallelism); the result does not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// Only these methods (ids; repeatable); the other methods' results of an earlier run in --out
    /// are kept.
    #[arg(long)]
    only: Vec<String>,
    /// Write the tables into this results file, between the tuning markers (docs/results.md).
    #[arg(long)]
    results: Option<PathBuf>,
    /// Folder of the Pareto figures (default: `figures` beside --results, else the output folder).
    #[arg(long)]
    figures: Option<PathBuf>,
    /// Redraw the tables and figures from an existing study.json in --out, without running.
    #[arg(long)]
    from_record: bool,
}

/// The comparison settings of every table: a claim "A beats B" needs a Holm-adjusted two-sided
/// Mann–Whitney p below α = 0.05; "equivalent" needs the TOST at 5 % within ±10 % of the first
/// method's median J.
pub const COMPARE: CompareOptions = CompareOptions::DEFAULT;

/// `hsv tune-study`.
pub fn tune_study_cmd(a: TuneStudyArgs) -> Result<ExitCode> {
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let started = std::time::Instant::now();
    let out = a.out.clone().unwrap_or_else(|| {
        PathBuf::from(match &a.variant {
            None => "results/tune-study".to_string(),
            Some(v) => format!("results/tune-study-{v}"),
        })
    });
    if !a.from_record {
        let m = hsv_tune::procedure::Manifest::load(&a.manifest)
            .with_context(|| format!("reading {}", a.manifest.display()))?;
        // a table compares every method of the manifest (--only keeps the others' results)
        let tests = m.methods.len().saturating_sub(1).max(1);
        if let Some(w) = resolution_warning(m.seeds.len(), tests, COMPARE.alpha) {
            eprintln!("warning: {w}");
        }
    }
    let record: StudyRecord = if a.from_record {
        let p = out.join("study.json");
        let text =
            std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
        from_json(&text).with_context(|| format!("reading {}", p.display()))?
    } else {
        run_study(
            &a.manifest,
            &StudyOptions {
                out: out.clone(),
                variant: a.variant.clone(),
                jobs,
                progress: hsv_tune::study::stderr_is_terminal(),
                log: true,
                only: a.only.clone(),
            },
        )
        .with_context(|| format!("running the study {}", a.manifest.display()))?
    };
    let elapsed = started.elapsed().as_secs_f64();
    let figures = a.figures.clone().unwrap_or_else(|| match &a.results {
        Some(r) => r.parent().unwrap_or(Path::new(".")).join("figures"),
        None => out.clone(),
    });
    let figs = pareto_figures(&record, &figures)?;
    let rel = a
        .results
        .as_ref()
        .and_then(|r| r.parent())
        .map_or_else(|| figures.clone(), |d| relative(&figures, d));
    let command = format!(
        "hsv tune-study {}{} --results {}",
        a.manifest.display(),
        a.variant
            .as_ref()
            .map_or_else(String::new, |v| format!(" --variant {v}")),
        a.results
            .as_ref()
            .map_or_else(|| "FILE".into(), |r| r.display().to_string())
    );
    let text = section(&record, &figs, &rel, &command);
    if let Some(w) = warning(&record) {
        eprintln!("warning: {w}");
    }
    if let Some(r) = &a.results {
        write_section(r, &Section::tuning(record.variant.as_deref()), &text)?;
    }
    let md = out.join("study.md");
    hsv_scenario::output::write_atomic(&md, |w| w.write_all(text.as_bytes()))
        .with_context(|| format!("writing {}", md.display()))?;
    // the files first: a reader that goes away early (`| head`) loses only text
    let mut stdout = hsv_tune::cli::Stdout::new();
    stdout.print(&format!(
        "study {}: {} method(s), {} seed(s) of {} candidates, in {:.1} s\n",
        a.manifest.display(),
        record.methods.len(),
        record.seeds.len(),
        record.budget,
        elapsed
    ))?;
    stdout.print(&summary_lines(&record))?;
    if let Some(r) = &a.results {
        stdout.line(&format!("results section  {}", r.display()))?;
    }
    stdout.line(&format!(
        "study record     {}",
        out.join("study.json").display()
    ))?;
    stdout.line(&format!("tables           {}", md.display()))?;
    for f in &figs {
        stdout.line(&format!(
            "figure           {}",
            figures.join(format!("{f}.png")).display()
        ))?;
    }
    Ok(ExitCode::SUCCESS)
}

/// A study record read back from study.json (the fields the tables use).
fn from_json(text: &str) -> Result<StudyRecord> {
    Ok(serde_json::from_str(text)?)
}

fn relative(target: &Path, from: &Path) -> PathBuf {
    target
        .strip_prefix(from)
        .map_or_else(|_| target.to_path_buf(), Path::to_path_buf)
}

/// The flights of `m` on case `ci`: (cost, metrics) per seed.
fn costs(m: &MethodResult, ci: usize) -> Vec<f64> {
    m.seeds.iter().map(|s| s.flights[ci].cost).collect()
}

fn median_of(m: &MethodResult, ci: usize, f: impl Fn(&hsv_tune::MetricsSummary) -> f64) -> f64 {
    let v: Vec<f64> = m
        .seeds
        .iter()
        .filter(|s| s.flights[ci].termination == "completed")
        .filter_map(|s| s.flights[ci].metrics.as_ref().map(&f))
        .collect();
    quantile(&v, 0.5)
}

fn fmt_cost(x: f64) -> String {
    if x >= 1e6 {
        "fails".into()
    } else {
        format!("{x:.3}")
    }
}

/// A seed's best J: its run's J, marked † when the best misses a feasibility floor (its search
/// cost then held J + F_inf, [`hsv_tune::CostWeights::infeasible`]).
fn fmt_best(x: &SeedResult) -> String {
    if x.feasible == Some(false) && x.best_cost < 1e6 {
        format!(
            "{}†",
            fmt_cost(x.best_cost - hsv_tune::CostWeights::default().infeasible)
        )
    } else {
        fmt_cost(x.best_cost)
    }
}

/// Per method with a feasibility check: how many seeds' bests meet every floor, and how many
/// completed candidates of the searches missed one.
fn feasibility_of(m: &MethodResult) -> (usize, usize) {
    (
        m.seeds.iter().filter(|x| x.feasible == Some(true)).count(),
        m.seeds.iter().map(|x| x.infeasible).sum(),
    )
}

fn fmt_g(x: f64) -> String {
    hsv_report::number(x)
}

/// One line per method and case on stdout.
fn summary_lines(r: &StudyRecord) -> String {
    let mut s = String::new();
    for (ci, c) in r.cases.iter().enumerate() {
        for m in &r.methods {
            let j = costs(m, ci);
            let _ = writeln!(
                s,
                "{:8} {:28} J median {} [{} – {}]",
                c.id,
                m.label,
                fmt_cost(quantile(&j, 0.5)),
                fmt_cost(quantile(&j, 0.0)),
                fmt_cost(quantile(&j, 1.0))
            );
        }
    }
    for m in &r.methods {
        let simulated: f64 = m.seeds.iter().map(|x| x.simulated_s).sum();
        let pruned: usize = m.seeds.iter().map(|x| x.pruned).sum();
        let feasible = if r.floors.is_some() {
            let (ok, bad) = feasibility_of(m);
            format!(
                ", bests feasible {ok}/{}, {bad} completed candidates infeasible",
                m.seeds.len()
            )
        } else {
            String::new()
        };
        let _ = writeln!(
            s,
            "{:28} searches: {:.0} s of flight simulated, {pruned} candidates pruned{feasible} (best J per seed: {})",
            m.label,
            simulated,
            m.seeds.iter().map(fmt_best).collect::<Vec<_>>().join(", ")
        );
    }
    s
}

/// The opening of the section: its title and how the study was run and is read.
fn push_intro(s: &mut String, r: &StudyRecord, command: &str) {
    let _ = writeln!(
        s,
        "## The method comparison{}: tuning spread, ranking and Pareto fronts (beyond the paper)\n",
        r.variant
            .as_ref()
            .map_or_else(String::new, |v| format!(", variant `{v}`"))
    );
    let seeds: Vec<String> = r.seeds.iter().map(ToString::to_string).collect();
    let _ = writeln!(
        s,
        "Written by `{command}` (docs/tuning.md §10). Every method was tuned on its case by the same \
procedure: {n} Latin hypercubes of **{b} candidates** (seeds {seeds}), the first seed's box widened \
until no best value sat on an edge, the others searching that box; cost `{cost}`: {def}. Each \
seed's best was then flown on every case, so each cell below is a distribution over {n} \
independently tuned configurations of the method, not one run. J of a flight that does not \
complete is ≥ 10⁶ (\"fails\"); medians are over all seeds, the metric medians over the completed \
flights. **p** is the two-sided Mann–Whitney p of the method's J against the case's first method \
(exact without ties), **p (Holm)** that p adjusted by Holm–Bonferroni over the table's comparisons \
(the family-wise error held at {sig}); **ΔJ** is the Hodges–Lehmann shift of the method's J from \
the first's (the median of the pairwise differences) with its distribution-free {lvl} % interval \
(Mann–Whitney inversion). A difference is called only when the Holm-adjusted p < {sig}; \
\"equivalent\" only when the two one-sided tests at {sig} put ΔJ within ±{eq} % of the first's \
median J; anything else reads \"not resolved\" with the seed counts. {sits}{warn}\n",
        n = r.seeds.len(),
        b = r.budget,
        seeds = seeds.join(", "),
        cost = r.cost,
        def = r.cost_definition,
        sig = COMPARE.alpha,
        lvl = COMPARE.level * 100.0,
        eq = COMPARE.equivalence_fraction * 100.0,
        sits = sits_on(r),
        warn = warning(r).map_or_else(String::new, |w| format!(" **Warning:** {w}.")),
    );
}

/// The feasibility note (with floors): which methods have no feasible seed.
fn push_feasibility(s: &mut String, r: &StudyRecord) {
    let none: Vec<&str> = r
        .methods
        .iter()
        .filter(|m| feasibility_of(m).0 == 0)
        .map(|m| m.label.as_str())
        .collect();
    let _ = writeln!(
        s,
        "**Feasibility first.** The cells below are the runs' J, whether or not a configuration \
meets the floors of docs/tuning.md §12; \"bests feasible\" in the last table counts the seeds whose \
best does. {}\n",
        if none.len() == r.methods.len() {
            format!(
                "**No method has a feasible configuration on any seed** ({} methods × {} seeds): \
the rankings below order configurations that all miss a floor, and none of them is a controller \
to fly.",
                r.methods.len(),
                r.seeds.len()
            )
        } else if none.is_empty() {
            "Every method has at least one feasible seed.".to_string()
        } else {
            format!("No feasible seed: {}.", none.join(", "))
        }
    );
}

/// The table of case `ci`: the methods ranked by median J, each tested against the first, and the
/// verdict.
fn push_case_table(s: &mut String, r: &StudyRecord, ci: usize) {
    let mut order: Vec<&MethodResult> = r.methods.iter().collect();
    order.sort_by(|a, b| {
        quantile(&costs(a, ci), 0.5)
            .total_cmp(&quantile(&costs(b, ci), 0.5))
            .then(a.id.cmp(&b.id))
    });
    let cmp = table_comparisons(&order, ci);
    let _ = writeln!(
        s,
        "| rank | method | tuned on | completed | J median | J min – max | RMSE e_V [ft/s] | RMSE e_h [ft] | RMS δė [°/s] | RMS φ̇ [1/s] | ΔJ vs first [95 % CI] | p | p (Holm) | verdict vs first |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for (k, m) in order.iter().enumerate() {
        let j = costs(m, ci);
        let done = m
            .seeds
            .iter()
            .filter(|x| x.flights[ci].termination == "completed")
            .count();
        let test = if k == 0 {
            "– | – | – | –".to_string()
        } else {
            test_cells(&cmp[k - 1])
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | {}/{} | {} | {} – {} | {} | {} | {} | {} | {} |",
            k + 1,
            m.label,
            m.tuned_on,
            done,
            m.seeds.len(),
            fmt_cost(quantile(&j, 0.5)),
            fmt_cost(quantile(&j, 0.0)),
            fmt_cost(quantile(&j, 1.0)),
            fmt_g(median_of(m, ci, |x| x.rmse_e_v_ft_s)),
            fmt_g(median_of(m, ci, |x| x.rmse_e_h_ft)),
            fmt_g(median_of(m, ci, |x| x.rms_delta_e_rate_deg_s)),
            fmt_g(median_of(m, ci, |x| x.rms_phi_rate_per_s)),
            test
        );
    }
    let _ = writeln!(s, "\n{}\n", verdict(&order, &cmp, ci));
}

/// The boxes and edges: per method its search box, its widening and the seeds on an edge.
fn push_boxes(s: &mut String, r: &StudyRecord) {
    let _ = writeln!(s, "### Boxes and edges\n");
    if let Some(f) = &r.floors {
        let _ = writeln!(
            s,
            "The searches judged feasibility (docs/tuning.md §12): a completed candidate with a limit \
cycle, a delay margin below {d} control periods or a disk margin α below {a:.3} at an input, or an \
input clipped in more than {sat} % of the steps, cost J + F_inf (F_inf = {inf}) and ranked after \
every feasible one; only feasible candidates were kept for the fronts. \"bests feasible\" counts the \
seeds whose best met every floor, \"infeasible\" the completed candidates of all searches that did \
not.\n",
            d = f.delay_periods,
            a = f.disk_alpha,
            sat = f.max_saturated_fraction * 100.0,
            inf = fmt_g(hsv_tune::CostWeights::default().infeasible),
        );
    }
    let extra = if r.floors.is_some() {
        (" bests feasible | infeasible |", "---|---|")
    } else {
        ("", "")
    };
    let _ = writeln!(
        s,
        "| method | tuned on | dimensions | box widened (first seed) | seeds whose best is on an edge | best seed |{}\n|---|---|---|---|---|---|{}",
        extra.0, extra.1
    );
    for m in &r.methods {
        let changed: Vec<String> = m
            .initial_box
            .iter()
            .zip(&m.final_box)
            .filter(|(a, b)| a != b)
            .map(|(a, b)| format!("`{a}` → `{b}`"))
            .collect();
        let on_edge: Vec<String> = m
            .seeds
            .iter()
            .filter(|x| !x.edges.is_empty())
            .map(|x| format!("{}: {}", x.seed, x.edges.join(", ")))
            .collect();
        let stop = m
            .widening
            .iter()
            .find_map(|l| l.trim().strip_prefix("stopped: "))
            .unwrap_or("no widening");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} ({}) | {} | {} |{}",
            m.label,
            m.tuned_on,
            m.final_box.len(),
            if changed.is_empty() {
                "not widened".to_string()
            } else {
                changed.join("; ")
            },
            stop,
            if on_edge.is_empty() {
                "none".to_string()
            } else {
                on_edge.join("; ")
            },
            m.best_seed,
            if r.floors.is_some() {
                let (ok, bad) = feasibility_of(m);
                format!(" {ok}/{} | {bad} |", m.seeds.len())
            } else {
                String::new()
            }
        );
    }
}

/// The results section: per case the spread table and the verdict, the boxes and edges, the figures.
fn section(r: &StudyRecord, figs: &[String], fig_dir: &Path, command: &str) -> String {
    let mut s = String::new();
    let marks = Section::tuning(r.variant.as_deref());
    let _ = writeln!(s, "{}", marks.begin);
    push_intro(&mut s, r, command);
    if r.floors.is_some() {
        push_feasibility(&mut s, r);
    }
    for (ci, c) in r.cases.iter().enumerate() {
        let _ = writeln!(s, "### {}\n", c.title);
        push_case_table(&mut s, r, ci);
    }
    let _ = writeln!(s, "### Pareto fronts: tracking against input rate\n");
    let _ = writeln!(
        s,
        "Per case, the kept candidates of every seed's search: the lowest-J completed ones of each seed \
on the case a method was tuned on (`pareto-per-seed` of them, or all with 0: the set exact pruning \
keeps exact), and on the other cases, with the manifest's `pareto`, the same candidates flown \
there. RMSE e_h against RMS δe rate, both on log scales; each \
method's non-dominated candidates are joined (its front). A front further down and left buys the \
same altitude accuracy with a smoother elevator.\n"
    );
    for f in figs {
        let _ = writeln!(s, "![{f}]({}/{f}.png)\n", fig_dir.display());
    }
    push_boxes(&mut s, r);
    let _ = writeln!(s, "\n{}", marks.end);
    s
}

/// The comparisons of one table: every method of `order` after the first against the first, one
/// Holm family.
fn table_comparisons(order: &[&MethodResult], ci: usize) -> Vec<Comparison> {
    let first = costs(order[0], ci);
    let others: Vec<Vec<f64>> = order[1..].iter().map(|m| costs(m, ci)).collect();
    let family: Vec<(&[f64], &[f64])> = others
        .iter()
        .map(|j| (j.as_slice(), first.as_slice()))
        .collect();
    compare(&family, &COMPARE)
}

/// The ΔJ, p, p (Holm) and verdict cells of a comparison.
fn test_cells(c: &Comparison) -> String {
    let shift = c.shift.map_or("–".into(), |sh| {
        let end = |x: Option<f64>| x.map_or("∞".into(), fmt_g);
        format!(
            "{} [{}, {}]",
            fmt_g(sh.estimate),
            sh.low.map_or("−∞".into(), fmt_g),
            end(sh.high)
        )
    });
    format!(
        "{shift} | {} | {} | {}",
        fmt_p(c.p),
        fmt_p(c.p_holm),
        c.verdict.words(c.m, c.n)
    )
}

/// A p value: three decimals, or two significant digits below 0.001 (so that a small p is not
/// printed as 0.000).
fn fmt_p(p: f64) -> String {
    if p < 1e-3 {
        format!("{p:.1e}")
    } else {
        format!("{p:.3}")
    }
}

/// What a method's seeds have outside its box: the scenario's values, or with `on-seeds-of` the
/// same seed's best of the method it sits on (the observers on the SMPC), so that each seed of
/// either carries the luck of every search it sits on.
fn sits_on(r: &StudyRecord) -> String {
    let label = |id: &str| {
        r.methods
            .iter()
            .find(|x| x.id == id)
            .map_or(id.to_string(), |x| x.label.clone())
    };
    let sitting: Vec<String> = r
        .methods
        .iter()
        .filter_map(|x| {
            x.on_seeds_of
                .as_ref()
                .map(|b| format!("{} on {}", x.label, label(b)))
        })
        .collect();
    if sitting.is_empty() {
        "Everything outside a method's box is its scenario's, the same for every seed.".into()
    } else {
        format!(
            "Everything outside a method's box is its scenario's, except that a method on the \
seeds of another has, at each seed k, that method's seed-k best set under its own box ({}): its \
spread carries the luck of both searches, as a controller's carries that of its whole tuning, so \
an observer and a controller compare with their whole tuning luck each.",
            sitting.join(", ")
        )
    }
}

/// The study's resolution warning: the seed count of its methods cannot reach α after Holm over
/// one table's comparisons.
fn warning(r: &StudyRecord) -> Option<String> {
    let seeds = r.methods.iter().map(|m| m.seeds.len()).min()?;
    resolution_warning(
        seeds,
        r.methods.len().saturating_sub(1).max(1),
        COMPARE.alpha,
    )
}

/// The verdict paragraph of one case: the first method against each other, by [`compare`].
fn verdict(order: &[&MethodResult], cmp: &[Comparison], ci: usize) -> String {
    let first = order[0];
    let mut lower = Vec::new();
    let mut equivalent = Vec::new();
    let mut open = Vec::new();
    let mut reversed = Vec::new();
    for (m, c) in order[1..].iter().zip(cmp) {
        match c.verdict {
            Verdict::Higher => lower.push(format!("{} (Holm p = {})", m.label, fmt_p(c.p_holm))),
            Verdict::Equivalent => equivalent.push(m.label.clone()),
            // the first has the lowest median, yet the shift says the other is lower
            Verdict::Lower => reversed.push(format!("{} (Holm p = {})", m.label, fmt_p(c.p_holm))),
            Verdict::NotResolved => {
                open.push(format!("{} (Holm p = {:.2})", m.label, c.p_holm));
            }
        }
    }
    let mut s = format!(
        "**Verdict.** {} has the lowest median J ({}).",
        first.label,
        fmt_cost(quantile(&costs(first, ci), 0.5))
    );
    if !lower.is_empty() {
        let _ = write!(s, " Its J is lower than that of {}.", lower.join(", "));
    }
    if !equivalent.is_empty() {
        let _ = write!(
            s,
            " It is equivalent (within ±{} % of its median J) to {}.",
            COMPARE.equivalence_fraction * 100.0,
            equivalent.join(", ")
        );
    }
    if !reversed.is_empty() {
        let _ = write!(
            s,
            " The Hodges–Lehmann shift nonetheless puts {} below it (the medians and the pairwise \
             differences disagree).",
            reversed.join(", ")
        );
    }
    if !open.is_empty() {
        let n = first.seeds.len();
        let _ = write!(
            s,
            " Against {} the difference is not resolved (n = {n} per method).",
            open.join(", ")
        );
    }
    s
}

/// The cases a group's methods were tuned on (e.g. `case1`).
fn tuned_on_of(r: &StudyRecord, group: &str) -> String {
    let mut ids: Vec<&str> = r
        .methods
        .iter()
        .filter(|m| m.group == group)
        .map(|m| m.tuned_on.as_str())
        .collect();
    ids.dedup();
    ids.join(", ")
}

/// One figure per case, one panel per method group: log₁₀ RMSE e_h against log₁₀ RMS δė, every
/// completed candidate as a dot, each method's front as a line. Returns the figure stems.
fn pareto_figures(r: &StudyRecord, dir: &Path) -> Result<Vec<String>> {
    let mut groups: Vec<&str> = Vec::new();
    for m in &r.methods {
        if !groups.contains(&m.group.as_str()) {
            groups.push(&m.group);
        }
    }
    let mut stems = Vec::new();
    for c in &r.cases {
        if !r.methods.iter().any(|m| m.pareto.contains_key(&c.id)) {
            continue;
        }
        let mut fig = Figure::new(
            format!(
                "{}{}: altitude error against elevator rate (dots: candidates; lines: fronts)",
                c.id,
                r.variant
                    .as_ref()
                    .map_or_else(String::new, |v| format!(", {v}"))
            ),
            1,
        );
        for g in &groups {
            let mut panel = Panel::new(
                format!("{g} (tuned on {})", tuned_on_of(r, g)),
                "log₁₀ RMS δe rate [°/s]",
                "log₁₀ RMSE e_h [ft]",
            );
            let members: Vec<&MethodResult> = r
                .methods
                .iter()
                .filter(|m| &m.group == g && m.pareto.contains_key(&c.id))
                .collect();
            for m in &members {
                let pts = &m.pareto[&c.id];
                let x: Vec<f64> = pts
                    .iter()
                    .map(|p| p.rms_delta_e_rate_deg_s.log10())
                    .collect();
                let y: Vec<f64> = pts.iter().map(|p| p.rmse_e_h_ft.log10()).collect();
                panel = panel.with_series(Series::new(m.label.clone(), x, y).as_markers());
            }
            for (i, m) in members.iter().enumerate() {
                let pts = &m.pareto[&c.id];
                let xy: Vec<(f64, f64)> = pts
                    .iter()
                    .map(|p| (p.rms_delta_e_rate_deg_s, p.rmse_e_h_ft))
                    .collect();
                let front = pareto_front(&xy);
                let x = front.iter().map(|&k| xy[k].0.log10()).collect();
                let y = front.iter().map(|&k| xy[k].1.log10()).collect();
                panel = panel.with_series(Series::new("", x, y).colored_as(i).drawn_on_top());
            }
            if !members.is_empty() {
                fig = fig.with_panel(panel);
            }
        }
        let stem = match &r.variant {
            None => format!("pareto-{}", c.id),
            Some(v) => format!("pareto-{v}-{}", c.id),
        };
        render(&fig, &dir.join(&stem)).with_context(|| format!("drawing {stem}"))?;
        stems.push(stem);
    }
    Ok(stems)
}
