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
//! drops them). Window rows are stored one sample longer than the window,
//! the extra column having zero gradient, so that every window operation
//! (sampling, sums) is one flat vectorised loop over the whole window
//! rather than a short loop per row.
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

use alloc::vec::Vec;

use crate::{GrayImage, Pyramid};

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

/// Largest window side accepted (pixels); larger values are clamped.
pub const MAX_WINDOW_SIZE: usize = 63;

/// Lucas–Kanade settings.
#[derive(Debug, Clone, Copy, PartialEq)]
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
/// let mut tracker = LkTracker::new(LkConfig::default());
/// let mut tracks = Vec::new();
/// tracker.track(&p0, &p1, [[40.0, 30.0]], &mut tracks);
/// assert!(tracks[0].is_tracked());
/// assert!((tracks[0].to[0] - 41.25).abs() < 0.05);
/// assert!((tracks[0].to[1] - 29.5).abs() < 0.05);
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
    /// Its length, `n · stride` rounded up to a multiple of [`FLAT_BLOCK`]
    /// (the tail is padding too), is that of every window array.
    mask: Vec<i16>,
    /// Template with a one-pixel border, `(n + 2)` rows of `stride`, and
    /// slack so that the flat gradient loop stays in bounds.
    template: Vec<i16>,
    /// Template interior in window layout.
    template_inner: Vec<i16>,
    grad_x: Vec<i16>,
    grad_y: Vec<i16>,
    patch: Vec<i16>,
    /// Source pixels of the grid being sampled, laid out with its stride.
    source: Vec<u8>,
}

/// Result of one directional tracking run.
#[derive(Debug, Clone, Copy)]
struct Solution {
    to: [f32; 2],
    status: TrackStatus,
    residual: f32,
    correlation: f32,
}

impl LkTracker {
    /// A tracker with `config` (window size forced odd and within
    /// `3..=MAX_WINDOW_SIZE`, levels within `1..=pyramid::MAX_LEVELS`).
    pub fn new(config: LkConfig) -> Self {
        let mut config = config;
        config.window_size = (config.window_size.clamp(3, MAX_WINDOW_SIZE)) | 1;
        config.levels = config.levels.clamp(1, crate::pyramid::MAX_LEVELS);
        let n = config.window_size;
        let stride = n + 3;
        let window_len = window_len(n, stride);
        let mask = (0..window_len)
            .map(|k| {
                if k / stride < n && k % stride < n {
                    -1
                } else {
                    0
                }
            })
            .collect();
        Self {
            config,
            stride,
            mask,
            // The gradient of cell k reads template[k + 2·stride + 1].
            template: alloc::vec![0; window_len + 2 * stride + 2],
            template_inner: alloc::vec![0; window_len],
            grad_x: alloc::vec![0; window_len],
            grad_y: alloc::vec![0; window_len],
            patch: alloc::vec![0; window_len],
            // A flat sampling of `len` cells reads source[len + stride].
            source: alloc::vec![0; window_len + 3 * stride + 1],
        }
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
                let start = self.config.backward_from_start.then_some(from);
                let backward = self.solve::<STRIDE>(current, previous, forward.to, start);
                let dx = backward.to[0] - from[0];
                let dy = backward.to[1] - from[1];
                let error = libm::sqrtf(dx * dx + dy * dy);
                let within = error <= threshold; // false for NaN
                if !backward.status.is_tracked() || !within {
                    track.status = TrackStatus::ForwardBackwardFailed;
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
        let (
            Some(mask),
            Some(template),
            Some(template_inner),
            Some(grad_x),
            Some(grad_y),
            Some(patch),
        ) = (
            self.mask.get(..len),
            self.template.get_mut(..len + 2 * stride + 2),
            self.template_inner.get_mut(..len),
            self.grad_x.get_mut(..len),
            self.grad_y.get_mut(..len),
            self.patch.get_mut(..len),
        )
        else {
            return solution;
        };
        let source = &mut self.source[..];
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
                return solution;
            };
            let scale = 1.0 / (1u32 << level) as f32;
            let point = [from[0] * scale, from[1] * scale];
            // Template and its gradient, once per level.
            let template_len = (n + 2) * stride;
            sample_fixed::<STRIDE>(
                image_i,
                (point[0] - half - 1.0, point[1] - half - 1.0),
                stride,
                &mut template[..template_len],
                source,
            );
            template_gradient(template, stride, mask, (grad_x, grad_y), template_inner);
            let [gxx, gxy, gyy] = moments(grad_x, grad_y).map(|m| m as f64);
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
                sample_fixed::<STRIDE>(
                    image_j,
                    (target[0] - half, target[1] - half),
                    stride,
                    patch,
                    source,
                );
                let (bx, by) = mismatch(template_inner, patch, grad_x, grad_y);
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
                    let (residual, correlation) = window_stats(template_inner, patch, mask, n);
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
        let (width, height) = (base_curr.width() as f32, base_curr.height() as f32);
        if !(solution.to[0] >= 0.0
            && solution.to[1] >= 0.0
            && solution.to[0] <= width - 1.0
            && solution.to[1] <= height - 1.0)
        {
            solution.status = TrackStatus::OutOfImage;
        }
        solution
    }
}

