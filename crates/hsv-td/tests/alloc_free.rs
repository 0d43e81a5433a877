//! The per-step update allocates nothing (design.md: the control step is allocation-free).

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

use hsv_td::DifferentiatorParams;

#[test]
fn differentiator_updates_are_allocation_free() {
    for params in [
        DifferentiatorParams::default(),
        DifferentiatorParams::FirstOrder { tau: 0.05 },
    ] {
        let mut d = params.build().unwrap();
        let mut sum = 0.0;
        let n = allocations(|| {
            for k in 0..1000 {
                sum += d.update(0.05, (k as f64 * 0.01).sin()); // 0.05 s: the TD sub-steps
            }
            d.reset(0.0);
            d.clear();
        });
        assert_eq!(n, 0, "{params:?}");
        assert!(sum.is_finite());
    }
    assert!(allocations(|| drop(std::hint::black_box(vec![1.0_f64; 4]))) >= 1);
}
