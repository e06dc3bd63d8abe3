//! The camera's intrinsics: pinhole projection with radial distortion.
//!
//! **Axes** (the same as [`crate::motion`] and the `imu.csv` contract):
//! camera `x` to the image's right, `y` to the image's bottom, `z` along
//! the optical axis, right-handed. Pixel `(0, 0)` is the centre of the
//! top-left pixel.
//!
//! **Model.** A point at `(X, Y, Z)` in camera axes (`Z > 0`) has the
//! normalised undistorted coordinates `x_u = (X/Z, Y/Z)`, the distorted
//! ones `x_d = x_u (1 + k1 r² + k2 r⁴)` with `r² = |x_u|²` (the two radial
//! terms of Brown's model, on normalised coordinates), and the pixel
//! `p = c + f x_d` with `f` the focal length and `c` the principal point,
//! both in pixels (square pixels, no skew).
//!
//! [`CameraModel::undistort`] inverts the distortion by Newton's method on
//! the radius (`r_u + k1 r_u³ + k2 r_u⁵ = r_d`), which converges wherever
//! the distortion is monotonic — the only region a real lens images.
//! Without distortion it is exact and costs one division.

use crate::VisionError;
use crate::error::require;

/// Newton steps of [`CameraModel::undistort`] at most.
const UNDISTORT_MAX_ITERATIONS: usize = 12;

/// [`CameraModel::undistort`] stops once a Newton step moves the radius by
/// less than this (normalised units, about 1e-10 px at f = 300 px).
const UNDISTORT_TOLERANCE: f64 = 1e-13;

/// Pinhole camera with two radial distortion coefficients.
///
/// # Examples
///
/// ```
/// use looming_vision::CameraModel;
///
/// // 320×240, 60° horizontal field of view: f = 160 / tan 30° ≈ 277 px.
/// let camera = CameraModel::from_hfov(320, 240, 60f64.to_radians())?;
/// assert!((camera.focal_px - 277.128).abs() < 1e-3);
/// assert_eq!(camera.principal_point_px, [159.5, 119.5]);
/// // The principal point looks straight along the optical axis.
/// assert_eq!(camera.undistort([159.5, 119.5]), [0.0, 0.0]);
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct CameraModel {
    /// Focal length (pixels, > 0).
    pub focal_px: f64,
    /// Principal point `(cx, cy)` (pixels).
    pub principal_point_px: [f64; 2],
    /// Radial distortion `[k1, k2]` on normalised coordinates (`[0, 0]`:
    /// none).
    #[cfg_attr(feature = "serde", serde(default))]
    pub distortion: [f64; 2],
}

impl CameraModel {
    /// A camera model, or [`VisionError::InvalidConfig`] when the focal
    /// length is not finite and positive or another value is not finite.
    pub fn new(
        focal_px: f64,
        principal_point_px: [f64; 2],
        distortion: [f64; 2],
    ) -> Result<Self, VisionError> {
        let camera = Self {
            focal_px,
            principal_point_px,
            distortion,
        };
        camera.validate()?;
        Ok(camera)
    }

    /// The camera of a `width_px × height_px` image with horizontal field
    /// of view `hfov_rad` (radians, in `(0, π)`): principal point at the
    /// image centre `((w − 1)/2, (h − 1)/2)`, focal `(w/2) / tan(hfov/2)`,
    /// no distortion.
    pub fn from_hfov(
        width_px: usize,
        height_px: usize,
        hfov_rad: f64,
    ) -> Result<Self, VisionError> {
        if width_px == 0 || height_px == 0 {
            return Err(VisionError::InvalidDimensions {
                width: width_px,
                height: height_px,
            });
        }
        require(
            hfov_rad > 0.0 && hfov_rad < core::f64::consts::PI,
            "CameraModel hfov_rad",
            hfov_rad,
            "0 < hfov < π",
        )?;
        let focal_px = (width_px as f64 / 2.0) / libm::tan(hfov_rad / 2.0);
        let centre = [
            (width_px as f64 - 1.0) / 2.0,
            (height_px as f64 - 1.0) / 2.0,
        ];
        Self::new(focal_px, centre, [0.0, 0.0])
    }

    /// Checks the fields (see [`CameraModel::new`]).
    pub fn validate(&self) -> Result<(), VisionError> {
        require(
            self.focal_px.is_finite() && self.focal_px > 0.0,
            "CameraModel.focal_px",
            self.focal_px,
            "finite, > 0",
        )?;
        for value in self.principal_point_px {
            require(
                value.is_finite(),
                "CameraModel.principal_point_px",
                value,
                "finite",
            )?;
        }
        for value in self.distortion {
            require(value.is_finite(), "CameraModel.distortion", value, "finite")?;
        }
        Ok(())
    }

    /// True when the distortion coefficients are both zero.
    pub fn is_pinhole(&self) -> bool {
        self.distortion == [0.0, 0.0]
    }

