//! Gaussian image pyramid (Burt & Adelson; as OpenCV's `pyrDown`).
//!
//! Level 0 is a copy of the input frame. Level `l + 1` is level `l` blurred
//! by the separable 5-tap binomial kernel `[1 4 6 4 1] / 16` (borders
//! reflected without repeating the edge pixel, OpenCV's `BORDER_REFLECT_101`)
//! and decimated by two: its size is `(⌈w/2⌉, ⌈h/2⌉)`, and its pixel `(i, j)`
//! is centred on pixel `(2i, 2j)` of level `l`, so a point `p` at level 0 is
//! at `p / 2^l` at level `l`. Rounding is to nearest (`(sum + 128) >> 8`).
//!
//! Each level is computed row by row, vertical pass first: five source
//! rows are summed in `u16` lanes (sixteen source bytes per vector, split
//! into the even and the odd columns), then the sums are filtered
//! horizontally and decimated, sixteen output pixels per step, with
//! explicit SIMD through `wide` (SSE2 on x86-64, NEON on AArch64, scalar
//! elsewhere; no `unsafe`). The result is bit-identical to the direct
//! convolution.
//!
//! The level buffers and the row scratch are kept between frames: building
//! a pyramid of an unchanged size allocates nothing.

use alloc::vec::Vec;

use wide::{i16x8, u8x16, u16x8};

use crate::smoothing::{Presmoothing, presmooth};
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

