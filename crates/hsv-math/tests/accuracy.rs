//! The accuracy table of the crate docs, checked against `std`: property tests over the ranges
//! each fast path covers (`prop_*`, case counts from `PROPTEST_CASES`, `hsv_testkit::cases`), and
//! a dense deterministic sweep of each range.

use hsv_math::{
    ATAN_FAST_LIMIT, ATAN_IDENTITY_LIMIT, EXP_FAST_LIMIT, EXP_SMALL_LIMIT, SIN_COS_FAST_LIMIT,
    atan, atan_remainder, exp, exp_clamped, gaussian_into, gaussian_into_baseline, sigmoid,
    sigmoid_into, sigmoid_into_baseline, sin_cos,
};
use proptest::prelude::*;

/// Distance in units in the last place between two finite doubles of the same sign (or zero).
#[allow(clippy::float_cmp)] // exact equality is what is asked (+0 equals −0)
fn ulps(a: f64, b: f64) -> u64 {
    if a == b {
        return 0;
    }
    assert!(a.is_finite() && b.is_finite(), "{a} vs {b}");
    assert!(
        a.is_sign_negative() == b.is_sign_negative(),
        "{a} vs {b}: sign differs"
    );
    a.to_bits().abs_diff(b.to_bits())
}

fn std_sigmoid(z: f64) -> f64 {
    1.0 / (1.0 + (-z).exp())
}

fn check_exp(x: f64) -> Result<(), TestCaseError> {
    prop_assert!(
        ulps(exp(x), x.exp()) <= 2,
        "exp({x:e}) = {:e}, std {:e}",
        exp(x),
        x.exp()
    );
    Ok(())
}

fn check_sigmoid(z: f64) -> Result<(), TestCaseError> {
    let (f, s) = (sigmoid(z), std_sigmoid(z));
    prop_assert!(ulps(f, s) <= 4, "sigmoid({z:e}) = {f:e}, std {s:e}");
    Ok(())
}

fn check_atan(y: f64) -> Result<(), TestCaseError> {
    prop_assert!(
        ulps(atan(y), y.atan()) <= 1,
        "atan({y:e}) = {:e}, std {:e}",
        atan(y),
        y.atan()
    );
    Ok(())
}

/// Dekker's exact product (no fused multiply-add): a·b = p + e.
fn two_prod(a: f64, b: f64) -> (f64, f64) {
    let split = |x: f64| {
        let c = 134_217_729.0 * x;
        let hi = c - (c - x);
        (hi, x - hi)
    };
    let p = a * b;
    let ((ah, al), (bh, bl)) = (split(a), split(b));
    (p, ((ah * bh - p) + ah * bl + al * bh) + al * bl)
}

/// atan(y) − y to well below an ulp: −y³/3 in double-double arithmetic plus the rest of the
/// series (y⁵/5 − …, at most 0.3 % of it for \|y\| ≤ 1/16, so its rounding is negligible).
fn reference_atan_remainder(y: f64) -> f64 {
    let (t, t_lo) = two_prod(y, y);
    let (c, c_lo) = two_prod(t, y);
    let c_lo = c_lo + t_lo * y; // y³ = c + c_lo
    let q = c / 3.0;
    let (p, e) = two_prod(q, 3.0);
    let q_lo = ((c - p) - e + c_lo) / 3.0; // y³/3 = q + q_lo
    let tt = t * t;
    let mut rest = 0.0;
    for k in (2..=12).rev() {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        rest = rest * t + sign / (2 * k + 1) as f64;
    }
    -q + (-q_lo + y * tt * rest)
}

fn check_atan_remainder(y: f64) -> Result<(), TestCaseError> {
    let (f, r) = (atan_remainder(y), reference_atan_remainder(y));
    if y.abs() < ATAN_IDENTITY_LIMIT {
        // exactly 0, and below half an ulp of y
        prop_assert!(
            f == 0.0 && r.abs() <= 0.5 * f64::EPSILON * y.abs(),
            "{y:e}: {r:e}"
        );
    } else {
        prop_assert!(
            ulps(f, r) <= 4,
            "atan_remainder({y:e}) = {f:e}, reference {r:e}"
        );
    }
    Ok(())
}

