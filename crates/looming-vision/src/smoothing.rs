//! Pre-smoothing of the full-resolution frame before tracking.
//!
//! **Why.** Lucas–Kanade samples the matched window at fractional
//! positions by bilinear interpolation, which low-passes the image by an
//! amount that depends on the fraction (none at a whole pixel, most at a
//! half), while the template of a FAST corner sits on whole pixels. On
//! sharp frames (detail near the pixel size, slightly aliased) the matched
//! window is then systematically smoother than the template, and the
//! Gauss–Newton minimum is pulled towards whole-pixel displacements
//! ("pixel locking"): sub-pixel motions are read short or long by a few
//! hundredths of a pixel, coherently over the frame — a divergence bias of
//! a few 0.001 1/s at small `|D|` and high frame rates. A small Gaussian
//! blur of both frames removes the detail that bilinear interpolation
//! cannot reproduce, so the interpolated window matches the template at
//! every fraction. FAST still runs on the unsmoothed frame.
//!
//! **Kernels.** Separable binomials with `BORDER_REFLECT_101` edges (as the
//! pyramid), rounded to nearest: `[1 2 1] / 4` (σ ≈ 0.71 px) or
//! `[1 4 6 4 1] / 16` (σ = 1 px) in each direction. Integer arithmetic in
//! `u16` (at most `16 · 16 · 255 + 128 < 2¹⁶`), written as plain loops over
//! equal-length slices that the compiler vectorises; the scratch is kept
//! between frames.

use alloc::vec::Vec;

use crate::{GrayBuffer, GrayImage};

/// Which blur runs on the full-resolution frame before the pyramid.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum Presmoothing {
    /// Track on the frame as it is.
    None,
    /// `[1 2 1] / 4` in each direction (σ ≈ 0.71 px).
    Binomial3,
    /// `[1 4 6 4 1] / 16` in each direction (σ = 1 px).
    Binomial5,
}

impl Presmoothing {
    /// Half the kernel's width (pixels): 0, 1 or 2.
    pub fn radius(self) -> usize {
        match self {
            Self::None => 0,
            Self::Binomial3 => 1,
            Self::Binomial5 => 2,
        }
    }
}

/// Rows sampled by [`mean_abs_gradient`]: one in this many.
const GRADIENT_ROW_STEP: usize = 4;

/// Mean absolute horizontal difference of neighbouring pixels (gray levels
/// per pixel) over every `GRADIENT_ROW_STEP`-th row: the frame's
/// sharpness and contrast together. Pre-smoothing helps sharp, contrasted
/// frames; on low-contrast ground (a few gray levels) the blurred frame,
/// rounded back to 8 bits, loses more to quantisation than the
/// interpolation bias it removes, so the pipeline smooths only frames whose
/// figure reaches [`crate::PipelineConfig::presmoothing_min_gradient`].
pub fn mean_abs_gradient(image: GrayImage<'_>) -> f64 {
    let (mut sum, mut count) = (0u64, 0u64);
    for y in (0..image.height()).step_by(GRADIENT_ROW_STEP) {
        let row = image.row(y);
        let (left, right) = (
            &row[..row.len().saturating_sub(1)],
            row.get(1..).unwrap_or(&[]),
        );
        sum += left
            .iter()
            .zip(right)
            .map(|(&a, &b)| u64::from(a.abs_diff(b)))
            .sum::<u64>();
        count += left.len() as u64;
    }
    if count == 0 {
        0.0
    } else {
        sum as f64 / count as f64
    }
}

/// Reflects `index` into `0..len` without repeating the edge.
#[inline]
fn reflect101(index: isize, len: usize) -> usize {
    let last = len as isize - 1;
    if last <= 0 {
        return 0;
    }
    let mut i = index.abs();
    if i > last {
        i = 2 * last - i;
    }
    i.clamp(0, last) as usize
}

