//! The flight loop through the C API: a landing on a simulated vertical
//! double integrator, the same as the Rust `Autopilot` bit for bit, and the
//! refusals.
#![allow(unsafe_code, clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::ptr;

use looming_core::control::PiGains;
use looming_core::estimation::{Estimator, EstimatorConfig};
use looming_core::flight::{Autopilot, LoopConfig};
use looming_core::landing::{Lander, LandingConfig, LandingStrategy, TouchdownConfig};
use looming_core::model::DoubleIntegrator;
use looming_ffi::*;

/// The Rust loop that `LoomingAutopilotConfig::default()` describes.
fn rust_autopilot(config: &LoomingAutopilotConfig) -> Autopilot<Lander> {
    let estimator = Estimator::new(&EstimatorConfig {
        height_m: config.height0_m,
        velocity_mps: config.velocity0_mps,
        var_height: config.var_height0,
        var_velocity: config.var_velocity0,
        accel_noise_var: config.ekf.accel_noise_var,
        divergence_noise_var: config.ekf.divergence_noise_var,
        height_floor_m: None,
        ..EstimatorConfig::default()
    })
    .unwrap();
    let lander = Lander::new(LandingConfig {
        strategy: LandingStrategy::ConstantDivergence {
            setpoint_per_s: config.setpoint_per_s,
            gains: PiGains {
                kp: config.divergence_kp,
                ki: config.divergence_ki,
            },
        },
        touchdown: Some(TouchdownConfig::default()),
        accel_limit_mps2: config.accel_limit_mps2,
        dither: None,
    });
    Autopilot::new(
        estimator,
        lander,
        LoopConfig {
            low_pass_time_constant_s: config.low_pass_time_constant_s,
            first_step_s: config.first_step_s,
        },
    )
    .unwrap()
}

#[test]
fn lands_like_the_rust_loop_bit_for_bit() {
    let mut config = LoomingAutopilotConfig::default();
    assert_eq!(
        unsafe { looming_autopilot_config_default(&mut config) },
        LOOMING_OK
    );
    config.ekf.height_floor_m = f64::NAN;
    let handle = unsafe { looming_autopilot_new(&config) };
    assert!(!handle.is_null());
    let mut rust = rust_autopilot(&config);
    let mut vehicle = DoubleIntegrator::new(2.0, 0.0);
    let dt_s = config.first_step_s;
    let mut phases = Vec::new();
    for k in 0..600 {
        let t_s = f64::from(k) * dt_s;
        let divergence = vehicle.divergence_per_s();
        let mut out = std::mem::MaybeUninit::<LoomingCommand>::uninit();
        let status =
            unsafe { looming_autopilot_on_sample(handle, t_s, divergence, out.as_mut_ptr()) };
        assert_eq!(status, LOOMING_OK, "t = {t_s}");
        let out = unsafe { out.assume_init() };
        let step = rust.on_sample(t_s, Some(divergence)).unwrap();
        assert_eq!(out.accel_mps2.to_bits(), step.command.accel_mps2.to_bits());
        assert_eq!(
            out.height_m.to_bits(),
            step.estimate.state.height_m.to_bits()
        );
        phases.push(out.phase);
        vehicle.step(out.accel_mps2, dt_s);
        if vehicle.height_m <= 0.0 {
            break;
        }
    }
    assert!(vehicle.height_m <= 0.0, "no touchdown");
    assert!(
        -vehicle.velocity_mps < 0.5,
        "touchdown at {}",
        -vehicle.velocity_mps
    );
    assert_eq!(phases.first(), Some(&LOOMING_PHASE_CONSTANT_DIVERGENCE));
    assert!(phases.contains(&LOOMING_PHASE_TOUCHDOWN));
    unsafe { looming_autopilot_free(handle) };
}

#[test]
fn refuses_null_pointers_bad_settings_and_bad_samples() {
    unsafe {
        assert_eq!(
            looming_autopilot_config_default(ptr::null_mut()),
            LOOMING_ERR_NULL_POINTER
        );
        looming_autopilot_free(ptr::null_mut());
        for config in [
            LoomingAutopilotConfig {
                strategy: 7,
                ..Default::default()
            },
            LoomingAutopilotConfig {
                height0_m: -1.0,
                ..Default::default()
            },
            LoomingAutopilotConfig {
                first_step_s: 0.0,
                ..Default::default()
            },
            LoomingAutopilotConfig {
                accel_limit_mps2: f64::NAN,
                ..Default::default()
            },
        ] {
            assert!(looming_autopilot_new(&config).is_null());
        }

        let handle = looming_autopilot_new(ptr::null());
        assert!(!handle.is_null());
        let mut out = std::mem::MaybeUninit::<LoomingCommand>::uninit();
        assert_eq!(
            looming_autopilot_on_sample(ptr::null_mut(), 0.0, -0.1, out.as_mut_ptr()),
            LOOMING_ERR_NULL_POINTER
        );
        assert_eq!(
            looming_autopilot_on_sample(handle, 0.0, -0.1, ptr::null_mut()),
            LOOMING_ERR_NULL_POINTER
        );
        assert_eq!(
            looming_autopilot_on_sample(handle, f64::NAN, -0.1, out.as_mut_ptr()),
            LOOMING_ERR_INVALID_ARGUMENT
        );
        assert_eq!(
            looming_autopilot_on_sample(handle, 1.0, -0.1, out.as_mut_ptr()),
            LOOMING_OK
        );
        assert_eq!(
            looming_autopilot_on_sample(handle, 1.0, -0.1, out.as_mut_ptr()),
            LOOMING_ERR_NON_INCREASING_TIME
        );
        // No measurement: NaN, and the loop keeps flying.
        assert_eq!(
            looming_autopilot_on_sample(handle, 1.1, f64::NAN, out.as_mut_ptr()),
            LOOMING_OK
        );
        assert!(out.assume_init().divergence_per_s.is_nan());
        looming_autopilot_free(handle);
    }
}
