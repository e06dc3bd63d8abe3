//! Height profiles for the height controller to track.
//!
//! A profile holds the reference height Z* (m) and velocity Vz* (m/s) and
//! advances by the real time step. Two are built in:
//!
//! - [`RampProfile`]: constant velocity, `x*_k = x*_(k−1) + v*·dt` (the
//!   paper's Section 5.2, v* = −0.2 m/s), stopping at a floor height;
//! - [`ExponentialProfile`]: constant divergence, `Z*(t) = Z0·e^(D* t)`,
//!   `Vz* = D*·Z*`.

mod exponential;
mod ramp;

pub use exponential::ExponentialProfile;
pub use ramp::RampProfile;

/// A reference trajectory for the height.
pub trait HeightProfile {
    /// The reference height Z* (m).
    fn height_m(&self) -> f64;
    /// The reference velocity Vz* (m/s).
    fn velocity_mps(&self) -> f64;
    /// Advances the reference by `dt_s` seconds (ignored if not positive).
    fn advance(&mut self, dt_s: f64);
}
