//! Pyramidal Lucas–Kanade point tracking (Bouguet 2000), with
//! forward–backward checking.
//!
//! **Model.** A window of `window_size × window_size` pixels around a point
//! of the previous frame `I` is matched in the current frame `J` by the
//! displacement `v` minimising `Σ (I(x) − J(x + v))²`. Gauss–Newton from
//! the coarsest pyramid level to the finest: at each level the gradient
//! matrix `G = Σ ∇I ∇Iᵀ` of the template window is computed once (Bouguet's
//! inverse-compositional form), then `v += G⁻¹ Σ ∇I (I − J(x + v))` until
//! the step is below `epsilon_px` or `max_iterations` are done; the result,
//! doubled, seeds the next finer level.
//!
//! **Sampling.** Windows are sampled at subpixel positions by bilinear
//! interpolation in fixed point, as OpenCV does: the weights are integers in
//! 1/256 (positions quantised to 1/256 px), interpolated intensities keep 3
//! fractional bits in an `i16`, and the window sums are exact integer sums;
//! only the 2×2 solve is in floating point. The template's gradient is the
//! central difference of its own interpolated samples. Samples falling
//! outside the image take the nearest edge pixel (clamping), so a corner
//! whose window leaves the image is still tracked, as OpenCV does (kornia
//! drops them). Window rows are stored `n + 3` cells apart (the template's
//! `n + 2` columns and one more), the padding cells having zero gradient,
//! so that every window sum is one flat loop over the whole window rather
//! than a short loop per row. The kernels run on 128-bit vectors (`vector`
//! and `sums`, through the `wide` crate: SSE2, NEON or plain arrays, no
//! `unsafe`): windows inside the image are interpolated 16 cells at a time
//! straight from it (a grid on source pixels, as the full-resolution
//! template of an integer corner, is copied and scaled instead: the same
//! values), and each Gauss–Newton iteration samples the matched
//! window and sums its mismatch in one pass (for windows 9–12 wide,
//! `narrow`, as 8-cell heads and paired 4-cell tails). Results are
//! bit-identical to the plain loops (tested).
//!
//! **Units and frames.** Positions are in level-0 pixels, `(0, 0)` the
//! centre of the top-left pixel, `x` right and `y` down. `residual` is the
//! mean absolute intensity difference over the window at the last iterate
//! (gray levels).
//! `levels` counts pyramid levels including full resolution (`3` is
//! OpenCV's `maxLevel = 2`).
//!
//! **Rejection.** A window whose smallest eigenvalue of `G / N` (N = window
//! pixel count, gradients in gray levels per pixel) is below
//! `min_eigenvalue` has too little texture to be tracked (`Lost`), unless
//! the window is isotropic (smallest eigenvalue at least
//! [`MIN_EIGENVALUE_RATIO`] of the largest) and its smallest eigenvalue
//! reaches the lower `min_eigenvalue_isotropic`. With a
//! forward–backward threshold, each tracked point is tracked back from the
//! current frame to the previous one, and the track is rejected
//! (`ForwardBackwardFailed`) when it does not land within that many pixels
//! of where it started. By default (`backward_from_start`) the backward
//! track runs at full resolution only, starting from the original point: a
//! third of the cost of a second pyramidal track, and still failing when
//! the forward match is wrong. Before it, a forward match whose window's
//! zero-mean normalised cross-correlation with the template is below
//! `min_correlation` is rejected (`Uncorrelated`): on flat ground with pixel
//! noise, where FAST at a low threshold fires on the noise, a noise-on-noise
//! match can return near its start and pass the level-0 backward track.
//!
//! **Interpolation bias.** A window interpolated at fraction `f` of a pixel
//! lags: bilinear weights `(1 − f, f)` reproduce a frequency `ω` with the
//! phase `arg(1 − f + f·e^(iω)) < ω f` for `f < ½`, so the window stands
//! for the image at `n + f − λ(f)`, with `λ ≈ k·sin 2πf` (odd, period 1,
//! `λ(f + ½) ≈ −λ(f)`; k ≈ 0.005–0.025 px on rendered ground, the sharper
//! the frame the larger). Plain LK thus overshoots every sub-pixel
//! displacement δ towards the half pixel by `λ(frac δ)`. When the whole
//! frame moves by about the same fraction (a slow drift, a high frame
//! rate), the differences between displacements, which carry the
//! divergence, come out scaled by `1 + 2πk·cos 2πδ`: up to +10 % at 60 fps.
//! Keys' bicubic interpolation lags as much; pre-smoothing the frames
//! lowers k but costs a pass over the image. With
//! [`LkConfig::interpolation_correction`] (the default) the backward track
//! runs from `to + (½, ½)` to `from + (½, ½)`: its template, interpolated
//! at `frac δ + ½`, lags by `−λ`, so it lands `2λ` off its start, and half
//! of that is taken from `to`. What remains is second order (about
//! `2πk·λ`, a tenth of the bias), and the check still rejects wrong
//! matches. No extra track is run; the backward track, which used to start
//! on its solution, now starts `2λ` from it and needs about one more
//! iteration (+4 % instructions per 320×240 frame).

