//! The camera in the loop: a rendered frame of the textured ground at the
//! vehicle's true height, through the real vision pipeline.
//!
//! Each sample renders the downward pinhole camera's view from the true
//! height (the only use of the truth: it is what the camera sees), hands
//! the frame and its timestamp to [`looming_vision::Pipeline`], and
//! delivers its raw divergence (1/s, < 0 approaching; the flight loop
//! filters it) — or no measurement when the pipeline found too little
//! texture or too few tracks. The frame buffer is reused: no
//! allocation per frame.
//!
//! The camera renders the vehicle's true pose (position, height, roll,
//! pitch: a tilted view when the vehicle has attitude dynamics). With an
//! IMU (`[sensor.imu]`) and `derotate` (the default), each frame goes
//! through [`Pipeline::process_rotated`] with the rotation the IMU
//! measured ([`ImuFeed::frame_rotation`]): derotation and tilt correction,
//! the same library path as a user's flight with `imu.csv`.

use looming_vision::{CameraModel, GrayImage, Pipeline, PipelineConfig};

use super::{ImuFeed, Reading};
use crate::SimError;
use crate::camera::{CameraPose, PinholeCamera, RenderOptions, Renderer, Texture, TextureKind};
use crate::scenario::CameraSensorConfig;

/// Below this true height (m) the camera sees a blur, not texture: no
/// frame is rendered and no measurement is delivered (the paper: vision
/// fails close to the ground).
pub const MIN_RENDER_HEIGHT_M: f64 = 0.02;

/// A rendered camera and its vision pipeline.
#[derive(Debug)]
pub struct CameraSensor {
    renderer: Renderer,
    texture: Texture,
    pipeline: Pipeline,
    frame: Vec<u8>,
    frame_index: u64,
    width_px: usize,
    height_px: usize,
    imu: Option<ImuFeed>,
    derotate: bool,
}

impl CameraSensor {
    /// The sensor described by `config`.
    pub fn new(config: &CameraSensorConfig) -> Result<Self, SimError> {
        let camera = PinholeCamera::new(
            config.width_px,
            config.height_px,
            config.horizontal_fov_deg.to_radians(),
        )?;
        let options = RenderOptions {
            supersampling: config.supersampling,
            blur_sigma_px: config.blur_sigma_px,
            noise_std_gray: config.noise_std_gray,
            seed: config.seed,
            ..RenderOptions::default()
        };
        let renderer = Renderer::new(camera, options)?;
        let kind: TextureKind = config
            .texture
            .parse()
            .map_err(|()| SimError::UnknownTexture(config.texture.clone()))?;
        let texture = Texture::procedural(
            kind,
            config.texture_size_px,
            config.texture_width_m,
            config.texture_seed,
        )?;
        let imu = config
            .imu
            .map(ImuFeed::new)
            .transpose()
            .map_err(SimError::Imu)?;
        // The vision's camera model is the renderer's pinhole (same focal
        // length and principal point), needed only to derotate.
        let camera_model = match imu {
            Some(_) => Some(
                CameraModel::from_hfov(
                    config.width_px,
                    config.height_px,
                    config.horizontal_fov_deg.to_radians(),
                )
                .map_err(|source| SimError::Vision { t_s: 0.0, source })?,
            ),
            None => None,
        };
        let pipeline_config = PipelineConfig {
            min_tracks: config.min_tracks,
            camera: camera_model,
            ..PipelineConfig::default()
        };
        let pipeline = Pipeline::new(pipeline_config)
            .map_err(|source| SimError::Vision { t_s: 0.0, source })?;
        Ok(Self {
            renderer,
            texture,
            pipeline,
            frame: vec![0; config.width_px * config.height_px],
            frame_index: 0,
            width_px: config.width_px,
            height_px: config.height_px,
            imu,
            derotate: config.derotate,
        })
    }

    /// The IMU in the loop, if any.
    pub fn imu_mut(&mut self) -> Option<&mut ImuFeed> {
        self.imu.as_mut()
    }

    /// Renders the view from `pose` at `t_s` and measures its divergence
    /// (derotated with the IMU's rotation, when there is an IMU and
    /// `derotate`; every IMU tick up to `t_s` must have been recorded).
    pub fn measure(&mut self, t_s: f64, pose: CameraPose) -> Result<Reading, SimError> {
        if pose.height_m < MIN_RENDER_HEIGHT_M {
            return Ok(Reading {
                divergence_per_s: None,
                corners: Some(0),
                tracked: Some(0),
                uncertainty_per_s: None,
            });
        }
        self.renderer
            .render(&self.texture, pose, t_s, self.frame_index, &mut self.frame)?;
        self.frame_index += 1;
        let image = GrayImage::new(&self.frame, self.width_px, self.height_px, self.width_px)
            .map_err(|source| SimError::Vision { t_s, source })?;
        let rotation = self.imu.as_mut().map(|feed| feed.frame_rotation(t_s));
        let measurement = match rotation {
            Some(rotation) if self.derotate => self.pipeline.process_rotated(image, t_s, &rotation),
            _ => self.pipeline.process(image, t_s),
        }
        .map_err(|source| SimError::Vision { t_s, source })?;
        let divergence_per_s = measurement.divergence_per_s;
        Ok(Reading {
            divergence_per_s,
            corners: Some(measurement.corners),
            tracked: Some(measurement.tracked),
            uncertainty_per_s: measurement.uncertainty_per_s,
        })
    }
}
