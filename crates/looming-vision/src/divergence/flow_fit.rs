//! Affine flow-field fit with RANSAC: divergence, ventral flow, focus of
//! expansion and fit error.
//!
//! **Model.** With `(x, y)` a point of the previous frame relative to the
//! image centre (pixels) and `(u, v)` its displacement to the current frame
//! (pixels per frame), `u = a·x + b·y + c` and `v = d·x + e·y + f`.
//!
//! **Divergence.** A pure approach over a fronto-parallel plane scales
//! image points by `s = Z_prev / Z_curr`, so `u = (s − 1)·x`, `v = (s −
//! 1)·y`: `a = e = s − 1`, `b = d = c = f = 0`, and Eq. 14 gives
//! `D = (1 − s) / dt`. In general the fitted map from previous to current
//! positions is `M = I + [a b; d e]`; for a scaling by `s` combined with a
//! rotation (yaw) by `θ`, `M = s·R(θ)` and `det M = s²` whatever `θ`. So
//!
//! `D = (1 − √det M) / dt`, with `det M = (1 + a)(1 + e) − b·d` (1/s,
//! negative when approaching),
//!
//! which equals Eq. 14 exactly on any similarity (pair distance ratios are
//! `s` too) and is `−(a + e) / (2 dt)` to first order. The first-order form
//! alone would be biased by yaw (`a = e = s·cos θ − 1`): at 2° per frame and
//! 30 fps that is 0.018 /s. No empirical factor is involved. `det M ≤ 0`
//! (a mirrored or collapsed fit) gives no estimate.
//!
//! **Ventral flow** is `(c, f) / dt` (pixels per second at the image
//! centre); the **focus of expansion** is where the fitted flow vanishes,
//! `[a b; d e] p = −[c f]ᵀ` (pixels, absolute image coordinates; `None`
//! when the matrix is singular). **Fit error** is the RMS flow residual of
//! the inliers (pixels).
//!
//! **Fit.** RANSAC over minimal samples of 3 points (seeded
//! [`SeededRng`]), inliers within `inlier_threshold_px` of the model flow,
//! then a least-squares refit on the best inlier set, the inliers
//! recomputed with the refit model, and a last refit.

use alloc::vec::Vec;

use crate::rng::SeededRng;

use crate::error::require;
use crate::{Track, VisionError};

/// Settings of [`FlowFit`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FlowFitConfig {
    /// RANSAC hypotheses (0: plain least squares on all points).
    pub ransac_iterations: usize,
    /// A point is an inlier when its flow is within this of the model's
    /// (pixels).
    pub inlier_threshold_px: f64,
    /// Fewer inliers than this (at least 3) give no estimate.
    pub min_inliers: usize,
    /// Seed of the sample generator.
    pub seed: u64,
}

impl FlowFitConfig {
    /// Checks the settings: a finite positive inlier threshold and at least
    /// 3 inliers (an affine flow has 6 unknowns, 2 per point).
    pub fn validate(&self) -> Result<(), VisionError> {
        require(
            self.inlier_threshold_px.is_finite() && self.inlier_threshold_px > 0.0,
            "FlowFitConfig.inlier_threshold_px",
            self.inlier_threshold_px,
            "finite, > 0",
        )?;
        require(
            self.min_inliers >= 3,
            "FlowFitConfig.min_inliers",
            self.min_inliers as f64,
            "at least 3",
        )
    }
}

impl Default for FlowFitConfig {
    /// 50 hypotheses, inliers within 0.3 px, at least 6 inliers.
    fn default() -> Self {
        Self {
            ransac_iterations: 50,
            inlier_threshold_px: 0.3,
            min_inliers: 6,
            seed: 0x5EED,
        }
    }
}

