//! `hsv ablation [--manifest scenarios/report.toml] [--tuning scenarios/tuning.toml]
//! [--variant flight] [--method LABEL]… [--scenario FILE]… [--out DIR] [--results docs/results.md]`:
//! the realistic loop taken apart **one factor at a time** (beyond the paper, whose
//! loop, spec `fahv-model.md` §6.1, has ideal inputs at the 1 kHz plant step).
//!
//! The **base** is Case 1 of each method (its Case 1 settings in the report manifest, with the
//! gains tuned in `scenarios/`) flown in the realistic loop of the study manifest's variant
//! (`[variants.flight]` of `scenarios/tuning.toml` by default: 100 Hz control, the representative
//! actuators of docs/actuators.md, air-data noise with σ_α = 0.2° — the RT-FADS flight agreement,
//! Whitmore et al. 1995, docs/actuators.md "Air data at a published level" — and a measurement
//! latency of one control period, 10 ms). From it, each row changes exactly one factor:
//!
//! | factor | levels (realistic loop in bold) | how |
//! |---|---|---|
//! | noise | ×0, **×1**, ×10 | every σ of the variant's `[noise]` multiplied |
//! | actuators | off, **on** | both actuator models removed (the commands applied directly) |
//! | control rate | 1000, **100**, 50 Hz | `run.control-period-s`, the latency kept at one period |
//! | input delay | **0**, 10, 20 ms | `actuator.delay-s` on both inputs |
//! | latency | 0, **10 ms** | `sensor.delay-s` |
//!
//! A second set of rows adds each factor, alone, to the **ideal loop** (1 kHz, no actuators, noise,
//! delay or latency: the paper's reproduction, with the gains' own tuning): the noise ×1 or ×10,
//! the actuators, 100 or 50 Hz control, an input delay of 10 or 20 ms, a 10-ms latency. Each row is
//! one 600-s run with the scenario's noise seed; the tables give the smooth cost J of the tuning
//! study (`hsv_tune::cost`, docs/tuning.md §8) with its five terms, the RMSEs, the clipped
//! fractions, the RMS input rates and the limit-cycle verdict of `metrics.oscillation`
//! (`hsv_sim::oscillation`). The figures draw log₁₀ J against each factor's levels, one line per
//! method, one figure per base.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::Args;
use hsv_report::{Figure, Panel, Series, render};
use hsv_scenario::Settings;
use hsv_tune::cost::{Cost, CostWeights, MetricsSummary, Outcome};
use rayon::prelude::*;
use serde::Serialize;

use crate::report::{Section, write_section};

/// Arguments of `hsv ablation`.
#[derive(Args)]
pub struct AblationArgs {
    /// The report manifest whose Case 1 methods are flown.
    #[arg(long, default_value = "scenarios/report.toml")]
    pub manifest: PathBuf,
    /// The study manifest that defines the realistic loop (`[variants.NAME]`).
    #[arg(long, default_value = "scenarios/tuning.toml")]
    pub tuning: PathBuf,
    /// The variant of the study manifest that is the base loop.
    #[arg(long, default_value = "flight")]
    pub variant: String,
    /// Methods of the manifest's Case 1, by label (repeatable; default: the SMPC family and the
    /// best variant of each baseline, [`DEFAULT_METHODS`]).
    #[arg(long = "method")]
    pub methods: Vec<String>,
    /// Further methods as scenario files of their own (Case 1 with their own control tables;
    /// labelled by the scenario's name; repeatable).
    #[arg(long = "scenario")]
    pub scenarios: Vec<PathBuf>,
    /// Output folder: ablation.json and ablation.md.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the tables into this results file, between the ablation markers, and the figure
    /// into `figures/` beside it.
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// Threads (default: available parallelism); the result does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Duration of each run, in seconds (default: the scenario's).
    #[arg(long)]
    pub t_final: Option<f64>,
}

