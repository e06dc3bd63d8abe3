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
//! interpolation in `f32`; the template's gradient is the central
//! difference of its own interpolated samples. Samples falling outside the
//! image take the nearest edge pixel (clamping), so a corner whose window
//! leaves the image is still tracked, as OpenCV does (kornia drops them).
//!
//! **Units and frames.** Positions are in level-0 pixels, `(0, 0)` the
//! centre of the top-left pixel, `x` right and `y` down. `residual` is the
//! mean absolute intensity difference over the final window (gray levels).
//! `levels` counts pyramid levels including full resolution (`3` is
//! OpenCV's `maxLevel = 2`).
//!
//! **Rejection.** A window whose smallest eigenvalue of `G / N` (N = window
//! pixel count, gradients in gray levels per pixel) is below
//! `min_eigenvalue` has too little texture to be tracked (`Lost`). With a
//! forward–backward threshold, each tracked point is tracked back from the
//! current frame to the previous one, and the track is rejected
//! (`ForwardBackwardFailed`) when it does not land within that many pixels
//! of where it started.

use alloc::vec::Vec;

use crate::{GrayImage, Pyramid};

/// Independent accumulators in the window sums (lets the compiler use SIMD
/// without reassociating floating-point additions).
const LANES: usize = 8;

/// Lucas–Kanade settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LkConfig {
    /// Side of the square window (pixels, odd, at least 3).
    pub window_size: usize,
    /// Pyramid levels used, including full resolution (at least 1).
    pub levels: usize,
    /// Gauss–Newton iterations per level at most.
    pub max_iterations: usize,
    /// Stop when an update is shorter than this (pixels of the level).
    pub epsilon_px: f32,
    /// Smallest accepted eigenvalue of `G / N` ((gray levels / pixel)²).
    pub min_eigenvalue: f32,
    /// Forward–backward threshold (level-0 pixels); `None` disables the
    /// check (and halves the cost).
    pub forward_backward_threshold_px: Option<f32>,
}

