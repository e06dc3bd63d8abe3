//! Per-frame driver: pre-smoothing → pyramid → FAST (adaptive threshold, on
//! the frame as it is) → Lucas–Kanade from the previous frame → divergence
//! → consistency.
//!
//! For each frame at time `t_s` (seconds, strictly increasing), the corners
//! detected on the *previous* frame are tracked into this one and the raw
//! divergence `D` (1/s, negative when approaching, see
//! [`crate::divergence`]) is estimated from the surviving tracks over the
//! real interval `dt_s = t_s − t_prev`. Corners are then re-detected on this
//! frame, for tracking into the next. The pipeline does not filter: a
//! low-pass or any other smoothing belongs to the caller (the flight loop),
//! which knows which measurements it accepted.
//!
//! [`Pipeline::process_rotated`] also takes what is known of the camera's
//! rotation ([`FrameRotation`]: the attitude, the rotation since the
//! previous frame, or both) and, with the [`CameraModel`] of
//! [`PipelineConfig::camera`], moves every tracked pair onto a virtual
//! pinhole camera — derotated, and level when the attitude is known —
//! before the estimator (see [`crate::derotation`]); the estimator's centre
//! is then the camera's principal point. [`Pipeline::process`] uses the
//! pixels as they are, centred on the image centre.
//!
//! With [`PipelineConfig::consistency`] (the default) the first estimate
//! is followed by a track consensus: the tracks whose pair distances do not
//! scale as the rest (a moving object, wrong matches on repetitive
//! ground) are dropped and the divergence re-estimated without them, and a
//! frame that still disagrees with the recent history (or with a prior
//! from [`Pipeline::set_divergence_prior`]) gives no divergence
//! ([`Quality::EstimateFailed`]); see [`crate::consistency`]. The
//! [`Measurement`] then also carries the predicted standard error of `D`.
//!
//! The pipeline owns every buffer (two pyramids, detector, tracker and
//! estimator scratch) and swaps the pyramids between frames: once warm (a
//! few frames at a fixed size), `process` does not allocate.

use crate::consistency::{Consistency, ConsistencyConfig, Verdict};
use crate::derotation::{PairRotation, correct_tracks};
use crate::divergence::RatioForm;
use crate::error::require;
use crate::{
    CameraModel, Corner, DivergenceEstimate, DivergenceEstimator, DivergenceMethod, FastConfig,
    FastDetector, FrameRotation, GrayImage, LkConfig, LkTracker, Presmoothing, Pyramid, Rotation3,
    Track, VisionError,
};
use alloc::vec::Vec;

/// The divergence is re-estimated on the consensus's tracks when it kept
/// fewer than this share of the tracked points.
const REESTIMATE_BELOW: f64 = 0.9;

/// Below [`PipelineConfig::presmoothing_min_gradient`] by this much (gray
/// levels per pixel), pre-smoothing, once on, turns off.
pub const PRESMOOTHING_HYSTERESIS: f64 = 1.0;

/// Settings of the whole chain.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PipelineConfig {
    /// Corner detection.
    pub fast: FastConfig,
    /// Tracking (its `levels` also sets the pyramid depth).
    pub lk: LkConfig,
    /// Divergence estimator.
    pub divergence: DivergenceMethod,
    /// Fewer corners than this in the previous frame: no estimate.
    pub min_corners: usize,
    /// Fewer surviving tracks than this: no estimate.
    pub min_tracks: usize,
    /// The camera's intrinsics: required by [`Pipeline::process_rotated`],
    /// unused by [`Pipeline::process`].
    pub camera: Option<CameraModel>,
    /// Blur of the full-resolution frame before tracking, against the
    /// interpolation bias of sharp frames (see [`crate::smoothing`]);
    /// corners are detected on the frame as it is.
    pub presmoothing: Presmoothing,
    /// Frames are pre-smoothed only while their mean absolute neighbour
    /// difference ([`crate::smoothing::mean_abs_gradient`], gray levels per
    /// pixel) is at least this (with a hysteresis of
    /// `PRESMOOTHING_HYSTERESIS` below it, so that the two frames of a pair
    /// are built alike); 0 smooths every frame.
    pub presmoothing_min_gradient: f64,
    /// Track consensus and temporal consistency (see
    /// [`crate::consistency`]); `None` uses every tracked point.
    pub consistency: Option<ConsistencyConfig>,
}

impl Default for PipelineConfig {
    /// Default FAST (50 corners, adaptive threshold), 11×11 / 3-level LK
    /// with a 0.5 px forward–backward check, median pair-ratio divergence,
    /// at least 8 corners and 6 tracks.
    fn default() -> Self {
        Self {
            fast: FastConfig::default(),
            lk: LkConfig::default(),
            divergence: DivergenceMethod::default(),
            min_corners: 8,
            min_tracks: 6,
            camera: None,
            presmoothing: Presmoothing::None,
            presmoothing_min_gradient: 6.0,
            consistency: Some(ConsistencyConfig::default()),
        }
    }
}

