//! Vertical controllers. All output the commanded vertical acceleration μ
//! (m/s², > 0 up, gravity compensated), limited to a configured range.
//!
//! - [`PiController`]: the shared PI law with dt-scaled integral,
//!   anti-windup and output limits.
//! - [`DivergenceController`]: constant-divergence landing, `μ = Kp(D* − D)
//!   + Ki∫(D* − D)dt` (Eq. 2, plus the integral the flight tests used).
//! - [`HeightController`]: the linear PI on the estimated height of Eq. 15,
//!   with optional damping on the estimated velocity.

mod divergence;
mod error;
pub(crate) use error::finite;
mod height;
mod pi;

pub use divergence::DivergenceController;
pub use error::ControlError;
pub use height::{HeightController, HeightGains};
pub use pi::{OutputLimits, PiController, PiGains};
