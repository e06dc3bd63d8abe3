//! Attitude dynamics of a hovering multirotor: a horizontal velocity hold
//! that tilts the vehicle, the tilted thrust that moves it sideways,
//! horizontal gusts, and an attitude wobble disturbance.
//!
//! **Axes and signs.** Camera axes: x to the image's right, y to its
//! bottom, z along the optical axis (down when level). The world frame is
//! level with z down, x and y horizontal (the level image's right and
//! bottom), as in [`crate::attitude`]. The attitude `R = Ry(pitch) ·
//! Rx(roll)` takes camera axes into the world frame (no yaw here). A
//! positive pitch leans the optical axis towards +x, a positive roll
//! towards −y (radians).
//!
//! **Thrust.** The rotors push along the body's up axis, `−R·(0, 0, 1)` in
//! the world frame, with magnitude `T`. The vertical channel delivers the
//! vertical acceleration `a_v` (m/s², up positive: the actuator's response
//! to μ, trim bias, drag and vertical gusts; see [`crate::vehicle`]), so
//! `T = (g + a_v) / (cos φ cos θ)` when the autopilot compensates the tilt
//! (the default: the vertical motion is then exactly `a_v`), else
//! `T = g + a_v` and the vertical acceleration becomes `T cos φ cos θ − g`.
//! The horizontal acceleration is the thrust's horizontal part, from the
//! rotation matrix's third column `(sin θ cos φ, −sin φ, cos θ cos φ)`:
//!
//! ```text
//! a_x = −T sin θ cos φ + g_x(t)        a_y = T sin φ + g_y(t)
//! ```
//!
//! with `g_x`, `g_y` Ornstein–Uhlenbeck gusts (m/s², seeded).
//!
//! **Velocity hold.** The hold wants `a* = k (v_ref − v)` (1/s gain `k`)
//! towards the drift reference `v_ref` (the vehicle drifts sideways at
//! 0.3 m/s by default). The tilt that makes thrust `(a*_x, a*_y, g)` is,
//! exactly, `θ* = atan2(−a*_x, g)`, `φ* = atan2(a*_y, √(a*_x² + g²))`,
//! each limited to ±`max_tilt_deg`. The attitude follows the command with a
//! first-order lag of time constant τ: `φ̇_c = (φ* − φ_c) / τ`.
//!
//! **Wobble.** On top of the controlled attitude, a disturbance
//! `φ_w = A sin(2π f_r t)`, `θ_w = A cos(2π f_p t)` (±5°, 1.3 Hz roll,
//! 0.9 Hz pitch by default; [`Wobble`]): the true attitude is
//! `φ = φ_c + φ_w`, `θ = θ_c + θ_w`. The body rates an ideal gyro reads
//! are those of the total angles ([`Attitude::body_rates`]).

use looming_core::rng::SplitMix64;
use serde::{Deserialize, Serialize};

use crate::attitude::{Attitude, AttitudeRates};
use crate::trajectory::Wobble;

/// Standard gravity (m/s²).
pub const GRAVITY_MPS2: f64 = 9.81;

/// A fixed offset mixed into the vehicle's seed for the horizontal gusts,
/// so they never share the vertical gusts' sequence.
const GUST_SEED_OFFSET: u64 = 0x9e37_79b9_7f4a_7c15;

/// The `[vehicle.attitude]` table: attitude dynamics and sideways motion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AttitudeDynamicsConfig {
    /// Drift reference speed (m/s, ≥ 0): the velocity hold's target.
    pub drift_mps: f64,
    /// Direction of the drift (degrees from +x towards +y).
    pub drift_direction_deg: f64,
    /// Velocity hold gain k (1/s, > 0).
    pub velocity_gain_per_s: f64,
    /// Attitude lag time constant τ (s, > 0).
    pub attitude_time_constant_s: f64,
    /// Limit of the commanded roll and pitch (degrees, 0 < limit < 90).
    pub max_tilt_deg: f64,
    /// Wobble amplitude in roll and pitch (degrees, 0 ≤ A < 90).
    pub wobble_deg: f64,
    /// Roll wobble frequency (Hz, > 0).
    pub wobble_roll_hz: f64,
    /// Pitch wobble frequency (Hz, > 0).
    pub wobble_pitch_hz: f64,
    /// Horizontal gust standard deviation per axis (m/s², ≥ 0).
    pub gust_std_mps2: f64,
    /// Horizontal gust correlation time (s, > 0).
    pub gust_correlation_time_s: f64,
    /// The autopilot scales thrust by `1 / (cos φ cos θ)` so that tilting
    /// does not lose height.
    pub tilt_compensation: bool,
}

