//! FAST-9 corners (Rosten & Drummond 2006) with score, non-maximum
//! suppression, spread-out selection and an adaptive threshold.
//!
//! **Segment test.** Pixel `p` is a corner at threshold `t` when at least 9
//! contiguous pixels of the 16-pixel Bresenham circle of radius 3 around it
//! are all brighter than `I(p) + t` or all darker than `I(p) − t` (strict
//! inequalities, intensities in gray levels 0–255).
//!
//! **Score** (OpenCV's definition): the largest threshold `t` for which `p`
//! is still a corner, that is `max over 9-arcs of max(min(I_k − I_p),
//! min(I_p − I_k)) − 1`. So `p` is a corner at `t` exactly when
//! `score ≥ t`. Thresholds below 1 are raised to 1, so a score of 0 means
//! "not a corner".
//!
//! **Non-maximum suppression** (3×3): a corner is kept when its score is at
//! least that of its 8 neighbours and strictly greater than that of the 4
//! neighbours before it in raster order (so one of two tied neighbours
//! survives, not none as in OpenCV).
//!
//! **Selection**: survivors are taken strongest first (ties by raster
//! order), at most `max_corners`, none closer than `min_distance_px` to an
//! already kept one, first with a per-cell quota on a `grid_cols × grid_rows`
//! grid so they spread over the image, then without the quota to fill up.
//!
//! **Adaptive threshold**: after each frame the threshold for the next one
//! moves so that the number of suppression survivors stays in a target band
//! (`[target_min, target_max]`), within `[min_threshold, max_threshold]`
//! (1..60; Paparazzi uses 5..60). When a frame gives fewer than half of
//! `target_min` candidates, it is re-detected at once at a halved threshold
//! (at most [`MAX_RETRIES`] times), so a change to darker or flatter ground
//! costs no frame. Dark or low-contrast ground thus still yields corners:
//! the floor of 1 matters on smooth ground (the built-in `low-contrast`
//! texture, ±8 gray levels, has no corner at all at 5 once mip-mapped),
//! and corners found that low on pure noise do not survive the tracker's
//! correlation and forward–backward checks.
//!
//! Speed: the test first rejects on circle pixels 1 and 9, then 5 and 13
//! (1-based, i.e. indices 0, 8, 4, 12), then checks the full 16-bit masks
//! with shift-and tricks. Rows are processed as slices; all buffers are kept
//! between frames.

use alloc::vec::Vec;

use crate::GrayImage;

/// The Bresenham circle of radius 3 as `(dx, dy)`, clockwise from the top.
pub const CIRCLE: [(isize, isize); 16] = [
    (0, -3),
    (1, -3),
    (2, -2),
    (3, -1),
    (3, 0),
    (3, 1),
    (2, 2),
    (1, 3),
    (0, 3),
    (-1, 3),
    (-2, 2),
    (-3, 1),
    (-3, 0),
    (-3, -1),
    (-2, -2),
    (-1, -3),
];

/// Number of contiguous circle pixels needed (FAST-9).
pub const ARC_LENGTH: usize = 9;

/// Radius of the circle: corners are never closer to the image edge.
pub const CIRCLE_RADIUS: usize = 3;

/// Same-frame retries at a halved threshold when the adaptive detector
/// finds fewer than half its target (see [`FastDetector::detect`]).
pub const MAX_RETRIES: usize = 3;

/// The spreading grid has at most this many cells per side.
pub const MAX_GRID_CELLS_PER_SIDE: usize = 64;

/// A detected corner: integer pixel position and FAST score.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Corner {
    /// Column (pixels).
    pub x: u32,
    /// Row (pixels).
    pub y: u32,
    /// FAST score (see the module docs): corner at any threshold ≤ score.
    pub score: u8,
}

/// Adaptive-threshold controller settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveThreshold {
    /// Lower the threshold when fewer suppression survivors than this.
    pub target_min: usize,
    /// Raise the threshold when more suppression survivors than this.
    pub target_max: usize,
    /// Lowest threshold (gray levels).
    pub min_threshold: u8,
    /// Highest threshold (gray levels).
    pub max_threshold: u8,
}

impl Default for AdaptiveThreshold {
    /// Band 60..=200 survivors (so that 50 well-spread corners can be
    /// chosen), threshold bounds 1..=60 (Paparazzi: 5..=60, which finds
    /// nothing on smooth low-contrast ground).
    fn default() -> Self {
        Self {
            target_min: 60,
            target_max: 200,
            min_threshold: 1,
            max_threshold: 60,
        }
    }
}

