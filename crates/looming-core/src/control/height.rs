//! Linear PI height control on the estimates (the paper's Eq. 15).
//!
//! ```text
//! μ = kp (Z* − Ẑ) + ki Σ (Z* − Ẑ) dt + kv (Vz* − V̂z)
//! ```
//!
//! Ẑ, V̂z are the EKF estimates (m, m/s), Z*, Vz* the reference from a
//! height profile. The paper writes Eq. 15 as `K_Z1 (x̂1 − x1*) + K_Z2 Σ …`,
//! i.e. `K_Z1 = −kp`, `K_Z2 = −ki`; with `kv = 0` this is exactly Eq. 15.
//!
//! Why `kv`: on a pure double integrator (Eq. 3) a PI law on height alone
//! is unstable — the closed loop `s³ + kp·s + ki` lacks the `s²` term. The
//! AR.Drone's own damping hid this in the flight tests; in simulation, and
//! on vehicles whose inner loop takes an acceleration, the velocity
//! estimate that the EKF provides supplies the damping. Gains: `kp` in 1/s²,
//! `ki` in 1/s³, `kv` in 1/s.

use super::error::finite;
use super::{ControlError, OutputLimits, PiController, PiGains};

/// Gains of [`HeightController`] (in settings files `kp`, `kv` and an
/// optional `ki`, default 0).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct HeightGains {
    /// Height error gain (1/s²).
    pub kp: f64,
    /// Height error integral gain (1/s³).
    #[cfg_attr(feature = "serde", serde(default))]
    pub ki: f64,
    /// Velocity error gain (1/s); 0 gives the paper's Eq. 15.
    pub kv: f64,
}

/// Tracks a height profile using the estimated height and velocity.
///
/// # Examples
///
/// ```
/// use looming_core::control::{HeightController, HeightGains, OutputLimits};
///
/// let gains = HeightGains { kp: 2.0, ki: 0.1, kv: 2.0 };
/// let mut controller = HeightController::new(gains, OutputLimits::symmetric(4.0));
/// // 0.5 m above the reference, both still: command down.
/// let accel_mps2 = controller.update(2.5, 0.0, 2.0, 0.0, 0.02)?;
/// assert!(accel_mps2 < 0.0);
/// # Ok::<(), looming_core::control::ControlError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct HeightController {
    pi: PiController,
    kv: f64,
}

impl HeightController {
    /// A controller with `gains` and output `limits`.
    pub fn new(gains: HeightGains, limits: OutputLimits) -> Self {
        Self {
            pi: PiController::new(
                PiGains {
                    kp: gains.kp,
                    ki: gains.ki,
                },
                limits,
            ),
            kv: gains.kv,
        }
    }

    /// The inner PI controller on the height error.
    pub fn pi_mut(&mut self) -> &mut PiController {
        &mut self.pi
    }

    /// The commanded acceleration (m/s²) from the estimates `height_m`,
    /// `velocity_mps` and the reference `height_ref_m`, `velocity_ref_mps`.
    pub fn update(
        &mut self,
        height_m: f64,
        velocity_mps: f64,
        height_ref_m: f64,
        velocity_ref_mps: f64,
        dt_s: f64,
    ) -> Result<f64, ControlError> {
        let height_m = finite("height estimate", height_m)?;
        let velocity_mps = finite("velocity estimate", velocity_mps)?;
        let height_ref_m = finite("height reference", height_ref_m)?;
        let velocity_ref_mps = finite("velocity reference", velocity_ref_mps)?;
        let damping = self.kv * (velocity_ref_mps - velocity_mps);
        self.pi
            .update_with_term(height_ref_m - height_m, damping, dt_s)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn output_is_the_sum_of_the_three_terms() {
        let gains = HeightGains {
            kp: 2.0,
            ki: 0.5,
            kv: 1.5,
        };
        let mut controller = HeightController::new(gains, OutputLimits::UNLIMITED);
        // 0.5 m above the reference and sinking 0.1 m/s slower than it:
        // e = −0.5, I = −0.05, damping 1.5·(−0.2 − (−0.1)) = −0.15.
        let accel_mps2 = controller.update(2.5, -0.1, 2.0, -0.2, 0.1).unwrap();
        assert!(
            (accel_mps2 - (-1.0 - 0.025 - 0.15)).abs() < 1e-12,
            "{accel_mps2}"
        );
        assert!((controller.pi_mut().integral() - (-0.05)).abs() < 1e-15);
        // Below the reference, rising too slowly: command up.
        let mut controller = HeightController::new(gains, OutputLimits::UNLIMITED);
        let accel_mps2 = controller.update(1.0, 0.0, 1.5, 0.2, 0.1).unwrap();
        assert!(
            (accel_mps2 - (1.0 + 0.025 + 0.3)).abs() < 1e-12,
            "{accel_mps2}"
        );
    }

    #[test]
    fn the_output_is_limited_and_bad_estimates_refused() {
        let gains = HeightGains {
            kp: 10.0,
            ki: 0.0,
            kv: 0.0,
        };
        let mut controller = HeightController::new(gains, OutputLimits::symmetric(2.0));
        assert_eq!(controller.update(5.0, 0.0, 1.0, 0.0, 0.1).unwrap(), -2.0);
        for bad in [f64::NAN, f64::INFINITY] {
            assert!(controller.update(bad, 0.0, 1.0, 0.0, 0.1).is_err());
            assert!(controller.update(1.0, bad, 1.0, 0.0, 0.1).is_err());
            assert!(controller.update(1.0, 0.0, bad, 0.0, 0.1).is_err());
            assert!(controller.update(1.0, 0.0, 1.0, bad, 0.1).is_err());
        }
    }
}
