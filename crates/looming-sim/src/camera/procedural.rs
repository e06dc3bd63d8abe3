//! Built-in procedural ground textures, deterministic from a seed.
//!
//! All kinds tile seamlessly (their lattices wrap at the tile edge) and
//! are generated once into a [`Texture`] of `size_px × size_px` texels:
//!
//! - [`TextureKind::Fine`]: multi-octave value noise, features from a
//!   quarter of the tile down to two texels, high contrast (mean 128, std
//!   ≈ 45 gray levels) — dense detail at every height, like asphalt or
//!   sand.
//! - [`TextureKind::Coarse`]: gravel — stones of about 1/48 of the tile,
//!   each its own shade, with dark gaps and faint grain; few, large
//!   features.
//! - [`TextureKind::LowContrast`]: the structure of `Fine`, squeezed into
//!   ±8 gray levels around 100 (darker than mid-gray; std ≈ 4): hard for
//!   any corner threshold — at FAST threshold 5 a frame has almost no
//!   corners.
//! - [`TextureKind::Checker`]: 32×32 squares of gray 40 and 215 per tile.
//!   Its X-junctions are not FAST corners: a hard case for the vision.
//! - [`TextureKind::Grass`]: thin blades (about 1/40 of the tile long, two
//!   texels wide, random directions) over dark noisy soil, lighter and
//!   darker in patches of 1/8 to 1/32 of the tile.
//! - [`TextureKind::Tiles`]: square tiles of 1/64 of the tile side with
//!   2-texel dark joints, every tile carrying *the same* speckled motif
//!   (value noise of the seed, identical from tile to tile): strongly
//!   repetitive ground, like paving, where a tracker can lock onto the
//!   neighbouring period.
//! - [`TextureKind::Sand`]: the gravel's pebbles and grain squeezed into
//!   about ±12 gray levels around 110 (std ≈ 5): low-contrast but
//!   natural-looking ground, with structure at several scales.
//!
//! Gray values are 0..=255.

use core::str::FromStr;

use looming_core::rng::SplitMix64;

use super::error::RenderError;
use super::texture::Texture;

/// Default resolution of a procedural texture, texels per side.
pub const DEFAULT_PROCEDURAL_SIZE_PX: usize = 2048;
/// Default tile width of a procedural texture, metres: 4 m over 2048 texels
/// gives ≈ 2 mm texels, about the pixel footprint of the default camera at
/// 0.5 m; the mip-map takes over above.
pub const DEFAULT_TEXTURE_WIDTH_M: f64 = 4.0;
/// Smallest procedural texture, texels per side.
pub const MIN_PROCEDURAL_SIZE_PX: usize = 16;

/// Coarsest octave of the fine noise: lattice cells per tile side.
const FINE_COARSEST_CELLS: usize = 8;
/// Amplitude ratio between successive octaves of the fine noise (1 would
/// be white, 0.5 the usual 1/f "pink" look; in between keeps contrast at
/// small scales).
const FINE_PERSISTENCE: f64 = 0.9;
/// Target standard deviation of the fine noise, gray levels.
const FINE_STD_GRAY: f64 = 45.0;
/// Gravel stones per tile side.
const GRAVEL_STONES_PER_SIDE: usize = 48;
/// Low-contrast texture: mean gray and maximum deviation, gray levels.
const LOW_CONTRAST_MEAN_GRAY: f64 = 100.0;
const LOW_CONTRAST_SPAN_GRAY: f64 = 8.0;
/// Checker squares per tile side and their two gray values.
const CHECKER_SQUARES_PER_SIDE: usize = 32;
const CHECKER_DARK_GRAY: f32 = 40.0;
const CHECKER_LIGHT_GRAY: f32 = 215.0;
/// Grass: blade length as a fraction of the tile side, blade width
/// (texels), and blades per texel of the tile (≈ 2.5 layers of cover).
const GRASS_BLADE_LENGTH_PER_TILE: f64 = 1.0 / 40.0;
const GRASS_BLADE_WIDTH_TEXELS: f64 = 2.0;
const GRASS_BLADES_PER_TEXEL: f64 = 1.0 / 60.0;
/// Repetitive tiles per tile side, joint width (texels) and joint gray.
const TILES_PER_SIDE: usize = 64;
const TILE_JOINT_TEXELS: usize = 2;
const TILE_JOINT_GRAY: f64 = 55.0;
/// Repetitive tiles: mean gray and standard deviation of the motif.
const TILE_MEAN_GRAY: f64 = 150.0;
const TILE_STD_GRAY: f64 = 35.0;
/// Sand: mean gray, standard deviation and largest deviation (gray levels).
const SAND_MEAN_GRAY: f64 = 110.0;
const SAND_STD_GRAY: f64 = 5.0;
const SAND_SPAN_GRAY: f64 = 12.0;

