//! Figures in the paper's layout: panels stacked over a shared time axis.
//!
//! Rendered with plotters' pure-Rust bitmap backend and an embedded font
//! (DejaVu Sans), so no system library is needed; encoded to PNG in memory
//! and written whole.

mod cdf_figure;
mod figure;
mod landing_figure;
mod render;

pub use cdf_figure::cdf_figure;
pub use figure::{Figure, Panel, Series};
pub use landing_figure::landing_figure;
pub use render::write_png;
