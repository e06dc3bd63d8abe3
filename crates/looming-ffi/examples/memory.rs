//! Working memory of the vision pipeline, measured with a counting
//! allocator: `cargo run --release -p looming-ffi --example memory`.
//!
//! For each frame size, the frames are rendered first (they are the
//! caller's, not the pipeline's), then a default `Pipeline` processes an
//! approach (constant divergence −0.3 1/s, 30 frames per second). After
//! `WARM_FRAMES` frames it is warm; over the next `MEASURED_FRAMES` it
//! reports the bytes the pipeline holds between frames, the peak of live
//! heap bytes during a frame above what was live before the pipeline
//! existed, and the number of allocations per warm frame (0 expected).
// The counting allocator implements `GlobalAlloc`, an unsafe trait.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use looming_vision::synthetic::{Texture, render};
use looming_vision::{GrayBuffer, Pipeline, PipelineConfig};

/// Frames before the pipeline counts as warm.
const WARM_FRAMES: usize = 10;
/// Warm frames measured.
const MEASURED_FRAMES: usize = 20;

/// The system allocator, counting live bytes, their peak and allocations.
struct Counting {
    live: AtomicUsize,
    peak: AtomicUsize,
    allocations: AtomicUsize,
}

impl Counting {
    fn added(&self, bytes: usize) {
        let live = self.live.fetch_add(bytes, Ordering::Relaxed) + bytes;
        self.peak.fetch_max(live, Ordering::Relaxed);
        self.allocations.fetch_add(1, Ordering::Relaxed);
    }

    fn removed(&self, bytes: usize) {
        self.live.fetch_sub(bytes, Ordering::Relaxed);
    }

    /// `(live bytes, allocations)` now, and the peak restarted from here.
    fn mark(&self) -> (usize, usize) {
        let live = self.live.load(Ordering::Relaxed);
        self.peak.store(live, Ordering::Relaxed);
        (live, self.allocations.load(Ordering::Relaxed))
    }
}

// SAFETY: every call is forwarded unchanged to `System`, which upholds
// `GlobalAlloc`'s contract; the counters only observe.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        // SAFETY: forwarded with the caller's layout.
        let block = unsafe { System.alloc(layout) };
        if !block.is_null() {
            self.added(layout.size());
        }
        block
    }

    unsafe fn dealloc(&self, block: *mut u8, layout: Layout) {
        // SAFETY: `block` came from `System.alloc` with `layout`.
        unsafe { System.dealloc(block, layout) };
        self.removed(layout.size());
    }

    unsafe fn realloc(&self, block: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        // SAFETY: forwarded with the caller's block, layout and size.
        let moved = unsafe { System.realloc(block, layout, new_size) };
        if !moved.is_null() {
            self.removed(layout.size());
            self.added(new_size);
        }
        moved
    }
}

#[global_allocator]
static HEAP: Counting = Counting {
    live: AtomicUsize::new(0),
    peak: AtomicUsize::new(0),
    allocations: AtomicUsize::new(0),
};

/// What one frame size needed.
struct Figures {
    held_bytes: usize,
    peak_bytes: usize,
    allocations_per_frame: f64,
}

fn measure(width: usize, height: usize) -> Result<Figures, Box<dyn std::error::Error>> {
    let texture = Texture::new(11);
    let frames: Vec<(f64, GrayBuffer)> = (0..WARM_FRAMES + MEASURED_FRAMES)
        .map(|k| {
            let t_s = k as f64 / 30.0;
            (
                t_s,
                render(&texture, width, height, (0.3 * t_s).exp(), [0.0, 0.0]),
            )
        })
        .collect();
    let (before, _) = HEAP.mark();
    let mut pipeline = Pipeline::new(PipelineConfig::default())?;
    let (warm, measured) = frames.split_at(WARM_FRAMES);
    for (t_s, frame) in warm {
        pipeline.process(frame.view(), *t_s)?;
    }
    let (held, allocations_before) = HEAP.mark();
    let mut good = 0;
    for (t_s, frame) in measured {
        if pipeline
            .process(frame.view(), *t_s)?
            .divergence_per_s
            .is_some()
        {
            good += 1;
        }
    }
    let peak = HEAP.peak.load(Ordering::Relaxed);
    let allocations = HEAP.allocations.load(Ordering::Relaxed) - allocations_before;
    if good != measured.len() {
        return Err(format!(
            "{width}×{height}: only {good} of {} frames measured",
            measured.len()
        )
        .into());
    }
    drop(pipeline);
    Ok(Figures {
        held_bytes: held - before,
        peak_bytes: peak - before,
        allocations_per_frame: allocations as f64 / measured.len() as f64,
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    println!("size,held_between_frames_bytes,peak_during_frame_bytes,allocations_per_warm_frame");
    for (width, height) in [(160, 120), (320, 240), (640, 480)] {
        let figures = measure(width, height)?;
        println!(
            "{width}x{height},{},{},{}",
            figures.held_bytes, figures.peak_bytes, figures.allocations_per_frame
        );
    }
    Ok(())
}
