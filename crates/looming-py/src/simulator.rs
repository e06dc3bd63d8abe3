//! `Simulator`: the simulator one sample at a time, with the acceleration
//! command given from outside — for people who learn landing controllers
//! (`looming.env.LandingEnv` wraps it as a Gymnasium-style environment).
//!
//! Each `step(accel)` holds the command μ (m/s², > 0 up, gravity
//! compensated) for one sample period of the scenario, integrates the
//! vehicle (its lag, drag, trim bias, gusts, attitude) at the physics rate,
//! then measures the divergence with the scenario's sensor (ideal or the
//! rendered camera through the vision pipeline) at the new time. The
//! scenario's estimator and strategy are not used: the caller is the pilot.

use anyhow::{Result, bail};
use looming_sim::scenario::{Scenario, SensorConfig};
use looming_sim::sensor::Sensor;
use looming_sim::vehicle::Vehicle;
use pyo3::prelude::*;

use crate::error::{invalid_input, to_py_err};
use crate::simulate::scenario_from;

/// One scenario's vehicle and sensor, stepped by the caller.
#[pyclass(module = "looming")]
pub struct Simulator {
    scenario: Scenario,
    vehicle: Vehicle,
    sensor: Sensor,
    t_s: f64,
    touchdown: Option<(f64, f64)>,
    divergence_per_s: Option<f64>,
}

/// The scenario's first run with `seed` (if given) for the vehicle's and
/// the sensor's noise.
fn seeded(scenario: &Scenario, seed: Option<u64>) -> Result<Scenario> {
    let Some((_, mut run)) = scenario.expand_runs().into_iter().next() else {
        bail!("scenario {} has no run", scenario.name);
    };
    if let SensorConfig::Camera(camera) = &run.sensor
        && camera.imu.is_some()
    {
        bail!(
            "scenario {}: [sensor.imu] is not supported by the step-wise simulator",
            scenario.name
        );
    }
    if run.sensor.delay_samples() > 0 {
        bail!(
            "scenario {}: [sensor] delay_samples is not supported by the step-wise simulator",
            scenario.name
        );
    }
    if let Some(seed) = seed {
        run.vehicle.seed = seed;
        match &mut run.sensor {
            SensorConfig::Ideal {
                seed: sensor_seed, ..
            } => *sensor_seed = seed,
            SensorConfig::Camera(camera) => camera.seed = seed,
        }
    }
    Ok(run)
}

impl Simulator {
    fn build(scenario: Scenario) -> Result<Self> {
        scenario.validate()?;
        let vehicle = Vehicle::new(&scenario.vehicle);
        let mut sensor = Sensor::new(&scenario.sensor)?;
        let divergence_per_s = sensor.measure(0.0, &vehicle)?.divergence_per_s;
        Ok(Self {
            scenario,
            vehicle,
            sensor,
            t_s: 0.0,
            touchdown: None,
            divergence_per_s,
        })
    }

    fn sample_dt_s(&self) -> f64 {
        1.0 / self.scenario.sample_rate_hz
    }

    fn advance(&mut self, accel_mps2: f64) -> Result<()> {
        if self.touchdown.is_some() {
            bail!("the vehicle has touched down: call reset()");
        }
        if !accel_mps2.is_finite() {
            bail!("acceleration command {accel_mps2} m/s² is not a finite number");
        }
        let sample_dt_s = self.sample_dt_s();
        // As `looming simulate` flies it: one exact step per sample, or the
        // gust steps at the physics rate.
        let substeps = looming_sim::run::physics_steps_per_sample(&self.scenario, &self.vehicle);
        if let Some(contact) = self.vehicle.step_period(accel_mps2, sample_dt_s, substeps) {
            let time_s = self.t_s + contact.after_s;
            self.touchdown = Some((time_s, contact.speed_mps));
            self.divergence_per_s = None;
            self.t_s = time_s;
            return Ok(());
        }
        self.t_s += sample_dt_s;
        self.divergence_per_s = self
            .sensor
            .measure(self.t_s, &self.vehicle)?
            .divergence_per_s;
        Ok(())
    }
}

#[pymethods]
impl Simulator {
    /// A simulator of `scenario` (a built-in name, a TOML path or TOML
    /// text), at t = 0 with its first measurement taken.
    #[new]
    #[pyo3(signature = (scenario, seed=None))]
    fn new(py: Python<'_>, scenario: &str, seed: Option<u64>) -> PyResult<Self> {
        let scenario = scenario_from(scenario)
            .and_then(|scenario| seeded(&scenario, seed))
            .map_err(|error| to_py_err(py, &error))?;
        py.detach(|| Self::build(scenario))
            .map_err(|error| to_py_err(py, &error))
    }

    /// Starts again from the scenario's initial state (with `seed` for the
    /// noise, if given).
    #[pyo3(signature = (seed=None))]
    fn reset(&mut self, py: Python<'_>, seed: Option<u64>) -> PyResult<()> {
        let scenario = seeded(&self.scenario, seed).map_err(|error| to_py_err(py, &error))?;
        *self = py
            .detach(|| Self::build(scenario))
            .map_err(|error| to_py_err(py, &error))?;
        Ok(())
    }

    /// Holds `accel` (m/s²) for one sample period, then measures.
    fn step(&mut self, py: Python<'_>, accel: f64) -> PyResult<()> {
        if !accel.is_finite() {
            return Err(invalid_input(
                py,
                format!("acceleration command {accel} m/s² is not a finite number"),
            ));
        }
        py.detach(|| self.advance(accel))
            .map_err(|error| to_py_err(py, &error))
    }

    /// Time (s).
    #[getter]
    fn t(&self) -> f64 {
        self.t_s
    }

    /// Sample period of the scenario (s).
    #[getter]
    fn dt(&self) -> f64 {
        self.sample_dt_s()
    }

    /// The measured divergence at `t` (1/s), or None.
    #[getter]
    fn divergence(&self) -> Option<f64> {
        self.divergence_per_s
    }

    /// True height (m): for rewards and plots, not for the pilot.
    #[getter]
    fn height(&self) -> f64 {
        self.vehicle.height_m
    }

    /// True vertical velocity (m/s).
    #[getter]
    fn velocity(&self) -> f64 {
        self.vehicle.velocity_mps
    }

    /// `(time s, speed m/s)` of the ground contact, or None.
    #[getter]
    fn touchdown(&self) -> Option<(f64, f64)> {
        self.touchdown
    }

    /// The scenario's duration (s).
    #[getter]
    fn duration(&self) -> f64 {
        self.scenario.duration_s
    }
}
