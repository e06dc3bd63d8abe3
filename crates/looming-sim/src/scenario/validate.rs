//! Refusing impossible scenarios, with the key's path.

use super::{AttitudeDynamicsConfig, HeightGains, Scenario, SensorConfig, Strategy};

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML did not parse, a key is unknown, or a value is missing or
    /// of the wrong type (the message names the key and the line).
    #[error("{0}")]
    Parse(TomlError),
    /// `sensor.texture` names no built-in texture.
    #[error(
        "`sensor.texture` = {0:?} is not a built-in texture (fine, coarse, low-contrast, checker, grass, tiles, sand)"
    )]
    UnknownTexture(String),
    /// The `[sensor.imu]` settings are refused by the IMU.
    #[error("`sensor.imu`: {0}")]
    Imu(crate::imu::ImuError),
    /// `estimator_input = "imu"` without a `[sensor.imu]`.
    #[error("`estimator_input` = \"imu\" needs a `[sensor.imu]` table (an IMU in the loop)")]
    ImuInputWithoutImu,
    /// `[estimator] adaptive_noise` without a camera (only the vision
    /// reports a per-frame uncertainty).
    #[error(
        "`estimator.adaptive_noise` needs `[sensor] kind = \"camera\"`: only the vision reports a per-frame uncertainty"
    )]
    AdaptiveNoiseWithoutCamera,
    /// `[dither]` with a strategy that has no dithered phase.
    #[error(
        "`[dither]` acts only in constant-divergence and profile phases: strategy `{0}` has none"
    )]
    DitherWithoutDitheredPhase(&'static str),
    /// The `[estimator]` settings are refused by the estimator.
    #[error("`estimator`: {0}")]
    Estimator(looming_core::estimation::EkfError),
    /// The scenario is larger than a documented limit.
    #[error("{value:.0} {what} is more than the limit of {limit:.0}")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// How many the scenario asks for.
        value: f64,
        /// The limit.
        limit: f64,
    },
    /// A gain strategy's settings are refused.
    #[error("`strategy`: {0}")]
    Strategy(looming_core::oscillation::OscillationError),
    /// A value is out of its domain.
    #[error("`{key}` = {value} is impossible: {reason}")]
    Invalid {
        /// Dotted path of the key, e.g. `vehicle.height_m`.
        key: &'static str,
        /// The value found.
        value: f64,
        /// What it must be.
        reason: &'static str,
    },
}

/// A TOML error on one line (`line L, column C: message`), with the
/// snippet that shows where kept apart ([`TomlError::snippet`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TomlError {
    /// Line of the error (from 1), when the parser knows it.
    pub line: Option<usize>,
    /// Column of the error (from 1), when the parser knows it.
    pub column: Option<usize>,
    /// The parser's message, on one line.
    pub message: String,
    /// The offending line of the file and a caret under the column.
    snippet: String,
}

impl TomlError {
    /// The error `error` found in `text`.
    pub fn new(text: &str, error: &toml::de::Error) -> Self {
        let message = error
            .message()
            .lines()
            .map(str::trim)
            .filter(|line| !line.is_empty())
            .collect::<Vec<_>>()
            .join(" ");
        let Some(start) = error.span().map(|span| span.start.min(text.len())) else {
            return Self {
                line: None,
                column: None,
                message,
                snippet: String::new(),
            };
        };
        let before = &text[..start];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |index| index + 1);
        let column = before[line_start..].chars().count() + 1;
        let line_text = text[line_start..].lines().next().unwrap_or("");
        let snippet = format!(
            "{line:>5} | {line_text}\n      | {}^",
            " ".repeat(column - 1)
        );
        Self {
            line: Some(line),
            column: Some(column),
            message,
            snippet,
        }
    }

    /// The offending line and a caret (for `--verbose`); empty when the
    /// parser gave no position.
    pub fn snippet(&self) -> &str {
        &self.snippet
    }
}

impl core::fmt::Display for TomlError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match (self.line, self.column) {
            (Some(line), Some(column)) => {
                write!(f, "line {line}, column {column}: {}", self.message)
            }
            _ => f.write_str(&self.message),
        }
    }
}

