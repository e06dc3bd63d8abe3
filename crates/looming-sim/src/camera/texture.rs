//! Gray texture on the ground plane, in metres, tiled, with a mip-map.
//!
//! A texture of `width_px × height_px` texels covers a tile of
//! `width_m × height_m` metres (square texels: `height_m = width_m ·
//! height_px / width_px`) and repeats in both directions, so any camera
//! position and height sees texture. Texel `(i, j)` has its centre at
//! `((i + 0.5) · texel_m, (j + 0.5) · texel_m)`.
//!
//! Anti-aliasing: level 0 holds the texels; each further level halves the
//! resolution with a 2×2 box filter (wrapping at the tile edge) down to one
//! texel. [`Texture::sample`] reads bilinearly from the two levels whose
//! texel size brackets the ground footprint of one pixel and blends them
//! (trilinear filtering), so that a camera high above a fine texture sees
//! its local mean rather than aliased noise. Gray values are in 0..=255.

use super::error::RenderError;

/// One level of the mip-map: a tile at a given resolution.
#[derive(Debug, Clone)]
pub(crate) struct MipLevel {
    pub(crate) width: usize,
    pub(crate) height: usize,
    /// Texel width and height in metres at this level.
    pub(crate) texel_w_m: f64,
    pub(crate) texel_h_m: f64,
    /// Gray values, row-major, 0..=255.
    pub(crate) data: Vec<f32>,
}

/// Texel indices and weight of one bilinear axis lookup.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Tap {
    pub(crate) i0: usize,
    pub(crate) i1: usize,
    /// Weight of `i1`; `i0` gets `1 − weight`.
    pub(crate) weight: f32,
}

impl MipLevel {
    /// Wrapped bilinear tap along one axis: texel coordinate of ground
    /// coordinate `coordinate_m` at texel size `texel_m` over `count` texels.
    pub(crate) fn tap(coordinate_m: f64, texel_m: f64, count: usize) -> Tap {
        let count_f = count as f64;
        // Texel centres at (i + 0.5)·texel: shift so that centres are integers.
        let position = (coordinate_m / texel_m - 0.5).rem_euclid(count_f);
        let floor = position.floor();
        // `rem_euclid` may round up to `count_f`; the modulo keeps it in range.
        let i0 = (floor as usize) % count;
        let i1 = (i0 + 1) % count;
        let weight = (position - floor) as f32;
        Tap {
            i0,
            i1,
            weight: if weight.is_finite() {
                weight.clamp(0.0, 1.0)
            } else {
                0.0
            },
        }
    }

    /// Wrapped bilinear tap at `position` in texels of this axis (texel
    /// centres at integers), as [`Self::tap`] gives for `coordinate_m /
    /// texel_m − 0.5`, but without a floating-point remainder, `floor` (library
    /// calls on baseline x86-64) or an integer division: the per-pixel path
    /// of tilted views calls it twice per sample. Non-finite or huge
    /// positions give some texel with weight 0.
    #[inline]
    pub(crate) fn tap_texels(position: f64, count: usize) -> Tap {
        let count_f = count as f64;
        // Wrap into [0, count) with a multiply and truncations.
        let wrapped = position - floor_of(position * (1.0 / count_f)) as f64 * count_f;
        let floor = floor_of(wrapped);
        let weight = (wrapped - floor as f64) as f32;
        // Rounding can leave `wrapped` a hair outside [0, count).
        let i0 = floor.clamp(0, count as i64 - 1) as usize;
        let i1 = if i0 + 1 == count { 0 } else { i0 + 1 };
        Tap {
            i0,
            i1,
            weight: if (0.0..=1.0).contains(&weight) {
                weight
            } else {
                0.0
            },
        }
    }

    /// Bilinear value at the given column and row taps.
    #[inline]
    pub(crate) fn bilinear(&self, column: Tap, row: Tap) -> f32 {
        let top = &self.data[row.i0 * self.width..(row.i0 + 1) * self.width];
        let bottom = &self.data[row.i1 * self.width..(row.i1 + 1) * self.width];
        let upper = top[column.i0] + (top[column.i1] - top[column.i0]) * column.weight;
        let lower = bottom[column.i0] + (bottom[column.i1] - bottom[column.i0]) * column.weight;
        upper + (lower - upper) * row.weight
    }

