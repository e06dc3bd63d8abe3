//! Prescribed vertical trajectories with exact height, velocity and
//! divergence — ground truth for the renderer and the vision tests.
//!
//! Conventions: height Z in m (> 0), Vz = dZ/dt in m/s (< 0 descending),
//! D = Vz / Z in 1/s (< 0 approaching), t in s from the start.
//!
//! - constant divergence: `Z = Z0 · e^(D t)`, `Vz = D · Z` (the paper's
//!   constant-divergence landing, §2.2);
//! - constant velocity: `Z = Z0 + V t`;
//! - oscillation: `Z = Z_mean + A sin(2π t / T)`, `Vz = (2π A / T) cos(2π t / T)`.
//!
//! Over a frame interval the mean divergence is exactly
//! `ln(Z(t1) / Z(t0)) / (t1 − t0)`, see [`mean_divergence_per_s`].
//!
//! A [`Flight`] adds what a hovering multirotor does on top of a height
//! profile: sideways [`Drift`] and attitude [`Wobble`], with the exact
//! attitude rates and body rates a simulated gyro measures.

use thiserror::Error;

mod flight;

pub use flight::{
    DEFAULT_PITCH_FREQUENCY_HZ, DEFAULT_ROLL_FREQUENCY_HZ, Drift, Flight, FlightState, Wobble,
};

/// Why a trajectory or a time on it was refused.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TrajectoryError {
    /// A parameter is out of range (not finite, height not positive, …).
    #[error("trajectory parameter {name} = {value} is out of range ({requirement})")]
    InvalidParameter {
        /// Parameter name, with its unit.
        name: &'static str,
        /// The rejected value.
        value: f64,
        /// What it must satisfy.
        requirement: &'static str,
    },
    /// At this time the trajectory is at or below the ground.
    #[error("at t = {t_s} s the height would be {height_m} m, not above the ground")]
    BelowGround {
        /// Time, s.
        t_s: f64,
        /// Height there, m.
        height_m: f64,
    },
    /// The time is not finite.
    #[error("time {t_s} s is not finite")]
    InvalidTime {
        /// The rejected time, s.
        t_s: f64,
    },
}

/// Height, vertical velocity and divergence at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrajectoryState {
    /// Height Z, m (> 0).
    pub height_m: f64,
    /// Vertical velocity Vz, m/s (< 0 descending).
    pub velocity_mps: f64,
    /// Divergence D = Vz / Z, 1/s (< 0 approaching).
    pub divergence_per_s: f64,
    /// Vertical acceleration d²Z/dt², m/s² (> 0 up).
    pub acceleration_mps2: f64,
}

/// A prescribed height profile.
///
/// # Examples
///
/// ```
/// use looming_sim::trajectory::Trajectory;
///
/// let landing = Trajectory::ConstantDivergence { height0_m: 2.0, divergence_per_s: -0.3 };
/// let state = landing.state_at(1.0)?;
/// assert!((state.height_m - 2.0 * (-0.3f64).exp()).abs() < 1e-12);
/// assert!((state.divergence_per_s + 0.3).abs() < 1e-12);
/// # Ok::<(), looming_sim::trajectory::TrajectoryError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trajectory {
    /// `Z = Z0 · e^(D t)`: constant divergence D.
    ConstantDivergence {
        /// Height at t = 0, m (> 0).
        height0_m: f64,
        /// Divergence, 1/s (< 0 approaching).
        divergence_per_s: f64,
    },
    /// `Z = Z0 + V t`: constant vertical velocity.
    ConstantVelocity {
        /// Height at t = 0, m (> 0).
        height0_m: f64,
        /// Vertical velocity, m/s (< 0 descending).
        velocity_mps: f64,
    },
    /// `Z = Z_mean + A sin(2π t / T)`.
    Oscillation {
        /// Mean height, m (> amplitude).
        mean_height_m: f64,
        /// Amplitude, m (≥ 0, < mean height).
        amplitude_m: f64,
        /// Period, s (> 0).
        period_s: f64,
    },
}

fn check(
    name: &'static str,
    value: f64,
    requirement: &'static str,
    ok: bool,
) -> Result<(), TrajectoryError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(TrajectoryError::InvalidParameter {
            name,
            value,
            requirement,
        })
    }
}

