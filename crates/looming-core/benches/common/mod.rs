//! The replayed log, tuning and start of the EKF bench, shared with the
//! `ekf_steps` example so that both measure the same steps: a vehicle
//! oscillating between 1.6 and 5 m seen at 20 Hz with divergence noise of
//! 0.001 1/s (the paper's Section 4.1 setting), the filter started 50 %
//! off in height.

use looming_core::estimation::{Covariance2, EkfConfig, StateAndCovariance};
use looming_core::model::DoubleIntegrator;
use looming_core::rng::SplitMix64;

/// Sample interval of the log (s).
pub const DT_S: f64 = 0.05;
/// Rows of the log, replayed in a loop.
pub const ROWS: usize = 3000;

/// (accel, divergence) rows at 20 Hz.
pub fn log() -> Vec<(f64, f64)> {
    let mut vehicle = DoubleIntegrator::new(5.0, 0.0);
    let mut noise = SplitMix64::new(1);
    (0..ROWS)
        .map(|k| {
            let t = k as f64 * DT_S;
            let accel = -0.1 * (std::f64::consts::TAU * t / 25.0).cos()
                - 0.2 * (std::f64::consts::TAU * t / 7.0).cos();
            let divergence = vehicle.divergence_per_s() + 0.001 * noise.next_gaussian();
            vehicle.step(accel, DT_S);
            (accel, divergence)
        })
        .collect()
}

/// The filter's tuning: q = 1e-5 m²/s⁴, r = 1e-6 1/s², a 5 cm height floor.
pub fn config() -> EkfConfig {
    EkfConfig {
        accel_noise_var: 1e-5,
        divergence_noise_var: 1e-6,
        height_floor_m: Some(0.05),
    }
}

/// The start: 7.5 m, −0.5 m/s, variances 9 m² and 1 m²/s².
pub fn initial() -> StateAndCovariance {
    StateAndCovariance {
        height_m: 7.5,
        velocity_mps: -0.5,
        covariance: Covariance2::diagonal(9.0, 1.0),
    }
}
