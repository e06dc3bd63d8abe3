//! Exact integer sums over the tracker's flat window arrays (layout in
//! `window`) on 128-bit vectors (`wide`), with `pmaddwd`-style dot products:
//! `i16 × i16` products added in pairs into `i32` lanes. Each lane adds at
//! most [`PRODUCTS_PER_I32_SUM`] products of at most `2040²` before it is
//! flushed to `i64`, and a chunk of at most [`CELLS_PER_I32_TOTAL`] cells
//! (every window up to 21 wide) totals its four lanes with one `i32`
//! horizontal add, so every total equals the plain `i64` sum (the tests
//! compare them with one, at the extreme values).

use wide::{i16x8, i32x4};

/// Products per exact `i32` partial sum: each product is at most
/// `2040 · 2040 < 2²²`, so 512 of them stay below `2³¹`.
pub(super) const PRODUCTS_PER_I32_SUM: usize = 512;

/// Cells per exact chunk of a flat sum: a dot product spreads 8 cells over
/// 4 lanes, so each `i32` lane adds [`PRODUCTS_PER_I32_SUM`] products of a
/// chunk before it is flushed to `i64`.
const CHUNK_CELLS: usize = 4 * PRODUCTS_PER_I32_SUM;

/// Sum of the four lanes, in `i64`.
#[inline(always)]
pub(super) fn lanes_sum(lanes: i32x4) -> i64 {
    lanes.to_array().iter().map(|&lane| i64::from(lane)).sum()
}

/// Cells of a chunk whose products, all four lanes together, still sum
/// exactly in `i32`: the same `512 · 2040² < 2³¹` as
/// [`PRODUCTS_PER_I32_SUM`], one product per cell.
pub(super) const CELLS_PER_I32_TOTAL: usize = PRODUCTS_PER_I32_SUM;

/// The total of the lanes of a chunk of `cells` cells (one product of at
/// most `2040²` each): a horizontal `i32` add when it cannot overflow
/// (the usual windows), else [`lanes_sum`].
#[inline(always)]
fn chunk_total(lanes: i32x4, cells: usize) -> i64 {
    if cells <= CELLS_PER_I32_TOTAL {
        i64::from(lanes.reduce_add())
    } else {
        lanes_sum(lanes)
    }
}

/// The eight-cell vectors of `cells` (whose length is a multiple of 8),
/// in chunks of at most [`CHUNK_CELLS`] cells.
#[inline(always)]
fn chunks(cells: &[i16]) -> impl Iterator<Item = &[[i16; 8]]> {
    cells
        .chunks(CHUNK_CELLS)
        .map(|chunk| chunk.as_chunks::<8>().0)
}

/// The template's central differences (not halved), masked, in window
/// layout (cell `k` of the window is template cell `k + stride + 1`),
/// together with their moments `[Σ gx², Σ gx·gy, Σ gy²]` in the same
/// pass. `mask` (whose length, a multiple of 8, is the window length)
/// zeroes the gradient on padding cells, so they drop out of every sum.
/// All zero (an untrackable window) if a buffer is too short.
#[inline]
pub(super) fn gradient_moments(
    template: &[i16],
    stride: usize,
    mask: &[i16],
    (grad_x, grad_y): (&mut [i16], &mut [i16]),
) -> [i64; 3] {
    let len = mask.len();
    let mut total = [0i64; 3];
    let mut start = 0;
    while start < len {
        let end = (start + CHUNK_CELLS).min(len);
        let cells = |offset: usize| template.get(offset + start..offset + end);
        let (Some(left), Some(right), Some(up), Some(down)) = (
            cells(stride),
            cells(stride + 2),
            cells(1),
            cells(2 * stride + 1),
        ) else {
            return [0; 3];
        };
        let (Some(gx_out), Some(gy_out), Some(keep)) = (
            grad_x.get_mut(start..end),
            grad_y.get_mut(start..end),
            mask.get(start..end),
        ) else {
            return [0; 3];
        };
        let mut lanes = [i32x4::splat(0); 3];
        let inputs = left
            .as_chunks::<8>()
            .0
            .iter()
            .zip(right.as_chunks::<8>().0)
            .zip(up.as_chunks::<8>().0)
            .zip(down.as_chunks::<8>().0)
            .zip(keep.as_chunks::<8>().0);
        let outputs = gx_out
            .as_chunks_mut::<8>()
            .0
            .iter_mut()
            .zip(gy_out.as_chunks_mut::<8>().0.iter_mut());
        for (((((&l, &r), &u), &d), &m), (gx_cells, gy_cells)) in inputs.zip(outputs) {
            let m = i16x8::from(m);
            let gx = (i16x8::from(r) - i16x8::from(l)) & m;
            let gy = (i16x8::from(d) - i16x8::from(u)) & m;
            *gx_cells = gx.to_array();
            *gy_cells = gy.to_array();
            lanes[0] += gx.dot(gx);
            lanes[1] += gx.dot(gy);
            lanes[2] += gy.dot(gy);
        }
        for (total, lanes) in total.iter_mut().zip(lanes) {
            *total += chunk_total(lanes, end - start);
        }
        start = end;
    }
    total
}

/// `(Σ (t − p)·gx, Σ (t − p)·gy)` over flat window arrays whose length is
/// a multiple of 8, exact.
#[inline]
pub(super) fn mismatch(
    template: &[i16],
    patch: &[i16],
    grad_x: &[i16],
    grad_y: &[i16],
) -> (i64, i64) {
    let (mut total_x, mut total_y) = (0i64, 0i64);
    let parts = chunks(template)
        .zip(chunks(patch))
        .zip(chunks(grad_x))
        .zip(chunks(grad_y));
    for (((t, p), gx), gy) in parts {
        let (mut sum_x, mut sum_y) = (i32x4::splat(0), i32x4::splat(0));
        for (((&t, &p), &gx), &gy) in t.iter().zip(p).zip(gx).zip(gy) {
            let difference = i16x8::from(t) - i16x8::from(p);
            sum_x += difference.dot(i16x8::from(gx));
            sum_y += difference.dot(i16x8::from(gy));
        }
        total_x += chunk_total(sum_x, 8 * t.len());
        total_y += chunk_total(sum_y, 8 * t.len());
    }
    (total_x, total_y)
}

/// `[Σ |t − p|, Σ t, Σ p, Σ t², Σ p², Σ t·p]` over the cells of flat window
/// arrays (length a multiple of 8) that `mask` keeps, exact: the sums
/// behind [`super::window::window_stats`].
#[inline]
pub(super) fn stats_sums(template: &[i16], patch: &[i16], mask: &[i16]) -> [i64; 6] {
    let ones = i16x8::splat(1);
    let mut total = [0i64; 6];
    for ((t, p), m) in chunks(template).zip(chunks(patch)).zip(chunks(mask)) {
        let mut lanes = [i32x4::splat(0); 6];
        for ((&t, &p), &m) in t.iter().zip(p).zip(m) {
            let m = i16x8::from(m);
            let (t, p) = (i16x8::from(t) & m, i16x8::from(p) & m);
            lanes[0] += (t - p).abs().dot(ones);
            lanes[1] += t.dot(ones);
            lanes[2] += p.dot(ones);
            lanes[3] += t.dot(t);
            lanes[4] += p.dot(p);
            lanes[5] += t.dot(p);
        }
        for (total, lanes) in total.iter_mut().zip(lanes) {
            *total += chunk_total(lanes, 8 * t.len());
        }
    }
    total
}
