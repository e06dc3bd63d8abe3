//! # looming-sim
//!
//! Closed-loop simulation of vertical landings on flow divergence: the
//! paper's experiments as [`scenario`]s, run by [`run::simulate`] into
//! [`trace`]s, summarised by [`metrics`]; and a downward [`camera`] that
//! renders what the vehicle sees, over prescribed [`trajectory`]s or the
//! simulated flight.
//!
//! Conventions: heights m (> 0), velocities m/s (< 0 descending),
//! divergence 1/s (< 0 approaching), accelerations m/s² (> 0 up, gravity
//! compensated), times s from the start of a run.
//!
//! - [`attitude`] — roll, pitch, yaw, their rotation and body rates (the
//!   axes of the `imu.csv` contract).
//! - [`camera`] — downward pinhole camera, level or tilted, tiled ground textures with
//!   mip-mapping, and an allocation-free per-frame renderer with seeded
//!   sensor noise.
//! - [`trajectory`] — prescribed height profiles (constant divergence,
//!   constant velocity, oscillation) with their exact Z, Vz and D, and
//!   whole flights: attitude wobble and sideways drift on top of them.
//! - [`imu`] — a simulated IMU: gyro, attitude and vertical acceleration
//!   with noise and bias, at its own rate.
#![deny(missing_docs)]

pub mod attitude;
pub mod camera;
mod error;
pub mod imu;
pub mod metrics;
pub mod run;
pub mod scenario;
pub mod sensor;
pub mod trace;
pub mod trajectory;
pub mod vehicle;

pub use error::SimError;
