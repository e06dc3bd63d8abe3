//! Self-induced oscillations of a constant-divergence loop, and the height
//! they reveal (de Croon 2016, "a stability-based strategy"; Ho et al.,
//! T-RO 2018, adaptive gain).
//!
//! A divergence loop `μ = K (D* − D)` flies the plant `D = Vz/Z`: its loop
//! gain is `K/Z`. With the loop's delay (camera frame pair, processing,
//! command hold) and lags (actuator, low-pass), it oscillates once `K`
//! exceeds a critical gain `K_c = g_c · Z` with `g_c` (1/s) fixed by the
//! loop alone ([`LoopModel`]). So the gain at which a vehicle starts to
//! oscillate measures its height, without the efference copy: a trim bias
//! or drag is a constant or slow acceleration, the oscillation is fast.
//!
//! - [`OscillationDetector`]: the covariance of the divergence with the
//!   thrust command, or with the divergence some samples earlier, over a
//!   sliding window (fixed-size ring buffers, no heap).
//! - [`LoopModel`]: the critical frequency and gain per metre of height,
//!   from the loop's delay and lags (derivation in `docs/oscillation.md`).
//! - [`OnsetCalibration`]: `Z = slope · K_onset + offset` with its spread,
//!   from the model or fitted to hover tests at known heights.
//!
//! Units: divergence D (1/s, < 0 approaching), command μ (m/s², > 0 up),
//! gain K (m/s: (m/s²) per (1/s)), height Z (m).

mod calibration;
mod detector;
mod error;
mod loop_model;

pub use calibration::{CalibrationPoint, OnsetCalibration};
pub use detector::{
    CovarianceMethod, MAX_DELAY_SAMPLES, MAX_WINDOW_SAMPLES, OscillationConfig, OscillationDetector,
};
pub use error::OscillationError;
pub use loop_model::LoopModel;