impl Trajectory {
    /// Checks the parameters (finite; heights positive; an oscillation that
    /// stays above the ground).
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        match *self {
            Self::ConstantDivergence {
                height0_m,
                divergence_per_s,
            } => {
                check("height0 (m)", height0_m, "> 0", height0_m > 0.0)?;
                check("divergence (1/s)", divergence_per_s, "finite", true)
            }
            Self::ConstantVelocity {
                height0_m,
                velocity_mps,
            } => {
                check("height0 (m)", height0_m, "> 0", height0_m > 0.0)?;
                check("velocity (m/s)", velocity_mps, "finite", true)
            }
            Self::Oscillation {
                mean_height_m,
                amplitude_m,
                period_s,
            } => {
                check("mean height (m)", mean_height_m, "> 0", mean_height_m > 0.0)?;
                check(
                    "amplitude (m)",
                    amplitude_m,
                    ">= 0 and < the mean height",
                    amplitude_m >= 0.0 && amplitude_m < mean_height_m,
                )?;
                check("period (s)", period_s, "> 0", period_s > 0.0)
            }
        }
    }

    /// Height, velocity and divergence at `t_s`; an error if the parameters
    /// are invalid or the height is not above the ground at that time.
    pub fn state_at(&self, t_s: f64) -> Result<TrajectoryState, TrajectoryError> {
        self.validate()?;
        if !t_s.is_finite() {
            return Err(TrajectoryError::InvalidTime { t_s });
        }
        let (height_m, velocity_mps, acceleration_mps2) = match *self {
            Self::ConstantDivergence {
                height0_m,
                divergence_per_s,
            } => {
                let height_m = height0_m * (divergence_per_s * t_s).exp();
                (
                    height_m,
                    divergence_per_s * height_m,
                    divergence_per_s * divergence_per_s * height_m,
                )
            }
            Self::ConstantVelocity {
                height0_m,
                velocity_mps,
            } => (height0_m + velocity_mps * t_s, velocity_mps, 0.0),
            Self::Oscillation {
                mean_height_m,
                amplitude_m,
                period_s,
            } => {
                let phase = core::f64::consts::TAU * t_s / period_s;
                let angular_frequency = core::f64::consts::TAU / period_s;
                (
                    mean_height_m + amplitude_m * phase.sin(),
                    core::f64::consts::TAU * amplitude_m / period_s * phase.cos(),
                    -angular_frequency * angular_frequency * amplitude_m * phase.sin(),
                )
            }
        };
        if !(height_m.is_finite() && height_m > 0.0 && velocity_mps.is_finite()) {
            return Err(TrajectoryError::BelowGround { t_s, height_m });
        }
        Ok(TrajectoryState {
            height_m,
            velocity_mps,
            divergence_per_s: velocity_mps / height_m,
            acceleration_mps2,
        })
    }
}

/// Mean divergence between two heights `dt_s` apart: `ln(Z1 / Z0) / dt`,
/// 1/s — what an ideal frame-pair measurement sees, since D = d(ln Z)/dt.
/// `None` unless both heights are positive and `dt_s > 0`.
pub fn mean_divergence_per_s(height_prev_m: f64, height_curr_m: f64, dt_s: f64) -> Option<f64> {
    let value = (height_curr_m / height_prev_m).ln() / dt_s;
    (height_prev_m > 0.0 && height_curr_m > 0.0 && dt_s > 0.0 && value.is_finite()).then_some(value)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    /// Velocity is the derivative of height, acceleration that of
    /// velocity, divergence their ratio.
    #[test]
    fn velocity_is_the_derivative_of_height() {
        let trajectories = [
            Trajectory::ConstantDivergence {
                height0_m: 3.0,
                divergence_per_s: -0.4,
            },
            Trajectory::ConstantVelocity {
                height0_m: 3.0,
                velocity_mps: -0.5,
            },
            Trajectory::Oscillation {
                mean_height_m: 2.0,
                amplitude_m: 0.5,
                period_s: 3.0,
            },
        ];
        let h = 1e-6;
        for trajectory in trajectories {
            for t_s in [0.0, 0.7, 2.3] {
                let state = trajectory.state_at(t_s).unwrap();
                let up = trajectory.state_at(t_s + h).unwrap().height_m;
                let down = trajectory.state_at(t_s - h).unwrap().height_m;
                let derivative = (up - down) / (2.0 * h);
                assert!(
                    (derivative - state.velocity_mps).abs() < 1e-6,
                    "{trajectory:?} at {t_s}"
                );
                let up = trajectory.state_at(t_s + h).unwrap().velocity_mps;
                let down = trajectory.state_at(t_s - h).unwrap().velocity_mps;
                let derivative = (up - down) / (2.0 * h);
                assert!(
                    (derivative - state.acceleration_mps2).abs() < 1e-6,
                    "{trajectory:?} at {t_s}"
                );
                assert!(
                    (state.divergence_per_s - state.velocity_mps / state.height_m).abs() < 1e-15
                );
            }
        }
    }

    #[test]
    fn constant_divergence_has_exact_interval_mean() {
        let trajectory = Trajectory::ConstantDivergence {
            height0_m: 1.0,
            divergence_per_s: -0.25,
        };
        let (a, b) = (
            trajectory.state_at(0.5).unwrap(),
            trajectory.state_at(0.5 + 1.0 / 30.0).unwrap(),
        );
        let mean = mean_divergence_per_s(a.height_m, b.height_m, 1.0 / 30.0).unwrap();
        assert!((mean + 0.25).abs() < 1e-12);
        assert_eq!(mean_divergence_per_s(0.0, 1.0, 0.1), None);
        assert_eq!(mean_divergence_per_s(1.0, 1.0, 0.0), None);
    }

    #[test]
    fn refuses_the_ground_and_bad_parameters() {
        let falling = Trajectory::ConstantVelocity {
            height0_m: 1.0,
            velocity_mps: -1.0,
        };
        assert!(falling.state_at(0.5).is_ok());
        assert!(matches!(
            falling.state_at(1.0),
            Err(TrajectoryError::BelowGround { .. })
        ));
        let too_wide = Trajectory::Oscillation {
            mean_height_m: 1.0,
            amplitude_m: 1.0,
            period_s: 1.0,
        };
        assert!(too_wide.validate().is_err());
        let nan = Trajectory::ConstantDivergence {
            height0_m: f64::NAN,
            divergence_per_s: -0.1,
        };
        assert!(nan.state_at(0.0).is_err());
        let ok = Trajectory::ConstantDivergence {
            height0_m: 1.0,
            divergence_per_s: -0.1,
        };
        assert!(ok.state_at(f64::INFINITY).is_err());
    }
}
