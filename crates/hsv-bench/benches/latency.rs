//! Criterion benchmarks (see `hsv_bench` for what is measured and `docs/performance.md` for the
//! figures). Group `control_step`: one `Controller::control` per controller × observer row of
//! `hsv_bench::CONTROLLERS`; group `plant`: the right-hand side and one RK4 step of the truth plant;
//! group `engine_step`: one `hsv_sim::Simulation::step` (control + plant step) of a flying loop;
//! group `whole_run`: `hsv_scenario::run` of a whole scenario. Every benchmark declares its number
//! of plant/control steps as its throughput, which `cargo xtask bench` uses for the per-step cost.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hsv_bench::{CONTROLLERS, Fixture, WHOLE_RUNS};
use hsv_core::{Integrator, Plant, Rk4};
use hsv_sim::NoRecorder;

/// Warm-up flight before recording [s]: mid-way through the reference transition.
const WARM_UP_S: f64 = 100.0;
/// Recorded control steps replayed by the control-step benches.
const RECORDED: usize = 20_000;

fn control_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("control_step");
    g.throughput(Throughput::Elements(1));
    for combo in CONTROLLERS {
        let settings = match combo.settings() {
            Ok(s) => s,
            Err(note) => {
                eprintln!("note: {note}");
                continue;
            }
        };
        let mut fx = match Fixture::new(settings, WARM_UP_S, RECORDED) {
            Ok(f) => f,
            Err(note) => {
                eprintln!("note: skipping `{}`: {note}", combo.label);
                continue;
            }
        };
        let dt = fx.control_dt;
        let n = fx.recorded();
        let mut i = 0usize;
        g.bench_function(combo.label, |b| {
            b.iter(|| {
                let (r, y) = &fx.trajectory[i];
                i += 1;
                if i == n {
                    i = 0;
                }
                black_box(fx.controller.control(dt, black_box(r), black_box(y)))
            })
        });
    }
    g.finish();
}

fn plant(c: &mut Criterion) {
    let combo = &CONTROLLERS[0];
    let settings = combo.settings().expect("the Case 1 scenario loads");
    let fx = Fixture::new(settings, WARM_UP_S, 1000).expect("Case 1 flies");
    let n = fx.recorded();
    let dt = fx.settings.dt;
    let mut g = c.benchmark_group("plant");
    g.throughput(Throughput::Elements(1));
    let mut i = 0usize;
    g.bench_function("rhs", |b| {
        b.iter(|| {
            let (_, y) = &fx.trajectory[i];
            let x = &fx.states[i];
            i = (i + 1) % n;
            black_box(fx.plant.derivative(y.t, black_box(x), &y.u_applied))
        })
    });
    let mut i = 0usize;
    g.bench_function("rk4_step", |b| {
        b.iter(|| {
            let (_, y) = &fx.trajectory[i];
            let x = &fx.states[i];
            i = (i + 1) % n;
            black_box(Rk4.step(&fx.plant, y.t, black_box(x), &y.u_applied, dt))
        })
    });
    g.finish();
}

/// One step of the engine (`hsv_sim::Simulation::step`: control, saturate, hold, metrics, RK4,
/// envelope; a trace sample every `record_every` steps, discarded) along the scenario's flight,
/// continued past t-final with the reference settled.
fn engine_step(c: &mut Criterion) {
    let mut g = c.benchmark_group("engine_step");
    g.throughput(Throughput::Elements(1));
    for combo in CONTROLLERS
        .iter()
        .filter(|c| ENGINE_STEP.contains(&c.label))
    {
        let settings = match combo.settings() {
            Ok(s) => s,
            Err(note) => {
                eprintln!("note: {note}");
                continue;
            }
        };
        let mut sim = match hsv_bench::endless(&settings, settings.record_every) {
            Ok(sim) => sim,
            Err(e) => {
                eprintln!("note: skipping `{}`: {e}", combo.label);
                continue;
            }
        };
        g.bench_function(combo.label, |b| {
            b.iter(|| {
                let ended = sim.step(&mut NoRecorder).is_some();
                assert!(!ended, "the loop ended");
                black_box(ended)
            })
        });
    }
    g.finish();
}

/// The rows of `CONTROLLERS` timed as whole engine steps.
const ENGINE_STEP: &[&str] = &["smpc", "smpc+elm-n10"];

fn whole_run(c: &mut Criterion) {
    let mut g = c.benchmark_group("whole_run");
    g.sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(10));
    for combo in WHOLE_RUNS {
        let settings = match combo.settings() {
            Ok(s) => s,
            Err(note) => {
                eprintln!("note: {note}");
                continue;
            }
        };
        let steps = (settings.t_final / settings.dt).round() as u64;
        g.throughput(Throughput::Elements(steps));
        g.bench_function(combo.label, |b| {
            b.iter(|| {
                let out = hsv_scenario::run(black_box(&settings)).expect("builds");
                assert_eq!(out.termination.kind(), "completed", "{}", combo.label);
                black_box(out.rows())
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = control_step, plant, engine_step, whole_run
}
criterion_main!(benches);
