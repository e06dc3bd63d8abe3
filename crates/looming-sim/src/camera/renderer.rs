//! Renders what the downward camera sees of a textured ground plane.
//!
//! The renderer owns all its scratch buffers, sized once in
//! [`Renderer::new`]; [`Renderer::render`] writes into a caller-provided
//! `&mut [u8]` of `width_px · height_px` bytes (row-major, stride =
//! width) and allocates nothing, so a closed-loop simulator can call it
//! every frame. Geometry: [`PinholeCamera`] at a [`CameraPose`];
//! anti-aliasing: the texture's mip-map level is chosen from the ground
//! footprint of one (sub)pixel, `Z / (f · supersampling)` metres level;
//! sensor effects: [`RenderOptions`].
//!
//! Two paths draw the same model. A level camera (all attitude angles
//! exactly zero) sees the ground through a scale and a shift, separable in
//! u and v: the ground coordinate of every column and row is computed once
//! per frame. A tilted camera intersects the ray of every (sub)pixel with
//! the ground plane (the plane's homography, exact to rounding): ray
//! `w = R · ((u − cx) / f, (v − cy) / f, 1)` in world axes (z down), ground
//! point `(x, y) + Z · (w_x, w_y) / w_z`. Its mip level is chosen once per
//! frame from the footprint along the optical axis, `Z / (f · s · cos^1.5 t)`
//! for a tilt `t` (the square root of the ground area a pixel covers there,
//! `Z² / (f² w_z³)` with `|r| = 1`); at the few degrees of a hovering
//! vehicle the footprint varies by a few per cent across the image, a small
//! fraction of a mip level. Rays at or above the horizon (`w_z ≤ 0`) see
//! the texture's mean gray.

use looming_core::rng::SplitMix64;

use super::error::RenderError;
use super::options::RenderOptions;
use super::patch::MovingPatch;
use super::pinhole::PinholeCamera;
use super::pose::CameraPose;
use super::texture::{MipLevel, Tap, Texture};
use crate::attitude::Matrix3;

/// Blur kernels are cut at this many standard deviations.
const BLUR_RADIUS_SIGMAS: f64 = 3.0;

/// A camera with its sensor options and reusable buffers.
///
/// # Examples
///
/// ```
/// use looming_sim::camera::{CameraPose, PinholeCamera, RenderOptions, Renderer, Texture, TextureKind};
///
/// let texture = Texture::procedural(TextureKind::Fine, 256, 2.0, 1)?;
/// let mut renderer = Renderer::new(PinholeCamera::default(), RenderOptions::default())?;
/// let mut frame = vec![0u8; renderer.camera().pixel_count()];
/// for (frame_index, height_m) in [2.0, 1.9, 1.8].into_iter().enumerate() {
///     let t_s = frame_index as f64 / 30.0;
///     renderer.render(&texture, CameraPose::at_height(height_m), t_s, frame_index as u64, &mut frame)?;
/// }
/// # Ok::<(), looming_sim::camera::RenderError>(())
/// ```
#[derive(Debug, Clone)]
pub struct Renderer {
    camera: PinholeCamera,
    options: RenderOptions,
    /// Per-subpixel column and row taps, for the two blended mip levels.
    column_taps: [Vec<Tap>; 2],
    row_taps: [Vec<Tap>; 2],
    /// Linear image before rounding, and a second buffer for the blur.
    image: Vec<f32>,
    /// Sum over the subpixel rows of one image row.
    row_sum: Vec<f32>,
    /// Tilted views: `(u − cx) / f` of every subpixel column.
    column_rays: Vec<f64>,
    blur_scratch: Vec<f32>,
    /// Normalized Gaussian kernel, taps −radius..=radius (empty: no blur).
    blur_kernel: Vec<f32>,
}

impl Renderer {
    /// A renderer for `camera` with `options`, both checked.
    pub fn new(camera: PinholeCamera, options: RenderOptions) -> Result<Self, RenderError> {
        camera.validate()?;
        options.validate()?;
        let columns = camera.width_px * options.supersampling;
        let rows = camera.height_px * options.supersampling;
        let pixels = camera.pixel_count();
        let blur_kernel = gaussian_kernel(options.blur_sigma_px);
        let blur_scratch = if blur_kernel.is_empty() {
            Vec::new()
        } else {
            vec![0.0; pixels]
        };
        Ok(Self {
            camera,
            options,
            column_taps: [vec![Tap::default(); columns], vec![Tap::default(); columns]],
            row_taps: [vec![Tap::default(); rows], vec![Tap::default(); rows]],
            image: vec![0.0; pixels],
            row_sum: vec![0.0; camera.width_px],
            column_rays: (0..columns)
                .map(|index| {
                    let (cx, _) = camera.principal_point_px();
                    (subpixel_position(index, options.supersampling) - cx)
                        / camera.focal_length_px()
                })
                .collect(),
            blur_scratch,
            blur_kernel,
        })
    }

    /// The camera this renderer draws for.
    pub fn camera(&self) -> &PinholeCamera {
        &self.camera
    }

    /// The sensor options.
    pub fn options(&self) -> &RenderOptions {
        &self.options
    }

    /// Renders the view from `pose` at time `t_s` (seconds; drives the
    /// brightness change) into `out` (`width_px · height_px` bytes,
    /// row-major). `frame_index` seeds this frame's noise, with
    /// [`RenderOptions::seed`]: the same arguments give the same image.
    pub fn render(
        &mut self,
        texture: &Texture,
        pose: CameraPose,
        t_s: f64,
        frame_index: u64,
        out: &mut [u8],
    ) -> Result<(), RenderError> {
        self.render_with_patch(texture, pose, None, t_s, frame_index, out)
    }

