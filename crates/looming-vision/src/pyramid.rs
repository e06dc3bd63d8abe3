//! Gaussian image pyramid (Burt & Adelson; as OpenCV's `pyrDown`).
//!
//! Level 0 is a copy of the input frame. Level `l + 1` is level `l` blurred
//! by the separable 5-tap binomial kernel `[1 4 6 4 1] / 16` (borders
//! reflected without repeating the edge pixel, OpenCV's `BORDER_REFLECT_101`)
//! and decimated by two: its size is `(⌈w/2⌉, ⌈h/2⌉)`, and its pixel `(i, j)`
//! is centred on pixel `(2i, 2j)` of level `l`, so a point `p` at level 0 is
//! at `p / 2^l` at level `l`. Rounding is to nearest (`(sum + 128) >> 8`).
//!
//! The level buffers and the row scratch are kept between frames: building
//! a pyramid of an unchanged size allocates nothing.

use alloc::vec::Vec;

use crate::{GrayBuffer, GrayImage};

/// Levels are not built below this width or height (pixels).
pub const MIN_LEVEL_SIZE: usize = 8;

/// At most this many levels are built.
pub const MAX_LEVELS: usize = 16;

/// A Gaussian pyramid whose buffers are reused from frame to frame.
///
/// # Examples
///
/// ```
/// use looming_vision::{GrayBuffer, Pyramid};
///
/// let frame = GrayBuffer::new(64, 48)?;
/// let mut pyramid = Pyramid::new();
/// pyramid.build(frame.view(), 3);
/// assert_eq!(pyramid.levels(), 3);
/// assert_eq!(pyramid.level(2).map(|l| (l.width(), l.height())), Some((16, 12)));
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
#[derive(Debug, Clone, Default)]
pub struct Pyramid {
    buffers: Vec<GrayBuffer>,
    levels: usize,
    row_scratch: Vec<u16>,
}

impl Pyramid {
    /// An empty pyramid.
    pub fn new() -> Self {
        Self::default()
    }

    /// Builds up to `levels` levels (1 to [`MAX_LEVELS`]) from `image`.
    /// Coarser levels are skipped once a side would drop below
    /// [`MIN_LEVEL_SIZE`].
    pub fn build(&mut self, image: GrayImage<'_>, levels: usize) {
        let levels = levels.clamp(1, MAX_LEVELS);
        while self.buffers.len() < levels {
            self.buffers.push(GrayBuffer::default());
        }
        let Some(first) = self.buffers.first_mut() else {
            return;
        };
        first.copy_from(image);
        let mut built = 1;
        while built < levels {
            let (below, above) = self.buffers.split_at_mut(built);
            let (Some(source), Some(target)) = (below.last(), above.first_mut()) else {
                break;
            };
            let (width, height) = (source.width().div_ceil(2), source.height().div_ceil(2));
            if width < MIN_LEVEL_SIZE || height < MIN_LEVEL_SIZE {
                break;
            }
            if target.resize(width, height).is_err() {
                break;
            }
            pyr_down(source.view(), target, &mut self.row_scratch);
            built += 1;
        }
        self.levels = built;
    }

    /// Number of levels built by the last [`Pyramid::build`] (0 before).
    pub fn levels(&self) -> usize {
        self.levels
    }

    /// Level `index` (0 = full resolution), if built.
    pub fn level(&self, index: usize) -> Option<GrayImage<'_>> {
        if index < self.levels {
            self.buffers.get(index).map(GrayBuffer::view)
        } else {
            None
        }
    }
}

/// Reflects `index` into `0..len` without repeating the edge
/// (`BORDER_REFLECT_101`: `-1 → 1`, `len → len − 2`).
#[inline]
fn reflect101(index: isize, len: usize) -> usize {
    let last = len as isize - 1;
    if last <= 0 {
        return 0;
    }
    let mut i = index;
    if i < 0 {
        i = -i;
    }
    if i > last {
        i = 2 * last - i;
    }
    i.clamp(0, last) as usize
}

