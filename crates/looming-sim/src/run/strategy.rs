//! The scenario's strategy as a [`Pilot`] of the flight loop: a landing
//! (the core's state machine) or a scripted open-loop input.

use looming_core::control::{ControlError, PiGains};
use looming_core::estimation::StateAndCovariance;
use looming_core::flight::{Pilot, PilotCommand};
use looming_core::landing::{Lander, LandingConfig, LandingStrategy};

use crate::scenario::{CosineInput, Scenario, ScenarioError, Strategy};

/// The pilot of a scenario: what `looming simulate` flies, usable on
/// other data (the Python `looming.Autopilot`).
#[derive(Debug, Clone)]
pub enum ScenarioPilot {
    /// `μ(t) = Σ amplitude·cos(2π t / period + phase)`, no feedback.
    OpenLoop(Vec<CosineInput>),
    /// The landing state machine.
    Landing(Box<Lander>),
}

impl ScenarioPilot {
    /// The scenario's strategy and touchdown handling, at its start
    /// (refused when a gain strategy's settings are).
    pub fn new(scenario: &Scenario) -> Result<Self, ScenarioError> {
        let (strategy, accel_limit_mps2) = match &scenario.strategy {
            Strategy::OpenLoop { inputs } => return Ok(Self::OpenLoop(inputs.clone())),
            Strategy::ConstantDivergence {
                setpoint_per_s,
                kp,
                ki,
                accel_limit_mps2,
            } => (
                LandingStrategy::ConstantDivergence {
                    setpoint_per_s: *setpoint_per_s,
                    gains: PiGains { kp: *kp, ki: *ki },
                },
                *accel_limit_mps2,
            ),
            Strategy::ExcitationStart {
                block_accel_mps2,
                block_duration_s,
                doublet,
                ramp_velocity_mps,
                height_gains: gains,
                accel_limit_mps2,
            } => (
                LandingStrategy::ExcitationStart {
                    block_accel_mps2: *block_accel_mps2,
                    block_duration_s: *block_duration_s,
                    doublet: *doublet,
                    ramp_velocity_mps: *ramp_velocity_mps,
                    gains: *gains,
                },
                *accel_limit_mps2,
            ),
            Strategy::DivergenceStart {
                setpoint_per_s,
                kp,
                ki,
                duration_s,
                height_gains: gains,
                accel_limit_mps2,
            } => (
                LandingStrategy::DivergenceStart {
                    setpoint_per_s: *setpoint_per_s,
                    divergence_gains: PiGains { kp: *kp, ki: *ki },
                    duration_s: *duration_s,
                    gains: *gains,
                },
                *accel_limit_mps2,
            ),
            Strategy::FixedGain {
                accel_limit_mps2, ..
            }
            | Strategy::AdaptiveGain {
                accel_limit_mps2, ..
            }
            | Strategy::ExponentialGain {
                accel_limit_mps2, ..
            }
            | Strategy::ScheduledGain {
                accel_limit_mps2, ..
            } => {
                let strategy = scenario
                    .gain_strategy()
                    .map_err(ScenarioError::Strategy)?
                    .ok_or(ScenarioError::Invalid {
                        key: "strategy.kind",
                        value: f64::NAN,
                        reason: "is not a gain strategy",
                    })?;
                (strategy, *accel_limit_mps2)
            }
        };
        let touchdown = scenario.touchdown;
        Ok(Self::Landing(Box::new(Lander::new(LandingConfig {
            strategy,
            touchdown,
            accel_limit_mps2,
            dither: scenario.dither,
        }))))
    }
}

impl Pilot for ScenarioPilot {
    fn command(
        &mut self,
        t_s: f64,
        dt_s: f64,
        divergence_per_s: Option<f64>,
        estimate: &StateAndCovariance,
    ) -> Result<PilotCommand, ControlError> {
        match self {
            // Sampled at the middle of the hold interval: a cosine held from
            // its value at the interval's start would carry a mean offset of
            // amplitude·dt/2 into the velocity and make the vehicle drift.
            Self::OpenLoop(inputs) => Ok(PilotCommand::plain(
                inputs
                    .iter()
                    .map(|input| {
                        input.amplitude_mps2
                            * (core::f64::consts::TAU * (t_s + 0.5 * dt_s) / input.period_s
                                + input.phase_rad)
                                .cos()
                    })
                    .sum(),
                None,
                "open-loop",
            )),
            Self::Landing(lander) => lander.command(t_s, dt_s, divergence_per_s, estimate),
        }
    }

    fn trusts_vision(&self) -> bool {
        match self {
            Self::OpenLoop(_) => true,
            Self::Landing(lander) => lander.trusts_vision(),
        }
    }
}
