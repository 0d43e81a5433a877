//! CMA-ES (Hansen's covariance matrix adaptation evolution strategy) in the search box's unit
//! coordinates, with IPOP restarts: the algorithm of N. Hansen, "The CMA Evolution Strategy: A
//! Tutorial" (arXiv:1604.00772, 2016), in the form of its reference code `purecma` (positive
//! recombination weights, cumulative step-size adaptation, rank-one and rank-μ updates), written
//! here and tested on known functions (`tests/cmaes.rs`).
//!
//! - **Coordinates.** The search runs in u ∈ [0, 1]^n, the box mapped by `ParamSpec::at_unit`
//!   (linear, or uniform in ln x); a run starts at a uniform random point with σ₀ = 0.3.
//! - **Bounds.** A sampled u outside [0, 1] is mirrored back (u ↦ −u below 0, 2 − u above 1,
//!   repeated), and the mirrored point is both evaluated and used in the update.
//! - **Generation.** λ = 4 + ⌊3 ln n⌋ (doubled at each restart: IPOP), μ = ⌊λ/2⌋ selected; one
//!   generation is one batch of the executor ([`crate::search`]), evaluated in parallel, so the
//!   result does not depend on the number of threads.
//! - **Restarts** (a run ends, and the next starts with 2λ at a new random point) when σ·max √C_ii
//!   < 10⁻¹² (the unit box), the μ best J of a generation lie within 10⁻¹²·(1 + |J|) and did so for
//!   10 + ⌈30 n/λ⌉ generations, the condition number of C exceeds 10¹⁴, or the best J has not
//!   improved for 10 + ⌈30 n/λ⌉·5 generations. Only the μ best of a generation enter the update and
//!   these criteria, which is what makes exact pruning of the rest possible.
//! - **Budget.** The search asks until the executor's budget is spent; the last generation is cut
//!   to the budget (its candidates are evaluated and recorded, no update follows).
//!
//! Every random number comes from one `ChaCha8Rng` seeded with the search's seed (normal
//! deviates by Box–Muller on 53-bit uniforms), so the search is a function of (n, seed, budget)
//! and the J values it is told.

// matrix and vector updates read as the tutorial's formulas with explicit indices
#![allow(clippy::needless_range_loop)]

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

use crate::cost::Evaluation;
use crate::search::Search;

/// A run ends when σ·max √C_ii falls below this (unit coordinates).
pub const TOLX: f64 = 1e-12;

/// A run ends when the μ best J of its generations lie within this·(1 + |J|) for long enough.
pub const TOLFUN: f64 = 1e-12;

/// σ₀ in unit coordinates.
pub const SIGMA0: f64 = 0.3;

/// A uniform draw in [0, 1) with 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal deviate (Box–Muller, the cosine branch).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1 = 1.0 - unit(rng); // (0, 1]
    let u2 = unit(rng);
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `u` mirrored into [0, 1].
pub fn mirror(u: f64) -> f64 {
    if !u.is_finite() {
        return 0.5;
    }
    let m = u.rem_euclid(2.0);
    if m > 1.0 { 2.0 - m } else { m }
}

