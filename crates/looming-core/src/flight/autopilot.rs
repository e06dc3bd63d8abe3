//! The loop itself (see the module docs of [`crate::flight`]).

use crate::estimation::{EkfError, Estimator, StepOutput};
use crate::filter::LowPass;

use super::{FlightError, Pilot, PilotCommand};

/// Settings of the loop that are not the estimator's or the pilot's.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct LoopConfig {
    /// Time constant of the low-pass filter on the divergence the pilot
    /// flies on (s, ≥ 0; 0 = the raw divergence); the estimator always
    /// takes the raw one. A camera's raw divergence:
    /// [`crate::filter::DIVERGENCE_LOW_PASS_S`], the project's default; an
    /// already filtered or logged one: 0.
    pub low_pass_time_constant_s: f64,
    /// The control step of the first sample (s, > 0), which has no
    /// previous sample to measure it from: the nominal sample period.
    pub first_step_s: f64,
}

impl Default for LoopConfig {
    /// No low-pass (the divergence is taken as given, e.g. from a log that
    /// is already filtered), a first step of 1/30 s.
    fn default() -> Self {
        Self {
            low_pass_time_constant_s: 0.0,
            first_step_s: 1.0 / 30.0,
        }
    }
}

impl LoopConfig {
    fn validate(&self) -> Result<(), FlightError> {
        let tau = self.low_pass_time_constant_s;
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(FlightError::InvalidConfig {
                parameter: "low_pass_time_constant_s",
                value: tau,
            });
        }
        let first = self.first_step_s;
        if !(first.is_finite() && first > 0.0) {
            return Err(FlightError::InvalidConfig {
                parameter: "first_step_s",
                value: first,
            });
        }
        Ok(())
    }
}

/// What one sample produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightStep {
    /// The divergence after the loop's filter (1/s), if measured: what the
    /// pilot flew on.
    pub divergence_per_s: Option<f64>,
    /// Whether the estimator used the sample's raw divergence (not in the
    /// touchdown phase).
    pub divergence_used: bool,
    /// The estimator's posterior at this sample.
    pub estimate: StepOutput,
    /// The acceleration-bias estimate and its variance (m/s², m²/s⁴), for
    /// the estimator that has one.
    pub accel_bias: Option<(f64, f64)>,
    /// The command to fly until the next sample.
    pub command: PilotCommand,
}

/// The flight loop: estimator, divergence filter and pilot.
///
/// # Examples
///
/// A constant-divergence landing fed by an ideal sensor:
///
/// ```
/// use looming_core::control::PiGains;
/// use looming_core::estimation::{Estimator, EstimatorConfig};
/// use looming_core::flight::{Autopilot, LoopConfig};
/// use looming_core::landing::{Lander, LandingConfig, LandingStrategy, TouchdownConfig};
/// use looming_core::model::DoubleIntegrator;
///
/// let estimator = Estimator::new(&EstimatorConfig { height_m: 3.0, ..Default::default() })?;
/// let lander = Lander::new(LandingConfig {
///     strategy: LandingStrategy::ConstantDivergence {
///         setpoint_per_s: -0.3,
///         gains: PiGains { kp: 2.0, ki: 0.0 },
///     },
///     touchdown: Some(TouchdownConfig::default()),
///     accel_limit_mps2: 5.0,
///     dither: None,
/// });
/// let config = LoopConfig { first_step_s: 0.02, ..LoopConfig::default() };
/// let mut autopilot = Autopilot::new(estimator, lander, config)?;
/// let mut vehicle = DoubleIntegrator::new(3.0, 0.0);
/// for k in 0..500 {
///     let t_s = k as f64 * 0.02;
///     let step = autopilot.on_sample(t_s, Some(vehicle.divergence_per_s()))?;
///     vehicle.step(step.command.accel_mps2, 0.02);
/// }
/// assert!(vehicle.height_m < 0.3);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Autopilot<P> {
    estimator: Estimator,
    pilot: P,
    config: LoopConfig,
    low_pass: LowPass,
    /// Time of the last accepted sample (s).
    last_t_s: Option<f64>,
    /// Time of the last measured divergence (s).
    last_measured_t_s: Option<f64>,
}

impl<P: Pilot> Autopilot<P> {
    /// A loop around `estimator` and `pilot`.
    pub fn new(estimator: Estimator, pilot: P, config: LoopConfig) -> Result<Self, FlightError> {
        config.validate()?;
        Ok(Self {
            estimator,
            pilot,
            config,
            low_pass: LowPass::new(config.low_pass_time_constant_s),
            last_t_s: None,
            last_measured_t_s: None,
        })
    }

    /// The estimator.
    pub fn estimator(&self) -> &Estimator {
        &self.estimator
    }

    /// The pilot.
    pub fn pilot(&self) -> &P {
        &self.pilot
    }

    /// The pilot, to change its input ([`super::ExternalInput::set`]).
    pub fn pilot_mut(&mut self) -> &mut P {
        &mut self.pilot
    }

