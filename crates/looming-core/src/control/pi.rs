//! The PI law shared by every controller.
//!
//! `u = kp·e + ki·I`, `I = Σ e·dt` (the integral is scaled by the real time
//! step — Paparazzi's landing module sums `e` unscaled, which changes the
//! gain with the loop rate). Anti-windup: the integral is bounded by
//! `integral_limit`, and it is not advanced on a step where the output is
//! saturated and the error would push it further into saturation
//! (conditional integration). The output is clamped to [`OutputLimits`].

use super::error::{ControlError, finite};

/// Proportional and integral gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PiGains {
    /// Proportional gain (output units per error unit).
    pub kp: f64,
    /// Integral gain (output units per error unit per second).
    pub ki: f64,
}

/// Output range of a controller (m/s² for the vertical controllers).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputLimits {
    /// Lowest output.
    pub min: f64,
    /// Highest output.
    pub max: f64,
}

impl OutputLimits {
    /// ±`limit`.
    pub const fn symmetric(limit: f64) -> Self {
        Self {
            min: -limit,
            max: limit,
        }
    }

    /// Unlimited.
    pub const UNLIMITED: Self = Self {
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
    };
}

/// A PI controller with anti-windup and output limits.
///
/// # Examples
///
/// ```
/// use looming_core::control::{OutputLimits, PiController, PiGains};
///
/// let mut pi = PiController::new(PiGains { kp: 2.0, ki: 1.0 }, OutputLimits::symmetric(3.0));
/// let u = pi.update(0.5, 0.1)?; // 2·0.5 + 1·(0.5·0.1)
/// assert!((u - 1.05).abs() < 1e-12);
/// assert_eq!(pi.update(10.0, 0.1)?, 3.0); // saturated
/// # Ok::<(), looming_core::control::ControlError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct PiController {
    gains: PiGains,
    limits: OutputLimits,
    integral_limit: f64,
    integral: f64,
}

impl PiController {
    /// A controller with zero integral and no bound on the integral other
    /// than conditional integration.
    pub fn new(gains: PiGains, limits: OutputLimits) -> Self {
        Self {
            gains,
            limits,
            integral_limit: f64::INFINITY,
            integral: 0.0,
        }
    }

    /// Bounds `|Σ e·dt|` by `limit` (error units × s).
    pub fn with_integral_limit(mut self, limit: f64) -> Self {
        self.integral_limit = limit.abs();
        self
    }

    /// The gains.
    pub fn gains(&self) -> PiGains {
        self.gains
    }

    /// The accumulated `Σ e·dt`.
    pub fn integral(&self) -> f64 {
        self.integral
    }

    /// Sets the integral, e.g. for a bumpless hand-over from another
    /// controller (clamped to the integral limit).
    pub fn set_integral(&mut self, integral: f64) {
        if integral.is_finite() {
            self.integral = integral.clamp(-self.integral_limit, self.integral_limit);
        }
    }

    /// Clears the integral.
    pub fn reset(&mut self) {
        self.integral = 0.0;
    }

    /// One step with error `error` over `dt_s` seconds; returns the output.
    pub fn update(&mut self, error: f64, dt_s: f64) -> Result<f64, ControlError> {
        self.update_with_term(error, 0.0, dt_s)
    }

