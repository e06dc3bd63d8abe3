//! Vertical vehicle dynamics for the closed loop.
//!
//! The commanded acceleration μ_cmd (m/s², > 0 up, gravity compensated) is
//! what the estimator is told (the efference copy); the vehicle does not do
//! exactly that:
//!
//! ```text
//! ȧ  = (μ_cmd − a) / τ                       first-order actuator lag (τ ≥ 0)
//! V̇z = a + b − c·(Vz − w) + g(t)              trim bias b, linear drag c, wind w, gust g
//! Ż  = Vz
//! ```
//!
//! `b` is the hover-trim error (the real acceleration at a zero command, as
//! on a drone whose hover throttle is a little off), `c` (1/s) the linear
//! drag on the velocity relative to the air, `w` (m/s, > 0 up) a constant
//! vertical wind (an updraft pushes a descending vehicle up by `c·w`; with
//! no drag the air does not move it), and `g` an Ornstein–Uhlenbeck gust acceleration with standard
//! deviation σ_g (m/s²) and correlation time T_g (s), seeded and
//! reproducible. Ground contact is at Z = 0: [`Vehicle::step`] stops there
//! and reports the contact time and speed.
//!
//! With `[vehicle.attitude]` the vehicle also tilts and moves sideways
//! ([`crate::tilt_dynamics`]): its horizontal velocity hold tilts the
//! thrust, a wobble disturbs the attitude, and the camera and the IMU see
//! the true pose ([`Vehicle::pose`], [`Vehicle::imu_truth`]). Without it
//! the vehicle stays level over the origin and flies exactly as before.

use crate::attitude::Attitude;
use crate::camera::CameraPose;
use crate::imu::ImuTruth;
use crate::tilt_dynamics::AttitudeDynamics;
pub use crate::tilt_dynamics::AttitudeDynamicsConfig;

use looming_core::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// Gusts: an Ornstein–Uhlenbeck acceleration disturbance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GustConfig {
    /// Standard deviation σ_g (m/s², ≥ 0).
    pub std_mps2: f64,
    /// Correlation time T_g (s, > 0).
    pub correlation_time_s: f64,
}

/// The vehicle's parameters and initial state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// Initial height (m, > 0).
    pub height_m: f64,
    /// Initial vertical velocity (m/s).
    #[serde(default)]
    pub velocity_mps: f64,
    /// Actuator time constant τ (s, ≥ 0; 0 = no lag).
    #[serde(default)]
    pub actuator_time_constant_s: f64,
    /// Linear drag coefficient c (1/s, ≥ 0).
    #[serde(default)]
    pub drag_per_s: f64,
    /// Constant vertical wind w (m/s, > 0 an updraft), acting through the
    /// drag.
    #[serde(default)]
    pub wind_mps: f64,
    /// Hover-trim error b (m/s²): real minus commanded acceleration.
    #[serde(default)]
    pub trim_bias_mps2: f64,
    /// Gusts, if any.
    #[serde(default)]
    pub gusts: Option<GustConfig>,
    /// Seed of the gusts.
    #[serde(default)]
    pub seed: u64,
    /// Attitude dynamics and sideways motion (`[vehicle.attitude]`); none:
    /// a level vehicle over the origin.
    #[serde(default)]
    pub attitude: Option<AttitudeDynamicsConfig>,
}

/// Ground contact during a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Time into the step at which Z reached 0 (s).
    pub after_s: f64,
    /// |Vz| at contact (m/s).
    pub speed_mps: f64,
}

/// The simulated vehicle.
///
/// # Examples
///
/// ```
/// use looming_sim::vehicle::{Vehicle, VehicleConfig};
///
/// let config = VehicleConfig {
///     height_m: 1.0, velocity_mps: -1.0, actuator_time_constant_s: 0.0,
///     drag_per_s: 0.0, wind_mps: 0.0, trim_bias_mps2: 0.0, gusts: None, seed: 0, attitude: None,
/// };
/// let mut vehicle = Vehicle::new(&config);
/// assert!(vehicle.step(0.0, 0.5).is_none());
/// let contact = vehicle.step(0.0, 1.0).unwrap();
/// assert!((contact.after_s - 0.5).abs() < 1e-9);
/// assert!((contact.speed_mps - 1.0).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Vehicle {
    config: VehicleConfig,
    /// Height Z (m).
    pub height_m: f64,
    /// Vertical velocity Vz (m/s).
    pub velocity_mps: f64,
    /// The actuator's current acceleration a (m/s²).
    pub actuator_accel_mps2: f64,
    /// The current gust acceleration g (m/s²).
    pub gust_mps2: f64,
    /// The vertical acceleration d²Z/dt² of the last step (m/s²).
    pub vertical_accel_mps2: f64,
    /// Attitude and horizontal motion, with `[vehicle.attitude]`.
    pub attitude: Option<AttitudeDynamics>,
    rng: SplitMix64,
    /// The step length of the last step (s) and its decay factors of the
    /// actuator lag and the gusts: a run's physics steps are nearly all
    /// of one length, and `exp` was a sixth of a sweep's time.
    decay: Option<(f64, f64, f64)>,
}