    /// [`Renderer::render`] with a moving object in view: the pixels that
    /// `patch` covers at `t_s` show it instead of the ground (see
    /// [`MovingPatch`]), before blur, brightness and noise.
    ///
    /// # Examples
    ///
    /// ```
    /// use looming_sim::camera::{CameraPose, MovingPatch, PinholeCamera, RenderOptions, Renderer, Texture, TextureKind};
    ///
    /// let texture = Texture::procedural(TextureKind::Fine, 256, 2.0, 1)?;
    /// let mut renderer = Renderer::new(PinholeCamera::default(), RenderOptions::default())?;
    /// // A band a third of the image wide, drifting right at 30 px/s.
    /// let patch = MovingPatch {
    ///     origin_px: [60.0, 0.0],
    ///     size_px: [107.0, 240.0],
    ///     velocity_px_per_s: [30.0, 0.0],
    ///     texture_origin_m: [0.7, 0.3],
    ///     footprint_m: 0.004,
    /// };
    /// let mut frame = vec![0u8; renderer.camera().pixel_count()];
    /// renderer.render_with_patch(&texture, CameraPose::at_height(2.0), Some(&patch), 0.1, 3, &mut frame)?;
    /// # Ok::<(), looming_sim::camera::RenderError>(())
    /// ```
    pub fn render_with_patch(
        &mut self,
        texture: &Texture,
        pose: CameraPose,
        patch: Option<&MovingPatch>,
        t_s: f64,
        frame_index: u64,
        out: &mut [u8],
    ) -> Result<(), RenderError> {
        if let Some(patch) = patch {
            patch.validate()?;
        }
        if out.len() != self.camera.pixel_count() {
            return Err(RenderError::BufferSize {
                expected: self.camera.pixel_count(),
                actual: out.len(),
            });
        }
        if !pose.is_valid() {
            return Err(RenderError::InvalidPose {
                x_m: pose.x_m,
                y_m: pose.y_m,
                height_m: pose.height_m,
                roll_rad: pose.attitude.roll_rad,
                pitch_rad: pose.attitude.pitch_rad,
                yaw_rad: pose.attitude.yaw_rad,
            });
        }
        if !t_s.is_finite() {
            return Err(RenderError::InvalidTime { t_s });
        }
        if pose.attitude.is_level() {
            self.sample_texture(texture, &pose);
        } else {
            self.sample_texture_tilted(texture, &pose);
        }
        if let Some(patch) = patch {
            patch.draw(texture, t_s, self.camera.width_px, &mut self.image);
        }
        if !self.blur_kernel.is_empty() {
            self.blur();
        }
        self.expose(t_s, frame_index, out);
        Ok(())
    }

    /// Integrates the texture over each pixel of a tilted camera into
    /// `self.image`: ray–plane intersection per subpixel.
    fn sample_texture_tilted(&mut self, texture: &Texture, pose: &CameraPose) {
        let samples = self.options.supersampling;
        let rotation = pose.camera_to_world();
        // World z of the optical axis, cos(tilt); ≤ 0 looks at the sky.
        let axis_down = rotation[2][2];
        let footprint_m = if axis_down > 0.0 {
            self.camera.pixel_footprint_m(pose.height_m)
                / (samples as f64 * axis_down * axis_down.sqrt())
        } else {
            f64::INFINITY
        };
        let blend = texture.level_blend(footprint_m);
        let levels = [texture.level(blend.fine), texture.level(blend.coarse)];
        let geometry = TiltedView {
            rotation,
            x_m: pose.x_m,
            y_m: pose.y_m,
            height_m: pose.height_m,
            focal_px: self.camera.focal_length_px(),
            principal_point_px: self.camera.principal_point_px(),
            samples,
            horizon_gray: texture.mean_gray() as f32,
        };
        let coarse = (blend.coarse_weight > 0.0).then(|| (levels[1], blend.coarse_weight));
        geometry.sample(
            levels[0],
            coarse,
            &self.column_rays,
            &mut self.row_sum,
            &mut self.image,
        );
    }

    /// Integrates the texture over each pixel of a level camera into
    /// `self.image`: separable column and row taps.
    fn sample_texture(&mut self, texture: &Texture, pose: &CameraPose) {
        let samples = self.options.supersampling;
        let footprint_m = self.camera.pixel_footprint_m(pose.height_m) / samples as f64;
        let blend = texture.level_blend(footprint_m);
        let levels = [texture.level(blend.fine), texture.level(blend.coarse)];
        let level_count = if blend.coarse_weight > 0.0 { 2 } else { 1 };
        let f = self.camera.focal_length_px();
        let (cx, cy) = self.camera.principal_point_px();
        let subpixel = |index: usize| subpixel_position(index, samples);
        for (level, (columns, rows)) in levels
            .iter()
            .zip(self.column_taps.iter_mut().zip(self.row_taps.iter_mut()))
            .take(level_count)
        {
            for (index, tap) in columns.iter_mut().enumerate() {
                let x_m = pose.x_m + pose.height_m * (subpixel(index) - cx) / f;
                *tap = MipLevel::tap(x_m, level.texel_w_m, level.width);
            }
            for (index, tap) in rows.iter_mut().enumerate() {
                let y_m = pose.y_m + pose.height_m * (subpixel(index) - cy) / f;
                *tap = MipLevel::tap(y_m, level.texel_h_m, level.height);
            }
        }
        let width = self.camera.width_px;
        let lookups = levels.iter().zip(&self.column_taps).zip(&self.row_taps);
        for (pass, ((level, columns), rows)) in lookups.enumerate().take(level_count) {
            let mix = (pass > 0).then_some(blend.coarse_weight);
            sample_level(
                level,
                columns,
                rows,
                samples,
                width,
                &mut self.row_sum,
                &mut self.image,
                mix,
            );
        }
    }