    /// One step whose output also includes `extra_term` (e.g. a damping or
    /// feed-forward term), so that saturation and anti-windup act on the
    /// whole command: `u = clamp(kp·e + ki·I + extra_term)`.
    pub fn update_with_term(
        &mut self,
        error: f64,
        extra_term: f64,
        dt_s: f64,
    ) -> Result<f64, ControlError> {
        let error = finite("error", error)?;
        let extra_term = finite("extra term", extra_term)?;
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return Err(ControlError::InvalidTimeStep { dt_s });
        }
        let PiGains { kp, ki } = self.gains;
        let proportional = kp * error + extra_term;
        let candidate =
            (self.integral + error * dt_s).clamp(-self.integral_limit, self.integral_limit);
        let unsaturated = proportional + ki * candidate;
        let winding_up = (unsaturated > self.limits.max && ki * error > 0.0)
            || (unsaturated < self.limits.min && ki * error < 0.0);
        if !winding_up {
            self.integral = candidate;
        }
        let output = proportional + ki * self.integral;
        Ok(output.clamp(self.limits.min, self.limits.max))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn integral_is_scaled_by_dt() {
        // The same error for the same duration gives the same integral at
        // any loop rate.
        for dt in [0.01, 0.05, 0.2] {
            let mut pi = PiController::new(PiGains { kp: 0.0, ki: 1.0 }, OutputLimits::UNLIMITED);
            let steps = (1.0 / dt) as usize;
            let mut u = 0.0;
            for _ in 0..steps {
                u = pi.update(0.5, dt).unwrap();
            }
            assert_relative_eq!(u, 0.5, epsilon = 1e-9);
        }
    }

    #[test]
    fn no_windup_while_saturated() {
        let mut pi = PiController::new(PiGains { kp: 1.0, ki: 1.0 }, OutputLimits::symmetric(1.0));
        for _ in 0..100 {
            assert_eq!(pi.update(5.0, 0.1).unwrap(), 1.0);
        }
        // The integral did not grow while saturated: a sign change of the
        // error takes effect at once.
        assert!(pi.integral() < 1.0);
        assert!(pi.update(-1.0, 0.1).unwrap() < 0.0);
    }

    #[test]
    fn refuses_bad_input_without_changing_state() {
        let mut pi = PiController::new(PiGains { kp: 1.0, ki: 1.0 }, OutputLimits::UNLIMITED);
        pi.update(1.0, 0.1).unwrap();
        let before = pi.clone();
        assert!(pi.update(f64::NAN, 0.1).is_err());
        assert!(pi.update(1.0, 0.0).is_err());
        assert_eq!(pi, before);
    }

    #[test]
    fn output_is_kp_error_plus_ki_integral() {
        let gains = PiGains { kp: 2.0, ki: 3.0 };
        let mut pi = PiController::new(gains, OutputLimits::UNLIMITED);
        assert_eq!(pi.gains(), gains);
        // I = 0.5·0.1 = 0.05: u = 2·0.5 + 3·0.05.
        assert_relative_eq!(pi.update(0.5, 0.1).unwrap(), 1.15, epsilon = 1e-12);
        assert_relative_eq!(pi.integral(), 0.05, epsilon = 1e-15);
        // I = 0.05 − 0.2·0.2 = 0.01: u = 2·(−0.2) + 3·0.01.
        assert_relative_eq!(pi.update(-0.2, 0.2).unwrap(), -0.37, epsilon = 1e-12);
        assert_relative_eq!(pi.integral(), 0.01, epsilon = 1e-15);
    }

    #[test]
    fn the_extra_term_is_inside_the_saturation() {
        let mut pi = PiController::new(PiGains { kp: 1.0, ki: 0.0 }, OutputLimits::symmetric(1.0));
        assert_relative_eq!(
            pi.update_with_term(0.5, 0.25, 0.1).unwrap(),
            0.75,
            epsilon = 1e-12
        );
        assert_eq!(pi.update_with_term(0.5, 0.75, 0.1).unwrap(), 1.0);
        assert_eq!(pi.update_with_term(-0.5, -0.75, 0.1).unwrap(), -1.0);
    }

