//! Expanding a multi-run scenario into one scenario per run.

use super::{RunOverride, Scenario, SensorConfig, Strategy};

impl Scenario {
    /// One (name, scenario) per run: the scenario itself when it has no
    /// `runs`, else a copy per run with that run's changes applied.
    pub fn expand_runs(&self) -> Vec<(String, Scenario)> {
        if self.runs.is_empty() {
            return vec![(self.name.clone(), self.clone())];
        }
        self.runs
            .iter()
            .map(|run| {
                let mut scenario = self.clone();
                scenario.runs.clear();
                scenario.apply_run(run, true);
                (run.name.clone(), scenario)
            })
            .collect()
    }

    /// Applies `run`'s height and set-point, and its seed when `seed`.
    pub fn apply_run(&mut self, run: &RunOverride, seed: bool) {
        if let Some(height_m) = run.vehicle_height_m {
            self.vehicle.height_m = height_m;
        }
        if let Some(new_setpoint) = run.setpoint_per_s {
            self.set_setpoint(new_setpoint);
        }
        if let Some(new_seed) = run.seed.filter(|_| seed) {
            self.set_seeds(new_seed, new_seed, new_seed);
        }
    }

    /// Sets the strategy's divergence set-point, for the strategies that
    /// have one.
    pub fn set_setpoint(&mut self, new_setpoint: f64) {
        match &mut self.strategy {
            Strategy::ConstantDivergence { setpoint_per_s, .. }
            | Strategy::DivergenceStart { setpoint_per_s, .. }
            | Strategy::FixedGain { setpoint_per_s, .. }
            | Strategy::AdaptiveGain { setpoint_per_s, .. }
            | Strategy::ExponentialGain { setpoint_per_s, .. }
            | Strategy::ScheduledGain { setpoint_per_s, .. } => {
                *setpoint_per_s = new_setpoint;
            }
            Strategy::OpenLoop { .. } | Strategy::ExcitationStart { .. } => {}
        }
    }

    /// Sets the seeds of the vehicle (gusts, wobble), the sensor (noise)
    /// and the IMU.
    pub fn set_seeds(&mut self, vehicle: u64, sensor: u64, imu: u64) {
        self.vehicle.seed = vehicle;
        match &mut self.sensor {
            SensorConfig::Ideal { seed, .. } => *seed = sensor,
            SensorConfig::Camera(camera) => {
                camera.seed = sensor;
                if let Some(config) = &mut camera.imu {
                    config.seed = imu;
                }
            }
        }
    }

    /// The seed of the sensor's noise.
    pub fn sensor_seed(&self) -> u64 {
        match &self.sensor {
            SensorConfig::Ideal { seed, .. } => *seed,
            SensorConfig::Camera(camera) => camera.seed,
        }
    }

    /// The seed of the IMU's noise, when there is an IMU.
    pub fn imu_seed(&self) -> Option<u64> {
        match &self.sensor {
            SensorConfig::Ideal { .. } => None,
            SensorConfig::Camera(camera) => camera.imu.map(|imu| imu.seed),
        }
    }
}
