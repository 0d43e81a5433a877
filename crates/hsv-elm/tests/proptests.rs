//! Property tests of the ELM observer (64 cases by default; `PROPTEST_CASES` overrides, see `hsv-testkit`).

use hsv_core::{ChannelSignals, Observer};
use hsv_elm::{Adaptation, ElmObserver, ElmParams};
use proptest::prelude::*;

fn params() -> impl Strategy<Value = ElmParams> {
    (
        1usize..64,
        0.0..100.0_f64,
        1e-3..10.0_f64,
        0.0..5.0_f64,
        0.0..5.0_f64,
        -1.0..1.0_f64,
        0.0..10.0_f64,
        proptest::option::of(1.0..100.0_f64),
    )
        .prop_map(
            |(
                hidden,
                learning_rate,
                input_scale,
                weight_range,
                bias_range,
                beta0,
                leakage,
                beta_bound,
            )| {
                ElmParams {
                    hidden,
                    input_scale,
                    weight_range,
                    bias_range,
                    adaptation: Adaptation {
                        learning_rate,
                        initial_weight: beta_bound
                            .map_or(beta0, |b| beta0 * b / (hidden as f64).sqrt()),
                        leakage,
                        bound: beta_bound,
                    },
                }
            },
        )
}

proptest! {
    #![proptest_config(hsv_testkit::config(hsv_testkit::cases(64)))]

    /// Bounded e, s (|e| ≤ 1e3·e_ref, |s| ≤ 1e3) and dt ≤ 0.1 s over 2000 steps: every estimate and
    /// weight stays finite.
    #[test]
    fn prop_estimates_stay_finite(
        p in params(),
        seed in any::<u64>(),
        dt in 1e-4..0.1_f64,
        signals in proptest::collection::vec((-1e3..1e3_f64, -1e3..1e3_f64), 1..50),
    ) {
        let mut o = ElmObserver::from_seed(&p, seed).unwrap();
        for k in 0..2000 {
            let (e, s) = signals[k % signals.len()];
            let d = o.update(dt, &ChannelSignals { e: e * p.input_scale, s, ..Default::default() });
            prop_assert!(d.is_finite(), "step {k}: D̂ = {d}");
        }
        prop_assert!(o.weights().iter().all(|b| b.is_finite()));
        if let Some(b) = p.adaptation.bound {
            let norm = o.weights().iter().map(|w| w * w).sum::<f64>().sqrt();
            prop_assert!(norm <= b * (1.0 + 1e-12));
        }
    }
}
