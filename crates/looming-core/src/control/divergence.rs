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
