//! Exact pruning (docs/tuning.md §11): the flight the tuner drives is the runner's, the lower
//! bound never exceeds the final J, and a pruned search selects exactly what an unpruned one does,
//! for any number of threads, with the pruned candidates in its CSV.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

use hsv_tune::tune::Control;
use hsv_tune::{
    CostWeights, MetricsSummary, Outcome, ParamSpec, Progress, SearchMethod, TuneOptions,
    TuneRecord, tune::tune_controlled,
};

fn case1() -> PathBuf {
    hsv_scenario::workspace_root().join("scenarios/case1-nominal.toml")
}

/// A 20 s Case 1 with the committed (tuned) gains.
fn base() -> Vec<String> {
    vec!["run.t-final-s=20.0".to_string()]
}

fn realistic() -> Vec<String> {
    let mut b = base();
    b.extend(
        [
            "run.control-period-s=0.01",
            "actuator.elevator.omega-rad-s=50.0",
            "actuator.elevator.zeta=0.7",
            "actuator.elevator.rate-limit-deg-s=60.0",
            "actuator.throttle.tau-s=0.1",
            "actuator.throttle.rate-limit-per-s=1.0",
            "noise.v-ft-s=0.05",
            "noise.h-ft=0.2",
        ]
        .map(String::from),
    );
    b
}

fn space() -> Vec<ParamSpec> {
    vec![
        ParamSpec::parse("controller.smpc.h.t-s=2:12:log").unwrap(),
        ParamSpec::parse("controller.smpc.v.c=20:500:log").unwrap(),
    ]
}

fn options(budget: usize, jobs: usize, method: SearchMethod) -> TuneOptions {
    TuneOptions {
        budget,
        seed: 7,
        method,
        jobs,
        weights: CostWeights::default(),
        progress: false,
    }
}

fn search(budget: usize, jobs: usize, prune: bool, keep: usize) -> TuneRecord {
    let control = Control {
        prune,
        keep,
        ..Control::default()
    };
    tune_controlled(
        &case1(),
        &base(),
        &space(),
        &options(budget, jobs, SearchMethod::LatinHypercube),
        &control,
    )
    .unwrap()
}

#[test]
fn an_unstopped_flight_is_the_runners_run() {
    let never = AtomicBool::new(false);
    // the first completes, the second (actuators, 100 Hz, noise) leaves the envelope
    for sets in [base(), realistic()] {
        let s = hsv_scenario::load_scenario(&case1(), &sets).unwrap();
        let quiet = hsv_scenario::run_quiet(&s).unwrap();
        let flown =
            hsv_tune::flight::fly(&s, &CostWeights::default(), f64::INFINITY, &never).unwrap();
        assert!(flown.stopped.is_none());
        assert_eq!(flown.output.metrics, quiet.metrics);
        assert_eq!(flown.output.termination, quiet.termination);
        assert_eq!(flown.output.final_state, quiet.final_state);
        assert_eq!(flown.simulated_s.to_bits(), quiet.final_time.to_bits());
    }
}