/// FAST detector settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastConfig {
    /// Initial (or fixed, without `adaptive`) threshold in gray levels.
    pub threshold: u8,
    /// No corner closer than this to the image edge (pixels, at least 3).
    pub border_px: usize,
    /// Apply 3×3 non-maximum suppression.
    pub nonmax_suppression: bool,
    /// Minimum distance between kept corners (pixels; 0 disables).
    pub min_distance_px: f32,
    /// Maximum number of corners kept (strongest first).
    pub max_corners: usize,
    /// Columns of the spreading grid (1 to [`MAX_GRID_CELLS_PER_SIDE`]).
    pub grid_cols: usize,
    /// Rows of the spreading grid (1 to [`MAX_GRID_CELLS_PER_SIDE`]).
    pub grid_rows: usize,
    /// Adapt the threshold from frame to frame; `None` keeps it fixed.
    pub adaptive: Option<AdaptiveThreshold>,
}

impl Default for FastConfig {
    fn default() -> Self {
        Self {
            threshold: 20,
            border_px: 4,
            nonmax_suppression: true,
            min_distance_px: 5.0,
            max_corners: 50,
            grid_cols: 4,
            grid_rows: 3,
            adaptive: Some(AdaptiveThreshold::default()),
        }
    }
}

/// FAST score of pixel `(x, y)` (0 when it is not a corner at threshold 1,
/// or closer than 3 pixels to the edge). Slow path for single pixels; the
/// detector uses a faster equivalent.
///
/// # Examples
///
/// ```
/// use looming_vision::{GrayImage, fast::corner_score};
///
/// // A bright 7×7 image with one dark pixel in the middle: every circle
/// // pixel is 100 brighter, so the score is 100 − 1.
/// let mut pixels = [200u8; 49];
/// pixels[24] = 100;
/// let image = GrayImage::from_slice(&pixels, 7, 7)?;
/// assert_eq!(corner_score(image, 3, 3), 99);
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
pub fn corner_score(image: GrayImage<'_>, x: usize, y: usize) -> u8 {
    if x < CIRCLE_RADIUS
        || y < CIRCLE_RADIUS
        || x + CIRCLE_RADIUS >= image.width()
        || y + CIRCLE_RADIUS >= image.height()
    {
        return 0;
    }
    let center = i16::from(image.get(x, y).unwrap_or(0));
    let mut diffs = [0i16; 16];
    for (diff, (dx, dy)) in diffs.iter_mut().zip(CIRCLE) {
        let px = (x as isize + dx) as usize;
        let py = (y as isize + dy) as usize;
        *diff = i16::from(image.get(px, py).unwrap_or(0)) - center;
    }
    score_from_diffs(&diffs)
}

/// Score from the 16 differences `I_k − I_p`: the best over the 16 arcs of
/// 9 of `max(min(d), −max(d))`, minus 1. Sliding minima/maxima by doubling
/// (runs of 2, 4, 8, then 9) over the circularly extended differences.
#[inline]
fn score_from_diffs(diffs: &[i16; 16]) -> u8 {
    let mut extended = [0i16; 32];
    extended[..16].copy_from_slice(diffs);
    extended[16..].copy_from_slice(diffs);
    let mut min2 = [0i16; 31];
    let mut max2 = [0i16; 31];
    for i in 0..31 {
        min2[i] = extended[i].min(extended[i + 1]);
        max2[i] = extended[i].max(extended[i + 1]);
    }
    let mut min4 = [0i16; 29];
    let mut max4 = [0i16; 29];
    for i in 0..29 {
        min4[i] = min2[i].min(min2[i + 2]);
        max4[i] = max2[i].max(max2[i + 2]);
    }
    let mut best = i16::MIN;
    for i in 0..16 {
        let min9 = min4[i].min(min4[i + 4]).min(extended[i + 8]);
        let max9 = max4[i].max(max4[i + 4]).max(extended[i + 8]);
        best = best.max(min9).max(-max9);
    }
    (best - 1).clamp(0, 255) as u8
}

