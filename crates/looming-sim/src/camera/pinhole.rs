//! Ideal pinhole camera over a flat ground plane, level or tilted.
//!
//! Model: pixel (u, v) — u to the right, v down, the centre of pixel
//! `(i, j)` at `(u, v) = (i, j)` — looks along the camera-axes ray
//! `r = ((u − cx) / f, (v − cy) / f, 1)` (x right, y down, z along the
//! optical axis), with `cx = (width − 1) / 2`, `cy = (height − 1) / 2` and
//! the focal length `f = (width / 2) / tan(fov / 2)` in pixels, from the
//! horizontal field of view. The pose's rotation `R` (see
//! [`crate::attitude`]) turns it into the world ray `w = R · r` (z down),
//! which meets the ground, `Z` metres below the camera, at
//!
//! ```text
//! (x, y) = (x_cam, y_cam) + Z · (w_x, w_y) / w_z        (only if w_z > 0)
//! ```
//!
//! Level (`R = I`) this is `(x_cam, y_cam) + Z · ((u − cx) / f, (v − cy) / f)`:
//! the image of a ground segment scales exactly as `1 / Z`, so from
//! `Z_prev` to `Z_curr` pixel distances grow by `Z_prev / Z_curr` — the
//! looming that flow divergence `D = Vz / Z` measures. Tilted, the ground
//! is seen through the homography of the plane. No lens distortion, square
//! pixels.

use super::error::RenderError;
use super::pose::CameraPose;
use crate::attitude::{apply, transpose};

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
/// let (x_m, y_m) = camera.pixel_to_ground(&pose, 0.0, 0.0).unwrap();
/// let (u, v) = camera.ground_to_pixel(&pose, x_m, y_m).unwrap();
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

/// Most pixels of a rendered frame (4096 × 4096, 16 MB of gray): the
/// renderer allocates a frame, and `looming render` encodes it, whole.
pub const MAX_CAMERA_PIXELS: usize = crate::scenario::MAX_FRAME_PIXELS;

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
        if self.width_px.saturating_mul(self.height_px) > MAX_CAMERA_PIXELS {
            return Err(RenderError::TooManyPixels {
                width_px: self.width_px,
                height_px: self.height_px,
                max_pixels: MAX_CAMERA_PIXELS,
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

    /// The ray of pixel `(u, v)` in camera axes, `((u − cx) / f, (v − cy) / f, 1)`.
    pub fn pixel_ray(&self, u_px: f64, v_px: f64) -> [f64; 3] {
        let f = self.focal_length_px();
        let (cx, cy) = self.principal_point_px();
        [(u_px - cx) / f, (v_px - cy) / f, 1.0]
    }

    /// Ground point `(x, y)` in metres seen by pixel `(u, v)`; `None` when
    /// its ray does not go down to the ground (at or above the horizon).
    pub fn pixel_to_ground(&self, pose: &CameraPose, u_px: f64, v_px: f64) -> Option<(f64, f64)> {
        let ray = self.pixel_ray(u_px, v_px);
        if pose.attitude.is_level() {
            return Some((
                pose.x_m + pose.height_m * ray[0],
                pose.y_m + pose.height_m * ray[1],
            ));
        }
        let [x, y, z] = apply(&pose.camera_to_world(), ray);
        (z > 0.0).then(|| {
            (
                pose.x_m + pose.height_m * x / z,
                pose.y_m + pose.height_m * y / z,
            )
        })
    }

    /// Pixel `(u, v)` where the ground point `(x, y)` (metres) appears;
    /// `None` when the point is behind the camera (or in its focal plane).
    pub fn ground_to_pixel(&self, pose: &CameraPose, x_m: f64, y_m: f64) -> Option<(f64, f64)> {
        let f = self.focal_length_px();
        let (cx, cy) = self.principal_point_px();
        let world = [x_m - pose.x_m, y_m - pose.y_m, pose.height_m];
        let [x, y, z] = if pose.attitude.is_level() {
            world
        } else {
            apply(&transpose(&pose.camera_to_world()), world)
        };
        (z > 0.0).then(|| (cx + f * x / z, cy + f * y / z))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::attitude::Attitude;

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
                ..CameraPose::at_height(z)
            };
            let a = camera
                .ground_to_pixel(&pose, points[0].0, points[0].1)
                .unwrap();
            let b = camera
                .ground_to_pixel(&pose, points[1].0, points[1].1)
                .unwrap();
            ((a.0 - b.0).powi(2) + (a.1 - b.1).powi(2)).sqrt()
        };
        let ratio = distance(z_curr) / distance(z_prev);
        assert!((ratio - z_prev / z_curr).abs() < 1e-12, "ratio {ratio}");
    }

    /// Tilted: pixel → ground → pixel is the identity, the principal ray
    /// meets the ground at `Z · tan(tilt)` along the lean, and a level
    /// pose goes through the same formula as `R = I`.
    #[test]
    fn tilted_projection_round_trips() {
        let camera = PinholeCamera::default();
        let tilted = CameraPose {
            x_m: 0.3,
            y_m: -0.2,
            height_m: 1.7,
            attitude: Attitude {
                roll_rad: 0.08,
                pitch_rad: -0.11,
                yaw_rad: 0.4,
            },
        };
        for (u, v) in [(0.0, 0.0), (319.0, 0.0), (100.5, 200.25), (159.5, 119.5)] {
            let (x_m, y_m) = camera.pixel_to_ground(&tilted, u, v).unwrap();
            let (u2, v2) = camera.ground_to_pixel(&tilted, x_m, y_m).unwrap();
            assert!((u2 - u).abs() < 1e-9 && (v2 - v).abs() < 1e-9, "{u2}, {v2}");
        }
        let pitched = CameraPose {
            attitude: Attitude {
                pitch_rad: 0.2,
                ..Attitude::LEVEL
            },
            ..CameraPose::at_height(2.0)
        };
        let (cx, cy) = camera.principal_point_px();
        let (x_m, y_m) = camera.pixel_to_ground(&pitched, cx, cy).unwrap();
        assert!((x_m - 2.0 * 0.2f64.tan()).abs() < 1e-12 && y_m.abs() < 1e-12);
        // Looking up: no ground.
        let up = CameraPose {
            attitude: Attitude {
                roll_rad: 3.0,
                ..Attitude::LEVEL
            },
            ..CameraPose::at_height(2.0)
        };
        assert_eq!(camera.pixel_to_ground(&up, cx, cy), None);
        assert_eq!(camera.ground_to_pixel(&up, 0.0, 0.0), None);
    }

    #[test]
    fn rejects_bad_cameras() {
        assert!(PinholeCamera::new(0, 240, 1.0).is_err());
        assert!(PinholeCamera::new(320, 240, 0.0).is_err());
        assert!(PinholeCamera::new(320, 240, 4.0).is_err());
        assert!(PinholeCamera::new(320, 240, f64::NAN).is_err());
    }
}
