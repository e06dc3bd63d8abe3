//! File formats and safe output.

pub mod atomic;
pub mod measurements;
// The reading half is for `looming divergence`, which lands with the vision
// pipeline; until then only its unit tests use it.
#[allow(dead_code)]
pub mod sequence;
pub mod trace_csv;