    /// Separable Gaussian blur of `self.image`, edges replicated.
    fn blur(&mut self) {
        let (width, height) = (self.camera.width_px, self.camera.height_px);
        let radius = self.blur_kernel.len() / 2;
        let kernel = &self.blur_kernel;
        let clamp = |index: isize, count: usize| index.clamp(0, count as isize - 1) as usize;
        // Horizontal pass: image → scratch; the clamp only near the edges.
        for (row_in, row_out) in self
            .image
            .chunks_exact(width)
            .zip(self.blur_scratch.chunks_exact_mut(width))
        {
            for (u, out) in row_out.iter_mut().enumerate() {
                *out = if u >= radius && u + radius < width {
                    let window = &row_in[u - radius..=u + radius];
                    window
                        .iter()
                        .zip(kernel)
                        .map(|(value, weight)| value * weight)
                        .sum()
                } else {
                    kernel
                        .iter()
                        .enumerate()
                        .map(|(k, weight)| {
                            weight * row_in[clamp((u + k) as isize - radius as isize, width)]
                        })
                        .sum()
                };
            }
        }
        // Vertical pass: scratch → image, a weighted sum of whole rows.
        for (v, row_out) in self.image.chunks_exact_mut(width).enumerate() {
            row_out.fill(0.0);
            for (k, &weight) in kernel.iter().enumerate() {
                let source = clamp((v + k) as isize - radius as isize, height);
                let row_in = &self.blur_scratch[source * width..(source + 1) * width];
                for (out, value) in row_out.iter_mut().zip(row_in) {
                    *out += weight * value;
                }
            }
        }
    }

    /// Brightness change, noise, rounding into `out`.
    fn expose(&self, t_s: f64, frame_index: u64, out: &mut [u8]) {
        let (gain, offset) = self.options.brightness.at(t_s);
        let noise_std = self.options.noise_std_gray;
        let mut rng = SplitMix64::new(frame_seed(self.options.seed, frame_index));
        // The polar method gives two independent normals per draw: use both.
        let mut pending: Option<f64> = None;
        for (pixel, &value) in out.iter_mut().zip(&self.image) {
            let mut gray = f64::from(value) * gain + offset;
            if noise_std > 0.0 {
                let normal = match pending.take() {
                    Some(normal) => normal,
                    None => {
                        let (first, second) = gaussian_pair(&mut rng);
                        pending = Some(second);
                        first
                    }
                };
                gray += noise_std * normal;
            }
            // Round half up (the value is ≥ 0 after the clamp; `as` truncates,
            // and maps NaN to 0). Cheaper than `round`, a libm call on
            // baseline x86-64.
            *pixel = (gray.clamp(0.0, 255.0) + 0.5) as u8;
        }
    }
}

/// Two independent standard normal samples: Marsaglia's polar form of the
/// Box–Muller transform (no trigonometry), both uniforms from one 64-bit
/// draw (32 bits each).
fn gaussian_pair(rng: &mut SplitMix64) -> (f64, f64) {
    const TO_UNIT: f64 = 2.0 / 4_294_967_296.0;
    loop {
        let bits = rng.next_u64();
        // Uniform in (−1, 1), never exactly 0 or ±1.
        let u = ((bits >> 32) as f64 + 0.5) * TO_UNIT - 1.0;
        let v = ((bits & 0xFFFF_FFFF) as f64 + 0.5) * TO_UNIT - 1.0;
        let radius_sq = u * u + v * v;
        if radius_sq < 1.0 && radius_sq > 0.0 {
            let factor = (-2.0 * radius_sq.ln() / radius_sq).sqrt();
            return (u * factor, v * factor);
        }
    }
}

/// Integrates one mip level over every pixel into `image`, or blends it in
/// with weight `mix` (the coarser level of a trilinear pair).
#[allow(clippy::too_many_arguments)]
fn sample_level(
    level: &MipLevel,
    columns: &[Tap],
    rows: &[Tap],
    samples: usize,
    width: usize,
    row_sum: &mut [f32],
    image: &mut [f32],
    mix: Option<f32>,
) {
    let normalization = 1.0 / (samples * samples) as f32;
    let texels = level.width;
    for (image_row, pixel_rows) in image
        .chunks_exact_mut(width)
        .zip(rows.chunks_exact(samples))
    {
        row_sum.fill(0.0);
        for row in pixel_rows {
            let top = &level.data[row.i0 * texels..(row.i0 + 1) * texels];
            let bottom = &level.data[row.i1 * texels..(row.i1 + 1) * texels];
            for (sum, pixel_columns) in row_sum.iter_mut().zip(columns.chunks_exact(samples)) {
                for column in pixel_columns {
                    let upper = top[column.i0] + (top[column.i1] - top[column.i0]) * column.weight;
                    let lower =
                        bottom[column.i0] + (bottom[column.i1] - bottom[column.i0]) * column.weight;
                    *sum += upper + (lower - upper) * row.weight;
                }
            }
        }
        store_row(image_row, row_sum, normalization, mix);
    }
}

/// Position of subpixel `index` along an axis, pixels: subpixel k of pixel
/// i sits at `i + (k + 0.5) / samples − 0.5`.
#[inline]
fn subpixel_position(index: usize, samples: usize) -> f64 {
    (index / samples) as f64 + ((index % samples) as f64 + 0.5) / samples as f64 - 0.5
}

