//! The vision chain's own seeded generator: SplitMix64 (Steele, Lea &
//! Flood, 2014), `no_std`, no heap.
//!
//! It draws the random corner pairs of the divergence estimators and the
//! RANSAC samples of the flow fit, so that the same seed gives the same
//! pairs, hence bit-identical estimates, on every platform. Not
//! cryptographic. The sequence for a seed is fixed: golden values in the
//! tests depend on it.

/// SplitMix64 pseudo-random generator.
///
/// # Examples
///
/// ```
/// use looming_vision::rng::SeededRng;
///
/// let mut a = SeededRng::new(7);
/// let mut b = SeededRng::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// assert!(a.next_below(10) < 10);
/// assert!((0.0..1.0).contains(&a.next_f64()));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SeededRng {
    state: u64,
}

/// The golden-ratio increment of SplitMix64's Weyl sequence.
const INCREMENT: u64 = 0x9E37_79B9_7F4A_7C15;

impl SeededRng {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits: the Weyl state, mixed by two
    /// xor-shift-multiply rounds.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(INCREMENT);
        let mixed = (self.state ^ (self.state >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        let mixed = (mixed ^ (mixed >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        mixed ^ (mixed >> 31)
    }

    /// Uniform integer in `0..bound` by Lemire's multiply-shift on the top
    /// 32 bits (bias below 2⁻³²); 0 when `bound` is 0.
    pub fn next_below(&mut self, bound: u32) -> u32 {
        let high_bits = self.next_u64() >> 32;
        ((high_bits * u64::from(bound)) >> 32) as u32
    }

    /// Uniform in `[0, 1)` with 53 bits of precision.
    pub fn next_f64(&mut self) -> f64 {
        const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
        (self.next_u64() >> 11) as f64 * SCALE
    }

    /// Standard normal sample (Box–Muller, one of the pair), for the
    /// synthetic noise of tests and benchmarks.
    pub fn next_gaussian(&mut self) -> f64 {
        // 1 − u lies in (0, 1]: a finite logarithm.
        let radius = libm::sqrt(-2.0 * libm::log(1.0 - self.next_f64()));
        radius * libm::cos(core::f64::consts::TAU * self.next_f64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first outputs for seed 0, from the reference C implementation
    /// (splitmix64.c by Vigna): the sequence the goldens rely on.
    #[test]
    fn matches_the_reference_sequence() {
        let mut rng = SeededRng::new(0);
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(rng.next_u64(), 0x06C4_5D18_8009_454F);
    }

    #[test]
    fn below_stays_in_range() {
        let mut rng = SeededRng::new(1);
        for bound in [1u32, 2, 7, 1000] {
            for _ in 0..1000 {
                assert!(rng.next_below(bound) < bound);
            }
        }
        assert_eq!(rng.next_below(0), 0);
    }

    #[test]
    fn gaussian_has_unit_moments() {
        let mut rng = SeededRng::new(42);
        let count = 100_000;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for _ in 0..count {
            let x = rng.next_gaussian();
            sum += x;
            sum_sq += x * x;
        }
        let mean = sum / f64::from(count);
        let variance = sum_sq / f64::from(count) - mean * mean;
        assert!(mean.abs() < 0.015, "mean {mean}");
        assert!((variance - 1.0).abs() < 0.015, "variance {variance}");
    }
}
