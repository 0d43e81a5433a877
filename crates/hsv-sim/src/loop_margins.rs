//! Loop-at-a-time stability margins of a sampled single-input, single-output loop (beyond the
//! paper; the closed loop of spec `fahv-model.md` §7 broken at one input,
//! [`crate::linearize_broken_loop`]).
//!
//! The loop is a discrete system L(z) = C (zI − A)⁻¹ B + D with sample time T, closed by negative
//! feedback (e = −y); the nominal closed loop is A − B (1 + D)⁻¹ C. On the unit circle z = e^{jωT},
//! 0 ≤ ω ≤ π/T (the frequency response on a logarithmic grid from [`W_MIN`] rad/s, plus ω = 0 and
//! ω = π/T exactly, every crossing refined by bisection):
//!
//! - **gain margins**: a factor g on the loop, e = −g y, first destabilises it where
//!   1 + g L(e^{jωT}) = 0, i.e. at a phase crossover (L real and negative) with g = −1/L. The
//!   *upward* margin is the smallest such g > 1, the *downward* one the largest g < 1 (none: the
//!   loop stays stable for every factor on that side); in dB, 20 log₁₀ g;
//! - **phase margin**: at each gain crossover (|L| = 1), PM = ∠L + 180°, wrapped to (−180°, 180°];
//!   the one of smallest magnitude is reported;
//! - **delay margin**: an added delay τ turns L into L e^{−jωτ}, which reaches −1 at a gain
//!   crossover ω_c when ω_c τ = (∠L + π) mod 2π; the margin is the smallest such τ over the
//!   crossovers \[s\] (a continuous delay; an integer number of periods ⌊τ/T⌋ is tolerated);
//! - **symmetric disk margin** (Seiler, Packard & Gahinet 2020, "An introduction to disk margins",
//!   IEEE Control Systems Magazine 40(5), σ = 0): α = 1 / max_ω |S − T|/2 = 2 / max_ω
//!   |(1 − L)/(1 + L)|, with S = 1/(1 + L), T = L/(1 + L). The loop stays stable for every
//!   simultaneous gain and phase change f in the disk {(1 + δα/2)/(1 − δα/2) : |δ| ≤ 1}: gains in
//!   \[(2 − α)/(2 + α), (2 + α)/(2 − α)\] (the upper bound infinite for α ≥ 2) and phases within
//!   ±2 arctan(α/2).
//!
//! Every margin assumes the nominal closed loop stable (spectral radius < 1 + [`NEUTRAL`]: an
//! adaptive observer's weights give neutral eigenvalues μ = 1 within rounding); otherwise only the
//! spectral radius is reported.

use nalgebra::{Complex, DMatrix, DVector, RowDVector};

/// A discrete single-input, single-output system x_{k+1} = A x_k + B e_k, y_k = C x_k + D e_k.
#[derive(Debug, Clone, PartialEq)]
pub struct DiscreteSiso {
    /// State matrix (n × n).
    pub a: DMatrix<f64>,
    /// Input matrix (n × 1).
    pub b: DVector<f64>,
    /// Output matrix (1 × n).
    pub c: RowDVector<f64>,
    /// Feedthrough.
    pub d: f64,
    /// Sample time T \[s\].
    pub period: f64,
}

/// |μ| up to 1 + this counts as stable (neutral observer weights).
pub const NEUTRAL: f64 = 1e-9;
/// Lowest frequency of the grid \[rad/s\] (below it only ω = 0 is evaluated).
pub const W_MIN: f64 = 1e-4;
/// Grid points per decade.
const PER_DECADE: f64 = 400.0;
/// Bisection steps of a crossing.
const BISECTIONS: usize = 60;

/// A gain margin: the factor, in dB, and the phase-crossover frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GainMargin {
    /// The factor g on the loop \[-\].
    pub factor: f64,
    /// 20 log₁₀ g \[dB\].
    pub db: f64,
    /// Where L = −1/g \[rad/s\].
    pub frequency_rad_s: f64,
}

/// A phase margin and the delay margin at the same or another gain crossover.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseMargin {
    /// PM \[deg\], in (−180, 180].
    pub deg: f64,
    /// Its gain-crossover frequency \[rad/s\].
    pub frequency_rad_s: f64,
}

