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
fn pyr_down(source: GrayImage<'_>, target: &mut GrayBuffer, scratch: &mut Vec<u16>) {
    let width = source.width();
    let height = source.height();
    let target_width = target.width();
    // Layout: vertical sums padded by two on each side, then their even and
    // odd entries apart, so that the horizontal pass reads contiguous data.
    let padded_len = width + 4;
    let half_len = target_width + 2;
    scratch.clear();
    scratch.resize(padded_len + 2 * half_len, 0);
    let (padded, halves) = scratch.split_at_mut(padded_len);
    let (even, odd) = halves.split_at_mut(half_len);
    for target_y in 0..target.height() {
        let y = 2 * target_y as isize;
        let rows = [
            source.row(reflect101(y - 2, height)),
            source.row(reflect101(y - 1, height)),
            source.row(reflect101(y, height)),
            source.row(reflect101(y + 1, height)),
            source.row(reflect101(y + 2, height)),
        ];
        // Vertical pass into padded[2..width + 2] (at most 16 · 255).
        let column = &mut padded[2..width + 2];
        for (((((value, &r0), &r1), &r2), &r3), &r4) in column
            .iter_mut()
            .zip(rows[0])
            .zip(rows[1])
            .zip(rows[2])
            .zip(rows[3])
            .zip(rows[4])
        {
            let outer = u16::from(r0) + u16::from(r4);
            let inner = u16::from(r1) + u16::from(r3);
            *value = outer + 4 * inner + 6 * u16::from(r2);
        }
        for pad in 0..2 {
            padded[1 - pad] = padded[2 + reflect101(-(pad as isize) - 1, width)];
            padded[width + 2 + pad] = padded[2 + reflect101((width + pad) as isize, width)];
        }
        // Deinterleave: even[k] = padded[2k], odd[k] = padded[2k + 1].
        // Pairs without bounds checks; for an odd width the last even entry
        // is the unpaired remainder.
        let pairs = padded.chunks_exact(2);
        let remainder = pairs.remainder().first().copied();
        let mut count = 0;
        for ((e, o), pair) in even.iter_mut().zip(odd.iter_mut()).zip(pairs) {
            if let [a, b] = *pair {
                *e = a;
                *o = b;
            }
            count += 1;
        }
        if let (Some(value), Some(e)) = (remainder, even.get_mut(count)) {
            *e = value;
        }
        // Horizontal pass: out[x] = p[2x] + 4p[2x+1] + 6p[2x+2] + 4p[2x+3]
        // + p[2x+4] ≤ 16 · 16 · 255 = 65280, still a u16 (+128 too).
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
}
