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

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
mod tests {
    use super::*;
    use crate::estimation::Covariance2;
    use crate::landing::Phase;
    use crate::oscillation::OscillationConfig;

    const LIMITS: OutputLimits = OutputLimits::symmetric(5.0);

    fn calibration() -> OnsetCalibration {
        OnsetCalibration {
            slope_s: 2.0,
            offset_m: 0.1,
            relative_std: 0.05,
        }
    }

    fn at(height_m: f64) -> StateAndCovariance {
        StateAndCovariance {
            height_m,
            velocity_mps: -0.3,
            covariance: Covariance2::diagonal(0.1, 0.1),
        }
    }

    fn fixed() -> FixedGainConfig {
        FixedGainConfig {
            setpoint_per_s: -0.3,
            gain: 0.8,
            ki: 0.0,
            detector: OscillationConfig::default(),
            calibration: calibration(),
            arm_after_s: 0.0,
        }
    }

    fn adaptive() -> AdaptiveGainConfig {
        AdaptiveGainConfig {
            setpoint_per_s: -0.3,
            initial_gain: 0.6,
            ki: 0.0,
            covariance_setpoint: -0.01,
            adaptation_rate_per_s: 0.5,
            proportional: 0.5,
            min_gain: 0.1,
            max_gain: 5.0,
            detector: OscillationConfig::default(),
            calibration: calibration(),
            observe_every_s: 1.0,
        }
    }

    fn exponential() -> ExponentialGainConfig {
        ExponentialGainConfig {
            setpoint_per_s: -0.2,
            initial_gain: 0.3,
            ramp_rate_per_s: 0.4,
            reduction: 0.5,
            hover_s: 1.0,
            ki: 0.0,
            detector: OscillationConfig::default(),
            calibration: calibration(),
        }
    }

    #[test]
    fn each_stage_has_its_setpoint_gain_and_phase() {
        let close = |(s, g): (f64, f64), (t, h): (f64, f64)| {
            assert!(
                (s - t).abs() < 1e-12 && (g - h).abs() < 1e-12,
                "{s} {g} vs {t} {h}"
            );
        };
        let fixed = GainLoop::fixed(fixed(), LIMITS);
        close(fixed.setpoint_and_gain(&at(2.0)), (-0.3, 0.8));
        assert_eq!(fixed.phase(), Phase::ConstantDivergence);
        // Adaptive, before its window is full: the initial gain.
        let adaptive = GainLoop::adaptive(adaptive(), LIMITS);
        close(adaptive.setpoint_and_gain(&at(2.0)), (-0.3, 0.6));
        let config = exponential();
        let mut exponential = GainLoop::exponential(config, LIMITS);
        assert_eq!(exponential.phase(), Phase::GainRamp);
        exponential.stage = GainStage::Ramp {
            config,
            elapsed_s: 2.0,
        };
        close(
            exponential.setpoint_and_gain(&at(2.0)),
            (0.0, 0.3 * (0.4f64 * 2.0).exp()),
        );
        exponential.stage = GainStage::Hover {
            config,
            gain: 0.7,
            elapsed_s: 0.0,
        };
        assert_eq!(exponential.phase(), Phase::Hover);
        close(exponential.setpoint_and_gain(&at(2.0)), (0.0, 0.7));
        exponential.stage = GainStage::Descent {
            config,
            gain: 0.7,
            elapsed_s: 1.5,
        };
        assert_eq!(exponential.phase(), Phase::ConstantDivergence);
        close(
            exponential.setpoint_and_gain(&at(2.0)),
            (-0.2, 0.7 * (-0.2f64 * 1.5).exp()),
        );
        let scheduled = GainLoop::scheduled(
            ScheduledGainConfig {
                setpoint_per_s: -0.3,
                gain_per_m: 0.5,
                ki: 0.0,
                min_gain: 0.2,
                max_gain: 1.0,
            },
            LIMITS,
        );
        close(scheduled.setpoint_and_gain(&at(1.2)), (-0.3, 0.6));
        close(scheduled.setpoint_and_gain(&at(0.1)), (-0.3, 0.2));
        close(scheduled.setpoint_and_gain(&at(10.0)), (-0.3, 1.0));
    }

