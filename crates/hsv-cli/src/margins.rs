//! `hsv margins SCENARIO [--set k=v]… | --manifest scenarios/report.toml`: nonlinear robustness
//! margins of a method (beyond the paper). Each margin is found on the nonlinear simulation of the
//! scenario (Case 1) by bracketing and bisection, and each is a **stability** margin: a run passes
//! when it completes (no envelope exit, nothing non-finite) **without a limit cycle** — the
//! verdict of every run's `metrics.oscillation` (`hsv_sim::oscillation`: a sustained oscillation of
//! φ or δe at 1 Hz or more whose RMS rate exceeds the representative actuator's rate limit / √2),
//! and with neither input clipped in more than half the control steps
//! ([`MAX_SATURATED_FRACTION`]: the loop closed at both inputs):
//!
//! - **time-delay margin**: the largest pure input delay, a whole number d of control steps
//!   (`actuator.delay-s`, on both inputs), that passes; beside it, in their own columns, the
//!   **tracking-bounded delay** (the largest d at which the run also stays, from
//!   [`Criterion::after_s`] on, within |e_h| ≤ 5 ft and |e_V| ≤ 1 ft/s: a performance threshold,
//!   not a stability margin) and the linear estimate, the largest d at which the closed loop
//!   linearised at the start trim (`hsv closed-loop`, with the delay line in its state) is stable;
//! - **elevator bandwidth**: the lowest natural frequency ω \[rad/s\] of a second-order elevator
//!   actuator (ζ = 0.7, no rate limit, so that the bandwidth alone is measured) that passes, and
//!   the largest time constant τ \[s\] of a first-order fuel-ratio actuator (no rate limit);
//! - **gain margins**: the largest and smallest factor on the applied φ and on the applied δe
//!   (`actuator.phi-gain`, `actuator.delta-e-gain`) that pass. The factor multiplies the absolute
//!   input, so it also moves the trim the loop must find: a factor below the trim's φ / φ_max
//!   cannot be flown at all (thrust authority, not a gain margin);
//! - **Case 3 amplitude**: the largest k (the `scale` of every Case 3 disturbance term, the paper's
//!   0.5 by default) with which the scenario's method completes the Case 3 run (survives).
//!
//! Beside them, the **loop-at-a-time linear margins** of each method's loop broken at δe and at φ
//! at both trims (`hsv_sim::loop_margins`, as `hsv closed-loop --margins`: gain up and down, phase,
//! delay, disk), a second table, each broken-loop system written under `--out DIR/broken-loop/`;
//! docs/actuators.md sets the two side by side.
//!
//! Each search is deterministic (bracket from the nominal value by doubling, then bisection, in
//! log space for the continuous ones, to a relative width of [`REL_TOL`]); the searches run in
//! parallel (rayon, `--jobs`), and the result does not depend on the thread count. A value at the
//! end of its search range is reported as a bound (`≥ 20`, say).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use clap::Args;
use hsv_scenario::closed_loop::{LoopInput, LoopMargins};
use hsv_scenario::{Settings, load_scenario};

use crate::report::{Section, write_section};
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::Serialize;

/// Arguments of `hsv margins`.
#[derive(Args)]
pub struct MarginsArgs {
    /// Scenario file (its method on Case 1); or give --manifest.
    pub scenario: Option<PathBuf>,
    /// Override a scenario key (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub overrides: Vec<String>,
    /// Every method of this report manifest's Case 1 (`scenarios/report.toml`) instead.
    #[arg(long)]
    pub manifest: Option<PathBuf>,
    /// The Case 3 scenario whose disturbances are scaled by k (default: scenarios/case3-disturbance.toml).
    #[arg(long)]
    pub case3: Option<PathBuf>,
    /// Output folder: margins.json and margins.md (default: print only).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Also write the table into this results file, between the margins markers (docs/results.md).
    #[arg(long)]
    pub results: Option<PathBuf>,
    /// Threads (default: available parallelism); the result does not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Duration of each run, in seconds (default: the scenario's).
    #[arg(long)]
    pub t_final: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// What a run must do to pass: complete, and from `after_s` on keep |e_h| ≤ `e_h_ft` and
/// |e_V| ≤ `e_v_ft_s`.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Criterion {
    /// Start of the bounded interval \[s\].
    pub after_s: f64,
    /// Altitude bound \[ft\].
    pub e_h_ft: f64,
    /// Velocity bound \[ft/s\].
    pub e_v_ft_s: f64,
}

/// The bounds: after 100 s, ±5 ft and ±1 ft/s.
pub const CRITERION: Criterion = Criterion {
    after_s: 100.0,
    e_h_ft: 5.0,
    e_v_ft_s: 1.0,
};

