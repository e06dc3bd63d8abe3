//! Parameters of the landing state machine.

use crate::control::{HeightGains, PiGains};

use super::{
    AdaptiveGainConfig, DitherConfig, ExponentialGainConfig, FixedGainConfig, ScheduledGainConfig,
};

/// Which landing strategy, with its own parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LandingStrategy {
    /// PI on the measured divergence for the whole landing.
    ConstantDivergence {
        /// Set-point D* (1/s, < 0).
        setpoint_per_s: f64,
        /// Gains on the divergence error (kp m/s, ki m).
        gains: PiGains,
    },
    /// Block input, then the height controller on a ramp.
    ExcitationStart {
        /// Acceleration of the block (m/s²).
        block_accel_mps2: f64,
        /// Duration of the block (s).
        block_duration_s: f64,
        /// `true`: reverse the block's sign for its second half (a
        /// doublet), so the excitation ends with the vehicle nearly at rest
        /// and the ramp starts without a velocity error.
        doublet: bool,
        /// Ramp velocity v* (m/s, < 0).
        ramp_velocity_mps: f64,
        /// Height controller gains.
        gains: HeightGains,
    },
    /// Constant divergence, then the height controller on a profile made
    /// from the estimates at the switch.
    DivergenceStart {
        /// Set-point D* of the first phase (1/s, < 0).
        setpoint_per_s: f64,
        /// Gains on the divergence error.
        divergence_gains: PiGains,
        /// Duration of the constant-divergence phase (s).
        duration_s: f64,
        /// Height controller gains.
        gains: HeightGains,
    },
    /// Constant divergence with a fixed gain; the oscillation onset
    /// gives the height and starts the final landing.
    FixedGain(FixedGainConfig),
    /// Constant divergence with the gain adapted to a covariance
    /// set-point; the gain gives the height all the way down.
    AdaptiveGain(AdaptiveGainConfig),
    /// Gain ramp at hover to the onset, hover, descent with an
    /// exponentially decreasing gain.
    ExponentialGain(ExponentialGainConfig),
    /// Constant divergence with the gain scheduled from the estimated
    /// height.
    ScheduledGain(ScheduledGainConfig),
}

/// Touchdown handling near the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct TouchdownConfig {
    /// Below this estimated height (m) the touchdown phase starts.
    pub height_m: f64,
    /// Velocity the touchdown phase damps towards (m/s, < 0).
    pub velocity_mps: f64,
    /// Damping gain on the velocity error (1/s).
    pub velocity_gain_per_s: f64,
    /// Rate at which the trim is lowered (m/s³, > 0).
    pub trim_decrease_rate_mps3: f64,
}

impl Default for TouchdownConfig {
    /// The paper's 0.2 m, damping to −0.1 m/s with gain 2 1/s, trim lowered
    /// by 0.5 m/s² per second.
    fn default() -> Self {
        Self {
            height_m: 0.2,
            velocity_mps: -0.1,
            velocity_gain_per_s: 2.0,
            trim_decrease_rate_mps3: 0.5,
        }
    }
}

/// Everything the [`crate::landing::Lander`] needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LandingConfig {
    /// The strategy.
    pub strategy: LandingStrategy,
    /// Touchdown handling; `None` flies the strategy down to contact.
    pub touchdown: Option<TouchdownConfig>,
    /// Command limit |μ| (m/s²).
    pub accel_limit_mps2: f64,
    /// A persistent excitation added to the command in the
    /// constant-divergence and profile phases ([`DitherConfig`]); `None`:
    /// the paper's commands as they are.
    pub dither: Option<DitherConfig>,
}
