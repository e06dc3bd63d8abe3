//! `looming_pipeline`: the per-frame vision chain behind an opaque handle.
//!
//! Each call to `looming_pipeline_process` takes one 8-bit gray frame
//! (`width × height` pixels, rows `stride` bytes apart, pixel `(x, y)` at
//! byte `y·stride + x`) and its time stamp `t_s` (s, strictly increasing),
//! tracks the previous frame's corners into it and writes a
//! `looming_measurement`: the raw divergence `D = Vz/Z` of the frame pair
//! (1/s, < 0 approaching; NaN when not measured), the corner and track
//! counts and a quality code saying why there is or is not a divergence.
//! The values are those of `looming_vision::Pipeline::process` with the
//! default settings, bit for bit (the CLI's `looming divergence` column).

use core::ptr;

use looming_vision::{GrayImage, Measurement, Pipeline, PipelineConfig, Quality, VisionError};

use crate::guard::{guarded, guarded_new};
use crate::status::{
    LOOMING_ERR_BAD_FRAME, LOOMING_ERR_INVALID_ARGUMENT, LOOMING_ERR_NON_INCREASING_TIME,
    LOOMING_ERR_NULL_POINTER, LOOMING_OK,
};

/// Quality: a divergence was measured.
pub const LOOMING_QUALITY_GOOD: i32 = 0;
/// Quality: first frame of a sequence, nothing to track from yet.
pub const LOOMING_QUALITY_FIRST_FRAME: i32 = 1;
/// Quality: the previous frame had too few corners (the adaptive threshold
/// can still go lower).
pub const LOOMING_QUALITY_TOO_FEW_CORNERS: i32 = 2;
/// Quality: too few corners even at the lowest threshold (blank or
/// textureless ground).
pub const LOOMING_QUALITY_TEXTURELESS: i32 = 3;
/// Quality: too few corners survived tracking and the forward–backward
/// check.
pub const LOOMING_QUALITY_TOO_FEW_TRACKS: i32 = 4;
/// Quality: enough tracks, but no consistent divergence estimate.
pub const LOOMING_QUALITY_ESTIMATE_FAILED: i32 = 5;
/// Quality: this frame or the previous one has too few gray levels
/// (1-bit dithered or binary): its flow does not follow the ground.
pub const LOOMING_QUALITY_TOO_FEW_GRAY_LEVELS: i32 = 6;

/// Opaque handle on a vision pipeline (default settings). Create with
/// `looming_pipeline_new`, release with `looming_pipeline_free`.
#[derive(Debug)]
pub struct LoomingPipeline {
    pipeline: Pipeline,
    poisoned: bool,
}

/// What `looming_pipeline_process` measured on one frame.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct LoomingMeasurement {
    /// Time of this frame (s).
    pub t_s: f64,
    /// Time since the previous frame (s); 0 on the first frame.
    pub dt_s: f64,
    /// Raw divergence of this frame pair `D = Vz/Z` (1/s, < 0
    /// approaching); NaN when not measured (see `quality`).
    pub divergence_per_s: f64,
    /// Corners detected in the previous frame (the ones tracked).
    pub corners: u32,
    /// Of those, how many survived tracking and the forward–backward check.
    pub tracked: u32,
    /// One of the `LOOMING_QUALITY_*` codes.
    pub quality: i32,
}

impl Default for LoomingMeasurement {
    /// NaN times and divergence, no corners, quality "first frame".
    fn default() -> Self {
        Self {
            t_s: f64::NAN,
            dt_s: f64::NAN,
            divergence_per_s: f64::NAN,
            corners: 0,
            tracked: 0,
            quality: LOOMING_QUALITY_FIRST_FRAME,
        }
    }
}

impl From<Measurement> for LoomingMeasurement {
    fn from(m: Measurement) -> Self {
        Self {
            t_s: m.t_s,
            dt_s: m.dt_s,
            divergence_per_s: m.divergence_per_s.unwrap_or(f64::NAN),
            corners: saturating_u32(m.corners),
            tracked: saturating_u32(m.tracked),
            quality: quality_code(m.quality),
        }
    }
}