impl PipelineConfig {
    /// The chain as it was before the interpolation correction,
    /// pre-smoothing and the consistency checks (the default FAST and
    /// estimator, LK without [`LkConfig::interpolation_correction`],
    /// nothing else): for comparisons.
    pub fn unfiltered() -> Self {
        let default = Self::default();
        Self {
            lk: LkConfig {
                interpolation_correction: false,
                ..default.lk
            },
            presmoothing: Presmoothing::None,
            consistency: None,
            ..default
        }
    }
}

impl PipelineConfig {
    /// Checks the whole chain's settings: FAST, LK and the divergence
    /// estimator and the camera model, if any (see their `validate`), and
    /// at least one corner and one track required.
    pub fn validate(&self) -> Result<(), VisionError> {
        if let Some(camera) = &self.camera {
            camera.validate()?;
        }
        self.fast.validate()?;
        self.lk.validate()?;
        self.divergence.validate()?;
        if let Some(consistency) = &self.consistency {
            consistency.validate()?;
        }
        require(
            self.presmoothing_min_gradient.is_finite() && self.presmoothing_min_gradient >= 0.0,
            "PipelineConfig.presmoothing_min_gradient",
            self.presmoothing_min_gradient,
            "finite, ≥ 0",
        )?;
        require(
            self.min_corners >= 1,
            "PipelineConfig.min_corners",
            self.min_corners as f64,
            "at least 1",
        )?;
        require(
            self.min_tracks >= 1,
            "PipelineConfig.min_tracks",
            self.min_tracks as f64,
            "at least 1",
        )
    }
}

/// How trustworthy a [`Measurement`] is, or why it has no divergence.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Quality {
    /// A divergence was measured.
    Good,
    /// First frame of a sequence: nothing to track from yet.
    FirstFrame,
    /// The previous frame had too few corners, but the adaptive threshold
    /// can still go lower.
    TooFewCorners,
    /// The previous frame had too few corners even at the lowest threshold
    /// (or almost no contrast): blank or textureless ground.
    Textureless,
    /// Too few corners survived tracking and the forward–backward check.
    TooFewTracks,
    /// This frame or the previous one has too few gray levels changing
    /// from pixel to pixel: 1-bit dithered or binary (see
    /// [`crate::gray_levels`]); its flow does not follow the ground.
    TooFewGrayLevels,
    /// Enough tracks, but the estimator found no consistent solution
    /// (degenerate geometry, too few inliers, or a non-finite value from a
    /// vanishing `dt`).
    EstimateFailed,
}

impl Quality {
    /// A short human-readable reason.
    pub fn reason(&self) -> &'static str {
        match self {
            Self::Good => "good",
            Self::FirstFrame => "first frame",
            Self::TooFewCorners => "too few corners in the previous frame",
            Self::Textureless => "textureless image",
            Self::TooFewTracks => "too few corners tracked",
            Self::EstimateFailed => "no consistent divergence estimate",
            Self::TooFewGrayLevels => "too few gray levels (dithered or binary image)",
        }
    }
}

/// The output of [`Pipeline::process`] for one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Measurement {
    /// Time of this frame (s).
    pub t_s: f64,
    /// Time since the previous frame (s); 0 on the first frame.
    pub dt_s: f64,
    /// Raw divergence of this frame pair (1/s, finite), if measured.
    pub divergence_per_s: Option<f64>,
    /// Corners detected in the previous frame (the ones tracked).
    pub corners: usize,
    /// Of those, how many survived tracking and the forward–backward check.
    pub tracked: usize,
    /// Of those, how many agreed with the consensus scale (all of them
    /// without [`PipelineConfig::consistency`]).
    pub consistent: usize,
    /// The divergence's standard error predicted from the tracks'
    /// agreement (1/s; with [`PipelineConfig::consistency`] and a
    /// divergence only).
    pub uncertainty_per_s: Option<f64>,
    /// Why there is (or is not) a divergence.
    pub quality: Quality,
}

/// The per-frame vision chain.
///
/// # Examples
///
/// ```
/// use looming_vision::synthetic::{Texture, render};
/// use looming_vision::{Pipeline, PipelineConfig, Quality};
///
/// let texture = Texture::new(42);
/// let mut pipeline = Pipeline::new(PipelineConfig::default())?;
/// // Descend from 4 m at 1 m/s, 30 frames per second: D = Vz / Z < 0.
/// let mut last = None;
/// for k in 0..10 {
///     let t_s = k as f64 / 30.0;
///     let height_m = 4.0 - t_s;
///     let frame = render(&texture, 160, 120, 4.0 / height_m, [0.0, 0.0]);
///     last = Some(pipeline.process(frame.view(), t_s)?);
/// }
/// let m = last.ok_or("no frame")?;
/// assert_eq!(m.quality, Quality::Good);
/// let truth = -1.0 / (4.0 - 9.0 / 30.0);
/// assert!(m.divergence_per_s.is_some_and(|d| (d - truth).abs() < 0.03));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone)]
pub struct Pipeline {
    config: PipelineConfig,
    previous: Pyramid,
    current: Pyramid,
    detector: FastDetector,
    tracker: LkTracker,
    estimator: DivergenceEstimator,
    tracks: Vec<Track>,
    /// The tracks moved onto the virtual camera ([`Pipeline::process_rotated`]).
    corrected: Vec<Track>,
    /// The attitude given with the previous frame, if any.
    previous_attitude: Option<Rotation3>,
    last_estimate: Option<DivergenceEstimate>,
    consistency: Option<Consistency>,
    previous_t_s: Option<f64>,
    frame_size: Option<(usize, usize)>,
    previous_textureless: bool,
    previous_dithered: bool,
    /// Whether the last frame was pre-smoothed (for the hysteresis).
    smoothing: bool,
}