    /// The next coarser level: 2×2 box average, wrapping at the edges.
    fn halved(&self, tile_w_m: f64, tile_h_m: f64) -> Self {
        let width = self.width.div_ceil(2);
        let height = self.height.div_ceil(2);
        let mut data = Vec::with_capacity(width * height);
        for j in 0..height {
            let (r0, r1) = ((2 * j) % self.height, (2 * j + 1) % self.height);
            for i in 0..width {
                let (c0, c1) = ((2 * i) % self.width, (2 * i + 1) % self.width);
                let sum = self.data[r0 * self.width + c0]
                    + self.data[r0 * self.width + c1]
                    + self.data[r1 * self.width + c0]
                    + self.data[r1 * self.width + c1];
                data.push(sum / 4.0);
            }
        }
        Self {
            width,
            height,
            texel_w_m: tile_w_m / width as f64,
            texel_h_m: tile_h_m / height as f64,
            data,
        }
    }
}

/// `floor(value)` as an integer by truncation (`as` saturates, NaN → 0),
/// without a library call.
#[inline]
fn floor_of(value: f64) -> i64 {
    let truncated = value as i64;
    truncated.wrapping_sub(i64::from((truncated as f64) > value))
}

/// Trilinear level selection: the two levels to blend and the weight of
/// the coarser one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct LevelBlend {
    pub(crate) fine: usize,
    pub(crate) coarse: usize,
    pub(crate) coarse_weight: f32,
}

/// A tiled gray texture on the ground plane with its mip-map.
///
/// # Examples
///
/// ```
/// use looming_sim::camera::Texture;
///
/// // A 2×2 checker covering 1 m × 1 m, repeated over the whole plane.
/// let texture = Texture::from_gray(&[0, 255, 255, 0], 2, 2, 1.0)?;
/// assert_eq!(texture.height_m(), 1.0);
/// // Seen from far away (footprint 10 m), it is uniform mid-gray.
/// assert!((texture.sample(3.3, -7.1, 10.0) - 127.5).abs() < 1e-3);
/// # Ok::<(), looming_sim::camera::RenderError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Texture {
    levels: Vec<MipLevel>,
    width_m: f64,
    height_m: f64,
}

impl Texture {
    /// A texture from 8-bit gray texels (row-major, `width_px · height_px`
    /// bytes, no padding) covering `width_m` metres across; the height in
    /// metres follows from square texels.
    pub fn from_gray(
        data: &[u8],
        width_px: usize,
        height_px: usize,
        width_m: f64,
    ) -> Result<Self, RenderError> {
        let values: Vec<f32> = data.iter().map(|&gray| f32::from(gray)).collect();
        Self::from_values(values, width_px, height_px, width_m)
    }

    /// A texture from gray values in 0..=255 (clamped), as [`Self::from_gray`].
    pub(crate) fn from_values(
        mut values: Vec<f32>,
        width_px: usize,
        height_px: usize,
        width_m: f64,
    ) -> Result<Self, RenderError> {
        let expected = width_px.checked_mul(height_px).unwrap_or(0);
        if expected == 0 || values.len() != expected {
            return Err(RenderError::TextureSize {
                width_px,
                height_px,
                expected,
                actual: values.len(),
            });
        }
        if !(width_m.is_finite() && width_m > 0.0) {
            return Err(RenderError::NotPositive {
                name: "texture width (m)",
                value: width_m,
            });
        }
        for value in &mut values {
            *value = if value.is_finite() {
                value.clamp(0.0, 255.0)
            } else {
                0.0
            };
        }
        let height_m = width_m * height_px as f64 / width_px as f64;
        let mut levels = vec![MipLevel {
            width: width_px,
            height: height_px,
            texel_w_m: width_m / width_px as f64,
            texel_h_m: height_m / height_px as f64,
            data: values,
        }];
        while let Some(last) = levels.last() {
            if last.width == 1 && last.height == 1 {
                break;
            }
            let next = last.halved(width_m, height_m);
            levels.push(next);
        }
        Ok(Self {
            levels,
            width_m,
            height_m,
        })
    }