/// The SMPC family and the best variant of each baseline family (Case 1 medians of the tuning
/// study, docs/results.md).
pub const DEFAULT_METHODS: [&str; 7] = [
    "SMPC",
    "SMPC+RBF",
    "SMPC+ESO",
    "SMPC+ELM",
    "SMPC+ELM, damped η_V",
    "TSMC, linear zone",
    "PPC-BSC, integral action",
];

/// One factor setting of a row.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Levels {
    /// Factor on every noise σ of the variant \[-\].
    pub noise: f64,
    /// The actuator models flown.
    pub actuators: bool,
    /// Control rate \[Hz\].
    pub rate_hz: f64,
    /// Pure input delay on both inputs \[ms\].
    pub delay_ms: f64,
    /// Measurement latency \[ms\] (a whole number of control periods).
    pub latency_ms: f64,
}

/// The realistic loop's levels (`[variants.flight]`: latency one control period at 100 Hz).
pub const REALISTIC: Levels = Levels {
    noise: 1.0,
    actuators: true,
    rate_hz: 100.0,
    delay_ms: 0.0,
    latency_ms: 10.0,
};

/// The ideal loop's levels (the paper's reproduction).
pub const IDEAL: Levels = Levels {
    noise: 0.0,
    actuators: false,
    rate_hz: 1000.0,
    delay_ms: 0.0,
    latency_ms: 0.0,
};

/// A row of the ablation: its base, its factor, its label and its levels.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// `realistic` (a factor taken out of, or changed in, the realistic loop) or `ideal` (a
    /// factor added to the ideal loop).
    pub base: &'static str,
    /// The factor changed (`base`, `noise`, `actuators`, `rate`, `delay`, `latency`).
    pub factor: &'static str,
    /// The row's label.
    pub label: String,
    /// The levels flown.
    pub levels: Levels,
}

/// The rows from one base: the base itself, then each factor's other levels. In the realistic
/// loop the latency stays one control period when the rate changes (1 ms at 1 kHz, 20 ms at
/// 50 Hz: a latency must be a whole number of periods).
pub fn rows_from(base: &'static str) -> Vec<Row> {
    let b = if base == "ideal" { IDEAL } else { REALISTIC };
    let realistic = base != "ideal";
    let row = |factor: &'static str, label: String, f: &dyn Fn(&mut Levels)| {
        let mut l = b;
        f(&mut l);
        Row {
            base,
            factor,
            label,
            levels: l,
        }
    };
    let mut v = vec![row(
        "base",
        if realistic {
            "realistic loop".into()
        } else {
            "ideal loop".into()
        },
        &|_| {},
    )];
    for k in [0.0, 1.0, 10.0] {
        if (k - b.noise).abs() > 1e-12 {
            v.push(row("noise", format!("noise ×{k}"), &move |l| l.noise = k));
        }
    }
    v.push(row(
        "actuators",
        if realistic {
            "actuators off".into()
        } else {
            "actuators on".into()
        },
        &|l| l.actuators = !l.actuators,
    ));
    for hz in [1000.0, 100.0, 50.0] {
        if (hz - b.rate_hz).abs() > 1e-9 {
            let keep_one_period = realistic;
            v.push(row("rate", format!("control {hz} Hz"), &move |l| {
                l.rate_hz = hz;
                if keep_one_period {
                    l.latency_ms = 1e3 / hz;
                }
            }));
        }
    }
    for ms in [10.0, 20.0] {
        v.push(row("delay", format!("input delay {ms} ms"), &move |l| {
            l.delay_ms = ms
        }));
    }
    v.push(row(
        "latency",
        if realistic {
            "latency 0".into()
        } else {
            "latency 10 ms".into()
        },
        &|l| l.latency_ms = if l.latency_ms > 0.0 { 0.0 } else { 10.0 },
    ));
    v
}

/// Every row: from the realistic loop, then from the ideal loop.
pub fn rows() -> Vec<Row> {
    let mut v = rows_from("realistic");
    v.extend(rows_from("ideal"));
    v
}

