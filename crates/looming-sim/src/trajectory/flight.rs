//! Whole flights: a height profile with sideways drift and attitude
//! wobble, and everything a simulated camera and IMU need at any time.
//!
//! Frame: the world frame of [`crate::attitude`] — level, x and y
//! horizontal (the image's right and bottom at zero attitude), z down;
//! heights are measured up from the ground (Z > 0) as in the height
//! profiles.
//!
//! - Drift: constant horizontal velocity, `x = v_x t`, `y = v_y t` (m).
//! - Wobble: `roll = A_r sin(2π f_r t + φ_r)`, `pitch = A_p sin(2π f_p t +
//!   φ_p)`, `yaw = ψ̇ t` (rad). The default phases are φ_r = 0 and φ_p =
//!   π/2: roll starts level and rising, pitch starts at its maximum, so the
//!   two never cross zero together at t = 0. Default frequencies: 1.3 Hz
//!   roll, 0.9 Hz pitch (a hovering multirotor's attitude loop).
//!
//! Body rates are derived exactly from the angles and their rates
//! ([`Attitude::body_rates`], `[ω]× = Rᵀ dR/dt`), so integrating them
//! reproduces the attitude.

use super::{Trajectory, TrajectoryError, TrajectoryState, check};
use crate::attitude::{Attitude, AttitudeRates};
use crate::camera::CameraPose;
use crate::imu::ImuTruth;

/// Constant sideways velocity, m/s, along the world's x and y.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drift {
    /// Velocity along x (the level image's right), m/s.
    pub velocity_x_mps: f64,
    /// Velocity along y (the level image's bottom), m/s.
    pub velocity_y_mps: f64,
}

impl Drift {
    /// A drift of `speed_mps` towards `direction_rad`, measured from +x
    /// towards +y.
    pub fn from_speed(speed_mps: f64, direction_rad: f64) -> Self {
        let (sin, cos) = direction_rad.sin_cos();
        Self {
            velocity_x_mps: speed_mps * cos,
            velocity_y_mps: speed_mps * sin,
        }
    }
}

/// Sinusoidal roll and pitch, and a constant yaw rate (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wobble {
    /// Roll amplitude A_r, rad (≥ 0).
    pub roll_amplitude_rad: f64,
    /// Pitch amplitude A_p, rad (≥ 0).
    pub pitch_amplitude_rad: f64,
    /// Roll frequency f_r, Hz (> 0).
    pub roll_frequency_hz: f64,
    /// Pitch frequency f_p, Hz (> 0).
    pub pitch_frequency_hz: f64,
    /// Roll phase φ_r at t = 0, rad.
    pub roll_phase_rad: f64,
    /// Pitch phase φ_p at t = 0, rad.
    pub pitch_phase_rad: f64,
    /// Constant yaw rate ψ̇, rad/s.
    pub yaw_rate_rad_per_s: f64,
}

/// Default roll frequency, Hz.
pub const DEFAULT_ROLL_FREQUENCY_HZ: f64 = 1.3;
/// Default pitch frequency, Hz.
pub const DEFAULT_PITCH_FREQUENCY_HZ: f64 = 0.9;

impl Default for Wobble {
    /// No wobble (zero amplitudes) at the default frequencies and phases.
    fn default() -> Self {
        Self {
            roll_amplitude_rad: 0.0,
            pitch_amplitude_rad: 0.0,
            roll_frequency_hz: DEFAULT_ROLL_FREQUENCY_HZ,
            pitch_frequency_hz: DEFAULT_PITCH_FREQUENCY_HZ,
            roll_phase_rad: 0.0,
            pitch_phase_rad: core::f64::consts::FRAC_PI_2,
            yaw_rate_rad_per_s: 0.0,
        }
    }
}

impl Wobble {
    /// The same `amplitude_rad` in roll and pitch, defaults otherwise.
    pub fn with_amplitude(amplitude_rad: f64) -> Self {
        Self {
            roll_amplitude_rad: amplitude_rad,
            pitch_amplitude_rad: amplitude_rad,
            ..Self::default()
        }
    }