/// Most sensor samples (camera frames, estimator steps) one run may take:
/// a run's trace holds one row per sample (about 180 bytes each), so this
/// bounds it to about 180 MB; 1,000,000 samples are 9 hours at 30 Hz.
pub const MAX_SAMPLES_PER_RUN: f64 = 1_000_000.0;

/// Most physics steps one run may take (`duration_s · physics_rate_hz`):
/// about a minute of integration.
pub const MAX_PHYSICS_STEPS_PER_RUN: f64 = 1e9;

/// Most `[[runs]]` one scenario may have (a sweep of many runs is
/// `looming sweep`).
pub const MAX_RUNS: usize = 1000;

/// Most samples over all runs of a scenario (every run's trace is kept
/// for the plot): about 900 MB of trace.
pub const MAX_TOTAL_SAMPLES: f64 = 5_000_000.0;

/// Most pixels of a simulated camera frame (4096 × 4096).
pub const MAX_FRAME_PIXELS: usize = 4096 * 4096;
/// Longest processing delay a sensor may have (samples).
pub const MAX_SENSOR_DELAY_SAMPLES: usize = 30;

fn check(
    key: &'static str,
    value: f64,
    ok: bool,
    reason: &'static str,
) -> Result<(), ScenarioError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ScenarioError::Invalid { key, value, reason })
    }
}

fn positive(key: &'static str, value: f64) -> Result<(), ScenarioError> {
    check(key, value, value > 0.0, "must be a finite number above 0")
}

fn non_negative(key: &'static str, value: f64) -> Result<(), ScenarioError> {
    check(
        key,
        value,
        value >= 0.0,
        "must be a finite number, 0 or above",
    )
}

fn negative(key: &'static str, value: f64) -> Result<(), ScenarioError> {
    check(
        key,
        value,
        value < 0.0,
        "must be below 0 (descending / approaching)",
    )
}

fn finite(key: &'static str, value: f64) -> Result<(), ScenarioError> {
    check(key, value, true, "must be a finite number")
}

fn height_gains(gains: &HeightGains) -> Result<(), ScenarioError> {
    non_negative("strategy.height_gains.kp", gains.kp)?;
    non_negative("strategy.height_gains.ki", gains.ki)?;
    non_negative("strategy.height_gains.kv", gains.kv)
}

fn validate_attitude(attitude: &AttitudeDynamicsConfig) -> Result<(), ScenarioError> {
    non_negative("vehicle.attitude.drift_mps", attitude.drift_mps)?;
    finite(
        "vehicle.attitude.drift_direction_deg",
        attitude.drift_direction_deg,
    )?;
    positive(
        "vehicle.attitude.velocity_gain_per_s",
        attitude.velocity_gain_per_s,
    )?;
    positive(
        "vehicle.attitude.attitude_time_constant_s",
        attitude.attitude_time_constant_s,
    )?;
    check(
        "vehicle.attitude.max_tilt_deg",
        attitude.max_tilt_deg,
        attitude.max_tilt_deg > 0.0 && attitude.max_tilt_deg < 90.0,
        "must be between 0 and 90 degrees",
    )?;
    check(
        "vehicle.attitude.wobble_deg",
        attitude.wobble_deg,
        (0.0..90.0).contains(&attitude.wobble_deg),
        "must be 0 or above and below 90 degrees",
    )?;
    positive("vehicle.attitude.wobble_roll_hz", attitude.wobble_roll_hz)?;
    positive("vehicle.attitude.wobble_pitch_hz", attitude.wobble_pitch_hz)?;
    non_negative("vehicle.attitude.gust_std_mps2", attitude.gust_std_mps2)?;
    positive(
        "vehicle.attitude.gust_correlation_time_s",
        attitude.gust_correlation_time_s,
    )
}