/// Writes one row's subpixel sums, normalized, into `image_row`, or
/// blends them in with weight `mix`.
#[inline]
fn store_row(image_row: &mut [f32], row_sum: &[f32], normalization: f32, mix: Option<f32>) {
    match mix {
        None => {
            for (value, sum) in image_row.iter_mut().zip(row_sum) {
                *value = sum * normalization;
            }
        }
        Some(weight) => {
            for (value, sum) in image_row.iter_mut().zip(row_sum) {
                *value += (sum * normalization - *value) * weight;
            }
        }
    }
}

/// The ray geometry of a tilted camera for one frame.
struct TiltedView {
    /// Camera axes into world axes (z down).
    rotation: Matrix3,
    x_m: f64,
    y_m: f64,
    height_m: f64,
    focal_px: f64,
    principal_point_px: (f64, f64),
    samples: usize,
    /// Gray value of rays that miss the ground.
    horizon_gray: f32,
}

impl TiltedView {
    /// Integrates the texture over every pixel into `image`: the `fine`
    /// mip level, blended per sample with weight `w` towards the `coarse`
    /// one when given as `(coarse, w)`; the ray geometry once per sample.
    fn sample<'a>(
        &self,
        fine: &'a MipLevel,
        coarse: Option<(&'a MipLevel, f32)>,
        column_rays: &[f64],
        row_sum: &mut [f32],
        image: &mut [f32],
    ) {
        let samples = self.samples;
        let width = row_sum.len();
        let normalization = 1.0 / (samples * samples) as f32;
        let (_, cy) = self.principal_point_px;
        let inverse_focal = 1.0 / self.focal_px;
        // A level with its texels per metre, and its value at a ground point.
        let per_metre = |level: &'a MipLevel| (level, 1.0 / level.texel_w_m, 1.0 / level.texel_h_m);
        let fine = per_metre(fine);
        let coarse = coarse.map(|(level, weight)| (per_metre(level), weight));
        let column = |axis: usize| {
            [
                self.rotation[0][axis],
                self.rotation[1][axis],
                self.rotation[2][axis],
            ]
        };
        let (along_u, along_v, optical_axis) = (column(0), column(1), column(2));
        for (row_index, image_row) in image.chunks_exact_mut(width).enumerate() {
            row_sum.fill(0.0);
            for sub_row in 0..samples {
                let b = (subpixel_position(row_index * samples + sub_row, samples) - cy)
                    * inverse_focal;
                // World ray of u = cx on this subpixel row; u adds `along_u`.
                let base = [0, 1, 2].map(|axis| optical_axis[axis] + b * along_v[axis]);
                for (sum, pixel_rays) in row_sum.iter_mut().zip(column_rays.chunks_exact(samples)) {
                    for &a in pixel_rays {
                        let down = base[2] + a * along_u[2];
                        if down <= 0.0 {
                            *sum += self.horizon_gray;
                            continue;
                        }
                        let scale = self.height_m / down;
                        let x_m = self.x_m + scale * (base[0] + a * along_u[0]);
                        let y_m = self.y_m + scale * (base[1] + a * along_u[1]);
                        let value = lookup(fine, x_m, y_m);
                        *sum += match coarse {
                            None => value,
                            Some((level, weight)) => {
                                value + (lookup(level, x_m, y_m) - value) * weight
                            }
                        };
                    }
                }
            }
            store_row(image_row, row_sum, normalization, None);
        }
    }
}

/// Bilinear value of `level` at the ground point `(x_m, y_m)`, with the
/// level's texels per metre `per_w`, `per_h` (the tilted path's inner step).
#[inline(always)]
fn lookup((level, per_w, per_h): (&MipLevel, f64, f64), x_m: f64, y_m: f64) -> f32 {
    let column = MipLevel::tap_texels(x_m * per_w - 0.5, level.width);
    let row = MipLevel::tap_texels(y_m * per_h - 0.5, level.height);
    level.bilinear(column, row)
}

/// Seed of one frame's noise: the options' seed mixed with the frame index.
fn frame_seed(seed: u64, frame_index: u64) -> u64 {
    let mut mixer = SplitMix64::new(seed ^ frame_index.wrapping_mul(0xD1B5_4A32_D192_ED03));
    mixer.next_u64()
}

