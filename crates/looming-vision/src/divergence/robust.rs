//! Robust Eq. 14: median or trimmed mean of the pair ratios.
//!
//! Same ratio as [`super::pairs`], `r_i = (d_prev,i − d_curr,i) / d_prev,i`,
//! and `D = stat(r) / dt` (1/s, negative when approaching), but only over
//! pairs at least `min_baseline_px` apart in the previous frame (short
//! baselines amplify position noise) and with a statistic that ignores a
//! minority of bad tracks. With more than `max_pairs` pairs, `max_pairs`
//! random pairs are drawn with a seeded [`SeededRng`].

use alloc::vec::Vec;

use crate::rng::SeededRng;

use super::all_pairs::AllPairs;
use super::pairs::validate_baseline;
use super::{
    DivergenceEstimate, PairSampling, RatioForm, for_each_pair, pair_sample, pair_square_ratio,
};
use crate::error::require;
use crate::{Track, VisionError};

/// Which robust statistic of the ratios.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum RobustStatistic {
    /// The median.
    Median,
    /// The mean after dropping `trim_fraction` of the ratios at each end
    /// (`0.25` is the interquartile mean; `0..=0.49`).
    TrimmedMean {
        /// Fraction dropped at each end.
        trim_fraction: f64,
    },
}

/// Settings of [`RobustPairs`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RobustConfig {
    /// The statistic.
    pub statistic: RobustStatistic,
    /// Pairs closer than this in the previous frame are skipped (pixels).
    pub min_baseline_px: f64,
    /// At most this many pairs (random beyond; at least 1).
    pub max_pairs: usize,
    /// Seed of the random pair generator.
    pub seed: u64,
    /// The pair ratio: the paper's Eq. 14 or the exact log ratio (see
    /// [`RatioForm`]).
    pub form: RatioForm,
}

impl RobustConfig {
    /// Checks the settings: a finite non-negative baseline, at least one
    /// pair, a trim fraction in `0..=0.49`.
    pub fn validate(&self) -> Result<(), VisionError> {
        validate_baseline("RobustConfig.min_baseline_px", self.min_baseline_px)?;
        require(
            self.max_pairs >= 1,
            "RobustConfig.max_pairs",
            self.max_pairs as f64,
            "at least 1",
        )?;
        if let RobustStatistic::TrimmedMean { trim_fraction } = self.statistic {
            require(
                (0.0..=0.49).contains(&trim_fraction),
                "RobustConfig.statistic.trim_fraction",
                trim_fraction,
                "0..=0.49",
            )?;
        }
        Ok(())
    }
}

impl Default for RobustConfig {
    /// Median over at most 2,000 pairs at least 20 px apart.
    fn default() -> Self {
        Self {
            statistic: RobustStatistic::Median,
            min_baseline_px: 20.0,
            max_pairs: 2000,
            seed: 0x5EED,
            form: RatioForm::Eq14,
        }
    }
}

/// Median / trimmed-mean pair estimator.
///
/// # Examples
///
/// ```
/// use looming_vision::divergence::{RobustConfig, RobustPairs};
/// use looming_vision::{Track, TrackStatus};
///
/// let track = |from: [f32; 2], to: [f32; 2]| Track { from, to, status: TrackStatus::Converged, residual: 0.0 };
/// // Three points expanding 1 % about the origin, and one bad track.
/// let tracks = [
///     track([0.0, 0.0], [0.0, 0.0]),
///     track([100.0, 0.0], [101.0, 0.0]),
///     track([0.0, 100.0], [0.0, 101.0]),
///     track([100.0, 100.0], [90.0, 130.0]),
/// ];
/// let mut estimator = RobustPairs::new(RobustConfig::default())?;
/// let d = estimator.estimate(&tracks, 0.1).map(|e| e.divergence_per_s);
/// assert!(d.is_some_and(|d| (d + 0.1).abs() < 0.02));
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone)]
pub struct RobustPairs {
    config: RobustConfig,
    rng: SeededRng,
    values: Vec<f64>,
    all_pairs: AllPairs,
}

impl RobustPairs {
    /// An estimator with `config`, or [`VisionError::InvalidConfig`] (see
    /// [`RobustConfig::validate`]).
    pub fn new(config: RobustConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(Self {
            config,
            rng: SeededRng::new(config.seed),
            values: Vec::new(),
            all_pairs: AllPairs::default(),
        })
    }

    /// Restarts the generator from the seed.
    pub fn reset(&mut self) {
        self.rng = SeededRng::new(self.config.seed);
    }

