//! The tracker's sampling kernels on 128-bit vectors (`wide`: SSE2 on
//! x86_64, NEON on aarch64, plain arrays elsewhere), with no `unsafe` code
//! of ours.
//!
//! **Sampling.** [`sample_rows`] interpolates a grid straight from the
//! image, [`BLOCK`] cells at a time (the source bytes of a block and the
//! same bytes one pixel on, widened to `u16`), with the fixed-point formula
//! `(w00·a + w01·b + w10·c + w11·d) >> 5` of the portable interpolation
//! (which the tests keep as the reference): the same value in every cell.
//! A grid on source pixels (weights `[256, 0, 0, 0]`, as the template of a
//! FAST corner at full resolution) is copied instead: `(256·a) >> 5` is
//! `a << 3`.
//! [`sample_mismatch`] fuses that sampling with the mismatch sums (exact,
//! as in `sums`), so the matched window of a Gauss–Newton iteration never
//! goes through memory.

use bytemuck::cast;
use wide::{i16x8, i32x4, u8x16, u16x8};

use super::sums::lanes_sum;
use super::{VALUE_FRACTION_BITS, WEIGHT_BITS};

/// Cells interpolated per vector step: one `u8x16` of source pixels, two
/// `i16x8` of samples.
pub(super) const BLOCK: usize = 16;

/// The four bilinear weights (in 1/256, summing to 256), one vector each.
#[derive(Debug, Clone, Copy)]
pub(super) struct Weights {
    top_left: u16x8,
    top_right: u16x8,
    bottom_left: u16x8,
    bottom_right: u16x8,
}

impl Weights {
    /// Eight samples from the widened source pixels `(a, b)` of the top
    /// row (a cell's pixel and the one right of it) and `(c, d)` of the
    /// bottom row: `(w00·a + w01·b + w10·c + w11·d) >> 5` in `u16` (the
    /// weights sum to 256, so the sum is at most 255 · 256).
    #[inline(always)]
    pub(super) fn interpolate(&self, (a, b): (u16x8, u16x8), (c, d): (u16x8, u16x8)) -> i16x8 {
        let sum =
            a * self.top_left + b * self.top_right + c * self.bottom_left + d * self.bottom_right;
        cast(sum >> (WEIGHT_BITS - VALUE_FRACTION_BITS))
    }

    /// Splats `[w00, w01, w10, w11]`.
    pub(super) fn new([w00, w01, w10, w11]: [u16; 4]) -> Self {
        Self {
            top_left: u16x8::splat(w00),
            top_right: u16x8::splat(w01),
            bottom_left: u16x8::splat(w10),
            bottom_right: u16x8::splat(w11),
        }
    }
}

/// One source row of a block widened to `u16`: its `BLOCK` bytes and the
/// same bytes one pixel on, each as low and high halves.
#[derive(Debug, Clone, Copy)]
pub(super) struct SourceRow {
    /// The block's own bytes (pixel `x` for cell `x`).
    pub(super) here: [u16x8; 2],
    /// The bytes one pixel on (pixel `x + 1` for cell `x`).
    pub(super) next: [u16x8; 2],
}

impl SourceRow {
    /// The row whose `BLOCK + 1` source bytes are `bytes`.
    #[inline(always)]
    pub(super) fn new(bytes: &[u8; BLOCK + 1]) -> Self {
        let [here @ .., _] = bytes;
        let [_, next @ ..] = bytes;
        let (here, next) = (u8x16::from(*here), u8x16::from(*next));
        Self {
            here: [u16x8::from_u8x16_low(here), u16x8::from_u8x16_high(here)],
            next: [u16x8::from_u8x16_low(next), u16x8::from_u8x16_high(next)],
        }
    }
}