/// A fitted affine flow field (see the module docs for the model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowField {
    /// `[a, b, c]`: `u = a·x + b·y + c` (pixels per frame).
    pub u_coefficients: [f64; 3],
    /// `[d, e, f]`: `v = d·x + e·y + f` (pixels per frame).
    pub v_coefficients: [f64; 3],
    /// `D = (1 − √((1 + a)(1 + e) − b·d)) / dt` (1/s).
    pub divergence_per_s: f64,
    /// `(c, f) / dt` (pixels per second).
    pub ventral_flow_px_per_s: [f64; 2],
    /// Where the flow vanishes (absolute pixels), if defined.
    pub focus_of_expansion_px: Option<[f64; 2]>,
    /// RMS residual of the inliers (pixels).
    pub fit_error_px: f64,
    /// Number of inliers used in the final fit.
    pub inliers: usize,
}

/// RANSAC affine flow fit, owning its buffers.
///
/// # Examples
///
/// ```
/// use looming_vision::divergence::{FlowFit, FlowFitConfig};
/// use looming_vision::{Track, TrackStatus};
///
/// // A 3 × 3 grid expanding 2 % about (50, 50) and drifting 1 px right,
/// // over 0.05 s.
/// let mut tracks = Vec::new();
/// for &x in &[20.0f32, 50.0, 80.0] {
///     for &y in &[20.0f32, 50.0, 80.0] {
///         let to = [50.0 + 1.02 * (x - 50.0) + 1.0, 50.0 + 1.02 * (y - 50.0)];
///         tracks.push(Track { from: [x, y], to, status: TrackStatus::Converged, residual: 0.0 });
///     }
/// }
/// let fit = FlowFit::new(FlowFitConfig::default());
/// let flow = fit.map_err(|_| "bad config")?.estimate(&tracks, [50.0, 50.0], 0.05);
/// let flow = flow.ok_or("no fit")?;
/// assert!((flow.divergence_per_s - (1.0 - 1.02) / 0.05).abs() < 1e-3); // −0.4 /s
/// assert!((flow.ventral_flow_px_per_s[0] - 20.0).abs() < 1e-2);
/// // The flow vanishes 50 px left of the centre: 0.02·x + 1 = 0.
/// let foe = flow.focus_of_expansion_px.ok_or("no focus")?;
/// assert!((foe[0] - 0.0).abs() < 0.1 && (foe[1] - 50.0).abs() < 0.1);
/// # Ok::<(), &str>(())
/// ```
#[derive(Debug, Clone)]
pub struct FlowFit {
    config: FlowFitConfig,
    rng: SeededRng,
    /// `[x, y, u, v]` relative to the centre.
    points: Vec<[f64; 4]>,
    inliers: Vec<bool>,
    best_inliers: Vec<bool>,
}

/// One affine model: `[a, b, c]` and `[d, e, f]`.
type Model = ([f64; 3], [f64; 3]);

impl FlowFit {
    /// A fitter with `config`, or [`VisionError::InvalidConfig`] (see
    /// [`FlowFitConfig::validate`]).
    pub fn new(config: FlowFitConfig) -> Result<Self, VisionError> {
        config.validate()?;
        Ok(Self {
            config,
            rng: SeededRng::new(config.seed),
            points: Vec::new(),
            inliers: Vec::new(),
            best_inliers: Vec::new(),
        })
    }

    /// Restarts the generator from the seed.
    pub fn reset(&mut self) {
        self.rng = SeededRng::new(self.config.seed);
    }

