//! Subpixel sampling of the tracker's windows: bilinear interpolation in
//! fixed point (weights in 1/256, values with 3 fractional bits, computed
//! by the vector kernels of `vector`), edge pixels repeated outside the
//! image; and a floating-point reference.

use crate::GrayImage;

use super::WEIGHT_BITS;
use super::vector;

/// Bilinear samples of the grid whose top-left sample is at `(x, y)`, in
/// fixed point (`VALUE_FRACTION_BITS` fractional bits), row after row,
/// `stride` apart: the `cells.div_ceil(stride)` rows covering the first
/// `cells` cells of `out`, each row's first `stride − 1` cells exact and
/// its last one (the padding cell) of unspecified value. Whole vector
/// blocks are written, so up to [`vector::BLOCK`] cells of `out` past the
/// last row are overwritten too. `source` is the staging buffer of
/// [`grid`]. `false`, with `out` partly written or not at all, when `out`
/// or `source` is too short: then nothing of `out` may be used.
#[must_use]
pub(super) fn sample_fixed<const STRIDE: usize>(
    image: GrayImage<'_>,
    (x, y): (f32, f32),
    (stride, cells): (usize, usize),
    out: &mut [i16],
    source: &mut [u8],
) -> bool {
    let stride = if STRIDE == 0 { stride.max(1) } else { STRIDE };
    let rows = cells.div_ceil(stride);
    grid(image, (x, y), (stride, rows), source)
        .is_some_and(|grid| vector::sample_rows(&grid, rows, stride, out))
}

/// Staging bytes [`grid`] needs for `rows` rows of `stride` cells.
pub(super) const fn staging_len(stride: usize, rows: usize) -> usize {
    (rows + 1) * vector::source_span(stride)
}

/// The grid of `rows` rows of `stride` cells whose top-left sample is at
/// `(x, y)`: read straight from `image` when all its source pixels
/// (columns `x0 .. x0 + stride`, rows `y0 ..= y0 + rows`) are inside it
/// and the image has every byte the vector blocks read; otherwise from
/// `source`, which first receives those pixels with
/// coordinates clamped to the image (edge pixels repeated), as many per row
/// as the vector blocks read. `None` when `source` is shorter than
/// [`staging_len`] (or the image is empty).
#[inline(always)]
pub(super) fn grid<'a>(
    image: GrayImage<'a>,
    (x, y): (f32, f32),
    (stride, rows): (usize, usize),
    source: &'a mut [u8],
) -> Option<vector::Grid<'a>> {
    let ((x0, y0), weights) = grid_position(x, y);
    let (width, height) = (image.width() as isize, image.height() as isize);
    let pitch = vector::source_span(stride);
    let inside =
        x0 >= 0 && y0 >= 0 && x0 + (stride as isize) <= width && y0 + (rows as isize) < height;
    if inside {
        // The blocks of the last source row may read past the image's
        // last byte (bottom-right corner): then staging.
        let start = y0 as usize * image.stride() + x0 as usize;
        let end = start + rows * image.stride() + pitch;
        if let Some(data) = image.data().get(start..end) {
            return Some(vector::Grid::new(data, image.stride(), weights));
        }
    }
    if height == 0 {
        return None;
    }
    let staging = source.get_mut(..staging_len(stride, rows))?;
    // Rows that are wholly inside horizontally are plain copies.
    let columns =
        (x0 >= 0 && x0 + pitch as isize <= width).then(|| x0 as usize..x0 as usize + pitch);
    for (row, destination) in staging.chunks_exact_mut(pitch).enumerate() {
        let yy = (y0 + row as isize).clamp(0, height - 1) as usize;
        let source_row = image.row(yy);
        match columns.clone().and_then(|columns| source_row.get(columns)) {
            Some(pixels) => destination.copy_from_slice(pixels),
            None => clamped_row(source_row, x0, destination),
        }
    }
    Some(vector::Grid::new(staging, pitch, weights))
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

/// Samples the `size × size` grid whose top-left sample is at `(x, y)`
/// (pixels) by bilinear interpolation in `f32`, clamping coordinates to the
/// image. All samples share the same fractional offset, so the four weights
/// are computed once. A floating-point reference of the tracker's own
/// fixed-point sampling, which it matches to about 1/8 gray level.
pub fn sample_patch(image: GrayImage<'_>, x: f32, y: f32, size: usize, out: &mut [f32]) {
    if size == 0 {
        return;
    }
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