/// Samples of `BLOCK` cells from two source rows, each given as the
/// `BLOCK + 1` bytes the block reads: `(w00·a + w01·b + w10·c + w11·d) >> 5`
/// in `u16`, exactly as the portable interpolation.
#[inline(always)]
fn interpolate_block(top: &[u8; BLOCK + 1], bottom: &[u8; BLOCK + 1], w: &Weights) -> [i16x8; 2] {
    interpolate_rows(&SourceRow::new(top), &SourceRow::new(bottom), w)
}

/// Samples of `BLOCK` cells between two widened source rows.
#[inline(always)]
fn interpolate_rows(top: &SourceRow, bottom: &SourceRow, w: &Weights) -> [i16x8; 2] {
    [0, 1].map(|k| w.interpolate((top.here[k], top.next[k]), (bottom.here[k], bottom.next[k])))
}

/// The `BLOCK + 1` source bytes from `start`, if the image has them.
#[inline(always)]
fn source_bytes(data: &[u8], start: usize) -> Option<&[u8; BLOCK + 1]> {
    data.get(start..start + BLOCK + 1)?.try_into().ok()
}

/// Source pixels of a grid (the image's, or a clamped copy of them) and its
/// bilinear weights.
#[derive(Debug, Clone, Copy)]
pub(super) struct Grid<'a> {
    /// The source bytes from the grid's top-left source pixel on.
    data: &'a [u8],
    /// Bytes from one source row to the next.
    pitch: usize,
    weights: Weights,
    /// The samples fall on source pixels (weights `[256, 0, 0, 0]`): each
    /// sample is its pixel, scaled, as the integer corners FAST gives are
    /// at full resolution.
    on_pixels: bool,
}

impl<'a> Grid<'a> {
    /// The grid whose top-left source pixel is `data[0]`, source rows
    /// `pitch` bytes apart.
    pub(super) fn new(data: &'a [u8], pitch: usize, weights: [u16; 4]) -> Self {
        Self {
            data,
            pitch,
            weights: Weights::new(weights),
            on_pixels: weights == [1 << WEIGHT_BITS, 0, 0, 0],
        }
    }

    /// The bilinear weights.
    #[inline(always)]
    pub(super) fn weights(&self) -> Weights {
        self.weights
    }

    /// True when the samples fall on source pixels (weights
    /// `[256, 0, 0, 0]`).
    #[inline(always)]
    pub(super) fn on_pixels(&self) -> bool {
        self.on_pixels
    }

    /// The first `BLOCK + 1` bytes of source row `row`, if the source has
    /// them.
    #[inline(always)]
    pub(super) fn source_row(&self, row: usize) -> Option<&'a [u8; BLOCK + 1]> {
        source_bytes(self.data, row * self.pitch)
    }

    /// The source bytes that `blocks` blocks of grid row `row` read: the
    /// row's own and the next image row's, `blocks · BLOCK + 1` each;
    /// `None` when the image lacks them (past its last row). One bounds
    /// check per row: the blocks within are then in bounds by construction.
    #[inline(always)]
    fn row_sources(&self, row: usize, blocks: usize) -> Option<(&'a [u8], &'a [u8])> {
        let span = blocks * BLOCK + 1;
        let start = row * self.pitch;
        let rows = self.data.get(start..start + self.pitch + span)?;
        Some((rows.get(..span)?, rows.get(self.pitch..)?))
    }

    /// Samples of block `block` of a row whose sources are `(top, bottom)`
    /// (from [`Self::row_sources`]); `None` past the end of the sources.
    #[inline(always)]
    fn block(&self, (top, bottom): (&[u8], &[u8]), block: usize) -> Option<[i16x8; 2]> {
        let start = block * BLOCK;
        let top = source_bytes(top, start)?;
        let bottom = source_bytes(bottom, start)?;
        Some(interpolate_block(top, bottom, &self.weights))
    }
}

/// Blocks of `BLOCK` cells that cover a row of `stride` cells.
#[inline(always)]
pub(super) const fn blocks_per_row(stride: usize) -> usize {
    stride.div_ceil(BLOCK)
}

