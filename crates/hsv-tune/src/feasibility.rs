//! The feasibility check of a tuned candidate (beyond the paper, whose gains are
//! chosen for tracking only, spec `fahv-model.md` §6.1): a candidate is **feasible** when its loop
//! flies without a limit cycle and meets documented stability-margin floors at each input. A
//! study with `feasibility = true` (`hsv_tune::procedure`, docs/tuning.md §12) judges every
//! completed candidate of its searches by [`candidate_verdict`] and ranks an infeasible one after
//! every feasible one ([`crate::CostWeights::infeasible`]); [`feasible`] is the check of one
//! scenario.
//!
//! A candidate is feasible when
//!
//! 1. **the flight** of the scenario completes (no envelope exit, nothing non-finite), its
//!    `metrics.oscillation` verdict (`hsv_sim::oscillation`) is `limit_cycle: false`, and neither
//!    input is clipped in more than [`Floors::max_saturated_fraction`] of the control steps (the
//!    criterion of `hsv margins`: a loop open at an input most of the time is not a stable
//!    closed loop), and
//! 2. **the loop broken at each input** (δe, φ; the other closed), linearised at the start and at
//!    the end trim (`hsv_scenario::closed_loop::broken_loop`, `hsv_sim::loop_margins`), is stable
//!    and has
//!    - a **delay margin of at least [`Floors::delay_periods`] control periods** (default 2: one
//!      period of computation and one of transport are the least a sampled implementation adds to
//!      the loop; 20 ms at 100 Hz, 2 ms at 1 kHz), and
//!    - a **symmetric disk margin α ≥ [`Floors::disk_alpha`]** (default 2/3: the loop stays stable
//!      for simultaneous gain changes in [×0.5, ×2], ±6.02 dB, and phase changes of ±36.9°, Seiler,
//!      Packard & Gahinet 2020; the ±6 dB of the classical gain-margin requirement of MIL-F-9490D,
//!      with its 45° phase margin relaxed to the ≈ 37° the disk gives for the same α).
//!
//! Every violated floor is listed with the trim and the input where it fails. The linear floors
//! need the controller to expose its state (every built-in method does); a scenario whose loop
//! cannot be broken is an error, not an infeasible candidate.

use anyhow::{Context, Result};
use hsv_scenario::Settings;
use hsv_scenario::closed_loop::{LoopInput, LoopMargins, broken_loop, loop_margins};
use serde::{Deserialize, Serialize};

/// The floors of [`feasible`] (module docs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Floors {
    /// Smallest delay margin at each input and trim \[control periods\] (default 2).
    pub delay_periods: f64,
    /// Smallest symmetric disk margin α at each input and trim \[-\] (default 2/3: ±6.02 dB,
    /// ±36.9°).
    pub disk_alpha: f64,
    /// Largest fraction of control steps an input may spend clipped in the flight \[-\] (0.5).
    pub max_saturated_fraction: f64,
}

impl Floors {
    /// The documented defaults (module docs).
    pub const DEFAULT: Floors = Floors {
        delay_periods: 2.0,
        disk_alpha: 2.0 / 3.0,
        max_saturated_fraction: 0.5,
    };
}

impl Default for Floors {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// What the flight of a candidate did, as far as feasibility is concerned.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightCheck {
    /// `completed`, `envelope` or `non-finite`.
    pub termination: String,
    /// The limit-cycle verdict of `metrics.oscillation`.
    pub limit_cycle: bool,
    /// Each flagged input and window, with its figures (empty without a limit cycle): e.g.
    /// `φ (steady window): RMS rate 6.40 /s above 0.707 /s for 579 s, 20.4 Hz, regularity 0.69`.
    pub oscillations: Vec<String>,
    /// Fraction of control steps with φ clipped \[-\].
    pub phi_saturated_fraction: f64,
    /// Fraction of control steps with δe clipped \[-\].
    pub delta_e_saturated_fraction: f64,
}

/// The linear figures of one broken loop that the floors test.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoopCheck {
    /// `start` or `end` trim.
    pub point: &'static str,
    /// `delta_e` or `phi`.
    pub input: &'static str,
    /// The nominal closed loop is stable.
    pub stable: bool,
    /// Delay margin \[s\] (`None`: no gain crossover, unbounded).
    pub delay_s: Option<f64>,
    /// Symmetric disk margin α \[-\] (`None`: unstable loop).
    pub disk_alpha: Option<f64>,
}

