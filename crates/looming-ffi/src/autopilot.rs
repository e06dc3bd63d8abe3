//! `looming_autopilot`: the on-board flight loop (`looming_core::flight::
//! Autopilot` with the landing state machine) behind an opaque handle.
//!
//! Call `looming_autopilot_on_sample` once per camera frame with the frame's
//! time and the raw divergence `looming_pipeline_process` measured (NaN =
//! none): the loop steps the EKF with it (not in the touchdown phase,
//! where vision is distrusted), low-passes it for the landing strategy,
//! runs the strategy and returns the
//! vertical acceleration command μ (m/s², > 0 up, gravity compensated) to
//! fly until the next frame, which it also holds as the EKF's input. Units
//! and signs: height m (> 0), velocity m/s (< 0 descending), divergence 1/s
//! (< 0 approaching), times s.

use core::ptr;

use looming_core::control::{HeightGains, PiGains};
use looming_core::estimation::{Estimator, EstimatorConfig};
use looming_core::flight::{Autopilot, FlightError, LoopConfig};
use looming_core::landing::{Lander, LandingConfig, LandingStrategy, Phase, TouchdownConfig};

use crate::ekf::{LoomingEkfConfig, ekf_status};
use crate::guard::{guarded, guarded_new};
use crate::status::{LOOMING_ERR_INVALID_ARGUMENT, LOOMING_ERR_NULL_POINTER, LOOMING_OK};

/// `strategy`: PI on the measured divergence for the whole landing.
pub const LOOMING_STRATEGY_CONSTANT_DIVERGENCE: u32 = 0;
/// `strategy`: a block input, then the height controller on a ramp.
pub const LOOMING_STRATEGY_EXCITATION_START: u32 = 1;
/// `strategy`: constant divergence for `duration_s`, then the height
/// controller on a constant-divergence profile from the estimates.
pub const LOOMING_STRATEGY_DIVERGENCE_START: u32 = 2;

/// `phase` of a command: the start-up block input.
pub const LOOMING_PHASE_EXCITATION: u32 = 0;
/// `phase`: tracking a constant divergence on the measurement.
pub const LOOMING_PHASE_CONSTANT_DIVERGENCE: u32 = 1;
/// `phase`: tracking a height profile on the EKF estimates.
pub const LOOMING_PHASE_TRACK_PROFILE: u32 = 2;
/// `phase`: near the ground, damping and lowering the trim.
pub const LOOMING_PHASE_TOUCHDOWN: u32 = 3;
/// `phase`: hovering while the gain grows to the oscillation onset (a
/// gain strategy; not configurable through this API yet).
pub const LOOMING_PHASE_GAIN_RAMP: u32 = 4;
/// `phase`: hovering with a reduced gain after the onset.
pub const LOOMING_PHASE_HOVER: u32 = 5;

