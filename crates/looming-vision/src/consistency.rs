//! Track consensus and temporal consistency of the divergence.
//!
//! **Model.** Over a flat ground seen by a camera moving along its optical
//! axis, every pair of ground tracks `i, j` keeps the same distance ratio
//! `d_curr / d_prev = s` (the scale of the frame pair; any image
//! translation or rotation leaves distances unchanged). A pair residual
//! `e_ij = d_curr,ij − s · d_prev,ij` (pixels) is then tracking noise,
//! whatever the drift and yaw. A track on something else — a moving
//! object, a wrong match on repetitive ground — breaks that relation with
//! most of its partners.
//!
//! **Track consensus.** The reference scale `s_ref` is the candidate most
//! pairs at least 30 px long agree with (within `search_tolerance_px`):
//! the frame's first estimate and, unless most long pairs already agree
//! with it, the ratios of a few long pairs; the prediction (below) is
//! preferred while about half as many tracks agree with it. It is refined
//! as the least-squares scale of its agreeing pairs. This is the mode of
//! the pair ratios, not their median: a moving object carrying 40 % of
//! the corners moves the median (its own pairs and the mixed ones do not
//! scale as the ground's) but not the mode. Each track is then voted on
//! twice: a pair agrees when `|e_ij|` is within the search tolerance, then
//! within `max(agreement_floor_px, agreement_sigmas · σ)` with `σ` the
//! noise of the pairs the first vote kept (from their mean `|e|`, `σ·√(2/π)`
//! for a normal `e`); a track is kept when it agrees with at least
//! `min_support` of the best-supported track's count of partners. The
//! divergence is then re-estimated on the kept tracks when a tenth or
//! more were dropped.
//!
//! **Temporal consistency.** The last [`HISTORY_LEN`] accepted
//! divergences, if not older than `history_max_age_s`, give a prediction
//! (a line through them, extrapolated to the frame; or a prior the caller sets from its own estimator, e.g.
//! the EKF's `Vz / Z`). It is a candidate reference scale of the
//! consensus, and when the re-estimated divergence disagrees with it by
//! more than `gate_per_s + gate_relative · |prediction|` the frame is
//! rejected. After `max_rejected` rejections in a row the history is
//! forgotten (the scene really changed).
//!
//! **Uncertainty.** With `σ` the pair residual noise (pixels), `n` kept
//! tracks and `d_rms` the RMS pair baseline, the divergence's standard
//! error is about `σ / (d_rms · √n · dt)` (1/s): a pair ratio's error is
//! `σ / d`, and the median over all `n (n − 1) / 2` pairs of `n` points
//! averages about `n` independent ones (the constant measured on
//! synthetic tracks of known noise, test `uncertainty_predicts_the_spread`;
//! against the rendered ground truth in
//! `crates/looming-sim/tests/divergence_accuracy.rs`).

use alloc::vec::Vec;

use crate::divergence::RatioForm;
use crate::error::require;
use crate::{Track, VisionError};

/// `σ / E|e|` for a zero-mean normal `e`: `√(π/2)`.
const MEAN_TO_SIGMA: f64 = 1.253_314_137_315_500_3;

/// Pair ratios tried as the reference scale, besides the frame's first
/// estimate and the prediction.
pub const SCALE_CANDIDATES: usize = 24;

/// Pairs at least this far apart (pixels, previous frame) give the
/// candidate scales: their ratio is precise.
const LONG_PAIR_PX: f32 = 60.0;

/// The first estimate is kept as the reference, without trying other
/// candidates, when at least this share of the long pairs agree with it.
const WELL_SUPPORTED: f64 = 0.6;

/// Pairs at least this far apart (pixels, previous frame) vote for the
/// reference scale.
const SUPPORT_PAIR_PX: f32 = 30.0;

/// The prediction's scale is taken when at least this share of the best
/// candidate's pairs agree with it: a group of about half as many tracks
/// as the best one (pairs grow as the square of the tracks).
const PREDICTION_PREFERENCE: f64 = 0.25;

/// Rounds of the track vote, each with the noise of the pairs the last kept.
const CONSENSUS_PASSES: usize = 2;

/// Accepted divergences remembered for the prediction.
pub const HISTORY_LEN: usize = 3;