    /// Tile width, metres.
    pub fn width_m(&self) -> f64 {
        self.width_m
    }

    /// Tile height, metres.
    pub fn height_m(&self) -> f64 {
        self.height_m
    }

    /// Tile width, texels (level 0).
    pub fn width_px(&self) -> usize {
        self.levels[0].width
    }

    /// Tile height, texels (level 0).
    pub fn height_px(&self) -> usize {
        self.levels[0].height
    }

    /// Size of one level-0 texel, metres.
    pub fn texel_m(&self) -> f64 {
        self.levels[0].texel_w_m
    }

    /// Number of mip-map levels, from full resolution down to 1×1.
    pub fn level_count(&self) -> usize {
        self.levels.len()
    }

    /// Mean gray value of the whole tile (the 1×1 level).
    pub fn mean_gray(&self) -> f64 {
        self.levels
            .last()
            .and_then(|level| level.data.first())
            .map_or(0.0, |&value| f64::from(value))
    }

    pub(crate) fn level(&self, index: usize) -> &MipLevel {
        &self.levels[index.min(self.levels.len() - 1)]
    }

    /// Levels to blend for a pixel whose ground footprint is `footprint_m`.
    pub(crate) fn level_blend(&self, footprint_m: f64) -> LevelBlend {
        let last = self.levels.len() - 1;
        let lod = (footprint_m / self.texel_m()).log2();
        if !lod.is_finite() || lod <= 0.0 {
            // Magnification (or a degenerate footprint): the finest level.
            if lod.is_infinite() && lod > 0.0 {
                return LevelBlend {
                    fine: last,
                    coarse: last,
                    coarse_weight: 0.0,
                };
            }
            return LevelBlend {
                fine: 0,
                coarse: 0,
                coarse_weight: 0.0,
            };
        }
        if lod >= last as f64 {
            return LevelBlend {
                fine: last,
                coarse: last,
                coarse_weight: 0.0,
            };
        }
        let fine = lod.floor() as usize;
        LevelBlend {
            fine,
            coarse: (fine + 1).min(last),
            coarse_weight: (lod - lod.floor()) as f32,
        }
    }

