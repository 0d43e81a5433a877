//! Small-sample statistics for comparing tuned methods (issue 16: "a claim *A beats B* needs a
//! difference larger than the spread").
//!
//! - [`quantile`]: the linear-interpolation sample quantile (type 7 of Hyndman & Fan 1996, the
//!   default of R and NumPy).
//! - [`mann_whitney`]: the Mann–Whitney U test (Mann & Whitney 1947, Ann. Math. Statist. 18(1)) of
//!   two independent samples, two-sided. Without ties the p-value is **exact**, from the null
//!   distribution of U counted by the recursion of Mann & Whitney (number of arrangements of m and n
//!   ranks with a given U); with ties it uses the normal approximation with the tie-corrected
//!   variance and a continuity correction (Lehmann 1975, *Nonparametrics*, §1.4).
//!
//! The test is of location on ranks: it needs no normality, which the best-of-a-search costs of a
//! few seeds do not have. With 8 seeds per side the smallest attainable two-sided p is
//! 2/C(16, 8) ≈ 1.6e-4; with 5, 2/252 ≈ 0.0079.

use serde::Serialize;

/// The sample quantile `q` ∈ [0, 1] of `x` by linear interpolation between order statistics
/// (Hyndman & Fan type 7); NaN for an empty sample. NaN values sort last.
pub fn quantile(x: &[f64], q: f64) -> f64 {
    if x.is_empty() {
        return f64::NAN;
    }
    let mut v = x.to_vec();
    v.sort_by(f64::total_cmp);
    hsv_math::quantile_sorted(&v, q.clamp(0.0, 1.0))
}

/// The result of [`mann_whitney`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MannWhitney {
    /// U of the first sample: the number of pairs (a, b) with a > b, ties counting ½.
    pub u: f64,
    /// The two-sided p-value of "the two samples come from one distribution".
    pub p: f64,
    /// Whether `p` is exact (no ties) or the normal approximation.
    pub exact: bool,
}

/// The two-sided Mann–Whitney U test of samples `a` and `b` (each non-empty, finite values; see the
/// module docs). `None` when either sample is empty.
pub fn mann_whitney(a: &[f64], b: &[f64]) -> Option<MannWhitney> {
    let (m, n) = (a.len(), b.len());
    if m == 0 || n == 0 {
        return None;
    }
    let mut u: f64 = 0.0;
    let mut ties = false;
    for &x in a {
        for &y in b {
            if x > y {
                u += 1.0;
            } else if (x - y).abs() <= 0.0 {
                u += 0.5;
                ties = true;
            }
        }
    }
    // ties within a sample also matter for the variance
    let mut all: Vec<f64> = a.iter().chain(b).copied().collect();
    all.sort_by(f64::total_cmp);
    let mut tie_sum = 0.0; // Σ (t³ − t) over tie groups
    let mut i = 0;
    while i < all.len() {
        let mut j = i + 1;
        while j < all.len() && (all[j] - all[i]).abs() <= 0.0 {
            j += 1;
        }
        let t = (j - i) as f64;
        if j - i > 1 {
            ties = true;
            tie_sum += t * t * t - t;
        }
        i = j;
    }
    let mn = (m * n) as f64;
    if !ties && m + n <= 60 {
        // exact: counts[k] = arrangements with U = k
        let counts = u_distribution(m, n);
        let total: f64 = counts.iter().sum();
        let k = u.round() as usize;
        let k = k.min(m * n - k); // the lower tail of the symmetric distribution
        let tail: f64 = counts[..=k].iter().sum::<f64>() / total;
        return Some(MannWhitney {
            u,
            p: (2.0 * tail).min(1.0),
            exact: true,
        });
    }
    let nn = (m + n) as f64;
    let var = mn / 12.0 * ((nn + 1.0) - tie_sum / (nn * (nn - 1.0)));
    let z = ((u - mn / 2.0).abs() - 0.5).max(0.0) / var.sqrt();
    let p = if var > 0.0 { 2.0 * normal_sf(z) } else { 1.0 };
    Some(MannWhitney {
        u,
        p: p.min(1.0),
        exact: false,
    })
}

/// The number of arrangements of `m` + `n` distinct values with U = k, k = 0..=m·n (the recursion
/// f(m, n, k) = f(m − 1, n, k − n) + f(m, n − 1, k)).
fn u_distribution(m: usize, n: usize) -> Vec<f64> {
    // table[i][j] = distribution for (i, j), built up in j for each i
    let mut prev: Vec<Vec<f64>> = (0..=n).map(|_| vec![1.0]).collect(); // i = 0: U = 0 only
    for i in 1..=m {
        let mut cur: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
        cur.push(vec![1.0]); // j = 0
        for j in 1..=n {
            let mut d = vec![0.0; i * j + 1];
            // the largest value is from the first sample: it beats all j of the second
            for (k, &c) in prev[j].iter().enumerate() {
                d[k + j] += c;
            }
            // or from the second sample: it adds nothing to U
            for (k, &c) in cur[j - 1].iter().enumerate() {
                d[k] += c;
            }
            cur.push(d);
        }
        prev = cur;
    }
    prev.swap_remove(n)
}