/// A delay margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayMargin {
    /// τ \[s\].
    pub seconds: f64,
    /// The gain crossover where it acts \[rad/s\].
    pub frequency_rad_s: f64,
}

/// The symmetric disk margin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskMargin {
    /// α \[-\].
    pub alpha: f64,
    /// Smallest gain of the disk, (2 − α)/(2 + α) \[dB\].
    pub gain_low_db: f64,
    /// Largest gain, (2 + α)/(2 − α) \[dB\] (`None`: infinite, α ≥ 2).
    pub gain_high_db: Option<f64>,
    /// Phase ±2 arctan(α/2) \[deg\].
    pub phase_deg: f64,
    /// Where |S − T| peaks \[rad/s\].
    pub frequency_rad_s: f64,
}

/// The margins of one loop (module docs). `None` in a margin: no crossing (infinite margin).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopMargins {
    /// Spectral radius of the nominal closed loop A − B (1 + D)⁻¹ C.
    pub closed_loop_spectral_radius: f64,
    /// Whether it is below 1 + [`NEUTRAL`] (every margin below needs it).
    pub stable: bool,
    /// Upward gain margin.
    pub gain_up: Option<GainMargin>,
    /// Downward gain margin.
    pub gain_down: Option<GainMargin>,
    /// Phase margin.
    pub phase: Option<PhaseMargin>,
    /// Delay margin.
    pub delay: Option<DelayMargin>,
    /// Symmetric disk margin (`None` only for an unstable loop).
    pub disk: Option<DiskMargin>,
}

/// Why the margins could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum MarginError {
    /// The matrices' shapes do not fit.
    #[error("A is {a:?}, B has {b} rows and C {c} columns: not a system")]
    Shape {
        /// A's shape.
        a: (usize, usize),
        /// B's rows.
        b: usize,
        /// C's columns.
        c: usize,
    },
    /// The closed loop's eigenvalues did not converge.
    #[error("the eigenvalues of the {0}-dimensional closed loop did not converge")]
    Eigenvalues(usize),
    /// A non-positive sample time.
    #[error("sample time {0} s is not positive")]
    Period(f64),
}

impl DiscreteSiso {
    /// L(z) at z = e^{jωT} (`None` where zI − A is singular: a pole on the unit circle).
    pub fn response(&self, w: f64) -> Option<Complex<f64>> {
        let z = Complex::from_polar(1.0, w * self.period);
        let n = self.a.nrows();
        let mut m: DMatrix<Complex<f64>> = self.a.map(|v| Complex::new(-v, 0.0));
        for i in 0..n {
            m[(i, i)] += z;
        }
        let b = self.b.map(|v| Complex::new(v, 0.0));
        let x = m.lu().solve(&b)?;
        let y = self
            .c
            .iter()
            .zip(x.iter())
            .fold(Complex::new(self.d, 0.0), |s, (c, x)| s + x * *c);
        y.is_finite().then_some(y)
    }

    /// The nominal closed loop A − B (1 + D)⁻¹ C.
    pub fn closed_loop(&self) -> DMatrix<f64> {
        &self.a - &self.b * &self.c / (1.0 + self.d)
    }
}

/// Spectral radius of a square matrix.
pub fn spectral_radius(m: &DMatrix<f64>) -> Option<f64> {
    if m.nrows() == 0 {
        return Some(0.0);
    }
    let schur = [f64::EPSILON, 1e-14, 1e-12, 1e-10]
        .into_iter()
        .find_map(|eps| nalgebra::linalg::Schur::try_new(m.clone(), eps, 20_000))?;
    Some(
        schur
            .complex_eigenvalues()
            .iter()
            .map(|c| c.norm())
            .fold(0.0, f64::max),
    )
}

