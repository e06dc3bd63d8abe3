//! The window arrays of the tracker: their layout and the residual
//! statistics (the gradient and every sum are computed in `sums`).
//!
//! Every window array (template interior, gradients, matched window) is
//! one flat run of cells stored `stride = n + 3` per row, padded to a
//! multiple of [`FLAT_BLOCK`] cells; a mask is all ones on the `n × n` real
//! cells and zero elsewhere, and the gradients are zero on the padding, so
//! that each sum is one loop over the whole window. Sums are exact integer
//! sums (`i32` partial sums, `i64` totals).

use alloc::vec::Vec;

use super::VALUE_SCALE;

/// Length of the flat window arrays for an `n × n` window stored `stride`
/// apart: `n · stride` rounded up to a multiple of [`FLAT_BLOCK`].
pub(super) const fn window_len(n: usize, stride: usize) -> usize {
    (n * stride).div_ceil(FLAT_BLOCK) * FLAT_BLOCK
}

/// The mask of an `n × n` window stored `stride` apart: all ones on the
/// real cells, zero on the padding, [`window_len`] cells long.
pub(super) fn window_mask(n: usize, stride: usize) -> Vec<i16> {
    (0..window_len(n, stride))
        .map(|k| {
            if k / stride < n && k % stride < n {
                -1
            } else {
                0
            }
        })
        .collect()
}

/// Flat window arrays are padded to a multiple of this many cells (two SSE
/// registers of `i16`), so that their loops have no remainder.
pub(super) const FLAT_BLOCK: usize = 16;

/// Mean `|t − p|` over the `n × n` real cells of a window (`mask`), in
/// gray levels, and the zero-mean normalised cross-correlation of `t` and
/// `p` (NaN when either window is flat).
#[inline]
pub(super) fn window_stats(template: &[i16], patch: &[i16], mask: &[i16], n: usize) -> (f32, f32) {
    let sums = super::sums::stats_sums(template, patch, mask);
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