    /// `μ = K·(D* − D)` with ki = 0; level flight without a measurement.
    #[test]
    fn the_command_is_the_gain_times_the_error() {
        let mut fixed = GainLoop::fixed(fixed(), LIMITS);
        let out = fixed.update(0.05, Some(-0.1), &at(2.0)).unwrap();
        assert!(
            (out.accel_mps2 - 0.8 * (-0.3 + 0.1)).abs() < 1e-12,
            "{out:?}"
        );
        assert_eq!(out.gain, 0.8);
        assert_eq!(fixed.update(0.05, None, &at(2.0)).unwrap().accel_mps2, 0.0);
    }

    /// A height only where the calibration gives a positive one.
    #[test]
    fn a_height_from_the_gain_only_when_positive() {
        let observation = HeightObservation::from_gain(&calibration(), 1.0).unwrap();
        assert!((observation.height_m - 2.1).abs() < 1e-12);
        assert!((observation.var_m2 - (0.05f64 * 2.1).powi(2)).abs() < 1e-12);
        assert_eq!(observation.gain, 1.0);
        assert_eq!(HeightObservation::from_gain(&calibration(), -0.05), None);
        assert_eq!(HeightObservation::from_gain(&calibration(), f64::NAN), None);
    }

    /// Once the detector has a covariance c, the adaptive gain is
    /// `e^(log K)·(1 − p·err)` with `err = clamp((c* − c)/|c*|, −1, 1)`,
    /// and each sample moves log K by `−rate·err·dt`.
    #[test]
    fn the_adaptive_gain_follows_the_covariance_error() {
        let config = adaptive();
        let mut adaptive = GainLoop::adaptive(config, LIMITS);
        let dt_s = 1.0 / 30.0;
        let mut k = 0;
        while adaptive.detector.covariance().is_none() {
            let t_s = f64::from(k) * dt_s;
            let d = -0.3 + 0.05 * (core::f64::consts::TAU * t_s).sin();
            adaptive.update(dt_s, Some(d), &at(2.0)).unwrap();
            k += 1;
            assert!(k < 1000, "the window never filled");
        }
        let c = adaptive.detector.covariance().unwrap();
        let error =
            ((config.covariance_setpoint - c) / config.covariance_setpoint.abs()).clamp(-1.0, 1.0);
        assert!((adaptive.adaptive_error(&config) - error).abs() < 1e-12);
        let GainStage::Adaptive { log_gain, .. } = adaptive.stage else {
            unreachable!()
        };
        let (_, gain) = adaptive.setpoint_and_gain(&at(2.0));
        assert!((gain - log_gain.exp() * (1.0 - 0.5 * error)).abs() < 1e-12);
        adaptive.update(dt_s, Some(-0.3), &at(2.0)).unwrap();
        let c = adaptive.detector.covariance().unwrap();
        let error =
            ((config.covariance_setpoint - c) / config.covariance_setpoint.abs()).clamp(-1.0, 1.0);
        let GainStage::Adaptive { log_gain: next, .. } = adaptive.stage else {
            unreachable!()
        };
        assert!((next - (log_gain - 0.5 * error * dt_s)).abs() < 1e-12);
    }

    /// A divergence oscillating at 1.5 Hz around −0.3 1/s, sample `k` at
    /// 30 Hz: anti-phase with itself 10 samples earlier, so the default
    /// detector (past divergence, delay 10) reports an oscillation once its
    /// window is full.
    fn oscillating(k: u32) -> f64 {
        -0.3 + 0.05 * (core::f64::consts::TAU * f64::from(k) / 20.0).sin()
    }

    const DT_S: f64 = 1.0 / 30.0;

    #[test]
    fn the_fixed_gain_finishes_at_the_first_onset_once_armed() {
        let config = FixedGainConfig {
            arm_after_s: 2.0,
            ..fixed()
        };
        let mut fixed = GainLoop::fixed(config, LIMITS);
        let mut seen_before_arming = false;
        for k in 0..300 {
            let out = fixed.update(DT_S, Some(oscillating(k)), &at(2.0)).unwrap();
            let elapsed_s = f64::from(k + 1) * DT_S;
            if out.finished {
                assert!(elapsed_s >= 2.0 - 1e-9, "finished at {elapsed_s} s");
                assert!(seen_before_arming, "the onset came only after arming");
                assert_eq!(
                    out.observation,
                    HeightObservation::from_gain(&calibration(), 0.8)
                );
                return;
            }
            seen_before_arming |= fixed.detector.is_oscillating();
        }
        panic!("never finished");
    }