impl Pipeline {
    /// A pipeline with `config`, or [`VisionError::InvalidConfig`] naming
    /// the first setting out of range (see [`PipelineConfig::validate`]).
    /// Buffers are allocated on the first frames.
    pub fn new(config: PipelineConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(Self {
            config,
            previous: Pyramid::new(),
            current: Pyramid::new(),
            detector: FastDetector::new(config.fast)?,
            tracker: LkTracker::new(config.lk)?,
            estimator: DivergenceEstimator::new(config.divergence)?,
            tracks: Vec::new(),
            corrected: Vec::new(),
            previous_attitude: None,
            last_estimate: None,
            consistency: config.consistency.map(Consistency::new).transpose()?,
            previous_t_s: None,
            frame_size: None,
            previous_textureless: false,
            previous_dithered: false,
            smoothing: true,
        })
    }

    /// The settings.
    pub fn config(&self) -> &PipelineConfig {
        &self.config
    }

    /// Processes one frame taken at `t_s` seconds; `t_s` must increase
    /// strictly and the frame size must stay the same (else an error, and
    /// the pipeline state is unchanged). A frame without texture is not an
    /// error: it gives a measurement without divergence.
    pub fn process(&mut self, frame: GrayImage<'_>, t_s: f64) -> Result<Measurement, VisionError> {
        self.process_frame(frame, t_s, None)
    }

    /// [`Pipeline::process`] with the camera's `rotation` at this frame
    /// removed from every tracked pair before the divergence (see the
    /// module docs and [`crate::derotation`]): with an attitude, the
    /// divergence is that of a level camera, `Vz / Z` of the vertical
    /// height, even while tilting and drifting. Needs
    /// [`PipelineConfig::camera`] ([`VisionError::MissingCameraModel`]
    /// otherwise) whose principal point lies in the frame
    /// ([`VisionError::CameraModelMismatch`]); the state is then unchanged.
    ///
    /// # Examples
    ///
    /// ```
    /// use looming_vision::synthetic::{Texture, render};
    /// use looming_vision::{CameraModel, FrameRotation, Pipeline, PipelineConfig, Rotation3};
    ///
    /// let camera = CameraModel::from_hfov(160, 120, 60f64.to_radians())?;
    /// let config = PipelineConfig { camera: Some(camera), ..PipelineConfig::default() };
    /// let mut pipeline = Pipeline::new(config)?;
    /// let level = FrameRotation { attitude: Some(Rotation3::identity()), since_previous: None };
    /// let texture = Texture::new(3);
    /// let mut last = None;
    /// for k in 0..3 {
    ///     let frame = render(&texture, 160, 120, 1.01f64.powi(k), [0.0, 0.0]);
    ///     last = pipeline.process_rotated(frame.view(), 0.05 * f64::from(k), &level)?.divergence_per_s;
    /// }
    /// assert!(last.is_some_and(|d| (d + 0.2).abs() < 0.02)); // (1 − 1.01) / 0.05
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn process_rotated(
        &mut self,
        frame: GrayImage<'_>,
        t_s: f64,
        rotation: &FrameRotation,
    ) -> Result<Measurement, VisionError> {
        let camera = self.config.camera.ok_or(VisionError::MissingCameraModel)?;
        let [cx, cy] = camera.principal_point_px;
        let (width, height) = (frame.width() as f64, frame.height() as f64);
        if !(cx >= 0.0 && cy >= 0.0 && cx <= width - 1.0 && cy <= height - 1.0) {
            return Err(VisionError::CameraModelMismatch {
                frame: (frame.width(), frame.height()),
                principal_point_px: camera.principal_point_px,
            });
        }
        self.process_frame(frame, t_s, Some((&camera, rotation)))
    }

