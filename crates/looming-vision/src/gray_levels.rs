//! Frames that carry too few gray levels for optical flow: 1-bit dithered
//! or binary images.
//!
//! A dithered frame (a 1-bit camera mode, an image saved as a 2-colour
//! GIF) encodes its gray levels as the density of black and white pixels.
//! FAST finds plenty of corners in that pattern and Lucas–Kanade tracks
//! them, but the dither pattern does not move with the ground — it is
//! redrawn for every frame — so the measured divergence is near zero
//! whatever the motion (a rendered −0.3 1/s approach, dithered, reads
//! about −0.001 1/s with every frame tracked). The pipeline therefore
//! checks each frame's levels and refuses the pair instead of reporting a
//! confident wrong answer.
//!
//! The check samples a sparse grid ([`SAMPLE_GRID`] × [`SAMPLE_GRID`]
//! points at most, each with its right-hand neighbour): it counts the
//! distinct gray values seen, and how often neighbouring pixels differ.
//! A frame is flagged when it has at most [`MAX_DITHER_LEVELS`] levels and
//! at least [`MIN_DITHER_CHANGE_FRACTION`] of the neighbouring pairs
//! differ. Both are needed: a clean two-level checkerboard has few levels
//! but large uniform squares, and measures well; a dithered frame changes
//! from pixel to pixel. The pipeline's check ([`is_dithered`]) stops as
//! soon as the sample has more than [`MAX_DITHER_LEVELS`] levels, a dozen
//! reads on textured ground; a few-level frame costs the whole grid, a few
//! thousand byte reads, independent of the frame size.

use crate::GrayImage;

/// Most points per side of the sampled grid.
pub const SAMPLE_GRID: usize = 64;

/// A frame with at most this many distinct gray levels (in the sample)
/// may be dithered.
pub const MAX_DITHER_LEVELS: usize = 4;

/// Share of sampled neighbouring pixel pairs that differ, at or above
/// which a few-level frame counts as dithered (uniform regions stay
/// below it; a 50 % dither is near 0.5).
pub const MIN_DITHER_CHANGE_FRACTION: f64 = 0.2;

/// What the sample of a frame's gray levels shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GrayLevelSample {
    /// Distinct gray values among the sampled pixels.
    pub distinct_levels: usize,
    /// Share of sampled horizontal neighbour pairs whose values differ.
    pub change_fraction: f64,
}

impl GrayLevelSample {
    /// Samples `image` (see the module docs).
    pub fn of(image: &GrayImage<'_>) -> Self {
        Self::sample(image, usize::MAX)
    }

    /// Whether the frame looks dithered or binary: too few gray levels,
    /// changing from pixel to pixel.
    pub fn is_dithered(&self) -> bool {
        self.distinct_levels <= MAX_DITHER_LEVELS
            && self.change_fraction >= MIN_DITHER_CHANGE_FRACTION
    }

    /// The grid sample of `image`, stopped at the first sampled pixel that
    /// brings the distinct levels above `max_levels`: then only
    /// `distinct_levels` (`max_levels + 1`) is meaningful, and the sample
    /// is not dithered.
    fn sample(image: &GrayImage<'_>, max_levels: usize) -> Self {
        let (width, height) = (image.width(), image.height());
        let step_x = (width / SAMPLE_GRID).max(1);
        let step_y = (height / SAMPLE_GRID).max(1);
        let mut seen = [0u64; 4];
        let mut distinct_levels = 0usize;
        let (mut pairs, mut changes) = (0usize, 0usize);
        for y in (0..height).step_by(step_y) {
            let row = image.row(y);
            for x in (0..width.saturating_sub(1)).step_by(step_x) {
                let (value, right) = (row[x], row[x + 1]);
                for level in [value, right] {
                    let (word, bit) = (usize::from(level >> 6), 1u64 << (level & 63));
                    if seen[word] & bit == 0 {
                        seen[word] |= bit;
                        distinct_levels += 1;
                    }
                }
                if distinct_levels > max_levels {
                    return Self {
                        distinct_levels,
                        change_fraction: 0.0,
                    };
                }
                pairs += 1;
                changes += usize::from(value != right);
            }
        }
        Self {
            distinct_levels,
            change_fraction: if pairs == 0 {
                0.0
            } else {
                changes as f64 / pairs as f64
            },
        }
    }
}

