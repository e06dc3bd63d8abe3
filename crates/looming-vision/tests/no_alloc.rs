//! Once warm, `Pipeline::process` and `Pipeline::process_rotated` do not
//! touch the heap.
//!
//! A counting global allocator records allocations made on the test's own
//! thread while counting is switched on.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition
#![allow(clippy::unwrap_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use looming_vision::synthetic::{Texture, render};
use looming_vision::{
    CameraModel, DivergenceMethod, FrameRotation, PairSampling, PairsConfig, Pipeline,
    PipelineConfig, RobustConfig, Rotation3,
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

/// An approach with drift, then a blank stretch, then texture again.
fn approach_with_a_blank_stretch(texture: &Texture) -> Vec<looming_vision::GrayBuffer> {
    (0..40)
        .map(|k| {
            let z = 5.0 - 0.03 * f64::from(k);
            let mut frame = render(texture, 320, 240, 5.0 / z, [0.4 * f64::from(k), 0.0]);
            if (20..24).contains(&k) {
                frame.as_mut_slice().fill(90);
            }
            frame
        })
        .collect()
}

#[test]
fn process_does_not_allocate_once_warm() {
    let frames = approach_with_a_blank_stretch(&Texture::new(7));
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

#[test]
fn process_rotated_does_not_allocate_once_warm() {
    let frames = approach_with_a_blank_stretch(&Texture::new(7));
    let camera = CameraModel {
        distortion: [-0.05, 0.01],
        ..CameraModel::from_hfov(320, 240, 1.0).unwrap()
    };
    let mut pipeline = Pipeline::new(PipelineConfig {
        camera: Some(camera),
        ..PipelineConfig::default()
    })
    .unwrap();
    let rotation = |k: usize| {
        let t = k as f64 / 30.0;
        FrameRotation {
            attitude: Some(Rotation3::from_roll_pitch(0.02 * t.sin(), -0.01 * t)),
            since_previous: Some(Rotation3::from_rotation_vector([1e-3, -2e-3, 5e-4])),
        }
    };
    for (k, frame) in frames.iter().enumerate().take(5) {
        pipeline
            .process_rotated(frame.view(), k as f64 / 30.0, &rotation(k))
            .unwrap();
    }
    let mut good = 0;
    let count = allocations_while(|| {
        for (k, frame) in frames.iter().enumerate().skip(5) {
            let m = pipeline
                .process_rotated(frame.view(), k as f64 / 30.0, &rotation(k))
                .unwrap();
            if m.divergence_per_s.is_some() {
                good += 1;
            }
        }
    });
    assert_eq!(count, 0, "process_rotated allocated {count} times");
    assert!(good >= 25, "only {good} measurements");
}
