//! Estimators of height and vertical velocity from flow divergence.
//!
//! State `x = [Z, Vz]ᵀ` (m, m/s; Vz < 0 descending), input the commanded
//! vertical acceleration μ (m/s², > 0 up, gravity compensated), measurement
//! the flow divergence `D = Vz / Z` (1/s, < 0 approaching).

mod bias_ekf;
mod config;
mod ekf;
mod error;
mod estimator;
mod gate;
mod height_measurement;
mod inverse_depth;
mod state;

pub use bias_ekf::{BiasConfig, BiasEkf};
pub use config::{EstimatorConfig, StateForm};
pub use ekf::{DivergenceEkf, EkfConfig, MAX_UPDATE_ITERATIONS, StepOutput};
pub use error::EkfError;
pub use estimator::Estimator;
pub use gate::{GateConfig, InnovationGate};
pub use inverse_depth::{InverseDepthEkf, MAX_SUBSTEP_RATE, MAX_SUBSTEP_S};
pub use state::{Covariance2, StateAndCovariance};
