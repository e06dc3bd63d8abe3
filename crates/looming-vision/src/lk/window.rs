//! The window arrays of the tracker and their sums.
//!
//! Every window array (template interior, gradients, matched window) is
//! one flat run of cells stored `stride = n + 3` per row, padded to a
//! multiple of [`FLAT_BLOCK`] cells; a mask is all ones on the `n × n` real
//! cells and zero elsewhere, and the gradients are zero on the padding, so
//! that each sum is one loop over the whole window. Sums are exact integer
//! sums (`i32` partial sums, `i64` totals).

use super::VALUE_SCALE;

/// The template's central differences (not halved) and its interior, all
/// in window layout: cell `k` of the window is template cell
/// `k + stride + 1`. Padding cells get zero gradient (`mask`), so they drop
/// out of every sum; their interior value is left unmasked.
#[inline]
pub(super) fn template_gradient(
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
pub(super) const fn window_len(n: usize, stride: usize) -> usize {
    (n * stride).div_ceil(FLAT_BLOCK) * FLAT_BLOCK
}

/// Flat window arrays are padded to a multiple of this many cells (two SSE
/// registers of `i16`), so that their loops have no remainder.
pub(super) const FLAT_BLOCK: usize = 16;

/// Products per exact `i32` partial sum: each product is at most
/// `2040 · 2040 < 2²²`, so 512 of them stay below `2³¹`.
pub(super) const PRODUCTS_PER_I32_SUM: usize = 512;

/// `[Σ gx², Σ gx·gy, Σ gy²]` over the window in one pass, in exact `i32`
/// partial sums of at most [`PRODUCTS_PER_I32_SUM`] products (the whole
/// window for sides up to 21), accumulated in `i64`.
#[inline]
pub(super) fn moments(grad_x: &[i16], grad_y: &[i16]) -> [i64; 3] {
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
pub(super) fn mismatch(
    template: &[i16],
    patch: &[i16],
    grad_x: &[i16],
    grad_y: &[i16],
) -> (i64, i64) {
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
#[inline]
pub(super) fn window_stats(template: &[i16], patch: &[i16], mask: &[i16], n: usize) -> (f32, f32) {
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
