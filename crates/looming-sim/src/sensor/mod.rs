//! Divergence sensors for the closed loop: what the estimator and the
//! controller are given instead of the truth.

mod camera;
mod delay;
mod gyro;
mod ideal;
mod imu_feed;

pub use camera::{CameraSensor, MIN_RENDER_HEIGHT_M};
pub use delay::DelayLine;
pub use gyro::{attitude_at, integrate_gyro, mean_accel_mps2};
pub use ideal::IdealSensor;
pub use imu_feed::ImuFeed;

use crate::SimError;
use crate::scenario::SensorConfig;
use crate::vehicle::Vehicle;

/// One reading of a divergence sensor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reading {
    /// The divergence delivered to the estimator and controller (1/s),
    /// `None` when the sensor could not measure.
    pub divergence_per_s: Option<f64>,
    /// Corners detected (vision only).
    pub corners: Option<usize>,
    /// Corners tracked (vision only).
    pub tracked: Option<usize>,
    /// The divergence's standard error the vision predicts from its
    /// tracks' agreement (1/s; vision with its consistency check only).
    pub uncertainty_per_s: Option<f64>,
}

/// A sensor built from a scenario's `[sensor]`.
#[derive(Debug)]
pub enum Sensor {
    /// `D = Vz/Z` plus noise.
    Ideal(IdealSensor),
    /// A rendered camera through the vision pipeline.
    Camera(Box<CameraSensor>),
}

impl Sensor {
    /// The sensor described by `config`.
    pub fn new(config: &SensorConfig) -> Result<Self, SimError> {
        Ok(match config {
            SensorConfig::Ideal {
                noise_std_per_s,
                noise_proportional,
                seed,
                ..
            } => Self::Ideal(
                IdealSensor::new(*noise_std_per_s, *seed).with_proportional(*noise_proportional),
            ),
            SensorConfig::Camera(camera) => Self::Camera(Box::new(CameraSensor::new(camera)?)),
        })
    }

    /// Measures the divergence of `vehicle` at `t_s`.
    pub fn measure(&mut self, t_s: f64, vehicle: &Vehicle) -> Result<Reading, SimError> {
        match self {
            Self::Ideal(sensor) => Ok(Reading {
                divergence_per_s: Some(sensor.measure(vehicle.divergence_per_s())),
                corners: None,
                tracked: None,
                uncertainty_per_s: None,
            }),
            Self::Camera(camera) => camera.measure(t_s, vehicle.pose()),
        }
    }

    /// The IMU in the loop, if the sensor has one (`[sensor.imu]`).
    pub fn imu_mut(&mut self) -> Option<&mut ImuFeed> {
        match self {
            Self::Ideal(_) => None,
            Self::Camera(camera) => camera.imu_mut(),
        }
    }
}
