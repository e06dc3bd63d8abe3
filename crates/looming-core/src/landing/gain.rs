//! The gain strategies at run time: one constant-divergence loop whose
//! gain a `GainStage` sets each sample, and the oscillation detector
//! beside it.
//!
//! The loop is `μ = K·e + ki·Σ e·dt` with `e = D* − D` (the PI law of
//! [`crate::control::PiController`] with the proportional part supplied
//! as a term, so that saturation and anti-windup act on the whole
//! command). Each sample with a measured divergence pushes `(D, μ)` into
//! the detector; a sample without one holds level flight (μ = 0) and
//! leaves the detector alone.

use libm::exp;

use crate::control::{ControlError, OutputLimits, PiController, PiGains};
use crate::estimation::StateAndCovariance;
use crate::oscillation::{OnsetCalibration, OscillationDetector};

use super::{AdaptiveGainConfig, ExponentialGainConfig, FixedGainConfig, ScheduledGainConfig};

/// A height derived from the loop's gain, for the estimator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeightObservation {
    /// The height (m).
    pub height_m: f64,
    /// Its variance (m²).
    pub var_m2: f64,
    /// The gain it came from (m/s).
    pub gain: f64,
}

impl HeightObservation {
    fn from_gain(calibration: &OnsetCalibration, gain: f64) -> Option<Self> {
        let height_m = calibration.height_m(gain);
        (height_m.is_finite() && height_m > 0.0).then(|| Self {
            height_m,
            var_m2: calibration.variance_m2(height_m),
            gain,
        })
    }
}

/// Where a gain strategy is.
#[derive(Debug, Clone, PartialEq)]
pub(super) enum GainStage {
    /// Fixed gain until the onset.
    Fixed {
        config: FixedGainConfig,
        elapsed_s: f64,
    },
    /// Adaptive gain; `locked` once the covariance first reached its
    /// set-point.
    Adaptive {
        config: AdaptiveGainConfig,
        log_gain: f64,
        locked: bool,
        since_observation_s: f64,
    },
    /// Exponential: the gain ramp at hover until the onset.
    Ramp {
        config: ExponentialGainConfig,
        elapsed_s: f64,
    },
    /// Exponential: hover with the reduced gain.
    Hover {
        config: ExponentialGainConfig,
        gain: f64,
        elapsed_s: f64,
    },
    /// Exponential: descent with `K_h·e^(D* t)`.
    Descent {
        config: ExponentialGainConfig,
        gain: f64,
        elapsed_s: f64,
    },
    /// Gain from the estimated height.
    Scheduled(ScheduledGainConfig),
}

/// What one sample of a gain strategy produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GainOutput {
    pub accel_mps2: f64,
    pub gain: f64,
    pub covariance: Option<f64>,
    pub observation: Option<HeightObservation>,
    /// The strategy is over (the fixed gain's onset): final landing.
    pub finished: bool,
}

/// The loop and its stage.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct GainLoop {
    pub stage: GainStage,
    pi: PiController,
    detector: OscillationDetector,
}

impl GainLoop {
    pub fn fixed(config: FixedGainConfig, limits: OutputLimits) -> Self {
        let stage = GainStage::Fixed {
            config,
            elapsed_s: 0.0,
        };
        Self::with(stage, config.ki, config.detector, limits)
    }

    pub fn adaptive(config: AdaptiveGainConfig, limits: OutputLimits) -> Self {
        let stage = GainStage::Adaptive {
            config,
            log_gain: libm::log(config.initial_gain),
            locked: false,
            since_observation_s: 0.0,
        };
        Self::with(stage, config.ki, config.detector, limits)
    }

    pub fn exponential(config: ExponentialGainConfig, limits: OutputLimits) -> Self {
        let stage = GainStage::Ramp {
            config,
            elapsed_s: 0.0,
        };
        Self::with(stage, config.ki, config.detector, limits)
    }

    pub fn scheduled(config: ScheduledGainConfig, limits: OutputLimits) -> Self {
        // No detector is consulted; the default one only records.
        let detector = crate::oscillation::OscillationConfig::default();
        Self::with(GainStage::Scheduled(config), config.ki, detector, limits)
    }

    fn with(
        stage: GainStage,
        ki: f64,
        detector: crate::oscillation::OscillationConfig,
        limits: OutputLimits,
    ) -> Self {
        Self {
            stage,
            pi: PiController::new(PiGains { kp: 0.0, ki }, limits),
            detector: OscillationDetector::clamped(detector),
        }
    }

    /// The phase this stage flies.
    pub fn phase(&self) -> super::Phase {
        match self.stage {
            GainStage::Ramp { .. } => super::Phase::GainRamp,
            GainStage::Hover { .. } => super::Phase::Hover,
            _ => super::Phase::ConstantDivergence,
        }
    }