    /// Checks the parameters: finite, amplitudes ≥ 0 and below π/2,
    /// frequencies > 0.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        let below_quarter_turn = |value: f64| (0.0..core::f64::consts::FRAC_PI_2).contains(&value);
        check(
            "roll amplitude (rad)",
            self.roll_amplitude_rad,
            ">= 0 and < π/2",
            below_quarter_turn(self.roll_amplitude_rad),
        )?;
        check(
            "pitch amplitude (rad)",
            self.pitch_amplitude_rad,
            ">= 0 and < π/2",
            below_quarter_turn(self.pitch_amplitude_rad),
        )?;
        check(
            "roll frequency (Hz)",
            self.roll_frequency_hz,
            "> 0",
            self.roll_frequency_hz > 0.0,
        )?;
        check(
            "pitch frequency (Hz)",
            self.pitch_frequency_hz,
            "> 0",
            self.pitch_frequency_hz > 0.0,
        )?;
        check("roll phase (rad)", self.roll_phase_rad, "finite", true)?;
        check("pitch phase (rad)", self.pitch_phase_rad, "finite", true)?;
        check("yaw rate (rad/s)", self.yaw_rate_rad_per_s, "finite", true)
    }

    /// The attitude and the rates of its angles at `t_s`.
    pub fn at(&self, t_s: f64) -> (Attitude, AttitudeRates) {
        let tau = core::f64::consts::TAU;
        let (roll_sin, roll_cos) =
            (tau * self.roll_frequency_hz * t_s + self.roll_phase_rad).sin_cos();
        let (pitch_sin, pitch_cos) =
            (tau * self.pitch_frequency_hz * t_s + self.pitch_phase_rad).sin_cos();
        (
            Attitude {
                roll_rad: self.roll_amplitude_rad * roll_sin,
                pitch_rad: self.pitch_amplitude_rad * pitch_sin,
                yaw_rad: self.yaw_rate_rad_per_s * t_s,
            },
            AttitudeRates {
                roll_rad_per_s: tau * self.roll_frequency_hz * self.roll_amplitude_rad * roll_cos,
                pitch_rad_per_s: tau
                    * self.pitch_frequency_hz
                    * self.pitch_amplitude_rad
                    * pitch_cos,
                yaw_rad_per_s: self.yaw_rate_rad_per_s,
            },
        )
    }

    /// Whether the attitude stays level (zero amplitudes and yaw rate).
    pub fn is_level(&self) -> bool {
        self.roll_amplitude_rad == 0.0
            && self.pitch_amplitude_rad == 0.0
            && self.yaw_rate_rad_per_s == 0.0
    }
}

/// A height profile with drift and wobble.
///
/// # Examples
///
/// ```
/// use looming_sim::trajectory::{Drift, Flight, Trajectory, Wobble};
///
/// let flight = Flight {
///     vertical: Trajectory::ConstantDivergence { height0_m: 3.0, divergence_per_s: -0.3 },
///     drift: Drift::from_speed(0.3, 0.0),
///     wobble: Wobble::with_amplitude(5f64.to_radians()),
/// };
/// let state = flight.state_at(1.0)?;
/// assert!((state.x_m - 0.3).abs() < 1e-12);
/// assert!(state.attitude.roll_rad.abs() <= 5f64.to_radians());
/// let pose = state.pose();
/// assert_eq!(pose.height_m, state.vertical.height_m);
/// # Ok::<(), looming_sim::trajectory::TrajectoryError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Flight {
    /// Height profile.
    pub vertical: Trajectory,
    /// Sideways drift.
    pub drift: Drift,
    /// Attitude wobble.
    pub wobble: Wobble,
}

/// Everything about a flight at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightState {
    /// Height, vertical velocity, divergence, vertical acceleration.
    pub vertical: TrajectoryState,
    /// Horizontal position along x, m.
    pub x_m: f64,
    /// Horizontal position along y, m.
    pub y_m: f64,
    /// Camera attitude.
    pub attitude: Attitude,
    /// Body rates in camera axes, rad/s (what an ideal gyro reads).
    pub body_rate_rad_per_s: [f64; 3],
}

impl FlightState {
    /// The camera pose.
    pub fn pose(&self) -> CameraPose {
        CameraPose {
            x_m: self.x_m,
            y_m: self.y_m,
            height_m: self.vertical.height_m,
            attitude: self.attitude,
        }
    }

    /// What an ideal IMU strapped to the camera senses.
    pub fn imu_truth(&self) -> ImuTruth {
        ImuTruth {
            attitude: self.attitude,
            body_rate_rad_per_s: self.body_rate_rad_per_s,
            vertical_acceleration_mps2: self.vertical.acceleration_mps2,
        }
    }
}

impl Flight {
    /// A level flight along `vertical`, no drift.
    pub fn vertical(vertical: Trajectory) -> Self {
        Self {
            vertical,
            drift: Drift::default(),
            wobble: Wobble::default(),
        }
    }