impl Vehicle {
    /// A vehicle at its configured initial state, actuator at rest.
    pub fn new(config: &VehicleConfig) -> Self {
        Self {
            config: *config,
            height_m: config.height_m,
            velocity_mps: config.velocity_mps,
            actuator_accel_mps2: 0.0,
            gust_mps2: 0.0,
            vertical_accel_mps2: 0.0,
            attitude: config
                .attitude
                .map(|attitude| AttitudeDynamics::new(&attitude, config.seed)),
            rng: SplitMix64::new(config.seed),
            decay: None,
        }
    }

    /// e^(−dt/τ) of the actuator and e^(−dt/T_g) of the gusts (1 when
    /// absent), computed once per step length.
    fn decay_factors(&mut self, dt_s: f64) -> (f64, f64) {
        if let Some((cached_dt_s, actuator, gust)) = self.decay
            && cached_dt_s == dt_s
        {
            return (actuator, gust);
        }
        let tau = self.config.actuator_time_constant_s;
        let actuator = if tau > 0.0 { (-dt_s / tau).exp() } else { 0.0 };
        let gust = self
            .config
            .gusts
            .map_or(1.0, |gusts| (-dt_s / gusts.correlation_time_s).exp());
        self.decay = Some((dt_s, actuator, gust));
        (actuator, gust)
    }

    /// Where the camera is: the true position, height and attitude (level
    /// over the origin without attitude dynamics).
    pub fn pose(&self) -> CameraPose {
        match &self.attitude {
            Some(dynamics) => CameraPose {
                x_m: dynamics.position_m[0],
                y_m: dynamics.position_m[1],
                height_m: self.height_m,
                attitude: dynamics.attitude().0,
            },
            None => CameraPose::at_height(self.height_m),
        }
    }

    /// What an ideal IMU strapped to the camera senses now.
    pub fn imu_truth(&self) -> ImuTruth {
        let (attitude, body_rate_rad_per_s) = match &self.attitude {
            Some(dynamics) => (dynamics.attitude().0, dynamics.body_rates_rad_per_s()),
            None => (Attitude::LEVEL, [0.0; 3]),
        };
        ImuTruth {
            attitude,
            body_rate_rad_per_s,
            vertical_acceleration_mps2: self.vertical_accel_mps2,
        }
    }

    /// The true divergence Vz/Z (1/s).
    pub fn divergence_per_s(&self) -> f64 {
        self.velocity_mps / self.height_m
    }

    /// The vertical channel's real acceleration now (m/s²): actuator, trim
    /// bias, drag and gust (an uncompensated tilt then loses some of it, see
    /// [`crate::tilt_dynamics`]).
    pub fn accel_mps2(&self) -> f64 {
        self.actuator_accel_mps2 + self.config.trim_bias_mps2
            - self.config.drag_per_s * (self.velocity_mps - self.config.wind_mps)
            + self.gust_mps2
    }

