//! The running state machine.

use crate::control::finite;
use crate::control::{
    ControlError, DivergenceController, HeightController, HeightGains, OutputLimits,
};
use crate::estimation::StateAndCovariance;
use crate::guidance::{ExponentialProfile, HeightProfile, RampProfile};

use super::gain::{GainLoop, HeightObservation};
use super::{LandingConfig, LandingStrategy, TouchdownConfig};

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
    /// Hovering while the gain grows to the oscillation onset.
    GainRamp,
    /// Hovering with a reduced gain after the onset.
    Hover,
}

impl Phase {
    /// Lower-case name, as in traces.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Excitation => "excitation",
            Self::ConstantDivergence => "constant-divergence",
            Self::TrackProfile => "track-profile",
            Self::Touchdown => "touchdown",
            Self::GainRamp => "gain-ramp",
            Self::Hover => "hover",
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
    /// The divergence gain flown (m/s), for the gain strategies.
    pub gain: Option<f64>,
    /// The oscillation detector's covariance, for the gain strategies
    /// once its window is full.
    pub oscillation_covariance: Option<f64>,
    /// A height from the loop's gain at this sample, for the estimator.
    pub height_observation: Option<HeightObservation>,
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

/// The block input of the excitation start.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Block {
    accel_mps2: f64,
    duration_s: f64,
    doublet: bool,
}

/// What follows the start-up phase: the height controller with these
/// gains, on a profile made from the estimates at the switch.
#[derive(Debug, Clone, Copy, PartialEq)]
enum ProfileStart {
    /// A ramp at this velocity (m/s) from the estimated height.
    Ramp { velocity_mps: f64 },
    /// A constant-divergence profile from the estimated height and
    /// divergence.
    Exponential,
}

/// The running phase, owning what it runs: no phase can be entered
/// without its controller.
// The gain strategies' detector window (about 1.5 KB) lives in place: no
// heap in this crate, so no box for the large variant.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, PartialEq)]
enum Stage {
    /// The block input, then a ramp.
    Excitation {
        block: Block,
        ramp_velocity_mps: f64,
        gains: HeightGains,
    },
    /// PI on the measured divergence, possibly switching to a profile.
    ConstantDivergence {
        controller: DivergenceController,
        /// `Some`: after this long, switch to the height controller.
        then: Option<(f64, HeightGains)>,
    },
    /// The height controller on a profile.
    TrackProfile {
        controller: HeightController,
        profile: Profile,
    },
    /// A gain strategy's constant-divergence loop.
    Gain(GainLoop),
    /// Near the ground: damping, trim lowered.
    Touchdown {
        config: TouchdownConfig,
        /// Trim offset accumulated so far (m/s², ≤ 0).
        trim_offset_mps2: f64,
    },
}