    /// Fits the flow of `tracks` (all used; filter untracked ones first),
    /// with `image_centre_px` as origin, over `dt_s` seconds. `None` with
    /// too few (inlier) points, degenerate geometry or a bad `dt_s`.
    pub fn estimate(
        &mut self,
        tracks: &[Track],
        image_centre_px: [f32; 2],
        dt_s: f64,
    ) -> Option<FlowField> {
        let min_inliers = self.config.min_inliers;
        if !(dt_s.is_finite() && dt_s > 0.0) || tracks.len() < min_inliers {
            return None;
        }
        let (cx, cy) = (f64::from(image_centre_px[0]), f64::from(image_centre_px[1]));
        self.points.clear();
        self.points.extend(tracks.iter().map(|t| {
            let x = f64::from(t.from[0]) - cx;
            let y = f64::from(t.from[1]) - cy;
            let u = f64::from(t.to[0]) - f64::from(t.from[0]);
            let v = f64::from(t.to[1]) - f64::from(t.from[1]);
            [x, y, u, v]
        }));
        let n = self.points.len();
        self.inliers.clear();
        self.inliers.resize(n, true);
        self.best_inliers.clear();
        self.best_inliers.resize(n, true);
        let threshold_sq = self.config.inlier_threshold_px * self.config.inlier_threshold_px;

        if self.config.ransac_iterations > 0 {
            let mut best_count = 0usize;
            let mut best_error = f64::INFINITY;
            let n32 = u32::try_from(n).unwrap_or(u32::MAX);
            for _ in 0..self.config.ransac_iterations {
                let i = self.rng.next_below(n32) as usize;
                let j = self.rng.next_below(n32) as usize;
                let k = self.rng.next_below(n32) as usize;
                if i == j || j == k || i == k {
                    continue;
                }
                let (Some(&p), Some(&q), Some(&r)) =
                    (self.points.get(i), self.points.get(j), self.points.get(k))
                else {
                    continue;
                };
                let Some(model) = exact_model(p, q, r) else {
                    continue;
                };
                let (count, error) =
                    classify(&self.points, &model, threshold_sq, &mut self.inliers);
                if count > best_count || (count == best_count && error < best_error) {
                    best_count = count;
                    best_error = error;
                    self.best_inliers.copy_from_slice(&self.inliers);
                }
            }
            if best_count < min_inliers {
                return None;
            }
        }
        let mut model = least_squares(&self.points, &self.best_inliers)?;
        if self.config.ransac_iterations > 0 {
            let (count, _) = classify(&self.points, &model, threshold_sq, &mut self.best_inliers);
            if count < min_inliers {
                return None;
            }
            model = least_squares(&self.points, &self.best_inliers)?;
        }
        let (mut count, mut sum_sq) = (0usize, 0.0f64);
        for (point, &inlier) in self.points.iter().zip(&self.best_inliers) {
            if inlier {
                count += 1;
                sum_sq += residual_sq(point, &model);
            }
        }
        if count < min_inliers {
            return None;
        }
        let ([a, b, c], [d, e, f]) = model;
        let determinant = a * e - b * d;
        let focus_of_expansion_px = (determinant.abs() > 1e-12).then(|| {
            let x = (-c * e + b * f) / determinant;
            let y = (-a * f + d * c) / determinant;
            [x + cx, y + cy]
        });
        let area_ratio = (1.0 + a) * (1.0 + e) - b * d;
        if area_ratio.is_nan() || area_ratio <= 0.0 {
            return None;
        }
        let divergence_per_s = (1.0 - libm::sqrt(area_ratio)) / dt_s;
        divergence_per_s.is_finite().then_some(FlowField {
            u_coefficients: [a, b, c],
            v_coefficients: [d, e, f],
            divergence_per_s,
            ventral_flow_px_per_s: [c / dt_s, f / dt_s],
            focus_of_expansion_px,
            fit_error_px: libm::sqrt(sum_sq / count as f64),
            inliers: count,
        })
    }
}

#[inline]
fn residual_sq(point: &[f64; 4], ([a, b, c], [d, e, f]): &Model) -> f64 {
    let [x, y, u, v] = *point;
    let du = u - (a * x + b * y + c);
    let dv = v - (d * x + e * y + f);
    du * du + dv * dv
}

/// Marks inliers of `model`; returns their count and summed squared
/// residual.
fn classify(
    points: &[[f64; 4]],
    model: &Model,
    threshold_sq: f64,
    out: &mut [bool],
) -> (usize, f64) {
    let (mut count, mut error) = (0usize, 0.0);
    for (point, flag) in points.iter().zip(out.iter_mut()) {
        let r = residual_sq(point, model);
        *flag = r <= threshold_sq;
        if *flag {
            count += 1;
            error += r;
        }
    }
    (count, error)
}

