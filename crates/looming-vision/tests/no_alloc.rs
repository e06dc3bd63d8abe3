//! Once warm, `Pipeline::process` does not touch the heap.
//!
//! A counting global allocator records allocations made on the test's own
//! thread while counting is switched on.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition
#![allow(clippy::unwrap_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use looming_vision::synthetic::{Texture, render};
use looming_vision::{
    DivergenceMethod, PairSampling, PairsConfig, Pipeline, PipelineConfig, RobustConfig,
};

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

struct CountingAllocator;

// SAFETY: forwards every call to the system allocator unchanged; the
// thread-local cells are const-initialised and never allocate.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

fn note() {
    let _ = COUNTING.try_with(|counting| {
        if counting.get() {
            let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        }
    });
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations_while<F: FnOnce()>(f: F) -> usize {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|n| n.get())
}

#[test]
fn process_does_not_allocate_once_warm() {
    let texture = Texture::new(7);
    // An approach with drift, then a blank stretch, then texture again.
    let frames: Vec<_> = (0..40)
        .map(|k| {
            let z = 5.0 - 0.03 * f64::from(k);
            let mut frame = render(&texture, 320, 240, 5.0 / z, [0.4 * f64::from(k), 0.0]);
            if (20..24).contains(&k) {
                frame.as_mut_slice().fill(90);
            }
            frame
        })
        .collect();
    let methods = [
        DivergenceMethod::default(),
        DivergenceMethod::PairsMean(PairsConfig {
            sampling: PairSampling::Random { pairs: 100 },
            ..PairsConfig::default()
        }),
        DivergenceMethod::PairsMean(PairsConfig::default()),
        DivergenceMethod::Robust(RobustConfig::default()),
    ];
    for method in methods {
        let mut pipeline = Pipeline::new(PipelineConfig {
            divergence: method,
            ..PipelineConfig::default()
        })
        .unwrap();
        let mut good = 0;
        for (k, frame) in frames.iter().enumerate().take(5) {
            pipeline.process(frame.view(), k as f64 / 30.0).unwrap();
        }
        let count = allocations_while(|| {
            for (k, frame) in frames.iter().enumerate().skip(5) {
                let m = pipeline.process(frame.view(), k as f64 / 30.0).unwrap();
                if m.divergence_per_s.is_some() {
                    good += 1;
                }
            }
        });
        assert_eq!(count, 0, "{method:?} allocated {count} times");
        assert!(good >= 25, "{method:?}: only {good} measurements");
    }
}