impl Stage {
    fn phase(&self) -> Phase {
        match self {
            Self::Excitation { .. } => Phase::Excitation,
            Self::ConstantDivergence { .. } => Phase::ConstantDivergence,
            Self::TrackProfile { .. } => Phase::TrackProfile,
            Self::Touchdown { .. } => Phase::Touchdown,
            Self::Gain(gain) => gain.phase(),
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
///     dither: None,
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
    stage: Stage,
    /// Time the current phase started (s); `None` before the first update.
    phase_start_s: Option<f64>,
}

impl Lander {
    /// A state machine at the start of its landing.
    pub fn new(config: LandingConfig) -> Self {
        let limits = OutputLimits::symmetric(config.accel_limit_mps2);
        let stage = match config.strategy {
            LandingStrategy::ConstantDivergence {
                setpoint_per_s,
                gains,
            } => Stage::ConstantDivergence {
                controller: DivergenceController::new(setpoint_per_s, gains, limits),
                then: None,
            },
            LandingStrategy::ExcitationStart {
                block_accel_mps2,
                block_duration_s,
                doublet,
                ramp_velocity_mps,
                gains,
            } => Stage::Excitation {
                block: Block {
                    accel_mps2: block_accel_mps2,
                    duration_s: block_duration_s,
                    doublet,
                },
                ramp_velocity_mps,
                gains,
            },
            LandingStrategy::DivergenceStart {
                setpoint_per_s,
                divergence_gains,
                duration_s,
                gains,
            } => Stage::ConstantDivergence {
                controller: DivergenceController::new(setpoint_per_s, divergence_gains, limits),
                then: Some((duration_s, gains)),
            },
            LandingStrategy::FixedGain(config) => Stage::Gain(GainLoop::fixed(config, limits)),
            LandingStrategy::AdaptiveGain(config) => {
                Stage::Gain(GainLoop::adaptive(config, limits))
            }
            LandingStrategy::ExponentialGain(config) => {
                Stage::Gain(GainLoop::exponential(config, limits))
            }
            LandingStrategy::ScheduledGain(config) => {
                Stage::Gain(GainLoop::scheduled(config, limits))
            }
        };
        Self {
            config,
            stage,
            phase_start_s: None,
        }
    }

    /// The current phase.
    pub fn phase(&self) -> Phase {
        self.stage.phase()
    }

    /// The configuration.
    pub fn config(&self) -> &LandingConfig {
        &self.config
    }

    fn enter(&mut self, stage: Stage, t_s: f64) {
        self.stage = stage;
        self.phase_start_s = Some(t_s);
    }

    /// The height controller on a profile made from the estimate at the
    /// switch.
    fn track_profile(
        &self,
        start: ProfileStart,
        gains: HeightGains,
        estimate: &StateAndCovariance,
    ) -> Stage {
        let profile = match start {
            ProfileStart::Ramp { velocity_mps } => {
                Profile::Ramp(RampProfile::new(estimate.height_m, velocity_mps, 0.0))
            }
            ProfileStart::Exponential => {
                let (steepest, gentlest) = PROFILE_DIVERGENCE_RANGE_PER_S;
                let divergence_at_switch =
                    (estimate.velocity_mps / estimate.height_m).clamp(steepest, gentlest);
                Profile::Exponential(ExponentialProfile::new(
                    estimate.height_m,
                    divergence_at_switch,
                ))
            }
        };
        Stage::TrackProfile {
            controller: HeightController::new(
                gains,
                OutputLimits::symmetric(self.config.accel_limit_mps2),
            ),
            profile,
        }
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
        if let Some(dither) = self.config.dither
            && !dither.is_valid()
        {
            let (setting, value) = if dither.frequency_hz.is_finite() && dither.frequency_hz > 0.0 {
                (
                    "dither.divergence_amplitude_per_s",
                    dither.divergence_amplitude_per_s,
                )
            } else {
                ("dither.frequency_hz", dither.frequency_hz)
            };
            return Err(ControlError::InvalidSetting { setting, value });
        }
        let phase_start_s = *self.phase_start_s.get_or_insert(t_s);
        let in_phase_s = t_s - phase_start_s;
        // Touchdown pre-empts every other phase.
        if let Some(touchdown) = self.config.touchdown
            && !matches!(self.stage, Stage::Touchdown { .. })
            && estimate.height_m < touchdown.height_m
        {
            let stage = Stage::Touchdown {
                config: touchdown,
                trim_offset_mps2: 0.0,
            };
            self.enter(stage, t_s);
        }
        // The start-up's switch to the profile.
        let switch = match self.stage {
            Stage::Excitation {
                block,
                ramp_velocity_mps,
                gains,
            } if in_phase_s >= block.duration_s => Some((
                ProfileStart::Ramp {
                    velocity_mps: ramp_velocity_mps,
                },
                gains,
            )),
            Stage::ConstantDivergence {
                then: Some((after_s, gains)),
                ..
            } if in_phase_s >= after_s => Some((ProfileStart::Exponential, gains)),
            _ => None,
        };
        if let Some((start, gains)) = switch {
            let stage = self.track_profile(start, gains, estimate);
            self.enter(stage, t_s);
        }

        let limit = self.config.accel_limit_mps2;
        if let Stage::Gain(gain_loop) = &mut self.stage {
            let phase = gain_loop.phase();
            let output = gain_loop.update(dt_s, divergence_per_s, estimate)?;
            if output.finished {
                // The fixed gain's onset: the final landing.
                let stage = Stage::Touchdown {
                    config: self.config.touchdown.unwrap_or_default(),
                    trim_offset_mps2: 0.0,
                };
                self.enter(stage, t_s);
            }
            return Ok(LandingCommand {
                accel_mps2: output.accel_mps2,
                height_ref_m: None,
                phase,
                gain: Some(output.gain),
                oscillation_covariance: output.covariance,
                height_observation: output.observation,
            });
        }
        let (accel_mps2, height_ref_m) = match &mut self.stage {
            Stage::Excitation { block, .. } => {
                let second_half = in_phase_s >= 0.5 * block.duration_s;
                let sign = if block.doublet && second_half {
                    -1.0
                } else {
                    1.0
                };
                ((sign * block.accel_mps2).clamp(-limit, limit), None)
            }
            Stage::ConstantDivergence { controller, .. } => match divergence_per_s {
                Some(divergence_per_s) => (controller.update(divergence_per_s, dt_s)?, None),
                // No measurement this step: hold level flight.
                None => (0.0, None),
            },
            Stage::TrackProfile {
                controller,
                profile,
            } => {
                let profile = profile.as_dyn();
                profile.advance(dt_s);
                let accel_mps2 = controller.update(
                    estimate.height_m,
                    estimate.velocity_mps,
                    profile.height_m(),
                    profile.velocity_mps(),
                    dt_s,
                )?;
                (accel_mps2, Some(profile.height_m()))
            }
            Stage::Touchdown {
                config,
                trim_offset_mps2,
            } => {
                *trim_offset_mps2 -= config.trim_decrease_rate_mps3 * dt_s;
                let damping =
                    config.velocity_gain_per_s * (config.velocity_mps - estimate.velocity_mps);
                ((damping + *trim_offset_mps2).clamp(-limit, limit), None)
            }
            // Handled above.
            Stage::Gain(_) => (0.0, None),
        };
        let dithered = matches!(
            self.stage,
            Stage::ConstantDivergence { .. } | Stage::TrackProfile { .. }
        );
        let accel_mps2 = match self.config.dither {
            Some(dither) if dithered => {
                // Counted from the start of this phase (after a switch).
                let in_phase_s = t_s - self.phase_start_s.unwrap_or(t_s);
                let dither_mps2 = dither.accel_mps2(in_phase_s, dt_s, estimate.height_m);
                (accel_mps2 + finite("dither", dither_mps2)?).clamp(-limit, limit)
            }
            _ => accel_mps2,
        };
        Ok(LandingCommand {
            accel_mps2,
            height_ref_m,
            phase: self.stage.phase(),
            gain: None,
            oscillation_covariance: None,
            height_observation: None,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::control::PiGains;
    use crate::estimation::Covariance2;

    const DT_S: f64 = 0.05;
    const GAINS: HeightGains = HeightGains {
        kp: 1.0,
        ki: 0.0,
        kv: 0.5,
    };

    fn at(height_m: f64, velocity_mps: f64) -> StateAndCovariance {
        StateAndCovariance {
            height_m,
            velocity_mps,
            covariance: Covariance2::diagonal(0.01, 0.01),
        }
    }

    fn lander(strategy: LandingStrategy, touchdown: Option<TouchdownConfig>) -> Lander {
        Lander::new(LandingConfig {
            strategy,
            touchdown,
            accel_limit_mps2: 3.0,
            dither: None,
        })
    }

    #[test]
    fn phases_have_their_trace_names() {
        let names = [
            (Phase::Excitation, "excitation"),
            (Phase::ConstantDivergence, "constant-divergence"),
            (Phase::TrackProfile, "track-profile"),
            (Phase::Touchdown, "touchdown"),
            (Phase::GainRamp, "gain-ramp"),
            (Phase::Hover, "hover"),
        ];
        for (phase, name) in names {
            assert_eq!(phase.name(), name);
        }
    }

    /// A doublet block (+a for half its duration, then −a), then the ramp
    /// profile from the estimated height at the ramp's velocity.
    #[test]
    fn the_excitation_block_then_the_ramp_profile() {
        let mut lander = lander(
            LandingStrategy::ExcitationStart {
                block_accel_mps2: 0.4,
                block_duration_s: 0.5,
                doublet: true,
                ramp_velocity_mps: -0.2,
                gains: GAINS,
            },
            None,
        );
        let estimate = at(2.0, 0.0);
        for k in 0..10 {
            let t_s = f64::from(k) * DT_S;
            let command = lander.update(t_s, DT_S, Some(0.0), &estimate).unwrap();
            assert_eq!(command.phase, Phase::Excitation, "t = {t_s}");
            let expected = if t_s >= 0.25 - 1e-12 { -0.4 } else { 0.4 };
            assert_eq!(command.accel_mps2, expected, "t = {t_s}");
            assert_eq!(command.height_ref_m, None);
        }
        let command = lander.update(0.5, DT_S, Some(0.0), &estimate).unwrap();
        assert_eq!(command.phase, Phase::TrackProfile);
        // The profile starts at the estimate and advances by v*·dt first.
        let height_ref_m = command.height_ref_m.unwrap();
        assert!(
            (height_ref_m - (2.0 - 0.2 * DT_S)).abs() < 1e-12,
            "{height_ref_m}"
        );
        // kp·(Z* − Z) + kv·(V* − V), within the limit.
        let expected = 1.0 * (height_ref_m - 2.0) + 0.5 * (-0.2 - 0.0);
        assert!((command.accel_mps2 - expected).abs() < 1e-12, "{command:?}");
    }

    /// After `duration_s` of constant divergence, an exponential profile
    /// with the divergence the estimates show, kept within
    /// PROFILE_DIVERGENCE_RANGE_PER_S.
    #[test]
    fn constant_divergence_then_the_exponential_profile_at_the_estimated_divergence() {
        for (velocity_mps, expected_per_s) in [(-0.6, -0.3), (0.0, -0.05), (-6.0, -1.0)] {
            let mut lander = lander(
                LandingStrategy::DivergenceStart {
                    setpoint_per_s: -0.3,
                    divergence_gains: PiGains { kp: 1.0, ki: 0.0 },
                    duration_s: 0.2,
                    gains: GAINS,
                },
                None,
            );
            let estimate = at(2.0, velocity_mps);
            for k in 0..4 {
                let t_s = f64::from(k) * DT_S;
                let command = lander.update(t_s, DT_S, Some(-0.25), &estimate).unwrap();
                assert_eq!(command.phase, Phase::ConstantDivergence, "t = {t_s}");
                // kp·(D* − D).
                assert!((command.accel_mps2 - (-0.05)).abs() < 1e-12, "{command:?}");
            }
            let command = lander.update(0.2, DT_S, Some(-0.25), &estimate).unwrap();
            assert_eq!(command.phase, Phase::TrackProfile);
            let height_ref_m = command.height_ref_m.unwrap();
            let expected_m = 2.0 * (expected_per_s * DT_S).exp();
            assert!(
                (height_ref_m - expected_m).abs() < 1e-12,
                "{velocity_mps}: {height_ref_m}"
            );
        }
    }

    /// Below the touchdown height: `kv·(v* − v)` plus a trim offset that
    /// falls by `rate·dt` per step, from any phase; vision is no longer
    /// needed.
    #[test]
    fn touchdown_damps_towards_its_velocity_and_lowers_the_trim() {
        let touchdown = TouchdownConfig {
            height_m: 0.3,
            velocity_mps: -0.2,
            velocity_gain_per_s: 2.0,
            trim_decrease_rate_mps3: 1.0,
        };
        let mut lander = lander(
            LandingStrategy::ConstantDivergence {
                setpoint_per_s: -0.3,
                gains: PiGains { kp: 1.0, ki: 0.0 },
            },
            Some(touchdown),
        );
        let command = lander
            .update(0.0, DT_S, Some(-0.3), &at(0.31, -0.1))
            .unwrap();
        assert_eq!(command.phase, Phase::ConstantDivergence);
        for k in 1..=3 {
            let command = lander
                .update(f64::from(k) * DT_S, DT_S, None, &at(0.29, -0.1))
                .unwrap();
            assert_eq!(command.phase, Phase::Touchdown);
            let expected = 2.0 * (-0.2 + 0.1) - 1.0 * DT_S * f64::from(k);
            assert!(
                (command.accel_mps2 - expected).abs() < 1e-12,
                "step {k}: {command:?}"
            );
        }
        // Clamped to the limit.
        let command = lander.update(0.2, DT_S, None, &at(0.29, 5.0)).unwrap();
        assert_eq!(command.accel_mps2, -3.0);
    }
}