fn check_sin_cos(x: f64) -> Result<(), TestCaseError> {
    let ((s, c), (ss, sc)) = (sin_cos(x), x.sin_cos());
    prop_assert!(ulps(s, ss) <= 1, "sin({x:e}) = {s:e}, std {ss:e}");
    prop_assert!(ulps(c, sc) <= 1, "cos({x:e}) = {c:e}, std {sc:e}");
    Ok(())
}

/// A magnitude spread over many decades: ±10^u, u uniform in [lo, hi].
fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..hi, any::<bool>()).prop_map(|(u, neg)| if neg { -(10f64.powf(u)) } else { 10f64.powf(u) })
}

/// Uniform on lo < \|x\| ≤ hi, either sign (no rejection, so any case count works).
fn outside(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (0.0..1.0f64, any::<bool>()).prop_map(move |(u, neg)| {
        // a in (lo, hi]: lo itself is the last point of the fast interval
        let a = hi - u * (hi - lo);
        let a = if a > lo { a } else { hi };
        if neg { -a } else { a }
    })
}

proptest! {
    #![proptest_config(hsv_testkit::config(hsv_testkit::cases(2000)))]

    #[test]
    fn prop_exp_within_2_ulp(x in -EXP_FAST_LIMIT..EXP_FAST_LIMIT) {
        check_exp(x)?;
    }

    #[test]
    fn prop_exp_within_2_ulp_where_the_atmosphere_is(x in -20.0..20.0f64) {
        check_exp(x)?;
    }

    #[test]
    fn prop_exp_within_2_ulp_on_its_short_path(x in -EXP_SMALL_LIMIT..EXP_SMALL_LIMIT) {
        check_exp(x)?;
    }

    #[test]
    fn prop_exp_within_2_ulp_near_zero(x in log_uniform(-17.0, 0.0)) {
        check_exp(x)?;
    }

    #[test]
    fn prop_sigmoid_within_4_ulp(z in -EXP_FAST_LIMIT..EXP_FAST_LIMIT) {
        check_sigmoid(z)?;
    }

    #[test]
    fn prop_sigmoid_within_4_ulp_where_the_elm_is(z in -40.0..40.0f64) {
        check_sigmoid(z)?;
    }

    #[test]
    fn prop_atan_within_1_ulp(y in -ATAN_FAST_LIMIT..ATAN_FAST_LIMIT) {
        check_atan(y)?;
    }

    #[test]
    fn prop_atan_within_1_ulp_at_small_arguments(y in log_uniform(-12.0, -1.21)) {
        check_atan(y)?;
    }

    #[test]
    fn prop_atan_remainder_within_4_ulp(y in -ATAN_FAST_LIMIT..ATAN_FAST_LIMIT) {
        check_atan_remainder(y)?;
    }

    #[test]
    fn prop_atan_remainder_within_4_ulp_at_small_arguments(y in log_uniform(-12.0, -1.21)) {
        check_atan_remainder(y)?;
    }

    #[test]
    fn prop_atan_is_std_beyond_its_interval(y in outside(ATAN_FAST_LIMIT, 1e6)) {
        prop_assert_eq!(atan(y).to_bits(), y.atan().to_bits());
    }

    #[test]
    fn prop_sin_cos_within_1_ulp(x in -SIN_COS_FAST_LIMIT..SIN_COS_FAST_LIMIT) {
        check_sin_cos(x)?;
    }

    #[test]
    fn prop_sin_cos_within_1_ulp_at_small_angles(x in log_uniform(-10.0, -0.31)) {
        check_sin_cos(x)?;
    }

    #[test]
    fn prop_sin_cos_is_std_beyond_its_interval(x in outside(SIN_COS_FAST_LIMIT, 100.0)) {
        prop_assert_eq!(sin_cos(x), x.sin_cos());
    }
}