/// The `set` list of `[variants.NAME]` of a study manifest.
pub fn variant_set(tuning: &Path, name: &str) -> Result<Vec<String>> {
    let text =
        std::fs::read_to_string(tuning).with_context(|| format!("reading {}", tuning.display()))?;
    let doc: toml::Table = text
        .parse()
        .with_context(|| format!("reading {}", tuning.display()))?;
    let Some(v) = doc
        .get("variants")
        .and_then(|v| v.get(name))
        .and_then(|v| v.as_table())
    else {
        bail!("{} has no [variants.{name}]", tuning.display());
    };
    let Some(set) = v.get("set").and_then(|s| s.as_array()) else {
        bail!("{}: [variants.{name}] has no `set` list", tuning.display());
    };
    set.iter()
        .enumerate()
        .map(|(i, e)| {
            e.as_str().map(str::to_string).with_context(|| {
                format!(
                    "{}: [variants.{name}].set[{i}] is not a string",
                    tuning.display()
                )
            })
        })
        .collect()
}

/// The overrides of a row: the variant's, with the control period, the latency and the input
/// delay of the row; the ideal loop's rows drop the variant's noise and actuator keys (the noise
/// factor multiplies the variant's σ, so a noise row of the ideal base keeps them). Noise and
/// actuators are also applied to the loaded settings ([`apply`]), since a method's own scenario
/// may hold them.
pub fn row_overrides(variant: &[String], row: &Row) -> Vec<String> {
    let l = &row.levels;
    let period = 1.0 / l.rate_hz;
    let key = |s: &String| s.split('=').next().unwrap_or("").trim().to_string();
    let mut set: Vec<String> = variant
        .iter()
        .filter(|s| {
            let k = key(s);
            k != "run.control-period-s" && k != "sensor.delay-s" && k != "actuator.delay-s"
        })
        .filter(|s| l.noise > 0.0 || !key(s).starts_with("noise."))
        .filter(|s| l.actuators || !key(s).starts_with("actuator."))
        .cloned()
        .collect();
    set.push(format!("run.control-period-s={period}"));
    set.push(format!("sensor.delay-s={}", l.latency_ms * 1e-3));
    set.push(format!("actuator.delay-s={}", l.delay_ms * 1e-3));
    set
}

/// The noise and actuator levels of a row on loaded settings.
pub fn apply(s: &mut Settings, l: &Levels) {
    let n = &mut s.noise;
    for x in [&mut n.v, &mut n.gamma, &mut n.h, &mut n.alpha, &mut n.q] {
        *x *= l.noise;
    }
    if !l.actuators {
        s.actuators.elevator = None;
        s.actuators.throttle = None;
    }
}

/// How a method's Case 1 settings are loaded with overrides.
type Loader = Box<dyn Fn(&[String]) -> Result<Settings> + Send + Sync>;

/// A method: its label and how to load it with overrides.
struct Method {
    label: String,
    load: Loader,
}

