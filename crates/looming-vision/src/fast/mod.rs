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
//! Speed: each row goes by blocks of 16 pixels in `wide` byte vectors
//! (SSE2, NEON, or a portable fallback; no `unsafe`). A prefilter (a 9-arc
//! holds one pixel of each opposite pair (0, 8), (4, 12), (2, 10), (6, 14))
//! marks, without a branch, the blocks that can hold a corner in a bitmap;
//! only those blocks then get the exact test and the score of all 16 pixels
//! at once in byte-vector minima and maxima (no per-pixel gathering of the
//! circle), their corners read off a `move_mask`. (A branch per block, or
//! per prefilter stage, mispredicts on every new frame.)
//! Scores live in a ring of three rows; a row is suppressed as soon as the
//! next one is known, walking only its corners, and only written scores are
//! cleared. All buffers are kept between frames.

mod segment_test;

use alloc::vec::Vec;

use crate::error::require;
use crate::{GrayImage, VisionError};
use segment_test::{LANES, Prefilter, block_scores, full_test, nonzero_lanes, score_from_values};
use wide::u8x16;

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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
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
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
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

impl AdaptiveThreshold {
    /// Checks the band and bounds: `1 ≤ min_threshold ≤ max_threshold` and
    /// `target_min ≤ target_max`.
    pub fn validate(&self) -> Result<(), VisionError> {
        require(
            self.min_threshold >= 1,
            "AdaptiveThreshold.min_threshold",
            f64::from(self.min_threshold),
            "at least 1",
        )?;
        require(
            self.max_threshold >= self.min_threshold,
            "AdaptiveThreshold.max_threshold",
            f64::from(self.max_threshold),
            "at least min_threshold",
        )?;
        require(
            self.target_max >= self.target_min,
            "AdaptiveThreshold.target_max",
            self.target_max as f64,
            "at least target_min",
        )
    }
}

impl FastConfig {
    /// Checks every setting: a threshold of at least 1 (within the adaptive
    /// bounds, if any), a border of at least [`CIRCLE_RADIUS`], a finite
    /// non-negative minimum distance, at least one corner, a grid of
    /// `1..=MAX_GRID_CELLS_PER_SIDE` cells per side.
    pub fn validate(&self) -> Result<(), VisionError> {
        require(
            self.threshold >= 1,
            "FastConfig.threshold",
            f64::from(self.threshold),
            "at least 1",
        )?;
        require(
            self.border_px >= CIRCLE_RADIUS,
            "FastConfig.border_px",
            self.border_px as f64,
            "at least 3",
        )?;
        require(
            self.min_distance_px.is_finite() && self.min_distance_px >= 0.0,
            "FastConfig.min_distance_px",
            f64::from(self.min_distance_px),
            "finite, ≥ 0",
        )?;
        require(
            self.max_corners >= 1,
            "FastConfig.max_corners",
            self.max_corners as f64,
            "at least 1",
        )?;
        let cells = 1..=MAX_GRID_CELLS_PER_SIDE;
        require(
            cells.contains(&self.grid_cols),
            "FastConfig.grid_cols",
            self.grid_cols as f64,
            "1..=64",
        )?;
        require(
            cells.contains(&self.grid_rows),
            "FastConfig.grid_rows",
            self.grid_rows as f64,
            "1..=64",
        )?;
        if let Some(adaptive) = self.adaptive {
            adaptive.validate()?;
            require(
                (adaptive.min_threshold..=adaptive.max_threshold).contains(&self.threshold),
                "FastConfig.threshold",
                f64::from(self.threshold),
                "within the adaptive bounds",
            )?;
        }
        Ok(())
    }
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
    let centre = image.get(x, y).unwrap_or(0);
    let values = CIRCLE.map(|(dx, dy)| {
        let px = (x as isize + dx) as usize;
        let py = (y as isize + dy) as usize;
        image.get(px, py).unwrap_or(0)
    });
    score_from_values(values, centre)
}

