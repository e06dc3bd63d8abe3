//! Refusing impossible scenarios, with the key's path.

use super::{Scenario, Strategy};

/// Why a scenario was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ScenarioError {
    /// The TOML did not parse, a key is unknown, or a value is missing or
    /// of the wrong type (the message names the key and the line).
    #[error("{0}")]
    Parse(String),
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

fn positive(key: &'static str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::Invalid {
            key,
            value,
            reason: "must be a finite number above 0",
        })
    }
}

fn non_negative(key: &'static str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::Invalid {
            key,
            value,
            reason: "must be a finite number, 0 or above",
        })
    }
}

fn finite(key: &'static str, value: f64) -> Result<(), ScenarioError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::Invalid {
            key,
            value,
            reason: "must be a finite number",
        })
    }
}

impl Scenario {
    /// Checks every value's domain; the error names the key.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        positive("duration_s", self.duration_s)?;
        positive("sample_rate_hz", self.sample_rate_hz)?;
        positive("physics_rate_hz", self.physics_rate_hz)?;
        if self.physics_rate_hz < self.sample_rate_hz {
            return Err(ScenarioError::Invalid {
                key: "physics_rate_hz",
                value: self.physics_rate_hz,
                reason: "must be at least sample_rate_hz",
            });
        }
        positive("vehicle.height_m", self.vehicle.height_m)?;
        finite("vehicle.velocity_mps", self.vehicle.velocity_mps)?;
        non_negative("sensor.noise_std_per_s", self.sensor.noise_std_per_s)?;
        let estimator = &self.estimator;
        positive("estimator.height_m", estimator.height_m)?;
        finite("estimator.velocity_mps", estimator.velocity_mps)?;
        positive("estimator.var_height", estimator.var_height)?;
        positive("estimator.var_velocity", estimator.var_velocity)?;
        non_negative("estimator.accel_noise_var", estimator.accel_noise_var)?;
        positive(
            "estimator.divergence_noise_var",
            estimator.divergence_noise_var,
        )?;
        match &self.strategy {
            Strategy::OpenLoop { inputs } => {
                for input in inputs {
                    finite("strategy.inputs.amplitude_mps2", input.amplitude_mps2)?;
                    positive("strategy.inputs.period_s", input.period_s)?;
                    finite("strategy.inputs.phase_rad", input.phase_rad)?;
                }
            }
            Strategy::ConstantDivergence {
                setpoint_per_s,
                kp,
                ki,
                accel_limit_mps2,
            } => {
                finite("strategy.setpoint_per_s", *setpoint_per_s)?;
                non_negative("strategy.kp", *kp)?;
                non_negative("strategy.ki", *ki)?;
                positive("strategy.accel_limit_mps2", *accel_limit_mps2)?;
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::scenario::{Scenario, builtin};

    fn fig3_with(replace: &str, by: &str) -> String {
        builtin("fig3").unwrap_or_default().replacen(replace, by, 1)
    }

    #[test]
    fn unknown_key_is_named() {
        let text = fig3_with("[vehicle]", "[vehicle]\nheigth_m = 3.0");
        let error = Scenario::from_toml(&text).err().map(|e| e.to_string());
        assert!(
            error.as_deref().unwrap_or("").contains("heigth_m"),
            "{error:?}"
        );
    }

    #[test]
    fn missing_value_is_named() {
        let text = fig3_with("duration_s", "# duration_s");
        let error = Scenario::from_toml(&text).err().map(|e| e.to_string());
        assert!(
            error.as_deref().unwrap_or("").contains("duration_s"),
            "{error:?}"
        );
    }

    #[test]
    fn impossible_settings_are_named() {
        let scenario = Scenario::from_toml(builtin("fig3").unwrap_or_default());
        let Ok(scenario) = scenario else {
            unreachable!("fig3 is valid")
        };
        let mut negative_height = scenario.clone();
        negative_height.vehicle.height_m = -1.0;
        let error = negative_height.validate().err().map(|e| e.to_string());
        assert!(
            error.as_deref().unwrap_or("").contains("vehicle.height_m"),
            "{error:?}"
        );
        let mut zero_rate = scenario;
        zero_rate.sample_rate_hz = 0.0;
        let error = zero_rate.validate().err().map(|e| e.to_string());
        assert!(
            error.as_deref().unwrap_or("").contains("sample_rate_hz"),
            "{error:?}"
        );
    }
}