/// The standard normal survival function 1 − Φ(z), by erfc (W. J. Cody's rational approximation is
/// not in std; this uses the complementary error function series of Numerical Recipes' `erfcc`,
/// fractional error < 1.2e-7, ample for a p-value).
fn normal_sf(z: f64) -> f64 {
    let x = z / std::f64::consts::SQRT_2;
    let t = 1.0 / (1.0 + 0.5 * x.abs());
    let y = t
        * (-x * x - 1.265_512_23
            + t * (1.000_023_68
                + t * (0.374_091_96
                    + t * (0.096_784_18
                        + t * (-0.186_288_06
                            + t * (0.278_868_07
                                + t * (-1.135_203_98
                                    + t * (1.488_515_87
                                        + t * (-0.822_152_23 + t * 0.170_872_77)))))))))
            .exp();
    let erfc = if x >= 0.0 { y } else { 2.0 - y };
    0.5 * erfc
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_interpolate_between_order_statistics() {
        let x = [3.0, 1.0, 2.0, 4.0];
        assert!((quantile(&x, 0.0) - 1.0).abs() < 1e-15);
        assert!((quantile(&x, 0.5) - 2.5).abs() < 1e-15);
        assert!((quantile(&x, 1.0) - 4.0).abs() < 1e-15);
        assert!((quantile(&x, 0.05) - 1.15).abs() < 1e-12);
        assert!(quantile(&[], 0.5).is_nan());
    }

    #[test]
    fn the_exact_null_distribution_counts_every_arrangement() {
        // C(m + n, m) arrangements in all, symmetric about m n / 2
        let d = u_distribution(3, 4);
        assert_eq!(d.len(), 13);
        assert!((d.iter().sum::<f64>() - 35.0).abs() < 1e-12);
        for k in 0..d.len() {
            assert!((d[k] - d[d.len() - 1 - k]).abs() < 1e-12);
        }
        // U = 0 and U = 1 can each happen in one way
        assert!((d[0] - 1.0).abs() < 1e-12 && (d[1] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn separated_samples_give_the_smallest_exact_p() {
        // 5 vs 5, completely separated: p = 2 / C(10, 5) = 2/252
        let a = [1.0, 2.0, 3.0, 4.0, 5.0];
        let b = [6.0, 7.0, 8.0, 9.0, 10.0];
        let r = mann_whitney(&a, &b).unwrap();
        assert!(r.exact);
        assert!((r.u - 0.0).abs() < 1e-12);
        assert!((r.p - 2.0 / 252.0).abs() < 1e-12, "{}", r.p);
        // and the same from the other side
        let r = mann_whitney(&b, &a).unwrap();
        assert!((r.u - 25.0).abs() < 1e-12);
        assert!((r.p - 2.0 / 252.0).abs() < 1e-12);
    }

    #[test]
    fn interleaved_samples_are_not_different() {
        let a = [1.0, 3.0, 5.0, 7.0, 9.0];
        let b = [2.0, 4.0, 6.0, 8.0, 10.0];
        let r = mann_whitney(&a, &b).unwrap();
        assert!(r.p > 0.5, "{}", r.p);
    }

    #[test]
    fn a_known_exact_value() {
        // m = 3, n = 4, U = 1: P(U <= 1) = 2/35, two-sided 4/35
        let a = [1.0, 2.0, 5.0];
        let b = [3.0, 4.0, 6.0, 7.0];
        let r = mann_whitney(&a, &b).unwrap();
        assert!((r.u - 2.0).abs() < 1e-12);
        // U = 2: P(U <= 2) = (1 + 1 + 2)/35
        assert!((r.p - 8.0 / 35.0).abs() < 1e-12, "{}", r.p);
    }

    #[test]
    fn ties_use_the_normal_approximation() {
        let a = [1.0, 1.0, 2.0, 3.0, 3.0];
        let b = [3.0, 4.0, 4.0, 5.0, 6.0];
        let r = mann_whitney(&a, &b).unwrap();
        assert!(!r.exact);
        assert!(r.p > 0.0 && r.p < 0.05, "{}", r.p);
        assert!((normal_sf(0.0) - 0.5).abs() < 1e-7);
        assert!((normal_sf(1.959_963_985) - 0.025).abs() < 1e-6);
    }
}
