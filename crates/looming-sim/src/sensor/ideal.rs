//! The ideal divergence sensor of the paper's Section 4: `D = Vz/Z + v`,
//! `v` white Gaussian noise of standard deviation σ (1/s), seeded; and
//! optionally a proportional part, `D = Vz/Z + v + σ_p·|Vz/Z|·w` (`w`
//! standard normal, σ_p dimensionless), the noise model of gym-quad: the
//! error of a flow estimate grows with the flow.

use looming_core::rng::SplitMix64;

/// `D = Vz/Z` plus seeded white noise.
///
/// # Examples
///
/// ```
/// use looming_sim::sensor::IdealSensor;
///
/// let mut exact = IdealSensor::new(0.0, 1);
/// assert_eq!(exact.measure(-0.3), -0.3);
///
/// // 10 % proportional noise: the spread grows with |D|.
/// let mut proportional = IdealSensor::new(0.0, 1).with_proportional(0.1);
/// let error = proportional.measure(-2.0) + 2.0;
/// assert!(error.abs() < 1.0);
/// ```
#[derive(Debug, Clone)]
pub struct IdealSensor {
    noise_std_per_s: f64,
    noise_proportional: f64,
    rng: SplitMix64,
}

impl IdealSensor {
    /// A sensor with noise std `noise_std_per_s` (1/s) and `seed`.
    pub fn new(noise_std_per_s: f64, seed: u64) -> Self {
        Self {
            noise_std_per_s,
            noise_proportional: 0.0,
            rng: SplitMix64::new(seed),
        }
    }

    /// The same sensor with proportional noise of standard deviation
    /// `noise_proportional`·|D| (dimensionless, ≥ 0).
    pub fn with_proportional(self, noise_proportional: f64) -> Self {
        Self {
            noise_proportional,
            ..self
        }
    }

    /// The measurement of the true divergence `divergence_per_s` (1/s).
    pub fn measure(&mut self, divergence_per_s: f64) -> f64 {
        let measured = divergence_per_s + self.noise_std_per_s * self.rng.next_gaussian();
        if self.noise_proportional == 0.0 {
            return measured;
        }
        measured + self.noise_proportional * divergence_per_s.abs() * self.rng.next_gaussian()
    }
}
