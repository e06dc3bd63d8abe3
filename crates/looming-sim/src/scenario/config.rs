//! The scenario's fields, as read from TOML.

use serde::{Deserialize, Serialize};

/// One simulation: vehicle, sensor, estimator and strategy.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Short name, used for output folders and run names.
    pub name: String,
    /// What the scenario reproduces.
    #[serde(default)]
    pub description: String,
    /// Simulated duration (s), unless the vehicle touches down first.
    pub duration_s: f64,
    /// Rate of the sensor, estimator and controller (Hz).
    pub sample_rate_hz: f64,
    /// Rate of the physics integration (Hz), a multiple of the sample rate
    /// is best.
    pub physics_rate_hz: f64,
    /// The vehicle's true initial state.
    pub vehicle: VehicleConfig,
    /// The divergence sensor.
    pub sensor: SensorConfig,
    /// The estimator's tuning and initial guess.
    pub estimator: EstimatorConfig,
    /// How the vehicle is flown.
    pub strategy: Strategy,
}

/// The vehicle's true initial state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// Initial height (m, > 0).
    pub height_m: f64,
    /// Initial vertical velocity (m/s).
    #[serde(default)]
    pub velocity_mps: f64,
}

/// An ideal divergence sensor: `D = Vz/Z` plus white Gaussian noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Noise standard deviation (1/s, ≥ 0).
    pub noise_std_per_s: f64,
    /// Seed of the noise.
    #[serde(default)]
    pub seed: u64,
}

/// The EKF's tuning and initial guess.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorConfig {
    /// Initial height guess (m, > 0).
    pub height_m: f64,
    /// Initial velocity guess (m/s).
    #[serde(default)]
    pub velocity_mps: f64,
    /// Initial height variance (m², > 0).
    pub var_height: f64,
    /// Initial velocity variance (m²/s², > 0).
    pub var_velocity: f64,
    /// Acceleration noise variance q (m²/s⁴, ≥ 0).
    pub accel_noise_var: f64,
    /// Divergence noise variance r (1/s², > 0).
    pub divergence_noise_var: f64,
}

/// How the vehicle is flown.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Strategy {
    /// A known input, no feedback: `μ(t) = Σ amplitude·cos(2π t / period + phase)`
    /// (the paper's Section 4.1). A cosine input keeps the velocity
    /// bounded: each term moves the vehicle between its start height and
    /// `2·amplitude·(period/2π)²` away from it.
    OpenLoop {
        /// The cosine terms.
        inputs: Vec<CosineInput>,
    },
    /// Constant-divergence landing, `μ = kp(D* − D) + ki∫(D* − D)dt` on the
    /// measured divergence (Eq. 2 and Section 5.1).
    ConstantDivergence {
        /// Divergence set-point D* (1/s, < 0).
        setpoint_per_s: f64,
        /// Proportional gain (m/s).
        kp: f64,
        /// Integral gain (m); 0 for the paper's P controller.
        #[serde(default)]
        ki: f64,
        /// Command limit |μ| (m/s², > 0).
        accel_limit_mps2: f64,
    },
}

/// One cosine term of an open-loop input.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CosineInput {
    /// Amplitude (m/s²).
    pub amplitude_mps2: f64,
    /// Period (s, > 0).
    pub period_s: f64,
    /// Phase (rad).
    #[serde(default)]
    pub phase_rad: f64,
}