/// Everything a landing needs (see `looming_autopilot_config_default`).
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct LoomingAutopilotConfig {
    /// EKF tuning.
    pub ekf: LoomingEkfConfig,
    /// Initial height guess (m, > 0).
    pub height0_m: f64,
    /// Initial velocity guess (m/s).
    pub velocity0_mps: f64,
    /// Initial height variance (m², > 0).
    pub var_height0: f64,
    /// Initial velocity variance (m²/s², > 0).
    pub var_velocity0: f64,
    /// One of `LOOMING_STRATEGY_*`.
    pub strategy: u32,
    /// Divergence set-point D* (1/s, < 0): constant divergence and
    /// divergence start.
    pub setpoint_per_s: f64,
    /// Proportional gain on the divergence error (m/s).
    pub divergence_kp: f64,
    /// Integral gain on the divergence error (m).
    pub divergence_ki: f64,
    /// Excitation start: block acceleration (m/s²).
    pub block_accel_mps2: f64,
    /// Excitation start: block duration (s, > 0).
    pub block_duration_s: f64,
    /// Excitation start: non-zero reverses the block for its second half.
    pub doublet: u8,
    /// Excitation start: ramp velocity (m/s, < 0).
    pub ramp_velocity_mps: f64,
    /// Divergence start: duration of the constant-divergence phase (s).
    pub divergence_duration_s: f64,
    /// Height controller: height error gain (1/s²).
    pub height_kp: f64,
    /// Height controller: height error integral gain (1/s³).
    pub height_ki: f64,
    /// Height controller: velocity error gain (1/s).
    pub height_kv: f64,
    /// Touchdown below this estimated height (m); NaN = no touchdown phase.
    pub touchdown_height_m: f64,
    /// Velocity the touchdown phase damps towards (m/s, ≤ 0).
    pub touchdown_velocity_mps: f64,
    /// Damping gain of the touchdown phase (1/s).
    pub touchdown_velocity_gain_per_s: f64,
    /// Rate at which the touchdown phase lowers the trim (m/s³).
    pub touchdown_trim_decrease_rate_mps3: f64,
    /// Command limit |μ| (m/s², > 0).
    pub accel_limit_mps2: f64,
    /// Low-pass time constant on the divergence the pilot flies on (s,
    /// ≥ 0; 0 = raw); the EKF always takes the raw divergence.
    pub low_pass_time_constant_s: f64,
    /// Control step of the first sample (s, > 0): the nominal frame period.
    pub first_step_s: f64,
}

impl Default for LoomingAutopilotConfig {
    /// A constant-divergence landing at D* = −0.3 1/s (kp 1.5 m/s, ki
    /// 0.2 m), the paper's touchdown below 0.2 m, |μ| ≤ 3 m/s², 0.03 s
    /// low-pass, 30 frames per second, the EKF started at 2 m.
    fn default() -> Self {
        let touchdown = TouchdownConfig::default();
        Self {
            ekf: LoomingEkfConfig::default(),
            height0_m: 2.0,
            velocity0_mps: 0.0,
            var_height0: 4.0,
            var_velocity0: 1.0,
            strategy: LOOMING_STRATEGY_CONSTANT_DIVERGENCE,
            setpoint_per_s: -0.3,
            divergence_kp: 1.5,
            divergence_ki: 0.2,
            block_accel_mps2: -0.6,
            block_duration_s: 1.0,
            doublet: 1,
            ramp_velocity_mps: -0.2,
            divergence_duration_s: 2.0,
            height_kp: 1.5,
            height_ki: 0.2,
            height_kv: 2.0,
            touchdown_height_m: touchdown.height_m,
            touchdown_velocity_mps: touchdown.velocity_mps,
            touchdown_velocity_gain_per_s: touchdown.velocity_gain_per_s,
            touchdown_trim_decrease_rate_mps3: touchdown.trim_decrease_rate_mps3,
            accel_limit_mps2: 3.0,
            low_pass_time_constant_s: looming_core::filter::DIVERGENCE_LOW_PASS_S,
            first_step_s: 1.0 / 30.0,
        }
    }
}

impl LoomingAutopilotConfig {
    /// The landing state machine, or `None` for an unknown strategy.
    fn lander(&self) -> Option<Lander> {
        let divergence_gains = PiGains {
            kp: self.divergence_kp,
            ki: self.divergence_ki,
        };
        let height_gains = HeightGains {
            kp: self.height_kp,
            ki: self.height_ki,
            kv: self.height_kv,
        };
        let strategy = match self.strategy {
            LOOMING_STRATEGY_CONSTANT_DIVERGENCE => LandingStrategy::ConstantDivergence {
                setpoint_per_s: self.setpoint_per_s,
                gains: divergence_gains,
            },
            LOOMING_STRATEGY_EXCITATION_START => LandingStrategy::ExcitationStart {
                block_accel_mps2: self.block_accel_mps2,
                block_duration_s: self.block_duration_s,
                doublet: self.doublet != 0,
                ramp_velocity_mps: self.ramp_velocity_mps,
                gains: height_gains,
            },
            LOOMING_STRATEGY_DIVERGENCE_START => LandingStrategy::DivergenceStart {
                setpoint_per_s: self.setpoint_per_s,
                divergence_gains,
                duration_s: self.divergence_duration_s,
                gains: height_gains,
            },
            _ => return None,
        };
        let touchdown = (!self.touchdown_height_m.is_nan()).then_some(TouchdownConfig {
            height_m: self.touchdown_height_m,
            velocity_mps: self.touchdown_velocity_mps,
            velocity_gain_per_s: self.touchdown_velocity_gain_per_s,
            trim_decrease_rate_mps3: self.touchdown_trim_decrease_rate_mps3,
        });
        let limit_ok = self.accel_limit_mps2.is_finite() && self.accel_limit_mps2 > 0.0;
        limit_ok.then(|| {
            Lander::new(LandingConfig {
                strategy,
                touchdown,
                accel_limit_mps2: self.accel_limit_mps2,
                dither: None,
            })
        })
    }