/// Vectorisable first test over a row: for each `x` in `border..width −
/// border`, bit 0 of `flags` says "a bright arc is possible", bit 1 "a dark
/// arc is possible". A 9-arc contains at least one pixel of each opposite
/// pair (0, 8), (4, 12), (2, 10), (6, 14), all brighter (or darker) than
/// the threshold. Comparisons on saturated `u8` are exact: `v > 255` and
/// `v < 0` are impossible.
#[inline]
fn prefilter_row(rows: &[&[u8]; 7], border: usize, threshold: u8, flags: &mut [u8]) {
    let n = flags.len();
    let centre = &rows[3][border..][..n];
    let p0 = &rows[0][border..][..n];
    let p8 = &rows[6][border..][..n];
    let p4 = &rows[3][border + 3..][..n];
    let p12 = &rows[3][border - 3..][..n];
    let p2 = &rows[1][border + 2..][..n];
    let p10 = &rows[5][border - 2..][..n];
    let p6 = &rows[5][border + 2..][..n];
    let p14 = &rows[1][border - 2..][..n];
    for i in 0..n {
        let c = centre[i];
        let high = c.saturating_add(threshold);
        let low = c.saturating_sub(threshold);
        // "One of each opposite pair is brighter" for all four pairs is
        // "the smallest of the pair maxima is brighter"; likewise darker.
        let pairs = [
            (p0[i], p8[i]),
            (p4[i], p12[i]),
            (p2[i], p10[i]),
            (p6[i], p14[i]),
        ];
        let mut min_of_max = u8::MAX;
        let mut max_of_min = u8::MIN;
        for (a, b) in pairs {
            min_of_max = min_of_max.min(a.max(b));
            max_of_min = max_of_min.max(a.min(b));
        }
        flags[i] = u8::from(min_of_max > high) | (u8::from(max_of_min < low) << 1);
    }
}

/// Full segment test of a prefiltered pixel; its score if a corner.
#[inline]
fn full_test(rows: &[&[u8]; 7], x: usize, threshold: u8, flag: u8) -> Option<u8> {
    // The 7×7 neighbourhood, one bounds check per row.
    let mut block = [[0u8; 7]; 7];
    for (dst, row) in block.iter_mut().zip(rows) {
        *dst = *row.get(x - CIRCLE_RADIUS..)?.first_chunk::<7>()?;
    }
    let centre = i16::from(block[3][3]);
    let t = i16::from(threshold);
    let mut diffs = [0i16; 16];
    for (diff, (dx, dy)) in diffs.iter_mut().zip(CIRCLE) {
        let v = block[(dy + 3) as usize][(dx + 3) as usize];
        *diff = i16::from(v) - centre;
    }
    let mut bright = 0u32;
    let mut dark = 0u32;
    for (k, &d) in diffs.iter().enumerate() {
        bright |= u32::from(d > t) << k;
        dark |= u32::from(d < -t) << k;
    }
    let corner = (flag & 1 != 0 && has_arc(bright)) || (flag & 2 != 0 && has_arc(dark));
    corner.then(|| score_from_diffs(&diffs).max(1))
}

/// 3×3 non-maximum test of the score map (see the module docs). Corners
/// are at least [`CIRCLE_RADIUS`] from the edge, so all neighbours exist.
#[inline]
fn is_local_max(scores: &[u8], width: usize, x: usize, y: usize, score: u8) -> bool {
    let at = |xx: usize, yy: usize| scores.get(yy * width + xx).copied().unwrap_or(0);
    let before = [
        at(x - 1, y - 1),
        at(x, y - 1),
        at(x + 1, y - 1),
        at(x - 1, y),
    ];
    let after = [
        at(x + 1, y),
        at(x - 1, y + 1),
        at(x, y + 1),
        at(x + 1, y + 1),
    ];
    before.iter().all(|&s| score > s) && after.iter().all(|&s| score >= s)
}

/// Calls `f(index, value)` for each non-zero byte, skipping zero runs eight
/// bytes at a time.
#[inline]
fn for_each_nonzero<F: FnMut(usize, u8)>(bytes: &[u8], mut f: F) {
    const WORD: usize = 8;
    let (words, rest) = bytes.as_chunks::<WORD>();
    for (word_index, word) in words.iter().enumerate() {
        if u64::from_ne_bytes(*word) == 0 {
            continue;
        }
        for (lane, &value) in word.iter().enumerate() {
            if value != 0 {
                f(word_index * WORD + lane, value);
            }
        }
    }
    let base = words.len() * WORD;
    for (lane, &value) in rest.iter().enumerate() {
        if value != 0 {
            f(base + lane, value);
        }
    }
}