impl Default for AttitudeDynamicsConfig {
    /// 0.3 m/s drift along +x, k = 1/s, τ = 0.1 s, ±15° limit, ±5° wobble
    /// at 1.3/0.9 Hz, 0.2 m/s² gusts over 1 s, tilt compensated.
    fn default() -> Self {
        Self {
            drift_mps: 0.3,
            drift_direction_deg: 0.0,
            velocity_gain_per_s: 1.0,
            attitude_time_constant_s: 0.1,
            max_tilt_deg: 15.0,
            wobble_deg: 5.0,
            wobble_roll_hz: crate::trajectory::DEFAULT_ROLL_FREQUENCY_HZ,
            wobble_pitch_hz: crate::trajectory::DEFAULT_PITCH_FREQUENCY_HZ,
            gust_std_mps2: 0.2,
            gust_correlation_time_s: 1.0,
            tilt_compensation: true,
        }
    }
}

impl AttitudeDynamicsConfig {
    /// The wobble disturbance.
    pub fn wobble(&self) -> Wobble {
        Wobble {
            roll_amplitude_rad: self.wobble_deg.to_radians(),
            pitch_amplitude_rad: self.wobble_deg.to_radians(),
            roll_frequency_hz: self.wobble_roll_hz,
            pitch_frequency_hz: self.wobble_pitch_hz,
            ..Wobble::default()
        }
    }

    /// The drift reference velocity `(v_x, v_y)` (m/s).
    pub fn drift_velocity_mps(&self) -> [f64; 2] {
        let (sin, cos) = self.drift_direction_deg.to_radians().sin_cos();
        [self.drift_mps * cos, self.drift_mps * sin]
    }
}

/// The horizontal state and attitude of the vehicle (see the module docs).
///
/// # Examples
///
/// ```
/// use looming_sim::tilt_dynamics::{AttitudeDynamics, AttitudeDynamicsConfig};
///
/// // No wobble and no gusts: the hold settles on the drift velocity.
/// let config = AttitudeDynamicsConfig {
///     wobble_deg: 0.0, gust_std_mps2: 0.0, ..AttitudeDynamicsConfig::default()
/// };
/// let mut dynamics = AttitudeDynamics::new(&config, 1);
/// dynamics.velocity_mps = [0.0, 0.0];
/// for _ in 0..6000 {
///     dynamics.step(0.0, 0.002);
/// }
/// assert!((dynamics.velocity_mps[0] - 0.3).abs() < 1e-3);
/// ```
#[derive(Debug, Clone)]
pub struct AttitudeDynamics {
    config: AttitudeDynamicsConfig,
    wobble: Wobble,
    /// Time since the start (s).
    pub time_s: f64,
    /// Horizontal position `(x, y)` (m).
    pub position_m: [f64; 2],
    /// Horizontal velocity `(v_x, v_y)` (m/s).
    pub velocity_mps: [f64; 2],
    /// Controlled roll and pitch `(φ_c, θ_c)` (rad), without the wobble.
    pub controlled_rad: [f64; 2],
    /// Their rates (rad/s).
    pub controlled_rate_rad_per_s: [f64; 2],
    /// Horizontal gust accelerations (m/s²).
    pub gust_mps2: [f64; 2],
    rng: SplitMix64,
}

impl AttitudeDynamics {
    /// At rest over the origin, already moving at the drift velocity and
    /// trimmed for it (level controlled attitude); gusts seeded from
    /// `seed`.
    pub fn new(config: &AttitudeDynamicsConfig, seed: u64) -> Self {
        Self {
            config: *config,
            wobble: config.wobble(),
            time_s: 0.0,
            position_m: [0.0, 0.0],
            velocity_mps: config.drift_velocity_mps(),
            controlled_rad: [0.0, 0.0],
            controlled_rate_rad_per_s: [0.0, 0.0],
            gust_mps2: [0.0, 0.0],
            rng: SplitMix64::new(seed ^ GUST_SEED_OFFSET),
        }
    }