    fn estimator(&self) -> EstimatorConfig {
        let ekf = looming_core::estimation::EkfConfig::from(self.ekf);
        EstimatorConfig {
            height_m: self.height0_m,
            velocity_mps: self.velocity0_mps,
            var_height: self.var_height0,
            var_velocity: self.var_velocity0,
            accel_noise_var: ekf.accel_noise_var,
            divergence_noise_var: ekf.divergence_noise_var,
            height_floor_m: ekf.height_floor_m,
            ..EstimatorConfig::default()
        }
    }
}

/// What one `looming_autopilot_on_sample` decided.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct LoomingCommand {
    /// Acceleration command μ to fly until the next sample (m/s², > 0 up,
    /// gravity compensated).
    pub accel_mps2: f64,
    /// Height reference being tracked (m); NaN outside the profile phase.
    pub height_ref_m: f64,
    /// One of `LOOMING_PHASE_*`.
    pub phase: u32,
    /// Non-zero when the EKF used the sample's raw divergence.
    pub divergence_used: u8,
    /// The divergence after the loop's low-pass (1/s); NaN when none.
    pub divergence_per_s: f64,
    /// Height estimate (m).
    pub height_m: f64,
    /// Vertical velocity estimate (m/s).
    pub velocity_mps: f64,
    /// Variance of the height estimate (m²).
    pub var_height: f64,
    /// Variance of the velocity estimate (m²/s²).
    pub var_velocity: f64,
}

/// Opaque handle on the flight loop. Create with `looming_autopilot_new`,
/// release with `looming_autopilot_free`.
#[derive(Debug)]
pub struct LoomingAutopilot {
    autopilot: Autopilot<Lander>,
    poisoned: bool,
}

/// Writes the default landing (see `looming_autopilot_config`) to `*out`.
///
/// Returns `LOOMING_OK` or `LOOMING_ERR_NULL_POINTER`.
///
/// # Safety
///
/// `out` is NULL or valid for writing one `looming_autopilot_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_autopilot_config_default(out: *mut LoomingAutopilotConfig) -> i32 {
    if out.is_null() {
        return LOOMING_ERR_NULL_POINTER;
    }
    // SAFETY: `out` is non-null and the caller guarantees it is valid for
    // writing one `LoomingAutopilotConfig`.
    unsafe { out.write(LoomingAutopilotConfig::default()) };
    LOOMING_OK
}

/// A new flight loop for the landing `*config` (NULL = the defaults).
/// Returns NULL when a value is out of its domain or the strategy unknown.
/// Release it with `looming_autopilot_free`.
///
/// # Safety
///
/// `config` is NULL or valid for reading one `looming_autopilot_config`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_autopilot_new(
    config: *const LoomingAutopilotConfig,
) -> *mut LoomingAutopilot {
    // SAFETY: the caller passes NULL or a pointer valid for reading one
    // `LoomingAutopilotConfig`, which is `Copy`.
    let config = unsafe { config.as_ref() }.copied().unwrap_or_default();
    guarded_new(|| {
        let estimator = Estimator::new(&config.estimator()).ok()?;
        let loop_config = LoopConfig {
            low_pass_time_constant_s: config.low_pass_time_constant_s,
            first_step_s: config.first_step_s,
        };
        let autopilot = Autopilot::new(estimator, config.lander()?, loop_config).ok()?;
        Some(Box::new(LoomingAutopilot {
            autopilot,
            poisoned: false,
        }))
    })
    .map_or(ptr::null_mut(), Box::into_raw)
}

