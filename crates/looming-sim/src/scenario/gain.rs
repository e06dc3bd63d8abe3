//! The gain strategies of a scenario: the loop model of its own vehicle,
//! sensor and rate, and the core's strategy with the defaults that model
//! gives (the detector's delay, the onset calibration).

use looming_core::landing::{
    AdaptiveGainConfig, ExponentialGainConfig, FixedGainConfig, LandingStrategy,
    ScheduledGainConfig,
};
use looming_core::oscillation::{LoopModel, OnsetCalibration, OscillationConfig, OscillationError};

use super::{Scenario, SensorConfig, Strategy};

/// Relative standard deviation of a height from the loop model's
/// calibration when the scenario gives none (5 %: what the hover tests of
/// `docs/oscillation.md` show for an uncalibrated vehicle).
pub const MODEL_CALIBRATION_RELATIVE_STD: f64 = 0.05;

impl Scenario {
    /// The linearised loop of this scenario ([`LoopModel`]): the camera's
    /// frame pair and command hold (`(delay_samples + 1)·T`, T the sample
    /// period) or the ideal sensor's instantaneous sample and hold
    /// (`(delay_samples + ½)·T`), the vehicle's actuator lag and the
    /// flight loop's low-pass on the divergence.
    pub fn loop_model(&self) -> Result<LoopModel, OscillationError> {
        let period_s = 1.0 / self.sample_rate_hz;
        let delay_samples = self.sensor.delay_samples() as f64;
        let delay_s = match self.sensor {
            SensorConfig::Ideal { .. } => (delay_samples + 0.5) * period_s,
            SensorConfig::Camera(_) => (delay_samples + 1.0) * period_s,
        };
        LoopModel::new(
            delay_s,
            &[
                self.vehicle.actuator_time_constant_s,
                self.sensor.low_pass_time_constant_s(),
            ],
        )
    }

    /// The detector a gain strategy runs: `given`, or the default with
    /// its delay at half the loop's oscillation period.
    fn detector(
        &self,
        given: Option<OscillationConfig>,
    ) -> Result<OscillationConfig, OscillationError> {
        match given {
            Some(config) => Ok(config),
            None => Ok(OscillationConfig {
                delay_samples: self
                    .loop_model()?
                    .half_period_samples(1.0 / self.sample_rate_hz)?,
                ..OscillationConfig::default()
            }),
        }
    }

    /// The height calibration a gain strategy uses: `given`, or the loop
    /// model's `Z = K/g_c` at [`MODEL_CALIBRATION_RELATIVE_STD`].
    fn calibration(
        &self,
        given: Option<OnsetCalibration>,
    ) -> Result<OnsetCalibration, OscillationError> {
        match given {
            Some(calibration) => Ok(calibration),
            None => {
                OnsetCalibration::from_model(&self.loop_model()?, MODEL_CALIBRATION_RELATIVE_STD)
            }
        }
    }

    /// The core's strategy for a gain strategy, checked; `None` for the
    /// paper's strategies and the open loop.
    pub fn gain_strategy(&self) -> Result<Option<LandingStrategy>, OscillationError> {
        let strategy = match self.strategy {
            Strategy::FixedGain {
                setpoint_per_s,
                gain,
                ki,
                detector,
                calibration,
                arm_after_s,
                ..
            } => {
                let config = FixedGainConfig {
                    setpoint_per_s,
                    gain,
                    ki,
                    detector: self.detector(detector)?,
                    calibration: self.calibration(calibration)?,
                    arm_after_s,
                };
                config.validate()?;
                LandingStrategy::FixedGain(config)
            }
            Strategy::AdaptiveGain {
                setpoint_per_s,
                initial_gain,
                ki,
                covariance_setpoint,
                adaptation_rate_per_s,
                proportional,
                min_gain,
                max_gain,
                observe_every_s,
                detector,
                calibration,
                ..
            } => {
                let config = AdaptiveGainConfig {
                    setpoint_per_s,
                    initial_gain,
                    ki,
                    covariance_setpoint,
                    adaptation_rate_per_s,
                    proportional,
                    min_gain,
                    max_gain,
                    detector: self.detector(detector)?,
                    calibration: self.calibration(calibration)?,
                    observe_every_s,
                };
                config.validate()?;
                LandingStrategy::AdaptiveGain(config)
            }
            Strategy::ExponentialGain {
                setpoint_per_s,
                initial_gain,
                ramp_rate_per_s,
                reduction,
                hover_s,
                ki,
                detector,
                calibration,
                ..
            } => {
                let config = ExponentialGainConfig {
                    setpoint_per_s,
                    initial_gain,
                    ramp_rate_per_s,
                    reduction,
                    hover_s,
                    ki,
                    detector: self.detector(detector)?,
                    calibration: self.calibration(calibration)?,
                };
                config.validate()?;
                LandingStrategy::ExponentialGain(config)
            }
            Strategy::ScheduledGain {
                setpoint_per_s,
                gain_per_m,
                ki,
                min_gain,
                max_gain,
                ..
            } => {
                let config = ScheduledGainConfig {
                    setpoint_per_s,
                    gain_per_m,
                    ki,
                    min_gain,
                    max_gain,
                };
                config.validate()?;
                LandingStrategy::ScheduledGain(config)
            }
            Strategy::OpenLoop { .. }
            | Strategy::ConstantDivergence { .. }
            | Strategy::ExcitationStart { .. }
            | Strategy::DivergenceStart { .. } => return Ok(None),
        };
        Ok(Some(strategy))
    }
}
