//! Where the camera is and how it is turned: horizontal position, height
//! above the ground, and attitude.
//!
//! World frame: level, x and y horizontal (along the image's right and
//! bottom when the camera is level), z down; the ground is the plane
//! `height_m` below the camera. The attitude's rotation `R = Rz(yaw) ·
//! Ry(pitch) · Rx(roll)` takes camera axes (x to the image's right, y to
//! its bottom, z along the optical axis) into this frame; see
//! [`crate::attitude`]. A level pose (all angles zero) looks straight down.
//!
//! ```text
//!            camera at (x_m, y_m), optical axis R·(0, 0, 1)
//!               ●──────▶ x (world, horizontal)
//!              ╱│╲
//!             ╱ │ ╲      height_m
//!            ╱  ▼  ╲
//!   ════════╱═══z═══╲═════════ ground plane (textured, tiled)
//! ```

use crate::attitude::{Attitude, Matrix3};

/// Camera position and attitude over the ground plane.
///
/// `height_m` is Z (> 0, metres above the plane); `x_m`, `y_m` move the
/// camera horizontally (metres) along the world's x and y axes (the image's
/// u and v axes when level), to simulate drift.
///
/// # Examples
///
/// ```
/// use looming_sim::attitude::Attitude;
/// use looming_sim::camera::CameraPose;
///
/// let level = CameraPose::at_height(2.0);
/// assert!(level.attitude.is_level());
/// let tilted = CameraPose {
///     attitude: Attitude { roll_rad: 0.05, pitch_rad: -0.03, yaw_rad: 0.0 },
///     ..level
/// };
/// assert!(tilted.is_valid());
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Horizontal position along the world x axis, m.
    pub x_m: f64,
    /// Horizontal position along the world y axis, m.
    pub y_m: f64,
    /// Height Z above the ground plane, m (> 0).
    pub height_m: f64,
    /// Roll, pitch and yaw of the camera.
    pub attitude: Attitude,
}

impl CameraPose {
    /// The level camera at `height_m` over the origin, no drift.
    pub fn at_height(height_m: f64) -> Self {
        Self {
            x_m: 0.0,
            y_m: 0.0,
            height_m,
            attitude: Attitude::LEVEL,
        }
    }

    /// Whether the pose can be rendered: finite, and above the ground.
    pub fn is_valid(&self) -> bool {
        self.x_m.is_finite()
            && self.y_m.is_finite()
            && self.height_m.is_finite()
            && self.height_m > 0.0
            && self.attitude.is_finite()
    }

    /// Camera axes into the world frame: `R = Rz(yaw) · Ry(pitch) · Rx(roll)`.
    pub fn camera_to_world(&self) -> Matrix3 {
        self.attitude.camera_to_world()
    }
}
