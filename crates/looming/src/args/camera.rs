//! The camera flags shared by the commands that read frames:
//! `--hfov-deg A | --focal-px F`, `--principal-point CX,CY` and
//! `--distortion K1,K2`, turned into the vision crate's
//! [`CameraModel`] once the frame size is known.
//!
//! Units: degrees for the field of view, pixels for the focal length and the
//! principal point (pixel (0, 0) is the centre of the top-left pixel; the
//! default is the image centre ((w − 1)/2, (h − 1)/2)), and the two radial
//! coefficients of `x_d = x_u (1 + k1 r² + k2 r⁴)` on normalised image
//! coordinates (see `looming_vision::camera`).

use anyhow::{Context, Result, bail};
use clap::Args;
use looming_vision::CameraModel;

/// The camera's intrinsics on the command line.
#[derive(Debug, Clone, Default, Args)]
pub struct CameraArgs {
    /// Camera: horizontal field of view (degrees, 0 < A < 180); the focal
    /// length is (width / 2) / tan(A / 2).
    #[arg(
        long,
        value_name = "A",
        conflicts_with = "focal_px",
        allow_negative_numbers = true
    )]
    pub hfov_deg: Option<f64>,
    /// Camera: focal length (pixels, > 0).
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    pub focal_px: Option<f64>,
    /// Camera: principal point (pixels) [default: the image centre].
    #[arg(long, value_name = "CX,CY", value_parser = parse_pair)]
    pub principal_point: Option<[f64; 2]>,
    /// Camera: radial distortion x_d = x_u (1 + k1 r² + k2 r⁴) on
    /// normalised coordinates, applied to tracked points [default: 0,0].
    #[arg(long, value_name = "K1,K2", value_parser = parse_pair, allow_hyphen_values = true)]
    pub distortion: Option<[f64; 2]>,
}

impl CameraArgs {
    /// Whether any camera flag was given.
    pub fn is_given(&self) -> bool {
        self.hfov_deg.is_some()
            || self.focal_px.is_some()
            || self.principal_point.is_some()
            || self.distortion.is_some()
    }

    /// The camera of `width_px × height_px` frames; `None` when no flag was
    /// given. `--principal-point` and `--distortion` need a focal length.
    pub fn camera_model(&self, width_px: usize, height_px: usize) -> Result<Option<CameraModel>> {
        let mut camera = match (self.hfov_deg, self.focal_px) {
            (None, None) if !self.is_given() => return Ok(None),
            (None, None) => bail!(
                "--principal-point and --distortion need the focal length: give --hfov-deg A or --focal-px F"
            ),
            (Some(hfov_deg), _) => {
                if !(hfov_deg > 0.0 && hfov_deg < 180.0) {
                    bail!(
                        "--hfov-deg {hfov_deg}: the field of view must be between 0 and 180 degrees"
                    );
                }
                CameraModel::from_hfov(width_px, height_px, hfov_deg.to_radians())
                    .with_context(|| format!("--hfov-deg {hfov_deg}"))?
            }
            (None, Some(focal_px)) => {
                // The image centre, as `CameraModel::from_hfov` places it.
                let centre = [
                    (width_px as f64 - 1.0) / 2.0,
                    (height_px as f64 - 1.0) / 2.0,
                ];
                CameraModel::new(focal_px, centre, [0.0, 0.0])
                    .with_context(|| format!("--focal-px {focal_px}"))?
            }
        };
        if let Some(principal_point_px) = self.principal_point {
            let [cx, cy] = principal_point_px;
            let (last_x, last_y) = (width_px as f64 - 1.0, height_px as f64 - 1.0);
            if !((0.0..=last_x).contains(&cx) && (0.0..=last_y).contains(&cy)) {
                bail!(
                    "--principal-point {cx},{cy} lies outside the {width_px}×{height_px} frames (0..={last_x}, 0..={last_y})"
                );
            }
            camera.principal_point_px = principal_point_px;
        }
        if let Some(distortion) = self.distortion {
            camera.distortion = distortion;
        }
        camera.validate().context("camera flags")?;
        Ok(Some(camera))
    }
}

/// `"A,B"` as two finite numbers.
fn parse_pair(text: &str) -> Result<[f64; 2], String> {
    let parse = |part: &str| part.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match text.split_once(',') {
        Some((first, second)) => match (parse(first), parse(second)) {
            (Some(first), Some(second)) => Ok([first, second]),
            _ => Err(format!("{text:?} is not two finite numbers A,B")),
        },
        None => Err(format!(
            "{text:?} is not two numbers separated by a comma (A,B)"
        )),
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn pairs_are_two_finite_numbers() {
        assert_eq!(parse_pair("159.5, 119.5").unwrap(), [159.5, 119.5]);
        assert_eq!(parse_pair("-0.12,0.01").unwrap(), [-0.12, 0.01]);
        assert!(parse_pair("1").unwrap_err().contains("comma"));
        assert!(parse_pair("1,x").unwrap_err().contains("finite"));
        assert!(parse_pair("1,NaN").unwrap_err().contains("finite"));
    }

    #[test]
    fn builds_the_camera_from_either_focal_flag() {
        assert_eq!(CameraArgs::default().camera_model(320, 240).unwrap(), None);
        let hfov = CameraArgs {
            hfov_deg: Some(60.0),
            ..CameraArgs::default()
        };
        let camera = hfov.camera_model(320, 240).unwrap().unwrap();
        assert!((camera.focal_px - 160.0 / 30f64.to_radians().tan()).abs() < 1e-9);
        assert_eq!(camera.principal_point_px, [159.5, 119.5]);
        let focal = CameraArgs {
            focal_px: Some(300.0),
            principal_point: Some([150.0, 110.0]),
            distortion: Some([-0.1, 0.02]),
            ..CameraArgs::default()
        };
        let camera = focal.camera_model(320, 240).unwrap().unwrap();
        assert_eq!(
            (
                camera.focal_px,
                camera.principal_point_px,
                camera.distortion
            ),
            (300.0, [150.0, 110.0], [-0.1, 0.02])
        );
    }

    #[test]
    fn refuses_incomplete_or_impossible_cameras() {
        let error = |args: CameraArgs| format!("{:#}", args.camera_model(320, 240).unwrap_err());
        let distortion_only = CameraArgs {
            distortion: Some([0.1, 0.0]),
            ..CameraArgs::default()
        };
        assert!(error(distortion_only).contains("--hfov-deg A or --focal-px F"));
        let wide = CameraArgs {
            hfov_deg: Some(180.0),
            ..CameraArgs::default()
        };
        assert!(error(wide).contains("--hfov-deg 180"));
        let negative = CameraArgs {
            focal_px: Some(-5.0),
            ..CameraArgs::default()
        };
        assert!(error(negative).contains("--focal-px -5"));
        let outside = CameraArgs {
            focal_px: Some(300.0),
            principal_point: Some([400.0, 100.0]),
            ..CameraArgs::default()
        };
        assert!(error(outside).contains("outside the 320×240 frames"));
    }
}