    /// Normalised undistorted coordinates `x_u` of `pixel` (the inverse of
    /// [`CameraModel::project`]); the bearing is `(x_u, y_u, 1)`.
    pub fn undistort(&self, pixel: [f64; 2]) -> [f64; 2] {
        let inverse_focal = 1.0 / self.focal_px;
        let distorted = [
            (pixel[0] - self.principal_point_px[0]) * inverse_focal,
            (pixel[1] - self.principal_point_px[1]) * inverse_focal,
        ];
        if self.is_pinhole() {
            return distorted;
        }
        let [k1, k2] = self.distortion;
        let radius_d = libm::sqrt(distorted[0] * distorted[0] + distorted[1] * distorted[1]);
        if radius_d == 0.0 {
            return distorted;
        }
        // Newton on g(r) = r + k1 r³ + k2 r⁵ − r_d from r = r_d.
        let mut radius = radius_d;
        for _ in 0..UNDISTORT_MAX_ITERATIONS {
            let r2 = radius * radius;
            let g = radius * (1.0 + r2 * (k1 + k2 * r2)) - radius_d;
            let slope = 1.0 + r2 * (3.0 * k1 + 5.0 * k2 * r2);
            // Outside the monotonic region (or NaN): keep the last radius.
            let monotonic = slope > 0.0;
            if !monotonic {
                break;
            }
            let step = g / slope;
            radius -= step;
            if step.abs() < UNDISTORT_TOLERANCE {
                break;
            }
        }
        let ratio = radius / radius_d;
        [distorted[0] * ratio, distorted[1] * ratio]
    }

    /// Applies the radial distortion to normalised undistorted coordinates:
    /// `x_d = x_u (1 + k1 r² + k2 r⁴)`.
    pub fn distort(&self, normalised: [f64; 2]) -> [f64; 2] {
        let [k1, k2] = self.distortion;
        let r2 = normalised[0] * normalised[0] + normalised[1] * normalised[1];
        let factor = 1.0 + r2 * (k1 + k2 * r2);
        [normalised[0] * factor, normalised[1] * factor]
    }

    /// Pixel of normalised undistorted coordinates: `c + f · distort(x_u)`.
    pub fn project(&self, normalised: [f64; 2]) -> [f64; 2] {
        let [x, y] = self.distort(normalised);
        [
            self.principal_point_px[0] + self.focal_px * x,
            self.principal_point_px[1] + self.focal_px * y,
        ]
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn from_hfov_puts_the_edges_at_half_the_field_of_view() {
        let camera = CameraModel::from_hfov(640, 480, 90f64.to_radians()).unwrap();
        assert!((camera.focal_px - 320.0).abs() < 1e-9);
        // The left edge of the left pixel (x = −0.5) is 45° off the axis.
        let [x, _] = camera.undistort([-0.5, 239.5]);
        assert!((x + 1.0).abs() < 1e-12, "{x}");
    }

    #[test]
    fn bad_values_are_refused() {
        let refused = |result: Result<CameraModel, VisionError>| match result {
            Err(VisionError::InvalidConfig { parameter, .. }) => Some(parameter),
            _ => None,
        };
        assert_eq!(
            refused(CameraModel::new(0.0, [0.0, 0.0], [0.0, 0.0])),
            Some("CameraModel.focal_px")
        );
        assert_eq!(
            refused(CameraModel::new(300.0, [f64::NAN, 0.0], [0.0, 0.0])),
            Some("CameraModel.principal_point_px")
        );
        assert_eq!(
            refused(CameraModel::new(300.0, [0.0, 0.0], [0.0, f64::INFINITY])),
            Some("CameraModel.distortion")
        );
        assert_eq!(
            refused(CameraModel::from_hfov(320, 240, 0.0)),
            Some("CameraModel hfov_rad")
        );
        assert!(matches!(
            CameraModel::from_hfov(0, 240, 1.0),
            Err(VisionError::InvalidDimensions { .. })
        ));
    }

    proptest! {
        /// `undistort ∘ project` is the identity over the monotonic part of
        /// the distortion (here |k1| ≤ 0.2, |k2| ≤ 0.02, r ≤ 0.8, where
        /// dr_d/dr_u ≥ 0.57).
        #[test]
        fn undistort_inverts_distort(
            k1 in -0.2f64..0.2,
            k2 in -0.02f64..0.02,
            radius in 0.0f64..0.8,
            angle in 0.0f64..core::f64::consts::TAU,
        ) {
            let camera = CameraModel::new(300.0, [161.0, 118.5], [k1, k2]).unwrap();
            let point = [radius * libm::cos(angle), radius * libm::sin(angle)];
            let back = camera.undistort(camera.project(point));
            prop_assert!((back[0] - point[0]).abs() < 1e-11, "{back:?} {point:?}");
            prop_assert!((back[1] - point[1]).abs() < 1e-11, "{back:?} {point:?}");
        }

        /// Distortion moves points radially only.
        #[test]
        fn distortion_is_radial(
            k1 in -0.2f64..0.2,
            k2 in -0.02f64..0.02,
            x in -0.6f64..0.6,
            y in -0.6f64..0.6,
        ) {
            let camera = CameraModel::new(300.0, [0.0, 0.0], [k1, k2]).unwrap();
            let [xd, yd] = camera.distort([x, y]);
            prop_assert!((xd * y - yd * x).abs() < 1e-12);
        }
    }
}