mod narrow;
mod sampling;
mod sums;
mod vector;
mod window;

use alloc::vec::Vec;

use crate::error::require;
use crate::{Pyramid, VisionError};
pub use sampling::sample_patch;
use sampling::{grid, sample_fixed, staging_len};
use sums::{gradient_moments, mismatch};
use vector::{BLOCK, MAX_BLOCKS, RowMask, sample_mismatch};
use window::{window_len, window_mask, window_stats};

/// Slack after the window arrays: the fused iteration reads whole vector
/// blocks of the last row.
const ROW_SLACK: usize = MAX_BLOCKS * BLOCK;

/// Bilinear weights are integers summing to `1 << WEIGHT_BITS` (position
/// quantised to 1/256 px): `255 · 256` still fits a `u16`.
const WEIGHT_BITS: u32 = 8;

/// Interpolated intensities keep this many fractional bits (`i16`, at most
/// `255 · 8 = 2040`).
const VALUE_FRACTION_BITS: u32 = 3;

/// Interpolated intensity units per gray level.
const VALUE_SCALE: f64 = (1u32 << VALUE_FRACTION_BITS) as f64;

/// Gradient units per gray level per pixel: central differences are not
/// halved.
const GRADIENT_SCALE: f64 = 2.0 * VALUE_SCALE;

/// Ratio of the smallest to the largest eigenvalue of `G` above which a
/// window counts as isotropic (see [`LkConfig::min_eigenvalue_isotropic`]).
pub const MIN_EIGENVALUE_RATIO: f32 = 0.1;

/// Largest window side accepted (pixels).
pub const MAX_WINDOW_SIZE: usize = 63;

/// Lucas–Kanade settings.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct LkConfig {
    /// Side of the square window (pixels, odd, `3..=MAX_WINDOW_SIZE`).
    pub window_size: usize,
    /// Pyramid levels used, including full resolution (at least 1).
    pub levels: usize,
    /// Gauss–Newton iterations per level at most.
    pub max_iterations: usize,
    /// Stop when an update is shorter than this (pixels of the level).
    pub epsilon_px: f32,
    /// Stop at the coarser levels when an update is shorter than this
    /// (pixels of the level; never below `epsilon_px`): they only seed the
    /// next finer level, which refines anyway.
    pub coarse_epsilon_px: f32,
    /// Smallest accepted eigenvalue of `G / N` ((gray levels / pixel)²).
    pub min_eigenvalue: f32,
    /// Smaller accepted eigenvalue for isotropic windows (smallest
    /// eigenvalue at least [`MIN_EIGENVALUE_RATIO`] of the largest), as on
    /// smooth low-contrast ground; an edge, whose window slides along
    /// itself (the aperture problem), still needs `min_eigenvalue`.
    pub min_eigenvalue_isotropic: f32,
    /// Forward–backward threshold (level-0 pixels); `None` disables the
    /// check.
    pub forward_backward_threshold_px: Option<f32>,
    /// Run the backward track at full resolution only, starting from the
    /// forward track's starting point (a third of the cost of a full
    /// pyramidal backward track). A wrong forward match still fails: the
    /// template taken at the wrong place does not settle back on the
    /// starting point. `false` re-tracks backward through the whole pyramid
    /// from scratch, as usually done with OpenCV.
    pub backward_from_start: bool,
    /// Smallest accepted zero-mean normalised cross-correlation between the
    /// template and the matched window at full resolution (−1 to 1);
    /// `None` disables the check. Rejects matches of noise to noise, which
    /// the level-0 backward track alone can let through.
    pub min_correlation: Option<f32>,
    /// Remove the interpolation bias with the backward track (see
    /// "Interpolation bias" in the module docs): the backward track runs
    /// half a pixel off, from `to + (½, ½)` to `from + (½, ½)`, and half of
    /// where it lands off that point is taken from `to`. No extra track
    /// (about one more backward iteration); needs the forward–backward
    /// check (`forward_backward_threshold_px`).
    pub interpolation_correction: bool,
}

