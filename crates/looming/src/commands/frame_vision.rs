//! The vision pass shared by `looming divergence` and `looming estimate`
//! on frames: the pipeline made at the first frame (whose size the camera
//! model needs), and each frame's rotation from the IMU log.

use anyhow::{Context, Result, bail};
use looming_vision::{FrameRotation, GrayImage, Measurement, Pipeline, PipelineConfig};

use crate::args::camera::CameraArgs;
use crate::args::vision::VisionArgs;
use crate::io::frames::Frame;
use crate::io::imu::ImuLog;

/// Frames in, measurements out.
#[derive(Debug)]
pub struct FrameVision {
    camera: CameraArgs,
    settings: PipelineConfig,
    imu: Option<ImuLog>,
    pipeline: Option<Pipeline>,
    previous_t_s: Option<f64>,
}

impl FrameVision {
    /// A pass with the camera flags, the library's vision settings and, if
    /// given, the IMU log. An IMU log needs the camera's focal length, and
    /// roll/pitch or gyro columns.
    pub fn new(camera: CameraArgs, imu: Option<ImuLog>) -> Result<Self> {
        Self::with_vision(camera, &VisionArgs::default(), imu)
    }

    /// A pass with the camera and vision flags and, if given, the IMU log.
    pub fn with_vision(
        camera: CameraArgs,
        vision: &VisionArgs,
        imu: Option<ImuLog>,
    ) -> Result<Self> {
        let settings = vision.pipeline_config()?;
        if imu.is_some() && camera.hfov_deg.is_none() && camera.focal_px.is_none() {
            bail!(
                "--imu needs the camera's focal length: give --hfov-deg A (horizontal field of view, degrees) or --focal-px F (pixels)"
            );
        }
        if let Some(log) = &imu
            && !log.has_gyro()
            && !log.has_attitude()
        {
            bail!(
                "{}: has neither gyro_x,gyro_y,gyro_z nor roll,pitch: nothing to remove the rotation with",
                log.name()
            );
        }
        Ok(Self {
            camera,
            settings,
            imu,
            pipeline: None,
            previous_t_s: None,
        })
    }

    /// Runs the pipeline on `frame`: with the camera flags its points are
    /// undistorted, with an IMU log also derotated and tilt-corrected.
    pub fn process(&mut self, frame: &Frame<'_>) -> Result<Measurement> {
        let image = GrayImage::new(
            frame.pixels,
            frame.width_px,
            frame.height_px,
            frame.width_px,
        )
        .with_context(|| format!("{}: image", frame.origin))?;
        let pipeline = match &mut self.pipeline {
            Some(pipeline) => pipeline,
            None => {
                let camera = self
                    .camera
                    .camera_model(frame.width_px, frame.height_px)
                    .with_context(|| format!("{}", frame.origin))?;
                let config = PipelineConfig {
                    camera,
                    ..self.settings
                };
                self.pipeline
                    .insert(Pipeline::new(config).context("vision pipeline settings")?)
            }
        };
        let rotation = match &self.imu {
            Some(log) => Some(
                log.frame_rotation(self.previous_t_s, frame.t_s)
                    .with_context(|| format!("{}", frame.origin))?,
            ),
            None => self.camera.is_given().then(FrameRotation::default),
        };
        let measurement = match &rotation {
            Some(rotation) => pipeline.process_rotated(image, frame.t_s, rotation),
            None => pipeline.process(image, frame.t_s),
        }
        .with_context(|| format!("{}: vision", frame.origin))?;
        self.previous_t_s = Some(frame.t_s);
        Ok(measurement)
    }
}
