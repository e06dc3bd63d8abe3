//! A moving object in view: a rectangle of textured surface that slides
//! across the image and keeps its distance from the camera.
//!
//! The ground scales as the camera descends (divergence `Vz / Z`); the
//! object does not: it is a flat surface at a constant distance (another
//! vehicle, a box carried along), so its own divergence is 0 and its image
//! translates at `velocity_px_per_s`. Its surface shows the scene's texture
//! from `texture_origin_m` on, one image pixel covering `footprint_m`
//! metres of it, moving with the rectangle (the object's content does not
//! slide inside it). Pixels whose centre lies in the rectangle see the
//! object instead of the ground; the sensor effects (blur, brightness,
//! noise) apply to both. Pixel `(u, v)` has its centre at `(u, v)`, as in
//! the rest of the camera model.

use super::error::RenderError;
use super::texture::Texture;

/// The object's rectangle, motion and surface (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingPatch {
    /// Left and top edges of the rectangle at `t = 0` (pixels).
    pub origin_px: [f64; 2],
    /// Width and height of the rectangle (pixels, > 0).
    pub size_px: [f64; 2],
    /// Image velocity of the rectangle and its content (pixels per second).
    pub velocity_px_per_s: [f64; 2],
    /// Point of the texture seen at the rectangle's top-left corner (m).
    pub texture_origin_m: [f64; 2],
    /// Texture metres per image pixel on the object (> 0): constant, since
    /// the object keeps its distance.
    pub footprint_m: f64,
}

impl MovingPatch {
    /// Checks that every value is finite and the size and footprint positive.
    pub fn validate(&self) -> Result<(), RenderError> {
        let values = [
            self.origin_px[0],
            self.origin_px[1],
            self.velocity_px_per_s[0],
            self.velocity_px_per_s[1],
            self.texture_origin_m[0],
            self.texture_origin_m[1],
        ];
        if let Some(&value) = values.iter().find(|value| !value.is_finite()) {
            return Err(RenderError::InvalidOption {
                name: "moving patch position, velocity or texture origin (finite)",
                value,
            });
        }
        for (name, value) in [
            ("moving patch width (px, > 0)", self.size_px[0]),
            ("moving patch height (px, > 0)", self.size_px[1]),
            ("moving patch footprint (m/px, > 0)", self.footprint_m),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(RenderError::InvalidOption { name, value });
            }
        }
        Ok(())
    }

    /// Left and top edges of the rectangle at `t_s` (pixels).
    pub fn origin_at(&self, t_s: f64) -> [f64; 2] {
        [
            self.origin_px[0] + self.velocity_px_per_s[0] * t_s,
            self.origin_px[1] + self.velocity_px_per_s[1] * t_s,
        ]
    }

    /// Whether the pixel centred at `(u_px, v_px)` sees the object at `t_s`.
    pub fn covers(&self, u_px: f64, v_px: f64, t_s: f64) -> bool {
        let [left, top] = self.origin_at(t_s);
        (left..left + self.size_px[0]).contains(&u_px)
            && (top..top + self.size_px[1]).contains(&v_px)
    }

    /// Overwrites the pixels of `image` (`width` columns, linear gray) that
    /// see the object at `t_s` with its texture.
    pub(super) fn draw(&self, texture: &Texture, t_s: f64, width: usize, image: &mut [f32]) {
        if width == 0 {
            return;
        }
        let [left, top] = self.origin_at(t_s);
        let height = image.len() / width;
        // Pixel centres u with left ≤ u < left + width: from ⌈left⌉ to
        // ⌈left + width⌉ − 1, cut to the image.
        let first = |edge: f64| edge.ceil().max(0.0);
        let last = |end: f64, count: usize| (end.ceil() - 1.0).min(count as f64 - 1.0);
        let (u0, v0) = (first(left), first(top));
        let (u1, v1) = (
            last(left + self.size_px[0], width),
            last(top + self.size_px[1], height),
        );
        if u1 < u0 || v1 < v0 {
            return;
        }
        let (u0, u1, v0, v1) = (u0 as usize, u1 as usize, v0 as usize, v1 as usize);
        for v in v0..=v1 {
            let y_m = self.texture_origin_m[1] + (v as f64 - top) * self.footprint_m;
            let row = &mut image[v * width..(v + 1) * width];
            for (u, value) in row.iter_mut().enumerate().take(u1 + 1).skip(u0) {
                let x_m = self.texture_origin_m[0] + (u as f64 - left) * self.footprint_m;
                *value = texture.sample(x_m, y_m, self.footprint_m) as f32;
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::camera::{CameraPose, PinholeCamera, RenderOptions, Renderer, TextureKind};

    /// The object moves with its content, leaves the ground outside it as
    /// the plain render draws it, and does not scale with the height.
    #[test]
    fn patch_moves_with_its_content_and_ignores_the_height() {
        let texture = Texture::procedural(TextureKind::Fine, 256, 2.0, 4).unwrap();
        let camera = PinholeCamera::new(64, 48, 1.0).unwrap();
        let mut renderer = Renderer::new(camera, RenderOptions::default()).unwrap();
        let patch = MovingPatch {
            origin_px: [10.0, 5.0],
            size_px: [20.0, 15.0],
            velocity_px_per_s: [3.0, 2.0],
            texture_origin_m: [0.3, 0.9],
            footprint_m: 0.01,
        };
        let mut render = |height_m: f64, t_s: f64, with: bool| {
            let mut frame = vec![0u8; 64 * 48];
            let patch = with.then_some(&patch);
            let pose = CameraPose::at_height(height_m);
            renderer
                .render_with_patch(&texture, pose, patch, t_s, 0, &mut frame)
                .unwrap();
            frame
        };
        let (early, late, plain) = (
            render(2.0, 0.0, true),
            render(1.5, 1.0, true),
            render(1.5, 1.0, false),
        );
        let mut inside = 0;
        for v in 0..48 {
            for u in 0..64 {
                let (uf, vf) = (u as f64, v as f64);
                if patch.covers(uf, vf, 1.0) {
                    inside += 1;
                    // One second later the object is 3 px right and 2 px down.
                    assert_eq!(late[v * 64 + u], early[(v - 2) * 64 + u - 3], "({u}, {v})");
                } else {
                    assert_eq!(late[v * 64 + u], plain[v * 64 + u], "({u}, {v})");
                }
            }
        }
        assert_eq!(inside, 20 * 15);
        let bad = MovingPatch {
            footprint_m: 0.0,
            ..patch
        };
        let mut frame = vec![0u8; 64 * 48];
        assert!(matches!(
            renderer.render_with_patch(
                &texture,
                CameraPose::at_height(1.0),
                Some(&bad),
                0.0,
                0,
                &mut frame
            ),
            Err(RenderError::InvalidOption { .. })
        ));
    }
}