impl LkConfig {
    /// Checks every setting: an odd window of `3..=MAX_WINDOW_SIZE`,
    /// `1..=pyramid::MAX_LEVELS` levels, at least one iteration (the
    /// residual and the correlation check are computed on the last
    /// iterate's window), finite non-negative tolerances and eigenvalue
    /// bounds, a finite non-negative forward–backward threshold and a
    /// correlation bound in `[−1, 1]`.
    pub fn validate(&self) -> Result<(), VisionError> {
        let window = self.window_size;
        require(
            (3..=MAX_WINDOW_SIZE).contains(&window) && window % 2 == 1,
            "LkConfig.window_size",
            window as f64,
            "odd, 3..=63",
        )?;
        require(
            (1..=crate::pyramid::MAX_LEVELS).contains(&self.levels),
            "LkConfig.levels",
            self.levels as f64,
            "1..=16",
        )?;
        require(
            self.max_iterations >= 1,
            "LkConfig.max_iterations",
            self.max_iterations as f64,
            "at least 1",
        )?;
        let non_negative = |value: f32| value.is_finite() && value >= 0.0;
        for (parameter, value) in [
            ("LkConfig.epsilon_px", self.epsilon_px),
            ("LkConfig.coarse_epsilon_px", self.coarse_epsilon_px),
            ("LkConfig.min_eigenvalue", self.min_eigenvalue),
            (
                "LkConfig.min_eigenvalue_isotropic",
                self.min_eigenvalue_isotropic,
            ),
        ] {
            require(
                non_negative(value),
                parameter,
                f64::from(value),
                "finite, ≥ 0",
            )?;
        }
        if let Some(threshold) = self.forward_backward_threshold_px {
            require(
                non_negative(threshold),
                "LkConfig.forward_backward_threshold_px",
                f64::from(threshold),
                "finite, ≥ 0",
            )?;
        }
        if let Some(correlation) = self.min_correlation {
            require(
                (-1.0..=1.0).contains(&correlation),
                "LkConfig.min_correlation",
                f64::from(correlation),
                "-1..=1",
            )?;
        }
        Ok(())
    }
}

impl Default for LkConfig {
    /// 11×11 window, 3 levels, 10 iterations, ε = 0.01 px (0.03 px at the
    /// coarser levels), minimum eigenvalue 0.5 (gray/px)², or 0.02 for
    /// isotropic windows, correlation at least 0.5, forward–backward
    /// threshold 0.5 px with the backward track started from the starting
    /// point. Smooth low-contrast ground (±8 gray levels) has isotropic
    /// windows with eigenvalues around 0.1 that track well without noise;
    /// edges of the same strength (a checkerboard's) do not, because the
    /// window slides along them, so they keep the 0.5 bound. With noise,
    /// the correlation and forward–backward checks do the rejecting.
    fn default() -> Self {
        Self {
            window_size: 11,
            levels: 3,
            max_iterations: 10,
            epsilon_px: 0.01,
            coarse_epsilon_px: 0.03,
            min_eigenvalue: 0.5,
            min_eigenvalue_isotropic: 0.02,
            forward_backward_threshold_px: Some(0.5),
            backward_from_start: true,
            min_correlation: Some(0.5),
            interpolation_correction: true,
        }
    }
}

/// Outcome of tracking one point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TrackStatus {
    /// The last update at full resolution was below `epsilon_px`.
    Converged,
    /// `max_iterations` ran out at full resolution; the position is the
    /// last estimate and is still used (as OpenCV does).
    MaxIterations,
    /// The window has too little texture (small eigenvalue) or the solution
    /// became non-finite.
    Lost,
    /// The point left the image.
    OutOfImage,
    /// Tracking back did not return to the starting point.
    ForwardBackwardFailed,
    /// The matched window does not correlate with the template (below
    /// `min_correlation`): a match of noise.
    Uncorrelated,
}