impl LoopCheck {
    /// The figures of `m`, the loop broken at `input` at `point`.
    pub fn of(point: &'static str, input: LoopInput, m: &LoopMargins) -> Self {
        LoopCheck {
            point,
            input: input.name(),
            stable: m.stable,
            delay_s: m.delay.map(|d| d.seconds),
            disk_alpha: m.disk.map(|d| d.alpha),
        }
    }
}

/// The verdict on a candidate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Feasibility {
    /// Whether every floor is met.
    pub feasible: bool,
    /// Each violated floor, naming the check, its value, the floor, and where.
    pub violations: Vec<String>,
    /// The flight's figures.
    pub flight: FlightCheck,
    /// Each broken loop's figures (start δe, start φ, end δe, end φ).
    pub loops: Vec<LoopCheck>,
    /// The floors applied.
    pub floors: Floors,
    /// The control period the delay floor is counted in \[s\].
    pub control_period_s: f64,
}

/// The verdict from the figures (the pure part of [`feasible`]).
pub fn judge(
    flight: FlightCheck,
    loops: Vec<LoopCheck>,
    control_period_s: f64,
    floors: Floors,
) -> Feasibility {
    let mut v = Vec::new();
    if flight.termination != "completed" {
        v.push(format!(
            "the flight did not complete ({})",
            flight.termination
        ));
    }
    if flight.limit_cycle {
        v.push(if flight.oscillations.is_empty() {
            "the flight is in a limit cycle (metrics.oscillation)".to_string()
        } else {
            format!(
                "the flight is in a limit cycle (metrics.oscillation: {})",
                flight.oscillations.join("; ")
            )
        });
    }
    for (name, f) in [
        ("φ", flight.phi_saturated_fraction),
        ("δe", flight.delta_e_saturated_fraction),
    ] {
        if f > floors.max_saturated_fraction {
            v.push(format!(
                "{name} clipped in {:.1} % of the control steps (at most {:.0} %)",
                100.0 * f,
                100.0 * floors.max_saturated_fraction
            ));
        }
    }
    let min_delay = floors.delay_periods * control_period_s;
    for l in &loops {
        let at = format!("loop broken at {} ({} trim)", l.input, l.point);
        if !l.stable {
            v.push(format!("{at}: the linearised closed loop is unstable"));
            continue;
        }
        if let Some(d) = l.delay_s.filter(|&d| d < min_delay) {
            v.push(format!(
                "{at}: delay margin {:.2} ms below {} control periods ({:.2} ms)",
                d * 1e3,
                floors.delay_periods,
                min_delay * 1e3
            ));
        }
        match l.disk_alpha {
            Some(a) if a >= floors.disk_alpha => {}
            Some(a) => v.push(format!(
                "{at}: disk margin α = {a:.3} below {:.3}",
                floors.disk_alpha
            )),
            None => v.push(format!("{at}: no disk margin")),
        }
    }
    Feasibility {
        feasible: v.is_empty(),
        violations: v,
        flight,
        loops,
        floors,
        control_period_s,
    }
}

/// Flies the scenario and breaks its loop at each input at both trims; the verdict against the
/// default floors.
pub fn feasible(s: &Settings) -> Result<Feasibility> {
    feasible_with(s, Floors::DEFAULT)
}

/// [`feasible`] with given floors.
pub fn feasible_with(s: &Settings, floors: Floors) -> Result<Feasibility> {
    let out = hsv_scenario::run_quiet(s).with_context(|| format!("flying {}", s.name))?;
    let flight = flight_check(out.termination.kind(), &out.metrics);
    Ok(judge(flight, loop_checks(s)?, control_period_s(s), floors))
}

/// The flight's part of the verdict, from a run's termination kind and metrics (no run).
pub fn flight_check(termination: &str, m: &hsv_scenario::Metrics) -> FlightCheck {
    FlightCheck {
        termination: termination.into(),
        limit_cycle: m.oscillation.limit_cycle,
        oscillations: flagged(&m.oscillation),
        phi_saturated_fraction: m.phi.saturated_fraction,
        delta_e_saturated_fraction: m.delta_e_deg.saturated_fraction,
    }
}

