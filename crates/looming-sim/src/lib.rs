//! # looming-sim
//!
//! Closed-loop simulation of vertical landings on flow divergence: the
//! paper's experiments as [`scenario`]s, run by [`run::simulate`] into
//! [`trace`]s, summarised by [`metrics`].
//!
//! Conventions: heights m (> 0), velocities m/s (< 0 descending),
//! divergence 1/s (< 0 approaching), accelerations m/s² (> 0 up, gravity
//! compensated), times s from the start of a run.
#![deny(missing_docs)]

pub mod metrics;
pub mod run;
pub mod scenario;
pub mod sensor;
pub mod trace;
pub mod vehicle;
