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
//!
//! **Integration.** A level vehicle's vertical channel is linear, and over a
//! step of length h with the command μ and the gust g held it is solved
//! exactly ([`Vehicle::step`]): with λ = 1/τ, A = a₀ − μ and the constant
//! forcing F = μ + b + c·w + g,
//!
//! ```text
//! a(s)  = μ + A·e^(−λs)
//! Vz(s) = Vz₀·e^(−cs) + F·φ₁(c, s) + A·χ(s)
//! Z(s)  = Z₀ + Vz₀·φ₁(c, s) + F·φ₂(c, s) + A·ψ(s)
//! ```
//!
//! where φ₁(c, s) = (1 − e^(−cs))/c, φ₂(c, s) = ∫₀ˢ φ₁, χ(s) = ∫₀ˢ
//! e^(−c(s−r))·e^(−λr) dr and ψ(s) = ∫₀ˢ χ (their limits at c = 0 or
//! c = λ; evaluated without cancellation, `LinearStep`). The coefficients
//! depend only on h and are computed once per step length. So a run
//! without gusts or attitude dynamics needs one step per control period
//! whatever `physics_rate_hz` is ([`Vehicle::needs_physics_steps`]); the
//! gusts (an Ornstein–Uhlenbeck process drawn at the physics rate, held
//! over each physics step) and the attitude dynamics are what the physics
//! rate is for. A level vehicle with gusts still takes a control period
//! in one exact step, plus the response to its gust values
//! ([`Vehicle::step_period`]): what costs is the draws. With `[vehicle.attitude]` the thrust is tilted by the
//! current attitude, which makes the channel nonlinear: such a vehicle
//! takes each physics step at the constant acceleration of its start, as
//! before.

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
    /// The vertical acceleration d²Z/dt² (m/s²): at the end of the last
    /// step (a level vehicle), or held over it (a tilting one).
    pub vertical_accel_mps2: f64,
    /// Attitude and horizontal motion, with `[vehicle.attitude]`.
    pub attitude: Option<AttitudeDynamics>,
    rng: SplitMix64,
    /// The coefficients of the last two step lengths (a control period
    /// and its gust steps): a run's steps are nearly all of one or two
    /// lengths, and `exp` was a sixth of a sweep's time.
    step_coefficients: [Option<LinearStep>; 2],
}

/// φ₁(rate, s) = (1 − e^(−rate·s))/rate, = s at rate = 0 (s): the response
/// of a first-order lag of `rate` (1/s) to a unit step, integrated.
fn phi1(rate_per_s: f64, s: f64) -> f64 {
    if rate_per_s == 0.0 {
        s
    } else {
        -(-rate_per_s * s).exp_m1() / rate_per_s
    }
}

/// φ₂(rate, s) = ∫₀ˢ φ₁(rate, r) dr = (s − φ₁(rate, s))/rate (s²), by its
/// series where the difference would cancel.
fn phi2(rate_per_s: f64, s: f64) -> f64 {
    let x = rate_per_s * s;
    if x.abs() < 1e-3 {
        s * s * (0.5 - x / 6.0 + x * x / 24.0 - x * x * x / 120.0)
    } else {
        (s - phi1(rate_per_s, s)) / rate_per_s
    }
}

/// The exact step of the level vehicle's linear channel over `dt_s`: the
/// coefficients of the module's solution at s = `dt_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LinearStep {
    /// The step length h (s).
    dt_s: f64,
    /// e^(−ch): the drag's decay of Vz₀.
    velocity_decay: f64,
    /// φ₁(c, h) (s).
    phi1_s: f64,
    /// φ₂(c, h) (s²).
    phi2_s2: f64,
    /// e^(−λh): the actuator's decay towards the command (0 without lag).
    actuator_decay: f64,
    /// χ(h) (s): the actuator's transient in Vz.
    chi_s: f64,
    /// ψ(h) (s²): the actuator's transient in Z.
    psi_s2: f64,
    /// e^(−h/T_g) of the gusts (1 without).
    gust_decay: f64,
}

