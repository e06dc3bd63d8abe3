//! Flow divergence `D` (1/s) from point tracks between two frames.
//!
//! **Sign and units.** `D = Vz / Z` in 1/s, negative when the camera
//! approaches the surface (image distances grow), as in the paper. Every
//! estimator divides by the real frame interval `dt_s`; none has a scale
//! factor.
//!
//! **What is estimated.** For a camera translating along its optical axis
//! over a fronto-parallel plane, image points (relative to the principal
//! point) scale by `s = Z_prev / Z_curr` between frames. All three
//! estimators return `(1 − s) / dt`, which for a constant `Vz` over the
//! interval equals `Vz / Z_curr`: the divergence at the time of the later
//! frame.
//!
//! Estimators, one per file:
//! - [`pairs`]: the paper's Eq. 14, the mean over corner pairs of
//!   `(d_prev − d_curr) / d_prev / dt` (all pairs or seeded random pairs);
//! - [`robust`]: median or trimmed mean of the same ratios over pairs with a
//!   minimum baseline;
//! - [`flow_fit`]: RANSAC least-squares fit of an affine flow field, which
//!   also gives the ventral flow, the focus of expansion and a fit error.
//!
//! [`DivergenceEstimator`] dispatches on a [`DivergenceMethod`] and keeps
//! the scratch buffers and random generator between frames.
//!
//! **Default: the median ([`robust`]).** On the seven rendered approach
//! sequences of `tests/accuracy.rs` (descent and climb, drift, 2°/frame
//! yaw, pixel noise at low contrast, a moving object; 30 and 60 fps) it has
//! the lowest typical error: median over sequences of the RMS error
//! 0.0016 /s, against 0.0017–0.0028 /s for the six alternatives, and it is
//! within 15 % of the best estimator on every sequence. The plain Eq. 14
//! mean is as good on clean frames but more than doubles the error when a
//! moving object brings coherent outliers (RMS 0.130 against 0.057 /s). The
//! flow fit is as accurate only when its inlier threshold matches the
//! tracking noise (0.15 px is best on clean frames, 0.6 px on noisy ones);
//! use it when the ventral flow or the focus of expansion is wanted. The
//! full table is in `docs/benchmarks.md`.

mod all_pairs;
pub mod flow_fit;
pub mod form;
pub mod pairs;
pub mod robust;

use alloc::vec::Vec;

use crate::rng::SeededRng;

use crate::{Track, VisionError};
pub use flow_fit::{FlowField, FlowFit, FlowFitConfig};
pub use form::RatioForm;
pub use pairs::{PairSampling, PairsConfig, PairsMean};
pub use robust::{RobustConfig, RobustPairs, RobustStatistic};

/// Which estimator turns tracks into a divergence.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "method", rename_all = "snake_case"))]
pub enum DivergenceMethod {
    /// The paper's Eq. 14: plain mean over pairs.
    PairsMean(PairsConfig),
    /// Median or trimmed mean over pairs with a minimum baseline.
    Robust(RobustConfig),
    /// RANSAC affine flow-field fit.
    FlowFit(FlowFitConfig),
}

impl DivergenceMethod {
    /// Checks the chosen estimator's settings.
    pub fn validate(&self) -> Result<(), VisionError> {
        match self {
            Self::PairsMean(config) => config.validate(),
            Self::Robust(config) => config.validate(),
            Self::FlowFit(config) => config.validate(),
        }
    }
}

impl Default for DivergenceMethod {
    /// The median of the pair ratios over pairs at least 20 px apart
    /// ([`RobustConfig::default`]): the most accurate on most of the
    /// rendered sequences of `tests/accuracy.rs`.
    fn default() -> Self {
        Self::Robust(RobustConfig::default())
    }
}

/// A divergence measurement from one frame pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DivergenceEstimate {
    /// `D` (1/s), negative when approaching.
    pub divergence_per_s: f64,
    /// Pairs (pair methods) or inlier points (flow fit) used.
    pub samples: usize,
    /// The fitted flow field, for [`DivergenceMethod::FlowFit`].
    pub flow: Option<FlowField>,
}

/// Runs the configured estimator, reusing its buffers from frame to frame.
///
/// # Examples
///
/// ```
/// use looming_vision::{DivergenceEstimator, DivergenceMethod, Track, TrackStatus};
///
/// // A 3 × 3 grid expanding by 1 % about (50, 50) in 1/30 s: D = −0.3 /s.
/// let tracks: Vec<Track> = (0..9)
///     .map(|i| [30.0 + 20.0 * (i % 3) as f32, 30.0 + 20.0 * (i / 3) as f32])
///     .map(|p| Track {
///         from: p,
///         to: [50.0 + 1.01 * (p[0] - 50.0), 50.0 + 1.01 * (p[1] - 50.0)],
///         status: TrackStatus::Converged,
///         residual: 0.0,
///     })
///     .collect();
/// let mut estimator = DivergenceEstimator::new(DivergenceMethod::default())?;
/// let estimate = estimator.estimate(&tracks, [50.0, 50.0], 1.0 / 30.0);
/// let d = estimate.map(|e| e.divergence_per_s);
/// assert!(d.is_some_and(|d| (d + 0.3).abs() < 1e-4));
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone)]
pub struct DivergenceEstimator {
    method: DivergenceMethod,
    tracked: Vec<Track>,
    pairs: PairsMean,
    robust: RobustPairs,
    flow_fit: FlowFit,
}

