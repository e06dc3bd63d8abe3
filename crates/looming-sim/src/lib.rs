//! # looming-sim
//!
//! Closed-loop simulation of vertical landings on flow divergence.
//!
//! Conventions (as everywhere in looming): height Z in m (> 0), vertical
//! velocity Vz = dZ/dt in m/s (< 0 descending), divergence D = Vz / Z in
//! 1/s (< 0 approaching), time t in s.
//!
//! ## Modules
//!
//! - [`camera`] — downward pinhole camera, tiled ground textures with
//!   mip-mapping, and a per-frame renderer with seeded sensor noise.
//! - [`trajectory`] — prescribed height profiles (constant divergence,
//!   constant velocity, oscillation) with their exact Z, Vz and D.
#![deny(missing_docs)]

pub mod camera;
pub mod trajectory;
