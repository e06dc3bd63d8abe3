//! One file per subcommand: argument struct (clap) and `run` function.

pub mod demo;
pub mod divergence;
pub mod estimate;
pub mod render;
pub mod simulate;