/// A panel of the figure: title, x label, the factor, the x of a row's levels.
type PanelSpec = (&'static str, &'static str, &'static str, fn(&Levels) -> f64);

/// One flown cell.
#[derive(Debug, Clone, Serialize)]
pub struct Cell {
    /// The method.
    pub method: String,
    /// The row's label.
    pub row: String,
    /// The row's base (`realistic` or `ideal`).
    pub base: String,
    /// The row's factor.
    pub factor: String,
    /// The levels flown.
    pub levels: Levels,
    /// `completed`, `envelope`, `non-finite` or `invalid`.
    pub termination: String,
    /// Why it ended.
    pub reason: String,
    /// End time \[s\].
    pub t_end_s: f64,
    /// The smooth cost and its terms.
    pub cost: Cost,
    /// The metrics (`None`: never ran).
    pub metrics: Option<MetricsSummary>,
    /// The limit-cycle verdict of `metrics.oscillation`.
    pub limit_cycle: bool,
    /// Dominant frequencies of φ and δe in the steady window \[Hz\].
    pub frequency_hz: [Option<f64>; 2],
}

fn fly(m: &Method, variant: &[String], extra: &[String], row: &Row) -> Result<Cell> {
    let mut set = row_overrides(variant, row);
    set.extend_from_slice(extra);
    let mut s = (m.load)(&set).with_context(|| format!("{}: {}", m.label, row.label))?;
    apply(&mut s, &row.levels);
    let weights = CostWeights::default();
    let (outcome, oscillation) = match hsv_scenario::run_quiet(&s) {
        Err(e) => (
            Outcome {
                termination: "invalid".into(),
                reason: e.to_string(),
                t_end_s: 0.0,
                t_final_s: s.t_final,
                metrics: None,
                feasibility: hsv_tune::Verdict::Unjudged,
            },
            None,
        ),
        Ok(out) => (
            Outcome {
                termination: out.termination.kind().into(),
                reason: out.termination.reason(),
                t_end_s: out.termination.time(s.t_final),
                t_final_s: s.t_final,
                metrics: Some(MetricsSummary::from(&out.metrics)),
                feasibility: hsv_tune::Verdict::Unjudged,
            },
            Some(out.metrics.oscillation),
        ),
    };
    let cost = weights.cost(&outcome);
    let steady = oscillation.and_then(|o| o.steady);
    Ok(Cell {
        method: m.label.clone(),
        row: row.label.clone(),
        base: row.base.into(),
        factor: row.factor.into(),
        levels: row.levels,
        termination: outcome.termination,
        reason: outcome.reason,
        t_end_s: outcome.t_end_s,
        cost,
        metrics: outcome.metrics,
        limit_cycle: oscillation.is_some_and(|o| o.limit_cycle),
        frequency_hz: [
            steady.and_then(|w| w.phi.frequency_hz),
            steady.and_then(|w| w.delta_e.frequency_hz),
        ],
    })
}

fn g(x: f64) -> String {
    if !x.is_finite() {
        "–".into()
    } else if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e4 || x.abs() < 1e-3 {
        format!("{x:.3e}")
    } else if x.abs() >= 100.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.4}")
    }
}

fn lc(c: &Cell) -> String {
    if c.termination != "completed" {
        return "–".into();
    }
    if !c.limit_cycle {
        return "no".into();
    }
    let f = |x: Option<f64>| x.map_or("–".into(), |v| format!("{v:.1}"));
    format!(
        "**yes** ({}, {} Hz)",
        f(c.frequency_hz[0]),
        f(c.frequency_hz[1])
    )
}

fn j_cell(c: &Cell) -> String {
    if c.termination == "completed" {
        let mark = if c.limit_cycle { " †" } else { "" };
        format!("{}{mark}", g(c.cost.total))
    } else {
        format!("fails ({} at {:.1} s)", c.termination, c.t_end_s)
            .replace("envelope at", "envelope,")
    }
}

/// The compact table: J per method (rows) and ablation row (columns).
pub fn summary_table(cells: &[Cell], methods: &[String], rows: &[Row]) -> String {
    let mut s = String::from("| method |");
    for r in rows {
        let _ = write!(s, " {} |", r.label);
    }
    s.push_str("\n|---|");
    s.push_str(&"---|".repeat(rows.len()));
    s.push('\n');
    for m in methods {
        let _ = write!(s, "| {m} |");
        for r in rows {
            let c = cells
                .iter()
                .find(|c| &c.method == m && c.base == r.base && c.row == r.label);
            let _ = write!(s, " {} |", c.map_or("–".into(), j_cell));
        }
        s.push('\n');
    }
    s
}