impl TrackStatus {
    /// True for the statuses whose position can be used.
    pub fn is_tracked(self) -> bool {
        matches!(self, Self::Converged | Self::MaxIterations)
    }

    /// A short description.
    pub fn reason(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::MaxIterations => "iteration limit reached",
            Self::Lost => "too little texture in the window",
            Self::OutOfImage => "left the image",
            Self::ForwardBackwardFailed => "forward-backward check failed",
            Self::Uncorrelated => "matched window does not correlate with the template",
        }
    }
}

/// One tracked point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Track {
    /// Position in the previous frame (pixels).
    pub from: [f32; 2],
    /// Position found in the current frame (pixels; meaningful only when
    /// `status.is_tracked()`).
    pub to: [f32; 2],
    /// Outcome.
    pub status: TrackStatus,
    /// Mean absolute intensity difference over the window at the last
    /// iterate (gray levels).
    pub residual: f32,
}

impl Track {
    /// True when the position can be used.
    pub fn is_tracked(&self) -> bool {
        self.status.is_tracked()
    }
}

/// Pyramidal Lucas–Kanade tracker owning its window buffers.
///
/// # Examples
///
/// ```
/// use looming_vision::synthetic::{Texture, render};
/// use looming_vision::{LkConfig, LkTracker, Pyramid};
///
/// let texture = Texture::new(7);
/// let previous = render(&texture, 96, 72, 1.0, [0.0, 0.0]);
/// let current = render(&texture, 96, 72, 1.0, [1.25, -0.5]);
/// let (mut p0, mut p1) = (Pyramid::new(), Pyramid::new());
/// p0.build(previous.view(), 3);
/// p1.build(current.view(), 3);
/// let mut tracker = LkTracker::new(LkConfig::default())?;
/// let mut tracks = Vec::new();
/// tracker.track(&p0, &p1, [[40.0, 30.0]], &mut tracks);
/// assert!(tracks[0].is_tracked());
/// assert!((tracks[0].to[0] - 41.25).abs() < 0.05);
/// assert!((tracks[0].to[1] - 29.5).abs() < 0.05);
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone)]
pub struct LkTracker {
    config: LkConfig,
    /// Row stride of every window array: `n + 3`, the template's `n + 2`
    /// columns and one more; in the `n × n` windows the last three columns
    /// of each row are padding with zero gradient, so that every window
    /// operation is one flat loop.
    stride: usize,
    /// All ones on the `n × n` real cells of a window, zero on padding.
    /// Its length, `n · stride` rounded up to a multiple of `window::FLAT_BLOCK`
    /// (the tail is padding too), is that of every window array.
    mask: Vec<i16>,
    /// Template with a one-pixel border, `(n + 2)` rows of `stride`, and
    /// slack for whole-block reads and writes; its interior (from cell
    /// `stride + 1`) is the window-layout template of the iterations.
    template: Vec<i16>,
    grad_x: Vec<i16>,
    grad_y: Vec<i16>,
    patch: Vec<i16>,
    /// The window's real cells in each vector block of a row.
    row_mask: RowMask,
    /// Source pixels of the grid being sampled, laid out with its stride.
    source: Vec<u8>,
}

/// Offset of the backward track's template and start with
/// [`LkConfig::interpolation_correction`] (level-0 pixels, both axes): half
/// a pixel, where the bilinear lag changes sign.
const BACKWARD_OFFSET_PX: f32 = 0.5;

/// Result of one directional tracking run.
#[derive(Debug, Clone, Copy)]
struct Solution {
    to: [f32; 2],
    status: TrackStatus,
    residual: f32,
    correlation: f32,
}

