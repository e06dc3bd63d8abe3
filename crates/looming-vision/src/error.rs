//! Typed errors of the vision chain.
//!
//! Every fallible entry point returns [`VisionError`]. A frame without
//! texture is *not* an error: the pipeline reports it through
//! [`crate::Quality`] instead.

use core::fmt;

/// What went wrong in the vision chain.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum VisionError {
    /// Width or height is zero, or `width × height` overflows `usize`.
    InvalidDimensions {
        /// Requested width (pixels).
        width: usize,
        /// Requested height (pixels).
        height: usize,
    },
    /// The row stride is smaller than the width.
    InvalidStride {
        /// Image width (pixels).
        width: usize,
        /// Row stride (bytes).
        stride: usize,
    },
    /// The pixel buffer is shorter than `(height − 1) · stride + width`.
    BufferTooSmall {
        /// Bytes needed.
        needed: usize,
        /// Bytes given.
        len: usize,
    },
    /// A frame's size differs from the previous frame's (call
    /// [`crate::Pipeline::reset`] to start a new sequence).
    FrameSizeChanged {
        /// Size of the previous frames `(width, height)`.
        expected: (usize, usize),
        /// Size of this frame `(width, height)`.
        got: (usize, usize),
    },
    /// The frame timestamp is NaN or infinite.
    NonFiniteTime {
        /// The timestamp given (s).
        t_s: f64,
    },
    /// The frame timestamp does not increase strictly.
    NonIncreasingTime {
        /// Timestamp of the previous frame (s).
        previous_s: f64,
        /// Timestamp given (s).
        t_s: f64,
    },
    /// A setting is outside its valid range: constructors refuse it rather
    /// than silently rewriting it.
    InvalidConfig {
        /// The setting, as `struct.field` (e.g. `"LkConfig.window_size"`).
        parameter: &'static str,
        /// The value given (converted to `f64` for the message).
        value: f64,
        /// What is accepted (e.g. `"odd, 3..=63"`).
        expected: &'static str,
    },
    /// Rotation compensation was asked for but the pipeline has no
    /// [`crate::CameraModel`] (set `PipelineConfig::camera`).
    MissingCameraModel,
    /// The camera model does not describe this frame size: its principal
    /// point lies outside the frame.
    CameraModelMismatch {
        /// Frame size `(width, height)` (pixels).
        frame: (usize, usize),
        /// The model's principal point (pixels).
        principal_point_px: [f64; 2],
    },
}

impl fmt::Display for VisionError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidDimensions { width, height } => {
                write!(f, "invalid image dimensions {width}×{height}")
            }
            Self::InvalidStride { width, stride } => {
                write!(f, "row stride {stride} is smaller than the width {width}")
            }
            Self::BufferTooSmall { needed, len } => {
                write!(f, "pixel buffer has {len} bytes, {needed} needed")
            }
            Self::FrameSizeChanged { expected, got } => write!(
                f,
                "frame size changed from {}×{} to {}×{}",
                expected.0, expected.1, got.0, got.1
            ),
            Self::NonFiniteTime { t_s } => write!(f, "frame timestamp {t_s} is not finite"),
            Self::NonIncreasingTime { previous_s, t_s } => write!(
                f,
                "frame timestamp {t_s} s does not increase (previous {previous_s} s)"
            ),
            Self::InvalidConfig {
                parameter,
                value,
                expected,
            } => write!(
                f,
                "invalid setting {parameter} = {value} (expected {expected})"
            ),
            Self::MissingCameraModel => write!(
                f,
                "rotation compensation needs a camera model (focal length, principal point)"
            ),
            Self::CameraModelMismatch {
                frame,
                principal_point_px,
            } => write!(
                f,
                "camera principal point ({}, {}) px lies outside the {}×{} frame",
                principal_point_px[0], principal_point_px[1], frame.0, frame.1
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for VisionError {}

/// `Ok(())` when `valid`, else [`VisionError::InvalidConfig`] naming the
/// setting: the one way every config of the chain refuses a bad value.
pub(crate) fn require(
    valid: bool,
    parameter: &'static str,
    value: f64,
    expected: &'static str,
) -> Result<(), VisionError> {
    if valid {
        Ok(())
    } else {
        Err(VisionError::InvalidConfig {
            parameter,
            value,
            expected,
        })
    }
}