/// Bisection of the sign change of `f` between `a` and `b` (f(a), f(b) of opposite signs), in
/// log ω when both are positive.
fn bisect(mut a: f64, mut b: f64, f: impl Fn(f64) -> Option<f64>) -> f64 {
    let fa0 = f(a).unwrap_or(0.0);
    for _ in 0..BISECTIONS {
        let m = if a > 0.0 {
            (a * b).sqrt()
        } else {
            0.5 * (a + b)
        };
        match f(m) {
            Some(v) if (v > 0.0) == (fa0 > 0.0) => a = m,
            Some(_) => b = m,
            None => break,
        }
    }
    0.5 * (a + b)
}

/// The margins of `sys` (module docs).
pub fn loop_margins(sys: &DiscreteSiso) -> Result<LoopMargins, MarginError> {
    let n = sys.a.nrows();
    if sys.a.ncols() != n || sys.b.len() != n || sys.c.len() != n {
        return Err(MarginError::Shape {
            a: sys.a.shape(),
            b: sys.b.len(),
            c: sys.c.len(),
        });
    }
    if sys.period.is_nan() || sys.period <= 0.0 {
        return Err(MarginError::Period(sys.period));
    }
    let rho = spectral_radius(&sys.closed_loop()).ok_or(MarginError::Eigenvalues(n))?;
    let mut out = LoopMargins {
        closed_loop_spectral_radius: rho,
        stable: rho < 1.0 + NEUTRAL,
        gain_up: None,
        gain_down: None,
        phase: None,
        delay: None,
        disk: None,
    };
    if !out.stable {
        return Ok(out);
    }
    let wn = std::f64::consts::PI / sys.period;
    let pts = frequency_response(sys, wn);
    let (gains, crossovers) = crossings(sys, &pts, wn);
    let peak = disk_peak(sys, &pts);
    (out.gain_up, out.gain_down) = gain_margins(&gains);
    out.phase = phase_margin(&crossovers);
    out.delay = delay_margin(&crossovers);
    out.disk = Some(disk_margin(peak));
    Ok(out)
}

/// A point of a frequency response: (ω \[rad/s\], L).
type Point = (f64, Complex<f64>);

/// L of `sys` on the grid (0, a log grid from [`W_MIN`], the Nyquist frequency `wn`) as (ω, L),
/// where it is defined.
fn frequency_response(sys: &DiscreteSiso, wn: f64) -> Vec<Point> {
    // the grid: 0, a log grid from W_MIN, the Nyquist frequency
    let mut grid = vec![0.0];
    if W_MIN < wn {
        let decades = (wn / W_MIN).log10();
        let k = (decades * PER_DECADE).ceil() as usize;
        grid.extend((0..k).map(|i| W_MIN * 10f64.powf(decades * i as f64 / k as f64)));
    }
    grid.push(wn);
    grid.iter()
        .filter_map(|&w| sys.response(w).map(|l| (w, l)))
        .collect()
}

/// The crossings of the response `pts` of `sys` (Nyquist frequency `wn`), refined by bisection:
/// the factors g = −1/L that destabilise the loop at its phase crossovers, as (g, ω) (the
/// real-axis ends first), and the gain crossovers, as (ω, L).
fn crossings(sys: &DiscreteSiso, pts: &[Point], wn: f64) -> (Vec<(f64, f64)>, Vec<Point>) {
    let mut gains: Vec<(f64, f64)> = Vec::new(); // (g, ω)
    let mut consider = |w: f64, l: Complex<f64>| {
        if l.re < 0.0 {
            gains.push((-1.0 / l.re, w));
        }
    };
    // the real-axis ends (L real at ω = 0 and π/T)
    for &(w, l) in [pts.first(), pts.last()].into_iter().flatten() {
        if (w <= 0.0 || (w - wn).abs() <= 1e-12 * wn) && l.im.abs() <= 1e-9 * l.norm().max(1e-300) {
            consider(w, l);
        }
    }
    let mut crossovers: Vec<Point> = Vec::new();
    for win in pts.windows(2) {
        let ((w0, l0), (w1, l1)) = (win[0], win[1]);
        // phase crossover: Im L changes sign (not at the real-axis ends, handled above)
        if (l0.im > 0.0) != (l1.im > 0.0) && l0.im.abs() > 0.0 && l1.im.abs() > 0.0 {
            let w = bisect(w0, w1, |w| sys.response(w).map(|l| l.im));
            if let Some(l) = sys.response(w) {
                consider(w, l);
            }
        }
        // gain crossover: |L| − 1 changes sign
        if (l0.norm() > 1.0) != (l1.norm() > 1.0) {
            let w = bisect(w0, w1, |w| sys.response(w).map(|l| l.norm() - 1.0));
            if let Some(l) = sys.response(w) {
                crossovers.push((w, l));
            }
        }
    }
    (gains, crossovers)
}