    /// One frame; with `rotation`, its tracks are corrected before the
    /// estimate.
    fn process_frame(
        &mut self,
        frame: GrayImage<'_>,
        t_s: f64,
        rotation: Option<(&CameraModel, &FrameRotation)>,
    ) -> Result<Measurement, VisionError> {
        if !t_s.is_finite() {
            return Err(VisionError::NonFiniteTime { t_s });
        }
        if let Some(previous_s) = self.previous_t_s
            && t_s <= previous_s
        {
            return Err(VisionError::NonIncreasingTime { previous_s, t_s });
        }
        let size = (frame.width(), frame.height());
        if let Some(expected) = self.frame_size
            && expected != size
        {
            return Err(VisionError::FrameSizeChanged {
                expected,
                got: size,
            });
        }
        let dithered = crate::gray_levels::is_dithered(&frame);
        let smooth = self.config.presmoothing != Presmoothing::None && {
            let min = self.config.presmoothing_min_gradient;
            let threshold = if self.smoothing {
                min - PRESMOOTHING_HYSTERESIS
            } else {
                min
            };
            min <= 0.0 || crate::smoothing::mean_abs_gradient(frame) >= threshold
        };
        if smooth {
            let kernel = self.config.presmoothing;
            self.current
                .build_presmoothed(frame, self.config.lk.levels, kernel);
        } else {
            self.current.build(frame, self.config.lk.levels);
        }

        let mut measurement = Measurement {
            t_s,
            dt_s: 0.0,
            divergence_per_s: None,
            corners: 0,
            tracked: 0,
            consistent: 0,
            uncertainty_per_s: None,
            quality: Quality::FirstFrame,
        };
        self.tracks.clear();
        self.last_estimate = None;
        if let Some(previous_s) = self.previous_t_s {
            let dt_s = t_s - previous_s;
            measurement.dt_s = dt_s;
            let corners = self.detector.corners();
            measurement.corners = corners.len();
            if dithered || self.previous_dithered {
                measurement.quality = Quality::TooFewGrayLevels;
            } else if corners.len() < self.config.min_corners {
                measurement.quality = if self.previous_textureless {
                    Quality::Textureless
                } else {
                    Quality::TooFewCorners
                };
            } else {
                self.tracker.track(
                    &self.previous,
                    &self.current,
                    corners.iter().map(|c| [c.x as f32, c.y as f32]),
                    &mut self.tracks,
                );
                let tracked = self.tracks.iter().filter(|t| t.is_tracked()).count();
                measurement.tracked = tracked;
                if tracked < self.config.min_tracks {
                    measurement.quality = Quality::TooFewTracks;
                } else {
                    let (tracks, centre) = match rotation {
                        Some((camera, rotation)) => {
                            let pair = PairRotation::new(rotation, self.previous_attitude.as_ref());
                            correct_tracks(camera, &pair, &self.tracks, &mut self.corrected);
                            let [cx, cy] = camera.principal_point_px;
                            (&self.corrected, [cx as f32, cy as f32])
                        }
                        None => (
                            &self.tracks,
                            [(size.0 as f32 - 1.0) * 0.5, (size.1 as f32 - 1.0) * 0.5],
                        ),
                    };
                    measurement.consistent = tracked;
                    let first = self
                        .estimator
                        .estimate(tracks, centre, dt_s)
                        .filter(|e| e.divergence_per_s.is_finite());
                    self.last_estimate = match (&mut self.consistency, first) {
                        (Some(consistency), Some(first)) => {
                            let frame = PairFrame {
                                tracks,
                                centre,
                                t_s,
                                dt_s,
                            };
                            let (min_tracks, method) =
                                (self.config.min_tracks, &self.config.divergence);
                            let checked = Checked {
                                estimator: &mut self.estimator,
                                consistency,
                                min_tracks,
                                form: ratio_form(method),
                            };
                            checked.estimate(&frame, first, &mut measurement)
                        }
                        (_, first) => first,
                    };
                    match self.last_estimate {
                        Some(estimate) => {
                            measurement.divergence_per_s = Some(estimate.divergence_per_s);
                            measurement.quality = Quality::Good;
                        }
                        None => {
                            measurement.uncertainty_per_s = None;
                            measurement.quality = Quality::EstimateFailed;
                        }
                    }
                }
            }
        }

        if let Some(consistency) = &mut self.consistency {
            consistency.end_frame();
        }

        // Detect on this frame, for tracking into the next one.
        let Some(level0) = self.current.level(0) else {
            debug_assert!(false, "a built pyramid has its full-resolution level");
            return Ok(measurement);
        };
        // Corners on the frame as it is (pre-smoothing would weaken them).
        let detect_on = if smooth { frame } else { level0 };
        let found = self.detector.detect(detect_on).len();
        self.previous_textureless = found < self.config.min_corners
            && (self.detector.at_min_threshold() || low_contrast(&self.current, &self.config));
        core::mem::swap(&mut self.previous, &mut self.current);
        self.previous_attitude = rotation.and_then(|(_, rotation)| rotation.attitude);
        self.previous_t_s = Some(t_s);
        self.frame_size = Some(size);
        self.previous_dithered = dithered;
        self.smoothing = smooth;
        Ok(measurement)
    }

    /// Forgets the sequence (time, frame size, previous frame and
    /// threshold state) but keeps the buffers.
    pub fn reset(&mut self) {
        self.detector.reset();
        self.estimator.reset();
        if let Some(consistency) = &mut self.consistency {
            consistency.reset();
        }
        self.tracks.clear();
        self.corrected.clear();
        self.previous_attitude = None;
        self.last_estimate = None;
        self.previous_t_s = None;
        self.frame_size = None;
        self.previous_textureless = false;
        self.previous_dithered = false;
        self.smoothing = true;
    }

    /// The tracks of the last frame pair, in image pixels (empty on a
    /// first frame).
    pub fn tracks(&self) -> &[Track] {
        &self.tracks
    }

