//! Scalar signal filters for the divergence measurement.
//!
//! Both filters work on irregular sample times: every call gets the real
//! time step `dt_s` (seconds) of the sample, never an assumed rate.

mod jump_limiter;
mod low_pass;

pub use jump_limiter::JumpLimiter;
pub use low_pass::{DIVERGENCE_LOW_PASS_S, LowPass};