fn saturating_u32(count: usize) -> u32 {
    u32::try_from(count).unwrap_or(u32::MAX)
}

/// The `LOOMING_QUALITY_*` code of `quality`.
fn quality_code(quality: Quality) -> i32 {
    match quality {
        Quality::Good => LOOMING_QUALITY_GOOD,
        Quality::FirstFrame => LOOMING_QUALITY_FIRST_FRAME,
        Quality::TooFewCorners => LOOMING_QUALITY_TOO_FEW_CORNERS,
        Quality::Textureless => LOOMING_QUALITY_TEXTURELESS,
        Quality::TooFewTracks => LOOMING_QUALITY_TOO_FEW_TRACKS,
        Quality::EstimateFailed => LOOMING_QUALITY_ESTIMATE_FAILED,
        Quality::TooFewGrayLevels => LOOMING_QUALITY_TOO_FEW_GRAY_LEVELS,
    }
}

/// The status code of a refused frame.
fn vision_status(error: VisionError) -> i32 {
    match error {
        VisionError::InvalidDimensions { .. }
        | VisionError::InvalidStride { .. }
        | VisionError::BufferTooSmall { .. }
        | VisionError::FrameSizeChanged { .. }
        | VisionError::CameraModelMismatch { .. } => LOOMING_ERR_BAD_FRAME,
        VisionError::NonFiniteTime { .. }
        | VisionError::InvalidConfig { .. }
        | VisionError::MissingCameraModel => LOOMING_ERR_INVALID_ARGUMENT,
        VisionError::NonIncreasingTime { .. } => LOOMING_ERR_NON_INCREASING_TIME,
    }
}

/// Bytes a `width × height` frame with rows `stride` apart spans:
/// `(height − 1)·stride + width`, or `None` for a zero size, a stride below
/// the width, or a span that does not fit a Rust slice (`isize::MAX`).
fn frame_span(width: usize, height: usize, stride: usize) -> Option<usize> {
    if width == 0 || height == 0 || stride < width {
        return None;
    }
    (height - 1)
        .checked_mul(stride)?
        .checked_add(width)
        .filter(|&span| isize::try_from(span).is_ok())
}

/// A new pipeline with the default settings (FAST with an adaptive
/// threshold, 11×11 three-level Lucas–Kanade, robust median divergence).
/// Buffers are allocated on the first frames. Returns NULL on failure.
/// Release it with `looming_pipeline_free`.
#[unsafe(no_mangle)]
pub extern "C" fn looming_pipeline_new() -> *mut LoomingPipeline {
    guarded_new(|| {
        Some(Box::new(LoomingPipeline {
            pipeline: Pipeline::new(PipelineConfig::default()).ok()?,
            poisoned: false,
        }))
    })
    .map_or(ptr::null_mut(), Box::into_raw)
}

/// Releases a pipeline. NULL is allowed (nothing happens).
///
/// # Safety
///
/// `pipeline` is NULL or a handle from `looming_pipeline_new` not yet
/// freed; it must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_pipeline_free(pipeline: *mut LoomingPipeline) {
    if pipeline.is_null() {
        return;
    }
    // SAFETY: the caller passes a pointer from `Box::into_raw` in
    // `looming_pipeline_new` that has not been freed, so it is a live,
    // uniquely owned box.
    let owned = unsafe { Box::from_raw(pipeline) };
    // Dropping frees only memory; a panic in a destructor is not
    // expected, but it must not unwind into C either.
    let _ = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || drop(owned)));
}

/// Forgets the sequence (time, frame size, previous frame) but keeps the
/// buffers: the next frame is a first frame, of any size.
///
/// Returns `LOOMING_OK`, `LOOMING_ERR_NULL_POINTER` or
/// `LOOMING_ERR_PANIC`.
///
/// # Safety
///
/// `pipeline` is NULL or a live handle from `looming_pipeline_new`, not
/// used concurrently from another thread.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_pipeline_reset(pipeline: *mut LoomingPipeline) -> i32 {
    // SAFETY: the caller passes NULL or a live, unaliased handle.
    let Some(handle) = (unsafe { pipeline.as_mut() }) else {
        return LOOMING_ERR_NULL_POINTER;
    };
    guarded(&mut handle.poisoned, || {
        handle.pipeline.reset();
        LOOMING_OK
    })
}