    /// The last frame pair's tracks on the virtual camera, as the estimator
    /// saw them (set by [`Pipeline::process_rotated`] only).
    pub fn corrected_tracks(&self) -> &[Track] {
        &self.corrected
    }

    /// The corners detected on the last frame (to be tracked into the
    /// next).
    pub fn corners(&self) -> &[Corner] {
        self.detector.corners()
    }

    /// Sets a prediction of the next frame's divergence (1/s) from the
    /// caller's estimator (e.g. the EKF's `Vz / Z`), used by the
    /// consistency check in place of the recent history for that frame
    /// only; ignored without [`PipelineConfig::consistency`].
    pub fn set_divergence_prior(&mut self, divergence_per_s: Option<f64>) {
        if let Some(consistency) = &mut self.consistency {
            consistency.set_prior(divergence_per_s);
        }
    }

    /// The FAST threshold the next frame will use (gray levels).
    pub fn fast_threshold(&self) -> u8 {
        self.detector.threshold()
    }

    /// The full divergence estimate of the last frame pair (with the flow
    /// field for [`DivergenceMethod::FlowFit`]).
    pub fn last_estimate(&self) -> Option<&DivergenceEstimate> {
        self.last_estimate.as_ref()
    }
}

/// One frame pair's tracks as the estimator sees them.
struct PairFrame<'a> {
    tracks: &'a [Track],
    centre: [f32; 2],
    t_s: f64,
    dt_s: f64,
}

/// The estimator with the consistency checks of [`crate::consistency`].
struct Checked<'a> {
    estimator: &'a mut DivergenceEstimator,
    consistency: &'a mut Consistency,
    min_tracks: usize,
    form: RatioForm,
}

impl Checked<'_> {
    /// The frame's divergence after the track consensus and the history
    /// gate, from its `first` estimate on every track; fills the
    /// measurement's `consistent` and `uncertainty_per_s`. `None` when the
    /// gate rejects the frame.
    fn estimate(
        self,
        frame: &PairFrame<'_>,
        first: DivergenceEstimate,
        measurement: &mut Measurement,
    ) -> Option<DivergenceEstimate> {
        let prediction = self.consistency.prediction(frame.t_s);
        let consensus = self.consistency.consensus(
            frame.tracks,
            first.divergence_per_s,
            prediction,
            frame.dt_s,
            self.form,
        );
        let mut estimate = Some(first);
        if let Some(consensus) = consensus.filter(|c| c.kept >= self.min_tracks) {
            // A few dropped tracks barely move the median: re-estimate only
            // when a tenth of them or more were dropped.
            if (consensus.kept as f64) < REESTIMATE_BELOW * measurement.tracked as f64 {
                estimate = self
                    .estimator
                    .estimate(self.consistency.kept(), frame.centre, frame.dt_s)
                    .filter(|e| e.divergence_per_s.is_finite());
            }
            measurement.consistent = consensus.kept;
            measurement.uncertainty_per_s =
                Some(consensus.uncertainty_per_s(frame.dt_s)).filter(|u| u.is_finite());
        }
        let estimate = estimate?;
        let verdict = self
            .consistency
            .judge(frame.t_s, estimate.divergence_per_s, prediction);
        (verdict != Verdict::Rejected).then_some(estimate)
    }
}

/// The pair ratio the estimator of `method` uses (the flow fit's affine
/// model is read as Eq. 14).
fn ratio_form(method: &DivergenceMethod) -> RatioForm {
    match method {
        DivergenceMethod::PairsMean(config) => config.form,
        DivergenceMethod::Robust(config) => config.form,
        DivergenceMethod::FlowFit(_) => RatioForm::Eq14,
    }
}

