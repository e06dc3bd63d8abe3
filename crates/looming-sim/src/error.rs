//! Errors of a simulation run.

use looming_core::control::ControlError;
use looming_core::estimation::EkfError;

use looming_vision::VisionError;

use crate::camera::RenderError;
use crate::scenario::ScenarioError;

/// Why a simulation stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The estimator refused a step.
    #[error("estimator at t = {t_s:.3} s: {source}")]
    Estimator {
        /// Simulation time (s).
        t_s: f64,
        /// The estimator's error.
        source: EkfError,
    },
    /// The camera could not be built or render.
    #[error("camera: {0}")]
    Render(#[from] RenderError),
    /// The texture name is unknown.
    #[error("unknown texture {0:?}")]
    UnknownTexture(String),
    /// The vision pipeline refused a frame.
    #[error("vision at t = {t_s:.3} s: {source}")]
    Vision {
        /// Simulation time (s).
        t_s: f64,
        /// The pipeline's error.
        source: VisionError,
    },
    /// A setting of the flight loop is out of its domain.
    #[error("flight loop: `{parameter}` = {value} is out of its domain")]
    InvalidLoop {
        /// The setting.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
    /// The controller refused an update.
    #[error("controller at t = {t_s:.3} s: {source}")]
    Controller {
        /// Simulation time (s).
        t_s: f64,
        /// The controller's error.
        source: ControlError,
    },
}
