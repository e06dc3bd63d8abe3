//! The FAST-9 segment test and score, per pixel and for 16 pixels at
//! once (see the parent module for the definitions).
//!
//! [`Prefilter`] gives, 16 pixels at a time in `wide` byte vectors, the
//! pixels of a row that can be corners (a 9-arc holds one pixel of each
//! opposite pair of the circle); [`block_scores`] then computes the exact
//! score of 16 consecutive pixels in byte-vector minima and maxima over the
//! 16 arcs of nine, for the blocks that have such a pixel. [`score_from_values`]
//! is the same arc formula for one pixel.

use wide::u8x16;

use super::CIRCLE_RADIUS;

/// The 16 circle values around `(x, 3)` of the 7-row band `rows`, in
/// [`CIRCLE`](super::CIRCLE) order; `None` when the circle leaves a row.
#[inline(always)]
pub(super) fn circle_values(rows: &[&[u8]; 7], x: usize) -> Option<[u8; 16]> {
    let left = x.checked_sub(CIRCLE_RADIUS)?;
    // The 7×7 neighbourhood, one bounds check per row.
    let b: [&[u8; 7]; 7] = [
        rows[0].get(left..)?.first_chunk::<7>()?,
        rows[1].get(left..)?.first_chunk::<7>()?,
        rows[2].get(left..)?.first_chunk::<7>()?,
        rows[3].get(left..)?.first_chunk::<7>()?,
        rows[4].get(left..)?.first_chunk::<7>()?,
        rows[5].get(left..)?.first_chunk::<7>()?,
        rows[6].get(left..)?.first_chunk::<7>()?,
    ];
    // The circle's taps in the block, as one 128-bit word (which keeps the
    // compiler's vectoriser on the byte-vector path).
    let values = CIRCLE_TAPS.map(|(row, column)| b[row][column]);
    Some(core::hint::black_box(u128::from_le_bytes(values)).to_le_bytes())
}

/// `values` rotated left by `K` lanes: lane `i` holds `values[(i + K) % 16]`.
#[inline(always)]
pub(super) fn rotate<const K: usize>(values: [u8; 16]) -> [u8; 16] {
    core::array::from_fn(|i| values[(i + K) % 16])
}

#[inline(always)]
pub(super) fn lanewise_min(a: [u8; LANES], b: [u8; LANES]) -> [u8; LANES] {
    core::array::from_fn(|i| a[i].min(b[i]))
}

#[inline(always)]
pub(super) fn lanewise_max(a: [u8; LANES], b: [u8; LANES]) -> [u8; LANES] {
    core::array::from_fn(|i| a[i].max(b[i]))
}

/// The best bright 9-arc of the circular `values`: the largest, over the
/// 16 arcs of 9 contiguous lanes, of the arc's minimum. Sliding minima by
/// doubling (runs of 2, 4, 8, then 9) on whole 16-lane rotations, then a
/// maximum over the lanes, also by doubling; written lane-wise so that it
/// compiles to a few byte-vector minima, maxima and shifts.
#[inline(always)]
pub(super) fn best_arc_min(values: [u8; 16]) -> u8 {
    let min2 = lanewise_min(values, rotate::<1>(values));
    let min4 = lanewise_min(min2, rotate::<2>(min2));
    let min8 = lanewise_min(min4, rotate::<4>(min4));
    let min9 = lanewise_min(min8, rotate::<8>(values));
    let max = lanewise_max(min9, rotate::<8>(min9));
    let max = lanewise_max(max, rotate::<4>(max));
    let max = lanewise_max(max, rotate::<2>(max));
    let max = lanewise_max(max, rotate::<1>(max));
    max[0]
}

/// The best dark 9-arc: the smallest, over the 16 arcs, of the arc's
/// maximum ([`best_arc_min`] with minima and maxima swapped).
#[inline(always)]
pub(super) fn best_arc_max(values: [u8; 16]) -> u8 {
    let max2 = lanewise_max(values, rotate::<1>(values));
    let max4 = lanewise_max(max2, rotate::<2>(max2));
    let max8 = lanewise_max(max4, rotate::<4>(max4));
    let max9 = lanewise_max(max8, rotate::<8>(values));
    let min = lanewise_min(max9, rotate::<8>(max9));
    let min = lanewise_min(min, rotate::<4>(min));
    let min = lanewise_min(min, rotate::<2>(min));
    let min = lanewise_min(min, rotate::<1>(min));
    min[0]
}

