//! Errors of the flight loop.

use core::fmt;

use crate::control::ControlError;
use crate::estimation::EkfError;

/// Why a sample was refused. The estimator refuses before anything
/// changes; a controller error leaves the estimator stepped but holds no
/// new command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FlightError {
    /// The estimator refused the sample (see [`EkfError`]).
    Estimator {
        /// Time of the sample (s).
        t_s: f64,
        /// Why.
        source: EkfError,
    },
    /// The pilot refused the sample (see [`ControlError`]).
    Controller {
        /// Time of the sample (s).
        t_s: f64,
        /// Why.
        source: ControlError,
    },
    /// A loop setting is out of its domain.
    InvalidConfig {
        /// The setting.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
}

impl fmt::Display for FlightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Estimator { t_s, source } => write!(f, "estimator at t = {t_s} s: {source}"),
            Self::Controller { t_s, source } => write!(f, "controller at t = {t_s} s: {source}"),
            Self::InvalidConfig { parameter, value } => {
                write!(f, "`{parameter}` = {value} is out of its domain")
            }
        }
    }
}

/// The message already names the cause (handled once: no `source()`,
/// so that a chain printer does not repeat it).
#[cfg(feature = "std")]
impl std::error::Error for FlightError {}