/// The built-in procedural textures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TextureKind {
    /// Dense multi-octave value noise, high contrast.
    Fine,
    /// Gravel: large stones with dark gaps.
    Coarse,
    /// The fine noise within ±8 gray levels around 100.
    LowContrast,
    /// A checkerboard, 32 squares per tile side.
    Checker,
    /// Grass blades over dark soil.
    Grass,
    /// Identical square tiles with dark joints: repetitive ground.
    Tiles,
    /// Low-contrast pebbles and grain (±12 gray levels).
    Sand,
}

impl TextureKind {
    /// Every kind, in documentation order.
    pub const ALL: [Self; 7] = [
        Self::Fine,
        Self::Coarse,
        Self::LowContrast,
        Self::Checker,
        Self::Grass,
        Self::Tiles,
        Self::Sand,
    ];

    /// The name used on the command line (`fine`, `coarse`, `low-contrast`,
    /// `checker`, `grass`, `tiles`, `sand`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Fine => "fine",
            Self::Coarse => "coarse",
            Self::LowContrast => "low-contrast",
            Self::Checker => "checker",
            Self::Grass => "grass",
            Self::Tiles => "tiles",
            Self::Sand => "sand",
        }
    }
}

impl FromStr for TextureKind {
    type Err = ();

    /// Parses a kind from its [`TextureKind::name`].
    fn from_str(name: &str) -> Result<Self, ()> {
        Self::ALL
            .into_iter()
            .find(|kind| kind.name() == name)
            .ok_or(())
    }
}

impl Texture {
    /// A procedural texture of `size_px × size_px` texels covering
    /// `width_m` metres, the same for the same `seed`.
    ///
    /// # Examples
    ///
    /// ```
    /// use looming_sim::camera::{Texture, TextureKind};
    ///
    /// let a = Texture::procedural(TextureKind::Fine, 64, 1.0, 7)?;
    /// let b = Texture::procedural(TextureKind::Fine, 64, 1.0, 7)?;
    /// assert_eq!(a.sample(0.2, 0.3, 0.0), b.sample(0.2, 0.3, 0.0));
    /// # Ok::<(), looming_sim::camera::RenderError>(())
    /// ```
    pub fn procedural(
        kind: TextureKind,
        size_px: usize,
        width_m: f64,
        seed: u64,
    ) -> Result<Self, RenderError> {
        if !(MIN_PROCEDURAL_SIZE_PX..=1 << 14).contains(&size_px) {
            return Err(RenderError::InvalidOption {
                name: "procedural texture size (texels, 16..=16384)",
                value: size_px as f64,
            });
        }
        let values = match kind {
            TextureKind::Fine => to_gray(
                standardized(fine_noise(size_px, seed)),
                128.0,
                FINE_STD_GRAY,
            ),
            TextureKind::LowContrast => {
                let mut values = standardized(fine_noise(size_px, seed));
                for value in &mut values {
                    // ±2 std → ±8 gray levels (std 4), the 5 % tails clipped.
                    let squeezed = (f64::from(*value) / 2.0).clamp(-1.0, 1.0);
                    *value = (LOW_CONTRAST_MEAN_GRAY + LOW_CONTRAST_SPAN_GRAY * squeezed) as f32;
                }
                values
            }
            TextureKind::Coarse => gravel(size_px, seed),
            TextureKind::Checker => checker(size_px),
            TextureKind::Grass => grass(size_px, seed),
            TextureKind::Tiles => tiles(size_px, seed),
            TextureKind::Sand => {
                let mut values = standardized(gravel(size_px, seed));
                for value in &mut values {
                    let deviation =
                        (SAND_STD_GRAY * f64::from(*value)).clamp(-SAND_SPAN_GRAY, SAND_SPAN_GRAY);
                    *value = (SAND_MEAN_GRAY + deviation) as f32;
                }
                values
            }
        };
        Self::from_values(values, size_px, size_px, width_m)
    }
}