/// Relative width at which a continuous bisection stops (5 %).
pub const REL_TOL: f64 = 0.05;
/// Largest input delay tried \[control steps\].
const MAX_DELAY_STEPS: u64 = 1024;
/// Largest delay tried by the linear estimate \[control steps\] (the linearised state grows by 2 per step).
const MAX_LINEAR_DELAY_STEPS: u64 = 256;
/// |μ| up to 1 + this counts as stable in the linear estimate: an adaptive observer's weights have
/// n − 1 neutral directions (μ = 1 within the rounding of the central differences).
const NEUTRAL: f64 = 1e-9;
/// Search ranges: elevator ω \[rad/s\], fuel-ratio lag τ \[s\], gains up and down, Case 3 k.
const OMEGA_RANGE: (f64, f64) = (0.5, 500.0);
const TAU_RANGE: (f64, f64) = (0.002, 5.0);
const GAIN_UP_MAX: f64 = 20.0;
const GAIN_DOWN_MIN: f64 = 0.02;
const K_RANGE: (f64, f64) = (0.5, 64.0);
/// Record period of the margin runs \[s\] (the bounds are checked on these samples).
const RECORD_S: f64 = 0.05;

/// A margin found by a search: the value, and whether the search ended at its range's bound
/// (then the margin is at least, or at most, `value`).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Found {
    /// The value (the last passing one).
    pub value: Option<f64>,
    /// The search ran to the end of its range without failing.
    pub at_range_end: bool,
}

impl Found {
    fn cell(&self, digits: usize, bound: &str) -> String {
        match self.value {
            None => "fails at nominal".into(),
            Some(v) if self.at_range_end => format!("{bound} {v:.digits$}"),
            Some(v) => format!("{v:.digits$}"),
        }
    }
}

/// The margins of one method.
#[derive(Debug, Clone, Serialize)]
pub struct Margins {
    /// The method (label).
    pub method: String,
    /// Control period Δ \[s\].
    pub control_period_s: f64,
    /// Time-delay margin \[control steps\] (nonlinear: completes without a limit cycle).
    pub delay_steps: Found,
    /// The largest delay that also keeps the tracking bounds of [`CRITERION`] \[control steps\]
    /// (a performance threshold, not a stability margin).
    pub delay_steps_tracking: Found,
    /// Its linear estimate \[control steps\] (stability of the linearised loop; `None`: the method
    /// does not expose its state, with the reason).
    pub delay_steps_linear: Result<Found, String>,
    /// Lowest elevator natural frequency \[rad/s\].
    pub elevator_omega_rad_s: Found,
    /// Largest time constant of a first-order fuel-ratio actuator \[s\].
    pub throttle_tau_s: Found,
    /// Largest factor on φ.
    pub phi_gain_up: Found,
    /// Smallest factor on φ.
    pub phi_gain_down: Found,
    /// Largest factor on δe.
    pub delta_e_gain_up: Found,
    /// Smallest factor on δe.
    pub delta_e_gain_down: Found,
    /// Largest Case 3 amplitude k survived.
    pub case3_k: Found,
    /// Number of simulations flown.
    pub runs: usize,
    /// The loop-at-a-time linear margins at each input and trim (`Err`: the loop could not be
    /// broken or linearised there, with the reason).
    pub linear_loops: Result<Vec<LoopFigures>, String>,
    /// The feasibility verdict of the nominal loop against the floors of
    /// [`hsv_tune::feasibility`] (`Err`: it could not be judged, with the reason).
    pub feasibility: Result<hsv_tune::feasibility::Feasibility, String>,
}

/// The loop-at-a-time linear margins of the loop broken at one input at one trim
/// (`hsv_sim::loop_margins`; `None` in a margin: no crossing, an infinite margin).
#[derive(Debug, Clone, Serialize)]
pub struct LoopFigures {
    /// `start` or `end` trim.
    pub point: &'static str,
    /// `delta_e` or `phi`.
    pub input: &'static str,
    /// The nominal closed loop is stable.
    pub stable: bool,
    /// Upward gain margin \[dB\].
    pub gain_up_db: Option<f64>,
    /// Downward gain margin \[dB\] (negative).
    pub gain_down_db: Option<f64>,
    /// Phase margin \[deg\].
    pub phase_deg: Option<f64>,
    /// Delay margin \[ms\].
    pub delay_ms: Option<f64>,
    /// Symmetric disk margin α \[-\].
    pub disk_alpha: Option<f64>,
    /// The disk's gain range, low and high \[dB\] (high `None`: infinite).
    pub disk_gain_db: Option<(f64, Option<f64>)>,
    /// The disk's phase range ± \[deg\].
    pub disk_phase_deg: Option<f64>,
}