    /// The set-point (1/s) and gain (m/s) of this sample, before the
    /// command.
    fn setpoint_and_gain(&self, estimate: &StateAndCovariance) -> (f64, f64) {
        match &self.stage {
            GainStage::Fixed { config, .. } => (config.setpoint_per_s, config.gain),
            GainStage::Adaptive {
                config, log_gain, ..
            } => {
                let error = self.adaptive_error(config);
                (
                    config.setpoint_per_s,
                    exp(*log_gain) * (1.0 - config.proportional * error),
                )
            }
            GainStage::Ramp { config, elapsed_s } => (
                0.0,
                config.initial_gain * exp(config.ramp_rate_per_s * elapsed_s),
            ),
            GainStage::Hover { gain, .. } => (0.0, *gain),
            GainStage::Descent {
                config,
                gain,
                elapsed_s,
            } => (
                config.setpoint_per_s,
                gain * exp(config.setpoint_per_s * elapsed_s),
            ),
            GainStage::Scheduled(config) => (
                config.setpoint_per_s,
                (config.gain_per_m * estimate.height_m).clamp(config.min_gain, config.max_gain),
            ),
        }
    }

    /// `clamp((c* − c)/|c*|, −1, 1)`; 0 until the window is full.
    fn adaptive_error(&self, config: &AdaptiveGainConfig) -> f64 {
        let setpoint = config.covariance_setpoint;
        self.detector
            .covariance()
            .map_or(0.0, |c| ((setpoint - c) / setpoint.abs()).clamp(-1.0, 1.0))
    }

    /// One sample over `dt_s`.
    pub fn update(
        &mut self,
        dt_s: f64,
        divergence_per_s: Option<f64>,
        estimate: &StateAndCovariance,
    ) -> Result<GainOutput, ControlError> {
        let (setpoint_per_s, gain) = self.setpoint_and_gain(estimate);
        let accel_mps2 = match divergence_per_s {
            Some(divergence_per_s) => {
                let error = setpoint_per_s - divergence_per_s;
                let accel_mps2 = self.pi.update_with_term(error, gain * error, dt_s)?;
                self.detector
                    .push(divergence_per_s, accel_mps2)
                    .map_err(|_| ControlError::NonFiniteInput {
                        input: "divergence",
                        value: divergence_per_s,
                    })?;
                accel_mps2
            }
            None => 0.0,
        };
        let covariance = self.detector.covariance();
        let oscillating = self.detector.is_oscillating();
        let mut observation = None;
        let mut finished = false;
        let mut next = None;
        match &mut self.stage {
            GainStage::Fixed { config, elapsed_s } => {
                *elapsed_s += dt_s;
                if oscillating && *elapsed_s >= config.arm_after_s {
                    observation = HeightObservation::from_gain(&config.calibration, gain);
                    finished = true;
                }
            }
            GainStage::Adaptive {
                config,
                log_gain,
                locked,
                since_observation_s,
            } => {
                let setpoint = config.covariance_setpoint;
                let error =
                    covariance.map_or(0.0, |c| ((setpoint - c) / setpoint.abs()).clamp(-1.0, 1.0));
                *log_gain = (*log_gain - config.adaptation_rate_per_s * error * dt_s)
                    .clamp(libm::log(config.min_gain), libm::log(config.max_gain));
                *locked |= covariance.is_some_and(|c| c <= setpoint);
                *since_observation_s += dt_s;
                if *locked && *since_observation_s >= config.observe_every_s {
                    *since_observation_s = 0.0;
                    observation = HeightObservation::from_gain(&config.calibration, exp(*log_gain));
                }
            }
            GainStage::Ramp { config, elapsed_s } => {
                *elapsed_s += dt_s;
                if oscillating {
                    observation = HeightObservation::from_gain(&config.calibration, gain);
                    next = Some(GainStage::Hover {
                        config: *config,
                        gain: config.reduction * gain,
                        elapsed_s: 0.0,
                    });
                }
            }
            GainStage::Hover {
                config,
                gain,
                elapsed_s,
            } => {
                *elapsed_s += dt_s;
                if *elapsed_s >= config.hover_s {
                    next = Some(GainStage::Descent {
                        config: *config,
                        gain: *gain,
                        elapsed_s: 0.0,
                    });
                }
            }
            GainStage::Descent { elapsed_s, .. } => *elapsed_s += dt_s,
            GainStage::Scheduled(_) => {}
        }
        if let Some(stage) = next {
            self.stage = stage;
            self.detector.reset();
        }
        Ok(GainOutput {
            accel_mps2,
            gain,
            covariance,
            observation,
            finished,
        })
    }
}
