//! The fused sampling and mismatch of [`super::vector::sample_mismatch`]
//! for windows 9 to 12 pixels wide (the default 11 × 11 among them), with
//! fewer wasted lanes.
//!
//! A 16-cell block per window row leaves 5 of 16 lanes idle for an 11-wide
//! window. Here each row is an 8-cell **head** (cells `0..8`, one `i16x8`)
//! and a 4-cell **tail** (cells `8..12`), and the tails of two consecutive
//! rows share one vector: 12 vectors of work per row pair instead of 16
//! blocks' 4 half-vectors × 2 rows. Each source row is loaded and widened
//! once and serves as the bottom of one grid row and the top of the next.
//! Tail cells past the window (cell 11 of an 11-wide row, or the row after
//! the last one) meet zero gradients, so they add nothing. The arithmetic
//! per cell is the one of the block kernel: same samples, same exact sums.
//! A grid on source pixels (the one iteration of a backward track, which
//! starts on the integer corner) takes the pixels, scaled, without
//! interpolating.

use bytemuck::cast;
use wide::{i16x8, i32x4};

use super::vector::{Grid, SourceRow, pixel_samples};

/// Cells of a row's head.
const HEAD: usize = 8;

/// Cells of a row's tail (two rows' tails fill one vector).
const TAIL: usize = 4;

/// Window sides this kernel handles: a head and a partial or whole tail.
pub(super) const SIDES: core::ops::RangeInclusive<usize> = HEAD + 1..=HEAD + TAIL;

/// The low four lanes of `a`, then the low four of `b`.
#[inline(always)]
fn low_quads<T: bytemuck::Pod>(a: T, b: T) -> T {
    let (a, b): ([u64; 2], [u64; 2]) = (cast(a), cast(b));
    cast([a[0], b[0]])
}

/// Eight cells of `cells` from `at`.
#[inline(always)]
fn load(cells: &[i16], at: usize) -> Option<i16x8> {
    let eight: [i16; 8] = cells.get(at..at + 8)?.try_into().ok()?;
    Some(i16x8::from(eight))
}

/// `(Σ (t − p)·gx, Σ (t − p)·gy)` over the `n × n` window (`n` in
/// [`SIDES`]) whose matched cells `p` are sampled from `grid`, rows
/// `stride` apart in `template`, `grad_x` and `grad_y`, whose cells past
/// `n` in a row, and whose row `n`, must have zero gradients (the arrays
/// reach at least `n · stride + 16` cells). With `patch`, the window's real
/// cells are also stored there. The same totals as the block kernel;
/// `None` when `n` is outside [`SIDES`], `stride < 12`, or an array or the
/// grid is too short.
#[inline(always)]
pub(super) fn sample_mismatch(
    grid: &Grid<'_>,
    window: (usize, usize),
    template: &[i16],
    gradient: (&[i16], &[i16]),
    patch: Option<&mut [i16]>,
) -> Option<(i64, i64)> {
    if grid.on_pixels() {
        // On source pixels the samples are the pixels, scaled.
        let scaled = pixel_samples;
        let copies = |top: &SourceRow, middle: &SourceRow, _: &SourceRow| {
            let tails = low_quads(top.here[1], middle.here[1]);
            [scaled(top.here[0]), scaled(tails), scaled(middle.here[0])]
        };
        return mismatch_of(grid, window, template, gradient, patch, copies);
    }
    let weights = grid.weights();
    let interpolated = |top: &SourceRow, middle: &SourceRow, bottom: &SourceRow| {
        let head = |top: &SourceRow, bottom: &SourceRow| {
            weights.interpolate((top.here[0], top.next[0]), (bottom.here[0], bottom.next[0]))
        };
        let tails = weights.interpolate(
            (
                low_quads(top.here[1], middle.here[1]),
                low_quads(top.next[1], middle.next[1]),
            ),
            (
                low_quads(middle.here[1], bottom.here[1]),
                low_quads(middle.next[1], bottom.next[1]),
            ),
        );
        [head(top, middle), tails, head(middle, bottom)]
    };
    mismatch_of(grid, window, template, gradient, patch, interpolated)
}

/// [`sample_mismatch`] with the samples of a row pair from `samples(top,
/// middle, bottom)` (source rows `r`, `r + 1`, `r + 2` for grid rows `r`
/// and `r + 1`): the first row's head, both rows' tails, the second row's
/// head.
#[inline(always)]
fn mismatch_of<S>(
    grid: &Grid<'_>,
    (n, stride): (usize, usize),
    template: &[i16],
    (grad_x, grad_y): (&[i16], &[i16]),
    mut patch: Option<&mut [i16]>,
    samples: S,
) -> Option<(i64, i64)>
where
    S: Fn(&SourceRow, &SourceRow, &SourceRow) -> [i16x8; 3],
{
    if !SIDES.contains(&n) || stride < HEAD + TAIL {
        return None;
    }
    // Source rows 0..=n exist; the row after the last (the partner of an
    // odd last row) reuses row n: its cells meet zero gradients.
    let source = |row: usize| grid.source_row(row.min(n)).map(SourceRow::new);
    // Each lane adds 2 products per head and per tail vector: at most 6
    // per row pair, 36 for the window (see the totals at the end).
    let (mut sum_x, mut sum_y) = (i32x4::splat(0), i32x4::splat(0));
    let mut add = |at: (usize, usize), sample: i16x8, quads: bool| -> Option<()> {
        let cells = |array: &[i16]| -> Option<i16x8> {
            let first = load(array, at.0)?;
            Some(if quads {
                low_quads(first, load(array, at.1)?)
            } else {
                first
            })
        };
        let difference = cells(template)? - sample;
        sum_x += difference.dot(cells(grad_x)?);
        sum_y += difference.dot(cells(grad_y)?);
        Some(())
    };
    let mut top = source(0)?;
    for row in (0..n).step_by(2) {
        let (middle, bottom) = (source(row + 1)?, source(row + 2)?);
        let (first, second) = (row * stride, (row + 1) * stride);
        let [head_first, tails, head_second] = samples(&top, &middle, &bottom);
        add((first, first), head_first, false)?;
        add((first + HEAD, second + HEAD), tails, true)?;
        let has_second = row + 1 < n;
        if has_second {
            add((second, second), head_second, false)?;
        }
        if let Some(patch) = patch.as_deref_mut() {
            let tails: [i16; 8] = tails.to_array();
            patch
                .get_mut(first..first + HEAD)?
                .copy_from_slice(&head_first.to_array());
            patch
                .get_mut(first + HEAD..first + HEAD + TAIL)?
                .copy_from_slice(&tails[..TAIL]);
            if has_second {
                patch
                    .get_mut(second..second + HEAD)?
                    .copy_from_slice(&head_second.to_array());
                let tail = second + HEAD..second + HEAD + TAIL;
                patch.get_mut(tail)?.copy_from_slice(&tails[TAIL..]);
            }
        }
        top = bottom;
    }
    // The four lanes together hold at most 4 · 36 = 144 products of at
    // most 2040², under 6·10⁸: their i32 sum is exact.
    let total = |lanes: i32x4| i64::from(lanes.reduce_add());
    Some((total(sum_x), total(sum_y)))
}
