//! The exported C functions: the pipeline on a generated frame pair, and
//! the arena's figures.
//!
//! The frames are [`looming_vision::synthetic::render`]s of one procedural
//! texture at scales 1 and 1.01, 1/30 s apart: the camera approaches, the
//! ground looks 1 % larger, and the true divergence is
//! `(1 − 1.01)·30 = −0.3` 1/s (< 0 approaching).
//!
//! [`looming_nostd_demo`] does it all in one call. For measuring one
//! pipeline frame alone, it is split in two: [`looming_nostd_prepare`]
//! renders the pair and runs the first frame, [`looming_nostd_second_frame`]
//! runs the second frame (the one that tracks and estimates) and one EKF
//! update. The state in between lives in a static slot guarded by a busy
//! flag: the calls are not re-entrant, and another call while one runs gets
//! [`LOOMING_NOSTD_BUSY`].

use core::cell::UnsafeCell;
use core::sync::atomic::{AtomicBool, Ordering};

use looming_core::control::PiGains;
use looming_core::estimation::{Estimator, EstimatorConfig};
use looming_core::flight::{Autopilot, LoopConfig};
use looming_core::landing::{Lander, LandingConfig, LandingStrategy, TouchdownConfig};
use looming_vision::synthetic::{Texture, render};
use looming_vision::{GrayBuffer, Pipeline, PipelineConfig};

use crate::ARENA;

/// Success.
pub const LOOMING_NOSTD_OK: i32 = 0;
/// Another call is running (the calls are not re-entrant).
pub const LOOMING_NOSTD_BUSY: i32 = -1;
/// The arena is too small for this frame size.
pub const LOOMING_NOSTD_OUT_OF_MEMORY: i32 = -2;
/// The pipeline refused its settings or a frame (zero size).
pub const LOOMING_NOSTD_VISION_FAILED: i32 = -3;
/// The frame pair gave no divergence (too few corners or tracks).
pub const LOOMING_NOSTD_NOT_MEASURED: i32 = -4;
/// The EKF refused its step.
pub const LOOMING_NOSTD_EKF_FAILED: i32 = -5;
/// `looming_nostd_second_frame` without a `looming_nostd_prepare` before.
pub const LOOMING_NOSTD_NOT_PREPARED: i32 = -6;

/// Per-frame scale change of the generated pair (`Z_prev / Z_curr`).
const SCALE_STEP: f64 = 1.01;
/// Time between the two frames (s).
const FRAME_INTERVAL_S: f64 = 1.0 / 30.0;
/// Seed of the procedural texture.
const TEXTURE_SEED: u64 = 7;

/// A pipeline that has seen the first frame, and the second frame.
struct Prepared {
    pipeline: Pipeline,
    second: GrayBuffer,
}

/// The state between [`looming_nostd_prepare`] and
/// [`looming_nostd_second_frame`]; reached only while [`BUSY`] is held.
struct Slot(UnsafeCell<Option<Prepared>>);

// SAFETY: the cell is only reached inside `exclusive`, which holds `BUSY`
// (an atomic swap), so at most one thread touches it at a time.
unsafe impl Sync for Slot {}

static SLOT: Slot = Slot(UnsafeCell::new(None));

/// Set while a call runs; only these calls allocate from the arena.
static BUSY: AtomicBool = AtomicBool::new(false);

/// Runs `body` with exclusive access to the slot, or returns
/// [`LOOMING_NOSTD_BUSY`].
fn exclusive(body: impl FnOnce(&mut Option<Prepared>) -> i32) -> i32 {
    if BUSY.swap(true, Ordering::Acquire) {
        return LOOMING_NOSTD_BUSY;
    }
    // SAFETY: `BUSY` was false and is now ours, so no other reference to
    // the slot exists until we clear it below.
    let status = body(unsafe { &mut *SLOT.0.get() });
    BUSY.store(false, Ordering::Release);
    status
}