#[test]
fn the_bound_never_exceeds_the_final_cost_and_meets_it_at_the_end() {
    let w = CostWeights::default();
    for sets in [base(), {
        let mut b = base();
        // control slower than the plant step: the control and plant counts differ
        b.push("run.control-period-s=0.005".into());
        b
    }] {
        let s = hsv_scenario::load_scenario(&case1(), &sets).unwrap();
        let mut sim = hsv_scenario::simulation(&s).unwrap();
        let cfg = *sim.config();
        let ce = cfg.control_every;
        let mut bounds = Vec::new();
        let mut calls = 0;
        while sim.step(&mut hsv_sim::NoRecorder).is_none() {
            calls += 1;
            if calls % 97 == 0 {
                let p = Progress {
                    samples: calls,
                    samples_final: cfg.steps + 1,
                    control_steps: calls.div_ceil(ce),
                    control_steps_final: cfg.steps.div_ceil(ce),
                };
                bounds.push(w.lower_bound(&sim.metrics(), p).total);
            }
        }
        let m = sim.metrics();
        let outcome = Outcome {
            termination: "completed".into(),
            reason: String::new(),
            t_end_s: 20.0,
            t_final_s: 20.0,
            metrics: Some(MetricsSummary::from(&m)),
            feasibility: hsv_tune::Verdict::Unjudged,
        };
        let j = w.cost(&outcome);
        assert!(!j.failed);
        // the bound at the end, with the final counts, is J (less the margin)
        let end = w.lower_bound(
            &m,
            Progress {
                samples: cfg.steps + 1,
                samples_final: cfg.steps + 1,
                control_steps: cfg.steps.div_ceil(ce),
                control_steps_final: cfg.steps.div_ceil(ce),
            },
        );
        assert!(
            end.total <= j.total && end.total > j.total * (1.0 - 1e-8),
            "{end:?} {j:?}"
        );
        assert!(bounds.len() > 100);
        for (i, b) in bounds.iter().enumerate() {
            assert!(*b <= j.total, "bound {b} at check {i} above J {}", j.total);
        }
        // it grows toward J: the last check is within 5 % of it
        assert!(*bounds.last().unwrap() > 0.95 * j.total);
    }
}

/// The k lowest-J completed candidates, as (index, cost bits).
fn kept(r: &TuneRecord, k: usize) -> Vec<(usize, u64)> {
    r.ranked()
        .into_iter()
        .filter(|e| e.outcome.completed())
        .take(k)
        .map(|e| (e.index, e.cost.total.to_bits()))
        .collect()
}

#[test]
fn pruned_and_unpruned_searches_select_the_same_for_any_jobs() {
    let budget = 48;
    let full = search(budget, 2, false, 0);
    assert_eq!(full.pruned(), 0);
    for keep in [1, 5] {
        let one = search(budget, 1, true, keep);
        let two = search(budget, 2, true, keep);
        assert!(
            one.pruned() > 0,
            "keep {keep}: nothing was pruned, the test shows nothing"
        );
        // identical records whatever the number of threads (CSV included)
        assert_eq!(one.candidates, two.candidates);
        assert_eq!(one.csv(), two.csv());
        // the same best and the same kept set as the unpruned search
        assert_eq!(one.best, full.best);
        assert_eq!(one.best_values(), full.best_values());
        assert_eq!(kept(&one, keep), kept(&full, keep));
        // every candidate not pruned is the unpruned search's, bit for bit
        for (a, b) in one.candidates.iter().zip(&full.candidates) {
            if !a.pruned() {
                assert_eq!(a, b);
            } else {
                // its bound is below its true J, which is above the threshold it was stopped at
                assert!(
                    a.cost.total <= b.cost.total,
                    "{} > {}",
                    a.cost.total,
                    b.cost.total
                );
                assert!(a.outcome.t_end_s < 20.0 && a.simulated_s < b.simulated_s);
            }
        }
        assert!(one.simulated_s < full.simulated_s);
    }
}