impl LkTracker {
    /// A tracker with `config`, or [`VisionError::InvalidConfig`] when a
    /// setting is out of range (see [`LkConfig::validate`]).
    pub fn new(config: LkConfig) -> Result<Self, VisionError> {
        config.validate()?;
        let n = config.window_size;
        let stride = n + 3;
        let window_len = window_len(n, stride);
        let mask = window_mask(n, stride);
        Ok(Self {
            config,
            stride,
            mask,
            // Sampling writes whole blocks (up to BLOCK cells past its
            // n + 2 rows), the gradient of cell k reads cell
            // k + 2·stride + 1, and the interior is read from cell
            // stride + 1 on in whole blocks of its last row (up to
            // ROW_SLACK cells past the window).
            template: alloc::vec![0; window_len + 2 * stride + 2 + ROW_SLACK],
            // The fused iteration reads whole blocks of the last row, up
            // to ROW_SLACK cells past the window (zero gradient there).
            grad_x: alloc::vec![0; window_len + ROW_SLACK],
            grad_y: alloc::vec![0; window_len + ROW_SLACK],
            // Written in whole blocks: up to BLOCK cells past the window.
            patch: alloc::vec![0; window_len + BLOCK],
            row_mask: RowMask::new(n),
            // Clamped source rows of the template (n + 2 rows).
            source: alloc::vec![0; staging_len(stride, n + 2)],
        })
    }

    /// The settings in use.
    pub fn config(&self) -> &LkConfig {
        &self.config
    }

    /// Tracks `points` of `previous` into `current`, replacing the contents
    /// of `tracks` with one [`Track`] per point, in order. Both pyramids must
    /// come from frames of the same size; levels beyond what both have are
    /// not used. Allocates only if `tracks` lacks capacity.
    pub fn track<P>(
        &mut self,
        previous: &Pyramid,
        current: &Pyramid,
        points: P,
        tracks: &mut Vec<Track>,
    ) where
        P: IntoIterator<Item = [f32; 2]>,
    {
        // The common window sizes get code compiled for their stride (row
        // copies of constant length, loops of known trip count); any other
        // size runs the same code with the stride read at run time.
        match self.stride {
            10 => self.track_points::<10, P>(previous, current, points, tracks),
            12 => self.track_points::<12, P>(previous, current, points, tracks),
            14 => self.track_points::<14, P>(previous, current, points, tracks),
            18 => self.track_points::<18, P>(previous, current, points, tracks),
            24 => self.track_points::<24, P>(previous, current, points, tracks),
            _ => self.track_points::<0, P>(previous, current, points, tracks),
        }
    }

    /// [`Self::track`] for windows of row stride `STRIDE` (0: `self.stride`).
    fn track_points<const STRIDE: usize, P>(
        &mut self,
        previous: &Pyramid,
        current: &Pyramid,
        points: P,
        tracks: &mut Vec<Track>,
    ) where
        P: IntoIterator<Item = [f32; 2]>,
    {
        tracks.clear();
        for from in points {
            let forward = self.solve::<STRIDE>(previous, current, from, None);
            let mut track = Track {
                from,
                to: forward.to,
                status: forward.status,
                residual: forward.residual,
            };
            if let (true, Some(min)) = (track.status.is_tracked(), self.config.min_correlation) {
                let correlated = forward.correlation >= min; // false for NaN
                if !correlated {
                    track.status = TrackStatus::Uncorrelated;
                }
            }
            if let (true, Some(threshold)) = (
                track.status.is_tracked(),
                self.config.forward_backward_threshold_px,
            ) {
                // Half a pixel off with the correction: the backward
                // windows' interpolation lag is then the forward one's
                // negated, and what the backward track finds is twice the
                // forward track's bias.
                let offset = if self.config.interpolation_correction {
                    BACKWARD_OFFSET_PX
                } else {
                    0.0
                };
                let home = [from[0] + offset, from[1] + offset];
                let template_at = [forward.to[0] + offset, forward.to[1] + offset];
                let start = self.config.backward_from_start.then_some(home);
                let backward = self.solve::<STRIDE>(current, previous, template_at, start);
                let dx = backward.to[0] - home[0];
                let dy = backward.to[1] - home[1];
                let error = libm::sqrtf(dx * dx + dy * dy);
                let within = error <= threshold; // false for NaN
                if !backward.status.is_tracked() || !within {
                    track.status = TrackStatus::ForwardBackwardFailed;
                } else if self.config.interpolation_correction {
                    track.to = [forward.to[0] - 0.5 * dx, forward.to[1] - 0.5 * dy];
                    if !inside(current, track.to) {
                        track.status = TrackStatus::OutOfImage;
                    }
                }
            }
            tracks.push(track);
        }
    }