/// The template's central differences (not halved) and its interior, all
/// in window layout: cell `k` of the window is template cell
/// `k + stride + 1`. Padding cells get zero gradient (`mask`), so they drop
/// out of every sum; their interior value is left unmasked.
#[inline]
fn template_gradient(
    template: &[i16],
    stride: usize,
    mask: &[i16],
    (grad_x, grad_y): (&mut [i16], &mut [i16]),
    inner: &mut [i16],
) {
    let len = mask.len();
    let (Some(left), Some(right), Some(up), Some(down), Some(centre)) = (
        template.get(stride..stride + len),
        template.get(stride + 2..stride + 2 + len),
        template.get(1..1 + len),
        template.get(2 * stride + 1..2 * stride + 1 + len),
        template.get(stride + 1..stride + 1 + len),
    ) else {
        return;
    };
    for (((gx, &r), &l), &m) in grad_x.iter_mut().zip(right).zip(left).zip(mask) {
        *gx = r.wrapping_sub(l) & m;
    }
    for (((gy, &d), &u), &m) in grad_y.iter_mut().zip(down).zip(up).zip(mask) {
        *gy = d.wrapping_sub(u) & m;
    }
    if let Some(inner) = inner.get_mut(..len) {
        inner.copy_from_slice(centre);
    }
}

/// Length of the flat window arrays for an `n × n` window stored `stride`
/// apart: `n · stride` rounded up to a multiple of [`FLAT_BLOCK`].
const fn window_len(n: usize, stride: usize) -> usize {
    (n * stride).div_ceil(FLAT_BLOCK) * FLAT_BLOCK
}

/// Flat window arrays are padded to a multiple of this many cells (two SSE
/// registers of `i16`), so that their loops have no remainder.
const FLAT_BLOCK: usize = 16;

/// Products per exact `i32` partial sum: each product is at most
/// `2040 · 2040 < 2²²`, so 512 of them stay below `2³¹`.
const PRODUCTS_PER_I32_SUM: usize = 512;

/// `[Σ gx², Σ gx·gy, Σ gy²]` over the window in one pass, in exact `i32`
/// partial sums of at most [`PRODUCTS_PER_I32_SUM`] products (the whole
/// window for sides up to 21), accumulated in `i64`.
#[inline]
fn moments(grad_x: &[i16], grad_y: &[i16]) -> [i64; 3] {
    let mut total = [0i64; 3];
    for (part_x, part_y) in grad_x
        .chunks(PRODUCTS_PER_I32_SUM)
        .zip(grad_y.chunks(PRODUCTS_PER_I32_SUM))
    {
        let (mut xx, mut xy, mut yy) = (0i32, 0i32, 0i32);
        for (&gx, &gy) in part_x.iter().zip(part_y) {
            let (gx, gy) = (i32::from(gx), i32::from(gy));
            xx = xx.wrapping_add(gx.wrapping_mul(gx));
            xy = xy.wrapping_add(gx.wrapping_mul(gy));
            yy = yy.wrapping_add(gy.wrapping_mul(gy));
        }
        total[0] += i64::from(xx);
        total[1] += i64::from(xy);
        total[2] += i64::from(yy);
    }
    total
}