/// |S − T| = |(1 − L)/(1 + L)| at L.
fn s_minus_t(l: Complex<f64>) -> f64 {
    ((Complex::new(1.0, 0.0) - l) / (Complex::new(1.0, 0.0) + l)).norm()
}

/// The peak of |S − T| over the response `pts` of `sys`, as (|S − T|, ω): the grid's, refined by
/// golden section between its grid neighbours.
fn disk_peak(sys: &DiscreteSiso, pts: &[Point]) -> (f64, f64) {
    let mut peak = (0.0, 0.0); // (|S − T|, ω)
    let mut at = None;
    for (i, &(w, l)) in pts.iter().enumerate() {
        let v = s_minus_t(l);
        if v > peak.0 {
            peak = (v, w);
            at = Some(i);
        }
    }
    // refine the peak of |S − T| by golden section between its grid neighbours
    if let Some(i) = at {
        let (mut a, mut b) = (
            pts[i.saturating_sub(1)].0,
            pts[(i + 1).min(pts.len() - 1)].0,
        );
        let g = |w: f64| sys.response(w).map_or(0.0, s_minus_t);
        let r = (5f64.sqrt() - 1.0) / 2.0;
        for _ in 0..BISECTIONS {
            let (c, d) = (b - r * (b - a), a + r * (b - a));
            if g(c) > g(d) {
                b = d;
            } else {
                a = c;
            }
        }
        let w = 0.5 * (a + b);
        if g(w) > peak.0 {
            peak = (g(w), w);
        }
    }
    peak
}

/// The upward (smallest g > 1) and downward (largest g < 1) gain margins of the destabilising
/// factors `gains`, as (g, ω).
fn gain_margins(gains: &[(f64, f64)]) -> (Option<GainMargin>, Option<GainMargin>) {
    let gm = |(g, w): (f64, f64)| GainMargin {
        factor: g,
        db: 20.0 * g.log10(),
        frequency_rad_s: w,
    };
    let up = gains
        .iter()
        .filter(|(g, _)| *g > 1.0)
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .copied()
        .map(gm);
    let down = gains
        .iter()
        .filter(|(g, _)| *g < 1.0)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .copied()
        .map(gm);
    (up, down)
}

/// The phase margin of smallest magnitude over the gain crossovers `crossovers`, as (ω, L).
fn phase_margin(crossovers: &[Point]) -> Option<PhaseMargin> {
    let two_pi = 2.0 * std::f64::consts::PI;
    crossovers
        .iter()
        .map(|&(w, l)| {
            let mut pm = l.arg() + std::f64::consts::PI; // (0, 2π]
            if pm > std::f64::consts::PI {
                pm -= two_pi;
            }
            PhaseMargin {
                deg: pm.to_degrees(),
                frequency_rad_s: w,
            }
        })
        .min_by(|a, b| a.deg.abs().total_cmp(&b.deg.abs()))
}

/// The smallest delay margin over the gain crossovers `crossovers` above ω = 0, as (ω, L).
fn delay_margin(crossovers: &[Point]) -> Option<DelayMargin> {
    let two_pi = 2.0 * std::f64::consts::PI;
    crossovers
        .iter()
        .filter(|(w, _)| *w > 0.0)
        .map(|&(w, l)| DelayMargin {
            seconds: (l.arg() + std::f64::consts::PI).rem_euclid(two_pi) / w,
            frequency_rad_s: w,
        })
        .min_by(|a, b| a.seconds.total_cmp(&b.seconds))
}

