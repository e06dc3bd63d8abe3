//! `looming_ekf`: the paper's extended Kalman filter on [Z, Vz] (Ho, de
//! Croon & Chu 2016, Eqs. 7–13) behind an opaque handle.
//!
//! State: height `Z` (m, > 0) and vertical velocity `Vz` (m/s, < 0
//! descending); input: the vertical acceleration μ (m/s², > 0 up, gravity
//! compensated); measurement: the divergence `D = Vz/Z` (1/s, < 0
//! approaching). `looming_ekf_step` has exactly the semantics of
//! `looming estimate --filter ekf` on one row of a measurements log: the
//! first step only updates; each later step at `t_s` first predicts from
//! the previous step's time with the *previous* step's acceleration held
//! over the interval, then updates with this step's divergence (NaN = no
//! measurement: predict only). The acceleration given now is held until
//! the next step.

use core::ptr;

use looming_core::estimation::{
    Covariance2, DivergenceEkf, EkfConfig, EkfError, StateAndCovariance, StepOutput,
};

use crate::guard::{guarded, guarded_new};
use crate::status::{
    LOOMING_ERR_ESTIMATE_DIVERGED, LOOMING_ERR_INVALID_ARGUMENT, LOOMING_ERR_NON_INCREASING_TIME,
    LOOMING_ERR_NULL_POINTER, LOOMING_OK,
};

/// Tuning of the EKF (see `looming_ekf_config_default`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct LoomingEkfConfig {
    /// Variance `q` of the acceleration noise (m²/s⁴), ≥ 0.
    pub accel_noise_var: f64,
    /// Variance `r` of the divergence noise (1/s²), > 0.
    pub divergence_noise_var: f64,
    /// NaN: the paper's filter (a height estimate ≤ 0 is an error,
    /// `LOOMING_ERR_ESTIMATE_DIVERGED`). A positive value (m): the height
    /// estimate is clamped to at least this floor instead.
    pub height_floor_m: f64,
}

impl Default for LoomingEkfConfig {
    /// The defaults of `looming estimate`: `q = 0.01` m²/s⁴, `r = 1e-4`
    /// 1/s², no height floor.
    fn default() -> Self {
        let config = EkfConfig::default();
        Self {
            accel_noise_var: config.accel_noise_var,
            divergence_noise_var: config.divergence_noise_var,
            height_floor_m: config.height_floor_m.unwrap_or(f64::NAN),
        }
    }
}

impl From<LoomingEkfConfig> for EkfConfig {
    fn from(config: LoomingEkfConfig) -> Self {
        Self {
            accel_noise_var: config.accel_noise_var,
            divergence_noise_var: config.divergence_noise_var,
            height_floor_m: (!config.height_floor_m.is_nan()).then_some(config.height_floor_m),
        }
    }
}

/// The estimate after one `looming_ekf_step`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct LoomingEkfEstimate {
    /// Time of the step (s).
    pub t_s: f64,
    /// Height estimate `Z` (m).
    pub height_m: f64,
    /// Vertical velocity estimate `Vz` (m/s, < 0 descending).
    pub velocity_mps: f64,
    /// Innovation `D − Vz/Z` at the predicted state (1/s); NaN when the
    /// step had no measurement.
    pub innovation_per_s: f64,
    /// Its predicted variance `S = H P Hᵀ + r` (1/s²); NaN without a
    /// measurement.
    pub innovation_var: f64,
    /// Variance of the height error (m²).
    pub var_height: f64,
    /// Covariance of the height and velocity errors (m²/s).
    pub cov_height_velocity: f64,
    /// Variance of the velocity error (m²/s²).
    pub var_velocity: f64,
}

impl Default for LoomingEkfEstimate {
    /// Every field NaN.
    fn default() -> Self {
        Self {
            t_s: f64::NAN,
            height_m: f64::NAN,
            velocity_mps: f64::NAN,
            innovation_per_s: f64::NAN,
            innovation_var: f64::NAN,
            var_height: f64::NAN,
            cov_height_velocity: f64::NAN,
            var_velocity: f64::NAN,
        }
    }
}

impl LoomingEkfEstimate {
    fn new(t_s: f64, step: StepOutput) -> Self {
        let state = step.state;
        Self {
            t_s,
            height_m: state.height_m,
            velocity_mps: state.velocity_mps,
            innovation_per_s: step.innovation_per_s.unwrap_or(f64::NAN),
            innovation_var: step.innovation_var.unwrap_or(f64::NAN),
            var_height: state.covariance.var_height,
            cov_height_velocity: state.covariance.cov_height_velocity,
            var_velocity: state.covariance.var_velocity,
        }
    }
}

/// Opaque handle on the paper's EKF. Create with `looming_ekf_new`,
/// release with `looming_ekf_free`.
#[derive(Debug)]
pub struct LoomingEkf {
    filter: DivergenceEkf,
    poisoned: bool,
}