/// Normalized Gaussian taps for `sigma_px`, empty when there is no blur.
fn gaussian_kernel(sigma_px: f64) -> Vec<f32> {
    if sigma_px <= 0.0 {
        return Vec::new();
    }
    let radius = (BLUR_RADIUS_SIGMAS * sigma_px).ceil().max(1.0) as isize;
    let weights: Vec<f64> = (-radius..=radius)
        .map(|offset| (-(offset as f64).powi(2) / (2.0 * sigma_px * sigma_px)).exp())
        .collect();
    let total: f64 = weights.iter().sum();
    weights
        .iter()
        .map(|weight| (weight / total) as f32)
        .collect()
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::super::options::BrightnessChange;
    use super::super::procedural::TextureKind;
    use super::*;
    use crate::attitude::Attitude;

    fn stats(frame: &[u8]) -> (f64, f64) {
        let n = frame.len() as f64;
        let mean = frame.iter().map(|&v| f64::from(v)).sum::<f64>() / n;
        let variance = frame
            .iter()
            .map(|&v| (f64::from(v) - mean).powi(2))
            .sum::<f64>()
            / n;
        (mean, variance.sqrt())
    }

    fn uniform(gray: u8) -> Texture {
        Texture::from_gray(&[gray; 16], 4, 4, 1.0).unwrap()
    }

    /// Dark ground with two bright Gaussian spots at known ground points.
    fn spots(centres_m: &[(f64, f64)], tile_m: f64, size: usize, sigma_m: f64) -> Texture {
        let texel_m = tile_m / size as f64;
        let mut data = vec![0u8; size * size];
        for (index, value) in data.iter_mut().enumerate() {
            let x = ((index % size) as f64 + 0.5) * texel_m;
            let y = ((index / size) as f64 + 0.5) * texel_m;
            let brightness: f64 = centres_m
                .iter()
                .map(|(cx, cy)| {
                    250.0
                        * (-((x - cx).powi(2) + (y - cy).powi(2)) / (2.0 * sigma_m * sigma_m)).exp()
                })
                .sum();
            *value = brightness.round().min(255.0) as u8;
        }
        Texture::from_gray(&data, size, size, tile_m).unwrap()
    }

    /// Intensity centroid within `radius` pixels of `(u0, v0)`.
    fn centroid(frame: &[u8], width: usize, (u0, v0): (f64, f64), radius: f64) -> (f64, f64) {
        let (mut sum, mut su, mut sv) = (0.0, 0.0, 0.0);
        for (index, &value) in frame.iter().enumerate() {
            let (u, v) = ((index % width) as f64, (index / width) as f64);
            if (u - u0).powi(2) + (v - v0).powi(2) <= radius * radius {
                sum += f64::from(value);
                su += f64::from(value) * u;
                sv += f64::from(value) * v;
            }
        }
        (su / sum, sv / sum)
    }

    #[test]
    fn rendered_distances_scale_as_the_height_ratio() {
        let camera = PinholeCamera::default();
        let centres = [(1.85, 2.0), (2.17, 2.08)];
        let texture = spots(&centres, 4.0, 1024, 0.015);
        let mut renderer = Renderer::new(camera, RenderOptions::default()).unwrap();
        let mut frame = vec![0u8; camera.pixel_count()];
        let mut distance_at = |height_m: f64| {
            let pose = CameraPose {
                x_m: 2.0,
                y_m: 2.0,
                ..CameraPose::at_height(height_m)
            };
            renderer.render(&texture, pose, 0.0, 0, &mut frame).unwrap();
            let found: Vec<(f64, f64)> = centres
                .iter()
                .map(|&(x, y)| {
                    let predicted = camera.ground_to_pixel(&pose, x, y).unwrap();
                    let measured = centroid(&frame, camera.width_px, predicted, 20.0);
                    // The spot is where the pinhole model puts it.
                    assert!(
                        (measured.0 - predicted.0).abs() < 0.05,
                        "{measured:?} vs {predicted:?}"
                    );
                    assert!(
                        (measured.1 - predicted.1).abs() < 0.05,
                        "{measured:?} vs {predicted:?}"
                    );
                    measured
                })
                .collect();
            ((found[0].0 - found[1].0).powi(2) + (found[0].1 - found[1].1).powi(2)).sqrt()
        };
        let (z_prev, z_curr) = (1.0, 0.8);
        let ratio = distance_at(z_curr) / distance_at(z_prev);
        assert!(
            (ratio / (z_prev / z_curr) - 1.0).abs() < 5e-4,
            "ratio {ratio}"
        );
    }

    /// Least-squares solution of the normal equations `a x = b` (3×3).
    fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
        let det = |m: [[f64; 3]; 3]| {
            m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
                - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
                + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
        };
        let d = det(a);
        let mut x = [0.0; 3];
        for (column, value) in x.iter_mut().enumerate() {
            let mut m = a;
            for row in 0..3 {
                m[row][column] = b[row];
            }
            *value = det(m) / d;
        }
        x
    }

    /// The rendered image against the analytic texture at the pinhole
    /// model's ground points: a least-squares fit of the residual
    /// `rendered − truth` by `gain·(truth − 128)`, `scale_error·(∇I·(p − c))`
    /// and an offset, over the whole frame, leaves no scale error (a
    /// relative 1e-5 would be a divergence error of 3e-4 1/s at 30 fps).
    /// Checked with magnified texels, across mip levels, supersampled,
    /// level and tilted.
    #[test]
    fn rendered_scale_matches_the_pinhole_model() {
        let (size, tile_m, periods) = (2048usize, 1.0, 64.0);
        let wave = |x_m: f64, y_m: f64| {
            let k = core::f64::consts::TAU * periods / tile_m;
            128.0 + 50.0 * (k * x_m).sin() + 50.0 * (k * y_m + 0.3).cos()
        };
        let texel_m = tile_m / size as f64;
        let data: Vec<f32> = (0..size * size)
            .map(|index| {
                let (i, j) = ((index % size) as f64, (index / size) as f64);
                wave((i + 0.5) * texel_m, (j + 0.5) * texel_m) as f32
            })
            .collect();
        let texture = Texture::from_values(data, size, size, tile_m).unwrap();
        let camera = PinholeCamera::default();
        let tilt = Attitude {
            roll_rad: 4f64.to_radians(),
            pitch_rad: -5f64.to_radians(),
            yaw_rad: 0.3,
        };
        for (height_m, supersampling, attitude) in [
            (0.1, 1, Attitude::LEVEL),
            (0.1, 2, Attitude::LEVEL),
            (0.6, 1, Attitude::LEVEL),
            (1.5, 1, Attitude::LEVEL),
            (1.5, 3, Attitude::LEVEL),
            (0.1, 1, tilt),
            (0.6, 2, tilt),
        ] {
            let options = RenderOptions {
                supersampling,
                ..RenderOptions::default()
            };
            let mut renderer = Renderer::new(camera, options).unwrap();
            let mut frame = vec![0u8; camera.pixel_count()];
            let pose = CameraPose {
                x_m: 0.37,
                y_m: 0.61,
                height_m,
                attitude,
            };
            renderer.render(&texture, pose, 0.0, 0, &mut frame).unwrap();
            let (cx, cy) = camera.principal_point_px();
            let (mut normal, mut rhs) = ([[0.0; 3]; 3], [0.0; 3]);
            for (index, &value) in frame.iter().enumerate() {
                let (u, v) = (
                    (index % camera.width_px) as f64,
                    (index / camera.width_px) as f64,
                );
                let truth = |du: f64, dv: f64| {
                    let (x_m, y_m) = camera.pixel_to_ground(&pose, u + du, v + dv).unwrap();
                    wave(x_m, y_m)
                };
                let (gradient_u, gradient_v) = (
                    (truth(0.5, 0.0) - truth(-0.5, 0.0)),
                    (truth(0.0, 0.5) - truth(0.0, -0.5)),
                );
                let features = [
                    truth(0.0, 0.0) - 128.0,
                    gradient_u * (u - cx) + gradient_v * (v - cy),
                    1.0,
                ];
                let residual = f64::from(value) - truth(0.0, 0.0);
                for row in 0..3 {
                    for column in 0..3 {
                        normal[row][column] += features[row] * features[column];
                    }
                    rhs[row] += features[row] * residual;
                }
            }
            let [gain, scale_error, offset] = solve3(normal, rhs);
            assert!(
                scale_error.abs() < 1e-5,
                "Z {height_m} m, ss {supersampling}: scale error {scale_error:e}"
            );
            eprintln!(
                "Z {height_m} m, ss {supersampling}: scale error {scale_error:e}, gain {gain:.4}, offset {offset:.4}"
            );
            // The pre-filter only attenuates (near Nyquist at 1.5 m: 2.9 px per period).
            let max_attenuation = if height_m < 0.5 { 0.01 } else { 0.6 };
            assert!(
                offset.abs() < 0.1 && gain <= 0.01 && gain > -max_attenuation,
                "Z {height_m} m: gain {gain}, offset {offset}"
            );
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// The renderer's per-row fast path against the slow reference:
        /// `Texture::sample` at the pinhole model's ground point of every
        /// pixel, with the same pre-filter footprint.
        #[test]
        fn fast_path_matches_the_reference(
            height_m in 0.02f64..40.0,
            x_m in -50.0f64..50.0,
            y_m in -50.0f64..50.0,
        ) {
            let texture = Texture::procedural(TextureKind::Coarse, 128, 0.7, 2).unwrap();
            let camera = PinholeCamera::new(40, 30, 1.0).unwrap();
            let mut renderer = Renderer::new(camera, RenderOptions::default()).unwrap();
            let mut frame = vec![0u8; camera.pixel_count()];
            let pose = CameraPose { x_m, y_m, ..CameraPose::at_height(height_m) };
            renderer.render(&texture, pose, 0.0, 0, &mut frame).unwrap();
            let footprint_m = camera.pixel_footprint_m(height_m);
            for (index, &value) in frame.iter().enumerate() {
                let (u, v) = ((index % 40) as f64, (index / 40) as f64);
                let (gx, gy) = camera.pixel_to_ground(&pose, u, v).unwrap();
                let reference = texture.sample(gx, gy, footprint_m);
                proptest::prop_assert!((f64::from(value) - reference).abs() <= 0.51, "pixel ({u}, {v}): {value} vs {reference}");
            }
        }
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(24))]
        /// The tilted path against the same slow reference: every pixel is
        /// the texture at its ray's ground point, with the frame's footprint.
        #[test]
        fn tilted_path_matches_the_reference(
            height_m in 0.02f64..40.0,
            x_m in -50.0f64..50.0,
            y_m in -50.0f64..50.0,
            roll_rad in -0.5f64..0.5,
            pitch_rad in -0.5f64..0.5,
            yaw_rad in -3.2f64..3.2,
        ) {
            let texture = Texture::procedural(TextureKind::Coarse, 128, 0.7, 2).unwrap();
            let camera = PinholeCamera::new(40, 30, 1.0).unwrap();
            let mut renderer = Renderer::new(camera, RenderOptions::default()).unwrap();
            let mut frame = vec![0u8; camera.pixel_count()];
            let attitude = Attitude { roll_rad, pitch_rad, yaw_rad };
            let pose = CameraPose { x_m, y_m, height_m, attitude };
            renderer.render(&texture, pose, 0.0, 0, &mut frame).unwrap();
            let axis_down = pose.camera_to_world()[2][2];
            let footprint_m = camera.pixel_footprint_m(height_m) / axis_down.powf(1.5);
            for (index, &value) in frame.iter().enumerate() {
                let (u, v) = ((index % 40) as f64, (index / 40) as f64);
                let (gx, gy) = camera.pixel_to_ground(&pose, u, v).unwrap();
                let reference = texture.sample(gx, gy, footprint_m);
                proptest::prop_assert!((f64::from(value) - reference).abs() <= 0.51, "pixel ({u}, {v}): {value} vs {reference}");
            }
        }
    }

    /// Bright spots at known ground points appear where the tilted pinhole
    /// model projects them (intensity centroids within 0.05 px), for roll,
    /// pitch and yaw together, seen from a drifted position.
    #[test]
    fn tilted_render_puts_ground_points_at_their_projection() {
        let camera = PinholeCamera::default();
        let centres = [(1.85, 2.0), (2.17, 2.08), (2.05, 1.78), (1.9, 2.25)];
        let texture = spots(&centres, 4.0, 1024, 0.015);
        let mut renderer = Renderer::new(camera, RenderOptions::default()).unwrap();
        let mut frame = vec![0u8; camera.pixel_count()];
        for attitude in [
            Attitude {
                roll_rad: 5f64.to_radians(),
                pitch_rad: -4f64.to_radians(),
                yaw_rad: 0.0,
            },
            Attitude {
                roll_rad: -3f64.to_radians(),
                pitch_rad: 6f64.to_radians(),
                yaw_rad: 0.6,
            },
        ] {
            let pose = CameraPose {
                x_m: 2.03,
                y_m: 2.01,
                height_m: 1.0,
                attitude,
            };
            renderer.render(&texture, pose, 0.0, 0, &mut frame).unwrap();
            for &(x, y) in &centres {
                let predicted = camera.ground_to_pixel(&pose, x, y).unwrap();
                let measured = centroid(&frame, camera.width_px, predicted, 20.0);
                assert!(
                    (measured.0 - predicted.0).abs() < 0.05
                        && (measured.1 - predicted.1).abs() < 0.05,
                    "{attitude:?}: {measured:?} vs {predicted:?}"
                );
                // And far from where the level camera would have put it.
                let level = camera
                    .ground_to_pixel(
                        &CameraPose {
                            attitude: Attitude::LEVEL,
                            ..pose
                        },
                        x,
                        y,
                    )
                    .unwrap();
                assert!((level.0 - predicted.0).abs() + (level.1 - predicted.1).abs() > 10.0);
            }
        }
    }

    /// The tilted path at an attitude that rounds to level (1e-12 rad)
    /// draws what the level path draws, to within one gray level.
    #[test]
    fn tilted_path_agrees_with_the_level_path() {
        let texture = Texture::procedural(TextureKind::Fine, 512, 2.0, 3).unwrap();
        for supersampling in [1, 3] {
            let options = RenderOptions {
                supersampling,
                ..RenderOptions::default()
            };
            let mut renderer = Renderer::new(PinholeCamera::default(), options).unwrap();
            let pixels = renderer.camera().pixel_count();
            let (mut level, mut tilted) = (vec![0u8; pixels], vec![0u8; pixels]);
            for height_m in [0.4, 3.0, 30.0] {
                let pose = CameraPose {
                    x_m: 0.3,
                    y_m: -0.7,
                    ..CameraPose::at_height(height_m)
                };
                renderer.render(&texture, pose, 0.0, 0, &mut level).unwrap();
                let nearly = CameraPose {
                    attitude: Attitude {
                        roll_rad: 1e-12,
                        ..Attitude::LEVEL
                    },
                    ..pose
                };
                renderer
                    .render(&texture, nearly, 0.0, 0, &mut tilted)
                    .unwrap();
                let worst = level
                    .iter()
                    .zip(&tilted)
                    .map(|(a, b)| a.abs_diff(*b))
                    .max()
                    .unwrap();
                assert!(worst <= 1, "Z {height_m} m, ss {supersampling}: {worst}");
            }
        }
    }

    #[test]
    fn looking_at_the_sky_sees_the_mean_gray() {
        let texture = Texture::procedural(TextureKind::Checker, 64, 1.0, 0).unwrap();
        let mut renderer =
            Renderer::new(PinholeCamera::default(), RenderOptions::default()).unwrap();
        let mut frame = vec![0u8; renderer.camera().pixel_count()];
        let up = CameraPose {
            attitude: Attitude {
                roll_rad: core::f64::consts::PI,
                ..Attitude::LEVEL
            },
            ..CameraPose::at_height(1.0)
        };
        renderer.render(&texture, up, 0.0, 0, &mut frame).unwrap();
        let mean = texture.mean_gray();
        assert!(
            frame
                .iter()
                .all(|&value| (f64::from(value) - mean).abs() <= 0.5),
            "mean {mean}"
        );
        let bad = CameraPose {
            attitude: Attitude {
                pitch_rad: f64::NAN,
                ..Attitude::LEVEL
            },
            ..CameraPose::at_height(1.0)
        };
        assert!(matches!(
            renderer.render(&texture, bad, 0.0, 0, &mut frame),
            Err(RenderError::InvalidPose { .. })
        ));
    }

    #[test]
    fn extreme_heights_render_without_error() {
        let texture = Texture::procedural(TextureKind::Fine, 512, 4.0, 3).unwrap();
        let options = RenderOptions {
            supersampling: 2,
            blur_sigma_px: 1.0,
            noise_std_gray: 3.0,
            ..RenderOptions::default()
        };
        let mut renderer = Renderer::new(PinholeCamera::default(), options).unwrap();
        let mut frame = vec![0u8; renderer.camera().pixel_count()];
        for height_m in [0.05, 0.3, 5.0, 100.0, 1e6] {
            let pose = CameraPose {
                x_m: -1e5,
                y_m: 3.3,
                ..CameraPose::at_height(height_m)
            };
            renderer
                .render(&texture, pose, 10.0, 7, &mut frame)
                .unwrap();
            let (mean, _) = stats(&frame);
            assert!(
                (20.0..236.0).contains(&mean),
                "height {height_m}: mean {mean}"
            );
        }
    }

    #[test]
    fn mip_mapping_removes_aliasing_from_high_up() {
        // 32×32 squares of 12.5 cm; at 100 m one pixel covers 36 cm.
        let texture = Texture::procedural(TextureKind::Checker, 512, 4.0, 0).unwrap();
        let mut renderer =
            Renderer::new(PinholeCamera::default(), RenderOptions::default()).unwrap();
        let mut frame = vec![0u8; renderer.camera().pixel_count()];
        renderer
            .render(&texture, CameraPose::at_height(100.0), 0.0, 0, &mut frame)
            .unwrap();
        let (mean, std) = stats(&frame);
        assert!(
            (mean - 127.5).abs() < 2.0 && std < 3.0,
            "mean {mean} std {std}"
        );
        // Low down the squares are sharp: two gray values.
        renderer
            .render(&texture, CameraPose::at_height(0.5), 0.0, 0, &mut frame)
            .unwrap();
        let (_, std) = stats(&frame);
        assert!(std > 80.0, "std {std}");
    }

    #[test]
    fn noise_has_its_standard_deviation_and_is_reproducible() {
        let options = RenderOptions {
            noise_std_gray: 5.0,
            seed: 11,
            ..RenderOptions::default()
        };
        let mut renderer = Renderer::new(PinholeCamera::default(), options).unwrap();
        let pixels = renderer.camera().pixel_count();
        let (mut a, mut b, mut c) = (vec![0u8; pixels], vec![0u8; pixels], vec![0u8; pixels]);
        let texture = uniform(128);
        let pose = CameraPose::at_height(1.0);
        renderer.render(&texture, pose, 0.0, 3, &mut a).unwrap();
        renderer.render(&texture, pose, 0.0, 4, &mut c).unwrap();
        renderer.render(&texture, pose, 0.0, 3, &mut b).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        let (mean, std) = stats(&a);
        // Rounding adds a variance of 1/12.
        assert!((mean - 128.0).abs() < 0.1, "mean {mean}");
        assert!(
            (std - (25.0f64 + 1.0 / 12.0).sqrt()).abs() < 0.1,
            "std {std}"
        );

        // Gaussian shape: after rounding, |x − 128| ≤ 20 means |z| ≤ 1.025
        // (69.45 %), and ≤ 40 means |z| ≤ 2.025 (95.71 %).
        let wide = RenderOptions {
            noise_std_gray: 20.0,
            ..options
        };
        let mut renderer = Renderer::new(PinholeCamera::default(), wide).unwrap();
        renderer.render(&texture, pose, 0.0, 9, &mut a).unwrap();
        let within = |sigmas: f64| {
            let inside = a
                .iter()
                .filter(|&&v| (f64::from(v) - 128.0).abs() <= 20.0 * sigmas)
                .count();
            inside as f64 / a.len() as f64
        };
        assert!((within(1.0) - 0.6945).abs() < 0.006, "{}", within(1.0));
        assert!((within(2.0) - 0.9571).abs() < 0.003, "{}", within(2.0));
    }

    #[test]
    fn brightness_changes_with_time() {
        let options = RenderOptions {
            brightness: BrightnessChange {
                gain_rate_per_s: 0.1,
                offset_rate_gray_per_s: -2.0,
                ..BrightnessChange::default()
            },
            ..RenderOptions::default()
        };
        let mut renderer = Renderer::new(PinholeCamera::default(), options).unwrap();
        let mut frame = vec![0u8; renderer.camera().pixel_count()];
        renderer
            .render(
                &uniform(100),
                CameraPose::at_height(1.0),
                2.0,
                0,
                &mut frame,
            )
            .unwrap();
        // 100 · 1.2 − 4 = 116.
        assert!(frame.iter().all(|&v| v == 116));
    }

    /// Mean absolute difference between horizontal neighbours: detail.
    fn detail(frame: &[u8]) -> f64 {
        let pairs = frame
            .windows(2)
            .map(|pair| (f64::from(pair[0]) - f64::from(pair[1])).abs());
        pairs.sum::<f64>() / (frame.len() - 1) as f64
    }

    #[test]
    fn blur_and_supersampling_smooth_but_keep_the_mean() {
        let texture = Texture::procedural(TextureKind::Fine, 512, 1.0, 5).unwrap();
        let pose = CameraPose::at_height(0.4);
        let render = |options: RenderOptions| {
            let mut renderer = Renderer::new(PinholeCamera::default(), options).unwrap();
            let mut frame = vec![0u8; renderer.camera().pixel_count()];
            renderer.render(&texture, pose, 0.0, 0, &mut frame).unwrap();
            (stats(&frame).0, detail(&frame))
        };
        let (sharp_mean, sharp_detail) = render(RenderOptions::default());
        let (blur_mean, blur_detail) = render(RenderOptions {
            blur_sigma_px: 3.0,
            ..RenderOptions::default()
        });
        let (super_mean, super_detail) = render(RenderOptions {
            supersampling: 3,
            ..RenderOptions::default()
        });
        assert!(
            blur_detail < 0.5 * sharp_detail,
            "{blur_detail} vs {sharp_detail}"
        );
        assert!(
            super_detail <= sharp_detail,
            "{super_detail} vs {sharp_detail}"
        );
        assert!((blur_mean - sharp_mean).abs() < 1.0);
        assert!((super_mean - sharp_mean).abs() < 1.0);
    }

    #[test]
    fn refuses_bad_requests() {
        let mut renderer =
            Renderer::new(PinholeCamera::default(), RenderOptions::default()).unwrap();
        let texture = uniform(9);
        let mut short = vec![0u8; 10];
        assert!(matches!(
            renderer.render(&texture, CameraPose::at_height(1.0), 0.0, 0, &mut short),
            Err(RenderError::BufferSize { .. })
        ));
        let mut frame = vec![0u8; renderer.camera().pixel_count()];
        for height_m in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(
                renderer
                    .render(
                        &texture,
                        CameraPose::at_height(height_m),
                        0.0,
                        0,
                        &mut frame
                    )
                    .is_err()
            );
        }
        assert!(
            renderer
                .render(
                    &texture,
                    CameraPose::at_height(1.0),
                    f64::NAN,
                    0,
                    &mut frame
                )
                .is_err()
        );
        let bad = RenderOptions {
            noise_std_gray: -1.0,
            ..RenderOptions::default()
        };
        assert!(Renderer::new(PinholeCamera::default(), bad).is_err());
        let bad = RenderOptions {
            supersampling: 0,
            ..RenderOptions::default()
        };
        assert!(Renderer::new(PinholeCamera::default(), bad).is_err());
    }
}