/// Settings of [`Consistency`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ConsistencyConfig {
    /// Choosing the reference scale, a pair agrees within this many pixels.
    pub search_tolerance_px: f64,
    /// Then a pair agrees within this many noise scales `σ`.
    pub agreement_sigmas: f64,
    /// ... or within this many pixels, whichever is larger.
    pub agreement_floor_px: f64,
    /// A track is kept when its share of agreeing partners is at least this
    /// fraction of the best track's (0..=1).
    pub min_support: f64,
    /// History entries older than this are not used (s).
    pub history_max_age_s: f64,
    /// Disagreement with the prediction allowed: this (1/s) ...
    pub gate_per_s: f64,
    /// ... plus this fraction of the prediction's magnitude.
    pub gate_relative: f64,
    /// After this many frames in a row rejected by the gate, the history is
    /// forgotten (at least 1).
    pub max_rejected: usize,
}

impl Default for ConsistencyConfig {
    /// Search within 0.25 px, then 3 σ or 0.05 px, half the best track's support; history of 0.3 s,
    /// gate 0.05 1/s + 20 %, forgotten after 3 rejected frames.
    fn default() -> Self {
        Self {
            search_tolerance_px: 0.25,
            agreement_sigmas: 3.0,
            agreement_floor_px: 0.05,
            min_support: 0.5,
            history_max_age_s: 0.3,
            gate_per_s: 0.05,
            gate_relative: 0.2,
            max_rejected: 3,
        }
    }
}

impl ConsistencyConfig {
    /// Checks the settings: finite and non-negative, `min_support` at most
    /// 1, at least one rejection before the history is forgotten.
    pub fn validate(&self) -> Result<(), VisionError> {
        for (parameter, value) in [
            (
                "ConsistencyConfig.search_tolerance_px",
                self.search_tolerance_px,
            ),
            ("ConsistencyConfig.agreement_sigmas", self.agreement_sigmas),
            (
                "ConsistencyConfig.agreement_floor_px",
                self.agreement_floor_px,
            ),
            (
                "ConsistencyConfig.history_max_age_s",
                self.history_max_age_s,
            ),
            ("ConsistencyConfig.gate_per_s", self.gate_per_s),
            ("ConsistencyConfig.gate_relative", self.gate_relative),
        ] {
            require(
                value.is_finite() && value >= 0.0,
                parameter,
                value,
                "finite, ≥ 0",
            )?;
        }
        require(
            (0.0..=1.0).contains(&self.min_support),
            "ConsistencyConfig.min_support",
            self.min_support,
            "0..=1",
        )?;
        require(
            self.max_rejected >= 1,
            "ConsistencyConfig.max_rejected",
            self.max_rejected as f64,
            "at least 1",
        )
    }
}

/// What the consensus found for one frame pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Consensus {
    /// Tracks kept (agreeing with the reference scale).
    pub kept: usize,
    /// Noise scale of the pair residuals, pixels.
    pub noise_px: f64,
    /// RMS baseline of the pairs of kept tracks in the previous frame, pixels.
    pub baseline_rms_px: f64,
}

impl Consensus {
    /// The standard error of the divergence (1/s) this consensus implies
    /// over `dt_s` (see the module docs); infinite without two tracks.
    pub fn uncertainty_per_s(&self, dt_s: f64) -> f64 {
        if self.kept < 2 || self.baseline_rms_px <= 0.0 {
            return f64::INFINITY;
        }
        self.noise_px / (libm::sqrt(self.kept as f64) * self.baseline_rms_px * dt_s)
    }
}

/// Distances (pixels) from point `i` of `(xs, ys)` to every later point.
fn distances<'a>(xs: &'a [f32], ys: &'a [f32], i: usize) -> impl Iterator<Item = f32> + 'a {
    let (ax, ay) = (xs[i], ys[i]);
    xs[i + 1..].iter().zip(&ys[i + 1..]).map(move |(&bx, &by)| {
        let (dx, dy) = (bx - ax, by - ay);
        libm::sqrtf(dx * dx + dy * dy)
    })
}