/// Exact segment test and score of pixel `x` of the band's middle row:
/// its score when it is a corner at `threshold` (≥ 1), else `None`.
///
/// With `v` the circle values and `c` the centre, the best bright arc has
/// contrast `max over arcs of min(v) − c` and the best dark arc `c − min
/// over arcs of max(v)`; the score is the larger minus 1, and the pixel is
/// a corner at `t` exactly when that larger one exceeds `t`.
#[inline]
pub(super) fn full_test(rows: &[&[u8]; 7], x: usize, threshold: u8) -> Option<u8> {
    let values = circle_values(rows, x)?;
    let centre = *rows[3].get(x)?;
    let best = best_arc_contrast(values, centre);
    (best > i16::from(threshold)).then(|| (best - 1) as u8)
}

/// `max(max over arcs of min(v) − c, c − min over arcs of max(v))`: the
/// largest `t + 1` at which the pixel is a corner (≤ 0 when it is none at
/// any threshold).
#[inline(always)]
pub(super) fn best_arc_contrast(values: [u8; 16], centre: u8) -> i16 {
    let bright = i16::from(best_arc_min(values)) - i16::from(centre);
    let dark = i16::from(centre) - i16::from(best_arc_max(values));
    bright.max(dark)
}

/// FAST score from the circle values and the centre (0: not a corner).
#[inline]
pub(super) fn score_from_values(values: [u8; 16], centre: u8) -> u8 {
    (best_arc_contrast(values, centre) - 1).clamp(0, 255) as u8
}

/// Pixels per block of the vectorised test.
pub(super) const LANES: usize = 16;

/// Pixels of a band row read for one block: the block and 3 either side.
pub(super) const SPAN: usize = LANES + 2 * CIRCLE_RADIUS;

/// The first test of the pixels `x0..x0 + n` of the band's middle row,
/// [`LANES`] at a time: a 9-arc holds one pixel of each opposite pair
/// (0, 8), (4, 12), (2, 10), (6, 14) of the circle, so a bright arc needs
/// the smallest of the four pair maxima above `c + t`, a dark one the
/// largest of the four pair minima below `c − t`. Saturating `u8`
/// arithmetic is exact: `v > 255` and `v < 0` are impossible.
///
/// The pairs lie in band rows 0, 1, 3, 5 and 6, at most [`CIRCLE_RADIUS`]
/// columns either side of the pixel: each of those rows is kept from
/// `x0 − 3` on, all `n + 6` long, so that a block reads one [`SPAN`] of
/// each at constant offsets after one bounds check (and five row pointers
/// stay in registers).
pub(super) struct Prefilter<'a> {
    /// Band rows 0, 1, 3, 5 and 6, each from `x0 − 3`, `n + 6` long.
    rows: [&'a [u8]; 5],
    /// `t` in every lane.
    threshold: u8x16,
}

