//! Subpixel sampling of the tracker's windows: bilinear interpolation in
//! fixed point (weights in 1/256, values with 3 fractional bits), edge
//! pixels repeated outside the image; and a floating-point reference.

use crate::GrayImage;

use super::vector;
use super::{VALUE_FRACTION_BITS, WEIGHT_BITS};

/// Bilinear samples of the grid whose top-left sample is at `(x, y)`, in
/// fixed point (`VALUE_FRACTION_BITS` fractional bits), row after row,
/// `stride` apart, filling the first `cells` cells of `out`: rows of
/// `stride − 1` exact samples, each followed by a padding cell of
/// unspecified value (and a partial last row likewise unspecified). Cells
/// of `out` past `cells` may be overwritten too (up to [`vector::BLOCK`] more: keep
/// that room, or they are not). A grid inside the image is sampled straight
/// from it, [`vector::BLOCK`] cells at a time ([`vector::sample_rows`]); near the
/// border the source pixels (clamped to the edge) are first copied into
/// `source` with the grid's stride, then interpolated as one flat run.
/// `source` must be at least `cells + stride + 1` long, rounded up to
/// whole rows.
pub(super) fn sample_fixed<const STRIDE: usize>(
    image: GrayImage<'_>,
    (x, y): (f32, f32),
    (stride, cells): (usize, usize),
    out: &mut [i16],
    source: &mut [u8],
) {
    let stride = if STRIDE == 0 { stride.max(1) } else { STRIDE };
    let len = cells.min(out.len());
    // Whole rows of the output, and the source rows they read.
    let rows = len.div_ceil(stride);
    let (origin, weights) = grid_position(x, y);
    if let Some(grid) = inside_grid(image, origin, weights, (stride, rows))
        && vector::sample_rows(&grid, rows, stride, out)
    {
        return;
    }
    let out = &mut out[..len];
    let (x0, y0) = origin;
    let height = image.height() as isize;
    let source_rows = source.chunks_exact_mut(stride).take(rows + 1);
    for (row, destination) in source_rows.enumerate() {
        let yy = (y0 + row as isize).clamp(0, height - 1) as usize;
        clamped_row(image.row(yy), x0, destination);
    }
    let (Some(top), Some(bottom)) = (source.get(..len + 1), source.get(stride..stride + len + 1))
    else {
        return;
    };
    interpolate(top, bottom, weights, out);
}

/// The top-left source pixel of the grid whose top-left sample is at
/// `(x, y)`, and its bilinear weights `[w00, w01, w10, w11]` in 1/256.
#[inline]
pub(super) fn grid_position(x: f32, y: f32) -> ((isize, isize), [u16; 4]) {
    let one = 1i32 << WEIGHT_BITS;
    let ((x0, wx), (y0, wy)) = (fixed_position(x), fixed_position(y));
    // Floors keep w00 + w01 + w10 ≤ 256 so that w11 ≥ 0.
    let w00 = ((one - wx) * (one - wy)) >> WEIGHT_BITS;
    let w01 = (wx * (one - wy)) >> WEIGHT_BITS;
    let w10 = ((one - wx) * wy) >> WEIGHT_BITS;
    let w11 = one - w00 - w01 - w10;
    ((x0, y0), [w00 as u16, w01 as u16, w10 as u16, w11 as u16])
}

/// The grid of `rows` rows of `stride` cells at `origin` read straight from
/// `image`, when its source pixels (columns `x0 .. x0 + stride`, rows
/// `y0 ..= y0 + rows`) are all inside the image; `None` near the border.
#[inline]
pub(super) fn inside_grid(
    image: GrayImage<'_>,
    (x0, y0): (isize, isize),
    weights: [u16; 4],
    (stride, rows): (usize, usize),
) -> Option<vector::Grid<'_>> {
    let (width, height) = (image.width() as isize, image.height() as isize);
    let inside =
        x0 >= 0 && y0 >= 0 && x0 + (stride as isize) <= width && y0 + (rows as isize) < height;
    if !inside {
        return None;
    }
    vector::Grid::new(image, (x0 as usize, y0 as usize), weights)
}

/// Splits a coordinate `v` (pixels) into its integer pixel and its
/// fraction in 1/256 px, rounded to nearest (halves up) with the carry into
/// the integer: `v ≈ integer + fraction / 256`, `fraction` in `0..256`.
/// The same result as `floor` then `round` in `f32`, computed in `f64`
/// without library calls: `v + 2²⁰` is exact there and positive, so
/// truncation is the floor. Coordinates below `−2²⁰` or non-finite
/// saturate (the sampler clamps to the image anyway).
#[inline]
pub(super) fn fixed_position(v: f32) -> (isize, i32) {
    const OFFSET_PX: i64 = 1 << 20;
    let one = 1i64 << WEIGHT_BITS;
    let scaled = ((f64::from(v) + OFFSET_PX as f64) * one as f64 + 0.5) as i64;
    let integer = (scaled >> WEIGHT_BITS) - OFFSET_PX;
    (integer as isize, (scaled & (one - 1)) as i32)
}

/// `out[i] = row[clamp(x0 + i, 0, width − 1)]`: edge pixels repeated left
/// and right of a copied middle part.
#[inline]
pub(super) fn clamped_row(row: &[u8], x0: isize, out: &mut [u8]) {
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
pub(super) fn interpolate(top: &[u8], bottom: &[u8], weights: [u16; 4], out: &mut [i16]) {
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