/// How level 0 is made from the frame.
#[derive(Clone, Copy)]
enum LevelZero {
    Copy,
    Smoothed(Presmoothing),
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
        self.build_with(image, levels, LevelZero::Copy);
    }

    /// [`Pyramid::build`] with level 0 the frame blurred by `kernel`
    /// (see [`crate::smoothing`]); the coarser levels follow from it.
    pub fn build_presmoothed(&mut self, image: GrayImage<'_>, levels: usize, kernel: Presmoothing) {
        self.build_with(image, levels, LevelZero::Smoothed(kernel));
    }

    fn build_with(&mut self, image: GrayImage<'_>, levels: usize, level_zero: LevelZero) {
        let levels = levels.clamp(1, MAX_LEVELS);
        while self.buffers.len() < levels {
            self.buffers.push(GrayBuffer::default());
        }
        let Some(first) = self.buffers.first_mut() else {
            return;
        };
        match level_zero {
            LevelZero::Copy => first.copy_from(image),
            LevelZero::Smoothed(kernel) => presmooth(image, kernel, first, &mut self.row_scratch),
        }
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

/// Pixel pairs (source columns `2k`, `2k + 1`) per vector of the vertical
/// pass: one 16-byte load per row.
const PAIRS_PER_VECTOR: usize = 8;

/// Output pixels per step of the horizontal pass: two `u16x8` sums packed
/// into one 16-byte store.
const OUTPUTS_PER_STEP: usize = 16;

/// The 16 bytes at `bytes` as eight little-endian `u16` words: each word's
/// low byte is an even column, its high byte the odd column after it.
#[inline(always)]
fn words(bytes: &[u8; 16]) -> u16x8 {
    let mut words = [0u16; 8];
    for (word, pair) in words.iter_mut().zip(bytes.as_chunks::<2>().0) {
        *word = u16::from_le_bytes(*pair);
    }
    u16x8::from(words)
}

/// `a0 + 4 a1 + 6 a2 + 4 a3 + a4` per lane (wrapping; callers keep it in
/// range).
#[inline(always)]
fn binomial(a0: u16x8, a1: u16x8, a2: u16x8, a3: u16x8, a4: u16x8) -> u16x8 {
    a0 + a4 + ((a1 + a3) << 2) + a2 * 6u16
}

/// Vertical sums of eight column pairs (16 bytes of each of the five
/// rows), split into the even and the odd columns (each at most
/// `16 · 255`). The odd sums come from the high bytes; the even ones are
/// the sums of the whole words less the odd sums shifted up, exact in
/// wrapping `u16` arithmetic because they are below `2¹⁶`.
#[inline(always)]
fn vertical_vector(chunks: [&[u8; 16]; 5]) -> (u16x8, u16x8) {
    let [w0, w1, w2, w3, w4] = chunks.map(words);
    let whole = binomial(w0, w1, w2, w3, w4);
    let odd = binomial(w0 >> 8, w1 >> 8, w2 >> 8, w3 >> 8, w4 >> 8);
    (whole - (odd << 8), odd)
}

/// [`vertical_vector`] of the eight column pairs from pair `pair` on,
/// stored at `1 + pair` in `even` and `odd`; nothing if a row is shorter.
#[inline(always)]
fn vertical_vector_at(rows: &[&[u8]; 5], pair: usize, even: &mut [u16], odd: &mut [u16]) {
    fn chunk(row: &[u8], pair: usize) -> Option<&[u8; 16]> {
        row.get(2 * pair..).and_then(<[u8]>::first_chunk::<16>)
    }
    let (Some(c0), Some(c1), Some(c2), Some(c3), Some(c4)) = (
        chunk(rows[0], pair),
        chunk(rows[1], pair),
        chunk(rows[2], pair),
        chunk(rows[3], pair),
        chunk(rows[4], pair),
    ) else {
        return;
    };
    let (e, o) = vertical_vector([c0, c1, c2, c3, c4]);
    store(even, 1 + pair, e);
    store(odd, 1 + pair, o);
}

/// Stores `value` at `slice[at..at + 8]`, if it fits.
#[inline(always)]
fn store(slice: &mut [u16], at: usize, value: u16x8) {
    if let Some(chunk) = slice.get_mut(at..).and_then(<[u16]>::first_chunk_mut::<8>) {
        *chunk = value.to_array();
    }
}

/// `slice[at..at + 8]` as a vector (zeros past the end, which the callers'
/// bounds rule out).
#[inline(always)]
fn lanes(slice: &[u16], at: usize) -> u16x8 {
    slice
        .get(at..)
        .and_then(<[u16]>::first_chunk::<8>)
        .map_or(u16x8::default(), |chunk| u16x8::from(*chunk))
}

/// Sixteen output pixels from the five runs of sixteen vertical sums that
/// their taps read, `[even[x..], odd[x..], even[x + 1..], odd[x + 1..],
/// even[x + 2..]]`: `a + 4 b + 6 c + 4 d + e` (at most
/// `16 · 16 · 255 = 65280`, so `+ 128` still fits a `u16`), rounded and
/// packed.
#[inline(always)]
fn horizontal_sums(taps: [&[u16; OUTPUTS_PER_STEP]; 5]) -> [u8; OUTPUTS_PER_STEP] {
    let half = |at: usize| {
        let [a, b, c, d, e] = taps.map(|tap| lanes(tap, at));
        let rounded: u16x8 = (binomial(a, b, c, d, e) + 128u16) >> 8;
        // ≤ 255: the signed pack does not saturate.
        i16x8::from(rounded.to_array().map(|v| v as i16))
    };
    u8x16::narrow_i16x8(half(0), half(8)).to_array()
}

/// [`horizontal_sums`] for the sixteen output pixels from `x` on; `None` if
/// the sums end before `x + 18`.
#[inline(always)]
fn horizontal_step(even: &[u16], odd: &[u16], x: usize) -> Option<[u8; OUTPUTS_PER_STEP]> {
    fn tap(slice: &[u16], at: usize) -> Option<&[u16; OUTPUTS_PER_STEP]> {
        slice.get(at..)?.first_chunk()
    }
    Some(horizontal_sums([
        tap(even, x)?,
        tap(odd, x)?,
        tap(even, x + 1)?,
        tap(odd, x + 1)?,
        tap(even, x + 2)?,
    ]))
}

/// Blurs `source` by `[1 4 6 4 1]/16` in both directions and keeps every
/// other pixel, writing `target` (already sized `⌈w/2⌉ × ⌈h/2⌉`).
///
/// Per output row, the vertical pass ([`vertical_row`]) sums five source
/// rows separately for the even and the odd source columns, and the
/// horizontal pass ([`horizontal_row`]) filters and decimates those sums.
/// With `V(x)` the vertical sum at source column `x`, the scratch holds
/// `even[k] = V(2k − 2)` and `odd[k] = V(2k − 1)` for `k` in
/// `0..⌈w/2⌉ + 2` (indices outside the row reflected).
fn pyr_down(source: GrayImage<'_>, target: &mut GrayBuffer, scratch: &mut Vec<u16>) {
    let width = source.width();
    let height = source.height();
    let half_len = target.width() + 2;
    scratch.clear();
    scratch.resize(2 * half_len, 0);
    let reflected = ReflectedEnds::new(width, half_len);
    // Rows y − 2 ..= y + 2 of output row y / 2 (reflected near the top and
    // bottom); the next output row keeps the last three and reads two.
    let row = |y: isize| match usize::try_from(y) {
        Ok(y) if y < height => source.row(y),
        _ => source.row(reflect101(y, height)),
    };
    let mut rows = [-2, -1, 0, 1, 2].map(row);
    for target_y in 0..target.height() {
        if target_y > 0 {
            let y = 2 * target_y as isize;
            rows = [rows[2], rows[3], rows[4], row(y + 1), row(y + 2)];
        }
        let (even, odd) = scratch.split_at_mut(half_len);
        vertical_row(&rows, width, even, odd);
        reflected.fill(scratch);
        let (even, odd) = scratch.split_at(half_len);
        horizontal_row(even, odd, target.row_mut(target_y));
    }
}

/// The scratch entries `even[k] = V(2k − 2)`, `odd[k] = V(2k − 1)` whose
/// column is outside the row (`k = 0`, and a few at the right end), each
/// with the inside entry it reflects to: computed once per level, copied
/// once per row.
#[derive(Debug, Clone, Copy)]
struct ReflectedEnds {
    /// `(to, from)` pairs: an index into the concatenation `even ++ odd`
    /// (`half_len` each) that is outside the row, and the one it copies.
    copies: [(usize, usize); 5],
    /// How many of `copies` are used.
    len: usize,
}

impl ReflectedEnds {
    /// The outside entries of a `width`-pixel row, `half_len` per half.
    fn new(width: usize, half_len: usize) -> Self {
        // Column x lives at even[1 + x/2] or odd[1 + x/2].
        let slot = |x: usize| {
            if x.is_multiple_of(2) {
                1 + x / 2
            } else {
                half_len + 1 + x / 2
            }
        };
        let mut ends = Self {
            copies: [(0, 0); 5],
            len: 0,
        };
        // even[k] = V(2k − 2) is outside the row for k = 0 and for
        // 2k − 2 ≥ width, odd[k] = V(2k − 1) for k = 0 and 2k − 1 ≥ width.
        let even_outside = core::iter::once(0).chain(width.div_ceil(2) + 1..half_len);
        let odd_outside = core::iter::once(0).chain((width + 2) / 2..half_len);
        let outside = even_outside
            .map(|k| (k, reflect101(2 * k as isize - 2, width)))
            .chain(odd_outside.map(|k| (half_len + k, reflect101(2 * k as isize - 1, width))));
        for (copy, (to, from)) in ends.copies.iter_mut().zip(outside) {
            *copy = (to, slot(from));
            ends.len += 1;
        }
        ends
    }

    /// Copies the reflected entries within `sums`, the concatenation
    /// `even ++ odd`.
    #[inline]
    fn fill(&self, sums: &mut [u16]) {
        for &(to, from) in self.copies.iter().take(self.len) {
            if let (Some(&value), true) = (sums.get(from), to < sums.len()) {
                sums[to] = value;
            }
        }
    }
}

/// Vertical pass of one output row: `even[1 + k] = V(2k)` and
/// `odd[1 + k] = V(2k + 1)` for every column of the five `width`-pixel
/// rows. 16 bytes of a row are read as eight little-endian `u16` words:
/// the odd columns' sums are those of the words' high bytes, the even
/// columns' the sums of the whole words less the odd sums shifted up, so
/// the sums come out deinterleaved in `u16` lanes (`wide::u16x8`: SSE2,
/// NEON or scalar) without masks. A row that is not a
/// whole number of vectors ends with one vector overlapping the previous
/// one (recomputing identical sums), or in scalar code when it is shorter
/// than a vector.
#[inline(always)]
fn vertical_row(rows: &[&[u8]; 5], width: usize, even: &mut [u16], odd: &mut [u16]) {
    let pairs = width / 2;
    let (Some(even_inner), Some(odd_inner)) =
        (even.get_mut(1..1 + pairs), odd.get_mut(1..1 + pairs))
    else {
        return;
    };
    let [c0, c1, c2, c3, c4] = rows.map(|row| row.as_chunks::<16>().0);
    for ((((((e, o), a0), a1), a2), a3), a4) in even_inner
        .as_chunks_mut::<PAIRS_PER_VECTOR>()
        .0
        .iter_mut()
        .zip(odd_inner.as_chunks_mut::<PAIRS_PER_VECTOR>().0)
        .zip(c0)
        .zip(c1)
        .zip(c2)
        .zip(c3)
        .zip(c4)
    {
        let (even_sums, odd_sums) = vertical_vector([a0, a1, a2, a3, a4]);
        *e = even_sums.to_array();
        *o = odd_sums.to_array();
    }
    if !pairs.is_multiple_of(PAIRS_PER_VECTOR) {
        if pairs >= PAIRS_PER_VECTOR {
            vertical_vector_at(rows, pairs - PAIRS_PER_VECTOR, even, odd);
        } else {
            for pair in 0..pairs {
                if let (Some(e), Some(o)) = (even.get_mut(1 + pair), odd.get_mut(1 + pair)) {
                    *e = vertical_scalar(rows, 2 * pair);
                    *o = vertical_scalar(rows, 2 * pair + 1);
                }
            }
        }
    }
    // The last even column of an odd-width row.
    if !width.is_multiple_of(2)
        && let Some(e) = even.get_mut(1 + pairs)
    {
        *e = vertical_scalar(rows, width - 1);
    }
}

/// Horizontal pass of one output row from the vertical sums (`even`, `odd`
/// both `out.len() + 2` long): whole steps of sixteen pixels, then one step
/// ending at the last pixel (or scalar pixels for a row narrower than a
/// step).
#[inline(always)]
fn horizontal_row(even: &[u16], odd: &[u16], out: &mut [u8]) {
    let width = out.len();
    // Five views of the sums, each cut into steps: step i of
    // `steps(even, j)` is `even[16 i + j .. 16 i + j + 16]`. Zipped slice
    // iterators need no bounds check per step.
    fn steps(slice: &[u16], from: usize) -> &[[u16; OUTPUTS_PER_STEP]] {
        slice.get(from..).unwrap_or(&[]).as_chunks().0
    }
    let (e0, e1, e2, o0, o1) = (
        steps(even, 0),
        steps(even, 1),
        steps(even, 2),
        steps(odd, 0),
        steps(odd, 1),
    );
    let (chunks, _) = out.as_chunks_mut::<OUTPUTS_PER_STEP>();
    for (((((chunk, a), b), c), d), e) in chunks.iter_mut().zip(e0).zip(o0).zip(e1).zip(o1).zip(e2)
    {
        *chunk = horizontal_sums([a, b, c, d, e]);
    }
    if width.is_multiple_of(OUTPUTS_PER_STEP) {
        return;
    }
    if width >= OUTPUTS_PER_STEP {
        let x = width - OUTPUTS_PER_STEP;
        if let (Some(pixels), Some(chunk)) = (
            horizontal_step(even, odd, x),
            out.get_mut(x..).and_then(<[u8]>::first_chunk_mut::<16>),
        ) {
            *chunk = pixels;
        }
    } else {
        for (x, pixel) in out.iter_mut().enumerate() {
            let at = |s: &[u16], i: usize| s.get(i).copied().unwrap_or(0);
            let sum = at(even, x)
                + at(even, x + 2)
                + 4 * (at(odd, x) + at(odd, x + 1))
                + 6 * at(even, x + 1);
            *pixel = ((sum + 128) >> 8) as u8;
        }
    }
}

/// Vertical sum `r0 + 4 r1 + 6 r2 + 4 r3 + r4` at column `x` of the five
/// rows (0 outside them).
#[inline]
fn vertical_scalar(rows: &[&[u8]; 5], x: usize) -> u16 {
    let [r0, r1, r2, r3, r4] = rows.map(|row| u16::from(row.get(x).copied().unwrap_or(0)));
    r0 + r4 + 4 * (r1 + r3) + 6 * r2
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
