//! File formats and safe output.

pub mod atomic;
pub mod csv_table;
pub mod frames;
// Wired into `--imu` once the vision pipeline takes rotations.
#[allow(dead_code)]
pub mod imu;
pub mod measurements;
pub mod sequence;
pub mod trace_csv;
pub mod video;