/// The symmetric disk margin of the peak (|S − T|, ω).
fn disk_margin(peak: (f64, f64)) -> DiskMargin {
    let alpha = 2.0 / peak.0;
    DiskMargin {
        alpha,
        gain_low_db: 20.0 * ((2.0 - alpha) / (2.0 + alpha)).max(0.0).log10(),
        gain_high_db: (alpha < 2.0).then(|| 20.0 * ((2.0 + alpha) / (2.0 - alpha)).log10()),
        phase_deg: (2.0 * (alpha / 2.0).atan()).to_degrees(),
        frequency_rad_s: peak.1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// L(z) = k z^{−d} / (z − p) with sample time `t`: the first-order state x₁ (x₁' = p x₁ + e),
    /// then a chain of d delays of k x₁.
    fn lag(k: f64, p: f64, d: usize, t: f64) -> DiscreteSiso {
        let n = 1 + d;
        let mut a = DMatrix::zeros(n, n);
        a[(0, 0)] = p;
        let mut c = RowDVector::zeros(n);
        if d == 0 {
            c[0] = k;
        } else {
            a[(1, 0)] = k;
            for i in 2..n {
                a[(i, i - 1)] = 1.0;
            }
            c[n - 1] = 1.0;
        }
        let mut b = DVector::zeros(n);
        b[0] = 1.0;
        DiscreteSiso {
            a,
            b,
            c,
            d: 0.0,
            period: t,
        }
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * b.abs().max(1.0)
    }

    #[test]
    fn a_discrete_integrator_loop_has_its_hand_computed_margins() {
        // L = k/(z − 1), k = 0.5, T = 10 ms. Closed-loop pole 1 − g k: stable for 0 < g < 2/k, so
        // the upward margin is 4 (12.04 dB) at ω = π/T (L(−1) = −k/2) and there is no downward one.
        // |e^{jθ} − 1| = 2 sin(θ/2) = k at θ_c = 2 asin(k/2) = 0.505361 rad;
        // ∠L = −(π/2 + θ_c/2), so PM = π/2 − θ_c/2 = 1.318116 rad = 75.5225°, and the delay margin
        // is PM/θ_c = 2.608263 periods = 26.08263 ms.
        // |S − T| = |z − 1 − k|/|z − 1 + k| peaks at z = −1: (2 + k)/(2 − k) = 5/3, α = 1.2, gains
        // [0.25, 4] (−12.04 dB, +12.04 dB), phase ±2 atan(0.6) = ±61.9275°.
        let m = loop_margins(&lag(0.5, 1.0, 0, 0.01)).unwrap();
        assert!(m.stable && close(m.closed_loop_spectral_radius, 0.5, 1e-12));
        let up = m.gain_up.unwrap();
        assert!(
            close(up.factor, 4.0, 1e-9) && close(up.db, 12.0412, 1e-5),
            "{up:?}"
        );
        assert!(close(up.frequency_rad_s, PI / 0.01, 1e-12));
        assert!(m.gain_down.is_none(), "{:?}", m.gain_down);
        let theta_c = 2.0 * (0.25f64).asin();
        let pm = m.phase.unwrap();
        assert!(
            close(pm.deg, (PI / 2.0 - theta_c / 2.0).to_degrees(), 1e-9),
            "{pm:?}"
        );
        assert!(close(pm.frequency_rad_s, theta_c / 0.01, 1e-9));
        let dm = m.delay.unwrap();
        assert!(close(dm.seconds, 0.02608263, 1e-6), "{dm:?}");
        let disk = m.disk.unwrap();
        assert!(close(disk.alpha, 1.2, 1e-9), "{disk:?}");
        assert!(close(disk.gain_low_db, 20.0 * 0.25f64.log10(), 1e-9));
        assert!(close(
            disk.gain_high_db.unwrap(),
            20.0 * 4.0f64.log10(),
            1e-9
        ));
        assert!(close(disk.phase_deg, 61.927513, 1e-7), "{disk:?}");
    }

    #[test]
    fn a_pure_delay_lowers_the_delay_margin_by_itself_and_moves_the_gain_margin() {
        // L = k z^{−d}/(z − 1): the crossover θ_c = 2 asin(k/2) does not move, the phase drops by
        // d θ_c, so the delay margin drops by exactly d periods.
        let base = loop_margins(&lag(0.5, 1.0, 0, 0.01))
            .unwrap()
            .delay
            .unwrap();
        for d in 1..=2 {
            let m = loop_margins(&lag(0.5, 1.0, d, 0.01)).unwrap();
            let dm = m.delay.unwrap().seconds;
            assert!(
                close(dm, base.seconds - d as f64 * 0.01, 1e-7),
                "d {d}: {dm}"
            );
        }
        // d = 1: z² − z + g k = 0 has |z|² = g k, so g k = 1: the upward margin is 1/k = 2, at the
        // phase crossover −(π/2 + θ/2) − θ = −π, θ = π/3 (|L| = k/(2 sin(π/6)) = k there)
        let up = loop_margins(&lag(0.5, 1.0, 1, 0.01))
            .unwrap()
            .gain_up
            .unwrap();
        assert!(close(up.factor, 2.0, 1e-9), "{up:?}");
        assert!(close(up.frequency_rad_s, PI / 3.0 / 0.01, 1e-9));
        // a pure delay L = k z^{−3} (a lag with p = 0 is k z^{-1}·z^{-2}·... here k z^{−3} via
        // p = 0, d = 2): |L| = k < 1 everywhere, so no gain crossover (no phase or delay margin), and
        // the closed loop z³ + g k = 0 is stable for g < 1/k: the upward margin is 1/k at the first
        // phase crossover θ = π/3
        let m = loop_margins(&lag(0.4, 0.0, 2, 0.001)).unwrap();
        assert!(m.phase.is_none() && m.delay.is_none());
        let up = m.gain_up.unwrap();
        assert!(close(up.factor, 2.5, 1e-9), "{up:?}");
        // |S − T| = |1 − L|/|1 + L| peaks where L = −k: (1 + k)/(1 − k) = 7/3, α = 6/7
        assert!(close(m.disk.unwrap().alpha, 6.0 / 7.0, 1e-9));
    }

    #[test]
    fn an_open_loop_unstable_lag_has_both_gain_margins_at_the_real_axis_ends() {
        // L = 1/(z − 1.5): closed-loop pole 1.5 − g, stable for 0.5 < g < 2.5: the downward margin
        // 0.5 at ω = 0 (L(1) = −2), the upward one 2.5 at ω = π/T (L(−1) = −0.4).
        // |L| = 1 where cos θ = 0.75; there ∠L = −(π − θ), PM = θ = 0.722734 rad = 41.4096°, and the
        // delay margin θ/θ = 1 period: z(z − 1.5) + 1 has |z| = 1.
        // |S − T| = |z − 2.5|/|z − 0.5| peaks at z = 1 (3), α = 2/3: gains [0.5, 2], ±36.8699°.
        let m = loop_margins(&lag(1.0, 1.5, 0, 0.02)).unwrap();
        assert!(m.stable);
        let (up, down) = (m.gain_up.unwrap(), m.gain_down.unwrap());
        assert!(
            close(up.factor, 2.5, 1e-9) && close(down.factor, 0.5, 1e-9),
            "{up:?} {down:?}"
        );
        assert!(close(down.db, -6.0206, 1e-5) && down.frequency_rad_s.abs() <= 0.0);
        let theta = 0.75f64.acos();
        assert!(close(m.phase.unwrap().deg, theta.to_degrees(), 1e-9));
        assert!(close(m.delay.unwrap().seconds, 0.02, 1e-9));
        let disk = m.disk.unwrap();
        assert!(close(disk.alpha, 2.0 / 3.0, 1e-9), "{disk:?}");
        assert!(close(disk.gain_low_db, -6.0206, 1e-5) && close(disk.phase_deg, 36.869898, 1e-7));
        // at g = 3 the same plant is unstable: no margins, only the radius
        let mut s = lag(3.0, 1.5, 0, 0.02);
        let m = loop_margins(&s).unwrap();
        assert!(!m.stable && m.gain_up.is_none() && m.disk.is_none());
        assert!(close(m.closed_loop_spectral_radius, 1.5, 1e-12));
        s.period = 0.0;
        assert!(loop_margins(&s).is_err());
    }
}
