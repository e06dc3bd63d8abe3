//! The scenario's strategy as a running controller.

use looming_core::control::{ControlError, DivergenceController, OutputLimits, PiGains};
use looming_core::estimation::StateAndCovariance;

use crate::scenario::{CosineInput, Strategy};

/// A command and what produced it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Command {
    /// Commanded acceleration (m/s²).
    pub accel_mps2: f64,
    /// Height reference tracked, if any (m).
    pub height_ref_m: Option<f64>,
    /// Phase name for the trace.
    pub phase: &'static str,
}

/// A strategy with its running state.
#[derive(Debug, Clone)]
pub(crate) enum Controller {
    OpenLoop(Vec<CosineInput>),
    ConstantDivergence(DivergenceController),
}

impl Controller {
    pub(crate) fn new(strategy: &Strategy) -> Self {
        match strategy {
            Strategy::OpenLoop { inputs } => Self::OpenLoop(inputs.clone()),
            Strategy::ConstantDivergence {
                setpoint_per_s,
                kp,
                ki,
                accel_limit_mps2,
            } => Self::ConstantDivergence(DivergenceController::new(
                *setpoint_per_s,
                PiGains { kp: *kp, ki: *ki },
                OutputLimits::symmetric(*accel_limit_mps2),
            )),
        }
    }

    /// The command at `t_s` from the measurement and the posterior estimate.
    pub(crate) fn command(
        &mut self,
        t_s: f64,
        dt_s: f64,
        divergence_per_s: Option<f64>,
        _estimate: &StateAndCovariance,
    ) -> Result<Command, ControlError> {
        match self {
            // Sampled at the middle of the hold interval: a cosine held from
            // its value at the interval's start would carry a mean offset of
            // amplitude·dt/2 into the velocity and make the vehicle drift.
            Self::OpenLoop(inputs) => Ok(Command {
                accel_mps2: inputs
                    .iter()
                    .map(|input| {
                        input.amplitude_mps2
                            * (core::f64::consts::TAU * (t_s + 0.5 * dt_s) / input.period_s
                                + input.phase_rad)
                                .cos()
                    })
                    .sum(),
                height_ref_m: None,
                phase: "open-loop",
            }),
            Self::ConstantDivergence(controller) => {
                let accel_mps2 = match divergence_per_s {
                    Some(divergence_per_s) => controller.update(divergence_per_s, dt_s)?,
                    // No measurement: hold level flight.
                    None => 0.0,
                };
                Ok(Command {
                    accel_mps2,
                    height_ref_m: None,
                    phase: "constant-divergence",
                })
            }
        }
    }
}
