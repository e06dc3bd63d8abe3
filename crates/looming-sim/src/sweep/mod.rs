//! Monte Carlo sweeps: many runs of one scenario, each with its settings
//! drawn from distributions, judged without keeping their traces.
//!
//! A scenario's `[sweep]` table declares what varies:
//!
//! ```toml
//! [sweep]
//! crash_speed_mps = 0.5      # a faster touchdown is a crash (default 0.5 m/s)
//! max_height_factor = 3.0    # above 3 × the initial height: flew away
//!
//! [sweep.vary]
//! "vehicle.height_m" = { uniform = [1.0, 5.0] }
//! "strategy.kp" = { log-uniform = [0.5, 2.0] }
//! "sensor.noise_std_per_s" = { normal = [0.01, 0.004], min = 0.0 }
//! "sensor.texture" = { choice = ["fine", "coarse"] }
//! ```
//!
//! Any setting of the scenario can vary, by its dotted path (the keys of
//! the TOML, `strategy.height_gains.kp`, `timing.jitter_std_s`; a number
//! indexes an array: `strategy.inputs.0.amplitude_mps2`): the draw is
//! written into the scenario's TOML before it is read, so every check of
//! the scenario applies and a setting added to the simulator later can be
//! swept at once. The distributions are in [`distribution`]. A setting
//! that does not exist, an empty range, a negative spread, or a scenario
//! refused at a range's end or with one of the choices is refused before
//! any run ([`Sweep::from_toml`]).
//!
//! Determinism: run `i` draws everything — its settings and the seeds of
//! the vehicle, the sensor, the IMU and the clock — from one stream seeded
//! by (seed, i) ([`plan::run_seed`]), so a run's result depends on neither
//! the thread count nor the shard that flies it.
//!
//! [`outcome::fly_and_judge`] flies a run and keeps its figures only;
//! [`stats`] summarises runs in bounded memory.

pub mod distribution;
pub mod outcome;
pub mod plan;
pub mod stats;

pub use outcome::{Outcome, RunFigures, fly_and_judge};
pub use plan::{Judging, Parameter, PlannedRun, Sweep, estimator_label, run_seed, strategy_label};

/// Why a sweep was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SweepError {
    /// The scenario does not parse or is invalid.
    #[error("{0}")]
    Parse(String),
    /// A `[sweep]` key is wrong.
    #[error("{0}")]
    Spec(String),
    /// A varied setting is wrong.
    #[error("`[sweep.vary]` `{path}`: {message}")]
    Setting {
        /// Its dotted path.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// The settings drawn for a run make an impossible scenario.
    #[error("run {index}: the drawn settings are refused: {message}")]
    Run {
        /// Run index.
        index: u64,
        /// The scenario's complaint.
        message: String,
    },
}
