//! A simulated IMU: gyro, attitude and vertical acceleration, with noise
//! and bias, at its own rate.
//!
//! What it reads (the `imu.csv` contract's columns):
//!
//! - `gyro` — body rates in camera axes (x to the image's right, y to its
//!   bottom, z along the optical axis; rad/s): the true rates of the
//!   attitude (`[ω]× = Rᵀ dR/dt`, see [`crate::attitude`]) plus a constant
//!   bias and white Gaussian noise per sample;
//! - `roll`, `pitch` — the attitude estimate an autopilot would log (rad,
//!   `Ry(pitch) · Rx(roll)` takes camera axes into a level frame with z
//!   down), true plus white noise;
//! - `accel` — vertical acceleration, m/s², up positive, gravity removed:
//!   `d²Z/dt²` plus a constant bias and white noise.
//!
//! Noise standard deviations are per sample (not densities): at a
//! different rate the same setting means a different noise density. The
//! generator is seeded: the same configuration and sample times give the
//! same readings.
//!
//! Timing: samples at `t = offset + k / rate` (s) for integer k, on the
//! clock of the frames but not aligned with them; [`Imu::sample_times`]
//! lists those covering a span. A closed-loop simulator calls
//! [`Imu::sample`] at each such time with the vehicle's [`ImuTruth`].

use looming_core::rng::SplitMix64;
use thiserror::Error;

use crate::attitude::Attitude;

/// Default sample rate, Hz.
pub const DEFAULT_IMU_RATE_HZ: f64 = 200.0;

/// Why an IMU configuration or span was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ImuError {
    /// A parameter is out of range.
    #[error("IMU parameter {name} = {value} is out of range ({requirement})")]
    InvalidParameter {
        /// Parameter name, with its unit.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// The span to cover is not finite or ends before it starts.
    #[error("IMU span from {start_s} s to {end_s} s is not a finite, ordered interval")]
    InvalidSpan {
        /// Start, s.
        start_s: f64,
        /// End, s.
        end_s: f64,
    },
}

/// The IMU's rate, timing, noise and bias.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuConfig {
    /// Sample rate, Hz (> 0).
    pub rate_hz: f64,
    /// Time of sample k = 0, s (finite): samples at `offset + k / rate`.
    pub time_offset_s: f64,
    /// Gyro noise, standard deviation per sample and axis, rad/s (≥ 0).
    pub gyro_noise_std_rad_per_s: f64,
    /// Constant gyro bias per camera axis, rad/s.
    pub gyro_bias_rad_per_s: [f64; 3],
    /// Accelerometer noise, standard deviation per sample, m/s² (≥ 0).
    pub accel_noise_std_mps2: f64,
    /// Constant accelerometer bias, m/s² (added to the vertical acceleration).
    pub accel_bias_mps2: f64,
    /// Roll and pitch noise, standard deviation per sample, rad (≥ 0).
    pub attitude_noise_std_rad: f64,
    /// Seed of the noise.
    pub seed: u64,
}

impl Default for ImuConfig {
    /// An ideal IMU at 200 Hz, sample 0 at t = 0.
    fn default() -> Self {
        Self {
            rate_hz: DEFAULT_IMU_RATE_HZ,
            time_offset_s: 0.0,
            gyro_noise_std_rad_per_s: 0.0,
            gyro_bias_rad_per_s: [0.0; 3],
            accel_noise_std_mps2: 0.0,
            accel_bias_mps2: 0.0,
            attitude_noise_std_rad: 0.0,
            seed: 0,
        }
    }
}

impl ImuConfig {
    /// Checks every field: finite, rate > 0, noise levels ≥ 0.
    pub fn validate(&self) -> Result<(), ImuError> {
        let check = |name: &'static str, value: f64, requirement: &'static str, ok: bool| {
            if value.is_finite() && ok {
                Ok(())
            } else {
                Err(ImuError::InvalidParameter {
                    name,
                    value,
                    requirement,
                })
            }
        };
        check("rate (Hz)", self.rate_hz, "> 0", self.rate_hz > 0.0)?;
        check("time offset (s)", self.time_offset_s, "finite", true)?;
        for (name, value) in [
            ("gyro noise (rad/s)", self.gyro_noise_std_rad_per_s),
            ("accel noise (m/s²)", self.accel_noise_std_mps2),
            ("attitude noise (rad)", self.attitude_noise_std_rad),
        ] {
            check(name, value, ">= 0", value >= 0.0)?;
        }
        for value in self.gyro_bias_rad_per_s {
            check("gyro bias (rad/s)", value, "finite", true)?;
        }
        check("accel bias (m/s²)", self.accel_bias_mps2, "finite", true)
    }
}