/// Uniform value in [−1, 1] at a lattice point, from a hash of its key.
fn lattice_value(seed: u64, octave: u64, ix: usize, iy: usize) -> f64 {
    let key = seed
        ^ octave.wrapping_mul(0xA24B_AED4_963E_E407)
        ^ (ix as u64).wrapping_mul(0x9FB2_1C65_1E98_DF25)
        ^ (iy as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
    2.0 * SplitMix64::new(key).next_f64() - 1.0
}

/// Quintic fade 6t⁵ − 15t⁴ + 10t³: smooth value noise without grid creases.
fn fade(t: f64) -> f64 {
    t * t * t * (t * (t * 6.0 - 15.0) + 10.0)
}

/// The fine texture's noise: octaves from `FINE_COARSEST_CELLS` cells per
/// tile down to two texels per cell.
fn fine_noise(size: usize, seed: u64) -> Vec<f32> {
    value_noise(size, seed, FINE_COARSEST_CELLS, size / 2, FINE_PERSISTENCE)
}

/// Tiling multi-octave value noise on a `size × size` grid (unnormalized):
/// octaves of `coarsest_cells`, twice, four times… as many lattice cells
/// per tile side, up to `finest_cells`, each `persistence` times weaker.
fn value_noise(
    size: usize,
    seed: u64,
    coarsest_cells: usize,
    finest_cells: usize,
    persistence: f64,
) -> Vec<f32> {
    let mut sum = vec![0.0f32; size * size];
    let mut cells = coarsest_cells.max(1);
    let mut amplitude = 1.0;
    let mut octave = 0u64;
    let mut lattice = Vec::new();
    let mut taps = Vec::with_capacity(size);
    while cells <= finest_cells.min(size) {
        lattice.clear();
        for iy in 0..cells {
            for ix in 0..cells {
                lattice.push(lattice_value(seed, octave, ix, iy));
            }
        }
        // Lattice cell and fade weight of each texel row/column (same for both axes).
        taps.clear();
        for i in 0..size {
            let position = (i as f64 + 0.5) * cells as f64 / size as f64;
            let cell = (position.floor() as usize) % cells;
            taps.push((cell, (cell + 1) % cells, fade(position - position.floor())));
        }
        for (j, &(r0, r1, wy)) in taps.iter().enumerate() {
            let row = &mut sum[j * size..(j + 1) * size];
            for (value, &(c0, c1, wx)) in row.iter_mut().zip(&taps) {
                let top = lattice[r0 * cells + c0]
                    + (lattice[r0 * cells + c1] - lattice[r0 * cells + c0]) * wx;
                let bottom = lattice[r1 * cells + c0]
                    + (lattice[r1 * cells + c1] - lattice[r1 * cells + c0]) * wx;
                *value += (amplitude * (top + (bottom - top) * wy)) as f32;
            }
        }
        cells *= 2;
        amplitude *= persistence;
        octave += 1;
    }
    sum
}

/// Rescales values to mean 0 and standard deviation 1 (a constant input stays 0).
fn standardized(mut values: Vec<f32>) -> Vec<f32> {
    let count = values.len().max(1) as f64;
    let mean = values.iter().map(|&v| f64::from(v)).sum::<f64>() / count;
    let variance = values
        .iter()
        .map(|&v| (f64::from(v) - mean).powi(2))
        .sum::<f64>()
        / count;
    let scale = if variance > 0.0 {
        1.0 / variance.sqrt()
    } else {
        0.0
    };
    for value in &mut values {
        *value = ((f64::from(*value) - mean) * scale) as f32;
    }
    values
}

/// Maps standardized values to `mean_gray + std_gray · z`, clamped to 0..=255.
fn to_gray(mut values: Vec<f32>, mean_gray: f64, std_gray: f64) -> Vec<f32> {
    for value in &mut values {
        *value = (mean_gray + std_gray * f64::from(*value)).clamp(0.0, 255.0) as f32;
    }
    values
}

/// Gravel: a jittered grid of stones (Worley cells), each its own shade,
/// darker towards its rim, dark gaps between stones, and a faint grain.
fn gravel(size: usize, seed: u64) -> Vec<f32> {
    let stones = GRAVEL_STONES_PER_SIDE.min(size / 4).max(1);
    // Feature point and shade of each stone.
    let mut rng = SplitMix64::new(seed ^ 0x5EED_6A7E_1000_0001);
    let features: Vec<(f64, f64, f64)> = (0..stones * stones)
        .map(|_| {
            (
                0.15 + 0.7 * rng.next_f64(),
                0.15 + 0.7 * rng.next_f64(),
                70.0 + 130.0 * rng.next_f64(),
            )
        })
        .collect();
    let grain = standardized(fine_noise(size, seed ^ 0x6AA1_0000));
    let cell_texels = size as f64 / stones as f64;
    let mut values = Vec::with_capacity(size * size);
    for j in 0..size {
        let y = (j as f64 + 0.5) / cell_texels;
        for i in 0..size {
            let x = (i as f64 + 0.5) / cell_texels;
            let (cx, cy) = (x.floor() as isize, y.floor() as isize);
            let (mut nearest, mut second, mut shade) = (f64::MAX, f64::MAX, 0.0);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (ix, iy) = (cx + dx, cy + dy);
                    let wrapped = |index: isize| index.rem_euclid(stones as isize) as usize;
                    let (fx, fy, stone_shade) = features[wrapped(iy) * stones + wrapped(ix)];
                    let distance =
                        ((ix as f64 + fx - x).powi(2) + (iy as f64 + fy - y).powi(2)).sqrt();
                    if distance < nearest {
                        second = nearest;
                        nearest = distance;
                        shade = stone_shade;
                    } else if distance < second {
                        second = distance;
                    }
                }
            }
            // Gap: where the two nearest stones are about equally near.
            let edge = ((second - nearest) / 0.12).clamp(0.0, 1.0);
            let rim = 1.0 - 0.35 * nearest.min(1.0);
            let gap_gray = 30.0;
            let stone = shade * rim;
            let value =
                gap_gray + (stone - gap_gray) * fade(edge) + 6.0 * f64::from(grain[j * size + i]);
            values.push(value.clamp(0.0, 255.0) as f32);
        }
    }
    values
}

