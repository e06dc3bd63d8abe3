//! When the samples happen: the sensor's clock, with timing jitter.
//!
//! Without jitter, sample `k` is taken at `t_k = k / sample_rate_hz`. With
//! `[timing] jitter_std_s = σ`, each sample after the first is taken at
//! `t_k = k / sample_rate_hz + e_k`, `e_k` Gaussian with standard deviation
//! σ (s), seeded, truncated to ±[`MAX_JITTER_FRACTION`] of the nominal
//! interval so that samples stay in order (the shortest interval is then
//! a fifth of the nominal one). `e_0 = 0`.
//!
//! This is the irregular frame and computation timing of a real vehicle
//! (a camera that drops to a lower rate now and then, a processor shared
//! with other tasks): the loop is told the true sample times (the frames'
//! own timestamps, as on board), the command found at `t_k` acts until
//! `t_(k+1)`, and the physics between two samples is integrated in the
//! scenario's number of sub-steps over the real interval.

use looming_core::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// Offsets are truncated to this share of the nominal sample interval.
pub const MAX_JITTER_FRACTION: f64 = 0.4;

/// The `[timing]` table.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimingConfig {
    /// Standard deviation of each sample's time offset from its nominal
    /// time (s, ≥ 0; 0: a perfectly regular clock).
    #[serde(default)]
    pub jitter_std_s: f64,
    /// Seed of the offsets.
    #[serde(default)]
    pub seed: u64,
}

/// The sample times of one run.
#[derive(Debug, Clone)]
pub struct SampleClock {
    sample_dt_s: f64,
    jitter_std_s: f64,
    rng: SplitMix64,
    /// Offset of the next sample (s).
    next_offset_s: f64,
}

impl SampleClock {
    /// The clock of a sensor at `sample_rate_hz` with `config`'s jitter.
    pub fn new(config: &TimingConfig, sample_rate_hz: f64) -> Self {
        Self {
            sample_dt_s: 1.0 / sample_rate_hz,
            jitter_std_s: config.jitter_std_s,
            rng: SplitMix64::new(config.seed),
            next_offset_s: 0.0,
        }
    }

    /// Whether the samples are evenly spaced.
    pub fn is_regular(&self) -> bool {
        self.jitter_std_s == 0.0
    }

    /// Time of sample `sample_index` (s), the samples being asked for in
    /// order, each once. Without jitter exactly `k · (1 / rate)`.
    pub fn sample_time_s(&mut self, sample_index: usize) -> f64 {
        let t_s = sample_index as f64 * self.sample_dt_s;
        if self.is_regular() {
            return t_s;
        }
        let offset_s = self.next_offset_s;
        let limit_s = MAX_JITTER_FRACTION * self.sample_dt_s;
        self.next_offset_s =
            (self.jitter_std_s * self.rng.next_gaussian()).clamp(-limit_s, limit_s);
        t_s + offset_s
    }

    /// Interval from sample `sample_index` (at `t_s`, just asked for) to
    /// the next one (s). Without jitter exactly `1 / rate`.
    pub fn interval_s(&self, sample_index: usize, t_s: f64) -> f64 {
        if self.is_regular() {
            return self.sample_dt_s;
        }
        (sample_index + 1) as f64 * self.sample_dt_s + self.next_offset_s - t_s
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn regular_clock_is_exact() {
        let mut clock = SampleClock::new(&TimingConfig::default(), 30.0);
        for k in 0..100 {
            let t_s = clock.sample_time_s(k);
            assert_eq!(t_s, k as f64 * (1.0 / 30.0));
            assert_eq!(clock.interval_s(k, t_s), 1.0 / 30.0);
        }
    }

    #[test]
    fn jittered_samples_stay_ordered_with_the_configured_spread() {
        let config = TimingConfig {
            jitter_std_s: 0.004,
            seed: 3,
        };
        let mut clock = SampleClock::new(&config, 30.0);
        let n = 20_000;
        let mut sum_sq = 0.0;
        let mut previous_s = -1.0;
        for k in 0..n {
            let t_s = clock.sample_time_s(k);
            assert!(t_s > previous_s);
            let interval_s = clock.interval_s(k, t_s);
            assert!(interval_s >= (1.0 - 2.0 * MAX_JITTER_FRACTION) / 30.0 - 1e-12);
            let offset_s = t_s - k as f64 / 30.0;
            sum_sq += offset_s * offset_s;
            previous_s = t_s;
            if k == 0 {
                assert_eq!(t_s, 0.0);
            }
        }
        let std_s = (sum_sq / n as f64).sqrt();
        assert!((std_s - 0.004).abs() < 0.0003, "offset std {std_s}");
    }
}
