//! Refusing impossible scenarios, with the key's path.

use super::{AttitudeDynamicsConfig, HeightGains, Scenario, SensorConfig, Strategy};

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML did not parse, a key is unknown, or a value is missing or
    /// of the wrong type (the message names the key and the line).
    #[error("{0}")]
    Parse(String),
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
    /// The `[estimator]` settings are refused by the estimator.
    #[error("`estimator`: {0}")]
    Estimator(looming_core::estimation::EkfError),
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
        let vehicle = &self.vehicle;
        positive("vehicle.height_m", vehicle.height_m)?;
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
                noise_std_per_s, ..
            } => non_negative("sensor.noise_std_per_s", *noise_std_per_s)?,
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
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::scenario::{Scenario, builtin};

    fn fig3_with(replace: &str, by: &str) -> String {
        builtin("fig3").unwrap().replacen(replace, by, 1)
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
}
