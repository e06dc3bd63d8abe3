//! Procedural ground textures and exact synthetic frames, for tests,
//! benchmarks and examples.
//!
//! The texture is multi-octave value noise (periods 32, 16, 8, 4 and 2.5
//! texture units, hashed lattice values blended with a cubic Hermite
//! weight, so the surface is smooth between lattice points) plus two
//! oblique sinusoids: blotches with fine detail, like gravel or carpet.
//!
//! [`render`] draws a frame of the texture under a similarity about the
//! image centre `c = ((w − 1)/2, (h − 1)/2)`: the texture point `q` appears
//! at pixel `x = c + s·(q − c) + t`. Two renders with scales `s₁, s₂` and
//! translations `t₁, t₂` are thus related by `x₂ − c = (s₂/s₁)(x₁ − c − t₁)
//! + t₂`, which gives the exact ground-truth motion of every pixel. For a
//! camera descending from height `Z_prev` to `Z_curr` over a plane,
//! `s₂/s₁ = Z_prev / Z_curr`.
//!
//! [`render_pose_into`] draws the ground plane seen by a [`CameraModel`] at
//! an arbitrary [`GroundPose`] (position, height, attitude): each pixel's
//! ray is intersected with the plane (for a pinhole camera, a homography
//! between the image and the ground), so tilted, drifting and distorted
//! views have exact ground truth too.

use crate::{CameraModel, GrayBuffer, Rotation3};

/// Periods (texture units) and amplitudes of the value-noise octaves.
const OCTAVES: [(f64, f64); 5] = [
    (32.0, 0.40),
    (16.0, 0.32),
    (8.0, 0.24),
    (4.0, 0.18),
    (2.5, 0.10),
];

/// Gray level amplitude of the texture at contrast 1.
const AMPLITUDE_GRAY: f64 = 120.0;

/// A procedural gray texture over the plane.
///
/// # Examples
///
/// ```
/// use looming_vision::synthetic::{Texture, render};
///
/// let texture = Texture::new(1);
/// let frame = render(&texture, 64, 48, 1.0, [0.0, 0.0]);
/// assert_eq!((frame.width(), frame.height()), (64, 48));
/// // The same texture point seen after a shift of 2 pixels to the right:
/// let shifted = render(&texture, 64, 48, 1.0, [2.0, 0.0]);
/// assert_eq!(frame.view().get(10, 20), shifted.view().get(12, 20));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Texture {
    seed: u64,
    mean_gray: f64,
    contrast: f64,
}

impl Texture {
    /// A texture of mean gray 128 and full contrast.
    pub fn new(seed: u64) -> Self {
        Self {
            seed,
            mean_gray: 128.0,
            contrast: 1.0,
        }
    }

    /// The same texture with its deviations from the mean scaled by
    /// `contrast` and its mean set to `mean_gray` (dark or low-contrast
    /// ground).
    pub fn with_contrast(self, mean_gray: f64, contrast: f64) -> Self {
        Self {
            mean_gray,
            contrast,
            ..self
        }
    }

    /// Gray level (unclamped) at texture point `(u, v)`.
    pub fn sample(&self, u: f64, v: f64) -> f64 {
        let mut value = 0.0;
        for (octave, (period, amplitude)) in OCTAVES.iter().enumerate() {
            value += amplitude * self.value_noise(u / period, v / period, octave as u64);
        }
        value += 0.08 * libm::sin(0.91 * u + 0.37 * v) + 0.06 * libm::sin(-0.29 * u + 1.13 * v);
        self.mean_gray + AMPLITUDE_GRAY * self.contrast * value
    }