/// The affine model through three points exactly (`None` if collinear).
fn exact_model(p: [f64; 4], q: [f64; 4], r: [f64; 4]) -> Option<Model> {
    let m = [[p[0], p[1], 1.0], [q[0], q[1], 1.0], [r[0], r[1], 1.0]];
    let u = solve3(m, [p[2], q[2], r[2]])?;
    let v = solve3(m, [p[3], q[3], r[3]])?;
    Some((u, v))
}

/// Least-squares model over the flagged points (normal equations).
fn least_squares(points: &[[f64; 4]], use_point: &[bool]) -> Option<Model> {
    let mut m = [[0.0f64; 3]; 3];
    let (mut ru, mut rv) = ([0.0f64; 3], [0.0f64; 3]);
    for (point, _) in points.iter().zip(use_point).filter(|(_, used)| **used) {
        let [x, y, u, v] = *point;
        let basis = [x, y, 1.0];
        for (row, &bi) in m.iter_mut().zip(&basis) {
            for (cell, &bj) in row.iter_mut().zip(&basis) {
                *cell += bi * bj;
            }
        }
        for ((su, sv), &bi) in ru.iter_mut().zip(rv.iter_mut()).zip(&basis) {
            *su += bi * u;
            *sv += bi * v;
        }
    }
    Some((solve3(m, ru)?, solve3(m, rv)?))
}