/// True when the 16-bit circular `mask` has 9 contiguous set bits.
#[inline]
fn has_arc(mask: u32) -> bool {
    let m = mask | (mask << 16);
    let r2 = m & (m >> 1);
    let r4 = r2 & (r2 >> 2);
    let r8 = r4 & (r4 >> 4);
    let r9 = r8 & (m >> 8);
    r9 & 0xFFFF != 0
}

/// FAST-9 detector owning its buffers and its adaptive threshold.
///
/// # Examples
///
/// ```
/// use looming_vision::{FastConfig, FastDetector, GrayBuffer};
///
/// // A bright square on a dark background has four corners.
/// let mut frame = GrayBuffer::new(40, 40)?;
/// for y in 10..30 {
///     frame.row_mut(y)[10..30].fill(200);
/// }
/// let mut detector = FastDetector::new(FastConfig::default());
/// let corners = detector.detect(frame.view());
/// assert_eq!(corners.len(), 4);
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FastDetector {
    config: FastConfig,
    threshold: u8,
    last_threshold: u8,
    scores: Vec<u8>,
    row_has_corner: Vec<bool>,
    row_flags: Vec<u8>,
    width: usize,
    height: usize,
    candidates: Vec<Corner>,
    selected: Vec<Corner>,
    cell_counts: Vec<usize>,
}

impl FastDetector {
    /// A detector with `config`; the threshold starts at `config.threshold`.
    pub fn new(config: FastConfig) -> Self {
        let mut detector = Self {
            config,
            threshold: 1,
            last_threshold: 1,
            scores: Vec::new(),
            row_has_corner: Vec::new(),
            row_flags: Vec::new(),
            width: 0,
            height: 0,
            candidates: Vec::new(),
            selected: Vec::new(),
            cell_counts: Vec::new(),
        };
        detector.reset();
        detector
    }

    /// The settings.
    pub fn config(&self) -> &FastConfig {
        &self.config
    }

    /// The threshold the next [`FastDetector::detect`] will use.
    pub fn threshold(&self) -> u8 {
        self.threshold
    }

    /// The threshold the last [`FastDetector::detect`] used.
    pub fn last_threshold(&self) -> u8 {
        self.last_threshold
    }

    /// True when the threshold cannot go lower (fixed, or at the adaptive
    /// minimum): few corners then mean little texture.
    pub fn at_min_threshold(&self) -> bool {
        match self.config.adaptive {
            Some(adaptive) => self.last_threshold <= adaptive.min_threshold.max(1),
            None => true,
        }
    }

    /// Restores the initial threshold.
    pub fn reset(&mut self) {
        let initial = self.config.threshold.max(1);
        self.threshold = match self.config.adaptive {
            Some(a) => initial.clamp(a.min_threshold.max(1), a.max_threshold.max(1)),
            None => initial,
        };
        self.last_threshold = self.threshold;
    }

    /// The candidates (raw corners, or suppression survivors) of the last
    /// detection, in raster order before [`FastDetector::detect`] sorted
    /// them.
    pub fn candidates(&self) -> &[Corner] {
        &self.candidates
    }

    /// The corners kept by the last [`FastDetector::detect`].
    pub fn corners(&self) -> &[Corner] {
        &self.selected
    }

    /// Full detection at the current threshold: segment test, suppression,
    /// selection, then adaptation of the threshold for the next frame.
    /// Returns the kept corners, strongest first.
    pub fn detect(&mut self, image: GrayImage<'_>) -> &[Corner] {
        let mut threshold = self.threshold;
        self.detect_candidates(image, threshold);
        // Far too few candidates (flat or dark ground, or a sudden change
        // of ground): retry this frame at a lower threshold rather than lose
        // several frames while the controller walks down.
        if let Some(adaptive) = self.config.adaptive {
            let low = adaptive.min_threshold.max(1);
            let mut retries = 0;
            while self.candidates.len() < adaptive.target_min / 2
                && threshold > low
                && retries < MAX_RETRIES
            {
                threshold = (threshold / 2).max(low);
                self.detect_candidates(image, threshold);
                retries += 1;
            }
        }
        self.last_threshold = threshold;
        self.threshold = threshold;
        let count = self.candidates.len();
        self.select(image.width(), image.height());
        if let Some(adaptive) = self.config.adaptive {
            let low = adaptive.min_threshold.max(1);
            let high = adaptive.max_threshold.max(low);
            let t = self.threshold;
            let next = if count < adaptive.target_min {
                t.saturating_sub((t / 4).max(1))
            } else if count > adaptive.target_max {
                t.saturating_add((t / 8).max(1))
            } else {
                t
            };
            self.threshold = next.clamp(low, high);
        }
        &self.selected
    }