/// `GrayLevelSample::of(image).is_dithered()`, stopping at the first
/// sampled pixel that brings the distinct levels above
/// [`MAX_DITHER_LEVELS`]: on textured ground a dozen reads instead of the
/// whole grid (which cost about 8 % of a 320×240 frame's vision).
pub fn is_dithered(image: &GrayImage<'_>) -> bool {
    GrayLevelSample::sample(image, MAX_DITHER_LEVELS).is_dithered()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::synthetic::{Texture, render};
    use alloc::vec::Vec;

    /// Ordered (Bayer 4×4) 1-bit dither of a gray frame.
    fn dither(gray: &[u8], width: usize) -> Vec<u8> {
        const BAYER: [[u8; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];
        gray.iter()
            .enumerate()
            .map(|(index, &value)| {
                let (x, y) = (index % width, index / width);
                let threshold = BAYER[y % 4][x % 4] * 16 + 8;
                if value > threshold { 255 } else { 0 }
            })
            .collect()
    }

    #[test]
    fn flags_dithered_frames_not_textured_or_blocky_ones() {
        let (width, height) = (160, 120);
        let textured = render(&Texture::new(5), width, height, 1.0, [0.0, 0.0]);
        let sample = GrayLevelSample::of(&textured.view());
        assert!(!sample.is_dithered(), "{sample:?}");
        assert!(sample.distinct_levels > 50, "{sample:?}");

        let dithered = dither(textured.as_slice(), width);
        let view = GrayImage::from_slice(&dithered, width, height).unwrap();
        let sample = GrayLevelSample::of(&view);
        assert!(sample.is_dithered(), "{sample:?}");

        // Two levels in 8-pixel squares: few levels, but not dithered.
        let checker: Vec<u8> = (0..width * height)
            .map(|index| {
                let (x, y) = (index % width, index / width);
                if (x / 8 + y / 8) % 2 == 0 { 30 } else { 220 }
            })
            .collect();
        let view = GrayImage::from_slice(&checker, width, height).unwrap();
        let sample = GrayLevelSample::of(&view);
        assert_eq!(sample.distinct_levels, 2);
        assert!(!sample.is_dithered(), "{sample:?}");
    }

    proptest::proptest! {
        /// The early-exit check agrees with the full sample, on frames of
        /// a few levels (where it must read everything) and of many.
        #[test]
        fn the_early_exit_agrees_with_the_full_sample(
            width in 1usize..200,
            height in 1usize..90,
            levels in proptest::sample::select(alloc::vec![1u8, 2, 3, 4, 5, 6, 255]),
            seed in 0u64..1000,
        ) {
            let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
            let pixels: Vec<u8> = (0..width * height)
                .map(|_| {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state % u64::from(levels)) as u8 * (255 / levels.max(1))
                })
                .collect();
            let view = GrayImage::from_slice(&pixels, width, height).unwrap();
            proptest::prop_assert_eq!(is_dithered(&view), GrayLevelSample::of(&view).is_dithered());
        }
    }

    #[test]
    fn tiny_frames_are_sampled_whole() {
        let pixels = [0u8, 255, 0, 255, 255, 0, 255, 0];
        let view = GrayImage::from_slice(&pixels, 4, 2).unwrap();
        let sample = GrayLevelSample::of(&view);
        assert_eq!(sample.distinct_levels, 2);
        assert!((sample.change_fraction - 1.0).abs() < 1e-12);
        let single = GrayImage::from_slice(&pixels[..1], 1, 1).unwrap();
        assert_eq!(GrayLevelSample::of(&single).change_fraction, 0.0);
    }

    /// At most [`SAMPLE_GRID`] points per row are read (each with its
    /// right-hand neighbour), whatever the width: a frame whose every
    /// column has its own level shows at most twice that many levels.
    #[test]
    fn at_most_sample_grid_columns_are_read() {
        let (width, height) = (320, 8);
        let pixels: Vec<u8> = (0..height)
            .flat_map(|_| (0..width).map(|x| (x % 256) as u8))
            .collect();
        let image = GrayImage::new(&pixels, width, height, width).unwrap();
        let sample = GrayLevelSample::of(&image);
        assert!(sample.distinct_levels <= 2 * SAMPLE_GRID, "{sample:?}");
        assert!(sample.distinct_levels >= SAMPLE_GRID, "{sample:?}");
        // Rows likewise: at most SAMPLE_GRID of them.
        let (width, height) = (8, 320);
        let pixels: Vec<u8> = (0..height)
            .flat_map(|y| core::iter::repeat_n((y % 256) as u8, width))
            .collect();
        let image = GrayImage::new(&pixels, width, height, width).unwrap();
        let sample = GrayLevelSample::of(&image);
        assert!(sample.distinct_levels <= SAMPLE_GRID, "{sample:?}");
        assert!(sample.distinct_levels >= SAMPLE_GRID / 2, "{sample:?}");
    }
}
