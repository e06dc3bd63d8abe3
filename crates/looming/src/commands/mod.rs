//! One file per subcommand: argument struct (clap) and `run` function.

pub mod calibrate_oscillation;
pub mod demo;
pub mod divergence;
pub mod estimate;
mod estimate_flight;
mod estimator_failure;
pub mod frame_vision;
pub mod render;
pub mod simulate;
pub mod sweep;
