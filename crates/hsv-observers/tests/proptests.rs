//! Property tests of the baseline observers (64 cases by default; `PROPTEST_CASES` overrides, see `hsv-testkit`).

use hsv_core::BoxedChannelObserver;
use hsv_core::{Channel, ChannelSignals, Observer};
use hsv_elm::Adaptation;
use hsv_elm::{ElmObserver, ElmParams};
use hsv_observers::{Eso, EsoParams, RbfObserver, RbfParams};

const ELM: usize = 0;
const RBF: usize = 1;

/// Observer `kind` (ELM, RBF, ESO) at the per-channel defaults, weights drawn from `seed`.
fn defaults(kind: usize, c: Channel, seed: u64) -> BoxedChannelObserver {
    let rng = &mut ChaCha8Rng::seed_from_u64(seed);
    match kind {
        ELM => Box::new(ElmObserver::new(
            &ElmParams::per_channel_defaults(c).check().unwrap(),
            rng,
        )),
        RBF => Box::new(RbfObserver::try_new(&RbfParams::per_channel_defaults(c)).unwrap()),
        _ => Box::new(Eso::new(&EsoParams::per_channel_defaults(c)).unwrap()),
    }
}
use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn rbf_params() -> impl Strategy<Value = RbfParams> {
    (
        1usize..40,
        1e-3..10.0_f64,
        1e-3..10.0_f64,
        0.0..100.0_f64,
        -1.0..1.0_f64,
        0.0..10.0_f64,
    )
        .prop_map(
            |(centres, e_range, width, learning_rate, w0, leakage)| RbfParams {
                centres,
                e_range,
                width,
                adaptation: Adaptation {
                    learning_rate,
                    initial_weight: w0,
                    leakage,
                    bound: None,
                },
            },
        )
}

fn signals() -> impl Strategy<Value = Vec<ChannelSignals>> {
    proptest::collection::vec(
        (-1e3..1e3_f64, -1e3..1e3_f64, -1e4..1e4_f64, -1e3..1e3_f64).prop_map(
            |(e, s, z, model_rate)| ChannelSignals {
                e,
                s,
                z,
                model_rate,
            },
        ),
        1..50,
    )
}

proptest! {
    #![proptest_config(hsv_testkit::config(hsv_testkit::cases(64)))]

    /// Bounded e, s over 2000 steps of up to 0.1 s: RBF estimates and weights stay finite.
    #[test]
    fn prop_rbf_estimates_stay_finite(p in rbf_params(), sig in signals(), dt in 1e-4..0.1_f64) {
        let mut o = RbfObserver::try_new(&p).unwrap();
        for k in 0..2000 {
            let d = o.update(dt, &sig[k % sig.len()]);
            prop_assert!(d.is_finite(), "step {k}: {d}");
        }
        prop_assert!(o.weights().iter().all(|w| w.is_finite()));
    }

    /// Bounded (even jumping) measurements and model rates, any bandwidth and step: finite.
    #[test]
    fn prop_eso_estimates_stay_finite(w in 1e-2..1e3_f64, sig in signals(), dt in 1e-4..0.1_f64) {
        let mut o = Eso::new(&EsoParams { bandwidth: w }).unwrap();
        for k in 0..2000 {
            let d = o.update(dt, &sig[k % sig.len()]);
            prop_assert!(d.is_finite(), "step {k}: {d}");
        }
    }

    /// Every observer's per-channel defaults (ELM, RBF, ESO).
    #[test]
    fn prop_default_observers_stay_finite(sig in signals(), seed in any::<u64>(), kind in 0usize..3, channel in 0usize..5) {
        let mut o = defaults(kind, Channel::ALL[channel], seed);
        for k in 0..500 {
            prop_assert!(o.update(1e-3, &sig[k % sig.len()]).is_finite());
        }
    }

    /// ELM and RBF weights depend only on the seed: two observers built from generators with the
    /// same seed give bit-identical estimates on the same inputs; the RBF network, which draws
    /// nothing, gives the same estimates for any two seeds. (That different seeds give different
    /// ELM weights is `hsv-elm`'s `weights_depend_only_on_the_seed`.)
    #[test]
    fn prop_weights_depend_only_on_the_seed(sig in signals(), seed in any::<u64>(), other in any::<u64>(), channel in 0usize..5) {
        let ch = Channel::ALL[channel];
        for kind in [ELM, RBF] {
            let mut a = defaults(kind, ch, seed);
            let mut b = defaults(kind, ch, seed);
            let mut c = defaults(kind, ch, other);
            for k in 0..200 {
                let x = &sig[k % sig.len()];
                let (da, db, dc) = (a.update(1e-3, x), b.update(1e-3, x), c.update(1e-3, x));
                prop_assert_eq!(da.to_bits(), db.to_bits(), "kind {} step {}", kind, k);
                if kind == RBF {
                    prop_assert_eq!(da.to_bits(), dc.to_bits(), "RBF depends on the seed at step {}", k);
                }
            }
        }
    }
}