/// 3×3 non-maximum test (see the module docs) of `score` at column `x` of
/// the middle one of three consecutive score rows. Corners are at least
/// [`CIRCLE_RADIUS`] from the edge, so all neighbours exist.
#[inline]
fn is_local_max(above: &[u8], row: &[u8], below: &[u8], x: usize, score: u8) -> bool {
    let three = |r: &[u8]| -> [u8; 3] {
        r.get(x.wrapping_sub(1)..)
            .and_then(|r| r.first_chunk::<3>())
            .copied()
            .unwrap_or([0; 3])
    };
    let [a0, a1, a2] = three(above);
    let [left, _, right] = three(row);
    let [b0, b1, b2] = three(below);
    score > a0.max(a1).max(a2).max(left) && score >= right.max(b0).max(b1).max(b2)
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
/// let mut detector = FastDetector::new(FastConfig::default())?;
/// let corners = detector.detect(frame.view());
/// assert_eq!(corners.len(), 4);
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone)]
pub struct FastDetector {
    config: FastConfig,
    threshold: u8,
    last_threshold: u8,
    /// Scores of three consecutive rows (ring, row `y` in slot `y % 3`;
    /// 0 = not a corner), for the suppression.
    ring: Vec<u8>,
    /// Columns of the corners of each ring slot, to clear them.
    ring_columns: [Vec<u32>; 3],
    width: usize,
    height: usize,
    candidates: Vec<Corner>,
    /// Scratch for sorting the candidates.
    sorted: Vec<Corner>,
    selected: Vec<Corner>,
    cell_counts: Vec<usize>,
}