impl DivergenceEstimator {
    /// An estimator running `method`, or [`VisionError::InvalidConfig`]
    /// when its settings are out of range.
    pub fn new(method: DivergenceMethod) -> Result<Self, VisionError> {
        let (mut pairs, mut robust, mut flow_fit) = (
            PairsConfig::default(),
            RobustConfig::default(),
            FlowFitConfig::default(),
        );
        match method {
            DivergenceMethod::PairsMean(config) => pairs = config,
            DivergenceMethod::Robust(config) => robust = config,
            DivergenceMethod::FlowFit(config) => flow_fit = config,
        }
        Ok(Self {
            method,
            tracked: Vec::new(),
            pairs: PairsMean::new(pairs)?,
            robust: RobustPairs::new(robust)?,
            flow_fit: FlowFit::new(flow_fit)?,
        })
    }

    /// The method in use.
    pub fn method(&self) -> &DivergenceMethod {
        &self.method
    }

    /// Estimates `D` from the tracked entries of `tracks` (others are
    /// ignored) over `dt_s` seconds; `image_centre_px` is the principal
    /// point (used by the flow fit). `None` when there are too few usable
    /// tracks or `dt_s` is not a positive finite number.
    pub fn estimate(
        &mut self,
        tracks: &[Track],
        image_centre_px: [f32; 2],
        dt_s: f64,
    ) -> Option<DivergenceEstimate> {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return None;
        }
        self.tracked.clear();
        self.tracked
            .extend(tracks.iter().filter(|t| t.is_tracked()).copied());
        match self.method {
            DivergenceMethod::PairsMean(_) => self.pairs.estimate(&self.tracked, dt_s),
            DivergenceMethod::Robust(_) => self.robust.estimate(&self.tracked, dt_s),
            DivergenceMethod::FlowFit(_) => self
                .flow_fit
                .estimate(&self.tracked, image_centre_px, dt_s)
                .map(|flow| DivergenceEstimate {
                    divergence_per_s: flow.divergence_per_s,
                    samples: flow.inliers,
                    flow: Some(flow),
                }),
        }
    }

    /// Restarts the random generators from their seeds.
    pub fn reset(&mut self) {
        self.pairs.reset();
        self.robust.reset();
        self.flow_fit.reset();
    }
}

/// Calls `f` with `measure(a, b)` of each pair of `tracks` that `sampling`
/// chooses and that `measure` accepts (`Some`): every pair once (`i < j`),
/// or `pairs` random pairs of distinct points drawn from `rng` (with
/// replacement). The estimators share this so that they see the same pairs
/// for the same seed.
pub(crate) fn for_each_pair<T>(
    tracks: &[Track],
    sampling: PairSampling,
    rng: &mut SeededRng,
    measure: impl Fn(&Track, &Track) -> Option<T>,
    mut f: impl FnMut(T),
) {
    match sampling {
        PairSampling::All => {
            for (i, a) in tracks.iter().enumerate() {
                for b in &tracks[i + 1..] {
                    if let Some(value) = measure(a, b) {
                        f(value);
                    }
                }
            }
        }
        PairSampling::Random { pairs } => {
            if tracks.len() < 2 {
                return;
            }
            let n = u32::try_from(tracks.len()).unwrap_or(u32::MAX);
            for _ in 0..pairs {
                let i = rng.next_below(n);
                let mut j = rng.next_below(n - 1);
                if j >= i {
                    j += 1;
                }
                if let (Some(a), Some(b)) = (tracks.get(i as usize), tracks.get(j as usize))
                    && let Some(value) = measure(a, b)
                {
                    f(value);
                }
            }
        }
    }
}

/// Relative change of the distance of a pair, `(d_prev − d_curr) / d_prev`,
/// when `d_prev ≥ min_baseline_px` (and > 0).
#[inline]
pub fn pair_ratio(a: &Track, b: &Track, min_baseline_px: f64) -> Option<f64> {
    pair_sample(a, b, min_baseline_px, RatioForm::Eq14)
}

/// The pair's sample in `form` ([`RatioForm::from_distances`]) when
/// `d_prev ≥ min_baseline_px` (and > 0) and the sample is finite.
#[inline]
pub fn pair_sample(a: &Track, b: &Track, min_baseline_px: f64, form: RatioForm) -> Option<f64> {
    let (prev_sq, curr_sq) = squared_distances(a, b);
    let d_prev = libm::sqrt(prev_sq);
    let d_curr = libm::sqrt(curr_sq);
    let sample = form.from_distances(d_prev, d_curr);
    (d_prev > 0.0 && d_prev >= min_baseline_px && sample.is_finite()).then_some(sample)
}