    /// `D` from `tracks` (all used; filter untracked ones first) over
    /// `dt_s` seconds. `None` without a usable pair or with a bad `dt_s`.
    pub fn estimate(&mut self, tracks: &[Track], dt_s: f64) -> Option<DivergenceEstimate> {
        if !(dt_s.is_finite() && dt_s > 0.0) || tracks.len() < 2 {
            return None;
        }
        let baseline = self.config.min_baseline_px;
        let max_pairs = self.config.max_pairs;
        let n = tracks.len();
        let all_pairs = n.saturating_mul(n - 1) / 2;
        self.values.clear();
        let sampling = if all_pairs <= max_pairs {
            PairSampling::All
        } else {
            PairSampling::Random { pairs: max_pairs }
        };
        let values = &mut self.values;
        let form = self.config.form;
        let (statistic, count) = match self.config.statistic {
            // The median of the ratios is the ratio of the median squared
            // ratio (a decreasing map): no square root per pair.
            RobustStatistic::Median => {
                let square_ratios = if sampling == PairSampling::All {
                    // The same ratios, two pairs at a time.
                    self.all_pairs.square_ratios(tracks, baseline)
                } else {
                    values.reserve(all_pairs.min(max_pairs));
                    let square_ratio = |a: &Track, b: &Track| pair_square_ratio(a, b, baseline);
                    for_each_pair(tracks, sampling, &mut self.rng, square_ratio, |q| {
                        values.push(q);
                    });
                    &mut values[..]
                };
                let count = square_ratios.len();
                (
                    median_of_monotone(square_ratios, |q| form.from_square_ratio(q))?,
                    count,
                )
            }
            RobustStatistic::TrimmedMean { trim_fraction } => {
                values.reserve(all_pairs.min(max_pairs));
                let ratio = |a: &Track, b: &Track| pair_sample(a, b, baseline, form);
                for_each_pair(tracks, sampling, &mut self.rng, ratio, |r| values.push(r));
                (trimmed_mean(values, trim_fraction)?, values.len())
            }
        };
        Some(DivergenceEstimate {
            divergence_per_s: statistic / dt_s,
            samples: count,
            flow: None,
        })
    }
}

/// Median of `values` (reordered in place; mean of the middle two for an
/// even count). `None` when empty.
pub fn median(values: &mut [f64]) -> Option<f64> {
    median_of_monotone(values, |value| value)
}

/// Median of `transform(v)` over `values`, for a monotone `transform`
/// (increasing or decreasing): the middle value, or the middle two, of
/// `values` transformed (and averaged), so `transform` runs at most twice.
/// Reorders `values` in place; `None` when empty.
pub fn median_of_monotone(values: &mut [f64], transform: impl Fn(f64) -> f64) -> Option<f64> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let (left, &mut upper, _) = values.select_nth_unstable_by(n / 2, f64::total_cmp);
    if n % 2 == 1 {
        return Some(transform(upper));
    }
    let lower = left.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(0.5 * (transform(lower) + transform(upper)))
}