impl LoopFigures {
    fn of(point: &'static str, input: LoopInput, m: &LoopMargins) -> Self {
        LoopFigures {
            point,
            input: input.name(),
            stable: m.stable,
            gain_up_db: m.gain_up.map(|g| g.db),
            gain_down_db: m.gain_down.map(|g| g.db),
            phase_deg: m.phase.map(|p| p.deg),
            delay_ms: m.delay.map(|d| d.seconds * 1e3),
            disk_alpha: m.disk.map(|d| d.alpha),
            disk_gain_db: m.disk.map(|d| (d.gain_low_db, d.gain_high_db)),
            disk_phase_deg: m.disk.map(|d| d.phase_deg),
        }
    }
}

/// The loop-at-a-time linear margins of each method at both trims; with `dir`, each broken-loop
/// system is written to `dir/<method>/POINT-INPUT.json` (`hsv closed-loop --margins`' format).
fn linear_loops(methods: &[Method], dir: Option<&Path>) -> Vec<Result<Vec<LoopFigures>, String>> {
    methods
        .iter()
        .map(|m| {
            let sub = dir.map(|d| d.join(slug(&m.label)));
            crate::closed_loop::broken_loop_margins(&m.case1, &m.label, sub.as_deref())
                .map(|v| {
                    v.iter()
                        .map(|(p, i, lm)| LoopFigures::of(p, *i, lm))
                        .collect()
                })
                .map_err(|e| format!("{e:#}"))
        })
        .collect()
}

/// A file-name form of a label: lower case, runs of other characters as one `-`.
fn slug(label: &str) -> String {
    let mut s = String::new();
    for c in label.chars() {
        if c.is_ascii_alphanumeric() {
            s.push(c.to_ascii_lowercase());
        } else if !s.ends_with('-') {
            s.push('-');
        }
    }
    s.trim_matches('-').to_string()
}

/// One method to measure: its Case 1 settings and its Case 3 settings at a given k.
struct Method {
    label: String,
    case1: Settings,
    /// The Case 3 perturbations at amplitude k.
    case3: Arc<dyn Fn(f64) -> Result<hsv_dynamics::Perturbations> + Send + Sync>,
}

/// Whether a run of `s` meets `c` (a build error is an error, a failed run a `false`).
pub fn passes(s: &Settings, c: &Criterion) -> Result<bool> {
    let out = hsv_scenario::run(s).context("building the loop")?;
    if out.termination.kind() != "completed" {
        return Ok(false);
    }
    let cols = ["t", "v", "v_ref", "h", "h_ref"].map(|n| out.column(n));
    let [Some(t), Some(v), Some(vr), Some(h), Some(hr)] = cols else {
        bail!("the trace lacks t, v, v_ref, h or h_ref");
    };
    Ok((0..t.len())
        .filter(|&i| t[i] >= c.after_s)
        .all(|i| (h[i] - hr[i]).abs() <= c.e_h_ft && (v[i] - vr[i]).abs() <= c.e_v_ft_s))
}

/// Largest fraction of control steps an input may spend clipped in a passing run: beyond it the
/// loop is open at that input most of the time (a lost authority, such as a φ factor too small to
/// reach the trim thrust), not a stable closed loop.
pub const MAX_SATURATED_FRACTION: f64 = 0.5;

/// Whether a run completes without a limit cycle and with neither input clipped in more than
/// [`MAX_SATURATED_FRACTION`] of the control steps (the stability criterion of every margin but
/// the tracking-bounded delay and the Case 3 amplitude).
pub fn stable(s: &Settings) -> Result<bool> {
    let out = hsv_scenario::run_quiet(s).context("building the loop")?;
    let m = &out.metrics;
    Ok(out.termination.kind() == "completed"
        && !m.oscillation.limit_cycle
        && m.phi.saturated_fraction <= MAX_SATURATED_FRACTION
        && m.delta_e_deg.saturated_fraction <= MAX_SATURATED_FRACTION)
}

/// Whether a run completes (survives).
fn survives(s: &Settings) -> Result<bool> {
    let out = hsv_scenario::run_quiet(s).context("building the loop")?;
    Ok(out.termination.kind() == "completed")
}