    #[test]
    fn the_ramp_stops_at_the_onset_hovers_then_descends() {
        let config = exponential();
        let mut ramp = GainLoop::exponential(config, LIMITS);
        let mut k = 0;
        let onset_gain = loop {
            let out = ramp.update(DT_S, Some(oscillating(k)), &at(2.0)).unwrap();
            let expected = 0.3 * (0.4 * f64::from(k) * DT_S).exp();
            assert!(
                (out.gain - expected).abs() < 1e-9,
                "{} vs {expected}",
                out.gain
            );
            k += 1;
            if ramp.phase() == Phase::Hover {
                assert_eq!(
                    out.observation,
                    HeightObservation::from_gain(&calibration(), out.gain)
                );
                break out.gain;
            }
            assert_eq!(out.observation, None);
            assert!(k < 600, "no onset");
        };
        let GainStage::Hover { gain, .. } = ramp.stage else {
            unreachable!()
        };
        assert!((gain - 0.5 * onset_gain).abs() < 1e-12);
        // hover_s = 1 s later: the descent with that gain.
        for n in 0..30 {
            assert_eq!(ramp.phase(), Phase::Hover, "sample {n} of the hover");
            ramp.update(DT_S, Some(-0.3), &at(2.0)).unwrap();
        }
        ramp.update(DT_S, Some(-0.3), &at(2.0)).unwrap();
        let GainStage::Descent { gain: descent, .. } = ramp.stage else {
            unreachable!("{:?}", ramp.stage)
        };
        assert_eq!(descent, gain);
        // Then K_h·e^(D* t): the gain falls with the descent's time.
        for n in 0..10 {
            let out = ramp.update(DT_S, Some(-0.2), &at(2.0)).unwrap();
            let expected = gain * (-0.2 * f64::from(n) * DT_S).exp();
            assert!(
                (out.gain - expected).abs() < 1e-12,
                "{} vs {expected}",
                out.gain
            );
        }
    }

    #[test]
    fn the_adaptive_gain_observes_the_height_every_period_once_locked() {
        let config = AdaptiveGainConfig {
            covariance_setpoint: -1e-4,
            ..adaptive()
        };
        let mut adaptive = GainLoop::adaptive(config, LIMITS);
        let (mut locked_at, mut observations) = (None, 0);
        for k in 0..300 {
            let out = adaptive
                .update(DT_S, Some(oscillating(k)), &at(2.0))
                .unwrap();
            let GainStage::Adaptive { locked, .. } = adaptive.stage else {
                unreachable!()
            };
            if locked && locked_at.is_none() {
                locked_at = Some(k);
            }
            if out.observation.is_some() {
                assert!(locked, "an observation before the lock");
                observations += 1;
            }
        }
        let locked_at = locked_at.expect("never locked");
        // One per second while locked (the first at the lock, the period
        // having run since the start).
        let seconds_locked = f64::from(300 - locked_at) * DT_S;
        assert!(
            (f64::from(observations) - seconds_locked).abs() <= 1.0,
            "{observations} observations in {seconds_locked} s locked"
        );
    }

