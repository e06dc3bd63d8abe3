//! The exported C functions: the pipeline on a generated frame pair, and
//! the arena's figures.
//!
//! The frames are [`looming_vision::synthetic::render`]s of one procedural
//! texture at scales 1 and 1.01, 1/30 s apart: the camera approaches, the
//! ground looks 1 % larger, and the true divergence is
//! `(1 − 1.01)·30 = −0.3` 1/s (< 0 approaching).

use core::sync::atomic::{AtomicBool, Ordering};

use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};
use looming_vision::synthetic::{Texture, render};
use looming_vision::{Pipeline, PipelineConfig};

use crate::ARENA;

/// Success.
pub const LOOMING_NOSTD_OK: i32 = 0;
/// Another call is running (the demo is not re-entrant).
pub const LOOMING_NOSTD_BUSY: i32 = -1;
/// The arena is too small for this frame size.
pub const LOOMING_NOSTD_OUT_OF_MEMORY: i32 = -2;
/// The pipeline refused its settings or a frame (zero size).
pub const LOOMING_NOSTD_VISION_FAILED: i32 = -3;
/// The frame pair gave no divergence (too few corners or tracks).
pub const LOOMING_NOSTD_NOT_MEASURED: i32 = -4;
/// The EKF refused its step.
pub const LOOMING_NOSTD_EKF_FAILED: i32 = -5;

/// Per-frame scale change of the generated pair (`Z_prev / Z_curr`).
const SCALE_STEP: f64 = 1.01;
/// Time between the two frames (s).
const FRAME_INTERVAL_S: f64 = 1.0 / 30.0;
/// Seed of the procedural texture.
const TEXTURE_SEED: u64 = 7;

/// Set while a demo runs: every allocation of the arena belongs to it.
static BUSY: AtomicBool = AtomicBool::new(false);

/// Runs the default vision pipeline on a generated `width × height` frame
/// pair and writes the measured divergence (1/s) to `*divergence_per_s`
/// and the paper's EKF velocity after one update with it (started at 2 m,
/// 0 m/s: about `D·Z = −0.6` m/s) to `*velocity_mps`. The arena is reset at the start (every block of
/// the previous call was freed when it returned), so
/// [`looming_nostd_heap_high_water`] afterwards tells the heap this call
/// needed.
///
/// Returns one of the `LOOMING_NOSTD_*` codes; the outputs are written only
/// on success.
///
/// # Safety
///
/// `divergence_per_s` and `velocity_mps` are NULL or valid for writing one
/// `double` each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_nostd_demo(
    width: u32,
    height: u32,
    divergence_per_s: *mut f64,
    velocity_mps: *mut f64,
) -> i32 {
    if BUSY.swap(true, Ordering::Acquire) {
        return LOOMING_NOSTD_BUSY;
    }
    // SAFETY: `BUSY` was false, so no other demo runs, and only demos
    // allocate from the arena; every block of the last demo was freed
    // before it cleared `BUSY`.
    unsafe { ARENA.reset() };
    let result = run(width as usize, height as usize);
    BUSY.store(false, Ordering::Release);
    match result {
        Ok((divergence, velocity)) => {
            // SAFETY: the caller passes NULL or pointers valid for writing
            // one `f64` each.
            unsafe {
                if let Some(out) = divergence_per_s.as_mut() {
                    *out = divergence;
                }
                if let Some(out) = velocity_mps.as_mut() {
                    *out = velocity;
                }
            }
            LOOMING_NOSTD_OK
        }
        Err(status) => status,
    }
}

/// The demo proper: `(divergence, EKF velocity)` or a status code.
fn run(width: usize, height: usize) -> Result<(f64, f64), i32> {
    // The frames alone need 2·width·height bytes: refuse a size the arena
    // cannot hold instead of failing an allocation (which would abort).
    let frame_bytes = width
        .checked_mul(height)
        .ok_or(LOOMING_NOSTD_OUT_OF_MEMORY)?;
    if frame_bytes.saturating_mul(6) > ARENA.capacity() {
        return Err(LOOMING_NOSTD_OUT_OF_MEMORY);
    }
    if frame_bytes == 0 {
        return Err(LOOMING_NOSTD_VISION_FAILED);
    }
    let texture = Texture::new(TEXTURE_SEED);
    let first = render(&texture, width, height, 1.0, [0.0, 0.0]);
    let second = render(&texture, width, height, SCALE_STEP, [0.0, 0.0]);
    let mut pipeline =
        Pipeline::new(PipelineConfig::default()).map_err(|_| LOOMING_NOSTD_VISION_FAILED)?;
    pipeline
        .process(first.view(), 0.0)
        .map_err(|_| LOOMING_NOSTD_VISION_FAILED)?;
    let measurement = pipeline
        .process(second.view(), FRAME_INTERVAL_S)
        .map_err(|_| LOOMING_NOSTD_VISION_FAILED)?;
    let divergence = measurement
        .divergence_per_s
        .ok_or(LOOMING_NOSTD_NOT_MEASURED)?;
    let initial = StateAndCovariance {
        height_m: 2.0,
        velocity_mps: 0.0,
        covariance: Covariance2::diagonal(4.0, 1.0),
    };
    let mut ekf =
        DivergenceEkf::new(EkfConfig::default(), initial).map_err(|_| LOOMING_NOSTD_EKF_FAILED)?;
    let step = ekf
        .step(FRAME_INTERVAL_S, 0.0, Some(divergence))
        .map_err(|_| LOOMING_NOSTD_EKF_FAILED)?;
    Ok((divergence, step.state.velocity_mps))
}

/// The arena's high-water mark (bytes): the most heap in use at any time
/// during the last [`looming_nostd_demo`] (an upper bound of its live
/// memory: padding and freed inner blocks count).
#[unsafe(no_mangle)]
pub extern "C" fn looming_nostd_heap_high_water() -> usize {
    ARENA.high_water()
}

/// The arena's capacity (bytes).
#[unsafe(no_mangle)]
pub extern "C" fn looming_nostd_arena_capacity() -> usize {
    ARENA.capacity()
}