/// Source bytes that the blocks of a row of `stride` cells read: their
/// cells and one pixel more.
#[inline(always)]
pub(super) const fn source_span(stride: usize) -> usize {
    blocks_per_row(stride) * BLOCK + 1
}

/// Writes `rows` grid rows into `out`, `stride` cells apart, each as whole
/// blocks (a block running past its row's `stride` cells writes cells that
/// the next row then overwrites, and the last row's overhang lands past
/// `rows · stride`). Returns `false`, with `out` partly written, when `out`
/// is too short or the image lacks bytes the grid reads; the caller then
/// samples another way.
#[inline(always)]
pub(super) fn sample_rows(grid: &Grid<'_>, rows: usize, stride: usize, out: &mut [i16]) -> bool {
    let blocks = blocks_per_row(stride);
    if grid.on_pixels {
        return copy_rows(grid, rows, stride, out);
    }
    if blocks == 1 {
        return sample_single_block_rows(grid, rows, stride, out);
    }
    for row in 0..rows {
        let start = row * stride;
        let (Some(sources), Some(cells)) = (
            grid.row_sources(row, blocks),
            out.get_mut(start..start + blocks * BLOCK),
        ) else {
            return false;
        };
        for (block, cells) in cells.as_chunks_mut::<BLOCK>().0.iter_mut().enumerate() {
            let Some(samples) = grid.block(sources, block) else {
                return false;
            };
            *cells = cast(samples);
        }
    }
    true
}

/// [`sample_rows`] for rows of one block (`stride ≤ BLOCK`, windows up
/// to 13 wide): each source row is loaded and widened once, as the bottom
/// of one grid row and the top of the next.
#[inline(always)]
fn sample_single_block_rows(grid: &Grid<'_>, rows: usize, stride: usize, out: &mut [i16]) -> bool {
    let Some(first) = grid.source_row(0) else {
        return false;
    };
    let weights = grid.weights;
    let mut top = SourceRow::new(first);
    for row in 0..rows {
        let at = row * stride;
        let (Some(bytes), Some(cells)) = (
            grid.source_row(row + 1),
            out.get_mut(at..at + BLOCK)
                .and_then(|c| c.first_chunk_mut::<BLOCK>()),
        ) else {
            return false;
        };
        let bottom = SourceRow::new(bytes);
        *cells = cast(interpolate_rows(&top, &bottom, &weights));
        top = bottom;
    }
    true
}

/// The samples of source pixels `v` (widened) on a grid on pixels:
/// `(256·a) >> 5 = a << 3`, the interpolation's value without it.
#[inline(always)]
pub(super) fn pixel_samples(v: u16x8) -> i16x8 {
    cast(v << VALUE_FRACTION_BITS)
}

/// [`sample_rows`] for a grid on source pixels ([`pixel_samples`]). It
/// reads only the grid's own rows, so it accepts a grid without the row
/// below its last one (which interpolation needs); [`super::sampling::grid`]
/// builds none such.
#[inline(always)]
fn copy_rows(grid: &Grid<'_>, rows: usize, stride: usize, out: &mut [i16]) -> bool {
    let cells_per_row = blocks_per_row(stride) * BLOCK;
    for row in 0..rows {
        let (start, at) = (row * grid.pitch, row * stride);
        let (Some(pixels), Some(cells)) = (
            grid.data.get(start..start + cells_per_row),
            out.get_mut(at..at + cells_per_row),
        ) else {
            return false;
        };
        let blocks = pixels.as_chunks::<BLOCK>().0;
        for (pixels, cells) in blocks.iter().zip(cells.as_chunks_mut::<BLOCK>().0) {
            let bytes = u8x16::from(*pixels);
            let widened = [u16x8::from_u8x16_low(bytes), u16x8::from_u8x16_high(bytes)];
            let samples: [i16x8; 2] = widened.map(pixel_samples);
            *cells = cast(samples);
        }
    }
    true
}