/// Renders the `width × height` frame pair, creates the default pipeline
/// and runs it on the first frame. Any earlier prepared state is dropped
/// and the arena reset first, so [`looming_nostd_heap_high_water`] counts
/// from here.
///
/// Returns one of the `LOOMING_NOSTD_*` codes.
#[unsafe(no_mangle)]
pub extern "C" fn looming_nostd_prepare(width: u32, height: u32) -> i32 {
    exclusive(|slot| {
        *slot = None;
        // SAFETY: the slot was the only owner of arena memory outside a
        // call (every call frees what it allocated before returning), and
        // it was just emptied: no block of the arena is alive.
        unsafe { ARENA.reset() };
        match prepare(width as usize, height as usize) {
            Ok(prepared) => {
                *slot = Some(prepared);
                LOOMING_NOSTD_OK
            }
            Err(status) => status,
        }
    })
}

/// Runs the prepared pipeline on the second frame and one update of the
/// paper's EKF (started at 2 m, 0 m/s) with the divergence; writes the
/// divergence (1/s) to `*divergence_per_s` and the EKF velocity (m/s, about
/// `D·Z = −0.6`) to `*velocity_mps`. The prepared state is used up.
///
/// Returns one of the `LOOMING_NOSTD_*` codes; the outputs are written only
/// on success.
///
/// # Safety
///
/// `divergence_per_s` and `velocity_mps` are NULL or valid for writing one
/// `double` each.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_nostd_second_frame(
    divergence_per_s: *mut f64,
    velocity_mps: *mut f64,
) -> i32 {
    exclusive(|slot| {
        let Some(prepared) = slot.take() else {
            return LOOMING_NOSTD_NOT_PREPARED;
        };
        match second_frame(prepared) {
            Ok((divergence, velocity)) => {
                // SAFETY: the caller passes NULL or pointers valid for
                // writing one `f64` each.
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
    })
}

/// [`looming_nostd_prepare`] then [`looming_nostd_second_frame`]: the
/// pipeline on a generated `width × height` frame pair, in one call.
///
/// # Safety
///
/// As [`looming_nostd_second_frame`].
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_nostd_demo(
    width: u32,
    height: u32,
    divergence_per_s: *mut f64,
    velocity_mps: *mut f64,
) -> i32 {
    match looming_nostd_prepare(width, height) {
        // SAFETY: the caller's guarantee, passed on.
        LOOMING_NOSTD_OK => unsafe { looming_nostd_second_frame(divergence_per_s, velocity_mps) },
        status => status,
    }
}

/// The frames, the pipeline, and the first frame through it.
fn prepare(width: usize, height: usize) -> Result<Prepared, i32> {
    // Refuse a size the arena cannot hold (frames, scratch and pyramids
    // take several times `width·height`) instead of failing an allocation,
    // which would abort.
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
    Ok(Prepared { pipeline, second })
}

/// The second frame and one sample of the flight loop (low-pass, EKF
/// update, a constant-divergence landing's command): `(divergence, EKF
/// velocity)`.
fn second_frame(mut prepared: Prepared) -> Result<(f64, f64), i32> {
    let measurement = prepared
        .pipeline
        .process(prepared.second.view(), FRAME_INTERVAL_S)
        .map_err(|_| LOOMING_NOSTD_VISION_FAILED)?;
    let divergence = measurement
        .divergence_per_s
        .ok_or(LOOMING_NOSTD_NOT_MEASURED)?;
    let estimator = Estimator::new(&EstimatorConfig {
        height_m: 2.0,
        var_height: 4.0,
        var_velocity: 1.0,
        ..EstimatorConfig::default()
    })
    .map_err(|_| LOOMING_NOSTD_EKF_FAILED)?;
    let lander = Lander::new(LandingConfig {
        strategy: LandingStrategy::ConstantDivergence {
            setpoint_per_s: -0.3,
            gains: PiGains { kp: 1.5, ki: 0.2 },
        },
        touchdown: Some(TouchdownConfig::default()),
        accel_limit_mps2: 3.0,
        dither: None,
    });
    let loop_config = LoopConfig {
        low_pass_time_constant_s: 0.03,
        first_step_s: FRAME_INTERVAL_S,
    };
    let mut autopilot =
        Autopilot::new(estimator, lander, loop_config).map_err(|_| LOOMING_NOSTD_EKF_FAILED)?;
    let step = autopilot
        .on_sample(FRAME_INTERVAL_S, Some(divergence))
        .map_err(|_| LOOMING_NOSTD_EKF_FAILED)?;
    Ok((divergence, step.estimate.state.velocity_mps))
}

/// The arena's high-water mark (bytes): the most heap in use at any time
/// since the last [`looming_nostd_prepare`] (an upper bound of the live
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