    /// Tracks one point from `previous` to `current`: through the pyramid
    /// from a zero displacement, or, with `start`, at full resolution only
    /// from that position of `current`.
    fn solve<const STRIDE: usize>(
        &mut self,
        previous: &Pyramid,
        current: &Pyramid,
        from: [f32; 2],
        start: Option<[f32; 2]>,
    ) -> Solution {
        let mut solution = Solution {
            to: from,
            status: TrackStatus::Lost,
            residual: f32::NAN,
            correlation: f32::NAN,
        };
        let levels = match start {
            Some(_) => 1,
            None => self.config.levels,
        }
        .min(previous.levels())
        .min(current.levels());
        let (Some(base_prev), Some(base_curr)) = (previous.level(0), current.level(0)) else {
            return solution;
        };
        if base_prev.width() != base_curr.width()
            || base_prev.height() != base_curr.height()
            || !from[0].is_finite()
            || !from[1].is_finite()
        {
            return solution;
        }
        let n = if STRIDE == 0 {
            self.config.window_size
        } else {
            STRIDE - 3
        };
        let stride = if STRIDE == 0 { self.stride } else { STRIDE };
        // Window slices of a length the compiler knows for a fixed STRIDE.
        let len = window_len(n, stride);
        let config = self.config;
        // `new` sized every buffer for this window (n, stride): these
        // slices always exist.
        let mask = &self.mask[..len];
        let template = &mut self.template[..len + 2 * stride + 2 + ROW_SLACK];
        let grad_x = &mut self.grad_x[..len + ROW_SLACK];
        let grad_y = &mut self.grad_y[..len + ROW_SLACK];
        let patch = &mut self.patch[..len + BLOCK];
        let source = &mut self.source[..];
        // Rows of at most MAX_BLOCKS vector blocks are sampled and summed in
        // one pass; wider windows sample, then sum.
        let fusable = vector::blocks_per_row(stride) <= MAX_BLOCKS;
        let row_mask = self.row_mask;
        let half = (n / 2) as f32;
        let pixels = (n * n) as f64;
        // Displacement guess at the current level (pixels of that level).
        let mut guess = match start {
            Some(position) if position[0].is_finite() && position[1].is_finite() => {
                [position[0] - from[0], position[1] - from[1]]
            }
            _ => [0.0f32; 2],
        };
        for level in (0..levels).rev() {
            let (Some(image_i), Some(image_j)) = (previous.level(level), current.level(level))
            else {
                debug_assert!(false, "level {level} is below both pyramids' depth");
                return solution;
            };
            let scale = 1.0 / (1u32 << level) as f32;
            let point = [from[0] * scale, from[1] * scale];
            // Template and its gradient, once per level.
            let template_len = (n + 2) * stride;
            let corner = (point[0] - half - 1.0, point[1] - half - 1.0);
            if !sample_fixed::<STRIDE>(image_i, corner, (stride, template_len), template, source) {
                solution.status = TrackStatus::Lost;
                return solution;
            }
            let [gxx, gxy, gyy] =
                gradient_moments(template, stride, mask, (grad_x, grad_y)).map(|m| m as f64);
            let (grad_x, grad_y) = (&*grad_x, &*grad_y);
            // The template's interior in window layout: cell k of the
            // window is template cell k + stride + 1.
            let template_inner = &template[stride + 1..stride + 1 + len + ROW_SLACK];
            let determinant = gxx * gyy - gxy * gxy;
            let min_eigenvalue = 0.5 * (gxx + gyy)
                - libm::sqrt((0.25 * (gxx - gyy) * (gxx - gyy) + gxy * gxy).max(0.0));
            let min_eigenvalue_gray = min_eigenvalue / (GRADIENT_SCALE * GRADIENT_SCALE * pixels);
            let max_eigenvalue = gxx + gyy - min_eigenvalue;
            let isotropic = min_eigenvalue >= f64::from(MIN_EIGENVALUE_RATIO) * max_eigenvalue;
            // Written so that NaN fails too.
            let textured = determinant > 0.0
                && (min_eigenvalue_gray >= f64::from(config.min_eigenvalue)
                    || (isotropic
                        && min_eigenvalue_gray >= f64::from(config.min_eigenvalue_isotropic)));
            if !textured {
                solution.status = TrackStatus::Lost;
                return solution;
            }
            // step = G⁻¹ b in pixels, with G in gradient units² and b in
            // value × gradient units.
            let step_scale = GRADIENT_SCALE / VALUE_SCALE / determinant;
            let (width, height) = (image_j.width() as f32, image_j.height() as f32);
            let mut delta = [0.0f32; 2];
            let mut converged = false;
            let epsilon = if level > 0 {
                config.coarse_epsilon_px.max(config.epsilon_px)
            } else {
                config.epsilon_px
            };
            let epsilon_sq = epsilon * epsilon; // NaN: never converges
            for _ in 0..config.max_iterations {
                let target = [
                    point[0] + guess[0] + delta[0],
                    point[1] + guess[1] + delta[1],
                ];
                if !(target[0] >= -half
                    && target[1] >= -half
                    && target[0] <= width - 1.0 + half
                    && target[1] <= height - 1.0 + half)
                {
                    solution.status = TrackStatus::OutOfImage;
                    return solution;
                }
                // Sampled and summed in one pass; only the forward track's
                // final window is kept (residual).
                let corner = (target[0] - half, target[1] - half);
                let keep_patch = level == 0 && start.is_none();
                let fused = fusable.then(|| grid(image_j, corner, (stride, n), source));
                let fused = fused.flatten().and_then(|grid| {
                    let patch = keep_patch.then_some(&mut patch[..]);
                    let gradient = (grad_x, grad_y);
                    if narrow::SIDES.contains(&n) {
                        narrow::sample_mismatch(&grid, (n, stride), template_inner, gradient, patch)
                    } else {
                        let mask = &row_mask;
                        sample_mismatch(&grid, (n, stride), mask, template_inner, gradient, patch)
                    }
                });
                let (bx, by) = match fused {
                    Some(sums) => sums,
                    // Rows of more than MAX_BLOCKS blocks (or a fused pass
                    // that could not run): sample, then sum.
                    None => {
                        let cells = (stride, n * stride);
                        if !sample_fixed::<STRIDE>(image_j, corner, cells, patch, source) {
                            solution.status = TrackStatus::Lost;
                            return solution;
                        }
                        mismatch(
                            &template_inner[..len],
                            &patch[..len],
                            &grad_x[..len],
                            &grad_y[..len],
                        )
                    }
                };
                let (bx, by) = (bx as f64, by as f64);
                let step = [
                    ((gyy * bx - gxy * by) * step_scale) as f32,
                    ((gxx * by - gxy * bx) * step_scale) as f32,
                ];
                if !step[0].is_finite() || !step[1].is_finite() {
                    solution.status = TrackStatus::Lost;
                    return solution;
                }
                delta[0] += step[0];
                delta[1] += step[1];
                if step[0] * step[0] + step[1] * step[1] < epsilon_sq {
                    converged = true;
                    break;
                }
            }
            if level > 0 {
                guess = [2.0 * (guess[0] + delta[0]), 2.0 * (guess[1] + delta[1])];
            } else {
                guess = [guess[0] + delta[0], guess[1] + delta[1]];
                if start.is_none() {
                    // Only forward tracks report a residual.
                    let (residual, correlation) =
                        window_stats(&template_inner[..len], &patch[..len], mask, n);
                    solution.residual = residual;
                    solution.correlation = correlation;
                }
                solution.status = if converged {
                    TrackStatus::Converged
                } else {
                    TrackStatus::MaxIterations
                };
            }
        }
        solution.to = [from[0] + guess[0], from[1] + guess[1]];
        if !inside(current, solution.to) {
            solution.status = TrackStatus::OutOfImage;
        }
        solution
    }
}

/// True when `point` lies on the full-resolution image of `pyramid` (pixel
/// centres `0..=size − 1`; false for NaN).
fn inside(pyramid: &Pyramid, point: [f32; 2]) -> bool {
    let Some(base) = pyramid.level(0) else {
        return false;
    };
    let (width, height) = (base.width() as f32, base.height() as f32);
    point[0] >= 0.0 && point[1] >= 0.0 && point[0] <= width - 1.0 && point[1] <= height - 1.0
}

#[cfg(test)]
mod tests;