/// Mean after dropping `trim_fraction` (clamped to `[0, 0.49]`) of the
/// values at each end (sorts in place). `None` when empty.
pub fn trimmed_mean(values: &mut [f64], trim_fraction: f64) -> Option<f64> {
    let n = values.len();
    if n == 0 {
        return None;
    }
    let fraction = if trim_fraction.is_finite() {
        trim_fraction.clamp(0.0, 0.49)
    } else {
        0.0
    };
    values.sort_unstable_by(f64::total_cmp);
    let drop = (fraction * n as f64) as usize;
    let kept = values.get(drop..n - drop)?;
    Some(kept.iter().sum::<f64>() / kept.len() as f64)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::divergence::test_tracks::scaled_tracks;
    use crate::divergence::{PairsConfig, PairsMean, pair_ratio};

    const DT: f64 = 1.0 / 30.0;

    /// The median through the squared ratios is the median of the ratios
    /// themselves (to rounding), with the same pairs counted, on noisy
    /// tracks with outliers and on few tracks (odd and even pair counts).
    #[test]
    fn median_of_square_ratios_is_the_median_of_ratios() {
        // A baseline of 0 asks nothing more than d_prev > 0 (a negative
        // one is refused by the config; the pair function treats it as 0).
        let cases = [
            (1, 50, 20.0),
            (2, 7, 20.0),
            (3, 4, 20.0),
            (4, 13, 0.0),
            (5, 30, 0.0),
        ];
        let tracks = scaled_tracks(5, 30, 1.01, [0.5, -2.0], 0.3, 6);
        for (a, b) in tracks.iter().zip(&tracks[1..]) {
            assert_eq!(pair_square_ratio(a, b, -5.0), pair_square_ratio(a, b, 0.0));
        }
        for (seed, count, min_baseline_px) in cases {
            let tracks = scaled_tracks(seed, count, 1.01, [0.5, -2.0], 0.3, count / 5);
            let mut ratios = Vec::new();
            for (i, a) in tracks.iter().enumerate() {
                for b in &tracks[i + 1..] {
                    ratios.extend(pair_ratio(a, b, min_baseline_px));
                }
            }
            let expected = median(&mut ratios).unwrap() / DT;
            let config = RobustConfig {
                min_baseline_px,
                ..RobustConfig::default()
            };
            let e = RobustPairs::new(config)
                .unwrap()
                .estimate(&tracks, DT)
                .unwrap();
            assert_eq!(e.samples, ratios.len(), "seed {seed}");
            assert!(
                (e.divergence_per_s - expected).abs() <= 1e-12 * expected.abs(),
                "seed {seed}: {} vs {expected}",
                e.divergence_per_s
            );
        }
    }

    #[test]
    fn median_of_a_decreasing_map_is_the_map_of_the_median() {
        let mut odd = [3.0, -1.0, 7.0, 2.0, 5.0];
        assert_eq!(median_of_monotone(&mut odd, |v| -2.0 * v), Some(-6.0));
        let mut even = [4.0, 1.0, 9.0, 16.0];
        assert_eq!(median_of_monotone(&mut even, |v: f64| 10.0 - v), Some(3.5));
        assert_eq!(median_of_monotone(&mut [], |v| v), None);
    }

    #[test]
    fn exact_on_noise_free_scaling() {
        let tracks = scaled_tracks(1, 50, 1.015, [1.0, 3.0], 0.0, 0);
        for statistic in [
            RobustStatistic::Median,
            RobustStatistic::TrimmedMean {
                trim_fraction: 0.25,
            },
        ] {
            let mut estimator = RobustPairs::new(RobustConfig {
                statistic,
                ..RobustConfig::default()
            })
            .unwrap();
            let e = estimator.estimate(&tracks, DT).unwrap();
            assert!((e.divergence_per_s - (1.0 - 1.015) / DT).abs() < 1e-4);
            assert!(e.samples > 500 && e.samples < 50 * 49 / 2);
        }
    }

    /// Two tracks are one pair: enough for an estimate; one is not.
    #[test]
    fn one_pair_is_enough() {
        let tracks = scaled_tracks(4, 2, 1.015, [0.0, 0.0], 0.0, 0);
        let mut estimator = RobustPairs::new(RobustConfig {
            min_baseline_px: 0.0,
            ..RobustConfig::default()
        })
        .unwrap();
        let e = estimator.estimate(&tracks, DT).unwrap();
        assert_eq!(e.samples, 1);
        assert!((e.divergence_per_s - (1.0 - 1.015) / DT).abs() < 1e-4);
        assert!(estimator.estimate(&tracks[..1], DT).is_none());
    }

    #[test]
    fn survives_outliers_that_ruin_the_plain_mean() {
        let truth = (1.0 - 1.01) / DT;
        let tracks = scaled_tracks(2, 50, 1.01, [0.0, 0.0], 0.03, 5);
        let robust = RobustPairs::new(RobustConfig::default())
            .unwrap()
            .estimate(&tracks, DT)
            .unwrap()
            .divergence_per_s;
        let plain = PairsMean::new(PairsConfig::default())
            .unwrap()
            .estimate(&tracks, DT)
            .unwrap()
            .divergence_per_s;
        assert!(
            (robust - truth).abs() < 0.03,
            "robust {robust}, truth {truth}"
        );
        assert!((plain - truth).abs() > (robust - truth).abs());
    }

    #[test]
    fn statistics() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), Some(2.5));
        assert_eq!(median(&mut []), None);
        assert_eq!(
            trimmed_mean(&mut [100.0, 1.0, 2.0, 3.0, -50.0], 0.2),
            Some(2.0)
        );
        assert_eq!(trimmed_mean(&mut [1.0, 3.0], f64::NAN), Some(2.0));
    }

    #[test]
    fn samples_at_most_max_pairs() {
        let tracks = scaled_tracks(3, 100, 1.01, [0.0, 0.0], 0.0, 0);
        let config = RobustConfig {
            max_pairs: 300,
            min_baseline_px: 0.0,
            ..RobustConfig::default()
        };
        let e = RobustPairs::new(config)
            .unwrap()
            .estimate(&tracks, DT)
            .unwrap();
        assert_eq!(e.samples, 300);
        assert!((e.divergence_per_s - (1.0 - 1.01) / DT).abs() < 1e-4);
    }
}