/// Releases a flight loop. NULL is allowed (nothing happens).
///
/// # Safety
///
/// `autopilot` is NULL or a handle from `looming_autopilot_new` not yet
/// freed; it must not be used afterwards.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_autopilot_free(autopilot: *mut LoomingAutopilot) {
    if autopilot.is_null() {
        return;
    }
    // SAFETY: a pointer from `Box::into_raw` in `looming_autopilot_new`
    // that has not been freed: a live, uniquely owned box.
    drop(unsafe { Box::from_raw(autopilot) });
}

/// One sample of the loop at `t_s` (s, strictly increasing) with the raw
/// divergence measured then (1/s; NaN = none, e.g. the pipeline's
/// `divergence_per_s`). Writes the command and the estimate to `*out`.
///
/// Returns `LOOMING_OK`; `LOOMING_ERR_NULL_POINTER`;
/// `LOOMING_ERR_INVALID_ARGUMENT` (a NaN or infinite time, an infinite
/// divergence, a controller input out of its domain);
/// `LOOMING_ERR_NON_INCREASING_TIME`; `LOOMING_ERR_ESTIMATE_DIVERGED`;
/// `LOOMING_ERR_PANIC`. An estimator error leaves the loop as it was.
///
/// # Safety
///
/// `autopilot` is NULL or a live handle, not used concurrently; `out` is
/// NULL or valid for writing one `looming_command`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn looming_autopilot_on_sample(
    autopilot: *mut LoomingAutopilot,
    t_s: f64,
    divergence_per_s: f64,
    out: *mut LoomingCommand,
) -> i32 {
    // SAFETY: the caller passes NULL or a live, unaliased handle.
    let Some(handle) = (unsafe { autopilot.as_mut() }) else {
        return LOOMING_ERR_NULL_POINTER;
    };
    if out.is_null() {
        return LOOMING_ERR_NULL_POINTER;
    }
    let measurement = (!divergence_per_s.is_nan()).then_some(divergence_per_s);
    guarded(&mut handle.poisoned, || {
        match handle.autopilot.on_sample(t_s, measurement) {
            Ok(step) => {
                let state = step.estimate.state;
                let command = LoomingCommand {
                    accel_mps2: step.command.accel_mps2,
                    height_ref_m: step.command.height_ref_m.unwrap_or(f64::NAN),
                    phase: phase_code(handle.autopilot.pilot().phase()),
                    divergence_used: u8::from(
                        step.divergence_used && step.divergence_per_s.is_some(),
                    ),
                    divergence_per_s: step.divergence_per_s.unwrap_or(f64::NAN),
                    height_m: state.height_m,
                    velocity_mps: state.velocity_mps,
                    var_height: state.covariance.var_height,
                    var_velocity: state.covariance.var_velocity,
                };
                // SAFETY: `out` is non-null and the caller guarantees it
                // is valid for writing one `LoomingCommand`.
                unsafe { out.write(command) };
                LOOMING_OK
            }
            Err(FlightError::Estimator { source, .. }) => ekf_status(source),
            Err(FlightError::Controller { .. } | FlightError::InvalidConfig { .. }) => {
                LOOMING_ERR_INVALID_ARGUMENT
            }
        }
    })
}

fn phase_code(phase: Phase) -> u32 {
    match phase {
        Phase::Excitation => LOOMING_PHASE_EXCITATION,
        Phase::ConstantDivergence => LOOMING_PHASE_CONSTANT_DIVERGENCE,
        Phase::TrackProfile => LOOMING_PHASE_TRACK_PROFILE,
        Phase::Touchdown => LOOMING_PHASE_TOUCHDOWN,
        Phase::GainRamp => LOOMING_PHASE_GAIN_RAMP,
        Phase::Hover => LOOMING_PHASE_HOVER,
    }
}
