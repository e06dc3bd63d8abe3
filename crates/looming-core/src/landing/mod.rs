//! The landing state machine: the paper's landing strategies (Section 5)
//! with their start-up and touchdown handling.
//!
//! Strategies ([`LandingStrategy`]):
//!
//! - **constant divergence** (Section 5.1): PI on the measured divergence
//!   for the whole descent, the EKF running alongside;
//! - **excitation start** (Section 5.2, Fig. 8): a block input for a short
//!   time (the paper: 0.5 s) so the EKF can observe the height, then the
//!   linear height controller of Eq. 15 on the EKF estimates, tracking a
//!   ramp `x*_k = x*_(k−1) + v*·dt` from the estimated height;
//! - **divergence start** (Fig. 9): constant divergence for a few seconds
//!   (the paper: 2 s), then the height controller tracking a profile made
//!   from the estimates at the switch — a constant-divergence profile
//!   `Z*(t) = Ẑ_s·e^(D_s t)` with `D_s = V̂z_s/Ẑ_s`, which starts at the
//!   estimated velocity (the paper: ≈ −0.8 m/s) and slows down to the
//!   ground.
//!
//! Touchdown (Section 5.1): once the estimated height is below
//! `touchdown_height_m` (the paper: 0.2 m), vision is unreliable; the
//! controller stops using the divergence and the height reference, damps
//! the estimated velocity towards `touchdown_velocity_mps`, and lowers the
//! trim steadily (`trim_decrease_rate_mps3`) until ground contact.
//!
//! Beyond the paper, constant-divergence landings whose gain carries the
//! height ([`gain`]; de Croon 2016, Ho et al. 2018): a fixed gain whose
//! oscillation onset starts the final landing, an adaptive gain held at
//! the edge of oscillation, an exponential gain after a ramp to the onset
//! at hover, and a gain scheduled from the estimated height. Each onset or
//! adapted gain gives a height ([`HeightObservation`]) that the flight
//! loop hands to the estimator.
//!
//! Any strategy's constant-divergence and profile phases may add a
//! persistent excitation ([`DitherConfig`], [`dither`]), a sinusoid that
//! keeps the height observable when the efference copy is biased.
//!
//! Commands are vertical accelerations μ (m/s², > 0 up, gravity
//! compensated), limited to ±`accel_limit_mps2`.

mod config;
pub mod dither;
pub mod gain;
mod gain_config;
mod lander;

pub use config::{LandingConfig, LandingStrategy, TouchdownConfig};
pub use dither::DitherConfig;
pub use gain::HeightObservation;
pub use gain_config::{
    AdaptiveGainConfig, ExponentialGainConfig, FixedGainConfig, ScheduledGainConfig,
};
pub use lander::{Lander, LandingCommand, Phase};