/// Eigen-decomposition of a symmetric matrix by cyclic Jacobi rotations: (eigenvalues,
/// eigenvectors as columns, `v[i][j]` = component i of vector j).
pub fn symmetric_eigen(a: &[Vec<f64>]) -> (Vec<f64>, Vec<Vec<f64>>) {
    let n = a.len();
    let mut a: Vec<Vec<f64>> = a.to_vec();
    let mut v = vec![vec![0.0; n]; n];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _sweep in 0..100 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        let diag: f64 = (0..n).map(|i| a[i][i] * a[i][i]).sum();
        if off <= 1e-30 * diag.max(f64::MIN_POSITIVE) {
            break;
        }
        for p in 0..n {
            for q in p + 1..n {
                if a[p][q].abs() <= f64::MIN_POSITIVE {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..n {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    ((0..n).map(|i| a[i][i]).collect(), v)
}

/// The map from unit coordinates to the values of the box.
pub type ToValues = Box<dyn Fn(&[f64]) -> Vec<f64> + Send>;

/// The strategy parameters of one run (tutorial Table 1).
#[derive(Debug, Clone)]
struct Params {
    lambda: usize,
    mu: usize,
    weights: Vec<f64>,
    mueff: f64,
    cc: f64,
    cs: f64,
    c1: f64,
    cmu: f64,
    damps: f64,
    chi_n: f64,
}

impl Params {
    fn new(n: usize, lambda: usize) -> Self {
        let nf = n as f64;
        let mu = lambda / 2;
        let raw: Vec<f64> = (0..mu)
            .map(|i| (mu as f64 + 0.5).ln() - ((i + 1) as f64).ln())
            .collect();
        let sum: f64 = raw.iter().sum();
        let weights: Vec<f64> = raw.iter().map(|w| w / sum).collect();
        let mueff = 1.0 / weights.iter().map(|w| w * w).sum::<f64>();
        let cc = (4.0 + mueff / nf) / (nf + 4.0 + 2.0 * mueff / nf);
        let cs = (mueff + 2.0) / (nf + mueff + 5.0);
        let c1 = 2.0 / ((nf + 1.3).powi(2) + mueff);
        let cmu = (1.0 - c1).min(2.0 * (mueff - 2.0 + 1.0 / mueff) / ((nf + 2.0).powi(2) + mueff));
        let damps = 1.0 + 2.0 * (((mueff - 1.0) / (nf + 1.0)).sqrt() - 1.0).max(0.0) + cs;
        let chi_n = nf.sqrt() * (1.0 - 1.0 / (4.0 * nf) + 1.0 / (21.0 * nf * nf));
        Params {
            lambda,
            mu,
            weights,
            mueff,
            cc,
            cs,
            c1,
            cmu,
            damps,
            chi_n,
        }
    }
}

/// The state of one run.
#[derive(Debug, Clone)]
struct Run {
    p: Params,
    mean: Vec<f64>,
    sigma: f64,
    c: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    d: Vec<f64>,
    pc: Vec<f64>,
    ps: Vec<f64>,
    generation: usize,
    flat: usize,
    best: f64,
    best_generation: usize,
    /// The μ-th lowest J of the last generation (`None` before the first).
    mu_th: Option<f64>,
}

impl Run {
    /// Records a generation's lowest and μ-th lowest J, and says why the run ends after it (`None`:
    /// it goes on).
    fn termination(&mut self, fbest: f64, fmu: f64, n: usize, lambda: usize) -> Option<String> {
        self.mu_th = Some(fmu);
        if fbest < self.best {
            self.best = fbest;
            self.best_generation = self.generation;
        }
        let patience = 10 + (30.0 * n as f64 / lambda as f64).ceil() as usize;
        if (fmu - fbest).abs() <= TOLFUN * (1.0 + fbest.abs()) {
            self.flat += 1;
        } else {
            self.flat = 0;
        }
        let max_std = (0..n)
            .map(|i| self.c[i][i].max(0.0).sqrt())
            .fold(0.0, f64::max);
        let (dmin, dmax) = self
            .d
            .iter()
            .fold((f64::INFINITY, 0.0f64), |(a, b), &d| (a.min(d), b.max(d)));
        if self.sigma * max_std < TOLX {
            Some(format!("tolx: sigma * max std < {TOLX:e}"))
        } else if self.flat >= patience {
            Some(format!(
                "tolfun: the mu best flat for {patience} generations"
            ))
        } else if (dmax / dmin).powi(2) > 1e14 {
            Some("condition number of C > 1e14".to_string())
        } else if self.generation - self.best_generation > 5 * patience {
            Some(format!(
                "stagnation: no better J for {} generations",
                5 * patience
            ))
        } else if !self.sigma.is_finite() || self.d.iter().any(|d| !d.is_finite()) {
            Some("numerical: sigma or C not finite".to_string())
        } else {
            None
        }
    }
}

/// CMA-ES with IPOP restarts over `n` unit coordinates (module docs), as a [`Search`] whose points
/// are values of the box `to_values` maps unit points to.
pub struct Cmaes {
    n: usize,
    rng: ChaCha8Rng,
    run: Run,
    restarts: usize,
    asked: Vec<Vec<f64>>,
    to_values: ToValues,
    /// Per restart: (λ, generations, why it ended).
    pub history: Vec<(usize, usize, String)>,
}

impl Cmaes {
    /// A search over `n` ≥ 1 coordinates seeded with `seed`, mapping unit points by `to_values`.
    pub fn new(n: usize, seed: u64, to_values: ToValues) -> Self {
        let n = n.max(1);
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let lambda = 4 + (3.0 * (n as f64).ln()).floor() as usize;
        let run = Self::start(n, lambda, &mut rng);
        Cmaes {
            n,
            rng,
            run,
            restarts: 0,
            asked: Vec::new(),
            to_values,
            history: Vec::new(),
        }
    }

    /// A search in the unit cube itself (points are unit coordinates).
    pub fn unit_cube(n: usize, seed: u64) -> Self {
        Self::new(n, seed, Box::new(|u: &[f64]| u.to_vec()))
    }

    fn start(n: usize, lambda: usize, rng: &mut ChaCha8Rng) -> Run {
        let mean = (0..n).map(|_| unit(rng)).collect();
        let mut c = vec![vec![0.0; n]; n];
        let mut b = vec![vec![0.0; n]; n];
        for i in 0..n {
            c[i][i] = 1.0;
            b[i][i] = 1.0;
        }
        Run {
            p: Params::new(n, lambda),
            mean,
            sigma: SIGMA0,
            c,
            b,
            d: vec![1.0; n],
            pc: vec![0.0; n],
            ps: vec![0.0; n],
            generation: 0,
            flat: 0,
            best: f64::INFINITY,
            best_generation: 0,
            mu_th: None,
        }
    }

    /// The population size of the current run.
    pub fn lambda(&self) -> usize {
        self.run.p.lambda
    }

    /// Restarts so far.
    pub fn restarts(&self) -> usize {
        self.restarts
    }

    /// The step size σ of the current run and the largest √C_ii.
    pub fn spread(&self) -> (f64, f64, f64) {
        let m = (0..self.n)
            .map(|i| self.run.c[i][i].sqrt())
            .fold(0.0, f64::max);
        (
            self.run.sigma,
            m,
            self.run.d.iter().copied().fold(f64::INFINITY, f64::min),
        )
    }

    /// The mean of the current run (unit coordinates).
    pub fn mean(&self) -> &[f64] {
        &self.run.mean
    }

    /// The next generation's unit points (λ of them).
    pub fn ask_unit(&mut self) -> Vec<Vec<f64>> {
        let n = self.n;
        let r = &self.run;
        let mut out = Vec::with_capacity(r.p.lambda);
        for _ in 0..r.p.lambda {
            let z: Vec<f64> = (0..n).map(|_| normal(&mut self.rng)).collect();
            let x: Vec<f64> = (0..n)
                .map(|i| {
                    let y: f64 = (0..n).map(|j| r.b[i][j] * r.d[j] * z[j]).sum();
                    mirror(r.mean[i] + r.sigma * y)
                })
                .collect();
            out.push(x);
        }
        self.asked = out.clone();
        out
    }

    /// The J of the last generation asked, in its order (only the μ lowest are used, and only
    /// their order matters: entries above the μ-th lowest may be any lower bound of their J).
    /// A generation cut short is ignored.
    pub fn tell_unit(&mut self, f: &[f64]) {
        let n = self.n;
        let lambda = self.run.p.lambda;
        if f.len() != lambda || self.asked.len() != lambda {
            return;
        }
        let mut order: Vec<usize> = (0..lambda).collect();
        order.sort_by(|&a, &b| f[a].total_cmp(&f[b]).then(a.cmp(&b)));
        let r = &mut self.run;
        let p = r.p.clone();
        let old = r.mean.clone();
        let sel: Vec<&Vec<f64>> = order[..p.mu].iter().map(|&i| &self.asked[i]).collect();
        for i in 0..n {
            r.mean[i] = (0..p.mu).map(|k| p.weights[k] * sel[k][i]).sum();
        }
        let y: Vec<Vec<f64>> = sel
            .iter()
            .map(|x| (0..n).map(|i| (x[i] - old[i]) / r.sigma).collect())
            .collect();
        let yw: Vec<f64> = (0..n)
            .map(|i| (0..p.mu).map(|k| p.weights[k] * y[k][i]).sum())
            .collect();
        // C^{-1/2} y_w = B D^{-1} Bᵀ y_w
        let bty: Vec<f64> = (0..n)
            .map(|j| (0..n).map(|i| r.b[i][j] * yw[i]).sum::<f64>() / r.d[j])
            .collect();
        let cinv_yw: Vec<f64> = (0..n)
            .map(|i| (0..n).map(|j| r.b[i][j] * bty[j]).sum())
            .collect();
        let csn = (p.cs * (2.0 - p.cs) * p.mueff).sqrt();
        for i in 0..n {
            r.ps[i] = (1.0 - p.cs) * r.ps[i] + csn * cinv_yw[i];
        }
        r.generation += 1;
        let ps_norm = r.ps.iter().map(|v| v * v).sum::<f64>().sqrt();
        let hsig = ps_norm / (1.0 - (1.0 - p.cs).powi(2 * r.generation as i32)).sqrt() / p.chi_n
            < 1.4 + 2.0 / (n as f64 + 1.0);
        let hs = if hsig { 1.0 } else { 0.0 };
        let ccn = (p.cc * (2.0 - p.cc) * p.mueff).sqrt();
        for i in 0..n {
            r.pc[i] = (1.0 - p.cc) * r.pc[i] + hs * ccn * yw[i];
        }
        let c1a = p.c1 * (1.0 - (1.0 - hs) * p.cc * (2.0 - p.cc));
        for i in 0..n {
            for j in 0..=i {
                let rank_mu: f64 = (0..p.mu).map(|k| p.weights[k] * y[k][i] * y[k][j]).sum();
                let v =
                    (1.0 - c1a - p.cmu) * r.c[i][j] + p.c1 * r.pc[i] * r.pc[j] + p.cmu * rank_mu;
                r.c[i][j] = v;
                r.c[j][i] = v;
            }
        }
        r.sigma *= ((p.cs / p.damps) * (ps_norm / p.chi_n - 1.0))
            .min(1.0)
            .exp();
        let (ev, vecs) = symmetric_eigen(&r.c);
        r.d = ev.iter().map(|&e| e.max(1e-300).sqrt()).collect();
        r.b = vecs;
        // termination of the run
        let fbest = f[order[0]];
        let fmu = f[order[p.mu - 1]];
        if let Some(why) = r.termination(fbest, fmu, n, lambda) {
            self.history.push((lambda, r.generation, why));
            self.restarts += 1;
            self.run = Self::start(n, 2 * lambda, &mut self.rng);
        }
    }
}

impl Search for Cmaes {
    fn ask(&mut self) -> Option<Vec<Vec<f64>>> {
        let unit = self.ask_unit();
        Some(unit.iter().map(|u| (self.to_values)(u)).collect())
    }
    fn tell(&mut self, batch: &[Evaluation]) {
        let f: Vec<f64> = batch.iter().map(|e| e.cost.total).collect();
        self.tell_unit(&f);
    }
    fn selects(&self) -> usize {
        self.run.p.mu
    }
    /// Twice the μ-th lowest J of the run's previous generation (any threshold keeps the
    /// selection exact, [`crate::search`]; the margin makes re-flights of pruned candidates rare
    /// when a generation is a little worse than the last).
    fn threshold_hint(&self) -> Option<f64> {
        self.run.mu_th.map(|m| m + m.abs())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mirroring_folds_into_the_cube() {
        for (u, m) in [
            (0.3, 0.3),
            (-0.2, 0.2),
            (1.25, 0.75),
            (2.5, 0.5),
            (-1.5, 0.5),
        ] {
            assert!((mirror(u) - m).abs() < 1e-12, "{u}");
        }
    }

    #[test]
    fn jacobi_diagonalises() {
        let a = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 1.0],
        ];
        let (e, v) = symmetric_eigen(&a);
        for j in 0..3 {
            for i in 0..3 {
                let av: f64 = (0..3).map(|k| a[i][k] * v[k][j]).sum();
                assert!((av - e[j] * v[i][j]).abs() < 1e-10);
            }
        }
    }
}