/// Checkerboard of `CHECKER_SQUARES_PER_SIDE` squares per side.
fn checker(size: usize) -> Vec<f32> {
    let squares = CHECKER_SQUARES_PER_SIDE.min(size / 2).max(1);
    (0..size * size)
        .map(|index| {
            let (i, j) = (index % size, index / size);
            let (si, sj) = (i * squares / size, j * squares / size);
            if (si + sj) % 2 == 0 {
                CHECKER_DARK_GRAY
            } else {
                CHECKER_LIGHT_GRAY
            }
        })
        .collect()
}

/// Repetitive tiles: `TILES_PER_SIDE` square tiles per side, each the
/// same motif (value noise of `seed` on one tile, so it repeats exactly)
/// framed by dark joints at its top and left edges.
fn tiles(size: usize, seed: u64) -> Vec<f32> {
    let tiles = TILES_PER_SIDE.min(size / 4).max(1);
    let period = (size / tiles).max(1);
    let motif = to_gray(
        standardized(value_noise(period, seed ^ 0x711E, 2, period / 2, 0.8)),
        TILE_MEAN_GRAY,
        TILE_STD_GRAY,
    );
    let joint = TILE_JOINT_TEXELS.min(period / 4);
    (0..size * size)
        .map(|index| {
            let (i, j) = ((index % size) % period, (index / size) % period);
            if i < joint || j < joint {
                TILE_JOINT_GRAY as f32
            } else {
                motif[j * period + i]
            }
        })
        .collect()
}