#[test]
fn with_feasibility_floors_infeasible_candidates_rank_last_and_pruning_stays_exact() {
    // the floors of docs/tuning.md §12 on the ideal Case 1 loop: the committed SMPC misses the
    // elevator disk floor; with the α and q steps in the box it holds both verdicts
    let mut space = space();
    space.extend(
        [
            "controller.smpc.alpha.c=0.1:5:log",
            "controller.smpc.q.t-s=0.03:200:log",
        ]
        .map(|p| ParamSpec::parse(p).unwrap()),
    );
    let with = |floors: Option<hsv_tune::feasibility::Floors>, prune: bool, keep: usize| {
        let control = Control {
            prune,
            keep,
            floors,
            ..Control::default()
        };
        tune_controlled(
            &case1(),
            &base(),
            &space,
            &options(48, 2, SearchMethod::LatinHypercube),
            &control,
        )
        .unwrap()
    };
    let floors = Some(hsv_tune::feasibility::Floors::DEFAULT);
    let full = with(floors, false, 0);
    let plain = with(None, false, 0);
    let f_inf = CostWeights::default().infeasible;
    let (mut feasible, mut infeasible) = (0, 0);
    for (a, b) in full.candidates.iter().zip(&plain.candidates) {
        // the floors change the cost by exactly F_inf where a completed run misses one, else not
        match &a.outcome.feasibility {
            hsv_tune::Verdict::Infeasible { violations } => {
                infeasible += 1;
                assert!(!violations.is_empty());
                assert!(a.cost.infeasible);
                assert_eq!(a.cost.total.to_bits(), (b.cost.total + f_inf).to_bits());
            }
            v => {
                if a.outcome.completed() {
                    assert_eq!(*v, hsv_tune::Verdict::Feasible);
                    feasible += 1;
                } else {
                    assert_eq!(*v, hsv_tune::Verdict::Unjudged);
                }
                assert!(!a.cost.infeasible);
                assert_eq!(a.cost.total.to_bits(), b.cost.total.to_bits());
            }
        }
    }
    assert!(
        feasible > 0 && infeasible > 0,
        "the box must hold both verdicts to show anything: {feasible} feasible, {infeasible} infeasible"
    );
    // every feasible completed candidate ranks before every infeasible one
    let ranked: Vec<bool> = full
        .ranked()
        .into_iter()
        .filter(|e| e.outcome.completed())
        .map(|e| e.cost.infeasible)
        .collect();
    assert!(ranked.windows(2).all(|w| w[0] <= w[1]), "{ranked:?}");
    assert!(!full.best().cost.infeasible);
    // the CSV says which and why
    let csv = full.csv();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let fc = header.iter().position(|h| *h == "feasible").unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(
        rows.iter()
            .filter(|l| l.split(',').nth(fc) == Some("false"))
            .count(),
        infeasible
    );
    // pruning with floors selects what the unpruned search with floors does
    // (keep 2: the first batch of 16 holds at least two feasible completed flights, so the second
    // batch has a threshold below F_inf)
    let keep = 2;
    let pruned = with(floors, true, keep);
    assert!(
        pruned.pruned() > 0,
        "nothing was pruned, the test shows nothing"
    );
    assert_eq!(pruned.best, full.best);
    assert_eq!(kept(&pruned, keep), kept(&full, keep));
}

#[test]
fn a_pruned_candidate_has_its_row_in_the_search_csv() {
    let r = search(32, 2, true, 1);
    let csv = r.csv();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (ci, ti, te, ri, fi) = (
        col("cost"),
        col("termination"),
        col("t_end_s"),
        col("reason"),
        col("failed"),
    );
    let pruned: Vec<Vec<String>> = lines
        .map(|l| l.split(',').map(String::from).collect::<Vec<_>>())
        .filter(|f| f[ti] == "pruned")
        .collect();
    assert!(!pruned.is_empty(), "no pruned row:\n{csv}");
    let best = r.best().cost.total;
    for row in &pruned {
        let index: usize = row[0].parse().unwrap();
        let e = &r.candidates[index];
        assert!(e.pruned());
        let bound: f64 = row[ci].parse().unwrap();
        let t: f64 = row[te].parse().unwrap();
        assert_eq!(bound.to_bits(), e.cost.total.to_bits());
        assert!(
            bound > best,
            "a pruned bound {bound} is above the best {best}"
        );
        assert!(t > 0.0 && t < 20.0, "stopped at {t}");
        assert_eq!(row[fi], "false");
        let reason = row[ri..].join(",");
        assert!(
            reason.contains("stopped at t =") && reason.contains("lower bound of J"),
            "{reason}"
        );
    }
}

/// Raises the stop flag once `after` candidates have been evaluated (seen at the end of a batch).
struct StopAfter {
    after: usize,
    stop: std::sync::Arc<AtomicBool>,
    seen: usize,
}

