//! File formats and safe output.

pub mod atomic;
pub mod cleanup;
pub mod csv_table;
pub mod frames;
pub mod imu;
pub mod measurements;
pub mod overwrite;
pub mod runs_csv;
pub mod sequence;
pub mod staging;
pub mod trace_csv;
pub mod video;