/// Grass: random blades (thick segments, anti-aliased) drawn one over the
/// other on dark noisy soil, wrapping at the tile edge.
fn grass(size: usize, seed: u64) -> Vec<f32> {
    let soil = standardized(fine_noise(size, seed ^ 0x5011));
    let mut values = to_gray(soil, 60.0, 12.0);
    let patches = standardized(value_noise(size, seed ^ 0x09A7_C4E5, 8, 32, 0.7));
    let mut rng = SplitMix64::new(seed ^ 0x06A5_5000_0000_0001);
    let length = (GRASS_BLADE_LENGTH_PER_TILE * size as f64).max(3.0);
    let half_width = GRASS_BLADE_WIDTH_TEXELS / 2.0;
    let blades = ((size * size) as f64 * GRASS_BLADES_PER_TEXEL) as usize;
    let wrap = |index: isize| index.rem_euclid(size as isize) as usize;
    for _ in 0..blades {
        let (x0, y0) = (rng.next_f64() * size as f64, rng.next_f64() * size as f64);
        let angle = core::f64::consts::TAU * rng.next_f64();
        let blade_length = length * (0.6 + 0.8 * rng.next_f64());
        let (dx, dy) = (blade_length * angle.cos(), blade_length * angle.sin());
        let patch = f64::from(patches[wrap(y0 as isize) * size + wrap(x0 as isize)]);
        let shade =
            (150.0 + 35.0 * patch + 35.0 * (2.0 * rng.next_f64() - 1.0)).clamp(20.0, 250.0) as f32;
        let length_sq = dx * dx + dy * dy;
        // Every texel within half a width (plus one for anti-aliasing) of the segment.
        let reach = half_width + 1.0;
        let (x_min, x_max) = (
            (x0.min(x0 + dx) - reach).floor() as isize,
            (x0.max(x0 + dx) + reach).ceil() as isize,
        );
        let (y_min, y_max) = (
            (y0.min(y0 + dy) - reach).floor() as isize,
            (y0.max(y0 + dy) + reach).ceil() as isize,
        );
        let x_major = dx.abs() >= dy.abs();
        let (major_min, major_max) = if x_major {
            (x_min, x_max)
        } else {
            (y_min, y_max)
        };
        for major in major_min..=major_max {
            // Centre of the segment's cross-section at this major coordinate.
            let along = if x_major {
                ((major as f64 + 0.5 - x0) / dx).clamp(0.0, 1.0)
            } else {
                ((major as f64 + 0.5 - y0) / dy).clamp(0.0, 1.0)
            };
            let centre_minor = if x_major {
                y0 + along * dy
            } else {
                x0 + along * dx
            };
            let span =
                reach / if x_major { dx.abs() } else { dy.abs() }.max(1e-9) * blade_length + 1.0;
            let span = span.min(reach * 2.0 + 2.0);
            for minor in
                (centre_minor - span).floor() as isize..=(centre_minor + span).ceil() as isize
            {
                let (px, py) = if x_major {
                    (major, minor)
                } else {
                    (minor, major)
                };
                let (cx, cy) = (px as f64 + 0.5 - x0, py as f64 + 0.5 - y0);
                let t = ((cx * dx + cy * dy) / length_sq).clamp(0.0, 1.0);
                let distance = ((cx - t * dx).powi(2) + (cy - t * dy).powi(2)).sqrt();
                let coverage = (half_width + 0.5 - distance).clamp(0.0, 1.0) as f32;
                if coverage > 0.0 {
                    let value = &mut values[wrap(py) * size + wrap(px)];
                    *value += (shade - *value) * coverage;
                }
            }
        }
    }
    values
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn stats(texture: &Texture) -> (f64, f64) {
        let n = 4000;
        let mut rng = SplitMix64::new(3);
        let samples: Vec<f64> = (0..n)
            .map(|_| {
                texture.sample(
                    rng.next_f64() * texture.width_m(),
                    rng.next_f64() * texture.height_m(),
                    0.0,
                )
            })
            .collect();
        let mean = samples.iter().sum::<f64>() / n as f64;
        let std = (samples.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64).sqrt();
        (mean, std)
    }

    #[test]
    fn names_round_trip() {
        for kind in TextureKind::ALL {
            assert_eq!(kind.name().parse::<TextureKind>(), Ok(kind));
        }
        assert!("marble".parse::<TextureKind>().is_err());
    }

    #[test]
    fn kinds_have_their_documented_contrast() {
        let fine = Texture::procedural(TextureKind::Fine, 256, 1.0, 1).unwrap();
        let (mean, std) = stats(&fine);
        assert!(
            (mean - 128.0).abs() < 5.0 && (std - 45.0).abs() < 5.0,
            "fine {mean} {std}"
        );
        let low = Texture::procedural(TextureKind::LowContrast, 256, 1.0, 1).unwrap();
        let (mean, std) = stats(&low);
        assert!(
            (mean - 100.0).abs() < 1.0 && std < 5.0 && std > 2.0,
            "low {mean} {std}"
        );
        for kind in [
            TextureKind::Coarse,
            TextureKind::Checker,
            TextureKind::Grass,
            TextureKind::Tiles,
        ] {
            let (_, std) = stats(&Texture::procedural(kind, 256, 1.0, 1).unwrap());
            assert!(std > 30.0, "{kind:?} {std}");
        }
        let sand = Texture::procedural(TextureKind::Sand, 256, 1.0, 1).unwrap();
        let (mean, std) = stats(&sand);
        assert!(
            (mean - 110.0).abs() < 2.0 && std > 3.0 && std < 7.0,
            "sand {mean} {std}"
        );
    }

    /// Every tile of the repetitive texture is the same: shifting by one
    /// tile period (in texels) gives the same value.
    #[test]
    fn tiles_repeat_with_their_period() {
        let size = 256;
        let texture = Texture::procedural(TextureKind::Tiles, size, 1.0, 5).unwrap();
        let period_m = 1.0 / (size / 4).min(TILES_PER_SIDE) as f64;
        let mut rng = SplitMix64::new(9);
        let mut varies = false;
        for _ in 0..200 {
            let (x, y) = (rng.next_f64(), rng.next_f64());
            let here = texture.sample(x, y, 0.0);
            assert!((here - texture.sample(x + 3.0 * period_m, y - period_m, 0.0)).abs() < 1e-3);
            varies |= (here - texture.sample(x + 0.37 * period_m, y, 0.0)).abs() > 5.0;
        }
        assert!(varies);
    }

    #[test]
    fn seeds_change_the_noise_and_sizes_are_checked() {
        let a = Texture::procedural(TextureKind::Fine, 64, 1.0, 1).unwrap();
        let b = Texture::procedural(TextureKind::Fine, 64, 1.0, 2).unwrap();
        assert_ne!(a.sample(0.5, 0.5, 0.0), b.sample(0.5, 0.5, 0.0));
        assert!(Texture::procedural(TextureKind::Fine, 8, 1.0, 1).is_err());
    }
}