/// Squared ratio of the distances of a pair, `q = d_curr² / d_prev²`, when
/// `d_prev² ≥ min_baseline_px²` (and > 0) and `q` is finite. [`pair_ratio`]
/// is `1 − √q`, a decreasing function of `q`: order statistics (the median)
/// can be taken on `q` and converted once, with no square root per pair
/// (the square roots and the division were most of the cost of a pair).
/// Equal to the ratio up to rounding (a few units in the last place of
/// `1 − √q`).
#[inline]
pub fn pair_square_ratio(a: &Track, b: &Track, min_baseline_px: f64) -> Option<f64> {
    let (prev_sq, curr_sq) = squared_distances(a, b);
    let q = curr_sq / prev_sq;
    // As `d_prev > 0 && d_prev >= min_baseline_px` (a baseline ≤ 0 asks
    // nothing more; NaN refuses every pair).
    let long_enough =
        prev_sq > 0.0 && (min_baseline_px <= 0.0 || prev_sq >= min_baseline_px * min_baseline_px);
    (long_enough && q.is_finite()).then_some(q)
}

/// Squared distances (px²) between the two tracks, before and after.
#[inline]
fn squared_distances(a: &Track, b: &Track) -> (f64, f64) {
    let dx0 = f64::from(a.from[0]) - f64::from(b.from[0]);
    let dy0 = f64::from(a.from[1]) - f64::from(b.from[1]);
    let dx1 = f64::from(a.to[0]) - f64::from(b.to[0]);
    let dy1 = f64::from(a.to[1]) - f64::from(b.to[1]);
    (dx0 * dx0 + dy0 * dy0, dx1 * dx1 + dy1 * dy1)
}

/// [`pair_ratio`] from the squared ratio `q` of [`pair_square_ratio`].
#[inline]
pub fn ratio_from_square_ratio(q: f64) -> f64 {
    1.0 - libm::sqrt(q)
}

#[cfg(test)]
pub(crate) mod test_tracks {
    //! Synthetic tracks of known motion for the estimator tests.
    use crate::rng::SeededRng;
    use crate::{Track, TrackStatus};

    /// Image centre of the synthetic 320×240 frames.
    pub const CENTRE: [f32; 2] = [159.5, 119.5];

    /// `count` random points in a 320×240 frame, scaled by `scale` about
    /// the centre and shifted by `shift`, with Gaussian position noise of
    /// `noise_px` on both ends and `outliers` points moved at random.
    pub fn scaled_tracks(
        seed: u64,
        count: usize,
        scale: f64,
        shift: [f64; 2],
        noise_px: f64,
        outliers: usize,
    ) -> Vec<Track> {
        let mut rng = SeededRng::new(seed);
        (0..count)
            .map(|index| {
                let x = 10.0 + 300.0 * rng.next_f64();
                let y = 10.0 + 220.0 * rng.next_f64();
                let cx = f64::from(CENTRE[0]);
                let cy = f64::from(CENTRE[1]);
                let mut to = [
                    cx + scale * (x - cx) + shift[0],
                    cy + scale * (y - cy) + shift[1],
                ];
                if index < outliers {
                    to[0] += 5.0 * rng.next_gaussian();
                    to[1] += 5.0 * rng.next_gaussian();
                }
                Track {
                    from: [
                        (x + noise_px * rng.next_gaussian()) as f32,
                        (y + noise_px * rng.next_gaussian()) as f32,
                    ],
                    to: [
                        (to[0] + noise_px * rng.next_gaussian()) as f32,
                        (to[1] + noise_px * rng.next_gaussian()) as f32,
                    ],
                    status: TrackStatus::Converged,
                    residual: 0.0,
                }
            })
            .collect()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::TrackStatus;

    /// A pair 10 px apart that grows to 11 px: Eq. 14's ratio is
    /// (10 − 11)/10 = −0.1, from the distances or from their squares.
    #[test]
    fn the_ratio_from_distances_and_from_their_squares_agree() {
        let track = |from: [f32; 2], to: [f32; 2]| Track {
            from,
            to,
            status: TrackStatus::Converged,
            residual: 0.0,
        };
        let a = track([0.0, 0.0], [0.0, 0.0]);
        let b = track([6.0, 8.0], [6.6, 8.8]);
        let direct = pair_ratio(&a, &b, 5.0).unwrap();
        let q = pair_square_ratio(&a, &b, 5.0).unwrap();
        assert!((q - 1.21).abs() < 1e-6, "{q}");
        assert!((direct + 0.1).abs() < 1e-6, "{direct}");
        assert!((ratio_from_square_ratio(q) - direct).abs() < 1e-12);
        assert_eq!(ratio_from_square_ratio(0.81), 1.0 - 0.9);
        // Shorter than the baseline: no ratio either way.
        assert_eq!(pair_ratio(&a, &b, 11.0), None);
        assert_eq!(pair_square_ratio(&a, &b, 11.0), None);
    }
}
