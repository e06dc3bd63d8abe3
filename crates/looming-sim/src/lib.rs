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
//! - [`timing`] — the sample clock, with timing jitter.
//! - [`sweep`] — Monte Carlo sweeps: settings drawn per run from
//!   distributions, each run's randomness from (seed, run index), its
//!   outcome and figures kept without its trace.
//! - [`tilt_dynamics`] — a vehicle that tilts: velocity hold, tilted
//!   thrust, gusts, attitude wobble (`[vehicle.attitude]`).
#![deny(missing_docs)]

pub mod attitude;
pub mod camera;
mod error;
pub mod imu;
pub mod metrics;
pub mod run;
pub mod scenario;
pub mod sensor;
pub mod sweep;
pub mod tilt_dynamics;
pub mod timing;
pub mod trace;
pub mod trajectory;
pub mod vehicle;

pub use error::SimError;