/// The flagged inputs of `o`, each with the figures of its verdict. A regularity (coefficient of
/// variation of the crossing intervals) of 0.5 or more marks a noise-driven command rather than a
/// periodic cycle (`hsv_sim::oscillation`); the floor is the same for both: a command whose RMS
/// rate stays above the actuator's capability.
fn flagged(o: &hsv_sim::oscillation::Oscillation) -> Vec<String> {
    let mut v = Vec::new();
    for (window, w) in [("steady", o.steady), ("perturbed", o.perturbed)] {
        let Some(w) = w else { continue };
        for (name, unit, i) in [("φ", "/s", w.phi), ("δe", "°/s", w.delta_e)] {
            if !i.limit_cycle {
                continue;
            }
            let num = |x: Option<f64>| x.map_or("–".to_string(), |x| format!("{x:.3}"));
            let kind = match i.regularity {
                Some(r) if r >= 0.5 => "noise-driven",
                Some(_) => "periodic",
                None => "irregular",
            };
            v.push(format!(
                "{name} ({window} window): RMS rate {} {unit} above {:.3} {unit} for {} s, {} Hz, regularity {} ({kind})",
                num(i.rms_rate),
                i.rate_threshold,
                num(i.longest_above_s),
                num(i.frequency_hz),
                num(i.regularity),
            ));
        }
    }
    v
}

/// The scenario's control period \[s\] (the unit of the delay floor).
pub fn control_period_s(s: &Settings) -> f64 {
    s.dt * s.control_every as f64
}

/// The loop broken at each input (δe, φ) at the start and the end trim, linearised, and the
/// figures the floors test (start δe, start φ, end δe, end φ).
pub fn loop_checks(s: &Settings) -> Result<Vec<LoopCheck>> {
    let mut loops = Vec::new();
    for (point, v, h, t) in [
        ("start", s.trim.v, s.trim.h, 0.0),
        (
            "end",
            s.reference.v_command,
            s.reference.h_command,
            s.t_final,
        ),
    ] {
        for input in LoopInput::ALL {
            let l = broken_loop(s, v, h, t, input).with_context(|| {
                format!(
                    "breaking the loop of {} at {} ({point} trim)",
                    s.name,
                    input.name()
                )
            })?;
            let lm = loop_margins(&l.system).with_context(|| {
                format!("margins of {} at {} ({point} trim)", s.name, input.name())
            })?;
            loops.push(LoopCheck::of(point, input, &lm));
        }
    }
    Ok(loops)
}

