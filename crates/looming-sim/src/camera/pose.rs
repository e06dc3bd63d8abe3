//! Where the camera is: horizontal position and height above the ground.

/// Camera position over the ground plane, looking straight down.
///
/// `height_m` is Z (> 0, metres above the plane); `x_m`, `y_m` move the
/// camera horizontally (metres), along the image's u (right) and v (down)
/// axes, to simulate drift.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraPose {
    /// Horizontal position along the image u axis, m.
    pub x_m: f64,
    /// Horizontal position along the image v axis, m.
    pub y_m: f64,
    /// Height Z above the ground plane, m (> 0).
    pub height_m: f64,
}

impl CameraPose {
    /// The camera at `height_m` over the origin, no drift.
    pub fn at_height(height_m: f64) -> Self {
        Self {
            x_m: 0.0,
            y_m: 0.0,
            height_m,
        }
    }

    /// Whether the pose can be rendered: finite, and above the ground.
    pub fn is_valid(&self) -> bool {
        self.x_m.is_finite()
            && self.y_m.is_finite()
            && self.height_m.is_finite()
            && self.height_m > 0.0
    }
}