/// `(Σ (t − p)·gx, Σ (t − p)·gy)` over the window in one pass, with the
/// same exact partial sums as [`moments`] (`|t − p| ≤ 2040`).
#[inline]
fn mismatch(template: &[i16], patch: &[i16], grad_x: &[i16], grad_y: &[i16]) -> (i64, i64) {
    let (mut total_x, mut total_y) = (0i64, 0i64);
    let parts = template
        .chunks(PRODUCTS_PER_I32_SUM)
        .zip(patch.chunks(PRODUCTS_PER_I32_SUM))
        .zip(grad_x.chunks(PRODUCTS_PER_I32_SUM))
        .zip(grad_y.chunks(PRODUCTS_PER_I32_SUM));
    for (((t, p), gx), gy) in parts {
        let (mut sum_x, mut sum_y) = (0i32, 0i32);
        for (((&t, &p), &gx), &gy) in t.iter().zip(p).zip(gx).zip(gy) {
            // i16 × i16 → i32 products: the shape of SSE2's `pmaddwd`.
            let difference = i32::from(t.wrapping_sub(p));
            sum_x = sum_x.wrapping_add(difference.wrapping_mul(i32::from(gx)));
            sum_y = sum_y.wrapping_add(difference.wrapping_mul(i32::from(gy)));
        }
        total_x += i64::from(sum_x);
        total_y += i64::from(sum_y);
    }
    (total_x, total_y)
}

/// Mean `|t − p|` over the `n × n` real cells of a window (`mask`), in
/// gray levels, and the zero-mean normalised cross-correlation of `t` and
/// `p` (NaN when either window is flat).
fn window_stats(template: &[i16], patch: &[i16], mask: &[i16], n: usize) -> (f32, f32) {
    // Exact i32 sums over blocks of at most PRODUCTS_PER_I32_SUM cells
    // (each product below 2²²), i64 across blocks.
    let mut sums = [0i64; 6];
    let blocks = template
        .chunks(PRODUCTS_PER_I32_SUM)
        .zip(patch.chunks(PRODUCTS_PER_I32_SUM))
        .zip(mask.chunks(PRODUCTS_PER_I32_SUM));
    for ((t_block, p_block), m_block) in blocks {
        let mut block = [0i32; 6];
        for ((&t, &p), &m) in t_block.iter().zip(p_block).zip(m_block) {
            let (t, p) = (i32::from(t & m), i32::from(p & m));
            block[0] += (t - p).abs();
            block[1] += t;
            block[2] += p;
            block[3] += t * t;
            block[4] += p * p;
            block[5] += t * p;
        }
        for (sum, part) in sums.iter_mut().zip(block) {
            *sum += i64::from(part);
        }
    }
    let [abs, st, sp, stt, spp, stp] = sums;
    let count = (n * n) as i64;
    let covariance = (count * stp - st * sp) as f64;
    let variances = (count * stt - st * st) as f64 * (count * spp - sp * sp) as f64;
    let correlation = covariance / libm::sqrt(variances);
    (
        (abs as f64 / (VALUE_SCALE * count as f64)) as f32,
        correlation as f32,
    )
}