/// The largest integer in \[0, max\] at which `ok` holds, `ok` assumed monotone (true below a
/// threshold): doubling from 1, then bisection.
fn largest_integer(max: u64, mut ok: impl FnMut(u64) -> Result<bool>) -> Result<Found> {
    if !ok(0)? {
        return Ok(Found {
            value: None,
            at_range_end: false,
        });
    }
    let (mut lo, mut hi) = (0u64, 1u64);
    loop {
        if hi > max {
            return Ok(Found {
                value: Some(lo as f64),
                at_range_end: true,
            });
        }
        if ok(hi)? {
            lo = hi;
            hi *= 2;
        } else {
            break;
        }
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        if ok(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(Found {
        value: Some(lo as f64),
        at_range_end: false,
    })
}

/// The passing value farthest from `nominal` toward `end` (either direction), `ok` assumed to
/// hold from `nominal` up to a threshold: geometric bracketing by factors of 2, then bisection in
/// log space to [`REL_TOL`].
fn farthest(nominal: f64, end: f64, mut ok: impl FnMut(f64) -> Result<bool>) -> Result<Found> {
    if !ok(nominal)? {
        return Ok(Found {
            value: None,
            at_range_end: false,
        });
    }
    let up = end > nominal;
    let step = if up { 2.0 } else { 0.5 };
    let beyond = |a: f64, b: f64| if up { a >= b } else { a <= b };
    let mut good = nominal;
    let mut bad = loop {
        let next = if beyond(good * step, end) {
            end
        } else {
            good * step
        };
        if ok(next)? {
            good = next;
            if beyond(good, end) {
                return Ok(Found {
                    value: Some(good),
                    at_range_end: true,
                });
            }
        } else {
            break next;
        }
    };
    while (bad / good).ln().abs() > REL_TOL.ln_1p() {
        let mid = (good * bad).sqrt();
        if ok(mid)? {
            good = mid;
        } else {
            bad = mid;
        }
    }
    Ok(Found {
        value: Some(good),
        at_range_end: false,
    })
}

/// The searches of one method, by name.
const SEARCHES: [&str; 10] = [
    "delay",
    "delay-tracking",
    "delay-linear",
    "omega",
    "tau",
    "phi-up",
    "phi-down",
    "de-up",
    "de-down",
    "case3-k",
];

type Outcome = (usize, Result<Found, String>, usize);

/// Runs search `which` of `m`; returns (index, result, runs flown).
fn search(m: &Method, which: usize, bar: &ProgressBar) -> Result<Outcome> {
    let c = CRITERION;
    let mut runs = 0usize;
    let base = &m.case1;
    let mut count = |r: Result<bool>| {
        runs += 1;
        bar.inc(1);
        r
    };
    let result: Result<Found, String> = match SEARCHES[which] {
        "delay" => Ok(largest_integer(MAX_DELAY_STEPS, |d| {
            let mut s = base.clone();
            s.paths.input_delay_steps = d as usize;
            count(stable(&s))
        })?),
        "delay-tracking" => Ok(largest_integer(MAX_DELAY_STEPS, |d| {
            let mut s = base.clone();
            s.paths.input_delay_steps = d as usize;
            count(passes(&s, &c))
        })?),
        "delay-linear" => linear_delay_margin(base, &mut count),
        "omega" => Ok(farthest(OMEGA_RANGE.1, OMEGA_RANGE.0, |w| {
            let mut s = base.clone();
            let (lo, hi) = s.limits.delta_e;
            s.actuators.elevator = Some(hsv_actuators::ElevatorActuator {
                omega: w,
                zeta: 0.7,
                rate_limit: 1e6,
                position: (lo, hi),
            });
            count(stable(&s))
        })?),
        "tau" => Ok(farthest(TAU_RANGE.0, TAU_RANGE.1, |tau| {
            let mut s = base.clone();
            s.actuators.throttle = Some(hsv_actuators::ThrottleActuator {
                tau,
                rate_limit: 1e6,
                range: s.limits.phi,
            });
            count(stable(&s))
        })?),
        name @ ("phi-up" | "phi-down" | "de-up" | "de-down") => {
            let end = if name.ends_with("up") {
                GAIN_UP_MAX
            } else {
                GAIN_DOWN_MIN
            };
            let phi = name.starts_with("phi");
            Ok(farthest(1.0, end, |g| {
                let mut s = base.clone();
                if phi {
                    s.paths.input_gain.phi = g;
                } else {
                    s.paths.input_gain.delta_e = g;
                }
                count(stable(&s))
            })?)
        }
        "case3-k" => Ok(farthest(K_RANGE.0, K_RANGE.1, |k| {
            let mut s = base.clone();
            s.perturbations = (m.case3)(k)?;
            // fly at least to the end of the disturbance window (the checked runs may be shorter)
            let end = s
                .perturbations
                .disturbances
                .iter()
                .map(|d| d.t_end)
                .filter(|t| t.is_finite())
                .fold(0.0, f64::max);
            s.t_final = s.t_final.max((end / s.dt).ceil() * s.dt);
            count(survives(&s))
        })?),
        other => bail!("unknown search {other}"),
    };
    Ok((which, result, runs))
}

/// The linear estimate of the delay margin: the largest d for which the closed loop linearised
/// at the start trim, with a d-step input delay, is stable (|μ| < 1 + [`NEUTRAL`]).
fn linear_delay_margin(
    base: &Settings,
    count: &mut impl FnMut(Result<bool>) -> Result<bool>,
) -> Result<Found, String> {
    let stable = |d: u64| -> Result<bool, String> {
        let mut s = base.clone();
        s.paths.input_delay_steps = d as usize;
        hsv_scenario::closed_loop::linearize_closed_loop(&s, s.trim.v, s.trim.h, 0.0)
            .map(|l| l.spectral_radius() < 1.0 + NEUTRAL)
            .map_err(|e| e.to_string())
    };
    // the method must expose its state: a failure at d = 0 is reported as the reason
    stable(0)?;
    let mut err = None;
    let found = largest_integer(MAX_LINEAR_DELAY_STEPS, |d| {
        count(Ok(match stable(d) {
            Ok(b) => b,
            Err(e) => {
                err.get_or_insert(e);
                false
            }
        }))
    })
    .map_err(|e| e.to_string())?;
    match err {
        Some(e) if found.value.is_none() => Err(e),
        _ => Ok(found),
    }
}

/// Measures every margin of every method, the searches in parallel on `jobs` threads.
fn measure(methods: &[Method], jobs: usize, quiet: bool) -> Result<Vec<Margins>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .context("building the thread pool")?;
    let bar = if quiet {
        ProgressBar::hidden()
    } else {
        let style = ProgressStyle::with_template(
            "margins [{elapsed_precise}] {pos} runs ({per_sec}) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
        ProgressBar::new_spinner().with_style(style)
    };
    bar.set_message(format!(
        "{} methods x {} searches",
        methods.len(),
        SEARCHES.len()
    ));
    let tasks: Vec<(usize, usize)> = (0..methods.len())
        .flat_map(|m| (0..SEARCHES.len()).map(move |s| (m, s)))
        .collect();
    let results: Vec<Result<(usize, Outcome)>> = pool.install(|| {
        tasks
            .par_iter()
            .map(|&(mi, si)| search(&methods[mi], si, &bar).map(|o| (mi, o)))
            .collect()
    });
    bar.finish_and_clear();
    let mut per: Vec<Vec<Option<Result<Found, String>>>> =
        vec![vec![None; SEARCHES.len()]; methods.len()];
    let mut runs = vec![0usize; methods.len()];
    for r in results {
        let (mi, (si, found, n)) = r?;
        per[mi][si] = Some(found);
        runs[mi] += n;
    }
    let mut out = Vec::new();
    for (mi, m) in methods.iter().enumerate() {
        let mut take = |i: usize| per[mi][i].take().unwrap_or(Err("not run".into()));
        let ok = |r: Result<Found, String>| -> Result<Found> { r.map_err(anyhow::Error::msg) };
        out.push(Margins {
            method: m.label.clone(),
            control_period_s: m.case1.dt * m.case1.control_every as f64,
            delay_steps: ok(take(0))?,
            delay_steps_tracking: ok(take(1))?,
            delay_steps_linear: take(2),
            elevator_omega_rad_s: ok(take(3))?,
            throttle_tau_s: ok(take(4))?,
            phi_gain_up: ok(take(5))?,
            phi_gain_down: ok(take(6))?,
            delta_e_gain_up: ok(take(7))?,
            delta_e_gain_down: ok(take(8))?,
            case3_k: ok(take(9))?,
            runs: runs[mi],
            linear_loops: Err("not computed".into()),
            feasibility: Err("not computed".into()),
        });
    }
    Ok(out)
}

/// The feasibility of each method's nominal loop against the floors of
/// [`hsv_tune::feasibility`], from its nominal flight and its loop-at-a-time margins at both trims.
fn feasibility_of(
    m: &Method,
    loops: &Result<Vec<LoopFigures>, String>,
) -> Result<hsv_tune::feasibility::Feasibility, String> {
    use hsv_tune::feasibility::{Floors, LoopCheck, judge};
    let loops = loops.as_ref().map_err(Clone::clone)?;
    let s = &m.case1;
    let out = hsv_scenario::run_quiet(s).map_err(|e| e.to_string())?;
    let mt = &out.metrics;
    let flight = hsv_tune::feasibility::flight_check(out.termination.kind(), mt);
    let checks = loops
        .iter()
        .map(|l| LoopCheck {
            point: l.point,
            input: l.input,
            stable: l.stable,
            delay_s: l.delay_ms.map(|d| d * 1e-3),
            disk_alpha: l.disk_alpha,
        })
        .collect();
    Ok(judge(
        flight,
        checks,
        s.dt * s.control_every as f64,
        Floors::DEFAULT,
    ))
}

/// The feasibility table (markdown).
pub fn feasibility_table(ms: &[Margins]) -> String {
    let mut s =
        String::from("| method | feasible | violated floors (trim, input) |\n|---|---|---|\n");
    for m in ms {
        match &m.feasibility {
            Ok(f) => s.push_str(&format!(
                "| {} | {} | {} |\n",
                m.method,
                if f.feasible { "yes" } else { "**no**" },
                if f.violations.is_empty() {
                    "–".to_string()
                } else {
                    f.violations.join("; ")
                }
            )),
            Err(e) => s.push_str(&format!(
                "| {} | n/a | {} |\n",
                m.method,
                e.lines().next().unwrap_or("")
            )),
        }
    }
    s
}

/// The table (markdown).
pub fn table(ms: &[Margins]) -> String {
    let mut s = String::new();
    s.push_str("| method | delay margin, no limit cycle [ms] | tracking-bounded delay [ms] | linear estimate, both inputs [ms] | lowest elevator ω [rad/s] | largest fuel-ratio τ [s] | φ gain up | φ gain down | δe gain up | δe gain down | Case 3 k survived | runs |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for m in ms {
        let ms_of = |f: &Found| Found {
            value: f.value.map(|v| v * m.control_period_s * 1e3),
            ..*f
        };
        let lin = match &m.delay_steps_linear {
            Ok(f) => ms_of(f).cell(0, "≥"),
            Err(_) => "n/a (state not exposed)".into(),
        };
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            m.method,
            ms_of(&m.delay_steps).cell(0, "≥"),
            ms_of(&m.delay_steps_tracking).cell(0, "≥"),
            lin,
            m.elevator_omega_rad_s.cell(2, "≤"),
            m.throttle_tau_s.cell(3, "≥"),
            m.phi_gain_up.cell(2, "≥"),
            m.phi_gain_down.cell(3, "≤"),
            m.delta_e_gain_up.cell(2, "≥"),
            m.delta_e_gain_down.cell(3, "≤"),
            m.case3_k.cell(2, "≥"),
            m.runs
        ));
    }
    s
}