/// True when the coarsest level's gray range is at most the lowest FAST
/// threshold: no segment test can pass anywhere.
fn low_contrast(pyramid: &Pyramid, config: &PipelineConfig) -> bool {
    let floor = config
        .fast
        .adaptive
        .map_or(config.fast.threshold, |a| a.min_threshold);
    let Some(level) = pyramid.level(pyramid.levels().saturating_sub(1)) else {
        debug_assert!(false, "a built pyramid has at least one level");
        return true;
    };
    let (min, max) = level
        .data()
        .iter()
        .fold((u8::MAX, u8::MIN), |(lo, hi), &p| (lo.min(p), hi.max(p)));
    max.saturating_sub(min) <= floor
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::GrayBuffer;
    use crate::fast::{AdaptiveThreshold, MAX_GRID_CELLS_PER_SIDE};
    use crate::synthetic::{Texture, render};

    const W: usize = 160;
    const H: usize = 120;

    #[test]
    fn first_frame_then_measurements() {
        let texture = Texture::new(1);
        let mut pipeline = Pipeline::new(PipelineConfig::default()).unwrap();
        let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
        let m = pipeline.process(a.view(), 10.0).unwrap();
        assert_eq!(m.quality, Quality::FirstFrame);
        assert_eq!((m.dt_s, m.corners, m.tracked), (0.0, 0, 0));
        assert!(m.divergence_per_s.is_none());
        assert_eq!(pipeline.corners().len(), 50);
        let b = render(&texture, W, H, 1.01, [0.0, 0.0]);
        let m = pipeline.process(b.view(), 10.05).unwrap();
        assert_eq!(m.quality, Quality::Good, "{}", m.quality.reason());
        assert!((m.dt_s - 0.05).abs() < 1e-12);
        assert_eq!(m.corners, 50);
        assert!(m.tracked >= 40, "{m:?}");
        let d = m.divergence_per_s.unwrap();
        assert!((d - (1.0 - 1.01) / 0.05).abs() < 0.02, "{d}");
        assert!(pipeline.last_estimate().unwrap().samples > 500);
    }

    /// A level pinhole camera with no rotation: the derotated chain
    /// measures what the plain one does.
    #[test]
    fn an_unrotated_pinhole_camera_measures_as_the_plain_chain() {
        let texture = Texture::new(1);
        let camera = crate::CameraModel::from_hfov(W, H, 60f64.to_radians()).unwrap();
        let config = PipelineConfig {
            camera: Some(camera),
            ..PipelineConfig::default()
        };
        let mut rotated = Pipeline::new(config).unwrap();
        let mut plain = Pipeline::new(PipelineConfig::default()).unwrap();
        let level = FrameRotation::default();
        let mut measured = 0;
        for (k, scale) in [1.0, 1.01, 1.0201].into_iter().enumerate() {
            let frame = render(&texture, W, H, scale, [0.0, 0.0]);
            let t_s = 0.05 * k as f64;
            let got = rotated.process_rotated(frame.view(), t_s, &level).unwrap();
            let want = plain.process(frame.view(), t_s).unwrap();
            assert_eq!(got.quality, want.quality);
            if let (Some(x), Some(y)) = (got.divergence_per_s, want.divergence_per_s) {
                assert!((x - y).abs() < 1e-3, "{x} vs {y}");
                measured += 1;
            }
        }
        assert_eq!(measured, 2);
    }

    #[test]
    fn the_unfiltered_chain_has_no_smoothing_and_no_consistency() {
        let unfiltered = PipelineConfig::unfiltered();
        assert_eq!(unfiltered.presmoothing, Presmoothing::None);
        assert!(unfiltered.consistency.is_none());
        assert!(PipelineConfig::default().consistency.is_some());
        assert!(!unfiltered.lk.interpolation_correction);
        assert!(PipelineConfig::default().lk.interpolation_correction);
        let corrected = LkConfig {
            interpolation_correction: true,
            ..unfiltered.lk
        };
        assert_eq!(corrected, PipelineConfig::default().lk);
    }

    #[test]
    fn errors_leave_the_state_unchanged() {
        let texture = Texture::new(2);
        let mut pipeline = Pipeline::new(PipelineConfig::default()).unwrap();
        let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
        pipeline.process(a.view(), 1.0).unwrap();
        assert_eq!(
            pipeline.process(a.view(), 1.0),
            Err(VisionError::NonIncreasingTime {
                previous_s: 1.0,
                t_s: 1.0
            })
        );
        assert!(matches!(
            pipeline.process(a.view(), f64::NAN),
            Err(VisionError::NonFiniteTime { .. })
        ));
        let small = render(&texture, 80, 60, 1.0, [0.0, 0.0]);
        assert_eq!(
            pipeline.process(small.view(), 2.0),
            Err(VisionError::FrameSizeChanged {
                expected: (W, H),
                got: (80, 60)
            })
        );
        let m = pipeline.process(a.view(), 1.1).unwrap();
        assert_eq!(m.quality, Quality::Good);
        assert!(m.divergence_per_s.unwrap().abs() < 0.01);
        // After a reset a new size is fine.
        pipeline.reset();
        let m = pipeline.process(small.view(), 0.5).unwrap();
        assert_eq!(m.quality, Quality::FirstFrame);
    }

    #[test]
    fn blank_frames_are_textureless_not_errors() {
        let blank = GrayBuffer::new(W, H).unwrap();
        let mut pipeline = Pipeline::new(PipelineConfig::default()).unwrap();
        for k in 0..4 {
            let m = pipeline.process(blank.view(), f64::from(k) * 0.1).unwrap();
            assert!(m.divergence_per_s.is_none());
            if k > 0 {
                assert_eq!(m.quality, Quality::Textureless, "{}", m.quality.reason());
                assert_eq!(m.quality.reason(), "textureless image");
            }
        }
    }

    #[test]
    fn tiny_frames_do_not_panic() {
        let mut pipeline = Pipeline::new(PipelineConfig::default()).unwrap();
        for (k, (w, h)) in [(1usize, 1usize), (3, 2), (9, 9)].iter().enumerate() {
            pipeline.reset();
            let frame = GrayBuffer::new(*w, *h).unwrap();
            pipeline.process(frame.view(), k as f64).unwrap();
            let m = pipeline.process(frame.view(), k as f64 + 1.0).unwrap();
            assert!(m.divergence_per_s.is_none());
        }
    }

    #[test]
    fn vanishing_dt_gives_no_infinite_divergence() {
        let texture = Texture::new(9);
        let mut pipeline = Pipeline::new(PipelineConfig::default()).unwrap();
        let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
        let b = render(&texture, W, H, 1.05, [0.0, 0.0]);
        pipeline.process(a.view(), 0.0).unwrap();
        let m = pipeline.process(b.view(), 1e-310).unwrap();
        assert!(m.divergence_per_s.is_none_or(f64::is_finite), "{m:?}");
    }

    #[test]
    fn out_of_range_settings_are_refused_not_rewritten() {
        let refused = |config: PipelineConfig| match Pipeline::new(config) {
            Err(VisionError::InvalidConfig { parameter, .. }) => Some(parameter),
            _ => None,
        };
        let base = PipelineConfig::default();
        let lk = |lk: LkConfig| PipelineConfig { lk, ..base };
        let fast = |fast: FastConfig| PipelineConfig { fast, ..base };
        let cases = [
            (
                lk(LkConfig {
                    window_size: 10,
                    ..base.lk
                }),
                "LkConfig.window_size",
            ),
            (
                lk(LkConfig {
                    window_size: 65,
                    ..base.lk
                }),
                "LkConfig.window_size",
            ),
            (
                lk(LkConfig {
                    levels: 0,
                    ..base.lk
                }),
                "LkConfig.levels",
            ),
            (
                lk(LkConfig {
                    levels: 1000,
                    ..base.lk
                }),
                "LkConfig.levels",
            ),
            (
                lk(LkConfig {
                    max_iterations: 0,
                    ..base.lk
                }),
                "LkConfig.max_iterations",
            ),
            (
                lk(LkConfig {
                    epsilon_px: f32::NAN,
                    ..base.lk
                }),
                "LkConfig.epsilon_px",
            ),
            (
                lk(LkConfig {
                    min_eigenvalue: -1.0,
                    ..base.lk
                }),
                "LkConfig.min_eigenvalue",
            ),
            (
                lk(LkConfig {
                    forward_backward_threshold_px: Some(f32::NAN),
                    ..base.lk
                }),
                "LkConfig.forward_backward_threshold_px",
            ),
            (
                lk(LkConfig {
                    min_correlation: Some(1.5),
                    ..base.lk
                }),
                "LkConfig.min_correlation",
            ),
            (
                fast(FastConfig {
                    threshold: 0,
                    ..base.fast
                }),
                "FastConfig.threshold",
            ),
            (
                fast(FastConfig {
                    threshold: 61,
                    ..base.fast
                }),
                "FastConfig.threshold",
            ),
            (
                fast(FastConfig {
                    border_px: 2,
                    ..base.fast
                }),
                "FastConfig.border_px",
            ),
            (
                fast(FastConfig {
                    min_distance_px: f32::NAN,
                    ..base.fast
                }),
                "FastConfig.min_distance_px",
            ),
            (
                fast(FastConfig {
                    max_corners: 0,
                    ..base.fast
                }),
                "FastConfig.max_corners",
            ),
            (
                fast(FastConfig {
                    grid_cols: 65,
                    ..base.fast
                }),
                "FastConfig.grid_cols",
            ),
            (
                fast(FastConfig {
                    grid_rows: 0,
                    ..base.fast
                }),
                "FastConfig.grid_rows",
            ),
            (
                fast(FastConfig {
                    adaptive: Some(AdaptiveThreshold {
                        min_threshold: 0,
                        ..AdaptiveThreshold::default()
                    }),
                    ..base.fast
                }),
                "AdaptiveThreshold.min_threshold",
            ),
            (
                PipelineConfig {
                    divergence: DivergenceMethod::Robust(crate::RobustConfig {
                        max_pairs: 0,
                        ..crate::RobustConfig::default()
                    }),
                    ..base
                },
                "RobustConfig.max_pairs",
            ),
            (
                PipelineConfig {
                    divergence: DivergenceMethod::FlowFit(crate::FlowFitConfig {
                        min_inliers: 2,
                        ..crate::FlowFitConfig::default()
                    }),
                    ..base
                },
                "FlowFitConfig.min_inliers",
            ),
            (
                PipelineConfig {
                    min_corners: 0,
                    ..base
                },
                "PipelineConfig.min_corners",
            ),
            (
                PipelineConfig {
                    min_tracks: 0,
                    ..base
                },
                "PipelineConfig.min_tracks",
            ),
        ];
        for (config, parameter) in cases {
            assert_eq!(refused(config), Some(parameter));
        }
        let message = Pipeline::new(lk(LkConfig {
            window_size: 10,
            ..base.lk
        }))
        .unwrap_err()
        .to_string();
        assert_eq!(
            message,
            "invalid setting LkConfig.window_size = 10 (expected odd, 3..=63)"
        );
    }

    #[test]
    fn extreme_valid_settings_do_not_panic() {
        let config = PipelineConfig {
            fast: FastConfig {
                border_px: 1000,
                min_distance_px: 0.0,
                max_corners: usize::MAX,
                grid_cols: MAX_GRID_CELLS_PER_SIDE,
                grid_rows: 1,
                ..FastConfig::default()
            },
            lk: LkConfig {
                window_size: crate::lk::MAX_WINDOW_SIZE,
                levels: crate::pyramid::MAX_LEVELS,
                max_iterations: 1,
                epsilon_px: 0.0,
                coarse_epsilon_px: 0.0,
                min_eigenvalue: 0.0,
                min_eigenvalue_isotropic: 0.0,
                forward_backward_threshold_px: Some(0.0),
                backward_from_start: false,
                min_correlation: Some(-1.0),
                interpolation_correction: true,
            },
            min_corners: 1,
            min_tracks: 1,
            ..PipelineConfig::default()
        };
        let texture = Texture::new(8);
        for border in [1000, 3] {
            let mut config = config;
            config.fast.border_px = border;
            let mut pipeline = Pipeline::new(config).unwrap();
            for k in 0..3 {
                let frame = render(&texture, 64, 48, 1.0 + 0.01 * f64::from(k), [0.0, 0.0]);
                pipeline.process(frame.view(), f64::from(k)).unwrap();
            }
        }
    }

    /// Dark, low-contrast ground: a fifth of the usual contrast, around gray 40.
    #[test]
    fn adaptive_threshold_finds_corners_on_low_contrast_ground() {
        let texture = Texture::new(3).with_contrast(40.0, 0.2);
        let run = |fast: FastConfig| {
            let mut pipeline = Pipeline::new(PipelineConfig {
                fast,
                ..PipelineConfig::default()
            })
            .unwrap();
            let mut last = None;
            for k in 0..12 {
                let t = f64::from(k) / 30.0;
                let frame = render(&texture, W, H, 1.0 + 0.01 * f64::from(k), [0.0, 0.0]);
                last = Some(pipeline.process(frame.view(), t).unwrap());
            }
            last.unwrap()
        };
        let adaptive = run(FastConfig::default());
        let fixed = run(FastConfig {
            adaptive: None,
            ..FastConfig::default()
        });
        assert_eq!(adaptive.quality, Quality::Good, "{adaptive:?}");
        assert!(adaptive.corners >= 30, "{adaptive:?}");
        assert!(fixed.corners < 8, "{fixed:?}");
        assert_ne!(fixed.quality, Quality::Good);
        let a = AdaptiveThreshold::default();
        assert!(a.min_threshold <= 10);
    }

    /// Flat gray frames with independent pixel noise (σ ≈ 2 gray levels):
    /// the threshold drops to its floor and FAST finds corners on the
    /// noise, but the tracks do not pass the forward–backward check.
    #[test]
    fn pure_noise_gives_no_divergence() {
        let mut rng = crate::rng::SeededRng::new(17);
        let mut pipeline = Pipeline::new(PipelineConfig::default()).unwrap();
        let mut frame = GrayBuffer::new(W, H).unwrap();
        let mut most_tracked = 0;
        let mut most_corners = 0;
        for k in 0..10 {
            for p in frame.as_mut_slice() {
                // Sum of 4 uniform 0..=3: mean 6, σ ≈ 2.2.
                let noise: u32 = (0..4).map(|_| rng.next_below(4)).sum();
                *p = 94 + noise as u8;
            }
            let m = pipeline.process(frame.view(), f64::from(k) / 30.0).unwrap();
            most_corners = most_corners.max(m.corners);
            most_tracked = most_tracked.max(m.tracked);
            assert_ne!(m.quality, Quality::Good, "frame {k}: {m:?}");
        }
        assert!(most_corners >= 40, "{most_corners}");
        assert!(most_tracked <= 5, "{most_tracked}");
    }

    #[cfg(feature = "serde")]
    #[test]
    fn configs_deserialize_from_partial_documents() {
        let config: PipelineConfig = serde_json::from_str(
            r#"{"min_tracks": 12,
                "lk": {"window_size": 9},
                "fast": {"adaptive": null},
                "divergence": {"method": "robust", "statistic": {"trimmed_mean": {"trim_fraction": 0.25}}}}"#,
        )
        .unwrap();
        let expected = PipelineConfig {
            min_tracks: 12,
            lk: LkConfig {
                window_size: 9,
                ..LkConfig::default()
            },
            fast: FastConfig {
                adaptive: None,
                ..FastConfig::default()
            },
            divergence: DivergenceMethod::Robust(crate::RobustConfig {
                statistic: crate::RobustStatistic::TrimmedMean {
                    trim_fraction: 0.25,
                },
                ..crate::RobustConfig::default()
            }),
            ..PipelineConfig::default()
        };
        assert_eq!(config, expected);
        let round_trip: PipelineConfig =
            serde_json::from_str(&serde_json::to_string(&expected).unwrap()).unwrap();
        assert_eq!(round_trip, expected);
        let typo = serde_json::from_str::<PipelineConfig>(r#"{"lk": {"window": 9}}"#);
        assert!(
            typo.unwrap_err()
                .to_string()
                .contains("unknown field `window`")
        );
        // Deserializing does not validate: the constructor does.
        let bad: PipelineConfig = serde_json::from_str(r#"{"lk": {"levels": 0}}"#).unwrap();
        assert!(Pipeline::new(bad).is_err());
    }
}
