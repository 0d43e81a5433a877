//! The per-step update allocates nothing (design.md: the control step is allocation-free).

#[global_allocator]
static GLOBAL: hsv_testkit::CountingAlloc = hsv_testkit::CountingAlloc;

use hsv_testkit::{allocations, assert_counter_works};

use hsv_core::{ChannelSignals, Observer};
use hsv_elm::{Adaptation, ElmObserver, ElmParams};

#[test]
fn elm_update_is_allocation_free() {
    let defaults = ElmParams::default();
    let p = ElmParams {
        adaptation: Adaptation {
            leakage: 0.1,
            bound: Some(10.0),
            ..defaults.adaptation
        },
        ..defaults
    };
    let mut o = ElmObserver::from_seed(&p, 1).unwrap();
    let mut sum = 0.0;
    let n = allocations(|| {
        for k in 0..1000 {
            let x = (k as f64 * 0.01).sin();
            sum += o.update(
                1e-3,
                &ChannelSignals {
                    e: x,
                    s: x,
                    ..Default::default()
                },
            );
        }
        o.reset();
    });
    assert_eq!(n, 0);
    assert!(sum.is_finite());
    assert_counter_works();
}