impl LinearStep {
    /// The coefficients at `dt_s` for drag `drag_per_s` (c ≥ 0), actuator
    /// time constant `tau_s` (≥ 0; 0: the actuator follows the command at
    /// once) and gust correlation time `gust_time_s` (none: no gusts).
    fn new(dt_s: f64, drag_per_s: f64, tau_s: f64, gust_time_s: Option<f64>) -> Self {
        let c = drag_per_s;
        let (actuator_decay, chi_s, psi_s2) = if tau_s > 0.0 {
            let lambda = 1.0 / tau_s;
            // χ = e^(−ch)·φ₁(λ − c, h): no cancellation at c ≈ λ.
            let chi_s = (-c * dt_s).exp() * phi1(lambda - c, dt_s);
            // χ' = e^(−n·s) − m·χ for (m, n) either order of (c, λ), so
            // ψ = (φ₁(n, h) − χ(h))/m with m the larger rate; its series
            // where m·h is small.
            let (m, n) = if c > lambda { (c, lambda) } else { (lambda, c) };
            let x = m * dt_s;
            let psi_s2 = if x < 1e-3 {
                let h1 = c + lambda;
                let h2 = c * c + c * lambda + lambda * lambda;
                let h3 = c * h2 + lambda * lambda * lambda;
                dt_s * dt_s
                    * (0.5 - h1 * dt_s / 6.0 + h2 * dt_s * dt_s / 24.0
                        - h3 * dt_s * dt_s * dt_s / 120.0)
            } else {
                (phi1(n, dt_s) - chi_s) / m
            };
            ((-dt_s / tau_s).exp(), chi_s, psi_s2)
        } else {
            (0.0, 0.0, 0.0)
        };
        Self {
            dt_s,
            velocity_decay: (-c * dt_s).exp(),
            phi1_s: phi1(c, dt_s),
            phi2_s2: phi2(c, dt_s),
            actuator_decay,
            chi_s,
            psi_s2,
            gust_decay: gust_time_s.map_or(1.0, |time_s| (-dt_s / time_s).exp()),
        }
    }
}

