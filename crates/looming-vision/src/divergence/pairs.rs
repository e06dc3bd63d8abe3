//! The paper's Eq. 14: mean over corner pairs of the relative change of
//! their image distance, divided by the frame interval.
//!
//! `D = (1/N) Σ (d_prev,i − d_curr,i) / d_prev,i / dt` (1/s). Approaching
//! the surface makes distances grow (`d_curr > d_prev`), so `D < 0`,
//! matching `D = Vz / Z`. Pairs are either all `n (n − 1) / 2` pairs of
//! tracked points, or a fixed number drawn with a seeded [`SeededRng`]
//! (Paparazzi draws 100). A plain mean: one bad track moves it, and short
//! baselines amplify position noise (`σ_ratio ≈ √2 σ_px / d_prev`).

use crate::rng::SeededRng;

use super::{DivergenceEstimate, RatioForm, for_each_pair, pair_sample};
use crate::error::require;
use crate::{Track, VisionError};

/// How pairs are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum PairSampling {
    /// Every pair of tracked points.
    All,
    /// `pairs` random pairs of distinct points (with replacement).
    Random {
        /// Number of pairs drawn.
        pairs: usize,
    },
}

/// Settings of [`PairsMean`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PairsConfig {
    /// Pair selection.
    pub sampling: PairSampling,
    /// Pairs closer than this in the previous frame are skipped (pixels).
    pub min_baseline_px: f64,
    /// Seed of the random pair generator.
    pub seed: u64,
    /// The pair ratio: the paper's Eq. 14 (default) or the exact log ratio.
    pub form: RatioForm,
}

/// Checks a minimum baseline: finite and non-negative (pixels).
pub(crate) fn validate_baseline(
    parameter: &'static str,
    baseline_px: f64,
) -> Result<(), VisionError> {
    require(
        baseline_px.is_finite() && baseline_px >= 0.0,
        parameter,
        baseline_px,
        "finite, ≥ 0",
    )
}

impl PairsConfig {
    /// Checks the settings: a finite non-negative baseline and, for random
    /// sampling, at least one pair.
    pub fn validate(&self) -> Result<(), VisionError> {
        validate_baseline("PairsConfig.min_baseline_px", self.min_baseline_px)?;
        if let PairSampling::Random { pairs } = self.sampling {
            require(
                pairs >= 1,
                "PairsConfig.sampling.pairs",
                pairs as f64,
                "at least 1",
            )?;
        }
        Ok(())
    }
}

impl Default for PairsConfig {
    /// All pairs, no baseline limit beyond distinct points (the paper).
    fn default() -> Self {
        Self {
            sampling: PairSampling::All,
            min_baseline_px: 0.0,
            seed: 0x5EED,
            form: RatioForm::Eq14,
        }
    }
}

/// Eq. 14 estimator.
///
/// # Examples
///
/// ```
/// use looming_vision::divergence::{PairsConfig, PairsMean};
/// use looming_vision::{Track, TrackStatus};
///
/// let track = |from: [f32; 2], to: [f32; 2]| Track { from, to, status: TrackStatus::Converged, residual: 0.0 };
/// // Distance 10 px grows to 10.1 px in 0.1 s: D = −0.01 / 0.1 = −0.1 /s.
/// let tracks = [track([0.0, 0.0], [0.0, 0.0]), track([10.0, 0.0], [10.1, 0.0])];
/// let d = PairsMean::new(PairsConfig::default())?.estimate(&tracks, 0.1);
/// assert!(d.is_some_and(|e| (e.divergence_per_s + 0.1).abs() < 1e-5));
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone)]
pub struct PairsMean {
    config: PairsConfig,
    rng: SeededRng,
}

impl PairsMean {
    /// An estimator with `config`, or [`VisionError::InvalidConfig`] (see
    /// [`PairsConfig::validate`]).
    pub fn new(config: PairsConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(Self {
            config,
            rng: SeededRng::new(config.seed),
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
        let (mut sum, mut count) = (0.0f64, 0usize);
        let form = self.config.form;
        let ratio = |a: &Track, b: &Track| pair_sample(a, b, baseline, form);
        for_each_pair(tracks, self.config.sampling, &mut self.rng, ratio, |r| {
            sum += r;
            count += 1;
        });
        (count > 0).then(|| DivergenceEstimate {
            divergence_per_s: sum / count as f64 / dt_s,
            samples: count,
            flow: None,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::divergence::test_tracks::scaled_tracks;

    const DT: f64 = 1.0 / 30.0;

    #[test]
    fn exact_on_noise_free_scaling_with_the_paper_sign() {
        // Approaching: Z_prev / Z_curr = 1.01 → distances grow → D < 0.
        let tracks = scaled_tracks(1, 40, 1.01, [2.0, -1.0], 0.0, 0);
        let mut estimator = PairsMean::new(PairsConfig::default()).unwrap();
        let e = estimator.estimate(&tracks, DT).unwrap();
        assert_eq!(e.samples, 40 * 39 / 2);
        let expected = (1.0 - 1.01) / DT; // −0.3 /s
        assert!((e.divergence_per_s - expected).abs() < 1e-4, "{e:?}");
        // Receding: contraction → D > 0.
        let tracks = scaled_tracks(2, 40, 0.99, [0.0, 0.0], 0.0, 0);
        let e = estimator.estimate(&tracks, DT).unwrap();
        assert!(e.divergence_per_s > 0.29 && e.divergence_per_s < 0.31);
    }

    #[test]
    fn random_pairs_are_seeded_and_unbiased() {
        let tracks = scaled_tracks(3, 40, 1.02, [0.0, 0.0], 0.05, 0);
        let config = PairsConfig {
            sampling: PairSampling::Random { pairs: 100 },
            min_baseline_px: 20.0,
            ..PairsConfig::default()
        };
        let mut a = PairsMean::new(config).unwrap();
        let mut b = PairsMean::new(config).unwrap();
        let ea = a.estimate(&tracks, DT).unwrap();
        assert_eq!(Some(ea), b.estimate(&tracks, DT));
        assert!(ea.samples > 50 && ea.samples <= 100); // short pairs skipped
        // 100 pairs with 0.05 px noise: a few hundredths of 1/s.
        let expected = (1.0 - 1.02) / DT;
        assert!((ea.divergence_per_s - expected).abs() < 0.1, "{ea:?}");
    }

    #[test]
    fn uses_the_real_dt_and_rejects_bad_input() {
        let tracks = scaled_tracks(4, 10, 1.01, [0.0, 0.0], 0.0, 0);
        let mut estimator = PairsMean::new(PairsConfig::default()).unwrap();
        let slow = estimator.estimate(&tracks, 0.1).unwrap().divergence_per_s;
        let fast = estimator.estimate(&tracks, 0.05).unwrap().divergence_per_s;
        assert!((fast - 2.0 * slow).abs() < 1e-9);
        assert!(estimator.estimate(&tracks, 0.0).is_none());
        assert!(estimator.estimate(&tracks, f64::NAN).is_none());
        assert!(estimator.estimate(&tracks[..1], 0.1).is_none());
        // Coincident points give no usable pair.
        let same = [tracks[0], tracks[0]];
        assert!(estimator.estimate(&same, 0.1).is_none());
    }
}