/// Bilinear samples of the grid whose top-left sample is at `(x, y)`, in
/// fixed point (`VALUE_FRACTION_BITS` fractional bits), row after row,
/// `stride` apart, filling `out`: rows of `stride − 1` exact samples, each
/// followed by a padding cell of unspecified value (and a partial last row
/// likewise unspecified). The grid is computed as one flat run over a copy
/// of the source pixels laid out with the same stride, so that the whole
/// window is one vectorised loop instead of one short loop per row.
/// Coordinates outside the image are clamped to the edge. `source` (at
/// least `out.len() + stride + 1` long, rounded up to whole rows) receives
/// the source pixels.
fn sample_fixed<const STRIDE: usize>(
    image: GrayImage<'_>,
    (x, y): (f32, f32),
    stride: usize,
    out: &mut [i16],
    source: &mut [u8],
) {
    let stride = if STRIDE == 0 { stride.max(1) } else { STRIDE };
    let len = out.len();
    // Whole rows of the output, and the source rows they read.
    let rows = len.div_ceil(stride);
    let one = 1i32 << WEIGHT_BITS;
    let ((x0, wx), (y0, wy)) = (fixed_position(x), fixed_position(y));
    // Floors keep w00 + w01 + w10 ≤ 256 so that w11 ≥ 0.
    let w00 = ((one - wx) * (one - wy)) >> WEIGHT_BITS;
    let w01 = (wx * (one - wy)) >> WEIGHT_BITS;
    let w10 = ((one - wx) * wy) >> WEIGHT_BITS;
    let w11 = one - w00 - w01 - w10;
    let weights = [w00 as u16, w01 as u16, w10 as u16, w11 as u16];
    let (width, height) = (image.width() as isize, image.height() as isize);
    // Source rows y0 ..= y0 + rows, columns x0 .. x0 + stride.
    let inside_x = x0 >= 0 && x0 + (stride as isize) <= width;
    let inside_y = y0 >= 0 && y0 + (rows as isize) < height;
    if inside_x && inside_y {
        // The common case: straight copies of the image rows.
        let image_stride = image.stride();
        let base = y0 as usize * image_stride + x0 as usize;
        let image_rows = image.data().get(base..).unwrap_or_default();
        let rows_in = image_rows.chunks(image_stride.max(1));
        let rows_out = source.chunks_exact_mut(stride).take(rows + 1);
        for (destination, pixels) in rows_out.zip(rows_in) {
            if let Some(pixels) = pixels.get(..stride) {
                destination.copy_from_slice(pixels);
            }
        }
    } else {
        let source_rows = source.chunks_exact_mut(stride).take(rows + 1);
        for (row, destination) in source_rows.enumerate() {
            let yy = (y0 + row as isize).clamp(0, height - 1) as usize;
            clamped_row(image.row(yy), x0, destination);
        }
    }
    let (Some(top), Some(bottom)) = (source.get(..len + 1), source.get(stride..stride + len + 1))
    else {
        return;
    };
    interpolate(top, bottom, weights, out);
}

/// Splits a coordinate `v` (pixels) into its integer pixel and its
/// fraction in 1/256 px, rounded to nearest (halves up) with the carry into
/// the integer: `v ≈ integer + fraction / 256`, `fraction` in `0..256`.
/// The same result as `floor` then `round` in `f32`, computed in `f64`
/// without library calls: `v + 2²⁰` is exact there and positive, so
/// truncation is the floor. Coordinates below `−2²⁰` or non-finite
/// saturate (the sampler clamps to the image anyway).
#[inline]
fn fixed_position(v: f32) -> (isize, i32) {
    const OFFSET_PX: i64 = 1 << 20;
    let one = 1i64 << WEIGHT_BITS;
    let scaled = ((f64::from(v) + OFFSET_PX as f64) * one as f64 + 0.5) as i64;
    let integer = (scaled >> WEIGHT_BITS) - OFFSET_PX;
    (integer as isize, (scaled & (one - 1)) as i32)
}

/// `out[i] = row[clamp(x0 + i, 0, width − 1)]`: edge pixels repeated left
/// and right of a copied middle part.
#[inline]
fn clamped_row(row: &[u8], x0: isize, out: &mut [u8]) {
    let (Some(&first), Some(&last)) = (row.first(), row.last()) else {
        return;
    };
    let width = row.len() as isize;
    let len = out.len() as isize;
    // Output indices whose source is inside the row.
    let begin = (-x0).clamp(0, len);
    let end = (width - x0).clamp(begin, len);
    let (begin, end) = (begin as usize, end as usize);
    out[..begin].fill(first);
    let source_start = (x0 + begin as isize).max(0) as usize;
    if let (Some(dst), Some(src)) = (
        out.get_mut(begin..end),
        row.get(source_start..source_start + (end - begin)),
    ) {
        dst.copy_from_slice(src);
    }
    out[end..].fill(last);
}

