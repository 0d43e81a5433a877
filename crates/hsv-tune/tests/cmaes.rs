//! CMA-ES (crate::cmaes) on known functions, and through the executor: the same search for any
//! number of threads, and the same selection with exact pruning as without.

use std::sync::atomic::AtomicBool;

use hsv_tune::cmaes::Cmaes;
use hsv_tune::search::{ExecOptions, Problem, Silent, execute};
use hsv_tune::{Cost, Evaluation, Outcome, PRUNED};

/// A fixed rotation of R^n: a product of Givens rotations with fixed angles.
fn rotation(n: usize) -> Vec<Vec<f64>> {
    let mut r: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect())
        .collect();
    for p in 0..n {
        for q in p + 1..n {
            let a = 0.3 + 0.7 * ((p * n + q) as f64).sin();
            let (c, s) = (a.cos(), a.sin());
            for row in r.iter_mut() {
                let (x, y) = (row[p], row[q]);
                row[p] = c * x - s * y;
                row[q] = s * x + c * y;
            }
        }
    }
    r
}

/// The rotated ellipsoid Σ 10^{6 i/(n−1)} (R (u − u*))_i² on the unit cube, condition 10⁶.
fn ellipsoid(n: usize) -> impl Fn(&[f64]) -> f64 {
    let r = rotation(n);
    let opt: Vec<f64> = (0..n)
        .map(|i| 0.2 + 0.6 * i as f64 / (n - 1) as f64)
        .collect();
    move |u: &[f64]| {
        (0..n)
            .map(|i| {
                let y: f64 = (0..n).map(|j| r[i][j] * (u[j] - opt[j])).sum();
                10f64.powf(6.0 * i as f64 / (n - 1) as f64) * y * y
            })
            .sum()
    }
}

/// Rosenbrock on x = 4u − 2 ∈ [−2, 2]^n (optimum u = 0.75).
fn rosenbrock(u: &[f64]) -> f64 {
    let x: Vec<f64> = u.iter().map(|u| 4.0 * u - 2.0).collect();
    x.windows(2)
        .map(|w| 100.0 * (w[1] - w[0] * w[0]).powi(2) + (1.0 - w[0]).powi(2))
        .sum()
}

/// Runs CMA-ES by ask/tell until f < target or `budget` evaluations; (best f, evaluations).
fn minimise(
    f: &dyn Fn(&[f64]) -> f64,
    n: usize,
    seed: u64,
    budget: usize,
    target: f64,
) -> (f64, usize) {
    let mut c = Cmaes::unit_cube(n, seed);
    let (mut best, mut used) = (f64::INFINITY, 0);
    while used < budget && best >= target {
        let pop = c.ask_unit();
        let fs: Vec<f64> = pop.iter().map(|u| f(u)).collect();
        used += fs.len();
        best = fs.iter().copied().fold(best, f64::min);
        c.tell_unit(&fs);
    }
    (best, used)
}

#[test]
fn it_solves_the_rotated_ellipsoid() {
    for seed in [1, 2, 3] {
        let (best, used) = minimise(&ellipsoid(8), 8, seed, 8_000, 1e-10);
        eprintln!("ellipsoid n = 8, seed {seed}: f = {best:e} after {used} evaluations");
        assert!(
            best < 1e-10,
            "seed {seed}: f = {best} after {used} evaluations"
        );
    }
}

#[test]
fn it_solves_rosenbrock() {
    for seed in [1, 2, 3] {
        let (best, used) = minimise(&rosenbrock, 4, seed, 5_000, 1e-8);
        eprintln!("rosenbrock n = 4, seed {seed}: f = {best:e} after {used} evaluations");
        assert!(
            best < 1e-8,
            "seed {seed}: f = {best} after {used} evaluations"
        );
    }
}

#[test]
fn it_restarts_with_a_doubled_population() {
    // a flat function ends every run by tolfun: each restart doubles λ
    let mut c = Cmaes::unit_cube(3, 5);
    let l0 = c.lambda();
    for _ in 0..200 {
        let pop = c.ask_unit();
        let fs = vec![1.0; pop.len()];
        c.tell_unit(&fs);
        if c.restarts() == 2 {
            break;
        }
    }
    assert_eq!(c.restarts(), 2, "{:?}", c.history);
    assert_eq!(c.lambda(), 4 * l0);
    assert!(c.history[0].2.contains("tolfun"), "{:?}", c.history);
}

/// An analytic problem for the executor: J = the ellipsoid; with a finite threshold a point above
/// it is "pruned" with a valid lower bound (halfway between the threshold and J).
struct Analytic<F: Fn(&[f64]) -> f64 + Sync>(F);

impl<F: Fn(&[f64]) -> f64 + Sync> Problem for Analytic<F> {
    fn evaluate(
        &self,
        index: usize,
        values: &[f64],
        threshold: f64,
        _stop: &AtomicBool,
    ) -> Option<Evaluation> {
        let j = (self.0)(values);
        let pruned = j > threshold;
        let total = if pruned {
            threshold + 0.5 * (j - threshold)
        } else {
            j
        };
        Some(Evaluation {
            index,
            values: values.to_vec(),
            outcome: Outcome {
                termination: if pruned { PRUNED } else { "completed" }.into(),
                reason: String::new(),
                t_end_s: if pruned { 0.5 } else { 1.0 },
                t_final_s: 1.0,
                metrics: None,
                feasibility: Default::default(),
            },
            cost: Cost {
                total,
                velocity: total,
                altitude: 0.0,
                saturation: 0.0,
                delta_e_rate: 0.0,
                phi_rate: 0.0,
                failed: false,
                infeasible: false,
            },
            simulated_s: if pruned { 0.5 } else { 1.0 },
        })
    }
}

fn run(jobs: usize, keep: usize) -> hsv_tune::Execution {
    let never = AtomicBool::new(false);
    let mut c = Cmaes::unit_cube(6, 11);
    execute(
        &Analytic(ellipsoid(6)),
        &mut c,
        ExecOptions {
            jobs,
            keep,
            budget: 1500,
            stop: &never,
        },
        &mut Silent,
    )
    .unwrap()
}

#[test]
fn the_executor_gives_the_same_search_for_any_jobs_and_with_pruning() {
    let plain = run(1, 0);
    assert_eq!(plain.evaluations.len(), 1500);
    assert_eq!(run(2, 0), plain);
    let pruned = run(1, 1);
    assert_eq!(run(2, 1), pruned);
    let n_pruned = pruned.evaluations.iter().filter(|e| e.pruned()).count();
    assert!(n_pruned > 100, "only {n_pruned} pruned");
    // the same points asked, the same best, and every unpruned evaluation the same
    for (a, b) in pruned.evaluations.iter().zip(&plain.evaluations) {
        assert_eq!(a.values, b.values);
        if !a.pruned() {
            assert_eq!(a, b);
        } else {
            assert!(a.cost.total < b.cost.total);
        }
    }
    let best = |x: &hsv_tune::Execution| {
        x.evaluations
            .iter()
            .filter(|e| !e.pruned())
            .min_by(|a, b| a.cost.total.total_cmp(&b.cost.total))
            .map(|e| e.index)
    };
    assert_eq!(best(&pruned), best(&plain));
    assert!(pruned.simulated_s < plain.simulated_s);
}
