//! The downward camera: pinhole model, ground texture, renderer.
//!
//! A camera at height Z (m, > 0) looks down at a flat, textured,
//! infinitely tiled ground plane, straight down or tilted by the attitude
//! of its [`CameraPose`] (roll, pitch, yaw; axes and signs in
//! [`crate::attitude`]). [`PinholeCamera`] maps pixels to ground points
//! and back, [`Texture`] holds the ground's gray values in metres with a
//! mip-map against aliasing ([`TextureKind`] for built-in procedural
//! ones), and [`Renderer`] draws frames into a caller's buffer with the
//! sensor effects of [`RenderOptions`]; [`MovingPatch`] adds a moving
//! object to the scene ([`Renderer::render_with_patch`]).

mod error;
mod options;
mod patch;
mod pinhole;
mod pose;
mod procedural;
mod renderer;
mod texture;

pub use error::RenderError;
pub use options::{BrightnessChange, MAX_BLUR_SIGMA_PX, MAX_SUPERSAMPLING, RenderOptions};
pub use patch::MovingPatch;
pub use pinhole::{
    DEFAULT_HEIGHT_PX, DEFAULT_HORIZONTAL_FOV_RAD, DEFAULT_WIDTH_PX, MAX_CAMERA_PIXELS,
    PinholeCamera,
};
pub use pose::CameraPose;
pub use procedural::{
    DEFAULT_PROCEDURAL_SIZE_PX, DEFAULT_TEXTURE_WIDTH_M, MIN_PROCEDURAL_SIZE_PX, TextureKind,
};
pub use renderer::Renderer;
pub use texture::Texture;