/// Masks selecting, in each block of a window row, the cells of the
/// window's `n` real columns (all ones) from the padding and from the next
/// row's cells that a block runs into (zero).
#[derive(Debug, Clone, Copy)]
pub(super) struct RowMask {
    halves: [[i16x8; 2]; MAX_BLOCKS],
}

/// The most blocks per row that [`sample_mismatch`] handles.
pub(super) const MAX_BLOCKS: usize = 2;

impl RowMask {
    /// Mask of the first `n` cells of a row.
    pub(super) fn new(n: usize) -> Self {
        let mut halves = [[i16x8::splat(0); 2]; MAX_BLOCKS];
        for (block, pair) in halves.iter_mut().enumerate() {
            for (half, vector) in pair.iter_mut().enumerate() {
                let mut lanes = [0i16; 8];
                for (lane, value) in lanes.iter_mut().enumerate() {
                    if block * BLOCK + half * 8 + lane < n {
                        *value = -1;
                    }
                }
                *vector = i16x8::from(lanes);
            }
        }
        Self { halves }
    }
}

/// `(Σ (t − p)·gx, Σ (t − p)·gy)` over the `n × n` window whose matched
/// cells `p` are sampled from `grid` on the fly (rows `stride` apart in
/// `template`, `grad_x` and `grad_y`; only the first `n` cells of a row
/// count, by `mask`). With `patch`, the sampled cells are also stored there
/// as [`sample_rows`] would. The same totals as [`mismatch`] over a window
/// sampled by [`sample_rows`];
/// `None` (with `patch` partly written) when the image lacks bytes the
/// grid reads, or `stride` needs more than [`MAX_BLOCKS`] blocks.
#[inline(always)]
pub(super) fn sample_mismatch(
    grid: &Grid<'_>,
    (n, stride): (usize, usize),
    mask: &RowMask,
    template: &[i16],
    (grad_x, grad_y): (&[i16], &[i16]),
    mut patch: Option<&mut [i16]>,
) -> Option<(i64, i64)> {
    let blocks = blocks_per_row(stride);
    if blocks > MAX_BLOCKS {
        return None;
    }
    // Each lane adds 2 products per row and block half: at most
    // 2 · 2 · MAX_BLOCKS · 29 rows (stride ≤ 32) < PRODUCTS_PER_I32_SUM.
    let (mut sum_x, mut sum_y) = (i32x4::splat(0), i32x4::splat(0));
    let row_cells = blocks * BLOCK;
    for row in 0..n {
        let sources = grid.row_sources(row, blocks)?;
        let start = row * stride;
        let cells = |array: &'_ [i16]| -> Option<[i16x8; 2 * MAX_BLOCKS]> {
            let cells = array.get(start..start + row_cells)?;
            let mut vectors = [i16x8::splat(0); 2 * MAX_BLOCKS];
            for (vector, &eight) in vectors.iter_mut().zip(cells.as_chunks::<8>().0) {
                *vector = i16x8::from(eight);
            }
            Some(vectors)
        };
        let (t, gx, gy) = (cells(template)?, cells(grad_x)?, cells(grad_y)?);
        for (block, halves) in mask.halves.iter().enumerate().take(blocks) {
            let samples = grid.block(sources, block)?;
            if let Some(patch) = patch.as_deref_mut() {
                let at = start + block * BLOCK;
                let cells = patch.get_mut(at..at + BLOCK)?;
                cells.copy_from_slice(&cast::<[i16x8; 2], [i16; BLOCK]>(samples));
            }
            for (half, (&sample, &keep)) in samples.iter().zip(halves).enumerate() {
                let k = 2 * block + half;
                let difference = (t[k] - sample) & keep;
                sum_x += difference.dot(gx[k]);
                sum_y += difference.dot(gy[k]);
            }
        }
    }
    Some((lanes_sum(sum_x), lanes_sum(sum_y)))
}