    /// Replaces the acceleration held since the last sample by a measured
    /// one (m/s²): an accelerometer's mean over the interval that ends at
    /// the next sample, known only once that interval is over. Call it
    /// just before [`Self::on_sample`]; the next prediction then
    /// integrates what the vehicle did rather than what was commanded.
    pub fn hold_measured_input(&mut self, accel_mps2: f64) -> Result<(), FlightError> {
        self.estimator
            .hold_input(accel_mps2)
            .map_err(|source| FlightError::Estimator {
                t_s: self.last_t_s.unwrap_or(f64::NAN),
                source,
            })
    }

    /// One sample at `t_s` (s) with the raw divergence measured then (1/s),
    /// if any: filter, estimate, command, hold (the module docs give the
    /// rules). On an estimator error nothing changes.
    pub fn on_sample(
        &mut self,
        t_s: f64,
        raw_divergence_per_s: Option<f64>,
    ) -> Result<FlightStep, FlightError> {
        self.on_measurement(t_s, raw_divergence_per_s, None)
    }

    /// [`Self::on_sample`] with the divergence's standard error as the
    /// vision reports it (1/s, e.g. the pipeline's `uncertainty_per_s`),
    /// which an estimator with adaptive noise adds to its `r`
    /// ([`Estimator::step_with_uncertainty`]).
    pub fn on_measurement(
        &mut self,
        t_s: f64,
        raw_divergence_per_s: Option<f64>,
        uncertainty_per_s: Option<f64>,
    ) -> Result<FlightStep, FlightError> {
        let estimator_error = |source| FlightError::Estimator { t_s, source };
        // A non-finite divergence is refused, not filtered (the low-pass
        // would hold its last output and feed that as a measurement).
        if let Some(divergence_per_s) = raw_divergence_per_s
            && !divergence_per_s.is_finite()
        {
            return Err(estimator_error(EkfError::NonFiniteMeasurement {
                divergence_per_s,
            }));
        }
        let dt_s = match self.last_t_s {
            Some(last_t_s) => t_s - last_t_s,
            None => self.config.first_step_s,
        };
        let mut low_pass = self.low_pass;
        let since_s = self.last_measured_t_s.map_or(dt_s, |last| t_s - last);
        let divergence_per_s = raw_divergence_per_s.and_then(|raw| {
            let filtered = low_pass.update(raw, since_s);
            filtered.is_finite().then_some(filtered)
        });
        // The estimator takes the raw divergence: it is the filter, and its
        // measurement model (the divergence now) does not know the
        // low-pass's lag, which would bias its height (module docs).
        let divergence_used = self.pilot.trusts_vision();
        let used = raw_divergence_per_s.filter(|_| divergence_used);
        let estimate = self
            .estimator
            .step_with_uncertainty(t_s, used, uncertainty_per_s)
            .map_err(estimator_error)?;
        // The sample is accepted from here on.
        self.low_pass = low_pass;
        self.last_t_s = Some(t_s);
        if raw_divergence_per_s.is_some() {
            self.last_measured_t_s = Some(t_s);
        }
        let command = self
            .pilot
            .command(t_s, dt_s, divergence_per_s, &estimate.state)
            .map_err(|source| FlightError::Controller { t_s, source })?;
        let mut estimate = estimate;
        if let Some(observation) = command.height_observation {
            self.estimator
                .observe_height(observation.height_m, observation.var_m2)
                .map_err(estimator_error)?;
            estimate.state = self.estimator.state();
        }
        self.estimator
            .hold_input(command.accel_mps2)
            .map_err(estimator_error)?;
        Ok(FlightStep {
            divergence_per_s,
            divergence_used,
            estimate,
            accel_bias: self.estimator.accel_bias(),
            command,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::estimation::EstimatorConfig;
    use crate::flight::ExternalInput;

    fn autopilot() -> Autopilot<ExternalInput> {
        let estimator = Estimator::new(&EstimatorConfig {
            height_m: 2.0,
            ..EstimatorConfig::default()
        })
        .unwrap();
        let config = LoopConfig {
            low_pass_time_constant_s: 0.1,
            first_step_s: 0.05,
        };
        Autopilot::new(estimator, ExternalInput::default(), config).unwrap()
    }

    /// τ ≥ 0 and a first step > 0, both finite; anything else is refused
    /// with the setting's name.
    #[test]
    fn loop_settings_are_checked_at_their_bounds() {
        let estimator = || {
            Estimator::new(&EstimatorConfig {
                height_m: 2.0,
                ..EstimatorConfig::default()
            })
            .unwrap()
        };
        let with = |low_pass_time_constant_s, first_step_s| {
            let config = LoopConfig {
                low_pass_time_constant_s,
                first_step_s,
            };
            Autopilot::new(estimator(), ExternalInput::default(), config).map(|_| ())
        };
        assert!(with(0.0, 1e-3).is_ok());
        for (tau, first, name) in [
            (-0.1, 0.05, "low_pass_time_constant_s"),
            (f64::INFINITY, 0.05, "low_pass_time_constant_s"),
            (f64::NAN, 0.05, "low_pass_time_constant_s"),
            (0.1, 0.0, "first_step_s"),
            (0.1, -0.05, "first_step_s"),
            (0.1, f64::INFINITY, "first_step_s"),
        ] {
            assert!(
                matches!(with(tau, first), Err(FlightError::InvalidConfig { parameter, .. }) if parameter == name),
                "τ {tau}, first step {first}"
            );
        }
    }

    #[test]
    fn a_non_finite_divergence_is_refused_and_changes_nothing() {
        let mut flight = autopilot();
        flight.on_sample(0.0, Some(-0.1)).unwrap();
        let before = flight.clone();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(matches!(
                flight.on_sample(0.05, Some(bad)),
                Err(FlightError::Estimator {
                    source: EkfError::NonFiniteMeasurement { .. },
                    ..
                })
            ));
            assert_eq!(flight, before);
        }
    }

    #[test]
    fn the_low_pass_gain_comes_from_the_time_since_the_last_measurement() {
        let mut flight = autopilot();
        assert_eq!(
            flight.on_sample(0.0, Some(-0.2)).unwrap().divergence_per_s,
            Some(-0.2)
        );
        // A sample without a measurement, then one 0.1 s after the last.
        assert_eq!(flight.on_sample(0.05, None).unwrap().divergence_per_s, None);
        let filtered = flight
            .on_sample(0.1, Some(0.0))
            .unwrap()
            .divergence_per_s
            .unwrap();
        let alpha = 0.1 / (0.1 + 0.1);
        assert!(
            (filtered - (-0.2 + alpha * 0.2)).abs() < 1e-15,
            "{filtered}"
        );
    }

    #[test]
    fn the_estimator_predicts_with_the_command_held_since_the_last_sample() {
        let mut flight = autopilot();
        flight.pilot_mut().set(0.4);
        flight.on_sample(0.0, None).unwrap();
        flight.pilot_mut().set(-9.0);
        let state = flight.on_sample(0.5, None).unwrap().estimate.state;
        assert!((state.velocity_mps - 0.4 * 0.5).abs() < 1e-15);
        assert!((state.height_m - (2.0 + 0.5 * 0.4 * 0.25)).abs() < 1e-15);
    }

    /// A measured acceleration replaces the held command for the next
    /// prediction.
    #[test]
    fn a_measured_input_replaces_the_held_command() {
        let mut flight = autopilot();
        flight.pilot_mut().set(0.4);
        flight.on_sample(0.0, None).unwrap();
        flight.hold_measured_input(-0.2).unwrap();
        let state = flight.on_sample(0.5, None).unwrap().estimate.state;
        assert!((state.velocity_mps - (-0.2 * 0.5)).abs() < 1e-15);
        assert!(flight.hold_measured_input(f64::NAN).is_err());
    }

    /// The estimator gets the raw divergence and, with adaptive noise, the
    /// frame's own uncertainty; the pilot (and the step's report) gets the
    /// low-passed divergence.
    #[test]
    fn the_estimator_sees_the_raw_divergence_and_the_pilot_the_filtered() {
        let config = EstimatorConfig {
            height_m: 2.0,
            adaptive_noise: true,
            ..EstimatorConfig::default()
        };
        let loop_config = LoopConfig {
            low_pass_time_constant_s: 0.1,
            first_step_s: 0.05,
        };
        let mut flight = Autopilot::new(
            Estimator::new(&config).unwrap(),
            ExternalInput::default(),
            loop_config,
        )
        .unwrap();
        let mut reference = Estimator::new(&config).unwrap();
        let mut low_pass = LowPass::new(0.1);
        let u = 0.05;
        let mut previous_t_s = None;
        for (t_s, d) in [(1.0, -0.2), (1.05, -0.25), (1.1, -0.22)] {
            // The first sample's step is the configured first step.
            let dt_s = previous_t_s.map_or(0.05, |previous: f64| t_s - previous);
            previous_t_s = Some(t_s);
            let filtered = low_pass.update(d, dt_s);
            let want = reference
                .step_with_uncertainty(t_s, Some(d), Some(u))
                .unwrap();
            reference.hold_input(0.0).unwrap();
            let got = flight.on_measurement(t_s, Some(d), Some(u)).unwrap();
            assert_eq!(got.estimate, want, "t = {t_s}");
            assert_eq!(got.divergence_per_s, Some(filtered), "t = {t_s}");
            if t_s > 1.0 {
                assert_ne!(filtered, d);
            }
        }
    }

    #[test]
    fn an_external_pilot_always_trusts_vision_and_errors_read_well() {
        assert!(ExternalInput::default().trusts_vision());
        let error = FlightError::InvalidConfig {
            parameter: "first_step_s",
            value: 0.0,
        };
        assert_eq!(error.to_string(), "`first_step_s` = 0 is out of its domain");
        let error = FlightError::Estimator {
            t_s: 1.5,
            source: EkfError::NonFiniteTime { t_s: f64::NAN },
        };
        assert!(
            error.to_string().starts_with("estimator at t = 1.5 s: "),
            "{error}"
        );
    }
}
