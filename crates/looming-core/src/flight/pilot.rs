//! Who decides the command: the landing state machine, or something
//! outside the loop.

use crate::control::ControlError;
use crate::estimation::StateAndCovariance;
use crate::landing::{HeightObservation, Lander, Phase};

/// One command of a [`Pilot`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PilotCommand {
    /// Commanded acceleration μ (m/s², > 0 up, gravity compensated), held
    /// until the next sample.
    pub accel_mps2: f64,
    /// The height reference being tracked (m), if any.
    pub height_ref_m: Option<f64>,
    /// Name of the phase that produced the command (for traces).
    pub phase: &'static str,
    /// The divergence gain flown (m/s), when the pilot has one.
    pub gain: Option<f64>,
    /// The oscillation detector's covariance, when the pilot has one.
    pub oscillation_covariance: Option<f64>,
    /// A height the pilot measured (from its gain), which the loop hands
    /// to the estimator before holding the command.
    pub height_observation: Option<HeightObservation>,
}

impl PilotCommand {
    /// A command with only an acceleration, a reference and a phase.
    pub const fn plain(accel_mps2: f64, height_ref_m: Option<f64>, phase: &'static str) -> Self {
        Self {
            accel_mps2,
            height_ref_m,
            phase,
            gain: None,
            oscillation_covariance: None,
            height_observation: None,
        }
    }
}

/// Decides the acceleration command at each sample.
pub trait Pilot {
    /// The command for the step of `dt_s` seconds starting at `t_s`, from
    /// the (filtered) divergence measured at `t_s`, if any, and the
    /// estimator's posterior.
    fn command(
        &mut self,
        t_s: f64,
        dt_s: f64,
        divergence_per_s: Option<f64>,
        estimate: &StateAndCovariance,
    ) -> Result<PilotCommand, ControlError>;

    /// Whether the estimator should use the divergence at this sample
    /// (asked before [`Self::command`]). Default: always.
    fn trusts_vision(&self) -> bool {
        true
    }
}

/// The landing state machine flies the vehicle; it distrusts vision in its
/// touchdown phase.
impl Pilot for Lander {
    fn command(
        &mut self,
        t_s: f64,
        dt_s: f64,
        divergence_per_s: Option<f64>,
        estimate: &StateAndCovariance,
    ) -> Result<PilotCommand, ControlError> {
        let command = self.update(t_s, dt_s, divergence_per_s, estimate)?;
        Ok(PilotCommand {
            accel_mps2: command.accel_mps2,
            height_ref_m: command.height_ref_m,
            phase: command.phase.name(),
            gain: command.gain,
            oscillation_covariance: command.oscillation_covariance,
            height_observation: command.height_observation,
        })
    }

    fn trusts_vision(&self) -> bool {
        self.phase() != Phase::Touchdown
    }
}

/// A command decided outside the loop — a logged or measured
/// acceleration, a scripted input, a human pilot: set it with
/// [`Self::set`] before each sample. The loop then only estimates.
///
/// # Examples
///
/// ```
/// use looming_core::estimation::{Estimator, EstimatorConfig};
/// use looming_core::flight::{Autopilot, ExternalInput, LoopConfig};
///
/// let estimator = Estimator::new(&EstimatorConfig { height_m: 2.0, ..Default::default() })?;
/// let mut autopilot = Autopilot::new(estimator, ExternalInput::default(), LoopConfig::default())?;
/// // A log row (t, D, μ): μ acts from t until the next row.
/// autopilot.pilot_mut().set(-0.2);
/// let step = autopilot.on_sample(0.0, Some(-0.1))?;
/// assert_eq!(step.command.accel_mps2, -0.2);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ExternalInput {
    accel_mps2: f64,
}

impl ExternalInput {
    /// Sets the acceleration (m/s²) that acts from the next sample on.
    pub fn set(&mut self, accel_mps2: f64) {
        self.accel_mps2 = accel_mps2;
    }
}

impl Pilot for ExternalInput {
    fn command(
        &mut self,
        _t_s: f64,
        _dt_s: f64,
        _divergence_per_s: Option<f64>,
        _estimate: &StateAndCovariance,
    ) -> Result<PilotCommand, ControlError> {
        if !self.accel_mps2.is_finite() {
            return Err(ControlError::NonFiniteInput {
                input: "external acceleration",
                value: self.accel_mps2,
            });
        }
        Ok(PilotCommand::plain(self.accel_mps2, None, "external"))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::control::PiGains;
    use crate::estimation::Covariance2;
    use crate::landing::{LandingConfig, LandingStrategy, TouchdownConfig};

    /// The lander trusts vision until its touchdown phase.
    #[test]
    fn the_lander_distrusts_vision_in_touchdown_only() {
        let mut lander = Lander::new(LandingConfig {
            strategy: LandingStrategy::ConstantDivergence {
                setpoint_per_s: -0.3,
                gains: PiGains { kp: 1.0, ki: 0.0 },
            },
            touchdown: Some(TouchdownConfig {
                height_m: 0.5,
                ..TouchdownConfig::default()
            }),
            accel_limit_mps2: 5.0,
            dither: None,
        });
        let at = |height_m: f64| StateAndCovariance {
            height_m,
            velocity_mps: -0.3,
            covariance: Covariance2::diagonal(0.01, 0.01),
        };
        lander.command(0.0, 0.05, Some(-0.3), &at(2.0)).unwrap();
        assert!(lander.trusts_vision());
        lander.command(0.05, 0.05, Some(-0.6), &at(0.3)).unwrap();
        assert!(!lander.trusts_vision());
    }
}
