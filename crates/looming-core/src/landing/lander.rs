//! The running state machine.

use crate::control::{ControlError, DivergenceController, HeightController, OutputLimits};
use crate::estimation::StateAndCovariance;
use crate::guidance::{ExponentialProfile, HeightProfile, RampProfile};

use super::{LandingConfig, LandingStrategy};

/// Phase of a landing.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    /// The start-up block input.
    Excitation,
    /// Tracking a constant divergence on the measurement.
    ConstantDivergence,
    /// Tracking a height profile on the EKF estimates.
    TrackProfile,
    /// Near the ground: damping and lowering the trim until contact.
    Touchdown,
}

impl Phase {
    /// Lower-case name, as in traces.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Excitation => "excitation",
            Self::ConstantDivergence => "constant-divergence",
            Self::TrackProfile => "track-profile",
            Self::Touchdown => "touchdown",
        }
    }
}

/// One command of the state machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingCommand {
    /// Commanded acceleration (m/s²).
    pub accel_mps2: f64,
    /// Height reference being tracked (m), in the profile phase.
    pub height_ref_m: Option<f64>,
    /// The phase that produced the command.
    pub phase: Phase,
}

/// The height profile of the tracking phase.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Profile {
    Ramp(RampProfile),
    Exponential(ExponentialProfile),
}

impl Profile {
    fn as_dyn(&mut self) -> &mut dyn HeightProfile {
        match self {
            Self::Ramp(profile) => profile,
            Self::Exponential(profile) => profile,
        }
    }
}

/// Steepest and gentlest divergence of a profile built from the estimates
/// at a switch (1/s): a vehicle still hovering at the switch would
/// otherwise get a profile that never descends.
const PROFILE_DIVERGENCE_RANGE_PER_S: (f64, f64) = (-1.0, -0.05);

/// The landing state machine.
///
/// # Examples
///
/// ```
/// use looming_core::control::HeightGains;
/// use looming_core::estimation::{Covariance2, StateAndCovariance};
/// use looming_core::landing::{Lander, LandingConfig, LandingStrategy, Phase, TouchdownConfig};
///
/// let config = LandingConfig {
///     strategy: LandingStrategy::ExcitationStart {
///         block_accel_mps2: -0.6,
///         block_duration_s: 0.5,
///         doublet: false,
///         ramp_velocity_mps: -0.2,
///         gains: HeightGains { kp: 1.5, ki: 0.1, kv: 2.0 },
///     },
///     touchdown: Some(TouchdownConfig::default()),
///     accel_limit_mps2: 3.0,
/// };
/// let mut lander = Lander::new(config);
/// let estimate = StateAndCovariance {
///     height_m: 2.0,
///     velocity_mps: 0.0,
///     covariance: Covariance2::diagonal(1.0, 0.1),
/// };
/// let command = lander.update(0.0, 0.02, None, &estimate)?;
/// assert_eq!(command.phase, Phase::Excitation);
/// assert_eq!(command.accel_mps2, -0.6);
/// # Ok::<(), looming_core::control::ControlError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Lander {
    config: LandingConfig,
    phase: Phase,
    /// Time the current phase started (s).
    phase_start_s: Option<f64>,
    divergence: Option<DivergenceController>,
    height: Option<HeightController>,
    profile: Option<Profile>,
    /// Trim offset accumulated in the touchdown phase (m/s², ≤ 0).
    trim_offset_mps2: f64,
}

impl Lander {
    /// A state machine at the start of its landing.
    pub fn new(config: LandingConfig) -> Self {
        let limits = OutputLimits::symmetric(config.accel_limit_mps2);
        let (phase, divergence, height) = match config.strategy {
            LandingStrategy::ConstantDivergence {
                setpoint_per_s,
                gains,
            } => (
                Phase::ConstantDivergence,
                Some(DivergenceController::new(setpoint_per_s, gains, limits)),
                None,
            ),
            LandingStrategy::ExcitationStart { gains, .. } => (
                Phase::Excitation,
                None,
                Some(HeightController::new(gains, limits)),
            ),
            LandingStrategy::DivergenceStart {
                setpoint_per_s,
                divergence_gains,
                gains,
                ..
            } => (
                Phase::ConstantDivergence,
                Some(DivergenceController::new(
                    setpoint_per_s,
                    divergence_gains,
                    limits,
                )),
                Some(HeightController::new(gains, limits)),
            ),
        };
        Self {
            config,
            phase,
            phase_start_s: None,
            divergence,
            height,
            profile: None,
            trim_offset_mps2: 0.0,
        }
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.phase
    }