/// The loop-at-a-time linear margins of every method at the start trim (markdown).
pub fn linear_table(ms: &[Margins]) -> String {
    let mut s = String::from(
        "| method | input | gain up [dB] | gain down [dB] | phase [°] | delay [ms] | disk α | disk gain [dB] | disk phase [±°] |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let f = |x: Option<f64>, d: usize| x.map_or("∞".into(), |v| format!("{v:.d$}"));
    for m in ms {
        let loops = match &m.linear_loops {
            Ok(l) => l,
            Err(e) => {
                s.push_str(&format!(
                    "| {} | – | n/a ({}) | | | | | | |\n",
                    m.method,
                    e.lines().next().unwrap_or("")
                ));
                continue;
            }
        };
        for l in loops.iter().filter(|l| l.point == "start") {
            let input = if l.input == "phi" { "φ" } else { "δe" };
            if !l.stable {
                s.push_str(&format!(
                    "| {} | {input} | unstable | – | – | – | – | – | – |\n",
                    m.method
                ));
                continue;
            }
            let disk = l.disk_gain_db.map_or("–".into(), |(lo, hi)| {
                format!(
                    "{lo:+.2} / {}",
                    hi.map_or("∞".into(), |h| format!("{h:+.2}"))
                )
            });
            s.push_str(&format!(
                "| {} | {input} | {} | {} | {} | {} | {} | {disk} | {} |\n",
                m.method,
                f(l.gain_up_db, 2),
                f(l.gain_down_db, 2),
                f(l.phase_deg, 1),
                f(l.delay_ms, 2),
                f(l.disk_alpha, 3),
                f(l.disk_phase_deg, 1),
            ));
        }
    }
    s
}

fn section(ms: &[Margins], command: &str) -> String {
    let c = CRITERION;
    format!(
        "{}\n## Robustness margins (Case 1, beyond the paper)\n\n\
Measured by `{command}` on the nonlinear simulation (bisection; `crates/hsv-cli/src/margins.rs`). \
Every margin but two is a stability margin: the run completes without a limit cycle \
(`metrics.oscillation` of its summary: a sustained φ or δe oscillation at ≥ 1 Hz with an RMS rate \
above the representative actuator's rate limit / √2; docs/actuators.md), neither input clipped in \
more than half the control steps (the loop closed at both inputs). The tracking-bounded delay \
also keeps, after {} s, |e_h| ≤ {} ft and |e_V| ≤ {} ft/s: a performance threshold, not a margin. \
Delay: a pure delay of whole control steps on both inputs; its linear estimate is the stability \
limit of the closed loop linearised at the start trim with the delay line in its state (the \
loop-at-a-time linear margins are `hsv closed-loop --margins`). Elevator ω: a second-order actuator \
with ζ = 0.7 and no rate limit; fuel-ratio τ: a first-order actuator with no rate limit (the largest \
lag that passes). **Resolution**: the delays to one control step (1 ms at 1 kHz); every continuous \
margin to 5 % (the last passing and the first failing value of the bisection differ by less than \
a factor 1.05; the value given is the passing one). Gains multiply the applied input (so they also move the trim: a φ \
factor below the trim φ cannot be flown, a thrust-authority limit). Case 3 k: the scale of every \
Case 3 disturbance term (paper: 0.5) the method survives (completes). `≥`/`≤`: the search reached \
the end of its range. `fails at nominal` in the linear column: the linearised loop is unstable \
without any delay while the nonlinear loop flies; `n/a`: the method does not expose its state to \
the linearisation; the baselines are linearised about a point that is not quite an equilibrium \
(docs/baselines.md), so their estimates are indicative. Where the linear and the nonlinear figures \
disagree, and why, and the margins and ranking before and after the stability criterion: \
[margins.md](margins.md).\n\n{}\n### Loop-at-a-time linear margins (start trim)\n\nThe sampled closed loop linearised at the start trim and broken at one plant input (δe or φ) while the other stays closed (`hsv_sim::loop_margins`): the gain margins up and down, the phase margin, the delay margin (the smallest extra delay, at any gain crossover, that destabilises it) and the symmetric disk margin α with the simultaneous gain and phase variations it guarantees (Seiler, Packard & Gahinet 2020). `∞`: no crossing. Each broken-loop system (A, B, C, D, sample time, both trims) is written by `hsv margins --manifest scenarios/report.toml --out DIR` to `DIR/broken-loop/<method>/` (`hsv closed-loop SCENARIO --margins DIR` for one scenario), so that the figures can be checked with another tool.\n\n{}\n### Feasibility against the margin floors\n\nThe check a tuning study applies to a candidate (`hsv_tune::feasibility`): the nominal Case 1 flight completes without a limit cycle and with neither input clipped in more than half the steps, and the loop broken at each input, at both trims, is stable with a delay margin of at least two control periods and a symmetric disk margin α ≥ 2/3 (simultaneous ±6.02 dB and ±36.9°; the module docs justify the floors).\n\n{}\n{}\n",
        Section::margins().begin,
        c.after_s,
        c.e_h_ft,
        c.e_v_ft_s,
        table(ms),
        linear_table(ms),
        feasibility_table(ms),
        Section::margins().end
    )
}

/// The Case 3 perturbations of the scenario at `path` with every disturbance's `scale` = k (the
/// method's own controller flies them: only the perturbations are taken). Array entries cannot be
/// addressed by `--set`, so each term's shape is rescaled by k / (its file's `scale`, default 1).
fn case3_of(path: PathBuf) -> Result<impl Fn(f64) -> Result<hsv_dynamics::Perturbations>> {
    use hsv_dynamics::DisturbanceShape as S;
    let base = load_scenario(&path, &[])?.perturbations;
    if base.disturbances.is_empty() {
        bail!("{} has no [[disturbance]] to scale", path.display());
    }
    let text = std::fs::read_to_string(&path)?;
    let doc: toml::Table = text
        .parse()
        .with_context(|| format!("reading {}", path.display()))?;
    let scales: Vec<f64> = doc
        .get("disturbance")
        .and_then(|d| d.as_array())
        .map(|a| {
            a.iter()
                .map(|e| e.get("scale").and_then(|v| v.as_float()).unwrap_or(1.0))
                .collect()
        })
        .unwrap_or_default();
    if scales.len() != base.disturbances.len()
        || scales.iter().any(|k| k.is_nan() || k.abs() <= 0.0)
    {
        bail!(
            "{}: every [[disturbance]] needs a non-zero scale",
            path.display()
        );
    }
    Ok(move |k: f64| {
        let mut p = base.clone();
        for (d, k0) in p.disturbances.iter_mut().zip(&scales) {
            let f = k / k0;
            d.shape = match d.shape {
                S::Constant { value } => S::Constant { value: f * value },
                S::Sine {
                    amplitude,
                    omega,
                    phase,
                } => S::Sine {
                    amplitude: f * amplitude,
                    omega,
                    phase,
                },
                S::Ramp { slope } => S::Ramp { slope: f * slope },
            };
        }
        Ok(p)
    })
}

/// `hsv margins`.
pub fn margins_cmd(a: MarginsArgs) -> Result<ExitCode> {
    let root = hsv_scenario::workspace_root();
    let case3 = a
        .case3
        .clone()
        .unwrap_or_else(|| root.join("scenarios/case3-disturbance.toml"));
    let mut extra = a.overrides.clone();
    if let Some(t) = a.t_final {
        extra.push(format!("run.t-final-s={t}"));
    }
    extra.push(format!("run.record-period-s={RECORD_S}"));
    let mut methods = Vec::new();
    let command;
    match (&a.scenario, &a.manifest) {
        (Some(path), None) => {
            let s = load_scenario(path, &extra)?;
            command = format!("hsv margins {}", path.display());
            let f = case3_of(case3.clone())?;
            methods.push(Method {
                label: s.name.clone(),
                case1: s,
                case3: Arc::new(f),
            });
        }
        (None, Some(manifest)) => {
            command = format!("hsv margins --manifest {}", manifest.display());
            for m in crate::report::case_methods(manifest, "case1")? {
                let s = m.load(&extra)?;
                // Case 3 with this method: its own scenario's controller, the Case 3 disturbances
                let f = case3_of(case3.clone())?;
                methods.push(Method {
                    label: m.label,
                    case1: s,
                    case3: Arc::new(f),
                });
            }
        }
        _ => bail!("give a scenario or --manifest, not both"),
    }
    let jobs = a.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let mut ms = measure(&methods, jobs, a.quiet)?;
    let loops_dir = a.out.as_ref().map(|o| o.join("broken-loop"));
    for (m, l) in ms
        .iter_mut()
        .zip(linear_loops(&methods, loops_dir.as_deref()))
    {
        m.linear_loops = l;
    }
    for (m, method) in ms.iter_mut().zip(&methods) {
        m.feasibility = feasibility_of(method, &m.linear_loops);
    }
    let md = format!(
        "{}\n{}\n{}",
        table(&ms),
        linear_table(&ms),
        feasibility_table(&ms)
    );
    println!("{md}");
    if let Some(out) = &a.out {
        std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
        let json = serde_json::to_string_pretty(&serde_json::json!({
            "command": command,
            "criterion": CRITERION,
            "margins": ms,
        }))?;
        for (name, text) in [("margins.json", &json), ("margins.md", &md)] {
            let p = out.join(name);
            hsv_scenario::output::write_atomic(&p, |w| w.write_all(text.as_bytes()))
                .with_context(|| format!("writing {}", p.display()))?;
        }
    }
    if let Some(results) = &a.results {
        write_section(results, &Section::margins(), &section(&ms, &command))?;
        println!("wrote the margins section of {}", results.display());
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::existing_section;

    #[test]
    fn the_integer_search_finds_the_last_passing_value() {
        for threshold in [0u64, 1, 2, 3, 17, 64, 100] {
            let mut calls = 0;
            let f = largest_integer(1024, |d| {
                calls += 1;
                Ok(d <= threshold)
            })
            .unwrap();
            assert_eq!(f.value, Some(threshold as f64), "threshold {threshold}");
            assert!(!f.at_range_end && calls <= 2 * 11 + 2, "{calls} calls");
        }
        let none = largest_integer(8, |_| Ok(false)).unwrap();
        assert_eq!(none.value, None);
        let all = largest_integer(8, |_| Ok(true)).unwrap();
        assert!(all.at_range_end && all.value == Some(8.0));
    }

    #[test]
    fn the_continuous_search_brackets_within_the_tolerance_both_ways() {
        for (nominal, end, threshold) in [(1.0, 20.0, 3.7), (1.0, 0.02, 0.31), (500.0, 0.5, 12.0)] {
            let up = end > nominal;
            let f = farthest(nominal, end, |g| {
                Ok(if up { g <= threshold } else { g >= threshold })
            })
            .unwrap();
            let v = f.value.unwrap();
            assert!(!f.at_range_end);
            // the passing side of the threshold, within 5 %
            assert!(if up { v <= threshold } else { v >= threshold }, "{v}");
            assert!(
                (v / threshold).ln().abs() <= REL_TOL.ln_1p() + 1e-12,
                "{v} vs {threshold}"
            );
        }
        let capped = farthest(1.0, 20.0, |_| Ok(true)).unwrap();
        assert!(capped.at_range_end && capped.value == Some(20.0));
    }

    #[test]
    fn the_results_section_is_replaced_in_place() {
        let dir = std::env::temp_dir().join(format!("hsv-margins-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("results.md");
        std::fs::write(&p, "# Results\n\ntext\n").unwrap();
        let m = Section::margins();
        let (b, e) = (m.begin.clone(), m.end.clone());
        write_section(&p, &m, &format!("{b}\none\n{e}\n")).unwrap();
        write_section(&p, &m, &format!("{b}\ntwo\n{e}\n")).unwrap();
        let t = std::fs::read_to_string(&p).unwrap();
        assert_eq!(t, format!("# Results\n\ntext\n\n{b}\ntwo\n{e}\n"));
        assert_eq!(
            existing_section(&p, &m).unwrap(),
            format!("{b}\ntwo\n{e}\n")
        );
        // other sections go beside it and leave it as it is; the report keeps them all, in order
        let t = Section::tuning(None);
        let r = Section::tuning(Some("realistic"));
        write_section(&p, &t, &format!("{}\nthree\n{}\n", t.begin, t.end)).unwrap();
        write_section(&p, &r, &format!("{}\nfour\n{}\n", r.begin, r.end)).unwrap();
        assert_eq!(
            existing_section(&p, &m).unwrap(),
            format!("{b}\ntwo\n{e}\n")
        );
        assert_eq!(
            existing_section(&p, &t).unwrap(),
            format!("{}\nthree\n{}\n", t.begin, t.end)
        );
        let all = crate::report::marked_sections(&std::fs::read_to_string(&p).unwrap());
        assert_eq!(
            all,
            [
                format!("{b}\ntwo\n{e}\n"),
                format!("{}\nthree\n{}\n", t.begin, t.end),
                format!("{}\nfour\n{}\n", r.begin, r.end)
            ]
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