/// The verdict of a study's candidate on a run that completed: the flight's floors first (from
/// its metrics, free), and only when they hold the linear floors ([`loop_checks`], a few tenths
/// of a CPU second). A loop that cannot be linearised (e.g. it does not settle at a trim) is
/// infeasible, with the reason.
pub fn candidate_verdict(
    s: &Settings,
    termination: &str,
    m: &hsv_scenario::Metrics,
    floors: Floors,
) -> Feasibility {
    let flight = flight_check(termination, m);
    let period = control_period_s(s);
    let first = judge(flight.clone(), Vec::new(), period, floors);
    if !first.feasible {
        return first;
    }
    match loop_checks(s) {
        Ok(loops) => judge(flight, loops, period, floors),
        Err(e) => {
            let mut f = first;
            f.feasible = false;
            f.violations
                .push(format!("the loop could not be linearised: {e:#}"));
            f
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn smooth() -> FlightCheck {
        FlightCheck {
            termination: "completed".into(),
            limit_cycle: false,
            oscillations: Vec::new(),
            phi_saturated_fraction: 0.0,
            delta_e_saturated_fraction: 0.1,
        }
    }

    fn good(point: &'static str, input: &'static str) -> LoopCheck {
        LoopCheck {
            point,
            input,
            stable: true,
            delay_s: Some(0.05),
            disk_alpha: Some(0.8),
        }
    }

    #[test]
    fn the_default_disk_floor_is_six_db_both_ways() {
        // (2 − α)/(2 + α) = 1/2 and (2 + α)/(2 − α) = 2 at α = 2/3; phase 2 atan(α/2) = 36.87°
        let a = Floors::DEFAULT.disk_alpha;
        assert!(((2.0 - a) / (2.0 + a) - 0.5).abs() < 1e-12);
        assert!(((2.0 + a) / (2.0 - a) - 2.0).abs() < 1e-12);
        assert!(((2.0 * (a / 2.0).atan()).to_degrees() - 36.8699).abs() < 1e-4);
    }

    #[test]
    fn every_floor_is_checked_and_named_where_it_fails() {
        let loops = vec![
            good("start", "delta_e"),
            good("start", "phi"),
            good("end", "delta_e"),
            good("end", "phi"),
        ];
        let ok = judge(smooth(), loops.clone(), 0.01, Floors::DEFAULT);
        assert!(ok.feasible && ok.violations.is_empty(), "{ok:?}");
        // no crossover: an unbounded delay margin passes
        let mut l = loops.clone();
        l[1].delay_s = None;
        assert!(judge(smooth(), l, 0.01, Floors::DEFAULT).feasible);
        // a delay margin of 19 ms at 100 Hz is below two periods, α = 0.5 below 2/3, and an
        // unstable loop is named as such
        let mut l = loops.clone();
        l[3].delay_s = Some(0.019);
        l[0].disk_alpha = Some(0.5);
        l[2].stable = false;
        let f = judge(smooth(), l, 0.01, Floors::DEFAULT);
        assert!(!f.feasible);
        assert_eq!(f.violations.len(), 3, "{:?}", f.violations);
        assert!(f.violations[0].contains("delta_e (start trim): disk margin α = 0.500"));
        assert!(
            f.violations[1].contains("delta_e (end trim): the linearised closed loop is unstable")
        );
        assert!(
            f.violations[2].contains(
                "phi (end trim): delay margin 19.00 ms below 2 control periods (20.00 ms)"
            )
        );
        // the same 19 ms is feasible at 1 kHz
        let mut l = loops.clone();
        l[3].delay_s = Some(0.019);
        assert!(judge(smooth(), l, 0.001, Floors::DEFAULT).feasible);
        // the flight's verdicts
        let mut fl = smooth();
        fl.limit_cycle = true;
        fl.phi_saturated_fraction = 0.947;
        let f = judge(fl, loops.clone(), 0.01, Floors::DEFAULT);
        assert_eq!(f.violations.len(), 2, "{:?}", f.violations);
        assert!(f.violations[1].contains("φ clipped in 94.7 %"));
        let mut fl = smooth();
        fl.termination = "envelope".into();
        assert!(!judge(fl, loops, 0.01, Floors::DEFAULT).feasible);
    }

    #[test]
    fn the_tuned_smpc_flies_smoothly_but_misses_the_disk_floor_at_the_elevator() {
        // Case 1 SMPC of scenarios/: the flight is smooth, the loop broken at δe has a disk margin
        // of 0.19 at the start trim (±1.65 dB; docs/margins.md), below 2/3
        let root = hsv_scenario::workspace_root();
        let s =
            hsv_scenario::load_scenario(&root.join("scenarios/case1-nominal.toml"), &[]).unwrap();
        let f = feasible(&s).unwrap();
        assert_eq!(f.flight.termination, "completed");
        assert!(!f.flight.limit_cycle);
        assert_eq!(f.loops.len(), 4);
        assert!(!f.feasible);
        let a = f.loops[0].disk_alpha.unwrap();
        assert!((a - 0.189).abs() < 0.005, "{a}");
        assert!(
            f.violations
                .iter()
                .any(|v| v.starts_with("loop broken at delta_e (start trim): disk margin")),
            "{:?}",
            f.violations
        );
        // behind a 10 ms input delay the flight itself is in a limit cycle
        let late = hsv_scenario::load_scenario(
            &root.join("scenarios/case1-nominal.toml"),
            &["actuator.delay-s=0.010".to_string()],
        )
        .unwrap();
        let f = feasible(&late).unwrap();
        assert!(f.flight.limit_cycle && !f.feasible);
        assert!(f.violations.iter().any(|v| v.contains("limit cycle")));
        // named with its figures: the ≈ 24 Hz cycle of docs/margins.md, periodic, not noise
        let cycle = f
            .flight
            .oscillations
            .iter()
            .find(|o| o.starts_with("δe (steady window): RMS rate"))
            .unwrap_or_else(|| panic!("{:?}", f.flight.oscillations));
        assert!(cycle.ends_with("(periodic)"), "{cycle}");
    }
}
