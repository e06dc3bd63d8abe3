//! Errors of a simulation run.

use looming_core::control::ControlError;
use looming_core::estimation::EkfError;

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
    /// The controller refused an update.
    #[error("controller at t = {t_s:.3} s: {source}")]
    Controller {
        /// Simulation time (s).
        t_s: f64,
        /// The controller's error.
        source: ControlError,
    },
}
