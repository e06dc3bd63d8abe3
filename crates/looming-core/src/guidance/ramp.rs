//! Constant-velocity height profile.

use super::HeightProfile;

/// `x*_k = max(x*_(k−1) + v*·dt, floor)`: descends (v* < 0) at constant
/// velocity to a floor height, then holds it with zero reference velocity.
///
/// # Examples
///
/// ```
/// use looming_core::guidance::{HeightProfile, RampProfile};
///
/// let mut profile = RampProfile::new(2.0, -0.2, 0.0);
/// profile.advance(1.0);
/// assert!((profile.height_m() - 1.8).abs() < 1e-12);
/// profile.advance(100.0);
/// assert_eq!(profile.height_m(), 0.0);
/// assert_eq!(profile.velocity_mps(), 0.0);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RampProfile {
    height_m: f64,
    velocity_mps: f64,
    floor_m: f64,
}

impl RampProfile {
    /// Starts at `height0_m` moving at `velocity_mps` until `floor_m`.
    pub fn new(height0_m: f64, velocity_mps: f64, floor_m: f64) -> Self {
        Self {
            height_m: height0_m.max(floor_m),
            velocity_mps,
            floor_m,
        }
    }
}

impl HeightProfile for RampProfile {
    fn height_m(&self) -> f64 {
        self.height_m
    }

    fn velocity_mps(&self) -> f64 {
        if self.height_m <= self.floor_m && self.velocity_mps < 0.0 {
            0.0
        } else {
            self.velocity_mps
        }
    }

    fn advance(&mut self, dt_s: f64) {
        if dt_s.is_finite() && dt_s > 0.0 {
            self.height_m = (self.height_m + self.velocity_mps * dt_s).max(self.floor_m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn descends_at_its_velocity_until_the_floor_then_holds_it() {
        let mut profile = RampProfile::new(1.0, -0.2, 0.5);
        assert_eq!(profile.velocity_mps(), -0.2);
        profile.advance(1.0);
        assert!((profile.height_m() - 0.8).abs() < 1e-12);
        assert_eq!(
            profile.velocity_mps(),
            -0.2,
            "above the floor it still moves"
        );
        profile.advance(2.0);
        assert_eq!(profile.height_m(), 0.5);
        assert_eq!(profile.velocity_mps(), 0.0, "at the floor it holds");
    }

    #[test]
    fn a_climbing_ramp_keeps_its_velocity_at_the_floor() {
        let profile = RampProfile::new(0.5, 0.3, 0.5);
        assert_eq!(profile.velocity_mps(), 0.3);
    }

    #[test]
    fn starts_no_lower_than_the_floor() {
        assert_eq!(RampProfile::new(0.1, -0.2, 0.5).height_m(), 0.5);
    }

    #[test]
    fn ignores_time_steps_that_are_not_positive_and_finite() {
        let mut profile = RampProfile::new(2.0, -0.2, 0.0);
        for dt_s in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            profile.advance(dt_s);
            assert_eq!(profile.height_m(), 2.0, "dt = {dt_s}");
        }
    }
}
