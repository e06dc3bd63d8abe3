//! Expanding a multi-run scenario into one scenario per run.

use super::{Scenario, SensorConfig, Strategy};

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
                if let Some(height_m) = run.vehicle_height_m {
                    scenario.vehicle.height_m = height_m;
                }
                if let Some(new_setpoint) = run.setpoint_per_s {
                    match &mut scenario.strategy {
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
                if let Some(new_seed) = run.seed {
                    scenario.vehicle.seed = new_seed;
                    match &mut scenario.sensor {
                        SensorConfig::Ideal { seed, .. } => *seed = new_seed,
                        SensorConfig::Camera(camera) => {
                            camera.seed = new_seed;
                            if let Some(imu) = &mut camera.imu {
                                imu.seed = new_seed;
                            }
                        }
                    }
                }
                (run.name.clone(), scenario)
            })
            .collect()
    }
}