    #[test]
    fn the_integral_can_be_set_bounded_and_reset() {
        let mut pi = PiController::new(PiGains { kp: 1.0, ki: 2.0 }, OutputLimits::UNLIMITED)
            .with_integral_limit(-0.5);
        pi.set_integral(0.25);
        assert_eq!(pi.integral(), 0.25);
        // u = 1·0 + 2·0.25 with zero error.
        assert_relative_eq!(pi.update(0.0, 0.1).unwrap(), 0.5, epsilon = 1e-12);
        // The limit is |−0.5|: set and accumulated values stay within it.
        pi.set_integral(3.0);
        assert_eq!(pi.integral(), 0.5);
        pi.set_integral(-3.0);
        assert_eq!(pi.integral(), -0.5);
        for _ in 0..10 {
            pi.update(-1.0, 1.0).unwrap();
        }
        assert_eq!(pi.integral(), -0.5);
        pi.set_integral(f64::NAN);
        assert_eq!(pi.integral(), -0.5);
        pi.reset();
        assert_eq!(pi.integral(), 0.0);
        assert_relative_eq!(
            pi.update(0.3, 0.1).unwrap(),
            0.3 + 2.0 * 0.03,
            epsilon = 1e-12
        );
    }

    #[test]
    fn no_windup_at_the_lower_limit_and_unwinding_continues() {
        let mut pi = PiController::new(PiGains { kp: 1.0, ki: 1.0 }, OutputLimits::symmetric(1.0));
        for _ in 0..100 {
            assert_eq!(pi.update(-5.0, 0.1).unwrap(), -1.0);
        }
        assert!(pi.integral() > -1.0, "{}", pi.integral());
        // Saturated high with an error that unwinds: the integral moves.
        let mut pi = PiController::new(PiGains { kp: 10.0, ki: 1.0 }, OutputLimits::symmetric(1.0));
        pi.set_integral(2.0);
        assert_eq!(pi.update(0.5, 0.1).unwrap(), 1.0);
        assert_relative_eq!(pi.integral(), 2.0, epsilon = 1e-15);
        assert_eq!(pi.update_with_term(-0.1, 5.0, 0.1).unwrap(), 1.0);
        assert_relative_eq!(pi.integral(), 1.99, epsilon = 1e-12);
    }
    #[test]
    fn integrates_exactly_while_the_unsaturated_output_stays_within_the_limits() {
        // kp·e = 0.5, candidate I = 0.65: 0.5 + 1·0.65 = 1.15 > 1 with an
        // error pushing further up: the integral is held.
        let mut pi = PiController::new(PiGains { kp: 1.0, ki: 1.0 }, OutputLimits::symmetric(1.0));
        pi.set_integral(0.6);
        assert_eq!(pi.update(0.5, 0.1).unwrap(), 1.0);
        assert_eq!(pi.integral(), 0.6);
        // 0.1 + 1·0.2 = 0.3 < 1: the integral moves, although kp·e + ki + I
        // would exceed the limit.
        pi.set_integral(0.19);
        assert_relative_eq!(pi.update(0.1, 0.1).unwrap(), 0.3, epsilon = 1e-12);
        assert_relative_eq!(pi.integral(), 0.2, epsilon = 1e-15);
    }

    #[test]
    fn an_output_exactly_at_a_limit_still_integrates() {
        // 0.5·1 + 0.5·1 = 1 = max (exact in binary): not beyond the limit.
        let mut pi = PiController::new(PiGains { kp: 0.5, ki: 0.5 }, OutputLimits::symmetric(1.0));
        assert_eq!(pi.update(1.0, 1.0).unwrap(), 1.0);
        assert_eq!(pi.integral(), 1.0);
        let mut pi = PiController::new(PiGains { kp: 0.5, ki: 0.5 }, OutputLimits::symmetric(1.0));
        assert_eq!(pi.update(-1.0, 1.0).unwrap(), -1.0);
        assert_eq!(pi.integral(), -1.0);
    }

    #[test]
    fn a_small_error_beyond_the_lower_limit_does_not_wind_up() {
        // ki·e = 2·(−0.5) < 0 (while ki + e > 0): saturated low and pushing
        // lower, the integral is held.
        let mut pi = PiController::new(PiGains { kp: 4.0, ki: 2.0 }, OutputLimits::symmetric(1.0));
        assert_eq!(pi.update(-0.5, 0.1).unwrap(), -1.0);
        assert_eq!(pi.integral(), 0.0);
    }
}