impl Scenario {
    /// Checks every value's domain; the error names the key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        positive("duration_s", self.duration_s)?;
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("physics_rate_hz", self.physics_rate_hz)?;
        check(
            "physics_rate_hz",
            self.physics_rate_hz,
            self.physics_rate_hz >= self.sample_rate_hz,
            "must be at least sample_rate_hz",
        )?;
        self.validate_size()?;
        non_negative("timing.jitter_std_s", self.timing.jitter_std_s)?;
        check(
            "sensor.delay_samples",
            self.sensor.delay_samples() as f64,
            self.sensor.delay_samples() <= MAX_SENSOR_DELAY_SAMPLES,
            "must be 0 to 30 samples",
        )?;
        let vehicle = &self.vehicle;
        positive("vehicle.height_m", vehicle.height_m)?;
        finite("vehicle.wind_mps", vehicle.wind_mps)?;
        finite("vehicle.velocity_mps", vehicle.velocity_mps)?;
        non_negative(
            "vehicle.actuator_time_constant_s",
            vehicle.actuator_time_constant_s,
        )?;
        non_negative("vehicle.drag_per_s", vehicle.drag_per_s)?;
        finite("vehicle.trim_bias_mps2", vehicle.trim_bias_mps2)?;
        if let Some(gusts) = &vehicle.gusts {
            non_negative("vehicle.gusts.std_mps2", gusts.std_mps2)?;
            positive("vehicle.gusts.correlation_time_s", gusts.correlation_time_s)?;
        }
        if let Some(attitude) = &vehicle.attitude {
            validate_attitude(attitude)?;
        }
        match &self.sensor {
            SensorConfig::Ideal {
                noise_std_per_s,
                noise_proportional,
                ..
            } => {
                non_negative("sensor.noise_std_per_s", *noise_std_per_s)?;
                non_negative("sensor.noise_proportional", *noise_proportional)?;
            }
            SensorConfig::Camera(camera) => {
                positive("sensor.width_px", camera.width_px as f64)?;
                positive("sensor.height_px", camera.height_px as f64)?;
                check(
                    "sensor.horizontal_fov_deg",
                    camera.horizontal_fov_deg,
                    camera.horizontal_fov_deg > 0.0 && camera.horizontal_fov_deg < 180.0,
                    "must be between 0 and 180 degrees",
                )?;
                positive("sensor.texture_width_m", camera.texture_width_m)?;
                non_negative("sensor.noise_std_gray", camera.noise_std_gray)?;
                non_negative("sensor.blur_sigma_px", camera.blur_sigma_px)?;
                non_negative(
                    "sensor.low_pass_time_constant_s",
                    camera.low_pass_time_constant_s,
                )?;
                if let Some(imu) = &camera.imu {
                    imu.validate().map_err(ScenarioError::Imu)?;
                }
                if camera
                    .texture
                    .parse::<crate::camera::TextureKind>()
                    .is_err()
                {
                    return Err(ScenarioError::UnknownTexture(camera.texture.clone()));
                }
            }
        }
        let has_imu = matches!(&self.sensor, SensorConfig::Camera(camera) if camera.imu.is_some());
        if self.estimator_input == super::EstimatorInput::Imu && !has_imu {
            return Err(ScenarioError::ImuInputWithoutImu);
        }
        if self.estimator.adaptive_noise && !matches!(self.sensor, SensorConfig::Camera(_)) {
            return Err(ScenarioError::AdaptiveNoiseWithoutCamera);
        }
        // The estimator checks its own settings.
        looming_core::estimation::Estimator::new(&self.estimator)
            .map_err(ScenarioError::Estimator)?;
        self.validate_strategy()?;
        if let Some(touchdown) = &self.touchdown {
            positive("touchdown.height_m", touchdown.height_m)?;
            check(
                "touchdown.velocity_mps",
                touchdown.velocity_mps,
                touchdown.velocity_mps <= 0.0,
                "must be 0 or below",
            )?;
            non_negative(
                "touchdown.velocity_gain_per_s",
                touchdown.velocity_gain_per_s,
            )?;
            non_negative(
                "touchdown.trim_decrease_rate_mps3",
                touchdown.trim_decrease_rate_mps3,
            )?;
        }
        if let Some(dither) = &self.dither {
            let undithered = match self.strategy {
                Strategy::OpenLoop { .. } => Some("open-loop"),
                Strategy::FixedGain { .. } => Some("fixed-gain"),
                Strategy::AdaptiveGain { .. } => Some("adaptive-gain"),
                Strategy::ExponentialGain { .. } => Some("exponential-gain"),
                Strategy::ScheduledGain { .. } => Some("scheduled-gain"),
                Strategy::ConstantDivergence { .. }
                | Strategy::ExcitationStart { .. }
                | Strategy::DivergenceStart { .. } => None,
            };
            if let Some(kind) = undithered {
                return Err(ScenarioError::DitherWithoutDitheredPhase(kind));
            }
            positive(
                "dither.divergence_amplitude_per_s",
                dither.divergence_amplitude_per_s,
            )?;
            positive("dither.frequency_hz", dither.frequency_hz)?;
            check(
                "dither.frequency_hz",
                dither.frequency_hz,
                dither.frequency_hz < 0.5 * self.sample_rate_hz,
                "must be below half the sample rate",
            )?;
        }
        for run in &self.runs {
            if let Some(height_m) = run.vehicle_height_m {
                positive("runs.vehicle_height_m", height_m)?;
            }
            if let Some(setpoint_per_s) = run.setpoint_per_s {
                negative("runs.setpoint_per_s", setpoint_per_s)?;
            }
        }
        Ok(())
    }

    /// The documented limits on a run's size (samples, physics steps,
    /// runs, camera pixels), checked before anything is allocated.
    fn validate_size(&self) -> Result<(), ScenarioError> {
        let samples = self.duration_s * self.sample_rate_hz;
        if samples > MAX_SAMPLES_PER_RUN {
            return Err(ScenarioError::TooLarge {
                what: "sensor samples per run (duration_s × sample_rate_hz)",
                value: samples,
                limit: MAX_SAMPLES_PER_RUN,
            });
        }
        let steps = self.duration_s * self.physics_rate_hz;
        if steps > MAX_PHYSICS_STEPS_PER_RUN {
            return Err(ScenarioError::TooLarge {
                what: "physics steps per run (duration_s × physics_rate_hz)",
                value: steps,
                limit: MAX_PHYSICS_STEPS_PER_RUN,
            });
        }
        if self.runs.len() > MAX_RUNS {
            return Err(ScenarioError::TooLarge {
                what: "[[runs]] (use `looming sweep` for many runs)",
                value: self.runs.len() as f64,
                limit: MAX_RUNS as f64,
            });
        }
        let total = samples * self.runs.len().max(1) as f64;
        if total > MAX_TOTAL_SAMPLES {
            return Err(ScenarioError::TooLarge {
                what: "sensor samples over all runs",
                value: total,
                limit: MAX_TOTAL_SAMPLES,
            });
        }
        if let SensorConfig::Camera(camera) = &self.sensor {
            let pixels = camera.width_px.saturating_mul(camera.height_px);
            if pixels > MAX_FRAME_PIXELS {
                return Err(ScenarioError::TooLarge {
                    what: "pixels per frame (sensor.width_px × sensor.height_px)",
                    value: pixels as f64,
                    limit: MAX_FRAME_PIXELS as f64,
                });
            }
        }
        Ok(())
    }

    fn validate_strategy(&self) -> Result<(), ScenarioError> {
        match &self.strategy {
            Strategy::OpenLoop { inputs } => {
                for input in inputs {
                    finite("strategy.inputs.amplitude_mps2", input.amplitude_mps2)?;
                    positive("strategy.inputs.period_s", input.period_s)?;
                    finite("strategy.inputs.phase_rad", input.phase_rad)?;
                }
                Ok(())
            }
            Strategy::ConstantDivergence {
                setpoint_per_s,
                kp,
                ki,
                accel_limit_mps2,
            } => {
                negative("strategy.setpoint_per_s", *setpoint_per_s)?;
                non_negative("strategy.kp", *kp)?;
                non_negative("strategy.ki", *ki)?;
                positive("strategy.accel_limit_mps2", *accel_limit_mps2)
            }
            Strategy::ExcitationStart {
                block_accel_mps2,
                block_duration_s,
                ramp_velocity_mps,
                height_gains: gains,
                accel_limit_mps2,
                ..
            } => {
                finite("strategy.block_accel_mps2", *block_accel_mps2)?;
                positive("strategy.block_duration_s", *block_duration_s)?;
                negative("strategy.ramp_velocity_mps", *ramp_velocity_mps)?;
                height_gains(gains)?;
                positive("strategy.accel_limit_mps2", *accel_limit_mps2)
            }
            Strategy::DivergenceStart {
                setpoint_per_s,
                kp,
                ki,
                duration_s,
                height_gains: gains,
                accel_limit_mps2,
            } => {
                negative("strategy.setpoint_per_s", *setpoint_per_s)?;
                non_negative("strategy.kp", *kp)?;
                non_negative("strategy.ki", *ki)?;
                positive("strategy.duration_s", *duration_s)?;
                height_gains(gains)?;
                positive("strategy.accel_limit_mps2", *accel_limit_mps2)
            }
            Strategy::FixedGain {
                accel_limit_mps2, ..
            }
            | Strategy::AdaptiveGain {
                accel_limit_mps2, ..
            }
            | Strategy::ExponentialGain {
                accel_limit_mps2, ..
            }
            | Strategy::ScheduledGain {
                accel_limit_mps2, ..
            } => {
                positive("strategy.accel_limit_mps2", *accel_limit_mps2)?;
                self.gain_strategy().map_err(ScenarioError::Strategy)?;
                Ok(())
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::scenario::{MAX_RUNS, Scenario, ScenarioError, SensorConfig, builtin};

    fn fig3_with(replace: &str, by: &str) -> String {
        builtin("fig3").unwrap().replacen(replace, by, 1)
    }

    #[test]
    fn a_dither_or_adaptive_noise_that_would_do_nothing_is_refused() {
        use crate::scenario::DitherConfig;
        let dither = DitherConfig {
            divergence_amplitude_per_s: 0.06,
            frequency_hz: 0.6,
        };
        // fig5 is open loop: no dithered phase.
        let mut open_loop = Scenario::from_toml(builtin("fig5").unwrap()).unwrap();
        open_loop.dither = Some(dither);
        let error = open_loop.validate().unwrap_err().to_string();
        assert!(error.contains("open-loop"), "{error}");
        let mut fixed_gain = Scenario::from_toml(builtin("fixed-gain").unwrap()).unwrap();
        fixed_gain.dither = Some(dither);
        assert!(matches!(
            fixed_gain.validate(),
            Err(ScenarioError::DitherWithoutDitheredPhase("fixed-gain"))
        ));
        let mut fig7_bias = Scenario::from_toml(builtin("fig7-bias").unwrap()).unwrap();
        assert!(fig7_bias.validate().is_ok());
        fig7_bias.dither = Some(DitherConfig {
            frequency_hz: 15.0,
            ..dither
        });
        let error = fig7_bias.validate().unwrap_err().to_string();
        assert!(error.contains("dither.frequency_hz"), "{error}");
        // fig3's sensor is ideal: no per-frame uncertainty.
        let mut ideal = Scenario::from_toml(builtin("fig3").unwrap()).unwrap();
        ideal.estimator.adaptive_noise = true;
        assert!(matches!(
            ideal.validate(),
            Err(ScenarioError::AdaptiveNoiseWithoutCamera)
        ));
    }

    #[test]
    fn unknown_key_is_named() {
        let text = fig3_with("[vehicle]", "[vehicle]\nheigth_m = 3.0");
        let error = Scenario::from_toml(&text).unwrap_err().to_string();
        assert!(error.contains("heigth_m"), "{error}");
    }

    #[test]
    fn missing_value_is_named() {
        let text = fig3_with("duration_s", "# duration_s");
        let error = Scenario::from_toml(&text).unwrap_err().to_string();
        assert!(error.contains("duration_s"), "{error}");
    }

    #[test]
    fn impossible_settings_are_named() {
        let scenario = Scenario::from_toml(builtin("fig3").unwrap()).unwrap();
        let mut negative_height = scenario.clone();
        negative_height.vehicle.height_m = -1.0;
        let error = negative_height.validate().unwrap_err().to_string();
        assert!(error.contains("vehicle.height_m"), "{error}");
        let mut zero_rate = scenario;
        zero_rate.sample_rate_hz = 0.0;
        let error = zero_rate.validate().unwrap_err().to_string();
        assert!(error.contains("sample_rate_hz"), "{error}");
    }

    #[test]
    fn attitude_and_imu_tables_are_checked() {
        let real = builtin("fig8-real").unwrap();
        assert!(Scenario::from_toml(real).is_ok());
        for (replace, by, named) in [
            (
                "wobble_deg = 5.0",
                "wobble_deg = 95.0",
                "vehicle.attitude.wobble_deg",
            ),
            (
                "max_tilt_deg = 15.0",
                "max_tilt_deg = 0.0",
                "vehicle.attitude.max_tilt_deg",
            ),
            (
                "attitude_time_constant_s = 0.1",
                "attitude_time_constant_s = -0.1",
                "vehicle.attitude.attitude_time_constant_s",
            ),
            ("drift_mps = 0.3", "drfit_mps = 0.3", "drfit_mps"),
            ("rate_hz = 200.0", "rate_hz = 0.0", "sensor.imu"),
            (
                "accel_bias_mps2 = 0.05",
                "accel_bais_mps2 = 0.05",
                "accel_bais_mps2",
            ),
        ] {
            let text = real.replacen(replace, by, 1);
            assert_ne!(text, real, "{replace}");
            let error = Scenario::from_toml(&text).unwrap_err().to_string();
            assert!(error.contains(named), "{replace}: {error}");
        }
    }

    #[test]
    fn imu_input_needs_an_imu() {
        let text = builtin("fig8").unwrap().replacen(
            "[vehicle]",
            "estimator_input = \"imu\"\n\n[vehicle]",
            1,
        );
        let error = Scenario::from_toml(&text).unwrap_err().to_string();
        assert!(error.contains("sensor.imu"), "{error}");
        let real = builtin("fig8-real").unwrap().replacen(
            "[vehicle]",
            "estimator_input = \"imu\"\n\n[vehicle]",
            1,
        );
        assert!(Scenario::from_toml(&real).is_ok());
    }

    #[test]
    fn sizes_beyond_the_limits_are_refused_up_front() {
        let fig3 = builtin("fig3").unwrap();
        for (key, value, named) in [
            ("duration_s", "1e9", "sensor samples per run"),
            ("physics_rate_hz", "1e12", "physics steps per run"),
        ] {
            let text = fig3
                .lines()
                .map(|line| {
                    if line.starts_with(&format!("{key} =")) {
                        format!("{key} = {value}")
                    } else {
                        line.to_owned()
                    }
                })
                .collect::<Vec<_>>()
                .join("\n");
            let error = Scenario::from_toml(&text).unwrap_err().to_string();
            assert!(
                error.contains(named) && error.contains("limit"),
                "{key}: {error}"
            );
        }
        let mut many = Scenario::from_toml(fig3).unwrap();
        let run = crate::scenario::RunOverride {
            name: "run".to_owned(),
            vehicle_height_m: None,
            setpoint_per_s: None,
            seed: None,
        };
        many.runs = vec![run; MAX_RUNS + 1];
        let error = many.validate().unwrap_err().to_string();
        assert!(
            error.contains("[[runs]]") && error.contains("1000"),
            "{error}"
        );
        let mut camera = Scenario::from_toml(builtin("fig6").unwrap()).unwrap();
        if let SensorConfig::Camera(sensor) = &mut camera.sensor {
            sensor.width_px = 100_000;
            sensor.height_px = 100_000;
        }
        let error = camera.validate().unwrap_err().to_string();
        assert!(error.contains("pixels per frame"), "{error}");
    }

    #[test]
    fn toml_errors_are_one_line_with_the_snippet_apart() {
        let text = builtin("fig3")
            .unwrap()
            .replacen("duration_s =", "duration_s = = ", 1);
        let error = Scenario::from_toml(&text).unwrap_err();
        let line = error.to_string();
        assert!(!line.contains('\n') && line.starts_with("line "), "{line}");
        let snippet = match &error {
            ScenarioError::Parse(toml_error) => toml_error.snippet().to_owned(),
            _ => String::new(),
        };
        assert!(snippet.contains("duration_s"), "{line}: {snippet}");
    }
}
