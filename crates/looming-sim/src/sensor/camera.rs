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

use looming_vision::{GrayImage, Pipeline, PipelineConfig};

use super::Reading;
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
        let pipeline_config = PipelineConfig {
            min_tracks: config.min_tracks,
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
        })
    }

    /// Renders the view from `height_m` at `t_s` and measures its
    /// divergence.
    pub fn measure(&mut self, t_s: f64, height_m: f64) -> Result<Reading, SimError> {
        if height_m < MIN_RENDER_HEIGHT_M {
            return Ok(Reading {
                divergence_per_s: None,
                corners: Some(0),
                tracked: Some(0),
            });
        }
        self.renderer.render(
            &self.texture,
            CameraPose::at_height(height_m),
            t_s,
            self.frame_index,
            &mut self.frame,
        )?;
        self.frame_index += 1;
        let image = GrayImage::new(&self.frame, self.width_px, self.height_px, self.width_px)
            .map_err(|source| SimError::Vision { t_s, source })?;
        let measurement = self
            .pipeline
            .process(image, t_s)
            .map_err(|source| SimError::Vision { t_s, source })?;
        let divergence_per_s = measurement.divergence_per_s;
        Ok(Reading {
            divergence_per_s,
            corners: Some(measurement.corners),
            tracked: Some(measurement.tracked),
        })
    }
}