    /// Every setting of the four gain configurations is checked against
    /// its domain, at the bound, and the refusal names it (the fixtures
    /// above are valid).
    #[test]
    fn gain_settings_are_checked_at_their_bounds() {
        let name = |result: Result<(), crate::oscillation::OscillationError>| match result {
            Err(crate::oscillation::OscillationError::InvalidConfig { parameter, .. }) => parameter,
            other => panic!("{other:?}"),
        };
        assert!(fixed().validate().is_ok() && adaptive().validate().is_ok());
        assert!(exponential().validate().is_ok());
        let fixed_cases: [(FixedGainConfig, &str); 6] = [
            (
                FixedGainConfig {
                    setpoint_per_s: 0.0,
                    ..fixed()
                },
                "setpoint_per_s",
            ),
            (
                FixedGainConfig {
                    setpoint_per_s: f64::NEG_INFINITY,
                    ..fixed()
                },
                "setpoint_per_s",
            ),
            (
                FixedGainConfig {
                    ki: -0.01,
                    ..fixed()
                },
                "ki",
            ),
            (
                FixedGainConfig {
                    gain: 0.0,
                    ..fixed()
                },
                "gain",
            ),
            (
                FixedGainConfig {
                    arm_after_s: -1.0,
                    ..fixed()
                },
                "arm_after_s",
            ),
            (
                FixedGainConfig {
                    gain: f64::NAN,
                    ..fixed()
                },
                "gain",
            ),
        ];
        for (config, parameter) in fixed_cases {
            assert_eq!(name(config.validate()), parameter, "{config:?}");
        }
        assert!(
            FixedGainConfig {
                ki: 0.0,
                arm_after_s: 0.0,
                ..fixed()
            }
            .validate()
            .is_ok()
        );
        let adaptive_cases: [(AdaptiveGainConfig, &str); 8] = [
            (
                AdaptiveGainConfig {
                    initial_gain: 0.0,
                    ..adaptive()
                },
                "initial_gain",
            ),
            (
                AdaptiveGainConfig {
                    covariance_setpoint: 0.0,
                    ..adaptive()
                },
                "covariance_setpoint",
            ),
            (
                AdaptiveGainConfig {
                    adaptation_rate_per_s: 0.0,
                    ..adaptive()
                },
                "adaptation_rate_per_s",
            ),
            (
                AdaptiveGainConfig {
                    proportional: 1.0,
                    ..adaptive()
                },
                "proportional",
            ),
            (
                AdaptiveGainConfig {
                    proportional: -0.1,
                    ..adaptive()
                },
                "proportional",
            ),
            (
                AdaptiveGainConfig {
                    min_gain: 0.0,
                    ..adaptive()
                },
                "min_gain",
            ),
            (
                AdaptiveGainConfig {
                    max_gain: 0.05,
                    ..adaptive()
                },
                "max_gain",
            ),
            (
                AdaptiveGainConfig {
                    observe_every_s: 0.0,
                    ..adaptive()
                },
                "observe_every_s",
            ),
        ];
        for (config, parameter) in adaptive_cases {
            assert_eq!(name(config.validate()), parameter, "{config:?}");
        }
        let exponential_cases: [(ExponentialGainConfig, &str); 5] = [
            (
                ExponentialGainConfig {
                    initial_gain: 0.0,
                    ..exponential()
                },
                "initial_gain",
            ),
            (
                ExponentialGainConfig {
                    ramp_rate_per_s: 0.0,
                    ..exponential()
                },
                "ramp_rate_per_s",
            ),
            (
                ExponentialGainConfig {
                    reduction: 0.0,
                    ..exponential()
                },
                "reduction",
            ),
            (
                ExponentialGainConfig {
                    reduction: 1.0,
                    ..exponential()
                },
                "reduction",
            ),
            (
                ExponentialGainConfig {
                    hover_s: -0.5,
                    ..exponential()
                },
                "hover_s",
            ),
        ];
        for (config, parameter) in exponential_cases {
            assert_eq!(name(config.validate()), parameter, "{config:?}");
        }
        let scheduled = ScheduledGainConfig {
            setpoint_per_s: -0.3,
            gain_per_m: 0.5,
            ki: 0.0,
            min_gain: 0.2,
            max_gain: 0.2,
        };
        assert!(scheduled.validate().is_ok());
        let scheduled_cases: [(ScheduledGainConfig, &str); 3] = [
            (
                ScheduledGainConfig {
                    gain_per_m: 0.0,
                    ..scheduled
                },
                "gain_per_m",
            ),
            (
                ScheduledGainConfig {
                    min_gain: 0.0,
                    ..scheduled
                },
                "min_gain",
            ),
            (
                ScheduledGainConfig {
                    max_gain: 0.1,
                    ..scheduled
                },
                "max_gain",
            ),
        ];
        for (config, parameter) in scheduled_cases {
            assert_eq!(name(config.validate()), parameter, "{config:?}");
        }
    }
}
