//! The squared distance ratios of every pair of tracks, two pairs at a
//! time on 128-bit vectors (`wide::f64x2`: SSE2 on x86_64, NEON on
//! aarch64, plain arrays elsewhere; no `unsafe`).
//!
//! For tracks `i < j`, `q = d_curr² / d_prev²` with `d²` the squared
//! distance (px²) between the two points before (`from`) and after (`to`),
//! kept when `d_prev² > 0`, `d_prev ≥ min_baseline_px` (a baseline ≤ 0 asks
//! nothing more; NaN refuses every pair) and `q` is finite: exactly
//! [`super::pair_square_ratio`] over the pairs in the order of
//! [`super::for_each_pair`] with [`super::PairSampling::All`], the same
//! `f64` operations in the same order, so the same values (tested); the
//! odd last pair of each track goes through `pair_square_ratio` itself.
//! The coordinates are widened to `f64` once per track rather than once
//! per pair, and the kept ratios are stored without a branch per pair.

use alloc::vec::Vec;

use wide::{CmpEq, CmpGe, CmpGt, f64x2};

use super::pair_square_ratio;
use crate::Track;

/// Coordinates of the tracks, one array per coordinate (px, in `f64`),
/// and the ratios, reused from call to call.
#[derive(Debug, Clone, Default)]
pub(crate) struct AllPairs {
    /// `from[0]`, `from[1]`, `to[0]`, `to[1]` of each track.
    coordinates: [Vec<f64>; 4],
    /// One cell per pair and a spare one (the kept ratios first).
    ratios: Vec<f64>,
}

impl AllPairs {
    /// The kept squared ratios of every pair of `tracks` (see the module
    /// docs), in pair order. Allocates only while the buffers grow.
    pub(crate) fn square_ratios(&mut self, tracks: &[Track], min_baseline_px: f64) -> &mut [f64] {
        for (k, coordinate) in self.coordinates.iter_mut().enumerate() {
            coordinate.clear();
            coordinate.extend(tracks.iter().map(|track| {
                let [x0, y0] = track.from;
                let [x1, y1] = track.to;
                f64::from([x0, y0, x1, y1][k])
            }));
        }
        let n = tracks.len();
        let pairs = n * n.saturating_sub(1) / 2;
        // One spare cell: each pair is written before it is known to be
        // kept, at the next free index. Cells left from the last call are
        // overwritten before they count, so they are not cleared.
        if self.ratios.len() < pairs + 1 {
            self.ratios.resize(pairs + 1, 0.0);
        }
        let values = &mut self.ratios;
        // `d_prev² ≥ floor_sq` (besides `d_prev² > 0`); NaN refuses all.
        let floor_sq = if min_baseline_px <= 0.0 {
            0.0
        } else {
            min_baseline_px * min_baseline_px
        };
        let [x0, y0, x1, y1] = &self.coordinates;
        let mut kept = 0;
        for i in 0..n {
            let (Some(&ax0), Some(&ay0), Some(&ax1), Some(&ay1)) =
                (x0.get(i), y0.get(i), x1.get(i), y1.get(i))
            else {
                break;
            };
            let mut store = |q: f64, keep: bool| {
                if let Some(cell) = values.get_mut(kept) {
                    *cell = q;
                }
                kept += usize::from(keep);
            };
            let (bx0, by0, bx1, by1) = (rest(x0, i), rest(y0, i), rest(x1, i), rest(y1, i));
            // Two pairs at a time (zipped chunks: no bounds check per
            // pair).
            let splat = |v: f64| f64x2::splat(v);
            let (a0, b0, a1, b1) = (splat(ax0), splat(ay0), splat(ax1), splat(ay1));
            let (zero, floor) = (splat(0.0), splat(floor_sq));
            let ((cx0, tx0), (cy0, _), (cx1, _), (cy1, _)) = (
                bx0.as_chunks::<2>(),
                by0.as_chunks::<2>(),
                bx1.as_chunks::<2>(),
                by1.as_chunks::<2>(),
            );
            for (((&px0, &py0), &px1), &py1) in cx0.iter().zip(cy0).zip(cx1).zip(cy1) {
                let (dx0, dy0) = (a0 - f64x2::new(px0), b0 - f64x2::new(py0));
                let (dx1, dy1) = (a1 - f64x2::new(px1), b1 - f64x2::new(py1));
                let prev_sq = dx0 * dx0 + dy0 * dy0;
                let curr_sq = dx1 * dx1 + dy1 * dy1;
                let q = curr_sq / prev_sq;
                // `q · 0` is 0 exactly when `q` is finite (NaN for ±∞ and NaN).
                let finite = (q * zero).cmp_eq(zero);
                let keep = prev_sq.cmp_gt(zero) & prev_sq.cmp_ge(floor) & finite;
                let keep = keep.move_mask();
                let [first, second] = q.to_array();
                store(first, keep & 1 != 0);
                store(second, keep & 2 != 0);
            }
            // The odd last pair, if any, as the scalar walk does it.
            if let (Some(a), Some(b)) = (tracks.get(i), tracks.get(n - tx0.len()..)) {
                for b in b {
                    if let Some(q) = pair_square_ratio(a, b, min_baseline_px) {
                        store(q, true);
                    }
                }
            }
        }
        values.get_mut(..kept).unwrap_or(&mut [])
    }
}

/// The coordinates of the tracks after track `i`.
#[inline(always)]
fn rest(coordinate: &[f64], i: usize) -> &[f64] {
    coordinate.get(i + 1..).unwrap_or(&[])
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::divergence::test_tracks::scaled_tracks;
    use crate::divergence::{PairSampling, for_each_pair, pair_square_ratio};
    use crate::rng::SeededRng;

    /// The scalar reference: the generic pair walk with the scalar ratio.
    fn reference(tracks: &[Track], baseline: f64) -> Vec<f64> {
        let mut values = Vec::new();
        let mut rng = SeededRng::new(1);
        let ratio = |a: &Track, b: &Track| pair_square_ratio(a, b, baseline);
        for_each_pair(tracks, PairSampling::All, &mut rng, ratio, |q| {
            values.push(q)
        });
        values
    }

    #[test]
    fn equals_the_scalar_pair_walk_bit_for_bit() {
        let mut all = AllPairs::default();
        // Growing and then shrinking: cells left from a larger call never count.
        for (seed, count) in [
            (1, 0),
            (2, 1),
            (3, 2),
            (4, 3),
            (5, 17),
            (6, 50),
            (7, 64),
            (8, 9),
            (9, 2),
        ] {
            let mut tracks = scaled_tracks(seed, count, 1.01, [0.3, -0.2], 0.2, count / 8);
            // Coincident points (d_prev = 0) and a far-away outlier.
            if count > 4 {
                tracks[3].from = tracks[1].from;
                tracks[4].to = [1.0e30, -1.0e30];
                tracks[5].to = [f32::NAN, 0.0];
            }
            for baseline in [20.0, 0.0, -5.0, 1.0e-200, f64::NAN] {
                let values = all.square_ratios(&tracks, baseline);
                let expected = reference(&tracks, baseline);
                let bits = |v: &[f64]| v.iter().map(|q| q.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(values),
                    bits(&expected),
                    "{count} tracks, baseline {baseline}"
                );
            }
        }
    }
}
