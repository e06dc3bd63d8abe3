//! Ideal pinhole camera looking straight down at a flat ground plane.
//!
//! Model: pixel (u, v) — u to the right, v down, the centre of pixel
//! `(i, j)` at `(u, v) = (i, j)` — sees the ground point
//!
//! ```text
//! (x, y) = (x_cam, y_cam) + Z · ((u − cx) / f, (v − cy) / f)
//! ```
//!
//! with `cx = (width − 1) / 2`, `cy = (height − 1) / 2` and the focal
//! length `f = (width / 2) / tan(fov / 2)` in pixels, from the horizontal
//! field of view. Z is the height in metres (> 0). The image of a ground
//! segment therefore scales exactly as `1 / Z`: from `Z_prev` to `Z_curr`,
//! pixel distances grow by `Z_prev / Z_curr` — the looming that flow
//! divergence `D = Vz / Z` measures. No lens distortion, square pixels.

use super::error::RenderError;
use super::pose::CameraPose;

/// Default image width: a small drone's bottom camera (e.g. the Parrot
/// AR.Drone 2's, whose frames the paper used, are downscaled to 320×240).
pub const DEFAULT_WIDTH_PX: usize = 320;
/// Default image height, pixels.
pub const DEFAULT_HEIGHT_PX: usize = 240;
/// Default horizontal field of view: 60°, in radians.
pub const DEFAULT_HORIZONTAL_FOV_RAD: f64 = core::f64::consts::FRAC_PI_3;

/// A downward pinhole camera: image size and horizontal field of view.
///
/// The default is 320×240 pixels with a 60° horizontal field of view
/// (focal length ≈ 277 px, about 45° vertically), like a small drone's
/// bottom camera.
///
/// # Examples
///
/// ```
/// use looming_sim::camera::{CameraPose, PinholeCamera};
///
/// let camera = PinholeCamera::default();
/// let pose = CameraPose::at_height(2.0);
/// let (x_m, y_m) = camera.pixel_to_ground(&pose, 0.0, 0.0);
/// let (u, v) = camera.ground_to_pixel(&pose, x_m, y_m);
/// assert!(u.abs() < 1e-9 && v.abs() < 1e-9);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinholeCamera {
    /// Image width, pixels (> 0).
    pub width_px: usize,
    /// Image height, pixels (> 0).
    pub height_px: usize,
    /// Horizontal field of view, radians, in (0, π).
    pub horizontal_fov_rad: f64,
}

impl Default for PinholeCamera {
    fn default() -> Self {
        Self {
            width_px: DEFAULT_WIDTH_PX,
            height_px: DEFAULT_HEIGHT_PX,
            horizontal_fov_rad: DEFAULT_HORIZONTAL_FOV_RAD,
        }
    }
}

impl PinholeCamera {
    /// A camera of `width_px × height_px` pixels and the given horizontal
    /// field of view (radians), checked.
    pub fn new(
        width_px: usize,
        height_px: usize,
        horizontal_fov_rad: f64,
    ) -> Result<Self, RenderError> {
        let camera = Self {
            width_px,
            height_px,
            horizontal_fov_rad,
        };
        camera.validate()?;
        Ok(camera)
    }

    /// Checks the size and field of view.
    pub fn validate(&self) -> Result<(), RenderError> {
        if self.width_px == 0 || self.height_px == 0 {
            return Err(RenderError::EmptyCamera {
                width_px: self.width_px,
                height_px: self.height_px,
            });
        }
        let fov = self.horizontal_fov_rad;
        if !(fov.is_finite() && fov > 0.0 && fov < core::f64::consts::PI) {
            return Err(RenderError::InvalidFieldOfView { fov_rad: fov });
        }
        Ok(())
    }

    /// Number of pixels, `width_px · height_px`: the output buffer length.
    pub fn pixel_count(&self) -> usize {
        self.width_px * self.height_px
    }

    /// Focal length in pixels, `(width / 2) / tan(fov / 2)`.
    pub fn focal_length_px(&self) -> f64 {
        (self.width_px as f64 / 2.0) / (self.horizontal_fov_rad / 2.0).tan()
    }

    /// Principal point `(cx, cy)` in pixels: the image centre, pixel
    /// centres at integer coordinates.
    pub fn principal_point_px(&self) -> (f64, f64) {
        (
            (self.width_px as f64 - 1.0) / 2.0,
            (self.height_px as f64 - 1.0) / 2.0,
        )
    }

    /// Vertical field of view, radians.
    pub fn vertical_fov_rad(&self) -> f64 {
        2.0 * ((self.height_px as f64 / 2.0) / self.focal_length_px()).atan()
    }

    /// Ground distance covered by one pixel at `height_m`: `Z / f`, metres.
    pub fn pixel_footprint_m(&self, height_m: f64) -> f64 {
        height_m / self.focal_length_px()
    }

    /// Ground point `(x, y)` in metres seen by pixel `(u, v)`.
    pub fn pixel_to_ground(&self, pose: &CameraPose, u_px: f64, v_px: f64) -> (f64, f64) {
        let f = self.focal_length_px();
        let (cx, cy) = self.principal_point_px();
        (
            pose.x_m + pose.height_m * (u_px - cx) / f,
            pose.y_m + pose.height_m * (v_px - cy) / f,
        )
    }

    /// Pixel `(u, v)` where the ground point `(x, y)` (metres) appears.
    pub fn ground_to_pixel(&self, pose: &CameraPose, x_m: f64, y_m: f64) -> (f64, f64) {
        let f = self.focal_length_px();
        let (cx, cy) = self.principal_point_px();
        (
            cx + f * (x_m - pose.x_m) / pose.height_m,
            cy + f * (y_m - pose.y_m) / pose.height_m,
        )
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn default_is_320_by_240_at_60_degrees() {
        let camera = PinholeCamera::default();
        assert_eq!((camera.width_px, camera.height_px), (320, 240));
        assert!((camera.focal_length_px() - 160.0 * 3f64.sqrt()).abs() < 1e-9);
        assert!(camera.validate().is_ok());
    }

    #[test]
    fn image_distances_scale_as_height_ratio() {
        let camera = PinholeCamera::default();
        let (z_prev, z_curr) = (2.0, 1.7);
        let points = [(0.13, -0.2), (-0.31, 0.05)];
        let distance = |z: f64| {
            let pose = CameraPose {
                x_m: 0.02,
                y_m: -0.01,
                height_m: z,
            };
            let a = camera.ground_to_pixel(&pose, points[0].0, points[0].1);
            let b = camera.ground_to_pixel(&pose, points[1].0, points[1].1);
            ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
        };
        let ratio = distance(z_curr) / distance(z_prev);
        assert!((ratio - z_prev / z_curr).abs() < 1e-12, "ratio {ratio}");
    }

    #[test]
    fn rejects_bad_cameras() {
        assert!(PinholeCamera::new(0, 240, 1.0).is_err());
        assert!(PinholeCamera::new(320, 240, 0.0).is_err());
        assert!(PinholeCamera::new(320, 240, 4.0).is_err());
        assert!(PinholeCamera::new(320, 240, f64::NAN).is_err());
    }
}
