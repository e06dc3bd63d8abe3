//! Scenarios: everything one simulation needs, read from TOML.
//!
//! A scenario names the vehicle's start, the divergence sensor, the
//! estimator's tuning and initial guess, and the control strategy; the
//! paper's experiments are shipped as built-in scenarios (the files in the
//! repository's `scenarios/` folder, compiled in). Unknown keys are refused,
//! missing values are named, and impossible settings (a negative height, a
//! zero rate) are refused by [`Scenario::validate`] with the key's path.
//!
//! Units follow the crate conventions: heights m (> 0), velocities m/s
//! (< 0 descending), divergence 1/s (< 0 approaching), accelerations m/s²
//! (> 0 up), rates Hz, times s.

mod builtin;
mod config;
mod convention;
mod gain;
mod runs;
mod validate;

pub use builtin::{BUILTIN_NAMES, builtin};
pub use config::{
    AttitudeDynamicsConfig, BiasConfig, CameraSensorConfig, CosineInput, CovarianceMethod,
    DitherConfig, DivergenceConvention, EstimatorConfig, EstimatorInput, GustConfig, HeightGains,
    ImuConfig, OnsetCalibration, OscillationConfig, RunOverride, Scenario, SensorConfig, Strategy,
    TimingConfig, TouchdownConfig, VehicleConfig,
};
pub use gain::MODEL_CALIBRATION_RELATIVE_STD;
pub use validate::{
    MAX_FRAME_PIXELS, MAX_PHYSICS_STEPS_PER_RUN, MAX_RUNS, MAX_SAMPLES_PER_RUN, MAX_TOTAL_SAMPLES,
    ScenarioError, TomlError,
};

impl Scenario {
    /// Parses and validates a TOML scenario.
    ///
    /// # Examples
    ///
    /// ```
    /// use looming_sim::scenario::Scenario;
    ///
    /// let scenario = Scenario::from_toml(looming_sim::scenario::builtin("fig3").unwrap())?;
    /// assert_eq!(scenario.name, "fig3");
    /// # Ok::<(), looming_sim::scenario::ScenarioError>(())
    /// ```
    pub fn from_toml(text: &str) -> Result<Self, ScenarioError> {
        let scenario: Scenario = toml::from_str(text)
            .map_err(|error| ScenarioError::Parse(TomlError::new(text, &error)))?;
        scenario.validate()?;
        Ok(scenario)
    }
}