proptest! {
    #![proptest_config(hsv_testkit::config(hsv_testkit::cases(500)))]

    /// The layer gives every neuron the bits of the scalar `sigmoid`, on the AVX2 path (where the
    /// processor has it) and on the baseline path alike, for every length (whole blocks of four,
    /// the overlapping last block, shorter than a block), so results do not depend on the machine.
    #[test]
    fn prop_sigmoid_layer_is_the_scalar_sigmoid_bit_for_bit(
        wb in proptest::collection::vec((-60.0..60.0f64, -3.0..3.0f64), 0..41),
        e in -2.0..2.0f64,
    ) {
        let (omega, bias): (Vec<f64>, Vec<f64>) = wb.into_iter().unzip();
        let mut fast = vec![f64::NAN; omega.len()];
        let mut base = vec![f64::NAN; omega.len()];
        sigmoid_into(&omega, &bias, e, &mut fast);
        sigmoid_into_baseline(&omega, &bias, e, &mut base);
        for i in 0..omega.len() {
            let scalar = sigmoid(omega[i] * e + bias[i]);
            prop_assert_eq!(fast[i].to_bits(), scalar.to_bits(), "neuron {} of {}", i, omega.len());
            prop_assert_eq!(base[i].to_bits(), scalar.to_bits(), "neuron {} of {}", i, omega.len());
        }
    }
}

proptest! {
    #![proptest_config(hsv_testkit::config(hsv_testkit::cases(500)))]

    /// The RBF layer likewise: every Gaussian the bits of the scalar `exp_clamped`, on both paths.
    #[test]
    fn prop_gaussian_layer_is_the_scalar_exp_bit_for_bit(
        centres in proptest::collection::vec(-3.0..3.0f64, 0..41),
        k in 0.01..1e4f64,
        e in -3.0..3.0f64,
    ) {
        let mut fast = vec![f64::NAN; centres.len()];
        let mut base = vec![f64::NAN; centres.len()];
        gaussian_into(&centres, k, e, &mut fast);
        gaussian_into_baseline(&centres, k, e, &mut base);
        for (i, c) in centres.iter().enumerate() {
            let d = e - c;
            let scalar = exp_clamped(-d * d * k);
            prop_assert_eq!(fast[i].to_bits(), scalar.to_bits(), "centre {} of {}", i, centres.len());
            prop_assert_eq!(base[i].to_bits(), scalar.to_bits(), "centre {} of {}", i, centres.len());
        }
    }
}

/// Dense sweep: `n` evenly spaced points of [lo, hi] through `check`.
fn sweep(lo: f64, hi: f64, n: usize, check: fn(f64) -> Result<(), TestCaseError>) {
    for i in 0..=n {
        let x = lo + (hi - lo) * (i as f64 / n as f64);
        if let Err(e) = check(x) {
            panic!("{e}");
        }
    }
}

#[test]
fn dense_sweeps_of_every_fast_interval() {
    sweep(-EXP_FAST_LIMIT, EXP_FAST_LIMIT, 400_000, check_exp);
    sweep(-1.0, 1.0, 400_000, check_exp);
    sweep(-EXP_SMALL_LIMIT, EXP_SMALL_LIMIT, 400_000, check_exp);
    sweep(-60.0, 60.0, 400_000, check_sigmoid);
    sweep(-ATAN_FAST_LIMIT, ATAN_FAST_LIMIT, 400_000, check_atan);
    sweep(
        -ATAN_FAST_LIMIT,
        ATAN_FAST_LIMIT,
        400_001,
        check_atan_remainder,
    );
    sweep(
        -SIN_COS_FAST_LIMIT,
        SIN_COS_FAST_LIMIT,
        400_000,
        check_sin_cos,
    );
}