impl Default for LkConfig {
    /// 11×11 window, 3 levels, 10 iterations, ε = 0.01 px, minimum
    /// eigenvalue 0.5 (gray/px)², forward–backward threshold 0.5 px.
    fn default() -> Self {
        Self {
            window_size: 11,
            levels: 3,
            max_iterations: 10,
            epsilon_px: 0.01,
            min_eigenvalue: 0.5,
            forward_backward_threshold_px: Some(0.5),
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
    /// Mean absolute intensity difference over the final window (gray
    /// levels).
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
    /// Template with a one-pixel border, `(n + 2)²`.
    template: Vec<f32>,
    /// Template interior, `n²`.
    template_inner: Vec<f32>,
    grad_x: Vec<f32>,
    grad_y: Vec<f32>,
    patch: Vec<f32>,
}

/// Result of one directional tracking run.
#[derive(Debug, Clone, Copy)]
struct Solution {
    to: [f32; 2],
    status: TrackStatus,
    residual: f32,
}

impl LkTracker {
    /// A tracker with `config` (window size forced odd and ≥ 3, levels ≥ 1).
    pub fn new(config: LkConfig) -> Self {
        let mut config = config;
        config.window_size = (config.window_size.max(3)) | 1;
        config.levels = config.levels.max(1);
        let n = config.window_size;
        // Window buffers padded with zeros to whole SIMD-friendly chunks:
        // zero gradients make the padding contribute nothing.
        let padded = (n * n).div_ceil(LANES) * LANES;
        Self {
            config,
            template: alloc::vec![0.0; (n + 2) * (n + 2)],
            template_inner: alloc::vec![0.0; padded],
            grad_x: alloc::vec![0.0; padded],
            grad_y: alloc::vec![0.0; padded],
            patch: alloc::vec![0.0; padded],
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
        tracks.clear();
        for from in points {
            let forward = self.solve(previous, current, from);
            let mut track = Track {
                from,
                to: forward.to,
                status: forward.status,
                residual: forward.residual,
            };
            if let (true, Some(threshold)) = (
                track.status.is_tracked(),
                self.config.forward_backward_threshold_px,
            ) {
                let backward = self.solve(current, previous, forward.to);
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

    /// Tracks one point from `previous` to `current`.
    fn solve(&mut self, previous: &Pyramid, current: &Pyramid, from: [f32; 2]) -> Solution {
        let mut solution = Solution {
            to: from,
            status: TrackStatus::Lost,
            residual: f32::NAN,
        };
        let levels = self
            .config
            .levels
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
        let n = self.config.window_size;
        let half = (n / 2) as f32;
        let pixels = (n * n) as f32;
        // Displacement guess at the current level (pixels of that level).
        let mut guess = [0.0f32; 2];
        for level in (0..levels).rev() {
            let (Some(image_i), Some(image_j)) = (previous.level(level), current.level(level))
            else {
                return solution;
            };
            let scale = 1.0 / (1u32 << level) as f32;
            let point = [from[0] * scale, from[1] * scale];
            // Template and its gradient, once per level.
            sample_patch(
                image_i,
                point[0] - half - 1.0,
                point[1] - half - 1.0,
                n + 2,
                &mut self.template,
            );
            let (mut gxx, mut gxy, mut gyy) = (0.0f32, 0.0f32, 0.0f32);
            let stride = n + 2;
            for row in 0..n {
                let above = &self.template[row * stride..(row + 1) * stride];
                let centre = &self.template[(row + 1) * stride..(row + 2) * stride];
                let below = &self.template[(row + 2) * stride..(row + 3) * stride];
                let out = row * n..(row + 1) * n;
                let gx_row = &mut self.grad_x[out.clone()];
                let gy_row = &mut self.grad_y[out.clone()];
                let inner_row = &mut self.template_inner[out];
                for col in 0..n {
                    let gx = 0.5 * (centre[col + 2] - centre[col]);
                    let gy = 0.5 * (below[col + 1] - above[col + 1]);
                    gx_row[col] = gx;
                    gy_row[col] = gy;
                    inner_row[col] = centre[col + 1];
                    gxx += gx * gx;
                    gxy += gx * gy;
                    gyy += gy * gy;
                }
            }
            let determinant = gxx * gyy - gxy * gxy;
            let trace_half = 0.5 * (gxx + gyy);
            let min_eigenvalue =
                trace_half - libm::sqrtf((0.25 * (gxx - gyy) * (gxx - gyy) + gxy * gxy).max(0.0));
            // Written so that NaN fails too.
            let textured = min_eigenvalue / pixels >= self.config.min_eigenvalue
                && determinant.abs() > f32::EPSILON;
            if !textured {
                solution.status = TrackStatus::Lost;
                return solution;
            }
            let inverse_det = 1.0 / determinant;
            let (width, height) = (image_j.width() as f32, image_j.height() as f32);
            let mut delta = [0.0f32; 2];
            let mut converged = false;
            for _ in 0..self.config.max_iterations {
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
                sample_patch(
                    image_j,
                    target[0] - half,
                    target[1] - half,
                    n,
                    &mut self.patch,
                );
                let (bx, by, abs_sum) = mismatch_sums(
                    &self.template_inner,
                    &self.patch,
                    &self.grad_x,
                    &self.grad_y,
                );
                solution.residual = abs_sum / pixels;
                let step = [
                    (gyy * bx - gxy * by) * inverse_det,
                    (gxx * by - gxy * bx) * inverse_det,
                ];
                if !step[0].is_finite() || !step[1].is_finite() {
                    solution.status = TrackStatus::Lost;
                    return solution;
                }
                delta[0] += step[0];
                delta[1] += step[1];
                if step[0] * step[0] + step[1] * step[1]
                    < self.config.epsilon_px * self.config.epsilon_px
                {
                    converged = true;
                    break;
                }
            }
            if level > 0 {
                guess = [2.0 * (guess[0] + delta[0]), 2.0 * (guess[1] + delta[1])];
            } else {
                guess = [guess[0] + delta[0], guess[1] + delta[1]];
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

/// `(Σ (t − p)·gx, Σ (t − p)·gy, Σ |t − p|)` over the padded window, in
/// [`LANES`] independent partial sums.
#[inline]
fn mismatch_sums(
    template: &[f32],
    patch: &[f32],
    grad_x: &[f32],
    grad_y: &[f32],
) -> (f32, f32, f32) {
    let mut sum_x = [0.0f32; LANES];
    let mut sum_y = [0.0f32; LANES];
    let mut sum_abs = [0.0f32; LANES];
    let (template, _) = template.as_chunks::<LANES>();
    let (patch, _) = patch.as_chunks::<LANES>();
    let (grad_x, _) = grad_x.as_chunks::<LANES>();
    let (grad_y, _) = grad_y.as_chunks::<LANES>();
    for (((t, p), gx), gy) in template.iter().zip(patch).zip(grad_x).zip(grad_y) {
        for lane in 0..LANES {
            let difference = t[lane] - p[lane];
            sum_x[lane] += difference * gx[lane];
            sum_y[lane] += difference * gy[lane];
            sum_abs[lane] += difference.abs();
        }
    }
    (sum_x.iter().sum(), sum_y.iter().sum(), sum_abs.iter().sum())
}

/// Samples the `size × size` grid whose top-left sample is at `(x, y)`
/// (pixels) by bilinear interpolation, clamping coordinates to the image.
/// All samples share the same fractional offset, so the four weights are
/// computed once.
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