/// Median of a few values (sorted in place); `None` when empty.
fn small_median(values: &mut [f64]) -> Option<f64> {
    values.sort_unstable_by(f64::total_cmp);
    let n = values.len();
    match n {
        0 => None,
        _ if n % 2 == 1 => Some(values[n / 2]),
        _ => Some(0.5 * (values[n / 2 - 1] + values[n / 2])),
    }
}

/// The frame's verdict from the history.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// No usable history: nothing to compare with.
    NoHistory,
    /// Within the gate of the prediction (1/s).
    Agrees,
    /// Outside the gate: rejected.
    Rejected,
}

/// Track consensus and divergence history, with their scratch buffers.
#[derive(Debug, Clone)]
pub struct Consistency {
    config: ConsistencyConfig,
    /// Structure of arrays of the tracked points (previous and current).
    xs: [Vec<f32>; 4],
    /// Pair distances before and after, and residuals (pairs i < j).
    d_prev: Vec<f32>,
    d_curr: Vec<f32>,
    residuals: Vec<f32>,
    support: Vec<u32>,
    kept: Vec<Track>,
    history: [(f64, f64); HISTORY_LEN],
    history_len: usize,
    prior_per_s: Option<f64>,
    rejected_in_a_row: usize,
}

impl Consistency {
    /// A consistency check with `config` (validated).
    pub fn new(config: ConsistencyConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(Self {
            config,
            xs: Default::default(),
            d_prev: Vec::new(),
            d_curr: Vec::new(),
            residuals: Vec::new(),
            support: Vec::new(),
            kept: Vec::new(),
            history: [(0.0, 0.0); HISTORY_LEN],
            history_len: 0,
            prior_per_s: None,
            rejected_in_a_row: 0,
        })
    }

    /// The settings.
    pub fn config(&self) -> &ConsistencyConfig {
        &self.config
    }

    /// Forgets the history and the prior.
    pub fn reset(&mut self) {
        self.history_len = 0;
        self.prior_per_s = None;
        self.rejected_in_a_row = 0;
    }

    /// Sets (or clears) a prediction of the next frame's divergence from
    /// the caller's own estimator (1/s); it takes the history's place for
    /// the next frame only.
    pub fn set_prior(&mut self, divergence_per_s: Option<f64>) {
        self.prior_per_s = divergence_per_s.filter(|d| d.is_finite());
    }

    /// The prediction for a frame at `t_s`: the prior if set, else the
    /// recent history extrapolated to `t_s` (a line: the median of the
    /// pairwise slopes, the median of the intercepts; one entry is held),
    /// if any.
    pub fn prediction(&self, t_s: f64) -> Option<f64> {
        if self.prior_per_s.is_some() {
            return self.prior_per_s;
        }
        let mut recent = [(0.0, 0.0); HISTORY_LEN];
        let mut count = 0;
        for &(time_s, divergence) in &self.history[..self.history_len] {
            if t_s - time_s <= self.config.history_max_age_s {
                recent[count] = (time_s - t_s, divergence);
                count += 1;
            }
        }
        let recent = &recent[..count];
        let mut slopes = [0.0; HISTORY_LEN * (HISTORY_LEN - 1) / 2];
        let mut slope_count = 0;
        for (index, &(ta, da)) in recent.iter().enumerate() {
            for &(tb, db) in &recent[index + 1..] {
                if tb != ta {
                    slopes[slope_count] = (db - da) / (tb - ta);
                    slope_count += 1;
                }
            }
        }
        let slope = small_median(&mut slopes[..slope_count]).unwrap_or(0.0);
        // Times are relative to t_s: the intercepts are the predictions.
        let mut intercepts = [0.0; HISTORY_LEN];
        for (intercept, &(time_s, divergence)) in intercepts.iter_mut().zip(recent) {
            *intercept = divergence - slope * time_s;
        }
        small_median(&mut intercepts[..count])
    }

    /// Whether `divergence_per_s` is within the gate of `prediction`.
    pub fn agrees(&self, divergence_per_s: f64, prediction: f64) -> bool {
        (divergence_per_s - prediction).abs()
            <= self.config.gate_per_s + self.config.gate_relative * prediction.abs()
    }