impl<'a> Prefilter<'a> {
    /// The prefilter of `n` pixels from `x0` (at least [`CIRCLE_RADIUS`]
    /// from the band's edges); `None` when a circle leaves the band.
    #[inline(always)]
    pub(super) fn new(band: &[&'a [u8]; 7], x0: usize, n: usize, threshold: u8) -> Option<Self> {
        let left = x0.checked_sub(CIRCLE_RADIUS)?;
        let span = n.checked_add(2 * CIRCLE_RADIUS)?;
        let row = |r: usize| band[r].get(left..)?.get(..span);
        Some(Self {
            rows: [row(0)?, row(1)?, row(3)?, row(5)?, row(6)?],
            threshold: u8x16::splat(threshold),
        })
    }

    /// The bright and dark margins of the [`LANES`] pixels from `start`
    /// (at most `n − LANES`; zero margins past it): non-zero in the lanes
    /// where a bright, respectively dark, arc is possible.
    #[inline(always)]
    pub(super) fn margins(&self, start: usize) -> (u8x16, u8x16) {
        let none = (u8x16::splat(0), u8x16::splat(0));
        let span = |row: &'a [u8]| row.get(start..)?.first_chunk::<SPAN>();
        let [
            Some(top),
            Some(upper),
            Some(middle),
            Some(lower),
            Some(bottom),
        ] = self.rows.map(span)
        else {
            return none;
        };
        // Lanes of a span shifted by `dx` (constant offsets: no checks).
        let at = |span: &[u8; SPAN], dx: usize| -> u8x16 {
            let mut lanes = [0u8; LANES];
            lanes.copy_from_slice(&span[dx..dx + LANES]);
            u8x16::new(lanes)
        };
        let r = CIRCLE_RADIUS;
        let centre = at(middle, r);
        let pairs = [
            (at(top, r), at(bottom, r)),
            (at(middle, r + 3), at(middle, r - 3)),
            (at(upper, r + 2), at(lower, r - 2)),
            (at(lower, r + 2), at(upper, r - 2)),
        ];
        let mut min_of_max = u8x16::splat(u8::MAX);
        let mut max_of_min = u8x16::splat(0);
        for (a, b) in pairs {
            min_of_max = min_of_max.min(a.max(b));
            max_of_min = max_of_min.max(a.min(b));
        }
        (
            min_of_max.saturating_sub(centre.saturating_add(self.threshold)),
            centre
                .saturating_sub(self.threshold)
                .saturating_sub(max_of_min),
        )
    }
}

/// Bit `i` set when lane `i` of `v` is non-zero.
#[inline(always)]
pub(super) fn nonzero_lanes(v: u8x16) -> u32 {
    !(v.cmp_eq(u8x16::splat(0)).move_mask() as u32) & 0xFFFF
}

/// Exact segment test of the [`LANES`] pixels `x0..x0 + LANES` of the
/// band's middle row at once (lane `i` is pixel `x0 + i`), in byte-vector
/// operations: each lane's score when it is a corner at `threshold` (≥ 1),
/// else 0. `bright` / `dark` say whether any lane passed that polarity of
/// the [`Prefilter`]; a polarity none passed is not computed (it cannot
/// give a corner's best arc: the other polarity then exceeds the
/// threshold). `None` when the circles leave the band.
///
/// Per lane: the best bright arc has contrast `max over arcs of min(v) − c`,
/// the best dark one `c − min over arcs of max(v)` (saturated at 0); the
/// pixel is a corner when the larger exceeds the threshold, and its score
/// is that contrast minus 1. Arc minima as sliding-window minima over the
/// circle ([`best_arcs`]), each step one byte-vector minimum.
#[inline(always)]
pub(super) fn block_scores(
    band: &[&[u8]; 7],
    x0: usize,
    threshold: u8,
    bright: bool,
    dark: bool,
) -> Option<[u8; LANES]> {
    let left = x0.checked_sub(CIRCLE_RADIUS)?;
    let mut windows = [&[0u8; SPAN]; 7];
    for (window, row) in windows.iter_mut().zip(band) {
        *window = row.get(left..)?.first_chunk::<SPAN>()?;
    }
    // The circle pixels of the 16 lanes: constant indices into the
    // fixed-size windows, so no further checks.
    let circle = |w: &[&[u8; SPAN]; 7]| -> [[u8; LANES]; 16] {
        let tap = |i: usize| lanes_at(w[CIRCLE_TAPS[i].0], CIRCLE_TAPS[i].1);
        [
            tap(0),
            tap(1),
            tap(2),
            tap(3),
            tap(4),
            tap(5),
            tap(6),
            tap(7),
            tap(8),
            tap(9),
            tap(10),
            tap(11),
            tap(12),
            tap(13),
            tap(14),
            tap(15),
        ]
    };
    let centre = lanes_at(windows[3], CIRCLE_RADIUS);
    let mut contrast = [0u8; LANES];
    if bright {
        let best = best_arcs(&circle(&windows), lanewise_min, lanewise_max);
        for ((c, &b), &p) in contrast.iter_mut().zip(&best).zip(&centre) {
            *c = b.saturating_sub(p);
        }
    }
    if dark {
        // Read again rather than kept from the bright pass: sixteen
        // vectors would not stay in registers across it, and reloading
        // them from the image is cheaper than spilling them.
        let windows = core::hint::black_box(&windows);
        let best = best_arcs(&circle(windows), lanewise_max, lanewise_min);
        for ((c, &b), &p) in contrast.iter_mut().zip(&best).zip(&centre) {
            *c = (*c).max(p.saturating_sub(b));
        }
    }
    Some(contrast.map(|c| if c > threshold { c - 1 } else { 0 }))
}

/// The band rows and columns (offsets in a [`SPAN`] window, the block's
/// first pixel at [`CIRCLE_RADIUS`]; equally, in the 7×7 neighbourhood of
/// one pixel) of the circle, in [`CIRCLE`](super::CIRCLE) order: each
/// `(dx, dy)` moved by the radius. Checked at compile time to stay inside
/// the band and inside a window (a tap past a window would read zeros,
/// silently).
const CIRCLE_TAPS: [(usize, usize); 16] = {
    let radius = CIRCLE_RADIUS as isize;
    let mut taps = [(0, 0); 16];
    let mut index = 0;
    while index < 16 {
        let (dx, dy) = super::CIRCLE[index];
        let (row, column) = ((dy + radius) as usize, (dx + radius) as usize);
        assert!(row < 7 && column <= SPAN - LANES);
        taps[index] = (row, column);
        index += 1;
    }
    taps
};

/// The [`LANES`] bytes of `window` from `from` (at most `SPAN − LANES`).
#[inline(always)]
fn lanes_at(window: &[u8; SPAN], from: usize) -> [u8; LANES] {
    let mut lanes = [0u8; LANES];
    if let Some(bytes) = window.get(from..from + LANES) {
        lanes.copy_from_slice(bytes);
    }
    lanes
}

/// Lane-wise `outer` over the 16 arcs of `inner` over each arc's 9 circle
/// pixels (bright: `inner` = min, `outer` = max).
///
/// The arc minima are sliding-window minima over the circle read twice
/// round (`d[i] = circle[i mod 16]`), computed as van Herk / Gil-Werman
/// do: with blocks of 9 (`0..9`, `9..18`, `18..27`), an arc `k..=k + 8`
/// is the suffix of its first block from `k` and the prefix of the next up
/// to `k + 8`, so suffix and prefix runs give all 16 arcs in 42 lane-wise
/// operations instead of 64 by doubling.
#[inline(always)]
pub(super) fn best_arcs<I, O>(circle: &[[u8; LANES]; 16], inner: I, outer: O) -> [u8; LANES]
where
    I: Fn([u8; LANES], [u8; LANES]) -> [u8; LANES],
    O: Fn([u8; LANES], [u8; LANES]) -> [u8; LANES],
{
    let d = |i: usize| circle[i % 16];
    // suffix[i]: `inner` over d[i ..= end of i's block], for i in 0..18.
    let mut suffix = [[0u8; LANES]; 18];
    suffix[8] = d(8);
    for i in (0..8).rev() {
        suffix[i] = inner(d(i), suffix[i + 1]);
    }
    suffix[17] = d(17);
    for i in (9..17).rev() {
        suffix[i] = inner(d(i), suffix[i + 1]);
    }
    // prefix[i]: `inner` over d[start of i's block ..= i], for i in 9..24.
    let mut prefix = [[0u8; LANES]; 24];
    prefix[9] = d(9);
    for i in 10..17 {
        prefix[i] = inner(prefix[i - 1], d(i));
    }
    prefix[18] = d(18);
    for i in 19..24 {
        prefix[i] = inner(prefix[i - 1], d(i));
    }
    // Arcs 0 and 9 are whole blocks; the others straddle two.
    let mut run9 = [[0u8; LANES]; 16];
    run9[0] = suffix[0];
    run9[9] = suffix[9];
    for k in 1..9 {
        run9[k] = inner(suffix[k], prefix[k + 8]);
    }
    for k in 10..16 {
        run9[k] = inner(suffix[k], prefix[k + 8]);
    }
    // Balanced reduction over the 16 arcs.
    let mut width = 8;
    while width > 0 {
        for k in 0..width {
            run9[k] = outer(run9[k], run9[k + width]);
        }
        width /= 2;
    }
    run9[0]
}