    /// Checks every part.
    pub fn validate(&self) -> Result<(), TrajectoryError> {
        self.vertical.validate()?;
        check("drift x (m/s)", self.drift.velocity_x_mps, "finite", true)?;
        check("drift y (m/s)", self.drift.velocity_y_mps, "finite", true)?;
        self.wobble.validate()
    }

    /// The state at `t_s`; an error if a parameter is invalid or the
    /// vehicle is not above the ground then.
    pub fn state_at(&self, t_s: f64) -> Result<FlightState, TrajectoryError> {
        self.validate()?;
        let vertical = self.vertical.state_at(t_s)?;
        let (attitude, rates) = self.wobble.at(t_s);
        Ok(FlightState {
            vertical,
            x_m: self.drift.velocity_x_mps * t_s,
            y_m: self.drift.velocity_y_mps * t_s,
            attitude,
            body_rate_rad_per_s: attitude.body_rates(&rates),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::attitude::tests::max_difference;
    use crate::attitude::{mul, rotation_from_vector};

    fn flight() -> Flight {
        Flight {
            vertical: Trajectory::Oscillation {
                mean_height_m: 2.0,
                amplitude_m: 0.25,
                period_s: 2.0,
            },
            drift: Drift::from_speed(0.3, 0.5),
            wobble: Wobble {
                yaw_rate_rad_per_s: 0.4,
                ..Wobble::with_amplitude(8f64.to_radians())
            },
        }
    }

    /// The angles' rates are the derivatives of the angles.
    #[test]
    fn wobble_rates_are_the_derivatives() {
        let wobble = flight().wobble;
        let h = 1e-6;
        for t_s in [0.0, 0.31, 1.7] {
            let (_, rates) = wobble.at(t_s);
            let (up, _) = wobble.at(t_s + h);
            let (down, _) = wobble.at(t_s - h);
            let derivative = |a: f64, b: f64| (a - b) / (2.0 * h);
            assert!((derivative(up.roll_rad, down.roll_rad) - rates.roll_rad_per_s).abs() < 1e-8);
            assert!(
                (derivative(up.pitch_rad, down.pitch_rad) - rates.pitch_rad_per_s).abs() < 1e-8
            );
            assert!((derivative(up.yaw_rad, down.yaw_rad) - rates.yaw_rad_per_s).abs() < 1e-8);
        }
        let (start, _) = Wobble::with_amplitude(0.1).at(0.0);
        assert_eq!((start.roll_rad, start.pitch_rad), (0.0, 0.1));
    }

    /// Integrating the body rates (midpoint rule on the rotation group,
    /// `R ← R · exp([ω(t + dt/2)]× dt)`) from R(0) reproduces R(t).
    #[test]
    fn integrated_body_rates_reproduce_the_attitude() {
        let flight = flight();
        let dt_s = 1e-4;
        let mut rotation = flight.state_at(0.0).unwrap().attitude.camera_to_world();
        let steps = 30_000;
        for step in 0..steps {
            let midpoint = flight.state_at((step as f64 + 0.5) * dt_s).unwrap();
            let rate = midpoint.body_rate_rad_per_s;
            rotation = mul(
                &rotation,
                &rotation_from_vector(rate.map(|value| value * dt_s)),
            );
        }
        let end = flight
            .state_at(steps as f64 * dt_s)
            .unwrap()
            .attitude
            .camera_to_world();
        let error = max_difference(&rotation, &end);
        assert!(error < 1e-7, "after 3 s: {error:e}");
    }

    #[test]
    fn drift_and_pose() {
        let state = flight().state_at(2.0).unwrap();
        assert!((state.x_m - 0.6 * 0.5f64.cos()).abs() < 1e-12);
        assert!((state.y_m - 0.6 * 0.5f64.sin()).abs() < 1e-12);
        let pose = state.pose();
        assert_eq!(
            (pose.x_m, pose.y_m, pose.attitude),
            (state.x_m, state.y_m, state.attitude)
        );
        let truth = state.imu_truth();
        assert_eq!(
            truth.vertical_acceleration_mps2,
            state.vertical.acceleration_mps2
        );
    }

    #[test]
    fn refuses_bad_parameters() {
        let mut bad = flight();
        bad.wobble.roll_frequency_hz = -1.0;
        assert!(bad.state_at(0.0).is_err());
        let mut bad = flight();
        bad.wobble.pitch_amplitude_rad = f64::NAN;
        assert!(bad.validate().is_err());
        let mut bad = flight();
        bad.drift.velocity_x_mps = f64::INFINITY;
        assert!(bad.validate().is_err());
        assert!(Flight::vertical(flight().vertical).wobble.is_level());
    }
}
