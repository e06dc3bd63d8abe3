//! `Autopilot`: the on-board flight loop (`looming_core::flight::
//! Autopilot`) with a scenario's estimator, strategy, touchdown handling and
//! low-pass — the loop `looming simulate` flies, run on your own samples.
//!
//! `on_sample(t, divergence)` takes a sample's time (s, increasing) and raw
//! divergence (1/s, None when not measured) and returns the command to fly
//! until the next sample (m/s², > 0 up, gravity compensated) with the
//! estimate.

use anyhow::Context;
use looming_core::estimation::Estimator;
use looming_core::flight::{Autopilot as FlightLoop, LoopConfig};
use looming_sim::run::ScenarioPilot;
use pyo3::prelude::*;

use crate::error::{invalid_input, to_py_err};
use crate::simulate::scenario_from;

/// One sample's command and estimate.
#[pyclass(module = "looming", name = "Command", frozen, get_all)]
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Time of the sample (s).
    pub t: f64,
    /// Acceleration command to fly until the next sample (m/s², > 0 up).
    pub accel: f64,
    /// Height reference tracked (m), or None.
    pub height_ref: Option<f64>,
    /// Phase of the landing (`constant-divergence`, `touchdown`, …).
    pub phase: String,
    /// The divergence after the loop's low-pass (1/s), or None: what the
    /// strategy flew on.
    pub divergence: Option<f64>,
    /// Whether the estimator used the sample's raw divergence (not in the
    /// touchdown phase).
    pub divergence_used: bool,
    /// Height estimate (m).
    pub height: f64,
    /// Vertical velocity estimate (m/s).
    pub velocity: f64,
    /// Variance of the height estimate (m²).
    pub var_height: f64,
    /// Variance of the velocity estimate (m²/s²).
    pub var_velocity: f64,
}

#[pymethods]
impl Command {
    fn __repr__(&self) -> String {
        format!(
            "Command(t={}, accel={}, phase={:?}, height={}, velocity={})",
            self.t, self.accel, self.phase, self.height, self.velocity
        )
    }
}

/// The flight loop of a scenario.
#[pyclass(module = "looming", name = "Autopilot")]
pub struct Autopilot {
    native: FlightLoop<ScenarioPilot>,
}

#[pymethods]
impl Autopilot {
    /// The loop of `scenario` (a built-in name, a TOML path or TOML text):
    /// its `[estimator]`, `[strategy]`, `[touchdown]` and the sensor's
    /// low-pass, with the sample period as the first control step.
    #[new]
    fn new(py: Python<'_>, scenario: &str) -> PyResult<Self> {
        let build = || -> anyhow::Result<FlightLoop<ScenarioPilot>> {
            let scenario = scenario_from(scenario)?;
            scenario.validate()?;
            let estimator = Estimator::new(&scenario.estimator)
                .with_context(|| format!("scenario {}: estimator", scenario.name))?;
            let config = LoopConfig {
                low_pass_time_constant_s: scenario.sensor.low_pass_time_constant_s(),
                first_step_s: 1.0 / scenario.sample_rate_hz,
            };
            let pilot = ScenarioPilot::new(&scenario)?;
            FlightLoop::new(estimator, pilot, config)
                .with_context(|| format!("scenario {}: flight loop", scenario.name))
        };
        let native = build().map_err(|error| to_py_err(py, &error))?;
        Ok(Self { native })
    }

    /// One sample: time `t` (s) and the raw divergence (1/s, None when
    /// not measured).
    #[pyo3(signature = (t, divergence=None))]
    fn on_sample(&mut self, py: Python<'_>, t: f64, divergence: Option<f64>) -> PyResult<Command> {
        let step = self
            .native
            .on_sample(t, divergence)
            .map_err(|error| invalid_input(py, error.to_string()))?;
        let state = step.estimate.state;
        Ok(Command {
            t,
            accel: step.command.accel_mps2,
            height_ref: step.command.height_ref_m,
            phase: step.command.phase.to_owned(),
            divergence: step.divergence_per_s,
            divergence_used: step.divergence_used,
            height: state.height_m,
            velocity: state.velocity_mps,
            var_height: state.covariance.var_height,
            var_velocity: state.covariance.var_velocity,
        })
    }
}