/// The detailed table of one method: J and its terms, RMSEs, RMS rates, limit cycle.
pub fn method_table(cells: &[Cell], method: &str) -> String {
    let mut s = String::from(
        "| from | row | J | J_V | J_h | J_sat | J_δė | J_φ̇ | RMSE e_V [ft/s] | RMSE e_h [ft] | φ clipped [%] | δe clipped [%] | RMS δė [°/s] | RMS φ̇ [1/s] | limit cycle (φ, δe Hz) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for c in cells.iter().filter(|c| c.method == method) {
        let (ev, eh, sp, sd, rd, rp) = c.metrics.as_ref().map_or(
            (f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN, f64::NAN),
            |m| {
                (
                    m.rmse_e_v_ft_s,
                    m.rmse_e_h_ft,
                    100.0 * m.phi_saturated_fraction,
                    100.0 * m.delta_e_saturated_fraction,
                    m.rms_delta_e_rate_deg_s,
                    m.rms_phi_rate_per_s,
                )
            },
        );
        let k = &c.cost;
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            c.base,
            c.row,
            j_cell(c),
            g(k.velocity),
            g(k.altitude),
            g(k.saturation),
            g(k.delta_e_rate),
            g(k.phi_rate),
            g(ev),
            g(eh),
            g(sp),
            g(sd),
            g(rd),
            g(rp),
            lc(c)
        );
    }
    s
}

/// The figure of one base: log₁₀ J against each factor's levels, one line per method (a run that
/// leaves the envelope has the failure cost, J ≥ 10⁶: log₁₀ J ≥ 6).
pub fn figure(cells: &[Cell], methods: &[String], base: &str) -> Figure {
    let mut fig = Figure::new(
        format!(
            "Case 1, one factor at a time from the {base} loop: log10 J (smooth cost; >= 6: left the envelope)"
        ),
        3,
    );
    let panels: [PanelSpec; 5] = [
        ("noise", "noise factor", "noise", |l| l.noise),
        ("actuators", "actuators (0 off, 1 on)", "actuators", |l| {
            f64::from(u8::from(l.actuators))
        }),
        ("control rate", "log10 control rate [Hz]", "rate", |l| {
            l.rate_hz.log10()
        }),
        ("input delay", "input delay [ms]", "delay", |l| l.delay_ms),
        ("latency", "measurement latency [ms]", "latency", |l| {
            l.latency_ms
        }),
    ];
    for (title, x_label, factor, x_of) in panels {
        let mut p = Panel::new(title, x_label, "log10 J");
        for (i, m) in methods.iter().enumerate() {
            let mut pts: Vec<(f64, f64)> = cells
                .iter()
                .filter(|c| {
                    &c.method == m && c.base == base && (c.factor == factor || c.factor == "base")
                })
                .map(|c| (x_of(&c.levels), c.cost.total.log10()))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (x, y) = pts.into_iter().unzip();
            // the palette has seven colours: an eighth method and beyond are drawn as dots
            let s = Series::new(m.clone(), x, y);
            p = p.with_series(if i >= 7 { s.as_markers() } else { s });
        }
        fig = fig.with_panel(p);
    }
    fig
}

