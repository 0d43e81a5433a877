//! The per-step updates allocate nothing (design.md: the control step is allocation-free).

#[global_allocator]
static GLOBAL: hsv_testkit::CountingAlloc = hsv_testkit::CountingAlloc;

use hsv_testkit::{allocations, assert_counter_works};

use hsv_core::{BoxedChannelObserver, Channel, ChannelSignals, NoObserver};
use hsv_elm::{ElmObserver, ElmParams};
use hsv_observers::{Eso, EsoParams, RbfObserver, RbfParams};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn observer_updates_are_allocation_free() {
    let c = Channel::Alpha;
    let rng = &mut ChaCha8Rng::seed_from_u64(3);
    let elm = ElmParams::per_channel_defaults(c).check().unwrap();
    let observers: [(&str, BoxedChannelObserver); 4] = [
        ("none", Box::new(NoObserver)),
        ("elm", Box::new(ElmObserver::new(&elm, rng))),
        (
            "rbf",
            Box::new(RbfObserver::try_new(&RbfParams::per_channel_defaults(c)).unwrap()),
        ),
        (
            "eso",
            Box::new(Eso::new(&EsoParams::per_channel_defaults(c)).unwrap()),
        ),
    ];
    for (kind, mut o) in observers {
        let mut sum = 0.0;
        let n = allocations(|| {
            for k in 0..1000 {
                let x = 0.01 * (k as f64 * 0.01).sin();
                let sig = ChannelSignals {
                    e: x,
                    s: x,
                    z: 0.02 + x,
                    model_rate: 0.1,
                };
                sum += o.update(1e-3, &sig);
            }
            o.reset();
        });
        assert_eq!(n, 0, "{kind:?}");
        assert!(sum.is_finite());
    }
    assert_counter_works();
}