impl FastDetector {
    /// A detector with `config`; the threshold starts at `config.threshold`.
    /// [`VisionError::InvalidConfig`] when a setting is out of range (see
    /// [`FastConfig::validate`]).
    pub fn new(config: FastConfig) -> Result<Self, VisionError> {
        config.validate()?;
        let mut detector = Self {
            config,
            threshold: 1,
            last_threshold: 1,
            ring: Vec::new(),
            ring_columns: [Vec::new(), Vec::new(), Vec::new()],
            width: 0,
            height: 0,
            candidates: Vec::new(),
            sorted: Vec::new(),
            selected: Vec::new(),
            cell_counts: Vec::new(),
        };
        detector.reset();
        Ok(detector)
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
            Some(adaptive) => self.last_threshold <= adaptive.min_threshold,
            None => true,
        }
    }

    /// Restores the initial threshold.
    pub fn reset(&mut self) {
        self.threshold = self.config.threshold;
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
            let low = adaptive.min_threshold;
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
            let (low, high) = (adaptive.min_threshold, adaptive.max_threshold);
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
    ///
    /// Rows are tested one at a time into a ring of three score rows; row
    /// `y − 1` is suppressed as soon as row `y` is known, walking only its
    /// corners. Only the written scores are cleared again.
    pub fn detect_candidates(&mut self, image: GrayImage<'_>, threshold: u8) -> &[Corner] {
        let threshold = threshold.max(1);
        let (width, height) = (image.width(), image.height());
        if width != self.width || height != self.height {
            self.width = width;
            self.height = height;
            self.ring.clear();
            self.ring.resize(3 * width, 0);
            for columns in &mut self.ring_columns {
                columns.clear();
                columns.reserve(width);
            }
            // At most one survivor per 2×2 block: no growth later.
            let survivors = (width.div_ceil(2) + 1) * (height.div_ceil(2) + 1);
            self.candidates.reserve(survivors);
            self.sorted.reserve(survivors);
        }
        for slot in 0..3 {
            self.clear_slot(slot);
        }
        self.candidates.clear();
        let border = self.config.border_px;
        if width < 2 * border + 1 || height < 2 * border + 1 {
            return &self.candidates;
        }
        let nms = self.config.nonmax_suppression;
        let last = height - border - 1;
        for y in border..=last {
            self.clear_slot(y % 3);
            self.test_row(image, y, border, threshold);
            if nms && y > border && !self.ring_columns[(y - 1) % 3].is_empty() {
                self.suppress_row(y - 1);
            }
        }
        if nms {
            // The row below the last one has no corners.
            self.clear_slot((last + 1) % 3);
            self.suppress_row(last);
        }
        &self.candidates
    }

    /// Zeroes the scores of ring slot `slot` and forgets its corners.
    fn clear_slot(&mut self, slot: usize) {
        let width = self.width;
        debug_assert!(
            slot < 3 && self.ring.len() == 3 * width,
            "ring sized for the frame"
        );
        let Some(scores) = self.ring.get_mut(slot * width..(slot + 1) * width) else {
            return;
        };
        let columns = &mut self.ring_columns[slot % 3];
        for &x in columns.iter() {
            if let Some(score) = scores.get_mut(x as usize) {
                *score = 0;
            }
        }
        columns.clear();
    }

    /// Segment test of row `y` (at least `border` from every edge) into
    /// ring slot `y % 3`; without suppression, its corners go straight to
    /// the candidates.
    fn test_row(&mut self, image: GrayImage<'_>, y: usize, border: usize, threshold: u8) {
        let width = self.width;
        let slot = y % 3;
        let nms = self.config.nonmax_suppression;
        let columns = &mut self.ring_columns[slot];
        let Some(scores) = self.ring.get_mut(slot * width..(slot + 1) * width) else {
            debug_assert!(false, "the score ring holds three rows of the frame");
            return;
        };
        let candidates = &mut self.candidates;
        let mut found = |x: usize, score: u8| {
            if nms {
                if let Some(s) = scores.get_mut(x) {
                    *s = score;
                    columns.push(x as u32);
                }
            } else {
                candidates.push(Corner {
                    x: x as u32,
                    y: y as u32,
                    score,
                });
            }
        };
        // All seven rows exactly `width` long, from one slice of the image
        // holding the band: one bounds check, then offsets within it. No
        // overflow: the image is at least 7 rows high here, and a valid
        // `GrayImage` holds `(height − 1) · stride + width` bytes.
        let stride = image.stride();
        let Some(rows) = (y - CIRCLE_RADIUS)
            .checked_mul(stride)
            .and_then(|top| image.data().get(top..)?.get(..6 * stride + width))
        else {
            debug_assert!(false, "row {y} is at least 3 rows from the edges");
            return;
        };
        let row = |dy: usize| rows.get(dy * stride..)?.get(..width);
        let (Some(r0), Some(r1), Some(r2), Some(r3), Some(r4), Some(r5), Some(r6)) =
            (row(0), row(1), row(2), row(3), row(4), row(5), row(6))
        else {
            debug_assert!(false, "the band holds seven rows of the frame");
            return;
        };
        let band = [r0, r1, r2, r3, r4, r5, r6];
        let n = width - 2 * border;
        if n < LANES {
            // Narrow image: pixel by pixel.
            for x in border..width - border {
                if let Some(score) = full_test(&band, x, threshold) {
                    found(x, score);
                }
            }
            return;
        }
        let Some(prefilter) = Prefilter::new(&band, border, n, threshold) else {
            debug_assert!(false, "the prefilter spans the band's rows");
            return;
        };
        // Block `b` starts at pixel `b · LANES`, except the last one, which
        // ends at `n` and overlaps the one before it (its lanes before
        // `b · LANES` are skipped). First a branch-free bitmap of the blocks
        // that pass the prefilter, 64 blocks at a time, then only those:
        // a branch per block would mispredict on every new frame.
        let blocks = n.div_ceil(LANES);
        let mut first = 0;
        while first < blocks {
            let count = (blocks - first).min(64);
            // Two blocks per step (one loop overhead and one bitmap update
            // for both).
            let passes = |block: usize| {
                let (bright, dark) = prefilter.margins((block * LANES).min(n - LANES));
                u64::from(nonzero_lanes(bright | dark) != 0)
            };
            let mut bitmap = 0u64;
            let mut i = 0;
            while i + 1 < count {
                bitmap |= (passes(first + i) | (passes(first + i + 1) << 1)) << i;
                i += 2;
            }
            if i < count {
                bitmap |= passes(first + i) << i;
            }
            while bitmap != 0 {
                let b = first + bitmap.trailing_zeros() as usize;
                bitmap &= bitmap - 1;
                let start = (b * LANES).min(n - LANES);
                let (bright, dark) = prefilter.margins(start);
                // The lanes not tested yet, as a bit mask.
                let fresh = (0xFFFF_u32 << (b * LANES - start)) & 0xFFFF;
                let bright = nonzero_lanes(bright) & fresh != 0;
                let dark = nonzero_lanes(dark) & fresh != 0;
                let x0 = border + start;
                if (bright || dark)
                    && let Some(scores) = block_scores(&band, x0, threshold, bright, dark)
                {
                    let mut corners = nonzero_lanes(u8x16::new(scores)) & fresh;
                    while corners != 0 {
                        let lane = corners.trailing_zeros() as usize;
                        corners &= corners - 1;
                        if let Some(&score) = scores.get(lane) {
                            found(x0 + lane, score);
                        }
                    }
                }
            }
            first += count;
        }
    }

    /// Appends the corners of row `y` (ring slot `y % 3`) that survive the
    /// 3×3 suppression; rows `y − 1` and `y + 1` are in the other slots.
    fn suppress_row(&mut self, y: usize) {
        let width = self.width;
        let slot = |row: usize| row % 3 * width..(row % 3 + 1) * width;
        let (Some(above), Some(row), Some(below)) = (
            self.ring.get(slot(y + 2)),
            self.ring.get(slot(y)),
            self.ring.get(slot(y + 1)),
        ) else {
            debug_assert!(false, "the score ring holds three rows of the frame");
            return;
        };
        let columns = &self.ring_columns[y % 3];
        for &x in columns {
            let x = x as usize;
            let score = row.get(x).copied().unwrap_or(0);
            if is_local_max(above, row, below, x, score) {
                self.candidates.push(Corner {
                    x: x as u32,
                    y: y as u32,
                    score,
                });
            }
        }
    }

    /// Sorts the candidates strongest first, ties in raster order: a stable
    /// counting sort on the score of the raster-ordered candidates.
    fn sort_candidates(&mut self) {
        let mut starts = [0usize; 256];
        for c in &self.candidates {
            starts[usize::from(c.score)] += 1;
        }
        // Bucket `s` starts after all the higher scores.
        let mut next = 0;
        for count in starts.iter_mut().rev() {
            let here = next;
            next += *count;
            *count = here;
        }
        self.sorted.clear();
        self.sorted.resize(
            self.candidates.len(),
            Corner {
                x: 0,
                y: 0,
                score: 0,
            },
        );
        for &c in &self.candidates {
            let slot = &mut starts[usize::from(c.score)];
            if let Some(dst) = self.sorted.get_mut(*slot) {
                *dst = c;
            }
            *slot += 1;
        }
        core::mem::swap(&mut self.candidates, &mut self.sorted);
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
        self.sort_candidates();
        let (cols, rows) = (self.config.grid_cols, self.config.grid_rows);
        let cells = cols * rows;
        self.cell_counts.clear();
        self.cell_counts.resize(cells, 0);
        let quota = max.div_ceil(cells);
        let min_distance = self.config.min_distance_px;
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
        let first_pass = self.selected.len();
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
        // Restore the scores of the candidates taken in pass 1: the only
        // ones with score 0, in the order they were taken.
        let mut taken = self.selected[..first_pass].iter();
        for candidate in self.candidates.iter_mut().filter(|c| c.score == 0) {
            match taken.next() {
                Some(kept) => candidate.score = kept.score,
                None => break,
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
mod tests;
