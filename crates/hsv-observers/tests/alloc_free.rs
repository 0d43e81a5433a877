//! The per-step updates allocate nothing (design.md: the control step is allocation-free).

// A counting global allocator (test-only, hence the one `unsafe` in the workspace's tests): counts
// this thread's allocations so a test can assert that a code path allocates nothing.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards every call to `System` unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made on this thread while running `f`.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCS.with(|c| c.get());
    f();
    ALLOCS.with(|c| c.get()) - before
}

use hsv_core::{Channel, ChannelSignals};
use hsv_observers::{ObserverKind, ObserverParams};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn observer_updates_are_allocation_free() {
    for kind in ObserverKind::ALL {
        let params = ObserverParams::per_channel_defaults(kind, Channel::Alpha);
        let mut o = params.build(&mut ChaCha8Rng::seed_from_u64(3)).unwrap();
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
    assert!(allocations(|| drop(std::hint::black_box(vec![1.0_f64; 4]))) >= 1);
}
