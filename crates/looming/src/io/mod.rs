//! File formats and safe output.

pub mod atomic;
pub mod measurements;
pub mod sequence;
pub mod trace_csv;
