//! Constant-divergence height profile.

use super::HeightProfile;

/// `Z*(t) = Z0·e^(D* t)`, `Vz* = D*·Z*`: the trajectory of a perfect
/// constant-divergence landing (D* < 0, 1/s), advanced exactly over each
/// step.
///
/// # Examples
///
/// ```
/// use looming_core::guidance::{ExponentialProfile, HeightProfile};
///
/// let mut profile = ExponentialProfile::new(4.0, -0.5);
/// profile.advance(2.0);
/// assert!((profile.height_m() - 4.0 * (-1.0f64).exp()).abs() < 1e-12);
/// assert!((profile.velocity_mps() + 0.5 * profile.height_m()).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExponentialProfile {
    height_m: f64,
    divergence_per_s: f64,
}

impl ExponentialProfile {
    /// Starts at `height0_m` with divergence `divergence_per_s`.
    pub fn new(height0_m: f64, divergence_per_s: f64) -> Self {
        Self {
            height_m: height0_m,
            divergence_per_s,
        }
    }

    /// The profile's constant divergence D* (1/s).
    pub fn divergence_per_s(&self) -> f64 {
        self.divergence_per_s
    }
}

impl HeightProfile for ExponentialProfile {
    fn height_m(&self) -> f64 {
        self.height_m
    }

    fn velocity_mps(&self) -> f64 {
        self.divergence_per_s * self.height_m
    }

    fn advance(&mut self, dt_s: f64) {
        if dt_s.is_finite() && dt_s > 0.0 {
            self.height_m *= libm::exp(self.divergence_per_s * dt_s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_the_exponential_exactly_over_uneven_steps() {
        let mut profile = ExponentialProfile::new(3.0, -0.3);
        assert_eq!(profile.divergence_per_s(), -0.3);
        for dt_s in [0.01, 0.5, 0.033, 1.2] {
            profile.advance(dt_s);
        }
        let t_s: f64 = 0.01 + 0.5 + 0.033 + 1.2;
        assert!((profile.height_m() - 3.0 * (-0.3 * t_s).exp()).abs() < 1e-12);
        assert!((profile.velocity_mps() - (-0.3) * profile.height_m()).abs() < 1e-15);
    }

    #[test]
    fn ignores_time_steps_that_are_not_positive_and_finite() {
        let mut profile = ExponentialProfile::new(2.0, -0.5);
        for dt_s in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            profile.advance(dt_s);
            assert_eq!(profile.height_m(), 2.0, "dt = {dt_s}");
        }
    }
}
