//! Linearization of the truth plant about any (x, u), its eigenvalues, and the transmission zeros of
//! a single-input single-output channel (δe → h, φ → V), for gain design (spec §7) and the model
//! checks of spec §6.2.
//!
//! A = ∂f/∂x, B = ∂f/∂u by central differences (error O(ε²), ε scaled per component).
//! Zeros: for y = Cx with relative degree r (C A^{r−1} B ≠ 0), the zeros are the eigenvalues of the
//! zero dynamics, P·A restricted to ker[C; CA; …; CA^{r−1}], P = I − B(CA^{r−1}B)⁻¹CA^{r−1}.

use hsv_core::{Command, Plant};
use nalgebra::{Complex, DMatrix, DVector};

use crate::plant::{FahvPlant, FahvState};

/// A and B of ẋ = f(x, u) about one point.
#[derive(Debug, Clone, PartialEq)]
pub struct Linearization {
    /// ∂f/∂x, 11 × 11, state order of [`crate::idx`].
    pub a: DMatrix<f64>,
    /// ∂f/∂u, 11 × 2, input order [φ, δe].
    pub b: DMatrix<f64>,
}

fn step_for(x: f64) -> f64 {
    1e-6 * (1.0 + x.abs())
}

/// Central-difference Jacobians of the plant at (t, x, u).
pub fn linearize(plant: &FahvPlant, t: f64, x: &FahvState, u: &Command) -> Linearization {
    let n = x.len();
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        let e = step_for(x[j]);
        let (mut xp, mut xm) = (*x, *x);
        xp[j] += e;
        xm[j] -= e;
        let fp = plant.derivative(t, &xp, u);
        let fm = plant.derivative(t, &xm, u);
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * e);
        }
    }
    let mut b = DMatrix::zeros(n, 2);
    for j in 0..2 {
        let base = if j == 0 { u.phi } else { u.delta_e };
        let e = step_for(base);
        let (mut up, mut um) = (*u, *u);
        if j == 0 {
            up.phi += e;
            um.phi -= e;
        } else {
            up.delta_e += e;
            um.delta_e -= e;
        }
        let fp = plant.derivative(t, x, &up);
        let fm = plant.derivative(t, x, &um);
        for i in 0..n {
            b[(i, j)] = (fp[i] - fm[i]) / (2.0 * e);
        }
    }
    Linearization { a, b }
}

/// Eigenvalues of a square matrix, sorted by real part (descending).
pub fn eigenvalues(a: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut ev: Vec<Complex<f64>> = a.clone().complex_eigenvalues().iter().copied().collect();
    ev.sort_by(|p, q| q.re.total_cmp(&p.re).then(q.im.total_cmp(&p.im)));
    ev
}

/// Transmission zeros of the SISO system (A, b, cᵀ), sorted by real part (descending), with its
/// relative degree. `None` when the output does not depend on the input at any order.
pub fn siso_zeros(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    c: &DVector<f64>,
) -> Option<(usize, Vec<Complex<f64>>)> {
    let n = a.nrows();
    let mut rows: Vec<DVector<f64>> = Vec::new(); // (CA^k)ᵀ
    let mut cak = c.clone();
    let mut r = 0;
    for k in 1..=n {
        let markov = cak.dot(b);
        let scale = cak.norm() * b.norm();
        rows.push(cak.clone());
        if scale > 0.0 && markov.abs() > 1e-10 * scale {
            r = k;
            break;
        }
        cak = a.transpose() * &cak;
    }
    if r == 0 {
        return None;
    }
    let cak1 = rows.last().expect("r >= 1 rows").clone(); // (CA^{r-1})ᵀ
    let denom = cak1.dot(b);
    let p = DMatrix::identity(n, n) - b * cak1.transpose() / denom;
    let pa = &p * a;
    if r == n {
        return Some((r, Vec::new()));
    }
    // orthonormal basis of ker O_r via SVD of O_r (r × n)
    let o = DMatrix::from_fn(r, n, |i, j| rows[i][j]);
    let svd = o.transpose().svd(true, false); // n × r: its left singular vectors span row space
    let u = svd.u.expect("svd u");
    // complete to an orthonormal basis: project the identity's columns out of the row space
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let range: Vec<DVector<f64>> = (0..r).map(|i| u.column(i).into_owned()).collect();
    for j in 0..n {
        let mut v = DVector::from_fn(n, |i, _| if i == j { 1.0 } else { 0.0 });
        for q in range.iter().chain(basis.iter()) {
            let d = q.dot(&v);
            v -= q * d;
        }
        for q in range.iter().chain(basis.iter()) {
            let d = q.dot(&v);
            v -= q * d;
        }
        let nv = v.norm();
        if nv > 1e-8 {
            basis.push(v / nv);
        }
        if basis.len() == n - r {
            break;
        }
    }
    let z = DMatrix::from_columns(&basis);
    let zd = z.transpose() * pa * &z;
    Some((r, eigenvalues(&zd)))
}