/// Solves `m · x = rhs` by Gaussian elimination with partial pivoting;
/// `None` when (nearly) singular.
fn solve3(mut m: [[f64; 3]; 3], mut rhs: [f64; 3]) -> Option<[f64; 3]> {
    let scale = m
        .iter()
        .flatten()
        .fold(0.0f64, |acc, &v| acc.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for col in 0..3 {
        let pivot = (col..3).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[pivot][col].abs() <= 1e-10 * scale {
            return None;
        }
        m.swap(col, pivot);
        rhs.swap(col, pivot);
        for row in col + 1..3 {
            let factor = m[row][col] / m[col][col];
            let pivot_row = m[col];
            for (cell, p) in m[row].iter_mut().zip(pivot_row).skip(col) {
                *cell -= factor * p;
            }
            rhs[row] -= factor * rhs[col];
        }
    }
    let mut x = [0.0f64; 3];
    for row in (0..3).rev() {
        let mut sum = rhs[row];
        for k in row + 1..3 {
            sum -= m[row][k] * x[k];
        }
        x[row] = sum / m[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::divergence::test_tracks::{CENTRE, scaled_tracks};

    const DT: f64 = 1.0 / 30.0;

    #[test]
    fn exact_on_scaling_with_translation() {
        let tracks = scaled_tracks(1, 40, 1.01, [2.0, -1.5], 0.0, 0);
        let flow = FlowFit::new(FlowFitConfig::default())
            .unwrap()
            .estimate(&tracks, CENTRE, DT)
            .unwrap();
        assert!(
            (flow.divergence_per_s - (1.0 - 1.01) / DT).abs() < 1e-4,
            "{flow:?}"
        );
        assert!((flow.ventral_flow_px_per_s[0] - 2.0 / DT).abs() < 1e-2);
        assert!((flow.ventral_flow_px_per_s[1] + 1.5 / DT).abs() < 1e-2);
        assert_eq!(flow.inliers, 40);
        assert!(flow.fit_error_px < 1e-4);
        // Flow vanishes where 0.01·x + 2 = 0 → x = −200 px from the centre.
        let foe = flow.focus_of_expansion_px.unwrap();
        assert!(
            (foe[0] - (f64::from(CENTRE[0]) - 200.0)).abs() < 0.1,
            "{foe:?}"
        );
        assert!(
            (foe[1] - (f64::from(CENTRE[1]) + 150.0)).abs() < 0.1,
            "{foe:?}"
        );
    }

    #[test]
    fn rotation_about_the_axis_leaves_divergence_unchanged() {
        // Rotate by 1° about the centre and scale by 1.02.
        let (s, angle) = (1.02f64, 1.0f64.to_radians());
        let (cos, sin) = (s * angle.cos(), s * angle.sin());
        let mut tracks = scaled_tracks(5, 30, 1.0, [0.0, 0.0], 0.0, 0);
        for t in &mut tracks {
            let x = f64::from(t.from[0] - CENTRE[0]);
            let y = f64::from(t.from[1] - CENTRE[1]);
            t.to = [
                (f64::from(CENTRE[0]) + cos * x - sin * y) as f32,
                (f64::from(CENTRE[1]) + sin * x + cos * y) as f32,
            ];
        }
        let flow = FlowFit::new(FlowFitConfig::default())
            .unwrap()
            .estimate(&tracks, CENTRE, DT)
            .unwrap();
        // Exactly Eq. 14's (1 − s)/dt; the half-trace would give
        // (1 − s·cos θ)/dt, 0.005 /s off here.
        let expected = (1.0 - s) / DT;
        assert!((flow.divergence_per_s - expected).abs() < 1e-4, "{flow:?}");
        let half_trace = -(flow.u_coefficients[0] + flow.v_coefficients[1]) / (2.0 * DT);
        assert!((half_trace - (1.0 - cos) / DT).abs() < 1e-4);
    }

    #[test]
    fn ransac_rejects_outliers() {
        let truth = (1.0 - 1.01) / DT;
        let tracks = scaled_tracks(2, 50, 1.01, [0.0, 0.0], 0.03, 8);
        let flow = FlowFit::new(FlowFitConfig::default())
            .unwrap()
            .estimate(&tracks, CENTRE, DT)
            .unwrap();
        assert!((flow.divergence_per_s - truth).abs() < 0.01, "{flow:?}");
        assert!(flow.inliers >= 40 && flow.inliers <= 44, "{}", flow.inliers);
        // The RMS residual of the inliers: the tracks' noise, 0.03 px per
        // coordinate at each end (about 0.06 px per point).
        assert!(
            flow.fit_error_px > 0.03 && flow.fit_error_px < 0.1,
            "{}",
            flow.fit_error_px
        );
        let plain = FlowFit::new(FlowFitConfig {
            ransac_iterations: 0,
            ..FlowFitConfig::default()
        })
        .unwrap()
        .estimate(&tracks, CENTRE, DT)
        .unwrap();
        assert!((plain.divergence_per_s - truth).abs() > (flow.divergence_per_s - truth).abs());
    }

    #[test]
    fn degenerate_input_gives_none() {
        let mut fit = FlowFit::new(FlowFitConfig::default()).unwrap();
        let tracks = scaled_tracks(3, 5, 1.01, [0.0, 0.0], 0.0, 0);
        assert!(fit.estimate(&tracks, CENTRE, DT).is_none()); // < 6 points
        let mut collinear = scaled_tracks(4, 10, 1.01, [0.0, 0.0], 0.0, 0);
        for t in &mut collinear {
            t.from[1] = 50.0;
            t.to[1] = 50.0;
        }
        assert!(fit.estimate(&collinear, CENTRE, DT).is_none());
        let tracks = scaled_tracks(5, 10, 1.01, [0.0, 0.0], 0.0, 0);
        assert!(fit.estimate(&tracks, CENTRE, -1.0).is_none());
    }

    #[test]
    fn solve3_handles_pivoting() {
        let x = solve3(
            [[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 2.0]],
            [3.0, 4.0, 10.0],
        )
        .unwrap();
        assert_eq!(x, [4.0, 3.0, 5.0]);
        assert!(
            solve3(
                [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]],
                [1.0; 3]
            )
            .is_none()
        );
    }
}