    /// Gray value (0..=255) at ground point `(x_m, y_m)`, pre-filtered for a
    /// pixel footprint of `footprint_m` metres (trilinear mip-mapping).
    pub fn sample(&self, x_m: f64, y_m: f64, footprint_m: f64) -> f64 {
        let blend = self.level_blend(footprint_m);
        let read = |index: usize| {
            let level = self.level(index);
            let column = MipLevel::tap(x_m, level.texel_w_m, level.width);
            let row = MipLevel::tap(y_m, level.texel_h_m, level.height);
            level.bilinear(column, row)
        };
        let fine = read(blend.fine);
        let value = if blend.coarse_weight > 0.0 {
            fine + (read(blend.coarse) - fine) * blend.coarse_weight
        } else {
            fine
        };
        f64::from(value)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    proptest::proptest! {
        /// The per-pixel tap reads the same bilinear value as the reference
        /// tap, anywhere on the plane (both wrap the tile).
        #[test]
        fn texel_tap_matches_the_reference_tap(
            x_m in -1e4f64..1e4,
            y_m in -1e4f64..1e4,
            tile_m in 0.1f64..10.0,
        ) {
            let texture = Texture::procedural(super::super::procedural::TextureKind::Coarse, 64, tile_m, 4).unwrap();
            let level = texture.level(0);
            let reference = level.bilinear(
                MipLevel::tap(x_m, level.texel_w_m, level.width),
                MipLevel::tap(y_m, level.texel_h_m, level.height),
            );
            let fast = level.bilinear(
                MipLevel::tap_texels(x_m * (1.0 / level.texel_w_m) - 0.5, level.width),
                MipLevel::tap_texels(y_m * (1.0 / level.texel_h_m) - 0.5, level.height),
            );
            proptest::prop_assert!((reference - fast).abs() < 0.01, "{reference} vs {fast}");
        }
    }

    #[test]
    fn texel_tap_wraps_and_survives_bad_positions() {
        let tap = MipLevel::tap_texels(-0.25, 8);
        assert_eq!((tap.i0, tap.i1, tap.weight), (7, 0, 0.75));
        let tap = MipLevel::tap_texels(15.5, 8);
        assert_eq!((tap.i0, tap.i1, tap.weight), (7, 0, 0.5));
        for position in [f64::NAN, f64::INFINITY, -1e300] {
            let tap = MipLevel::tap_texels(position, 8);
            assert!(tap.i0 < 8 && tap.i1 < 8 && tap.weight == 0.0, "{position}");
        }
    }

    #[test]
    fn rejects_bad_buffers_and_sizes() {
        assert!(Texture::from_gray(&[], 0, 0, 1.0).is_err());
        assert!(Texture::from_gray(&[1, 2, 3], 2, 2, 1.0).is_err());
        assert!(Texture::from_gray(&[1, 2, 3, 4], 2, 2, 0.0).is_err());
        assert!(Texture::from_gray(&[1, 2, 3, 4], 2, 2, f64::NAN).is_err());
    }

    #[test]
    fn samples_texel_centres_exactly_and_wraps() {
        let texture = Texture::from_gray(&[10, 20, 30, 40, 50, 60], 3, 2, 3.0).unwrap();
        assert_eq!(texture.height_m(), 2.0);
        // Centre of texel (1, 1) is at (1.5, 1.5) m.
        assert!((texture.sample(1.5, 1.5, 0.01) - 50.0).abs() < 1e-4);
        // One tile away in each direction: the same value.
        assert!((texture.sample(1.5 - 3.0, 1.5 + 2.0, 0.01) - 50.0).abs() < 1e-4);
        // Half way between texels (0,0) and (1,0).
        assert!((texture.sample(1.0, 0.5, 0.01) - 15.0).abs() < 1e-4);
    }

    #[test]
    fn mip_chain_ends_at_the_mean() {
        let data: Vec<u8> = (0..64u8).map(|i| i * 3).collect();
        let texture = Texture::from_gray(&data, 8, 8, 1.0).unwrap();
        assert_eq!(texture.level_count(), 4);
        let mean = data.iter().map(|&v| f64::from(v)).sum::<f64>() / 64.0;
        assert!((texture.mean_gray() - mean).abs() < 1e-3);
        assert!((texture.sample(0.3, 0.9, 100.0) - mean).abs() < 1e-3);
    }

    #[test]
    fn odd_sizes_build_a_full_chain() {
        let data: Vec<u8> = (0..15u8).map(|i| i * 17).collect();
        let texture = Texture::from_gray(&data, 5, 3, 2.5).unwrap();
        // 5×3 → 3×2 → 2×1 → 1×1.
        assert_eq!(texture.level_count(), 4);
        assert_eq!((texture.width_px(), texture.height_px()), (5, 3));
        assert!((texture.height_m() - 1.5).abs() < 1e-12);
        for footprint in [0.1, 0.5, 1.0, 2.0, 100.0] {
            let value = texture.sample(0.77, 1.9, footprint);
            assert!((0.0..=255.0).contains(&value));
        }
    }

    #[test]
    fn extreme_coordinates_and_footprints_are_finite() {
        let texture = Texture::from_gray(&[0, 255, 255, 0], 2, 2, 1.0).unwrap();
        for &(x, y) in &[(1e12, -1e12), (1e300, 5.0), (-0.0, 0.0)] {
            for &footprint in &[0.0, 1e-12, 1.0, 1e12, f64::INFINITY, f64::NAN] {
                let value = texture.sample(x, y, footprint);
                assert!(
                    (0.0..=255.0).contains(&value),
                    "{x} {y} {footprint}: {value}"
                );
            }
        }
    }
}