fn section(
    cells: &[Cell],
    methods: &[String],
    rows: &[Row],
    command: &str,
    variant: &[String],
    figures: Option<&Path>,
) -> String {
    let sec = ablation_section();
    let mut s = format!(
        "{}\n## Ablation, one factor at a time (Case 1, beyond the paper)\n\n\
Written by `{command}` (`crates/hsv-cli/src/ablation.rs`). Each method flies Case 1 (600 s, one run, \
the scenario's noise seed) with the gains of `scenarios/` — tuned on the ideal loop, except a scenario \
tuned on the realistic variant where its name says so. The **realistic loop** is `{}`: 100 Hz \
control, the representative actuators (docs/actuators.md), air-data noise at a published level \
(σ_α = 0.2°, the RT-FADS flight agreement of Whitmore et al. 1995, docs/actuators.md) and a \
measurement latency of one control period (10 ms). The **ideal loop** is the paper's reproduction: \
1 kHz control, no actuators, noise, latency or delay. The first table changes one factor of the \
realistic loop at a time (noise ×0 or ×10 on every σ, both actuator models removed, the control \
rate 1000 or 50 Hz with the latency kept at one period, a pure input delay of 10 or 20 ms on both \
inputs, no latency); the second adds one factor to the ideal loop at a time (the realistic noise \
×1 or ×10, the actuators, 100 or 50 Hz control, an input delay of 10 or 20 ms, a 10-ms latency). \
J is the smooth cost of the tuning study (docs/tuning.md §8): J = J_V + J_h + J_sat + J_δė + J_φ̇ \
with J_V = RMSE e_V / 0.0048 ft/s, J_h = RMSE e_h / 0.5751 ft, J_sat = 10 (φ and δe clipped \
fractions), J_δė = 0.1 RMS δė / 0.72 °/s, J_φ̇ = 0.1 RMS φ̇ / 0.097 1/s. **†**: `metrics.oscillation` \
flags a limit cycle (an RMS input rate above the actuator's rate limit / √2 sustained for 10 s at \
≥ 1 Hz: a command no representative actuator can follow, whether self-sustained or noise-driven). \
`fails (envelope, t)`: the run left the envelope at t. What the table shows, factor by factor: \
[margins.md](margins.md#ablation-one-factor-at-a-time).\n",
        sec.begin,
        variant.join(" "),
    );
    for (base, title) in [
        ("realistic", "From the realistic loop: one factor changed"),
        ("ideal", "From the ideal loop: one factor added"),
    ] {
        let rs: Vec<Row> = rows.iter().filter(|r| r.base == base).cloned().collect();
        let _ = write!(
            s,
            "\n### {title} (J)\n\n{}",
            summary_table(cells, methods, &rs)
        );
        if let Some(f) = figures {
            let _ = write!(
                s,
                "\n![ablation from the {base} loop]({})\n",
                f.join(format!("ablation-{base}.png")).display()
            );
        }
    }
    s.push_str("\n### Every run: J, its terms, errors, input rates, limit cycle\n");
    for m in methods {
        let _ = write!(s, "\n#### {m}\n\n{}", method_table(cells, m));
    }
    let _ = writeln!(s, "\n{}", sec.end);
    s
}

/// The ablation section of docs/results.md (kept by `hsv report`).
pub(crate) fn ablation_section() -> Section {
    Section {
        begin: "<!-- ablation:begin (hsv ablation; kept by hsv report) -->".into(),
        end: "<!-- ablation:end -->".into(),
    }
}

/// `p` as given, or under the workspace `root` when it is relative and does not exist as given.
fn at_root(root: &Path, p: &Path) -> PathBuf {
    if p.is_relative() && !p.exists() {
        root.join(p)
    } else {
        p.to_path_buf()
    }
}

/// The methods to fly: the manifest's Case 1 methods by label, then the scenario files.
fn chosen_methods(a: &AblationArgs, root: &Path, manifest: &Path) -> Result<Vec<Method>> {
    let wanted: Vec<String> = if a.methods.is_empty() {
        DEFAULT_METHODS.iter().map(|s| s.to_string()).collect()
    } else {
        a.methods.clone()
    };
    let mut all = crate::report::case_methods(manifest, "case1")?;
    let mut methods: Vec<Method> = Vec::new();
    for w in &wanted {
        let Some(i) = all.iter().position(|m| &m.label == w) else {
            let known: Vec<&str> = all.iter().map(|m| m.label.as_str()).collect();
            bail!(
                "{} has no Case 1 method labelled `{w}` (known: {})",
                manifest.display(),
                known.join("; ")
            );
        };
        let cm = all.swap_remove(i);
        methods.push(Method {
            label: cm.label.clone(),
            load: Box::new(move |set| cm.load(set)),
        });
    }
    for p in &a.scenarios {
        let p = at_root(root, p);
        let name = hsv_scenario::load_scenario(&p, &[])?.name;
        methods.push(Method {
            label: format!("{name} (own scenario)"),
            load: Box::new(move |set| Ok(hsv_scenario::load_scenario(&p, set)?)),
        });
    }
    Ok(methods)
}