/// A level vehicle's vertical state at time s into a step, from its start.
#[derive(Debug, Clone, Copy, PartialEq)]
struct LevelState {
    height_m: f64,
    velocity_mps: f64,
    actuator_accel_mps2: f64,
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
            step_coefficients: [None; 2],
        }
    }

    /// The step coefficients for `dt_s`, computed once per step length
    /// (kept in `slot`: 0 for the gust steps, 1 for whole control periods).
    fn coefficients(&mut self, dt_s: f64, slot: usize) -> LinearStep {
        if let Some(coefficients) = self.step_coefficients[slot]
            && coefficients.dt_s == dt_s
        {
            return coefficients;
        }
        let coefficients = LinearStep::new(
            dt_s,
            self.config.drag_per_s,
            self.config.actuator_time_constant_s,
            self.config.gusts.map(|gusts| gusts.correlation_time_s),
        );
        self.step_coefficients[slot] = Some(coefficients);
        coefficients
    }

    /// Whether the vehicle needs steps at the physics rate: its gusts are
    /// drawn at that rate, and a tilting vehicle's channel is not linear.
    /// Without either, one [`Vehicle::step`] per control period is exact.
    pub fn needs_physics_steps(&self) -> bool {
        self.config.gusts.is_some() || self.attitude.is_some()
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
    ///
    /// The gust is drawn at the step's start and held over it. A level
    /// vehicle's step is exact (the module's solution), for any `dt_s`; a
    /// tilting one's is taken at the constant acceleration of the step's
    /// start.
    pub fn step(&mut self, accel_cmd_mps2: f64, dt_s: f64) -> Option<Contact> {
        let coefficients = self.coefficients(dt_s, 0);
        if let Some(gusts) = self.config.gusts {
            let decay = coefficients.gust_decay;
            self.gust_mps2 = self.gust_mps2 * decay
                + gusts.std_mps2 * (1.0 - decay * decay).sqrt() * self.rng.next_gaussian();
        }
        if self.attitude.is_some() {
            return self.step_tilting(accel_cmd_mps2, dt_s, &coefficients);
        }
        let start = LevelState {
            height_m: self.height_m,
            velocity_mps: self.velocity_mps,
            actuator_accel_mps2: self.actuator_accel_mps2,
        };
        let end = self.level_state(&start, accel_cmd_mps2, &coefficients);
        let contact_s = if end.height_m > 0.0 {
            self.dip_below_ground(&start, &end, accel_cmd_mps2, dt_s)
        } else {
            Some(self.contact_time_s(&start, accel_cmd_mps2, dt_s))
        };
        let (end, contact) = match contact_s {
            None => (end, None),
            Some(after_s) => {
                let at = LevelState {
                    height_m: 0.0,
                    ..self.level_state_at(&start, accel_cmd_mps2, after_s)
                };
                let contact = Contact {
                    after_s,
                    speed_mps: at.velocity_mps.abs(),
                };
                (at, Some(contact))
            }
        };
        self.height_m = end.height_m;
        self.velocity_mps = end.velocity_mps;
        self.actuator_accel_mps2 = end.actuator_accel_mps2;
        self.vertical_accel_mps2 = self.accel_mps2();
        contact
    }

    /// Advances a control period of `dt_s` seconds under the command
    /// `accel_cmd_mps2` in `steps` equal steps — the same as `steps` calls
    /// of [`Vehicle::step`] of `dt_s / steps`, to rounding — and returns
    /// the contact (its time from the period's start).
    ///
    /// A level vehicle with gusts takes the period in one exact step and
    /// adds the response to the `steps` gust values (each held over its
    /// step) as they are drawn: a gust step costs its draw and five
    /// multiply-adds. Where the ground is within reach in the period
    /// (Z₀ ≤ h·|Vz₀| + h²·A/2, A a bound on |Z̈| over it), the period is
    /// flown again step by step from its start, with the same draws, to
    /// find the contact.
    pub fn step_period(&mut self, accel_cmd_mps2: f64, dt_s: f64, steps: usize) -> Option<Contact> {
        let steps = steps.max(1);
        let step_s = dt_s / steps as f64;
        let Some(gusts) = self
            .config
            .gusts
            .filter(|_| self.attitude.is_none() && steps > 1)
        else {
            return self.steps(accel_cmd_mps2, step_s, steps);
        };
        let start = LevelState {
            height_m: self.height_m,
            velocity_mps: self.velocity_mps,
            actuator_accel_mps2: self.actuator_accel_mps2,
        };
        let (start_gust_mps2, start_rng) = (self.gust_mps2, self.rng.clone());
        let small = self.coefficients(step_s, 0);
        let period = self.coefficients(dt_s, 1);
        // The gusts' part of (Vz, Z), propagated over each gust step.
        let (mut gust_velocity_mps, mut gust_height_m, mut largest_gust_mps2) = (0.0, 0.0, 0.0f64);
        let spread_mps2 = gusts.std_mps2 * (1.0 - small.gust_decay * small.gust_decay).sqrt();
        for _ in 0..steps {
            self.gust_mps2 =
                self.gust_mps2 * small.gust_decay + spread_mps2 * self.rng.next_gaussian();
            largest_gust_mps2 = largest_gust_mps2.max(self.gust_mps2.abs());
            gust_height_m += gust_velocity_mps * small.phi1_s + self.gust_mps2 * small.phi2_s2;
            gust_velocity_mps =
                gust_velocity_mps * small.velocity_decay + self.gust_mps2 * small.phi1_s;
        }
        let config = &self.config;
        let drag_per_s = config.drag_per_s;
        let bound_mps2 = (start.actuator_accel_mps2.abs().max(accel_cmd_mps2.abs())
            + config.trim_bias_mps2.abs()
            + drag_per_s * (config.wind_mps.abs() + start.velocity_mps.abs())
            + largest_gust_mps2)
            / (1.0 - drag_per_s * dt_s);
        let reach_m = dt_s * start.velocity_mps.abs() + 0.5 * dt_s * dt_s * bound_mps2;
        if !(drag_per_s * dt_s < 1.0 && start.height_m > 1.01 * reach_m + 1e-12) {
            self.height_m = start.height_m;
            self.velocity_mps = start.velocity_mps;
            self.actuator_accel_mps2 = start.actuator_accel_mps2;
            self.gust_mps2 = start_gust_mps2;
            self.rng = start_rng;
            return self.steps(accel_cmd_mps2, step_s, steps);
        }
        // The deterministic part without the gust, then the gusts' part.
        let gust_mps2 = self.gust_mps2;
        self.gust_mps2 = 0.0;
        let end = self.level_state(&start, accel_cmd_mps2, &period);
        self.gust_mps2 = gust_mps2;
        self.height_m = end.height_m + gust_height_m;
        self.velocity_mps = end.velocity_mps + gust_velocity_mps;
        self.actuator_accel_mps2 = end.actuator_accel_mps2;
        self.vertical_accel_mps2 = self.accel_mps2();
        None
    }

    /// `steps` steps of `step_s`; the contact's time from the first's start.
    fn steps(&mut self, accel_cmd_mps2: f64, step_s: f64, steps: usize) -> Option<Contact> {
        for step in 0..steps {
            if let Some(contact) = self.step(accel_cmd_mps2, step_s) {
                return Some(Contact {
                    after_s: step as f64 * step_s + contact.after_s,
                    ..contact
                });
            }
        }
        None
    }

    /// The state `coefficients.dt_s` after `start` under the held command
    /// and the current gust (the module's solution).
    fn level_state(
        &self,
        start: &LevelState,
        accel_cmd_mps2: f64,
        coefficients: &LinearStep,
    ) -> LevelState {
        let config = &self.config;
        let transient_mps2 = if config.actuator_time_constant_s > 0.0 {
            start.actuator_accel_mps2 - accel_cmd_mps2
        } else {
            0.0
        };
        let forcing_mps2 = accel_cmd_mps2
            + config.trim_bias_mps2
            + config.drag_per_s * config.wind_mps
            + self.gust_mps2;
        LevelState {
            height_m: start.height_m
                + start.velocity_mps * coefficients.phi1_s
                + forcing_mps2 * coefficients.phi2_s2
                + transient_mps2 * coefficients.psi_s2,
            velocity_mps: start.velocity_mps * coefficients.velocity_decay
                + forcing_mps2 * coefficients.phi1_s
                + transient_mps2 * coefficients.chi_s,
            actuator_accel_mps2: accel_cmd_mps2 + transient_mps2 * coefficients.actuator_decay,
        }
    }

    /// The state `s` seconds after `start` (coefficients computed for `s`).
    fn level_state_at(&self, start: &LevelState, accel_cmd_mps2: f64, s: f64) -> LevelState {
        let coefficients = LinearStep::new(
            s,
            self.config.drag_per_s,
            self.config.actuator_time_constant_s,
            None,
        );
        self.level_state(start, accel_cmd_mps2, &coefficients)
    }

    /// Within a step that ends above the ground: the time of the contact if
    /// the vehicle dipped below it and came back up (its velocity turned
    /// from down to up, and the lowest point is at or below 0). A velocity
    /// of the form α + β·e^(−cs) + γ·e^(−λs) has at most two zeros; two
    /// reversals within one step are not looked for.
    fn dip_below_ground(
        &self,
        start: &LevelState,
        end: &LevelState,
        accel_cmd_mps2: f64,
        dt_s: f64,
    ) -> Option<f64> {
        if !(start.velocity_mps < 0.0 && end.velocity_mps > 0.0) {
            return None;
        }
        // The single zero of Vz in the step, by bisection: the lowest point.
        let (mut low_s, mut high_s) = (0.0, dt_s);
        for _ in 0..200 {
            let mid_s = 0.5 * (low_s + high_s);
            if mid_s <= low_s || mid_s >= high_s {
                break;
            }
            if self
                .level_state_at(start, accel_cmd_mps2, mid_s)
                .velocity_mps
                < 0.0
            {
                low_s = mid_s;
            } else {
                high_s = mid_s;
            }
        }
        let lowest = self.level_state_at(start, accel_cmd_mps2, high_s);
        (lowest.height_m <= 0.0).then(|| self.contact_time_s(start, accel_cmd_mps2, high_s))
    }

    /// The earliest s in (0, `until_s`] at which Z(s) = 0, for Z(0) > 0 ≥
    /// Z(`until_s`): Newton's method on the exact Z(s), kept inside the
    /// bracket by bisection.
    fn contact_time_s(&self, start: &LevelState, accel_cmd_mps2: f64, until_s: f64) -> f64 {
        if start.height_m <= 0.0 {
            return 0.0;
        }
        let (mut low_s, mut high_s) = (0.0, until_s);
        // Start from the constant-velocity guess.
        let mut s = if start.velocity_mps < 0.0 {
            (start.height_m / -start.velocity_mps).clamp(0.0, until_s)
        } else {
            0.5 * until_s
        };
        for _ in 0..100 {
            let state = self.level_state_at(start, accel_cmd_mps2, s);
            if state.height_m > 0.0 {
                low_s = s;
            } else {
                high_s = s;
            }
            let newton_s = s - state.height_m / state.velocity_mps;
            let next_s = if newton_s.is_finite() && newton_s > low_s && newton_s < high_s {
                newton_s
            } else {
                0.5 * (low_s + high_s)
            };
            let converged = (next_s - s).abs() <= 1e-15 * until_s;
            s = next_s;
            if converged {
                break;
            }
        }
        s.clamp(0.0, until_s)
    }

    /// A tilting vehicle's step: the actuator lag exactly, then the
    /// vertical acceleration (the tilt dynamics take their share of it)
    /// held over the step.
    fn step_tilting(
        &mut self,
        accel_cmd_mps2: f64,
        dt_s: f64,
        coefficients: &LinearStep,
    ) -> Option<Contact> {
        self.actuator_accel_mps2 = if self.config.actuator_time_constant_s > 0.0 {
            accel_cmd_mps2
                + (self.actuator_accel_mps2 - accel_cmd_mps2) * coefficients.actuator_decay
        } else {
            accel_cmd_mps2
        };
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

    /// The linear channel integrated by classic RK4 at `steps` steps: the
    /// reference the exact step must meet.
    fn rk4(config: &VehicleConfig, accel_cmd_mps2: f64, duration_s: f64, steps: usize) -> [f64; 3] {
        let tau = config.actuator_time_constant_s;
        let derivative = |[_, v, a]: [f64; 3]| {
            let a_dot = (accel_cmd_mps2 - a) / tau;
            let v_dot = a + config.trim_bias_mps2 - config.drag_per_s * (v - config.wind_mps);
            [v, v_dot, a_dot]
        };
        let h = duration_s / steps as f64;
        let mut x = [config.height_m, config.velocity_mps, 0.0];
        let add =
            |x: [f64; 3], k: [f64; 3], f: f64| [x[0] + f * k[0], x[1] + f * k[1], x[2] + f * k[2]];
        for _ in 0..steps {
            let k1 = derivative(x);
            let k2 = derivative(add(x, k1, 0.5 * h));
            let k3 = derivative(add(x, k2, 0.5 * h));
            let k4 = derivative(add(x, k3, h));
            for i in 0..3 {
                x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
        }
        x
    }

    #[test]
    fn one_exact_step_matches_a_fine_integration() {
        // Typical, no drag, drag equal to and near the actuator's rate
        // (the formulas' special cases), a slow actuator.
        for (tau, drag) in [
            (0.05, 0.3),
            (0.05, 0.0),
            (0.05, 20.0),
            (0.05, 20.0 + 1e-9),
            (0.05, 19.9),
            (5.0, 1e-7),
            (0.02, 60.0),
        ] {
            let config = VehicleConfig {
                velocity_mps: -0.4,
                actuator_time_constant_s: tau,
                drag_per_s: drag,
                wind_mps: 0.5,
                trim_bias_mps2: -0.05,
                ..config()
            };
            for dt_s in [1.0 / 600.0, 1.0 / 30.0, 0.5] {
                let mut vehicle = Vehicle::new(&config);
                assert!(vehicle.step(0.7, dt_s).is_none());
                let [z, v, a] = rk4(&config, 0.7, dt_s, 20_000);
                let case = format!("tau {tau} drag {drag} dt {dt_s}");
                assert!(
                    (vehicle.height_m - z).abs() < 1e-12,
                    "{case}: Z {} vs {z}",
                    vehicle.height_m
                );
                assert!(
                    (vehicle.velocity_mps - v).abs() < 1e-12,
                    "{case}: Vz {} vs {v}",
                    vehicle.velocity_mps
                );
                assert!((vehicle.actuator_accel_mps2 - a).abs() < 1e-12, "{case}: a");
            }
        }
    }

    #[test]
    fn steps_of_any_length_agree() {
        let config = VehicleConfig {
            velocity_mps: 0.3,
            actuator_time_constant_s: 0.05,
            drag_per_s: 0.2,
            wind_mps: -0.5,
            trim_bias_mps2: 0.05,
            ..config()
        };
        let (mut one, mut many) = (Vehicle::new(&config), Vehicle::new(&config));
        one.step(-1.2, 1.0 / 30.0);
        for _ in 0..20 {
            many.step(-1.2, 1.0 / 600.0);
        }
        assert!((one.height_m - many.height_m).abs() < 1e-13);
        assert!((one.velocity_mps - many.velocity_mps).abs() < 1e-13);
        assert!((one.actuator_accel_mps2 - many.actuator_accel_mps2).abs() < 1e-13);
        assert!(!one.needs_physics_steps());
        let gusty = VehicleConfig {
            gusts: Some(GustConfig {
                std_mps2: 0.1,
                correlation_time_s: 1.0,
            }),
            ..config
        };
        assert!(Vehicle::new(&gusty).needs_physics_steps());
    }

    #[test]
    fn a_gusty_period_is_its_gust_steps() {
        let config = VehicleConfig {
            height_m: 3.0,
            velocity_mps: -0.5,
            actuator_time_constant_s: 0.05,
            drag_per_s: 0.2,
            wind_mps: 0.4,
            trim_bias_mps2: -0.03,
            gusts: Some(GustConfig {
                std_mps2: 0.5,
                correlation_time_s: 0.3,
            }),
            ..config()
        };
        let (mut period, mut steps) = (Vehicle::new(&config), Vehicle::new(&config));
        let mut contact = None;
        for k in 0..400 {
            let command = if k % 2 == 0 { 0.02 } else { -0.05 };
            let by_period = period.step_period(command, 1.0 / 30.0, 20);
            let by_steps = steps.steps(command, 1.0 / 600.0, 20);
            assert_eq!(by_period.is_some(), by_steps.is_some(), "period {k}");
            assert_eq!(period.gust_mps2, steps.gust_mps2);
            assert!(
                (period.height_m - steps.height_m).abs() < 1e-12,
                "period {k}"
            );
            assert!((period.velocity_mps - steps.velocity_mps).abs() < 1e-12);
            assert!((period.actuator_accel_mps2 - steps.actuator_accel_mps2).abs() < 1e-12);
            if let (Some(a), Some(b)) = (by_period, by_steps) {
                // Near the ground the period is flown step by step.
                assert!((a.after_s - b.after_s).abs() < 1e-9, "{a:?} {b:?}");
                assert!((a.speed_mps - b.speed_mps).abs() < 1e-9, "{a:?} {b:?}");
                contact = Some(a);
                break;
            }
        }
        assert!(contact.is_some(), "it lands");
    }

    #[test]
    fn contact_is_found_within_a_long_step() {
        let config = VehicleConfig {
            height_m: 0.05,
            velocity_mps: -0.3,
            actuator_time_constant_s: 0.05,
            drag_per_s: 0.3,
            ..config()
        };
        let mut vehicle = Vehicle::new(&config);
        let contact = vehicle.step(1.0, 1.0).unwrap();
        // The same contact by a fine integration to the first Z ≤ 0.
        let mut fine = Vehicle::new(&config);
        let dt_s = 1e-6;
        let mut t_s = 0.0;
        while fine.step(1.0, dt_s).is_none() {
            t_s += dt_s;
        }
        assert!(
            (contact.after_s - t_s).abs() < 2e-6,
            "{} vs {t_s}",
            contact.after_s
        );
        assert!((contact.speed_mps - fine.velocity_mps.abs()).abs() < 1e-6);
        assert_eq!(vehicle.height_m, 0.0);
        assert_eq!(vehicle.velocity_mps.abs(), contact.speed_mps);
    }

    #[test]
    fn a_dip_below_the_ground_within_a_step_is_a_contact() {
        // Falling at 0.5 m/s from 5 mm, braking at 20 m/s²: the lowest
        // point is 1.25 mm below the ground, and the step ends above it.
        let config = VehicleConfig {
            height_m: 0.005,
            velocity_mps: -0.5,
            ..config()
        };
        let mut vehicle = Vehicle::new(&config);
        let contact = vehicle.step(20.0, 0.1).unwrap();
        // Z(s) = 0.005 − 0.5 s + 10 s²: first root at s = (0.5 − √0.05)/20.
        let expected_s = (0.5 - 0.05f64.sqrt()) / 20.0;
        assert!(
            (contact.after_s - expected_s).abs() < 1e-12,
            "{}",
            contact.after_s
        );
        assert!((contact.speed_mps - (0.5 - 20.0 * expected_s)).abs() < 1e-12);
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