/// `out[i] = (w00·top[i] + w01·top[i+1] + w10·bottom[i] + w11·bottom[i+1])
/// >> (WEIGHT_BITS − VALUE_FRACTION_BITS)` in `u16` (the weights sum to
/// 256, so the sum is at most 255 · 256); `top` and `bottom` are one longer
/// than `out` (`bottom` is `top` one grid row further on).
#[inline]
fn interpolate(top: &[u8], bottom: &[u8], weights: [u16; 4], out: &mut [i16]) {
    let [w00, w01, w10, w11] = weights;
    let len = out.len();
    let (Some(a), Some(b), Some(c), Some(d)) = (
        top.get(..len),
        top.get(1..len + 1),
        bottom.get(..len),
        bottom.get(1..len + 1),
    ) else {
        return;
    };
    for ((((value, &a), &b), &c), &d) in out.iter_mut().zip(a).zip(b).zip(c).zip(d) {
        let sum = u16::from(a)
            .wrapping_mul(w00)
            .wrapping_add(u16::from(b).wrapping_mul(w01))
            .wrapping_add(u16::from(c).wrapping_mul(w10))
            .wrapping_add(u16::from(d).wrapping_mul(w11));
        *value = (sum >> (WEIGHT_BITS - VALUE_FRACTION_BITS)) as i16;
    }
}