    /// Segment test at `threshold` (raised to at least 1) and, if
    /// configured, non-maximum suppression. Returns the candidates in raster
    /// order. Does not touch the adaptive threshold.
    pub fn detect_candidates(&mut self, image: GrayImage<'_>, threshold: u8) -> &[Corner] {
        let threshold = threshold.max(1);
        self.score_map(image, threshold);
        self.candidates.clear();
        let (width, height) = (self.width, self.height);
        for y in 0..height {
            if !self.row_has_corner.get(y).copied().unwrap_or(false) {
                continue;
            }
            let row = &self.scores[y * width..(y + 1) * width];
            let nms = self.config.nonmax_suppression;
            let scores = &self.scores;
            let candidates = &mut self.candidates;
            for_each_nonzero(row, |x, score| {
                if !nms || is_local_max(scores, width, x, y, score) {
                    candidates.push(Corner {
                        x: x as u32,
                        y: y as u32,
                        score,
                    });
                }
            });
        }
        &self.candidates
    }

    /// Fills `self.scores` (0 = not a corner) for the whole image.
    fn score_map(&mut self, image: GrayImage<'_>, threshold: u8) {
        let (width, height) = (image.width(), image.height());
        if width != self.width || height != self.height {
            self.width = width;
            self.height = height;
            self.scores.clear();
            self.scores.resize(width * height, 0);
            self.row_has_corner.clear();
            self.row_has_corner.resize(height, false);
            self.row_flags.clear();
            self.row_flags.resize(width, 0);
            // At most one survivor per 2×2 block: no growth later.
            self.candidates
                .reserve((width.div_ceil(2) + 1) * (height.div_ceil(2) + 1));
        }
        let border = self.config.border_px.max(CIRCLE_RADIUS);
        if width < 2 * border + 1 || height < 2 * border + 1 {
            self.scores.fill(0);
            self.row_has_corner.fill(false);
            return;
        }
        let n = width - 2 * border;
        for y in 0..height {
            let out_row = &mut self.scores[y * width..(y + 1) * width];
            out_row.fill(0);
            self.row_has_corner[y] = false;
            if y < border || y >= height - border {
                continue;
            }
            let rows: [&[u8]; 7] = [
                image.row(y - 3),
                image.row(y - 2),
                image.row(y - 1),
                image.row(y),
                image.row(y + 1),
                image.row(y + 2),
                image.row(y + 3),
            ];
            let flags = &mut self.row_flags[..n];
            prefilter_row(&rows, border, threshold, flags);
            let mut any = false;
            for_each_nonzero(flags, |offset, flag| {
                let x = border + offset;
                if let Some(score) = full_test(&rows, x, threshold, flag) {
                    out_row[x] = score;
                    any = true;
                }
            });
            self.row_has_corner[y] = any;
        }
    }