    /// Judges the final estimate of the frame at `t_s` against `prediction`
    /// and updates the history: accepted values are remembered; after
    /// `max_rejected` rejections in a row the history is forgotten.
    pub fn judge(&mut self, t_s: f64, divergence_per_s: f64, prediction: Option<f64>) -> Verdict {
        self.prior_per_s = None;
        let verdict = match prediction {
            None => Verdict::NoHistory,
            Some(p) if self.agrees(divergence_per_s, p) => Verdict::Agrees,
            Some(_) => Verdict::Rejected,
        };
        if verdict == Verdict::Rejected {
            self.rejected_in_a_row += 1;
            if self.rejected_in_a_row >= self.config.max_rejected {
                self.history_len = 0;
                self.rejected_in_a_row = 0;
            }
        } else {
            self.rejected_in_a_row = 0;
            if self.history_len == HISTORY_LEN {
                self.history.rotate_left(1);
                self.history_len -= 1;
            }
            self.history[self.history_len] = (t_s, divergence_per_s);
            self.history_len += 1;
        }
        verdict
    }

    /// Ends a frame: a prior set for it is used up (the history ages by
    /// time only).
    pub fn end_frame(&mut self) {
        self.prior_per_s = None;
    }

    /// The tracks the last [`Consistency::consensus`] kept.
    pub fn kept(&self) -> &[Track] {
        &self.kept
    }