impl hsv_tune::Observer for StopAfter {
    fn batch(&mut self, all: &[hsv_tune::Evaluation], _batch: std::ops::Range<usize>) {
        self.seen = all.len();
        if all.len() >= self.after {
            self.stop.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    }
}

#[test]
fn a_stopped_search_keeps_every_candidate_it_finished() {
    let budget = 64;
    let whole = search(budget, 2, true, 1);
    assert_eq!(whole.termination, hsv_tune::Termination::Budget);
    let control = Control::default();
    let mut observer = StopAfter {
        after: 20,
        stop: control.stop.clone(),
        seen: 0,
    };
    let r = hsv_tune::tune_observed(
        &case1(),
        &base(),
        &space(),
        &options(budget, 2, SearchMethod::LatinHypercube),
        &control,
        &mut observer,
    )
    .unwrap();
    // the flag went up after the second batch of 16: those 32 are the record, and no more
    assert_eq!(r.termination, hsv_tune::Termination::Interrupted);
    assert_eq!(observer.seen, 32);
    assert_eq!(r.candidates.len(), 32);
    // each the uninterrupted search's, bit for bit (same batches, same thresholds)
    assert_eq!(r.candidates[..], whole.candidates[..32]);
    assert!(
        r.pruned() > 0,
        "nothing pruned: the CSV check below shows less"
    );
    let csv = r.csv();
    assert_eq!(csv.lines().count(), 1 + 32, "a row per finished candidate");
    assert_eq!(csv.matches(",pruned,").count(), r.pruned());
}

#[test]
fn tune_cmd_with_a_raised_flag_writes_what_finished_and_exits_130() {
    let dir = std::env::temp_dir().join(format!("hsv-tune-stop-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("t.tuned.toml");
    let args = |budget: &str| {
        use clap::Parser;
        #[derive(Parser)]
        struct Cli {
            #[command(flatten)]
            tune: hsv_tune::TuneArgs,
        }
        Cli::parse_from([
            "hsv-tune",
            case1().to_str().unwrap(),
            "--set",
            "run.t-final-s=20.0",
            "--param",
            "controller.smpc.h.t-s=2:12:log",
            "--param",
            "controller.smpc.v.c=20:500:log",
            "--budget",
            budget,
            "--jobs",
            "2",
            "--out",
            out.to_str().unwrap(),
        ])
        .tune
    };
    // raised before the start: nothing finished, nothing written, 130
    let stop = std::sync::Arc::new(AtomicBool::new(true));
    let code = hsv_tune::tune_cmd_with(args("8"), stop).unwrap();
    assert_eq!(code, std::process::ExitCode::from(130));
    assert!(!out.exists() && !hsv_tune::search_csv_path(&out).exists());
    // raised during the search (it cannot finish 100000 candidates): the finished ones are the
    // record, no tuned scenario
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let raiser = {
        let stop = stop.clone();
        std::thread::spawn(move || {
            std::thread::sleep(std::time::Duration::from_millis(1500));
            stop.store(true, std::sync::atomic::Ordering::Relaxed);
        })
    };
    let code = hsv_tune::tune_cmd_with(args("100000"), stop).unwrap();
    raiser.join().unwrap();
    assert_eq!(code, std::process::ExitCode::from(130));
    assert!(
        !out.exists(),
        "an interrupted search wrote a tuned scenario"
    );
    let csv = std::fs::read_to_string(hsv_tune::search_csv_path(&out)).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let ti = header.iter().position(|h| *h == "termination").unwrap();
    let te = header.iter().position(|h| *h == "t_end_s").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(
        !rows.is_empty() && rows.len() < 100000,
        "{} rows",
        rows.len()
    );
    // every row is a finished flight: it ended by itself (completed, or left the envelope) or by
    // its bound, never by the flag
    for r in &rows {
        assert!(
            ["completed", "pruned", "envelope", "non-finite"].contains(&r[ti]),
            "{}",
            r.join(",")
        );
        let t: f64 = r[te].parse().unwrap();
        assert!(t > 0.0 && t <= 20.0, "{}", r.join(","));
        if r[ti] == "completed" {
            assert!((t - 20.0).abs() < 1e-9, "{}", r.join(","));
        }
    }
}