/// The `hsv ablation` command line that reproduces the run (as the section quotes it).
fn command_line(a: &AblationArgs) -> String {
    let mut command = format!("hsv ablation --variant {}", a.variant);
    for m in &a.methods {
        let _ = write!(command, " --method '{m}'");
    }
    for p in &a.scenarios {
        let _ = write!(command, " --scenario {}", p.display());
    }
    if a.results.is_some() {
        command.push_str(" --results docs/results.md");
    }
    command
}

/// `hsv ablation`.
pub fn ablation_cmd(a: AblationArgs) -> Result<ExitCode> {
    let root = hsv_scenario::workspace_root();
    let manifest = at_root(&root, &a.manifest);
    let tuning = at_root(&root, &a.tuning);
    let variant = variant_set(&tuning, &a.variant)?;
    let mut extra = Vec::new();
    if let Some(t) = a.t_final {
        extra.push(format!("run.t-final-s={t}"));
    }
    let methods = chosen_methods(&a, &root, &manifest)?;
    let rows = rows();
    let jobs = a
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, usize::from));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("building the thread pool")?;
    let tasks: Vec<(usize, usize)> = (0..methods.len())
        .flat_map(|m| (0..rows.len()).map(move |r| (m, r)))
        .collect();
    let started = std::time::Instant::now();
    let cells: Vec<Cell> = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(mi, ri)| fly(&methods[mi], &variant, &extra, &rows[ri]))
            .collect::<Result<Vec<_>>>()
    })?;
    let elapsed = started.elapsed().as_secs_f64();
    let labels: Vec<String> = methods.iter().map(|m| m.label.clone()).collect();
    let command = command_line(&a);
    let md = section(&cells, &labels, &rows, &command, &variant, None);
    println!("{md}");
    eprintln!("{} runs in {elapsed:.0} s on {jobs} threads", cells.len());
    let figs: Vec<(&str, Figure)> = ["realistic", "ideal"]
        .into_iter()
        .map(|b| (b, figure(&cells, &labels, b)))
        .collect();
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let json = serde_json::to_string_pretty(&serde_json::json!({
            "command": command,
            "variant": a.variant,
            "variant_set": variant,
            "rows": rows,
            "cells": cells,
        }))?;
        for (name, text) in [("ablation.json", &json), ("ablation.md", &md)] {
            let p = out.join(name);
            hsv_scenario::output::write_atomic(&p, |w| w.write_all(text.as_bytes()))
                .with_context(|| format!("writing {}", p.display()))?;
        }
        for (b, f) in &figs {
            render(f, &out.join(format!("ablation-{b}")))?;
        }
    }
    if let Some(results) = &a.results {
        let dir = results.parent().unwrap_or(Path::new(".")).join("figures");
        for (b, f) in &figs {
            render(f, &dir.join(format!("ablation-{b}")))?;
        }
        let text = section(
            &cells,
            &labels,
            &rows,
            &command,
            &variant,
            Some(Path::new("figures")),
        );
        write_section(results, &ablation_section(), &text)?;
        println!("wrote the ablation section of {}", results.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flight() -> Vec<String> {
        let root = hsv_scenario::workspace_root();
        variant_set(&root.join("scenarios/tuning.toml"), "flight").unwrap()
    }

    #[test]
    fn each_row_changes_one_factor_of_its_base_and_the_settings_follow() {
        let rows = rows();
        for r in &rows {
            let (l, b) = (r.levels, if r.base == "ideal" { IDEAL } else { REALISTIC });
            let changed = [
                (l.noise - b.noise).abs() > 1e-12,
                l.actuators != b.actuators,
                (l.rate_hz - b.rate_hz).abs() > 1e-9,
                (l.delay_ms - b.delay_ms).abs() > 1e-12,
                // the latency follows the rate in the realistic loop (one period)
                (l.latency_ms - b.latency_ms).abs() > 1e-12 && r.factor != "rate",
            ]
            .iter()
            .filter(|&&c| c)
            .count();
            let want = usize::from(r.factor != "base");
            assert_eq!(changed, want, "{} {}", r.base, r.label);
        }
        assert_eq!(rows.len(), 18);
        let root = hsv_scenario::workspace_root();
        let scenario = root.join("scenarios/case1-nominal.toml");
        let variant = flight();
        // the realistic loop's latency is the variant's
        assert!(
            variant.iter().any(|s| s == "sensor.delay-s=0.01"),
            "{variant:?}"
        );
        let load = |base: &str, label: &str| {
            let r = rows
                .iter()
                .find(|r| r.base == base && r.label == label)
                .unwrap_or_else(|| panic!("{base} {label}"));
            let mut s =
                hsv_scenario::load_scenario(&scenario, &row_overrides(&variant, r)).unwrap();
            apply(&mut s, &r.levels);
            s
        };
        let real = load("realistic", "realistic loop");
        // 100 Hz over the 1 ms plant step, a one-period latency, the published α noise, actuators
        assert_eq!(real.control_every, 10);
        assert_eq!(real.paths.sensor_delay_steps, 1);
        assert_eq!(real.paths.input_delay_steps, 0);
        assert!((real.noise.alpha.to_degrees() - 0.2).abs() < 1e-12);
        assert!(real.actuators.elevator.is_some() && real.actuators.throttle.is_some());
        let ten = load("realistic", "noise ×10");
        assert!((ten.noise.alpha / real.noise.alpha - 10.0).abs() < 1e-12);
        assert!((ten.noise.h / real.noise.h - 10.0).abs() < 1e-12);
        assert!(load("realistic", "noise ×0").noise.v.abs() < 1e-300);
        let off = load("realistic", "actuators off");
        assert!(!off.actuators.any() && off.control_every == 10);
        let slow = load("realistic", "control 50 Hz");
        assert_eq!((slow.control_every, slow.paths.sensor_delay_steps), (20, 1));
        assert_eq!(load("realistic", "control 1000 Hz").control_every, 1);
        assert_eq!(
            load("realistic", "input delay 20 ms")
                .paths
                .input_delay_steps,
            2
        );
        assert_eq!(load("realistic", "latency 0").paths.sensor_delay_steps, 0);
        let ideal = load("ideal", "ideal loop");
        assert_eq!(
            (ideal.control_every, ideal.paths.sensor_delay_steps),
            (1, 0)
        );
        assert!(!ideal.actuators.any() && ideal.noise.alpha.abs() < 1e-300);
        let noisy = load("ideal", "noise ×1");
        assert!((noisy.noise.alpha.to_degrees() - 0.2).abs() < 1e-12);
        assert!(!noisy.actuators.any() && noisy.control_every == 1);
        let act = load("ideal", "actuators on");
        assert!(act.actuators.elevator.is_some() && act.noise.h.abs() < 1e-300);
        assert_eq!(
            load("ideal", "input delay 10 ms").paths.input_delay_steps,
            10
        );
        assert_eq!(load("ideal", "latency 10 ms").paths.sensor_delay_steps, 10);
        let hundred = load("ideal", "control 100 Hz");
        assert_eq!(
            (hundred.control_every, hundred.paths.sensor_delay_steps),
            (10, 0)
        );
    }

    #[test]
    fn an_unknown_variant_is_named() {
        let root = hsv_scenario::workspace_root();
        let e = variant_set(&root.join("scenarios/tuning.toml"), "nope").unwrap_err();
        assert!(e.to_string().contains("[variants.nope]"), "{e}");
    }
}