/// The status code of a refused step or setting.
pub(crate) fn ekf_status(error: EkfError) -> i32 {
    match error {
        EkfError::NonFiniteTime { .. }
        | EkfError::NonFiniteInput { .. }
        | EkfError::NonFiniteMeasurement { .. }
        | EkfError::InvalidConfig { .. } => LOOMING_ERR_INVALID_ARGUMENT,
        EkfError::NonIncreasingTime { .. } => LOOMING_ERR_NON_INCREASING_TIME,
        EkfError::HeightNotPositive { .. }
        | EkfError::StateNotFinite { .. }
        | EkfError::CovarianceNotPositiveDefinite { .. } => LOOMING_ERR_ESTIMATE_DIVERGED,
    }
}

/// Writes the default tuning (that of `looming estimate`) to `*out`.
///
/// Returns `LOOMING_OK` or `LOOMING_ERR_NULL_POINTER`.
///
/// # Safety
///
/// `out` is NULL or valid for writing one `looming_ekf_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_ekf_config_default(out: *mut LoomingEkfConfig) -> i32 {
    if out.is_null() {
        return LOOMING_ERR_NULL_POINTER;
    }
    // SAFETY: `out` is non-null and the caller guarantees it is valid for
    // writing one `LoomingEkfConfig`.
    unsafe { out.write(LoomingEkfConfig::default()) };
    LOOMING_OK
}

/// A new EKF with the tuning `*config` (NULL = the defaults), started from
/// height `height0_m` (m, > 0), velocity `velocity0_mps` (m/s) and the
/// diagonal covariance `diag(var_height0, var_velocity0)` (m², m²/s²;
/// both > 0). Returns NULL when a value is out of its domain. Release it
/// with `looming_ekf_free`.
///
/// # Safety
///
/// `config` is NULL or valid for reading one `looming_ekf_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_ekf_new(
    config: *const LoomingEkfConfig,
    height0_m: f64,
    velocity0_mps: f64,
    var_height0: f64,
    var_velocity0: f64,
) -> *mut LoomingEkf {
    // SAFETY: the caller passes NULL or a pointer valid for reading one
    // `LoomingEkfConfig`, which is `Copy`.
    let config = unsafe { config.as_ref() }.copied().unwrap_or_default();
    let initial = StateAndCovariance {
        height_m: height0_m,
        velocity_mps: velocity0_mps,
        covariance: Covariance2::diagonal(var_height0, var_velocity0),
    };
    guarded_new(|| {
        let filter = DivergenceEkf::new(EkfConfig::from(config), initial).ok()?;
        Some(Box::new(LoomingEkf {
            filter,
            poisoned: false,
        }))
    })
    .map_or(ptr::null_mut(), Box::into_raw)
}

/// Releases an EKF. NULL is allowed (nothing happens).
///
/// # Safety
///
/// `ekf` is NULL or a handle from `looming_ekf_new` not yet freed; it
/// must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_ekf_free(ekf: *mut LoomingEkf) {
    if ekf.is_null() {
        return;
    }
    // SAFETY: the caller passes a pointer from `Box::into_raw` in
    // `looming_ekf_new` that has not been freed: a live, uniquely owned box.
    drop(unsafe { Box::from_raw(ekf) });
}

/// One step of the paper's EKF at time `t_s` (s) with the acceleration
/// `accel_mps2` (m/s², held until the next step) and the divergence
/// `divergence_per_s` (1/s; NaN = no measurement), as one row of
/// `looming estimate --filter ekf` (see the module text). Writes the
/// posterior estimate to `*out`.
///
/// Returns `LOOMING_OK`; `LOOMING_ERR_NULL_POINTER`;
/// `LOOMING_ERR_INVALID_ARGUMENT` (a NaN or infinite time or
/// acceleration, an infinite divergence); `LOOMING_ERR_NON_INCREASING_TIME`;
/// `LOOMING_ERR_ESTIMATE_DIVERGED`; `LOOMING_ERR_PANIC`. A
/// refused step leaves the filter exactly as it was, and `*out` unwritten.
///
/// # Safety
///
/// `ekf` is NULL or a live handle, not used concurrently; `out` is NULL or
/// valid for writing one `looming_ekf_estimate`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_ekf_step(
    ekf: *mut LoomingEkf,
    t_s: f64,
    accel_mps2: f64,
    divergence_per_s: f64,
    out: *mut LoomingEkfEstimate,
) -> i32 {
    // SAFETY: the caller passes NULL or a live, unaliased handle.
    let Some(handle) = (unsafe { ekf.as_mut() }) else {
        return LOOMING_ERR_NULL_POINTER;
    };
    if out.is_null() {
        return LOOMING_ERR_NULL_POINTER;
    }
    let measurement = (!divergence_per_s.is_nan()).then_some(divergence_per_s);
    guarded(&mut handle.poisoned, || {
        // The acceleration is checked before the step, so that a refused
        // input changes nothing (a bad time is reported first, as before).
        if t_s.is_finite() && !accel_mps2.is_finite() {
            return ekf_status(EkfError::NonFiniteInput { accel_mps2 });
        }
        let stepped = handle
            .filter
            .step(t_s, measurement)
            .and_then(|step| handle.filter.hold_input(accel_mps2).map(|()| step));
        match stepped {
            Ok(step) => {
                // SAFETY: `out` is non-null and the caller guarantees it
                // is valid for writing one `LoomingEkfEstimate`.
                unsafe { out.write(LoomingEkfEstimate::new(t_s, step)) };
                LOOMING_OK
            }
            Err(error) => ekf_status(error),
        }
    })
}