/// What an ideal IMU strapped to the camera senses at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuTruth {
    /// The camera's attitude.
    pub attitude: Attitude,
    /// Body rates in camera axes, rad/s.
    pub body_rate_rad_per_s: [f64; 3],
    /// Vertical acceleration d²Z/dt², m/s², up positive, gravity removed.
    pub vertical_acceleration_mps2: f64,
}

/// One IMU reading: a row of `imu.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImuSample {
    /// Time, s.
    pub t_s: f64,
    /// Measured body rates in camera axes, rad/s.
    pub gyro_rad_per_s: [f64; 3],
    /// Measured roll, rad.
    pub roll_rad: f64,
    /// Measured pitch, rad.
    pub pitch_rad: f64,
    /// Measured vertical acceleration, m/s², up positive, gravity removed.
    pub accel_mps2: f64,
}

/// A simulated IMU: its configuration and noise generator.
///
/// # Examples
///
/// ```
/// use looming_sim::imu::{Imu, ImuConfig};
/// use looming_sim::trajectory::{Flight, Trajectory, Wobble};
///
/// let flight = Flight {
///     wobble: Wobble::with_amplitude(0.09),
///     ..Flight::vertical(Trajectory::ConstantDivergence { height0_m: 3.0, divergence_per_s: -0.3 })
/// };
/// let config = ImuConfig { accel_bias_mps2: 0.05, time_offset_s: 0.0013, ..ImuConfig::default() };
/// let mut imu = Imu::new(config)?;
/// let times: Vec<f64> = imu.sample_times(0.0, 1.0)?.collect();
/// assert!(times[0] <= 0.0 && *times.last().unwrap() >= 1.0);
/// for t_s in times {
///     let truth = flight.state_at(t_s).unwrap().imu_truth();
///     let sample = imu.sample(t_s, &truth);
///     assert!((sample.accel_mps2 - truth.vertical_acceleration_mps2 - 0.05).abs() < 1e-12);
/// }
/// # Ok::<(), looming_sim::imu::ImuError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Imu {
    config: ImuConfig,
    rng: SplitMix64,
}