    /// The true attitude (controlled plus wobble) and its angle rates.
    pub fn attitude(&self) -> (Attitude, AttitudeRates) {
        let (wobble, wobble_rates) = self.wobble.at(self.time_s);
        (
            Attitude {
                roll_rad: self.controlled_rad[0] + wobble.roll_rad,
                pitch_rad: self.controlled_rad[1] + wobble.pitch_rad,
                yaw_rad: 0.0,
            },
            AttitudeRates {
                roll_rad_per_s: self.controlled_rate_rad_per_s[0] + wobble_rates.roll_rad_per_s,
                pitch_rad_per_s: self.controlled_rate_rad_per_s[1] + wobble_rates.pitch_rad_per_s,
                yaw_rad_per_s: 0.0,
            },
        )
    }

    /// Body rates in camera axes (rad/s): what an ideal gyro reads.
    pub fn body_rates_rad_per_s(&self) -> [f64; 3] {
        let (attitude, rates) = self.attitude();
        attitude.body_rates(&rates)
    }

    /// The tilt `(φ*, θ*)` (rad) the velocity hold commands now.
    pub fn tilt_command_rad(&self) -> [f64; 2] {
        let [reference_x, reference_y] = self.config.drift_velocity_mps();
        let gain = self.config.velocity_gain_per_s;
        let want_x = gain * (reference_x - self.velocity_mps[0]);
        let want_y = gain * (reference_y - self.velocity_mps[1]);
        let limit = self.config.max_tilt_deg.to_radians();
        let pitch = (-want_x).atan2(GRAVITY_MPS2);
        let roll = want_y.atan2(want_x.hypot(GRAVITY_MPS2));
        [roll.clamp(-limit, limit), pitch.clamp(-limit, limit)]
    }

