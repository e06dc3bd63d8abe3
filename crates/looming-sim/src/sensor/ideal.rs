//! The ideal divergence sensor of the paper's Section 4: `D = Vz/Z + v`,
//! `v` white Gaussian noise of standard deviation σ (1/s), seeded.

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
/// ```
#[derive(Debug, Clone)]
pub struct IdealSensor {
    noise_std_per_s: f64,
    rng: SplitMix64,
}

impl IdealSensor {
    /// A sensor with noise std `noise_std_per_s` (1/s) and `seed`.
    pub fn new(noise_std_per_s: f64, seed: u64) -> Self {
        Self {
            noise_std_per_s,
            rng: SplitMix64::new(seed),
        }
    }

    /// The measurement of the true divergence `divergence_per_s` (1/s).
    pub fn measure(&mut self, divergence_per_s: f64) -> f64 {
        divergence_per_s + self.noise_std_per_s * self.rng.next_gaussian()
    }
}