/// Samples the `size × size` grid whose top-left sample is at `(x, y)`
/// (pixels) by bilinear interpolation in `f32`, clamping coordinates to the
/// image. All samples share the same fractional offset, so the four weights
/// are computed once. A floating-point reference of the tracker's own
/// fixed-point sampling, which it matches to about 1/8 gray level.
pub fn sample_patch(image: GrayImage<'_>, x: f32, y: f32, size: usize, out: &mut [f32]) {
    let x_floor = libm::floorf(x);
    let y_floor = libm::floorf(y);
    let (fx, fy) = (x - x_floor, y - y_floor);
    let w00 = (1.0 - fx) * (1.0 - fy);
    let w01 = fx * (1.0 - fy);
    let w10 = (1.0 - fx) * fy;
    let w11 = fx * fy;
    let (width, height) = (image.width() as isize, image.height() as isize);
    let (x0, y0) = (x_floor as isize, y_floor as isize);
    let size_i = size as isize;
    let inside = x0 >= 0 && y0 >= 0 && x0 + size_i < width && y0 + size_i < height;
    for (row, out_row) in out.chunks_exact_mut(size).take(size).enumerate() {
        let yy = y0 + row as isize;
        if inside {
            let start = x0 as usize;
            let top = &image.row(yy as usize)[start..start + size + 1];
            let bottom = &image.row(yy as usize + 1)[start..start + size + 1];
            for ((((value, &a), &b), &c), &d) in out_row
                .iter_mut()
                .zip(&top[..size])
                .zip(&top[1..])
                .zip(&bottom[..size])
                .zip(&bottom[1..])
            {
                *value = w00 * f32::from(a)
                    + w01 * f32::from(b)
                    + w10 * f32::from(c)
                    + w11 * f32::from(d);
            }
        } else {
            let top = image.row(yy.clamp(0, height - 1) as usize);
            let bottom = image.row((yy + 1).clamp(0, height - 1) as usize);
            for (col, value) in out_row.iter_mut().enumerate() {
                let xa = (x0 + col as isize).clamp(0, width - 1) as usize;
                let xb = (x0 + col as isize + 1).clamp(0, width - 1) as usize;
                let pixel =
                    |row: &[u8], index: usize| f32::from(row.get(index).copied().unwrap_or(0));
                *value = w00 * pixel(top, xa)
                    + w01 * pixel(top, xb)
                    + w10 * pixel(bottom, xa)
                    + w11 * pixel(bottom, xb);
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::synthetic::{Texture, map_point, render};
    use crate::{FastConfig, FastDetector};

    const W: usize = 160;
    const H: usize = 120;

    /// Tracks FAST corners of frame (1, 0) into frame (scale, t) and returns
    /// the errors of the tracked ones and the number of points.
    fn track_errors(seed: u64, scale: f64, translation: [f64; 2]) -> (Vec<f32>, usize) {
        let texture = Texture::new(seed);
        let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
        let b = render(&texture, W, H, scale, translation);
        let (mut pa, mut pb) = (Pyramid::new(), Pyramid::new());
        pa.build(a.view(), 3);
        pb.build(b.view(), 3);
        let mut detector = FastDetector::new(FastConfig {
            adaptive: None,
            threshold: 12,
            ..FastConfig::default()
        });
        let points: Vec<[f32; 2]> = detector
            .detect(a.view())
            .iter()
            .map(|c| [c.x as f32, c.y as f32])
            .collect();
        let mut tracker = LkTracker::new(LkConfig::default());
        let mut tracks = Vec::new();
        tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
        let errors = tracks
            .iter()
            .filter(|t| t.is_tracked())
            .map(|t| {
                let truth = map_point(
                    [f64::from(t.from[0]), f64::from(t.from[1])],
                    W,
                    H,
                    (1.0, [0.0, 0.0]),
                    (scale, translation),
                );
                let dx = f64::from(t.to[0]) - truth[0];
                let dy = f64::from(t.to[1]) - truth[1];
                (dx * dx + dy * dy).sqrt() as f32
            })
            .collect();
        (errors, points.len())
    }

    fn summary(errors: &mut [f32]) -> (f32, f32) {
        errors.sort_by(f32::total_cmp);
        let median = errors[errors.len() / 2];
        let p90 = errors[errors.len() * 9 / 10];
        (median, p90)
    }

    #[test]
    fn recovers_subpixel_and_large_translations() {
        for (seed, t) in [
            (1, [0.3, -0.2]),
            (2, [1.37, 0.61]),
            (3, [-2.8, 3.45]),
            (4, [6.2, -4.7]),
        ] {
            let (mut errors, points) = track_errors(seed, 1.0, t);
            assert!(
                errors.len() * 10 >= points * 9,
                "{} of {points}",
                errors.len()
            );
            let (median, p90) = summary(&mut errors);
            eprintln!("translation {t:?}: median {median}, p90 {p90}");
            assert!(
                median < 0.05 && p90 < 0.05,
                "t {t:?}: median {median}, p90 {p90}"
            );
        }
    }

    #[test]
    fn recovers_scalings() {
        for (seed, s) in [(5, 1.01), (6, 1.02), (7, 0.98), (8, 1.03)] {
            let (mut errors, points) = track_errors(seed, s, [0.0, 0.0]);
            assert!(
                errors.len() * 10 >= points * 9,
                "{} of {points}",
                errors.len()
            );
            let (median, p90) = summary(&mut errors);
            eprintln!("scale {s}: median {median}, p90 {p90}");
            // At 3 % per frame the window itself is distorted by ±0.15 px.
            let p90_bound = if (s - 1.0f64).abs() > 0.025 {
                0.1
            } else {
                0.05
            };
            assert!(
                median < 0.05 && p90 < p90_bound,
                "s {s}: median {median}, p90 {p90}"
            );
        }
    }

    #[test]
    fn tracks_windows_that_leave_the_image() {
        let texture = Texture::new(9);
        let t = [0.6, -0.4];
        let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
        let b = render(&texture, W, H, 1.0, t);
        let (mut pa, mut pb) = (Pyramid::new(), Pyramid::new());
        pa.build(a.view(), 3);
        pb.build(b.view(), 3);
        let mut tracker = LkTracker::new(LkConfig::default());
        let mut tracks = Vec::new();
        // Points 2–4 px from the edges: their 11×11 windows stick out.
        let points = [[3.0, 60.0], [80.0, 2.0], [156.0, 40.0], [100.0, 116.0]];
        tracker.track(&pa, &pb, points, &mut tracks);
        let mut ok = 0;
        for track in &tracks {
            if track.is_tracked() {
                ok += 1;
                let dx = track.to[0] - track.from[0] - t[0] as f32;
                let dy = track.to[1] - track.from[1] - t[1] as f32;
                assert!(dx.hypot(dy) < 0.15, "{track:?}");
            }
        }
        assert!(ok >= 3, "{tracks:?}");
    }

    #[test]
    fn forward_backward_rejects_occluded_points() {
        let texture = Texture::new(11);
        let other = Texture::new(12);
        let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
        let mut b = render(&texture, W, H, 1.0, [0.5, 0.5]);
        let occluder = render(&other, W, H, 1.0, [0.0, 0.0]);
        for y in 0..H {
            b.row_mut(y)[..W / 2].copy_from_slice(&occluder.view().row(y)[..W / 2]);
        }
        let (mut pa, mut pb) = (Pyramid::new(), Pyramid::new());
        pa.build(a.view(), 3);
        pb.build(b.view(), 3);
        let mut detector = FastDetector::new(FastConfig::default());
        let points: Vec<[f32; 2]> = detector
            .detect(a.view())
            .iter()
            .map(|c| [c.x as f32, c.y as f32])
            .collect();
        let mut tracker = LkTracker::new(LkConfig::default());
        let mut tracks = Vec::new();
        tracker.track(&pa, &pb, points.iter().copied(), &mut tracks);
        let mut rejected = 0;
        for track in &tracks {
            if track.from[0] < (W / 2 - 8) as f32 {
                if track.is_tracked() {
                    let dx = track.to[0] - track.from[0] - 0.5;
                    let dy = track.to[1] - track.from[1] - 0.5;
                    // A track accepted in the occluded half must still be right
                    // by chance (texture matches are possible but rare).
                    assert!(dx.hypot(dy) > 1.0 || dx.hypot(dy) < 0.5);
                } else {
                    rejected += 1;
                }
            }
        }
        assert!(rejected >= 10, "only {rejected} rejected: {tracks:?}");
        // The full pyramidal backward track rejects them as well.
        let mut full = LkTracker::new(LkConfig {
            backward_from_start: false,
            ..LkConfig::default()
        });
        let mut full_tracks = Vec::new();
        full.track(&pa, &pb, points.iter().copied(), &mut full_tracks);
        let occluded_rejected = |ts: &[Track]| {
            ts.iter()
                .filter(|t| t.from[0] < (W / 2 - 8) as f32 && !t.is_tracked())
                .count()
        };
        assert!(occluded_rejected(&full_tracks) >= 10);
        // The check itself: without it, more occluded points are accepted.
        let mut loose = LkTracker::new(LkConfig {
            forward_backward_threshold_px: None,
            ..LkConfig::default()
        });
        let mut loose_tracks = Vec::new();
        loose.track(&pa, &pb, points.iter().copied(), &mut loose_tracks);
        let accepted = |ts: &[Track]| ts.iter().filter(|t| t.is_tracked()).count();
        assert!(accepted(&loose_tracks) > accepted(&tracks));
        assert!(
            tracks
                .iter()
                .any(|t| t.status == TrackStatus::ForwardBackwardFailed)
        );
    }

    #[test]
    fn flat_window_is_lost_and_far_points_leave_the_image() {
        let flat = crate::GrayBuffer::new(64, 48).unwrap();
        let (mut pa, mut pb) = (Pyramid::new(), Pyramid::new());
        pa.build(flat.view(), 3);
        pb.build(flat.view(), 3);
        let mut tracker = LkTracker::new(LkConfig::default());
        let mut tracks = Vec::new();
        tracker.track(&pa, &pb, [[30.0, 20.0], [f32::NAN, 1.0]], &mut tracks);
        assert_eq!(tracks[0].status, TrackStatus::Lost);
        assert!(!tracks[1].is_tracked());

        let texture = Texture::new(3);
        let a = render(&texture, 64, 48, 1.0, [0.0, 0.0]);
        let b = render(&texture, 64, 48, 1.0, [-3.0, 0.0]);
        pa.build(a.view(), 3);
        pb.build(b.view(), 3);
        tracker.track(&pa, &pb, [[1.0, 20.0], [1e9, 1e9]], &mut tracks);
        assert_eq!(tracks[0].status, TrackStatus::OutOfImage);
        assert!(!tracks[1].is_tracked());
    }

    #[test]
    fn clamped_rows_repeat_the_edges() {
        let row: Vec<u8> = (10..20).collect();
        for x0 in [-30isize, -12, -3, 0, 4, 8, 9, 10, 25] {
            let mut out = [0u8; 12];
            clamped_row(&row, x0, &mut out);
            for (i, &value) in out.iter().enumerate() {
                let expected = row[(x0 + i as isize).clamp(0, 9) as usize];
                assert_eq!(value, expected, "x0 {x0}, i {i}");
            }
        }
    }

    #[test]
    fn specialised_strides_match_the_run_time_stride() {
        // The code compiled for a fixed stride and the same code with the
        // stride read at run time give identical tracks, for each window
        // size that has a specialisation and one that has not.
        let texture = Texture::new(4);
        let a = render(&texture, W, H, 1.0, [0.0, 0.0]);
        let b = render(&texture, W, H, 1.03, [1.7, -2.2]);
        let (mut pa, mut pb) = (Pyramid::new(), Pyramid::new());
        pa.build(a.view(), 3);
        pb.build(b.view(), 3);
        let points: Vec<[f32; 2]> = (0..40)
            .map(|k| [(k * 37 % 150) as f32 + 2.5, (k * 23 % 110) as f32 + 4.0])
            .collect();
        for window_size in [7, 9, 11, 13, 15, 21] {
            let mut tracker = LkTracker::new(LkConfig {
                window_size,
                ..LkConfig::default()
            });
            let (mut specialised, mut run_time) = (Vec::new(), Vec::new());
            tracker.track(&pa, &pb, points.iter().copied(), &mut specialised);
            tracker.track_points::<0, _>(&pa, &pb, points.iter().copied(), &mut run_time);
            // Bitwise, so that the NaN residual of a lost track compares.
            let bits = |t: &Track| {
                (
                    t.from.map(f32::to_bits),
                    t.to.map(f32::to_bits),
                    t.status,
                    t.residual.to_bits(),
                )
            };
            let (s, r): (Vec<_>, Vec<_>) = (
                specialised.iter().map(bits).collect(),
                run_time.iter().map(bits).collect(),
            );
            assert_eq!(s, r, "window {window_size}");
            let tracked = specialised.iter().filter(|t| t.is_tracked()).count();
            assert!(tracked >= 20, "window {window_size}: {tracked} tracked");
        }
    }

    #[test]
    fn fixed_position_matches_floor_and_round() {
        let halves = [0.5f32 / 256.0, 1.5 / 256.0, 255.5 / 256.0, 0.0, 1.0 - 1e-7];
        // Pseudo-random coordinates in ±350 px (a 64-bit LCG's top bits).
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut values: Vec<f32> = (0..20_000)
            .map(|_| {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                ((state >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 700.0
            })
            .collect();
        values.extend(halves.iter().flat_map(|&h| [h, 17.0 + h, -3.0 + h, -h]));
        for v in values {
            let floor = v.floor();
            let mut fraction = ((v - floor) * 256.0).round() as i32;
            let mut integer = floor as isize;
            if fraction >= 256 {
                fraction = 0;
                integer += 1;
            }
            assert_eq!(fixed_position(v), (integer, fraction), "{v}");
        }
    }

    #[test]
    fn fixed_point_sampling_matches_bilinear() {
        let texture = Texture::new(2);
        let frame = render(&texture, 40, 30, 1.0, [0.0, 0.0]);
        // 8 × 8 samples stored 9 apart (one padding column).
        let mut fixed = [0i16; 8 * 9];
        let mut float = [0f32; 8 * 8];
        let mut source = [0u8; 9 * 9 + 1];
        for (x, y) in [(3.3f32, 4.7f32), (-2.5, 1.25), (35.9, 26.1), (10.0, 10.0)] {
            sample_fixed::<0>(frame.view(), (x, y), 9, &mut fixed, &mut source);
            sample_patch(frame.view(), x, y, 8, &mut float);
            let real = fixed.chunks_exact(9).flat_map(|row| &row[..8]);
            for (f, g) in real.zip(&float) {
                let value = f64::from(*f) / VALUE_SCALE;
                assert!(
                    (value - f64::from(*g)).abs() < 1.1,
                    "{value} vs {g} at {x},{y}"
                );
            }
        }
    }

    #[test]
    fn sampling_is_exact_on_integer_positions_and_clamps() {
        let data: Vec<u8> = (0..20).collect();
        let image = GrayImage::from_slice(&data, 5, 4).unwrap();
        let mut out = [0.0f32; 4];
        sample_patch(image, 1.0, 1.0, 2, &mut out);
        assert_eq!(out, [6.0, 7.0, 11.0, 12.0]);
        sample_patch(image, 0.5, 0.0, 2, &mut out);
        assert_eq!(out, [0.5, 1.5, 5.5, 6.5]);
        sample_patch(image, -2.0, -2.0, 2, &mut out);
        assert_eq!(out, [0.0, 0.0, 0.0, 0.0]);
        sample_patch(image, 3.5, 3.0, 2, &mut out);
        assert_eq!(out, [18.5, 19.0, 18.5, 19.0]);
    }
}
