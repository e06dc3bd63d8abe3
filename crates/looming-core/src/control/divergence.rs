//! Constant-divergence landing control (the paper's Eq. 2, and the PI
//! variant of its flight tests, Section 5.1).
//!
//! `μ = Kp (D* − D) + Ki Σ (D* − D) dt`, with D the measured divergence and
//! D* < 0 the set-point (1/s). With `Ki = 0` this is exactly Eq. 2. Tracking
//! a constant D* gives `Z = Z0·e^(D* t)`: height and velocity decay
//! exponentially. Gains: `Kp` in (m/s²)/(1/s) = m/s, `Ki` in m.

use super::error::finite;
use super::{ControlError, OutputLimits, PiController, PiGains};

/// PI controller tracking a constant divergence set-point.
///
/// # Examples
///
/// ```
/// use looming_core::control::{DivergenceController, OutputLimits, PiGains};
///
/// let mut controller =
///     DivergenceController::new(-0.3, PiGains { kp: 3.0, ki: 0.0 }, OutputLimits::symmetric(5.0));
/// // Hovering (D = 0): command a descent.
/// let accel_mps2 = controller.update(0.0, 0.01)?;
/// assert!((accel_mps2 - (-0.9)).abs() < 1e-12);
/// # Ok::<(), looming_core::control::ControlError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DivergenceController {
    setpoint_per_s: f64,
    pi: PiController,
}

impl DivergenceController {
    /// Tracks `setpoint_per_s` (1/s, < 0 to land) with `gains`.
    pub fn new(setpoint_per_s: f64, gains: PiGains, limits: OutputLimits) -> Self {
        Self {
            setpoint_per_s,
            pi: PiController::new(gains, limits),
        }
    }

    /// The set-point D* (1/s).
    pub fn setpoint_per_s(&self) -> f64 {
        self.setpoint_per_s
    }

    /// The inner PI controller (e.g. to bound its integral).
    pub fn pi_mut(&mut self) -> &mut PiController {
        &mut self.pi
    }

    /// The commanded acceleration (m/s²) for the measured divergence
    /// `divergence_per_s` over a step of `dt_s` seconds.
    pub fn update(&mut self, divergence_per_s: f64, dt_s: f64) -> Result<f64, ControlError> {
        let divergence_per_s = finite("divergence", divergence_per_s)?;
        self.pi.update(self.setpoint_per_s - divergence_per_s, dt_s)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn brakes_when_approaching_faster_than_the_setpoint() {
        let gains = PiGains { kp: 2.0, ki: 0.5 };
        let mut controller = DivergenceController::new(-0.3, gains, OutputLimits::UNLIMITED);
        assert_eq!(controller.setpoint_per_s(), -0.3);
        // D = −0.5 is a faster approach than D* = −0.3: e = +0.2, brake.
        let accel_mps2 = controller.update(-0.5, 0.1).unwrap();
        assert!(
            (accel_mps2 - (2.0 * 0.2 + 0.5 * 0.02)).abs() < 1e-12,
            "{accel_mps2}"
        );
        // D = 0 (hovering): e = −0.3, descend; the integral carries over.
        let accel_mps2 = controller.update(0.0, 0.1).unwrap();
        assert!((accel_mps2 - (2.0 * -0.3 + 0.5 * (0.02 - 0.03))).abs() < 1e-12);
        assert!((controller.pi_mut().integral() - (-0.01)).abs() < 1e-15);
    }

    #[test]
    fn refuses_a_non_finite_divergence() {
        let mut controller =
            DivergenceController::new(-0.3, PiGains { kp: 1.0, ki: 1.0 }, OutputLimits::UNLIMITED);
        assert!(controller.update(f64::NAN, 0.1).is_err());
        assert!(controller.update(f64::INFINITY, 0.1).is_err());
        assert_eq!(controller.pi_mut().integral(), 0.0);
    }
}
