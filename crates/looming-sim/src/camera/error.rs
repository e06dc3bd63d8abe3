//! Typed errors of the camera model, textures and renderer.

use thiserror::Error;

/// Why a camera, texture or render request was refused.
///
/// Every check happens before any work is done, so a refused call leaves
/// the output buffer untouched.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RenderError {
    /// The camera has a zero width or height.
    #[error("camera size {width_px}×{height_px} pixels is empty")]
    EmptyCamera {
        /// Image width requested, pixels.
        width_px: usize,
        /// Image height requested, pixels.
        height_px: usize,
    },
    /// The camera has more pixels than
    /// [`crate::camera::MAX_CAMERA_PIXELS`].
    #[error(
        "camera size {width_px}×{height_px} pixels is more than the limit of {max_pixels} pixels per frame"
    )]
    TooManyPixels {
        /// Image width requested, pixels.
        width_px: usize,
        /// Image height requested, pixels.
        height_px: usize,
        /// The limit.
        max_pixels: usize,
    },
    /// The horizontal field of view is not in (0, π) radians (shown in
    /// degrees, the unit of every field-of-view setting).
    #[error(
        "horizontal field of view {}° is not between 0° and 180°",
        fov_rad.to_degrees()
    )]
    InvalidFieldOfView {
        /// The rejected field of view, radians.
        fov_rad: f64,
    },
    /// A texture was given no texels, or a buffer of the wrong length.
    #[error(
        "texture data has {actual} bytes, expected {width_px}×{height_px} = {expected} (and not 0)"
    )]
    TextureSize {
        /// Texture width, texels.
        width_px: usize,
        /// Texture height, texels.
        height_px: usize,
        /// `width_px · height_px`.
        expected: usize,
        /// Length of the buffer given.
        actual: usize,
    },
    /// A physical size (texture width in metres) is not finite and positive.
    #[error("{name} = {value} must be finite and > 0")]
    NotPositive {
        /// Parameter name, with its unit.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// A render option is out of range (negative noise, non-finite rate…).
    #[error("render option {name} = {value} is out of range")]
    InvalidOption {
        /// Option name.
        name: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The camera pose is not finite or the height is not above the ground.
    #[error(
        "camera pose (x {x_m} m, y {y_m} m, height {height_m} m, roll {roll_rad} rad, pitch {pitch_rad} rad, yaw {yaw_rad} rad) is not finite with height > 0"
    )]
    InvalidPose {
        /// Horizontal position x, m.
        x_m: f64,
        /// Horizontal position y, m.
        y_m: f64,
        /// Height above the ground plane, m.
        height_m: f64,
        /// Roll, rad.
        roll_rad: f64,
        /// Pitch, rad.
        pitch_rad: f64,
        /// Yaw, rad.
        yaw_rad: f64,
    },
    /// The time stamp of a frame is not finite.
    #[error("frame time {t_s} s is not finite")]
    InvalidTime {
        /// The rejected time, s.
        t_s: f64,
    },
    /// The output buffer does not have `width_px · height_px` bytes.
    #[error("output buffer has {actual} bytes, the camera needs {expected}")]
    BufferSize {
        /// `width_px · height_px` of the camera.
        expected: usize,
        /// Length of the buffer given.
        actual: usize,
    },
}