    /// Runs the consensus of the tracked entries of `tracks` (see the
    /// module docs) over `dt_s` in `form`: the reference scale is the best
    /// supported of the frame's first estimate `first_per_s`, the
    /// `prediction_per_s` (preferred when nearly as well supported) and
    /// the ratios of [`SCALE_CANDIDATES`] long pairs; the kept tracks are
    /// then in [`Consistency::kept`]. `None` with fewer than two tracked
    /// points.
    pub fn consensus(
        &mut self,
        tracks: &[Track],
        first_per_s: f64,
        prediction_per_s: Option<f64>,
        dt_s: f64,
        form: RatioForm,
    ) -> Option<Consensus> {
        let to_scale = |divergence_per_s: f64| match form {
            RatioForm::Eq14 => 1.0 - divergence_per_s * dt_s,
            RatioForm::LogRatio => libm::exp(-divergence_per_s * dt_s),
        } as f32;
        for column in &mut self.xs {
            column.clear();
        }
        for track in tracks.iter().filter(|t| t.is_tracked()) {
            self.xs[0].push(track.from[0]);
            self.xs[1].push(track.from[1]);
            self.xs[2].push(track.to[0]);
            self.xs[3].push(track.to[1]);
        }
        let n = self.xs[0].len();
        if n < 2 {
            return None;
        }
        // Pair distances (i < j, row by row), before and after.
        self.d_prev.clear();
        self.d_curr.clear();
        let [x0, y0, x1, y1] = &self.xs;
        for i in 0..n {
            self.d_prev.extend(distances(x0, y0, i));
            self.d_curr.extend(distances(x1, y1, i));
        }
        let pairs = self.d_prev.len();
        // The reference scale: the candidate most pairs agree with.
        let search = self.config.search_tolerance_px as f32;
        // Short pairs agree with any scale near 1: only pairs at least
        // `SUPPORT_PAIR_PX` long count.
        let support = |scale: f32, d_prev: &[f32], d_curr: &[f32]| {
            d_prev
                .iter()
                .zip(d_curr)
                .filter(|&(&p, &c)| p >= SUPPORT_PAIR_PX && (c - scale * p).abs() <= search)
                .count()
        };
        let first = to_scale(first_per_s);
        let mut best = (first, support(first, &self.d_prev, &self.d_curr));
        // Candidates only when the first estimate is poorly supported (a
        // static scene: most long pairs agree with it already).
        let long_pairs = self
            .d_prev
            .iter()
            .filter(|&&p| p >= SUPPORT_PAIR_PX)
            .count();
        if (best.1 as f64) < WELL_SUPPORTED * long_pairs as f64 {
            let long = self.d_prev.iter().zip(&self.d_curr).enumerate();
            let long = long.filter(|(_, (p, _))| **p >= LONG_PAIR_PX);
            let stride = (pairs / SCALE_CANDIDATES).max(1);
            for (_, (&p, &c)) in long.filter(|(index, _)| index % stride == 0) {
                let scale = c / p;
                let count = support(scale, &self.d_prev, &self.d_curr);
                if count > best.1 {
                    best = (scale, count);
                }
            }
        }
        if let Some(prediction) = prediction_per_s {
            let scale = to_scale(prediction);
            let count = support(scale, &self.d_prev, &self.d_curr);
            if count as f64 >= PREDICTION_PREFERENCE * best.1 as f64 {
                best = (scale, count);
            }
        }
        // Refined: the least-squares scale of the agreeing pairs,
        // Σ c·p / Σ p² (no division per pair).
        let (mut cross, mut square) = (0.0f64, 0.0f64);
        for (&p, &c) in self.d_prev.iter().zip(&self.d_curr) {
            let agree = (c - best.0 * p).abs() <= search;
            let weight = if agree { f64::from(p) } else { 0.0 };
            cross += weight * f64::from(c);
            square += weight * f64::from(p);
        }
        let scale = if square > 0.0 {
            (cross / square) as f32
        } else {
            best.0
        };
        if !scale.is_finite() {
            return None;
        }
        self.residuals.clear();
        self.residuals.extend(
            self.d_prev
                .iter()
                .zip(&self.d_curr)
                .map(|(&p, &c)| (c - scale * p).abs()),
        );
        // The first vote within the search tolerance, the second within
        // the noise of the pairs the first kept.
        let mut noise_px = 0.0;
        let mut needed = 1;
        for pass in 0..CONSENSUS_PASSES {
            let tolerance = if pass == 0 {
                search
            } else {
                self.config
                    .agreement_floor_px
                    .max(self.config.agreement_sigmas * noise_px) as f32
            };
            // Agreeing partners of each track (branch-free, row by row).
            self.support.clear();
            self.support.resize(n, 0);
            let mut offset = 0;
            for i in 0..n {
                let row = &self.residuals[offset..offset + n - i - 1];
                let (head, tail) = self.support.split_at_mut(i + 1);
                let mut count = 0u32;
                for (support, &e) in tail.iter_mut().zip(row) {
                    let agree = u32::from(e <= tolerance);
                    *support += agree;
                    count += agree;
                }
                head[i] += count;
                offset += row.len();
            }
            let most = self.support.iter().copied().max().unwrap_or(0);
            needed = (libm::ceil(self.config.min_support * f64::from(most)) as u32).max(1);
            let kept = self.support.iter().filter(|&&s| s >= needed).count();
            // The last pass keeps the noise of the pairs the one before
            // kept (one order statistic less per frame).
            if kept < 2 || pass + 1 == CONSENSUS_PASSES {
                break;
            }
            // The noise scale of the kept pairs within the search
            // tolerance: their mean |e| is σ·√(2/π) while σ is well below
            // the tolerance.
            let (mut sum, mut count) = (0.0f64, 0u32);
            let mut offset = 0;
            for i in 0..n {
                let row = &self.residuals[offset..offset + n - i - 1];
                offset += row.len();
                if self.support[i] < needed {
                    continue;
                }
                for (&support, &e) in self.support[i + 1..].iter().zip(row) {
                    let keep = support >= needed && e <= search;
                    sum += f64::from(if keep { e } else { 0.0 });
                    count += u32::from(keep);
                }
            }
            if count > 0 {
                noise_px = sum / f64::from(count) * MEAN_TO_SIGMA;
            }
        }
        self.kept.clear();
        let tracked = tracks.iter().filter(|t| t.is_tracked());
        for (track, &support) in tracked.zip(&self.support) {
            if support >= needed {
                self.kept.push(*track);
            }
        }
        // RMS baseline of the kept pairs in the previous frame:
        // Σ_(i<j) |a_i − a_j|² = k Σ |a_i|² − |Σ a_i|² over k points.
        let k = self.kept.len();
        let (mut sum, mut sum_sq) = ([0.0f64; 2], 0.0f64);
        for track in &self.kept {
            let (x, y) = (f64::from(track.from[0]), f64::from(track.from[1]));
            sum[0] += x;
            sum[1] += y;
            sum_sq += x * x + y * y;
        }
        let kept_pairs = k * k.saturating_sub(1) / 2;
        let spread = k as f64 * sum_sq - (sum[0] * sum[0] + sum[1] * sum[1]);
        let baseline_rms_px = if kept_pairs > 0 {
            libm::sqrt(spread.max(0.0) / kept_pairs as f64)
        } else {
            0.0
        };
        Some(Consensus {
            kept: k,
            noise_px,
            baseline_rms_px,
        })
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::divergence::test_tracks::scaled_tracks;
    use crate::{RobustConfig, RobustPairs};

    const DT: f64 = 1.0 / 30.0;

    /// A third of the tracks on an object that does not scale and moves by
    /// (3, 1) px: the consensus keeps the ground tracks only, and the
    /// divergence re-estimated on them is the ground's.
    #[test]
    fn a_moving_group_is_dropped() {
        let scale = 1.01; // D = −0.3 /s
        let mut tracks = scaled_tracks(1, 40, scale, [0.4, -0.2], 0.03, 0);
        let object = scaled_tracks(2, 20, 1.0, [3.0, 1.0], 0.03, 0);
        tracks.extend(&object);
        let truth = (1.0 - scale) / DT;
        let mut robust = RobustPairs::new(RobustConfig::default()).unwrap();
        let first = robust.estimate(&tracks, DT).unwrap().divergence_per_s;
        let mut consistency = Consistency::new(ConsistencyConfig::default()).unwrap();
        let consensus = consistency
            .consensus(&tracks, first, None, DT, RatioForm::Eq14)
            .unwrap();
        assert!(
            consensus.kept >= 38 && consensus.kept <= 41,
            "{consensus:?}"
        );
        let kept_objects = consistency
            .kept()
            .iter()
            .filter(|t| object.iter().any(|o| o.from == t.from))
            .count();
        assert!(kept_objects <= 1, "{kept_objects}");
        let second = robust
            .estimate(consistency.kept(), DT)
            .unwrap()
            .divergence_per_s;
        assert!((second - truth).abs() < 0.01, "{second} vs {truth}");
        assert!((first - truth).abs() < 0.05, "{first}");
        // The noise scale is the tracks' (0.03 px per end: √4 · 0.03 per pair).
        assert!((consensus.noise_px - 0.06).abs() < 0.02, "{consensus:?}");
    }

    /// The first estimate is the object's (the object's tracks come
    /// first, so the first pairs are theirs): the candidates, drawn from
    /// pairs all over the frame, find the ground's scale all the same.
    #[test]
    fn the_majority_wins_when_the_first_estimate_is_the_minoritys() {
        let scale = 1.01;
        let mut tracks = scaled_tracks(2, 20, 1.0, [3.0, 1.0], 0.03, 0);
        let ground = scaled_tracks(1, 40, scale, [0.4, -0.2], 0.03, 0);
        tracks.extend(&ground);
        let mut consistency = Consistency::new(ConsistencyConfig::default()).unwrap();
        let consensus = consistency
            .consensus(&tracks, 0.0, None, DT, RatioForm::Eq14)
            .unwrap();
        let kept_ground = consistency
            .kept()
            .iter()
            .filter(|t| ground.iter().any(|g| g.from == t.from))
            .count();
        assert!(
            kept_ground >= 38,
            "{consensus:?}, {kept_ground} ground tracks"
        );
        assert!(consensus.kept <= kept_ground + 1, "{consensus:?}");
    }

    /// One pair is enough to agree on.
    #[test]
    fn two_tracks_make_a_consensus() {
        let tracks = scaled_tracks(5, 2, 1.01, [0.0, 0.0], 0.0, 0);
        let mut consistency = Consistency::new(ConsistencyConfig::default()).unwrap();
        let consensus = consistency
            .consensus(&tracks, (1.0 - 1.01) / DT, None, DT, RatioForm::Eq14)
            .unwrap();
        assert_eq!(consensus.kept, 2);
        let one = &tracks[..1];
        assert!(
            consistency
                .consensus(one, 0.0, None, DT, RatioForm::Eq14)
                .is_none()
        );
    }

    /// Drift and yaw do not change distances: nothing is dropped.
    #[test]
    fn translation_and_rotation_keep_every_track() {
        let mut tracks = scaled_tracks(3, 40, 1.02, [5.0, -3.0], 0.02, 0);
        let (sin, cos) = 0.035f32.sin_cos();
        for track in &mut tracks {
            let [x, y] = track.to;
            track.to = [cos * x - sin * y, sin * x + cos * y];
        }
        let mut consistency = Consistency::new(ConsistencyConfig::default()).unwrap();
        let d = (1.0 - 1.02) / DT;
        let consensus = consistency
            .consensus(&tracks, d, None, DT, RatioForm::Eq14)
            .unwrap();
        assert!(consensus.kept >= 39, "{consensus:?}");
    }

    /// The predicted standard error matches the spread of the median
    /// estimate over many noisy frames within a factor 1.5.
    #[test]
    fn uncertainty_predicts_the_spread() {
        let scale = 1.01;
        let truth = (1.0 - scale) / DT;
        for noise_px in [0.02, 0.1] {
            let mut robust = RobustPairs::new(RobustConfig::default()).unwrap();
            let mut consistency = Consistency::new(ConsistencyConfig::default()).unwrap();
            let (mut sum_sq, mut predicted) = (0.0, 0.0);
            let runs = 200;
            for seed in 0..runs {
                let tracks = scaled_tracks(100 + seed, 45, scale, [0.0, 0.0], noise_px, 0);
                let d = robust.estimate(&tracks, DT).unwrap().divergence_per_s;
                let consensus = consistency
                    .consensus(&tracks, d, None, DT, RatioForm::Eq14)
                    .unwrap();
                sum_sq += (d - truth).powi(2);
                predicted += consensus.uncertainty_per_s(DT);
            }
            let rms = (sum_sq / runs as f64).sqrt();
            let predicted = predicted / runs as f64;
            assert!(
                predicted / rms > 1.0 / 1.5 && predicted / rms < 1.5,
                "noise {noise_px}: predicted {predicted}, measured {rms}"
            );
        }
    }

    #[test]
    fn history_predicts_gates_and_forgets() {
        let config = ConsistencyConfig::default();
        let mut consistency = Consistency::new(config).unwrap();
        assert_eq!(consistency.prediction(0.0), None);
        assert_eq!(consistency.judge(0.0, -0.30, None), Verdict::NoHistory);
        assert_eq!(consistency.prediction(0.1), Some(-0.30));
        let dt = 1.0 / 30.0;
        for (k, d) in [(1.0, -0.31), (2.0, -0.32)] {
            let t = k * dt;
            assert_eq!(
                consistency.judge(t, d, consistency.prediction(t)),
                Verdict::Agrees
            );
        }
        // A line: −0.3 /s per second, extrapolated to 3/30 s.
        assert!((consistency.prediction(3.0 * dt).unwrap() + 0.33).abs() < 1e-9);
        // Too old: no prediction.
        assert_eq!(consistency.prediction(0.5), None);
        // A prior takes the history's place for one frame.
        consistency.set_prior(Some(-0.5));
        assert_eq!(consistency.prediction(0.1), Some(-0.5));
        consistency.end_frame();
        assert!((consistency.prediction(0.1).unwrap() + 0.33).abs() < 1e-9);
        // Far off: rejected, and after `max_rejected` in a row forgotten.
        for k in 0..config.max_rejected {
            let t = 0.1 + 0.033 * k as f64;
            let p = consistency.prediction(t);
            assert!(p.is_some());
            assert_eq!(consistency.judge(t, 0.4, p), Verdict::Rejected);
        }
        assert_eq!(consistency.prediction(0.2), None);
        assert!(consistency.agrees(-0.3 - 0.10, -0.3));
        assert!(!consistency.agrees(-0.3 - 0.12, -0.3));
    }

    #[test]
    fn settings_are_checked() {
        let bad = ConsistencyConfig {
            min_support: 1.5,
            ..ConsistencyConfig::default()
        };
        assert!(Consistency::new(bad).is_err());
        let bad = ConsistencyConfig {
            agreement_sigmas: f64::NAN,
            ..ConsistencyConfig::default()
        };
        assert!(Consistency::new(bad).is_err());
        let bad = ConsistencyConfig {
            max_rejected: 0,
            ..ConsistencyConfig::default()
        };
        assert!(Consistency::new(bad).is_err());
        let mut consistency = Consistency::new(ConsistencyConfig::default()).unwrap();
        assert!(
            consistency
                .consensus(&[], 0.0, None, DT, RatioForm::Eq14)
                .is_none()
        );
    }
}
