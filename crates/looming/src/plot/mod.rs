//! Figures in the paper's layout: panels stacked over a shared time axis.
//!
//! Rendered with plotters' pure-Rust bitmap backend and an embedded font
//! (DejaVu Sans), so no system library is needed; encoded to PNG in memory
//! and written whole.
//!
//! Honest axes: a panel's y range holds all its values, or (when a panel
//! names the values to fit, as the divergence near touchdown) lines beyond
//! it are cut at the edge, marked ▲/▼ where they cross it, and the caption
//! gives the extreme value. Legends go where no line passes (the range is
//! raised for one if needed); tick labels never read "-0".

mod cdf_figure;
mod clip;
mod figure;
mod landing_figure;
mod legend;
mod render;
mod ticks;

pub use cdf_figure::cdf_figure;
pub use figure::{Figure, Panel, Series};
pub use landing_figure::landing_figure;
pub use render::write_png;