/// Blurs `source` by `[1 4 6 4 1]/16` in both directions and keeps every
/// other pixel, writing `target` (already sized `⌈w/2⌉ × ⌈h/2⌉`).
///
/// Per output row, the vertical pass sums five source rows separately for
/// the even and the odd source columns: each pair of bytes is read as one
/// little-endian `u16` and split with a mask and a shift, which vectorises
/// to whole-register operations, so the sums never need to be
/// deinterleaved. With `V(x)` the vertical sum at source column `x`,
/// `even[k] = V(2k − 2)` and `odd[k] = V(2k − 1)` (indices outside the row
/// reflected), and the horizontal pass reads them contiguously.
fn pyr_down(source: GrayImage<'_>, target: &mut GrayBuffer, scratch: &mut Vec<u16>) {
    let width = source.width();
    let height = source.height();
    let target_width = target.width();
    let half_len = target_width + 2;
    scratch.clear();
    scratch.resize(2 * half_len, 0);
    let (even, odd) = scratch.split_at_mut(half_len);
    let pairs = width / 2;
    for target_y in 0..target.height() {
        let y = 2 * target_y as isize;
        let rows = [
            source.row(reflect101(y - 2, height)),
            source.row(reflect101(y - 1, height)),
            source.row(reflect101(y, height)),
            source.row(reflect101(y + 1, height)),
            source.row(reflect101(y + 2, height)),
        ];
        let words = rows.map(|row| row.as_chunks::<2>().0);
        // Vertical pass over column pairs (at most 16 · 255 each).
        let (Some(even_inner), Some(odd_inner)) =
            (even.get_mut(1..1 + pairs), odd.get_mut(1..1 + pairs))
        else {
            continue;
        };
        let [p0, p1, p2, p3, p4] = words;
        for ((((((e, o), &w0), &w1), &w2), &w3), &w4) in even_inner
            .iter_mut()
            .zip(odd_inner.iter_mut())
            .zip(p0)
            .zip(p1)
            .zip(p2)
            .zip(p3)
            .zip(p4)
        {
            let [w0, w1, w2, w3, w4] = [w0, w1, w2, w3, w4].map(u16::from_le_bytes);
            let low = |v: u16| v & 0xFF;
            let high = |v: u16| v >> 8;
            *e = low(w0) + low(w4) + 4 * (low(w1) + low(w3)) + 6 * low(w2);
            *o = high(w0) + high(w4) + 4 * (high(w1) + high(w3)) + 6 * high(w2);
        }
        // The last even column of an odd-width row, then the reflected
        // entries at both ends.
        let vertical = |x: usize| {
            let [r0, r1, r2, r3, r4] = rows.map(|row| u16::from(row.get(x).copied().unwrap_or(0)));
            r0 + r4 + 4 * (r1 + r3) + 6 * r2
        };
        if !width.is_multiple_of(2)
            && let Some(e) = even.get_mut(1 + pairs)
        {
            *e = vertical(width - 1);
        }
        let sum_at = |even: &[u16], odd: &[u16], x: usize| {
            if x.is_multiple_of(2) {
                even.get(1 + x / 2).copied().unwrap_or(0)
            } else {
                odd.get(1 + x / 2).copied().unwrap_or(0)
            }
        };
        // even[k] = V(2k − 2) is outside the row for k = 0 and for
        // 2k − 2 ≥ width, odd[k] = V(2k − 1) for k = 0 and 2k − 1 ≥ width:
        // a few entries at each end.
        let even_outside = core::iter::once(0).chain(width.div_ceil(2) + 1..half_len);
        for k in even_outside {
            let value = sum_at(even, odd, reflect101(2 * k as isize - 2, width));
            if let Some(e) = even.get_mut(k) {
                *e = value;
            }
        }
        let odd_outside = core::iter::once(0).chain((width + 2) / 2..half_len);
        for k in odd_outside {
            let value = sum_at(even, odd, reflect101(2 * k as isize - 1, width));
            if let Some(o) = odd.get_mut(k) {
                *o = value;
            }
        }
        // Horizontal pass: out[x] = V(2x−2) + 4V(2x−1) + 6V(2x) + 4V(2x+1)
        // + V(2x+2) ≤ 16 · 16 · 255 = 65280, still a u16 (+128 too).
        let out = target.row_mut(target_y);
        let (Some(e0), Some(e1), Some(e2), Some(o0), Some(o1)) = (
            even.get(..target_width),
            even.get(1..target_width + 1),
            even.get(2..target_width + 2),
            odd.get(..target_width),
            odd.get(1..target_width + 1),
        ) else {
            continue;
        };
        for (((((pixel, &a), &b), &c), &d), &e) in
            out.iter_mut().zip(e0).zip(o0).zip(e1).zip(o1).zip(e2)
        {
            let sum = a + e + 4 * (b + d) + 6 * c;
            *pixel = ((sum + 128) >> 8) as u8;
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn reference_pyr_down(source: GrayImage<'_>) -> GrayBuffer {
        let (w, h) = (source.width(), source.height());
        let mut out = GrayBuffer::new(w.div_ceil(2), h.div_ceil(2)).unwrap();
        let kernel = [1u32, 4, 6, 4, 1];
        for ty in 0..out.height() {
            for tx in 0..out.width() {
                let mut sum = 0;
                for (j, kj) in kernel.iter().enumerate() {
                    for (i, ki) in kernel.iter().enumerate() {
                        let x = reflect101(2 * tx as isize + i as isize - 2, w);
                        let y = reflect101(2 * ty as isize + j as isize - 2, h);
                        sum += ki * kj * u32::from(source.get(x, y).unwrap());
                    }
                }
                out.row_mut(ty)[tx] = ((sum + 128) >> 8) as u8;
            }
        }
        out
    }

    #[test]
    fn matches_direct_convolution_on_odd_and_even_sizes() {
        // One pyramid reused over sizes, as a pipeline whose input changes.
        let mut pyramid = Pyramid::new();
        for (w, h) in [(37, 29), (36, 30), (33, 32), (64, 48), (41, 35)] {
            let data: Vec<u8> = (0..w * h).map(|i| ((i * 7919) % 251) as u8).collect();
            let image = GrayImage::from_slice(&data, w, h).unwrap();
            pyramid.build(image, 3);
            assert_eq!(pyramid.levels(), 3);
            let expected = reference_pyr_down(image);
            assert_eq!(pyramid.level(1).unwrap(), expected.view(), "{w}×{h}");
            let expected2 = reference_pyr_down(expected.view());
            assert_eq!(pyramid.level(2).unwrap(), expected2.view(), "{w}×{h}");
        }
        // The smallest sizes with a second level: the reflected ends meet.
        for (w, h) in [(15, 15), (16, 17), (17, 16), (18, 19), (19, 18)] {
            let data: Vec<u8> = (0..w * h).map(|i| ((i * 104_729) % 253) as u8).collect();
            let image = GrayImage::from_slice(&data, w, h).unwrap();
            pyramid.build(image, 3);
            assert_eq!(pyramid.levels(), 2, "{w}×{h}");
            let expected = reference_pyr_down(image);
            assert_eq!(pyramid.level(1).unwrap(), expected.view(), "{w}×{h}");
        }
    }

    #[test]
    fn constant_image_stays_constant_and_small_images_stop_early() {
        let data = vec![77u8; 40 * 24];
        let mut pyramid = Pyramid::new();
        pyramid.build(GrayImage::from_slice(&data, 40, 24).unwrap(), 5);
        assert_eq!(pyramid.levels(), 2); // 10×6 would be below the minimum
        assert!(pyramid.level(1).unwrap().data().iter().all(|&p| p == 77));
        assert!(pyramid.level(2).is_none());
    }

    #[test]
    fn reflect101_matches_opencv() {
        assert_eq!(reflect101(-1, 5), 1);
        assert_eq!(reflect101(-2, 5), 2);
        assert_eq!(reflect101(5, 5), 3);
        assert_eq!(reflect101(6, 5), 2);
        assert_eq!(reflect101(3, 1), 0);
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]

        /// The vector passes (whole vectors, the overlapping last vector,
        /// the scalar rows narrower than a vector) against the direct
        /// convolution, on random pixels and random sizes: odd and even,
        /// widths on both sides of the vector lengths, and a row stride
        /// wider than the image (padding bytes must not leak in).
        #[test]
        fn matches_direct_convolution_on_random_images(
            (w, h, pad, data) in (15usize..80, 15usize..48, 0usize..20).prop_flat_map(|(w, h, pad)| {
                (Just(w), Just(h), Just(pad), proptest::collection::vec(any::<u8>(), (w + pad) * h))
            })
        ) {
            let image = GrayImage::new(&data, w, h, w + pad).unwrap();
            let mut pyramid = Pyramid::new();
            pyramid.build(image, 3);
            let expected = reference_pyr_down(image);
            prop_assert_eq!(pyramid.level(1).unwrap(), expected.view(), "{}×{} (+{})", w, h, pad);
            if pyramid.levels() > 2 {
                let expected2 = reference_pyr_down(expected.view());
                prop_assert_eq!(pyramid.level(2).unwrap(), expected2.view(), "{}×{}", w, h);
            }
        }
    }
}