    fn value_noise(&self, u: f64, v: f64, octave: u64) -> f64 {
        let (iu, iv) = (libm::floor(u), libm::floor(v));
        let (fu, fv) = (u - iu, v - iv);
        let (su, sv) = (fu * fu * (3.0 - 2.0 * fu), fv * fv * (3.0 - 2.0 * fv));
        let (i, j) = (iu as i64, iv as i64);
        let a = self.lattice(i, j, octave);
        let b = self.lattice(i + 1, j, octave);
        let c = self.lattice(i, j + 1, octave);
        let d = self.lattice(i + 1, j + 1, octave);
        let top = a + (b - a) * su;
        let bottom = c + (d - c) * su;
        top + (bottom - top) * sv
    }

    /// Hashed lattice value in `[−1, 1)`.
    fn lattice(&self, i: i64, j: i64, octave: u64) -> f64 {
        let mut z = self
            .seed
            .wrapping_mul(0x9E37_79B9_7F4A_7C15)
            .wrapping_add((i as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93))
            .wrapping_add((j as u64).wrapping_mul(0xA076_1D64_78BD_642F))
            .wrapping_add(octave.wrapping_mul(0xE703_7ED1_A0B4_28DB));
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 * (2.0 / (1u64 << 53) as f64) - 1.0
    }
}

/// Renders a `width × height` frame of `texture` at `scale` and
/// `translation_px` (see the module docs), rounded to 8 bits.
pub fn render(
    texture: &Texture,
    width: usize,
    height: usize,
    scale: f64,
    translation_px: [f64; 2],
) -> GrayBuffer {
    let mut frame = GrayBuffer::default();
    render_into(texture, width, height, scale, translation_px, &mut frame);
    frame
}

/// [`render`] into an existing buffer (resized if needed).
pub fn render_into(
    texture: &Texture,
    width: usize,
    height: usize,
    scale: f64,
    translation_px: [f64; 2],
    frame: &mut GrayBuffer,
) {
    render_similarity_into(texture, width, height, scale, 0.0, translation_px, frame);
}

/// Like [`render_into`], with the texture also rotated by `rotation_rad`
/// about the image centre (positive from `+x` towards `+y`, i.e.
/// clockwise on screen): `x = c + s·R(θ)·(q − c) + t`.
pub fn render_similarity_into(
    texture: &Texture,
    width: usize,
    height: usize,
    scale: f64,
    rotation_rad: f64,
    translation_px: [f64; 2],
    frame: &mut GrayBuffer,
) {
    if frame.resize(width.max(1), height.max(1)).is_err() {
        return;
    }
    let (width, height) = (frame.width(), frame.height());
    let centre = [(width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0];
    let inverse_scale = if scale.abs() > 0.0 { 1.0 / scale } else { 1.0 };
    let (sin, cos) = (libm::sin(rotation_rad), libm::cos(rotation_rad));
    for y in 0..height {
        let dy = (y as f64 - centre[1] - translation_px[1]) * inverse_scale;
        for (x, pixel) in frame.row_mut(y).iter_mut().enumerate() {
            let dx = (x as f64 - centre[0] - translation_px[0]) * inverse_scale;
            // Inverse rotation R(−θ) back to texture coordinates.
            let u = centre[0] + cos * dx + sin * dy;
            let v = centre[1] - sin * dx + cos * dy;
            *pixel = libm::round(texture.sample(u, v)).clamp(0.0, 255.0) as u8;
        }
    }
}

/// Where a camera looks at the ground from, for [`render_pose_into`].
///
/// The level frame (see [`crate::motion`]) has its origin on the ground
/// plane and its `z` pointing down into it; the camera is `height_m` above
/// the plane at `position_m` of the level `x, y` axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundPose {
    /// Horizontal position `(x, y)` in the level frame (m).
    pub position_m: [f64; 2],
    /// Height above the plane (m, > 0).
    pub height_m: f64,
    /// Attitude: camera axes into the level frame.
    pub attitude: Rotation3,
}