    fn enter(&mut self, phase: Phase, t_s: f64) {
        self.phase = phase;
        self.phase_start_s = Some(t_s);
    }

    /// The command at time `t_s` for a control step of `dt_s` seconds,
    /// from the measured divergence (if any) and the EKF's posterior.
    pub fn update(
        &mut self,
        t_s: f64,
        dt_s: f64,
        divergence_per_s: Option<f64>,
        estimate: &StateAndCovariance,
    ) -> Result<LandingCommand, ControlError> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ControlError::InvalidTimeStep { dt_s });
        }
        let phase_start_s = *self.phase_start_s.get_or_insert(t_s);
        let in_phase_s = t_s - phase_start_s;
        if let Some(touchdown) = self.config.touchdown
            && self.phase != Phase::Touchdown
            && estimate.height_m < touchdown.height_m
        {
            self.enter(Phase::Touchdown, t_s);
        }
        // Phase transitions of the start-up.
        match (self.phase, self.config.strategy) {
            (
                Phase::Excitation,
                LandingStrategy::ExcitationStart {
                    block_duration_s,
                    ramp_velocity_mps,
                    ..
                },
            ) if in_phase_s >= block_duration_s => {
                self.profile = Some(Profile::Ramp(RampProfile::new(
                    estimate.height_m,
                    ramp_velocity_mps,
                    0.0,
                )));
                self.enter(Phase::TrackProfile, t_s);
            }
            (Phase::ConstantDivergence, LandingStrategy::DivergenceStart { duration_s, .. })
                if in_phase_s >= duration_s =>
            {
                let (steepest, gentlest) = PROFILE_DIVERGENCE_RANGE_PER_S;
                let divergence_at_switch =
                    (estimate.velocity_mps / estimate.height_m).clamp(steepest, gentlest);
                self.profile = Some(Profile::Exponential(ExponentialProfile::new(
                    estimate.height_m,
                    divergence_at_switch,
                )));
                self.enter(Phase::TrackProfile, t_s);
            }
            _ => {}
        }

        let limit = self.config.accel_limit_mps2;
        let command = match self.phase {
            Phase::Excitation => {
                let LandingStrategy::ExcitationStart {
                    block_accel_mps2,
                    block_duration_s,
                    doublet,
                    ..
                } = self.config.strategy
                else {
                    return Ok(self.hold());
                };
                let second_half = in_phase_s >= 0.5 * block_duration_s;
                let sign = if doublet && second_half { -1.0 } else { 1.0 };
                LandingCommand {
                    accel_mps2: (sign * block_accel_mps2).clamp(-limit, limit),
                    height_ref_m: None,
                    phase: Phase::Excitation,
                }
            }
            Phase::ConstantDivergence => {
                let accel_mps2 = match (self.divergence.as_mut(), divergence_per_s) {
                    (Some(controller), Some(divergence_per_s)) => {
                        controller.update(divergence_per_s, dt_s)?
                    }
                    // No measurement this step: hold level flight.
                    _ => 0.0,
                };
                LandingCommand {
                    accel_mps2,
                    height_ref_m: None,
                    phase: Phase::ConstantDivergence,
                }
            }
            Phase::TrackProfile => {
                let (Some(controller), Some(profile)) =
                    (self.height.as_mut(), self.profile.as_mut())
                else {
                    return Ok(self.hold());
                };
                let profile = profile.as_dyn();
                profile.advance(dt_s);
                let accel_mps2 = controller.update(
                    estimate.height_m,
                    estimate.velocity_mps,
                    profile.height_m(),
                    profile.velocity_mps(),
                    dt_s,
                )?;
                LandingCommand {
                    accel_mps2,
                    height_ref_m: Some(profile.height_m()),
                    phase: Phase::TrackProfile,
                }
            }
            Phase::Touchdown => {
                let Some(touchdown) = self.config.touchdown else {
                    return Ok(self.hold());
                };
                self.trim_offset_mps2 -= touchdown.trim_decrease_rate_mps3 * dt_s;
                let damping = touchdown.velocity_gain_per_s
                    * (touchdown.velocity_mps - estimate.velocity_mps);
                LandingCommand {
                    accel_mps2: (damping + self.trim_offset_mps2).clamp(-limit, limit),
                    height_ref_m: None,
                    phase: Phase::Touchdown,
                }
            }
        };
        Ok(command)
    }

    /// Level flight (a configuration that cannot happen by construction).
    fn hold(&self) -> LandingCommand {
        LandingCommand {
            accel_mps2: 0.0,
            height_ref_m: None,
            phase: self.phase,
        }
    }
}