    /// Advances `dt_s` seconds while the vertical channel delivers
    /// `vertical_accel_mps2` (m/s², up positive); returns the vertical
    /// acceleration the tilted thrust actually gives (equal to the input
    /// with tilt compensation).
    pub fn step(&mut self, vertical_accel_mps2: f64, dt_s: f64) -> f64 {
        let config = self.config;
        let decay = (-dt_s / config.gust_correlation_time_s).exp();
        for gust in &mut self.gust_mps2 {
            *gust = *gust * decay
                + config.gust_std_mps2 * (1.0 - decay * decay).sqrt() * self.rng.next_gaussian();
        }
        let command = self.tilt_command_rad();
        let tau = config.attitude_time_constant_s;
        let lag = (-dt_s / tau).exp();
        for ((angle, rate), command) in self
            .controlled_rad
            .iter_mut()
            .zip(&mut self.controlled_rate_rad_per_s)
            .zip(command)
        {
            *angle = command + (*angle - command) * lag;
            *rate = (command - *angle) / tau;
        }
        self.time_s += dt_s;
        let (attitude, _) = self.attitude();
        let (sin_roll, cos_roll) = attitude.roll_rad.sin_cos();
        let (sin_pitch, cos_pitch) = attitude.pitch_rad.sin_cos();
        let level_part = cos_roll * cos_pitch;
        let thrust_mps2 = if config.tilt_compensation {
            (GRAVITY_MPS2 + vertical_accel_mps2) / level_part
        } else {
            GRAVITY_MPS2 + vertical_accel_mps2
        };
        let accel = [
            -thrust_mps2 * sin_pitch * cos_roll + self.gust_mps2[0],
            thrust_mps2 * sin_roll + self.gust_mps2[1],
        ];
        for ((position, velocity), accel) in self
            .position_m
            .iter_mut()
            .zip(&mut self.velocity_mps)
            .zip(accel)
        {
            *position += *velocity * dt_s + 0.5 * accel * dt_s * dt_s;
            *velocity += accel * dt_s;
        }
        if config.tilt_compensation {
            vertical_accel_mps2
        } else {
            thrust_mps2 * level_part - GRAVITY_MPS2
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::attitude::apply;

    fn quiet() -> AttitudeDynamicsConfig {
        AttitudeDynamicsConfig {
            wobble_deg: 0.0,
            gust_std_mps2: 0.0,
            ..AttitudeDynamicsConfig::default()
        }
    }

    /// The commanded tilt makes thrust along (a*_x, a*_y, g) exactly: the
    /// body's up axis −R·e_z is parallel to it, for accelerations of every
    /// sign and size up to the limit.
    #[test]
    fn tilt_command_points_the_thrust_at_the_wanted_acceleration() {
        for velocity in [[0.1, -0.4], [-0.7, 0.2], [0.5, 0.9], [0.0, -0.3]] {
            let mut dynamics = AttitudeDynamics::new(
                &AttitudeDynamicsConfig {
                    drift_mps: 0.0,
                    ..quiet()
                },
                1,
            );
            dynamics.velocity_mps = velocity;
            let [roll, pitch] = dynamics.tilt_command_rad();
            let tilt = Attitude {
                roll_rad: roll,
                pitch_rad: pitch,
                yaw_rad: 0.0,
            }
            .tilt();
            let down = apply(&tilt, [0.0, 0.0, 1.0]);
            // Wanted acceleration in the world frame (z down): thrust up.
            let want = [-velocity[0], -velocity[1], -GRAVITY_MPS2];
            let norm = (want[0] * want[0] + want[1] * want[1] + want[2] * want[2]).sqrt();
            for axis in 0..3 {
                assert!(
                    (-down[axis] - want[axis] / norm).abs() < 1e-12,
                    "{velocity:?}: {down:?}"
                );
            }
        }
    }

    /// A positive pitch pushes towards −x, a positive roll towards +y.
    #[test]
    fn thrust_signs_follow_the_axes() {
        let mut dynamics = AttitudeDynamics::new(
            &AttitudeDynamicsConfig {
                drift_mps: 0.0,
                velocity_gain_per_s: 1e-9,
                ..quiet()
            },
            1,
        );
        dynamics.controlled_rad = [0.0, 0.1];
        dynamics.step(0.0, 0.01);
        assert!(dynamics.velocity_mps[0] < 0.0 && dynamics.velocity_mps[1].abs() < 1e-9);
        let mut rolled = AttitudeDynamics::new(
            &AttitudeDynamicsConfig {
                drift_mps: 0.0,
                velocity_gain_per_s: 1e-9,
                ..quiet()
            },
            1,
        );
        rolled.controlled_rad = [0.1, 0.0];
        rolled.step(0.0, 0.01);
        assert!(rolled.velocity_mps[1] > 0.0 && rolled.velocity_mps[0].abs() < 1e-9);
    }

    /// Without compensation a tilted vehicle loses `g (1 − cos φ cos θ)`.
    #[test]
    fn uncompensated_tilt_loses_lift() {
        let mut dynamics = AttitudeDynamics::new(
            &AttitudeDynamicsConfig {
                tilt_compensation: false,
                wobble_deg: 10.0,
                ..quiet()
            },
            1,
        );
        let vertical = dynamics.step(0.0, 1e-6);
        let (attitude, _) = dynamics.attitude();
        let expected = GRAVITY_MPS2 * (attitude.roll_rad.cos() * attitude.pitch_rad.cos() - 1.0);
        assert!(
            vertical < -0.1 && (vertical - expected).abs() < 1e-12,
            "{vertical}"
        );
        let mut compensated = AttitudeDynamics::new(
            &AttitudeDynamicsConfig {
                wobble_deg: 10.0,
                ..quiet()
            },
            1,
        );
        assert_eq!(compensated.step(0.3, 1e-6), 0.3);
    }

    /// With wobble and gusts the velocity stays near the reference and the
    /// attitude within the limit plus the wobble; the same seed repeats.
    #[test]
    fn wobble_and_gusts_stay_bounded_and_seeded() {
        let config = AttitudeDynamicsConfig::default();
        let (mut a, mut b) = (
            AttitudeDynamics::new(&config, 5),
            AttitudeDynamics::new(&config, 5),
        );
        let mut speed_error_sq = 0.0;
        let steps = 30_000;
        for _ in 0..steps {
            a.step(0.0, 1.0 / 600.0);
            b.step(0.0, 1.0 / 600.0);
            assert_eq!(a.position_m, b.position_m);
            speed_error_sq += (a.velocity_mps[0] - 0.3).powi(2);
            let (attitude, _) = a.attitude();
            assert!(attitude.roll_rad.abs() < 20f64.to_radians());
        }
        // Wobble (±0.86 m/s² at 1.3 Hz: ±0.1 m/s) and 0.2 m/s² gusts.
        let speed_rms = (speed_error_sq / f64::from(steps)).sqrt();
        assert!(speed_rms < 0.3 && speed_rms > 0.02, "{speed_rms}");
        assert!(
            (a.position_m[0] / a.time_s - 0.3).abs() < 0.05,
            "{:?}",
            a.position_m
        );
    }
}