/// Renders the ground seen by `camera` at `pose` into `frame` (resized to
/// `width × height`), rounded to 8 bits. The ground point `g` (m, level
/// `x, y`) carries the texture point `c + texture_units_per_m · g`, with
/// `c` the image centre: a level camera at the origin and height `H` with
/// `texture_units_per_m = focal_px / H` sees what [`render`] draws at
/// scale 1. Pixels whose ray misses the ground get the mean gray.
///
/// # Examples
///
/// ```
/// use looming_vision::synthetic::{GroundPose, Texture, render, render_pose_into};
/// use looming_vision::{CameraModel, GrayBuffer, Rotation3};
///
/// let camera = CameraModel::from_hfov(64, 48, 60f64.to_radians())?;
/// let pose = GroundPose { position_m: [0.0, 0.0], height_m: 2.0, attitude: Rotation3::identity() };
/// let mut frame = GrayBuffer::default();
/// render_pose_into(&Texture::new(1), &camera, 64, 48, &pose, camera.focal_px / 2.0, &mut frame);
/// assert_eq!(frame.as_slice(), render(&Texture::new(1), 64, 48, 1.0, [0.0, 0.0]).as_slice());
/// # Ok::<(), looming_vision::VisionError>(())
/// ```
pub fn render_pose_into(
    texture: &Texture,
    camera: &CameraModel,
    width: usize,
    height: usize,
    pose: &GroundPose,
    texture_units_per_m: f64,
    frame: &mut GrayBuffer,
) {
    if frame.resize(width.max(1), height.max(1)).is_err() {
        return;
    }
    let (width, height) = (frame.width(), frame.height());
    let centre = [(width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0];
    let sky = libm::round(texture.mean_gray).clamp(0.0, 255.0) as u8;
    for y in 0..height {
        for (x, pixel) in frame.row_mut(y).iter_mut().enumerate() {
            let [nx, ny] = camera.undistort([x as f64, y as f64]);
            let [dx, dy, dz] = pose.attitude.apply([nx, ny, 1.0]);
            *pixel = if dz > 0.0 {
                let reach = pose.height_m / dz;
                let ground = [
                    pose.position_m[0] + reach * dx,
                    pose.position_m[1] + reach * dy,
                ];
                let u = centre[0] + texture_units_per_m * ground[0];
                let v = centre[1] + texture_units_per_m * ground[1];
                libm::round(texture.sample(u, v)).clamp(0.0, 255.0) as u8
            } else {
                sky
            };
        }
    }
}

/// Where pixel `point` of a frame rendered at (`scale_from`,
/// `translation_from`) appears in one rendered at (`scale_to`,
/// `translation_to`), both `width × height`.
pub fn map_point(
    point: [f64; 2],
    width: usize,
    height: usize,
    (scale_from, translation_from): (f64, [f64; 2]),
    (scale_to, translation_to): (f64, [f64; 2]),
) -> [f64; 2] {
    let centre = [(width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0];
    let ratio = scale_to / scale_from;
    [
        centre[0] + ratio * (point[0] - centre[0] - translation_from[0]) + translation_to[0],
        centre[1] + ratio * (point[1] - centre[1] - translation_from[1]) + translation_to[1],
    ]
}

/// Frame rate of [`approach_sequence`] (frames per second).
pub const APPROACH_FPS: f64 = 30.0;

/// The benchmark sequence: `count` frames of `texture` seen by a camera
/// descending from 5 m at 1 m/s at [`APPROACH_FPS`] (per-frame scale
/// `Z_prev / Z_curr ≈ 1.007`), drifting (0.3, 0.1) px per frame. Frame `k`
/// is at `t = k / APPROACH_FPS` s with true divergence `−1 / (5 − t)` 1/s.
pub fn approach_sequence(
    texture: &Texture,
    width: usize,
    height: usize,
    count: usize,
) -> alloc::vec::Vec<GrayBuffer> {
    (0..count)
        .map(|k| {
            let t = k as f64 / APPROACH_FPS;
            let height_m = 5.0 - t;
            render(
                texture,
                width,
                height,
                5.0 / height_m,
                [0.3 * k as f64, 0.1 * k as f64],
            )
        })
        .collect()
}
