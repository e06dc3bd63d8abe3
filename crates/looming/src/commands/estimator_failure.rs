//! Why the estimator stopped, in words a user can act on.
//!
//! The core's [`EkfError`] says what broke (a covariance that is no longer
//! positive definite, a height at or below zero); `looming estimate` adds
//! which quantity collapsed or overflowed, from the estimate just before
//! the refused row, and what to change (the log's acceleration, `--q`,
//! `--height-floor`). The numbers are rounded: a user needs their size,
//! not seventeen digits.

use looming_core::estimation::{EkfError, EstimatorConfig, StateAndCovariance};
use looming_core::flight::FlightError;

/// A height estimate below this share of the initial guess, or a relative
/// height uncertainty σ/Z below this, counts as collapsed.
const COLLAPSE_FRACTION: f64 = 1e-6;

/// The loop's error with the estimator's refusal explained; `before` is
/// the estimate before the refused sample.
pub fn explain(
    error: FlightError,
    before: &StateAndCovariance,
    config: &EstimatorConfig,
) -> anyhow::Error {
    match error {
        FlightError::Estimator { source, .. } => {
            anyhow::anyhow!("{}", explain_estimator(&source, before, config))
        }
        other => super::estimate::flight_error(other),
    }
}

/// The message for an estimator error.
fn explain_estimator(
    error: &EkfError,
    before: &StateAndCovariance,
    config: &EstimatorConfig,
) -> String {
    let height_m = before.height_m;
    let var_height = before.covariance.var_height;
    let floor_hint = if config.height_floor_m.is_some() {
        String::new()
    } else {
        ", or --height-floor M to clamp the height near the ground and keep running".to_owned()
    };
    match *error {
        EkfError::CovarianceNotPositiveDefinite {
            var_height: new_var_height,
            var_velocity: new_var_velocity,
            ..
        } => {
            let overflowed = !(new_var_height.is_finite() && new_var_velocity.is_finite())
                || new_var_height > 1e100
                || new_var_velocity > 1e100;
            if overflowed {
                return format!(
                    "the filter's covariance overflowed (height variance {new_var_height:.3e} m²): the acceleration noise --q {} m²/s⁴ or the time since the previous row is far too large",
                    config.accel_noise_var
                );
            }
            let collapsed = height_m < COLLAPSE_FRACTION * config.height_m
                || var_height.sqrt() < COLLAPSE_FRACTION * height_m;
            if collapsed {
                format!(
                    "the height estimate collapsed to {height_m:.3e} m (σ {:.1e} m) and the filter's covariance with it (no longer positive definite): the divergence asks for a descent the `accel` column does not explain (holding a constant divergence D takes an acceleration D²·Z); log the real acceleration, raise --q (now {} m²/s⁴) so the filter can follow{floor_hint}",
                    var_height.max(0.0).sqrt(),
                    config.accel_noise_var
                )
            } else {
                format!(
                    "the filter's covariance is no longer positive definite (height variance {new_var_height:.3e} m², velocity variance {new_var_velocity:.3e} m²/s², from a height estimate of {height_m:.3} m): raise --q (now {} m²/s⁴) or --r (now {} 1/s²){floor_hint}",
                    config.accel_noise_var, config.divergence_noise_var
                )
            }
        }
        EkfError::HeightNotPositive {
            height_m: new_height_m,
        } if !new_height_m.is_finite() => {
            format!(
                "the height estimate became {new_height_m} (not a finite number) from {height_m:.3} m: the row's divergence or the time since the previous row is far out of range"
            )
        }
        EkfError::HeightNotPositive {
            height_m: new_height_m,
        } => {
            let hint = if config.height_floor_m.is_some() {
                String::new()
            } else {
                "; give --height-floor M to clamp it near the ground and keep running".to_owned()
            };
            format!(
                "the height estimate reached {new_height_m:.3} m (from {height_m:.3} m at the previous row), which is not positive: divergence Vz/Z is undefined there and the estimate has reached the ground; check that `divergence` is < 0 while approaching and `accel` up-positive with gravity removed{hint}"
            )
        }
        _ => error.to_string(),
    }
}
