//! Errors of the estimators.

use core::fmt;

/// Why an estimator refused a step. A refused step leaves the estimator's
/// state exactly as it was before the call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum EkfError {
    /// A timestamp was NaN or infinite.
    NonFiniteTime {
        /// The offending time (s).
        t_s: f64,
    },
    /// A timestamp was not later than the previous one.
    NonIncreasingTime {
        /// Time of the previous step (s).
        previous_t_s: f64,
        /// The offending time (s).
        t_s: f64,
    },
    /// The acceleration input was NaN or infinite.
    NonFiniteInput {
        /// The offending acceleration (m/s²).
        accel_mps2: f64,
    },
    /// The divergence measurement was NaN or infinite (a missing
    /// measurement is `None`, not NaN).
    NonFiniteMeasurement {
        /// The offending divergence (1/s).
        divergence_per_s: f64,
    },
    /// The height estimate reached zero or below, where `D = Vz/Z` and its
    /// Jacobian are undefined. Configure [`crate::estimation::EkfConfig::height_floor_m`]
    /// to clamp instead.
    HeightNotPositive {
        /// The offending height estimate (m).
        height_m: f64,
    },
    /// The update overflowed: the state is no longer finite (an input far
    /// out of range, e.g. a divergence of 1e308 1/s).
    StateNotFinite {
        /// The height estimate it gave (m).
        height_m: f64,
        /// The velocity estimate it gave (m/s).
        velocity_mps: f64,
    },
    /// The state covariance is no longer symmetric positive definite (or
    /// not finite).
    CovarianceNotPositiveDefinite {
        /// Height variance (m²).
        var_height: f64,
        /// Height–velocity covariance (m²/s).
        cov_height_velocity: f64,
        /// Velocity variance (m²/s²).
        var_velocity: f64,
    },
    /// A configuration value is out of its domain.
    InvalidConfig {
        /// Name of the offending parameter.
        parameter: &'static str,
        /// Its value.
        value: f64,
    },
}

impl EkfError {
    /// `Ok` when the updated state is `finite`, else
    /// [`EkfError::StateNotFinite`] with the height and velocity it gave:
    /// the one overflow check of every filter's update.
    pub(crate) fn check_finite_state(
        finite: bool,
        height_m: f64,
        velocity_mps: f64,
    ) -> Result<(), Self> {
        if finite {
            Ok(())
        } else {
            Err(Self::StateNotFinite {
                height_m,
                velocity_mps,
            })
        }
    }
}

impl fmt::Display for EkfError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::NonFiniteTime { t_s } => write!(f, "time {t_s} s is not a finite number"),
            Self::NonIncreasingTime { previous_t_s, t_s } => write!(
                f,
                "time {t_s} s does not increase (previous step at {previous_t_s} s)"
            ),
            Self::NonFiniteInput { accel_mps2 } => {
                write!(
                    f,
                    "acceleration input {accel_mps2} m/s² is not a finite number"
                )
            }
            Self::NonFiniteMeasurement { divergence_per_s } => {
                write!(
                    f,
                    "divergence {divergence_per_s} 1/s is not a finite number"
                )
            }
            Self::HeightNotPositive { height_m } if !height_m.is_finite() => write!(
                f,
                "height estimate {height_m} m is not a finite number: the step overflowed (an input far out of range?)"
            ),
            Self::HeightNotPositive { height_m } => write!(
                f,
                "height estimate {height_m:.4} m is not positive: divergence Vz/Z is undefined"
            ),
            Self::StateNotFinite {
                height_m,
                velocity_mps,
            } => write!(
                f,
                "the update overflowed (height {height_m:.3e} m, velocity {velocity_mps:.3e} m/s): an input far out of range?"
            ),
            // Four significant digits: enough to see which entry collapsed
            // or overflowed, short enough for one line.
            Self::CovarianceNotPositiveDefinite {
                var_height,
                cov_height_velocity,
                var_velocity,
            } => write!(
                f,
                "covariance (height variance {var_height:.3e} m², covariance {cov_height_velocity:.3e} m²/s, velocity variance {var_velocity:.3e} m²/s²) is not positive definite"
            ),
            Self::InvalidConfig { parameter, value } => {
                write!(f, "invalid {parameter}: {value}")
            }
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for EkfError {}

#[cfg(all(test, feature = "std"))]
mod tests {
    use super::*;

    #[test]
    fn messages_are_short_and_say_what_broke() {
        let collapsed = EkfError::CovarianceNotPositiveDefinite {
            var_height: 1.570_123_456_7e-23,
            cov_height_velocity: -2.0e-24,
            var_velocity: 0.0,
        }
        .to_string();
        assert!(
            collapsed.contains("height variance 1.570e-23 m²"),
            "{collapsed}"
        );
        assert!(collapsed.len() < 160, "{collapsed}");
        let overflowed = EkfError::HeightNotPositive { height_m: f64::NAN }.to_string();
        assert!(overflowed.contains("not a finite number"), "{overflowed}");
        let negative = EkfError::HeightNotPositive { height_m: -0.1 }.to_string();
        assert!(negative.contains("-0.1000 m is not positive"), "{negative}");
        let overflowed = EkfError::StateNotFinite {
            height_m: 4.96e307,
            velocity_mps: f64::INFINITY,
        }
        .to_string();
        assert_eq!(
            overflowed,
            "the update overflowed (height 4.960e307 m, velocity inf m/s): an input far out of range?"
        );
    }
}
