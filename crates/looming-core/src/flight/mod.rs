//! The on-board loop: one sample in, one acceleration command out.
//!
//! [`Autopilot`] holds the estimator and the pilot (the landing state
//! machine, or an input decided elsewhere) and applies the rules of a
//! flight in one place, for the vehicle, the simulator, the command line
//! and the C and Python bindings alike. At each sample `t_k` (s, strictly
//! increasing, from the data's own clock):
//!
//! 1. the raw divergence of the frame pair ending at `t_k` (1/s, < 0
//!    approaching; `None` when vision measured nothing) goes through the
//!    loop's low-pass filter ([`LoopConfig::low_pass_time_constant_s`];
//!    0 passes it through), whose gain comes from the time since the last
//!    measurement;
//! 2. the estimator predicts from `t_(k−1)` with the command held since
//!    then, and updates with the **raw** divergence — unless the pilot
//!    distrusts vision (the touchdown phase: the paper's Section 5.1), when
//!    it predicts on the efference copy alone. The EKF is the filter: its
//!    model compares the measurement with `Vz/Z` now, and a low-passed
//!    divergence is `Vz/Z` of about τ ago, which biases the height in
//!    every descent whose divergence changes (the fig8 ramp: 3.2 % height
//!    error on the low-passed divergence, 1.1 % on the raw one,
//!    `docs/benchmarks.md`);
//! 3. the pilot computes the command μ_k (m/s², > 0 up, gravity
//!    compensated) from the filtered divergence and the posterior, over a
//!    control step `dt = t_k − t_(k−1)` (the first step uses
//!    [`LoopConfig::first_step_s`]);
//! 4. if the pilot measured a height (a gain strategy's oscillation
//!    onset, [`crate::landing::HeightObservation`]), the estimator
//!    observes it ([`crate::estimation::Estimator::observe_height`]) and
//!    the step reports the posterior after it;
//! 5. the estimator is told μ_k is held until `t_(k+1)` (the efference
//!    copy), and the command is returned for the vehicle to fly.
//!
//! Nothing here allocates: an [`Autopilot`] lives on the stack of a
//! `no_std` flight controller.

mod autopilot;
mod error;
mod pilot;

pub use autopilot::{Autopilot, FlightStep, LoopConfig};
pub use error::FlightError;
pub use pilot::{ExternalInput, Pilot, PilotCommand};