    /// Advances `dt_s` seconds under the command `accel_cmd_mps2`; returns
    /// the contact if Z reached 0 (the state is then at the contact).
    pub fn step(&mut self, accel_cmd_mps2: f64, dt_s: f64) -> Option<Contact> {
        let (actuator_decay, gust_decay) = self.decay_factors(dt_s);
        self.actuator_accel_mps2 = if self.config.actuator_time_constant_s > 0.0 {
            accel_cmd_mps2 + (self.actuator_accel_mps2 - accel_cmd_mps2) * actuator_decay
        } else {
            accel_cmd_mps2
        };
        if let Some(gusts) = self.config.gusts {
            let decay = gust_decay;
            self.gust_mps2 = self.gust_mps2 * decay
                + gusts.std_mps2 * (1.0 - decay * decay).sqrt() * self.rng.next_gaussian();
        }
        let mut accel_mps2 = self.accel_mps2();
        if let Some(dynamics) = &mut self.attitude {
            accel_mps2 = dynamics.step(accel_mps2, dt_s);
        }
        self.vertical_accel_mps2 = accel_mps2;
        let (height_before, velocity_before) = (self.height_m, self.velocity_mps);
        self.height_m += velocity_before * dt_s + 0.5 * accel_mps2 * dt_s * dt_s;
        self.velocity_mps += accel_mps2 * dt_s;
        if self.height_m > 0.0 {
            return None;
        }
        // Contact within the step: solve Z(s) = 0 for the earliest s.
        let (a, v, z) = (0.5 * accel_mps2, velocity_before, height_before);
        let after_s = if a.abs() < 1e-12 {
            -z / v
        } else {
            let discriminant = (v * v - 4.0 * a * z).max(0.0);
            let roots = [
                (-v - discriminant.sqrt()) / (2.0 * a),
                (-v + discriminant.sqrt()) / (2.0 * a),
            ];
            roots
                .into_iter()
                .filter(|s| (0.0..=dt_s * (1.0 + 1e-9)).contains(s))
                .fold(dt_s, f64::min)
        };
        let after_s = if after_s.is_finite() {
            after_s.clamp(0.0, dt_s)
        } else {
            dt_s
        };
        self.velocity_mps = velocity_before + accel_mps2 * after_s;
        self.height_m = 0.0;
        Some(Contact {
            after_s,
            speed_mps: self.velocity_mps.abs(),
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn config() -> VehicleConfig {
        VehicleConfig {
            height_m: 10.0,
            velocity_mps: 0.0,
            actuator_time_constant_s: 0.0,
            drag_per_s: 0.0,
            wind_mps: 0.0,
            trim_bias_mps2: 0.0,
            gusts: None,
            seed: 1,
            attitude: None,
        }
    }

    #[test]
    fn actuator_lag_reaches_63_percent_after_one_time_constant() {
        let mut vehicle = Vehicle::new(&VehicleConfig {
            actuator_time_constant_s: 0.1,
            ..config()
        });
        for _ in 0..100 {
            vehicle.step(1.0, 0.001);
        }
        assert!((vehicle.actuator_accel_mps2 - (1.0 - (-1.0f64).exp())).abs() < 1e-9);
    }

    #[test]
    fn drag_gives_terminal_velocity_and_bias_moves_a_hover() {
        let mut vehicle = Vehicle::new(&VehicleConfig {
            drag_per_s: 0.5,
            height_m: 1000.0,
            ..config()
        });
        for _ in 0..20_000 {
            vehicle.step(-1.0, 0.002);
        }
        assert!((vehicle.velocity_mps + 2.0).abs() < 1e-3);
        let mut updraft = Vehicle::new(&VehicleConfig {
            drag_per_s: 0.5,
            wind_mps: 1.0,
            height_m: 1000.0,
            ..config()
        });
        for _ in 0..20_000 {
            updraft.step(-1.0, 0.002);
        }
        // −1 − 0.5·(Vz − 1) = 0 at Vz = −1.
        assert!((updraft.velocity_mps + 1.0).abs() < 1e-3);
        let mut biased = Vehicle::new(&VehicleConfig {
            trim_bias_mps2: -0.2,
            ..config()
        });
        biased.step(0.0, 1.0);
        assert!((biased.velocity_mps + 0.2).abs() < 1e-12);
    }

    #[test]
    fn gusts_are_reproducible_with_the_configured_spread() {
        let gusty = VehicleConfig {
            gusts: Some(GustConfig {
                std_mps2: 0.3,
                correlation_time_s: 0.5,
            }),
            height_m: 1e6,
            ..config()
        };
        let (mut a, mut b) = (Vehicle::new(&gusty), Vehicle::new(&gusty));
        let mut sum_sq = 0.0;
        let n = 200_000;
        for _ in 0..n {
            a.step(0.0, 0.01);
            b.step(0.0, 0.01);
            assert_eq!(a.gust_mps2, b.gust_mps2);
            sum_sq += a.gust_mps2 * a.gust_mps2;
        }
        let std = (sum_sq / n as f64).sqrt();
        assert!((std - 0.3).abs() < 0.03, "gust std {std}");
    }
}