    /// Picks the kept corners from the candidates (see the module docs).
    fn select(&mut self, width: usize, height: usize) {
        self.selected.clear();
        let max = self.config.max_corners;
        if max == 0 || self.candidates.is_empty() {
            return;
        }
        let wanted = max.min(self.candidates.len());
        if self.selected.capacity() < wanted {
            self.selected.reserve(wanted);
        }
        self.candidates.sort_unstable_by(|a, b| {
            b.score
                .cmp(&a.score)
                .then(a.y.cmp(&b.y))
                .then(a.x.cmp(&b.x))
        });
        let cols = self.config.grid_cols.clamp(1, MAX_GRID_CELLS_PER_SIDE);
        let rows = self.config.grid_rows.clamp(1, MAX_GRID_CELLS_PER_SIDE);
        let cells = cols * rows;
        self.cell_counts.clear();
        self.cell_counts.resize(cells, 0);
        let quota = max.div_ceil(cells);
        let min_distance = self.config.min_distance_px.max(0.0);
        let min_distance_sq = min_distance * min_distance;
        let far_enough = |selected: &[Corner], c: &Corner| {
            min_distance_sq <= 0.0
                || selected.iter().all(|s| {
                    let dx = s.x as f32 - c.x as f32;
                    let dy = s.y as f32 - c.y as f32;
                    dx * dx + dy * dy >= min_distance_sq
                })
        };
        // Pass 1: per-cell quota. Taken candidates get score 0.
        for candidate in self.candidates.iter_mut() {
            if self.selected.len() >= max {
                break;
            }
            let cell_x = (candidate.x as usize * cols / width.max(1)).min(cols - 1);
            let cell_y = (candidate.y as usize * rows / height.max(1)).min(rows - 1);
            let cell = cell_y * cols + cell_x;
            if self.cell_counts[cell] >= quota || !far_enough(&self.selected, candidate) {
                continue;
            }
            self.cell_counts[cell] += 1;
            self.selected.push(*candidate);
            candidate.score = 0;
        }
        // Pass 2: fill up without the quota.
        for candidate in self.candidates.iter() {
            if self.selected.len() >= max {
                break;
            }
            if candidate.score == 0 || !far_enough(&self.selected, candidate) {
                continue;
            }
            self.selected.push(*candidate);
        }
        // Restore the scores of the taken candidates.
        for kept in &self.selected {
            if let Some(c) = self
                .candidates
                .iter_mut()
                .find(|c| c.score == 0 && c.x == kept.x && c.y == kept.y)
            {
                c.score = kept.score;
            }
        }
        self.selected.sort_unstable_by(|a, b| {
            b.score
                .cmp(&a.score)
                .then(a.y.cmp(&b.y))
                .then(a.x.cmp(&b.x))
        });
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::GrayBuffer;
    use crate::synthetic::{Texture, render};
    use proptest::prelude::*;

    /// Obviously correct segment test: some start with 9 pixels all
    /// brighter or all darker.
    fn reference_is_corner(image: GrayImage<'_>, x: usize, y: usize, t: i16) -> bool {
        let p = i16::from(image.get(x, y).unwrap());
        let values: Vec<i16> = CIRCLE
            .iter()
            .map(|(dx, dy)| {
                i16::from(
                    image
                        .get((x as isize + dx) as usize, (y as isize + dy) as usize)
                        .unwrap(),
                )
            })
            .collect();
        (0..16).any(|start| {
            (0..9).all(|k| values[(start + k) % 16] > p + t)
                || (0..9).all(|k| values[(start + k) % 16] < p - t)
        })
    }

    /// Reference score: largest t that still passes.
    fn reference_score(image: GrayImage<'_>, x: usize, y: usize) -> u8 {
        (0..=255i16)
            .rev()
            .find(|&t| reference_is_corner(image, x, y, t))
            .map_or(0, |t| t as u8)
    }

    fn reference_candidates(
        image: GrayImage<'_>,
        threshold: u8,
        border: usize,
        nms: bool,
    ) -> Vec<Corner> {
        let (w, h) = (image.width(), image.height());
        let border = border.max(3);
        let mut map = vec![0u8; w * h];
        for y in border..h.saturating_sub(border) {
            for x in border..w.saturating_sub(border) {
                if reference_is_corner(image, x, y, i16::from(threshold.max(1))) {
                    map[y * w + x] = reference_score(image, x, y);
                }
            }
        }
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let s = map[y * w + x];
                if s == 0 {
                    continue;
                }
                if nms {
                    let mut keep = true;
                    for dy in -1isize..=1 {
                        for dx in -1isize..=1 {
                            if dx == 0 && dy == 0 {
                                continue;
                            }
                            let n =
                                map[((y as isize + dy) as usize) * w + (x as isize + dx) as usize];
                            let earlier = dy < 0 || (dy == 0 && dx < 0);
                            if (earlier && n >= s) || n > s {
                                keep = false;
                            }
                        }
                    }
                    if !keep {
                        continue;
                    }
                }
                out.push(Corner {
                    x: x as u32,
                    y: y as u32,
                    score: s,
                });
            }
        }
        out
    }

    #[test]
    fn isolated_dark_pixel_score() {
        let mut pixels = [200u8; 49];
        pixels[24] = 100;
        let image = GrayImage::from_slice(&pixels, 7, 7).unwrap();
        assert_eq!(corner_score(image, 3, 3), 99);
        assert_eq!(reference_score(image, 3, 3), 99);
        assert_eq!(corner_score(image, 2, 3), 0);
    }

    #[test]
    fn arc_of_eight_is_not_a_corner_but_nine_is() {
        for arc in [8usize, 9, 12] {
            let mut buffer = GrayBuffer::new(7, 7).unwrap();
            buffer.as_mut_slice().fill(100);
            for (dx, dy) in CIRCLE.iter().take(arc) {
                buffer.row_mut((3 + dy) as usize)[(3 + dx) as usize] = 160;
            }
            let score = corner_score(buffer.view(), 3, 3);
            assert_eq!(score > 0, arc >= 9, "arc {arc}");
            if arc >= 9 {
                assert_eq!(score, 59);
            }
        }
    }

    #[test]
    fn textured_frame_matches_reference() {
        let frame = render(&Texture::new(3), 64, 48, 1.0, [0.0, 0.0]);
        let mut detector = FastDetector::new(FastConfig::default());
        for nms in [false, true] {
            detector.config.nonmax_suppression = nms;
            let fast = detector.detect_candidates(frame.view(), 10).to_vec();
            let reference = reference_candidates(frame.view(), 10, 4, nms);
            assert!(!reference.is_empty());
            assert_eq!(fast, reference, "nms {nms}");
        }
    }

    #[test]
    fn selection_respects_cap_distance_and_order() {
        let frame = render(&Texture::new(5), 160, 120, 1.0, [0.0, 0.0]);
        let config = FastConfig {
            adaptive: None,
            threshold: 8,
            ..FastConfig::default()
        };
        let mut detector = FastDetector::new(config);
        let corners = detector.detect(frame.view()).to_vec();
        assert_eq!(corners.len(), config.max_corners);
        for (i, a) in corners.iter().enumerate() {
            for b in &corners[i + 1..] {
                let d2 = (a.x as f32 - b.x as f32).powi(2) + (a.y as f32 - b.y as f32).powi(2);
                assert!(d2 >= 25.0);
                assert!(a.score >= b.score);
            }
        }
        // Spread: every grid cell has some corner.
        for cell in 0..12 {
            let (cx, cy) = (cell % 4, cell / 4);
            assert!(
                corners
                    .iter()
                    .any(|c| (c.x as usize * 4 / 160) == cx && (c.y as usize * 3 / 120) == cy)
            );
        }
    }

    #[test]
    fn adaptive_threshold_moves_towards_band() {
        let frame = render(&Texture::new(1), 160, 120, 1.0, [0.0, 0.0]);
        let mut detector = FastDetector::new(FastConfig {
            threshold: 60,
            ..FastConfig::default()
        });
        for _ in 0..30 {
            detector.detect(frame.view());
        }
        let count = detector.candidates().len();
        let a = AdaptiveThreshold::default();
        assert!(
            (a.target_min..=a.target_max).contains(&count)
                || detector.threshold() == a.min_threshold,
            "{count} candidates at threshold {}",
            detector.threshold()
        );
    }

    #[test]
    fn tiny_and_blank_images_give_nothing() {
        let mut detector = FastDetector::new(FastConfig::default());
        let blank = GrayBuffer::new(5, 5).unwrap();
        assert!(detector.detect(blank.view()).is_empty());
        let blank = GrayBuffer::new(50, 40).unwrap();
        assert!(detector.detect(blank.view()).is_empty());
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(64))]
        #[test]
        fn fast_equals_reference(
            seed in any::<u64>(),
            width in 7usize..40,
            height in 7usize..40,
            threshold in 0u8..80,
            nms in any::<bool>(),
            levels in 2u32..6,
        ) {
            // Random images with few gray levels make ties and corners common.
            let mut rng = looming_core::rng::SplitMix64::new(seed);
            let step = 255 / (levels - 1);
            let data: Vec<u8> = (0..width * height)
                .map(|_| (rng.next_below(levels) * step) as u8)
                .collect();
            let image = GrayImage::from_slice(&data, width, height).unwrap();
            let mut detector = FastDetector::new(FastConfig {
                nonmax_suppression: nms,
                border_px: 3,
                ..FastConfig::default()
            });
            let fast = detector.detect_candidates(image, threshold).to_vec();
            let reference = reference_candidates(image, threshold, 3, nms);
            prop_assert_eq!(fast, reference);
        }
    }
}
