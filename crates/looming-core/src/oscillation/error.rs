//! Errors of the oscillation tools.

use core::fmt;

/// Why an oscillation tool refused its input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OscillationError {
    /// A parameter is out of its documented domain.
    InvalidConfig {
        /// Name of the parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
    /// A sample (divergence, command or gain) was NaN or infinite.
    NonFiniteSample {
        /// Which input.
        input: &'static str,
        /// Its value.
        value: f64,
    },
    /// The loop has neither delay nor lag: it never oscillates.
    NoCriticalGain,
    /// A calibration needs at least two points at different gains.
    TooFewCalibrationPoints {
        /// Points given.
        count: usize,
    },
}

impl fmt::Display for OscillationError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::InvalidConfig { parameter, value } => {
                write!(
                    f,
                    "oscillation parameter {parameter} = {value} is out of range"
                )
            }
            Self::NonFiniteSample { input, value } => {
                write!(
                    f,
                    "oscillation input {input} = {value} is not a finite number"
                )
            }
            Self::NoCriticalGain => write!(
                f,
                "the loop has no delay and no lag, so it never oscillates: no critical gain"
            ),
            Self::TooFewCalibrationPoints { count } => write!(
                f,
                "an onset calibration needs at least two onsets at different gains, got {count}"
            ),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for OscillationError {}