/// Processes one frame taken at `t_s` (s) and writes what it measured to
/// `*out`.
///
/// `pixels` points at `height` rows of `width` 8-bit gray pixels, row `y`
/// starting at byte `y·stride` (`stride ≥ width`; only
/// `(height − 1)·stride + width` bytes are read). `t_s` must increase strictly from call to call
/// and the frame size must stay the same (else an error, and the pipeline
/// is unchanged). A frame without texture is not an error: `*out` then has
/// a NaN divergence and a quality code saying why.
///
/// Returns `LOOMING_OK`; `LOOMING_ERR_NULL_POINTER` (`pipeline`,
/// `pixels` or `out` NULL); `LOOMING_ERR_BAD_FRAME` (zero size, stride
/// below width, size changed); `LOOMING_ERR_INVALID_ARGUMENT` (`t_s` NaN
/// or infinite); `LOOMING_ERR_NON_INCREASING_TIME`;
/// `LOOMING_ERR_PANIC`. `*out` is written only on success.
///
/// # Safety
///
/// `pipeline` is NULL or a live handle, not used concurrently; `pixels` is
/// NULL or readable for `(height − 1)·stride + width` bytes, not written
/// during the call; `out` is NULL or valid for writing one
/// `looming_measurement`, and does not overlap the pixels.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_pipeline_process(
    pipeline: *mut LoomingPipeline,
    pixels: *const u8,
    width: u32,
    height: u32,
    stride: usize,
    t_s: f64,
    out: *mut LoomingMeasurement,
) -> i32 {
    // SAFETY: the caller passes NULL or a live, unaliased handle.
    let Some(handle) = (unsafe { pipeline.as_mut() }) else {
        return LOOMING_ERR_NULL_POINTER;
    };
    if pixels.is_null() || out.is_null() {
        return LOOMING_ERR_NULL_POINTER;
    }
    let (Ok(width), Ok(height)) = (usize::try_from(width), usize::try_from(height)) else {
        return LOOMING_ERR_BAD_FRAME;
    };
    let Some(span) = frame_span(width, height, stride) else {
        return LOOMING_ERR_BAD_FRAME;
    };
    // SAFETY: `pixels` is non-null and the caller guarantees it is
    // readable for `(height − 1)·stride + width = span` bytes, which fit
    // `isize` (checked by `frame_span`); the bytes are not written while
    // the slice lives (it lives only for this call).
    let data = unsafe { core::slice::from_raw_parts(pixels, span) };
    guarded(&mut handle.poisoned, || {
        let result = GrayImage::new(data, width, height, stride)
            .and_then(|frame| handle.pipeline.process(frame, t_s));
        match result {
            Ok(measurement) => {
                // SAFETY: `out` is non-null and the caller guarantees it
                // is valid for writing one `LoomingMeasurement`.
                unsafe { out.write(LoomingMeasurement::from(measurement)) };
                LOOMING_OK
            }
            Err(error) => vision_status(error),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_span_checks_every_bound() {
        assert_eq!(frame_span(4, 3, 5), Some(14));
        assert_eq!(frame_span(4, 1, 4), Some(4));
        assert_eq!(frame_span(0, 3, 5), None);
        assert_eq!(frame_span(4, 0, 5), None);
        assert_eq!(frame_span(5, 3, 4), None);
        assert_eq!(frame_span(1, usize::MAX, usize::MAX), None);
        assert_eq!(frame_span(1, 2, usize::MAX / 2 + 1), None); // > isize::MAX
    }

    #[test]
    fn quality_codes_are_distinct() {
        let all = [
            Quality::Good,
            Quality::FirstFrame,
            Quality::TooFewCorners,
            Quality::Textureless,
            Quality::TooFewTracks,
            Quality::EstimateFailed,
            Quality::TooFewGrayLevels,
        ];
        let codes: Vec<i32> = all.iter().map(|&q| quality_code(q)).collect();
        for (i, a) in codes.iter().enumerate() {
            assert!(!codes[i + 1..].contains(a), "{codes:?}");
        }
    }
}