impl Imu {
    /// An IMU with `config`, checked.
    pub fn new(config: ImuConfig) -> Result<Self, ImuError> {
        config.validate()?;
        Ok(Self {
            config,
            rng: SplitMix64::new(config.seed),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &ImuConfig {
        &self.config
    }

    /// The sample times `offset + k / rate` that cover `[start_s, end_s]`:
    /// from the last one at or before `start_s` to the first one at or
    /// after `end_s`, in order.
    pub fn sample_times(
        &self,
        start_s: f64,
        end_s: f64,
    ) -> Result<impl Iterator<Item = f64> + use<>, ImuError> {
        if !(start_s.is_finite() && end_s.is_finite() && start_s <= end_s) {
            return Err(ImuError::InvalidSpan { start_s, end_s });
        }
        let (rate_hz, offset_s) = (self.config.rate_hz, self.config.time_offset_s);
        let at = move |k: f64| offset_s + k / rate_hz;
        // Rounding can put the tick one step off either way: step until it
        // brackets.
        let mut first = ((start_s - offset_s) * rate_hz).floor();
        while at(first) > start_s {
            first -= 1.0;
        }
        let mut last = ((end_s - offset_s) * rate_hz).ceil();
        while at(last) < end_s {
            last += 1.0;
        }
        let count = (last - first) as u64 + 1;
        Ok((0..count).map(move |index| at(first + index as f64)))
    }

    /// The reading at `t_s` of an IMU sensing `truth`: bias and noise added.
    pub fn sample(&mut self, t_s: f64, truth: &ImuTruth) -> ImuSample {
        let config = self.config;
        let mut gyro_rad_per_s = truth.body_rate_rad_per_s;
        for (rate, bias) in gyro_rad_per_s.iter_mut().zip(config.gyro_bias_rad_per_s) {
            *rate += bias + config.gyro_noise_std_rad_per_s * self.rng.next_gaussian();
        }
        let roll_rad =
            truth.attitude.roll_rad + config.attitude_noise_std_rad * self.rng.next_gaussian();
        let pitch_rad =
            truth.attitude.pitch_rad + config.attitude_noise_std_rad * self.rng.next_gaussian();
        let accel_mps2 = truth.vertical_acceleration_mps2
            + config.accel_bias_mps2
            + config.accel_noise_std_mps2 * self.rng.next_gaussian();
        ImuSample {
            t_s,
            gyro_rad_per_s,
            roll_rad,
            pitch_rad,
            accel_mps2,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn truth() -> ImuTruth {
        ImuTruth {
            attitude: Attitude {
                roll_rad: 0.05,
                pitch_rad: -0.02,
                yaw_rad: 0.0,
            },
            body_rate_rad_per_s: [0.3, -0.1, 0.02],
            vertical_acceleration_mps2: -0.4,
        }
    }

    #[test]
    fn sample_times_cover_the_span_at_the_rate_with_the_offset() {
        let imu = Imu::new(ImuConfig {
            time_offset_s: 0.0013,
            ..ImuConfig::default()
        })
        .unwrap();
        let times: Vec<f64> = imu.sample_times(0.0, 2.0).unwrap().collect();
        assert!(times[0] <= 0.0 && times[0] > -0.005, "{}", times[0]);
        assert!(times[1] > 0.0);
        let last = times[times.len() - 1];
        assert!(last >= 2.0 && times[times.len() - 2] < 2.0, "{last}");
        for pair in times.windows(2) {
            assert!((pair[1] - pair[0] - 0.005).abs() < 1e-12);
        }
        for t_s in &times {
            let ticks = (t_s - 0.0013) * 200.0;
            assert!((ticks - ticks.round()).abs() < 1e-9, "{t_s}");
        }
        // A tick exactly on the span's ends is taken once.
        let aligned = Imu::new(ImuConfig::default()).unwrap();
        let times: Vec<f64> = aligned.sample_times(0.0, 1.0).unwrap().collect();
        assert_eq!(times.len(), 201);
        assert_eq!((times[0], times[200]), (0.0, 1.0));
        assert!(aligned.sample_times(1.0, 0.0).is_err());
        assert!(aligned.sample_times(f64::NAN, 1.0).is_err());
    }

    #[test]
    fn an_ideal_imu_reads_the_truth_and_a_biased_one_adds_its_bias() {
        let mut ideal = Imu::new(ImuConfig::default()).unwrap();
        let sample = ideal.sample(0.5, &truth());
        assert_eq!(sample.gyro_rad_per_s, truth().body_rate_rad_per_s);
        assert_eq!((sample.roll_rad, sample.pitch_rad), (0.05, -0.02));
        assert_eq!(sample.accel_mps2, -0.4);
        let mut biased = Imu::new(ImuConfig {
            gyro_bias_rad_per_s: [0.01, -0.02, 0.03],
            accel_bias_mps2: 0.05,
            ..ImuConfig::default()
        })
        .unwrap();
        let sample = biased.sample(0.5, &truth());
        assert!((sample.gyro_rad_per_s[1] - (-0.12)).abs() < 1e-15);
        assert!((sample.accel_mps2 - (-0.35)).abs() < 1e-15);
    }

    /// Over many samples the noise has its standard deviation and no mean,
    /// and the same seed repeats it.
    #[test]
    fn noise_has_its_standard_deviation_and_is_seeded() {
        let config = ImuConfig {
            gyro_noise_std_rad_per_s: 0.01,
            accel_noise_std_mps2: 0.2,
            attitude_noise_std_rad: 0.003,
            seed: 9,
            ..ImuConfig::default()
        };
        let mut imu = Imu::new(config).unwrap();
        let count = 20_000;
        let samples: Vec<ImuSample> = (0..count).map(|_| imu.sample(0.0, &truth())).collect();
        let stats = |values: Vec<f64>| {
            let mean = values.iter().sum::<f64>() / count as f64;
            let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / count as f64;
            (mean, variance.sqrt())
        };
        let (mean, std) = stats(samples.iter().map(|s| s.accel_mps2 + 0.4).collect());
        assert!(
            mean.abs() < 0.006 && (std / 0.2 - 1.0).abs() < 0.03,
            "{mean} {std}"
        );
        let (mean, std) = stats(samples.iter().map(|s| s.gyro_rad_per_s[2] - 0.02).collect());
        assert!(
            mean.abs() < 3e-4 && (std / 0.01 - 1.0).abs() < 0.03,
            "{mean} {std}"
        );
        let (mean, std) = stats(samples.iter().map(|s| s.roll_rad - 0.05).collect());
        assert!(
            mean.abs() < 1e-4 && (std / 0.003 - 1.0).abs() < 0.03,
            "{mean} {std}"
        );
        let mut again = Imu::new(config).unwrap();
        assert_eq!(again.sample(0.0, &truth()), samples[0]);
    }

    #[test]
    fn refuses_bad_configurations() {
        for config in [
            ImuConfig {
                rate_hz: -200.0,
                ..ImuConfig::default()
            },
            ImuConfig {
                rate_hz: f64::NAN,
                ..ImuConfig::default()
            },
            ImuConfig {
                gyro_noise_std_rad_per_s: -0.1,
                ..ImuConfig::default()
            },
            ImuConfig {
                accel_bias_mps2: f64::INFINITY,
                ..ImuConfig::default()
            },
            ImuConfig {
                gyro_bias_rad_per_s: [0.0, f64::NAN, 0.0],
                ..ImuConfig::default()
            },
        ] {
            assert!(Imu::new(config).is_err(), "{config:?}");
        }
    }
}