/// Blurs `source` with `kernel` into `target` (resized to the source's
/// size); `scratch` holds one row of vertical sums with reflected ends.
/// [`Presmoothing::None`] copies.
pub fn presmooth(
    source: GrayImage<'_>,
    kernel: Presmoothing,
    target: &mut GrayBuffer,
    scratch: &mut Vec<u16>,
) {
    let (width, height) = (source.width(), source.height());
    let radius = kernel.radius();
    if radius == 0 || width <= 2 * radius || height <= 2 * radius {
        target.copy_from(source);
        return;
    }
    if target.resize(width, height).is_err() {
        target.copy_from(source);
        return;
    }
    scratch.clear();
    scratch.resize(width + 2 * radius, 0);
    let row = |y: isize| source.row(reflect101(y, height));
    for y in 0..height {
        let centre = y as isize;
        let sums = &mut scratch[radius..radius + width];
        match kernel {
            Presmoothing::Binomial3 => {
                let (a, b, c) = (row(centre - 1), row(centre), row(centre + 1));
                for (((sum, &a), &b), &c) in sums.iter_mut().zip(a).zip(b).zip(c) {
                    *sum = u16::from(a) + 2 * u16::from(b) + u16::from(c);
                }
            }
            Presmoothing::Binomial5 | Presmoothing::None => {
                let (a, b, c) = (row(centre - 2), row(centre - 1), row(centre));
                let (d, e) = (row(centre + 1), row(centre + 2));
                for (((((sum, &a), &b), &c), &d), &e) in
                    sums.iter_mut().zip(a).zip(b).zip(c).zip(d).zip(e)
                {
                    *sum = u16::from(a)
                        + u16::from(e)
                        + 4 * (u16::from(b) + u16::from(d))
                        + 6 * u16::from(c);
                }
            }
        }
        // Reflected ends of the row of sums.
        for k in 1..=radius {
            scratch[radius - k] = scratch[radius + k.min(width - 1)];
            scratch[radius + width - 1 + k] = scratch[radius + width - 1 - k.min(width - 1)];
        }
        let out = target.row_mut(y);
        let out = &mut out[..width];
        match kernel {
            Presmoothing::Binomial3 => {
                let (a, b, c) = (
                    &scratch[..width],
                    &scratch[1..=width],
                    &scratch[2..width + 2],
                );
                for (((o, &a), &b), &c) in out.iter_mut().zip(a).zip(b).zip(c) {
                    *o = ((a + 2 * b + c + 8) >> 4) as u8;
                }
            }
            Presmoothing::Binomial5 | Presmoothing::None => {
                let (a, b, c) = (
                    &scratch[..width],
                    &scratch[1..=width],
                    &scratch[2..width + 2],
                );
                let (d, e) = (&scratch[3..width + 3], &scratch[4..width + 4]);
                for (((((o, &a), &b), &c), &d), &e) in
                    out.iter_mut().zip(a).zip(b).zip(c).zip(d).zip(e)
                {
                    *o = ((a + e + 4 * (b + d) + 6 * c + 128) >> 8) as u8;
                }
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::rng::SeededRng;

    /// Direct 2-D convolution with reflected borders, rounded to nearest.
    fn reference(source: &GrayBuffer, kernel: Presmoothing) -> Vec<u8> {
        let taps: &[u32] = match kernel {
            Presmoothing::None => &[1],
            Presmoothing::Binomial3 => &[1, 2, 1],
            Presmoothing::Binomial5 => &[1, 4, 6, 4, 1],
        };
        let radius = (taps.len() / 2) as isize;
        let total: u32 = taps.iter().sum::<u32>().pow(2);
        let (w, h) = (source.width(), source.height());
        let view = source.view();
        let mut out = Vec::new();
        for y in 0..h {
            for x in 0..w {
                let mut sum = 0;
                for (j, &wy) in taps.iter().enumerate() {
                    for (i, &wx) in taps.iter().enumerate() {
                        let sx = reflect101(x as isize + i as isize - radius, w);
                        let sy = reflect101(y as isize + j as isize - radius, h);
                        sum += wx * wy * u32::from(view.get(sx, sy).unwrap());
                    }
                }
                out.push(((sum + total / 2) / total) as u8);
            }
        }
        out
    }

    #[test]
    fn gradient_measures_contrast() {
        let flat = GrayBuffer::new(16, 8).unwrap();
        assert_eq!(mean_abs_gradient(flat.view()), 0.0);
        let stripes: Vec<u8> = (0..16 * 8)
            .map(|i| if i % 2 == 0 { 10 } else { 30 })
            .collect();
        let stripes = GrayBuffer::from_vec(stripes, 16, 8).unwrap();
        assert_eq!(mean_abs_gradient(stripes.view()), 20.0);
        let one = GrayBuffer::new(1, 1).unwrap();
        assert_eq!(mean_abs_gradient(one.view()), 0.0);
    }

    #[test]
    fn equals_the_direct_convolution() {
        let mut rng = SeededRng::new(3);
        let mut scratch = Vec::new();
        let mut target = GrayBuffer::default();
        for (w, h) in [(37, 23), (6, 5), (320, 8), (3, 3), (1, 4)] {
            let data: Vec<u8> = (0..w * h).map(|_| rng.next_below(256) as u8).collect();
            let source = GrayBuffer::from_vec(data, w, h).unwrap();
            for kernel in [
                Presmoothing::None,
                Presmoothing::Binomial3,
                Presmoothing::Binomial5,
            ] {
                presmooth(source.view(), kernel, &mut target, &mut scratch);
                let small = w <= 2 * kernel.radius() || h <= 2 * kernel.radius();
                let expected = if small {
                    source.as_slice().to_vec()
                } else {
                    reference(&source, kernel)
                };
                assert_eq!(target.as_slice(), &expected[..], "{w}×{h} {kernel:?}");
            }
        }
    }
}
