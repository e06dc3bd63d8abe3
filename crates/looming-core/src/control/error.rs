//! Errors of the controllers.

use core::fmt;

/// Why a controller refused an update. A refused update changes nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ControlError {
    /// A measurement, estimate or reference was NaN or infinite.
    NonFiniteInput {
        /// Which input.
        input: &'static str,
        /// Its value.
        value: f64,
    },
    /// The time step was not a positive finite number of seconds.
    InvalidTimeStep {
        /// The offending step (s).
        dt_s: f64,
    },
    /// A setting of the strategy is out of range (e.g. a dither with a
    /// zero frequency).
    InvalidSetting {
        /// Which setting.
        setting: &'static str,
        /// Its value.
        value: f64,
    },
}

impl fmt::Display for ControlError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFiniteInput { input, value } => {
                write!(
                    f,
                    "controller input {input} = {value} is not a finite number"
                )
            }
            Self::InvalidTimeStep { dt_s } => {
                write!(f, "controller time step {dt_s} s is not positive")
            }
            Self::InvalidSetting { setting, value } => {
                write!(f, "landing setting {setting} = {value} is out of range")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for ControlError {}

/// `Ok(value)` when finite.
pub(crate) fn finite(input: &'static str, value: f64) -> Result<f64, ControlError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ControlError::NonFiniteInput { input, value })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_input_and_its_value() {
        let input = ControlError::NonFiniteInput {
            input: "divergence",
            value: f64::NAN,
        };
        assert_eq!(
            input.to_string(),
            "controller input divergence = NaN is not a finite number"
        );
        let step = ControlError::InvalidTimeStep { dt_s: -0.5 };
        assert_eq!(
            step.to_string(),
            "controller time step -0.5 s is not positive"
        );
        let setting = ControlError::InvalidSetting {
            setting: "dither frequency_hz",
            value: 0.0,
        };
        assert_eq!(
            setting.to_string(),
            "landing setting dither frequency_hz = 0 is out of range"
        );
    }
}
