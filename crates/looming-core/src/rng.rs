//! A small seeded pseudo-random generator (SplitMix64), `no_std`.
//!
//! Used wherever looming needs reproducible randomness without the heap:
//! random corner-pair sampling in the vision chain and seeded noise in the
//! simulator. Not cryptographic. The same seed always gives the same
//! sequence on every platform.

/// SplitMix64 generator (Steele, Lea & Flood, 2014).
///
/// # Examples
///
/// ```
/// use looming_core::rng::SplitMix64;
///
/// let mut a = SplitMix64::new(7);
/// let mut b = SplitMix64::new(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let u = a.next_f64();
/// assert!((0.0..1.0).contains(&u));
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` with 53 bits of precision.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform integer in `0..bound` (`bound > 0`; returns 0 for `bound == 0`).
    /// Uses Lemire's multiply-shift, whose bias is below 2⁻³² for any
    /// `bound` that fits in 32 bits.
    pub fn next_below(&mut self, bound: u32) -> u32 {
        let random = self.next_u64() >> 32;
        ((random * u64::from(bound)) >> 32) as u32
    }

    /// Standard normal sample (mean 0, variance 1) by the Box–Muller
    /// transform.
    pub fn next_gaussian(&mut self) -> f64 {
        // 1 − u is in (0, 1], so the logarithm is finite.
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(core::f64::consts::TAU * u2)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference SplitMix64 (Vigna's `splitmix64.c`): seed 0 gives
    /// 0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F; seed
    /// 1234567 the vector quoted with that code.
    #[test]
    fn matches_the_reference_sequence() {
        let mut rng = SplitMix64::new(0);
        assert_eq!(rng.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(rng.next_u64(), 0x6E78_9E6A_A1B9_65F4);
        assert_eq!(rng.next_u64(), 0x06C4_5D18_8009_454F);
        let mut rng = SplitMix64::new(1_234_567);
        let expected: [u64; 5] = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for value in expected {
            assert_eq!(rng.next_u64(), value);
        }
    }

    /// The derived draws from seed 0's first outputs, computed by hand
    /// from the formulas: `(x >> 11)·2⁻⁵³`, `((x >> 32)·bound) >> 32`, and
    /// Box–Muller on the first two uniforms.
    #[test]
    fn derived_draws_match_their_formulas() {
        assert_eq!(SplitMix64::new(0).next_f64(), 0.883_310_808_213_642_6);
        let mut rng = SplitMix64::new(0);
        assert_eq!(rng.next_below(1000), 883);
        assert_eq!(rng.next_below(7), 3);
        assert_eq!(SplitMix64::new(0).next_below(0), 0);
        let gaussian = SplitMix64::new(0).next_gaussian();
        assert!(
            (gaussian - (-1.883_908_333_352_440_5)).abs() < 1e-14,
            "{gaussian}"
        );
    }

    #[test]
    fn gaussian_has_unit_moments() {
        let mut rng = SplitMix64::new(42);
        let n = 200_000;
        let (mut sum, mut sum_sq) = (0.0, 0.0);
        for _ in 0..n {
            let x = rng.next_gaussian();
            sum += x;
            sum_sq += x * x;
        }
        let mean = sum / n as f64;
        let variance = sum_sq / n as f64 - mean * mean;
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((variance - 1.0).abs() < 0.01, "variance {variance}");
    }

    #[test]
    fn below_stays_in_range() {
        let mut rng = SplitMix64::new(1);
        for bound in [1u32, 2, 7, 1000] {
            for _ in 0..1000 {
                assert!(rng.next_below(bound) < bound);
            }
        }
        assert_eq!(rng.next_below(0), 0);
    }
}
