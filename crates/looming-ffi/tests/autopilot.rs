//! The flight loop through the C API: a landing on a simulated vertical
//! double integrator, the same as the Rust `Autopilot` bit for bit, and the
//! refusals.
#![allow(
    unsafe_code,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    missing_docs
)]

use std::ptr;

use looming_core::control::{HeightGains, PiGains};
use looming_core::estimation::{Estimator, EstimatorConfig};
use looming_core::flight::{Autopilot, LoopConfig};
use looming_core::landing::{Lander, LandingConfig, LandingStrategy, TouchdownConfig};
use looming_core::model::DoubleIntegrator;
use looming_ffi::*;

/// The Rust loop that `config` describes, written out field by field.
fn rust_autopilot(config: &LoomingAutopilotConfig) -> Autopilot<Lander> {
    let estimator = Estimator::new(&EstimatorConfig {
        height_m: config.height0_m,
        velocity_mps: config.velocity0_mps,
        var_height: config.var_height0,
        var_velocity: config.var_velocity0,
        accel_noise_var: config.ekf.accel_noise_var,
        divergence_noise_var: config.ekf.divergence_noise_var,
        height_floor_m: (!config.ekf.height_floor_m.is_nan()).then_some(config.ekf.height_floor_m),
        ..EstimatorConfig::default()
    })
    .unwrap();
    let divergence_gains = PiGains {
        kp: config.divergence_kp,
        ki: config.divergence_ki,
    };
    let height_gains = HeightGains {
        kp: config.height_kp,
        ki: config.height_ki,
        kv: config.height_kv,
    };
    let strategy = match config.strategy {
        LOOMING_STRATEGY_CONSTANT_DIVERGENCE => LandingStrategy::ConstantDivergence {
            setpoint_per_s: config.setpoint_per_s,
            gains: divergence_gains,
        },
        LOOMING_STRATEGY_EXCITATION_START => LandingStrategy::ExcitationStart {
            block_accel_mps2: config.block_accel_mps2,
            block_duration_s: config.block_duration_s,
            doublet: config.doublet != 0,
            ramp_velocity_mps: config.ramp_velocity_mps,
            gains: height_gains,
        },
        LOOMING_STRATEGY_DIVERGENCE_START => LandingStrategy::DivergenceStart {
            setpoint_per_s: config.setpoint_per_s,
            divergence_gains,
            duration_s: config.divergence_duration_s,
            gains: height_gains,
        },
        other => panic!("strategy {other}"),
    };
    let lander = Lander::new(LandingConfig {
        strategy,
        touchdown: Some(TouchdownConfig {
            height_m: config.touchdown_height_m,
            velocity_mps: config.touchdown_velocity_mps,
            velocity_gain_per_s: config.touchdown_velocity_gain_per_s,
            trim_decrease_rate_mps3: config.touchdown_trim_decrease_rate_mps3,
        }),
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

/// Flies `config` through the C API and the Rust loop side by side on a
/// double integrator from 2 m; every command and height estimate must be
/// the same bits. Returns the phases the C loop reported.
fn fly_both(config: &LoomingAutopilotConfig, steps: u32) -> (Vec<u32>, DoubleIntegrator) {
    let handle = unsafe { looming_autopilot_new(config) };
    assert!(!handle.is_null());
    let mut rust = rust_autopilot(config);
    let mut vehicle = DoubleIntegrator::new(2.0, 0.0);
    let dt_s = config.first_step_s;
    let mut phases = Vec::new();
    for k in 0..steps {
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
        assert_eq!(
            out.velocity_mps.to_bits(),
            step.estimate.state.velocity_mps.to_bits()
        );
        phases.push(out.phase);
        vehicle.step(out.accel_mps2, dt_s);
        if vehicle.height_m <= 0.0 {
            break;
        }
    }
    unsafe { looming_autopilot_free(handle) };
    (phases, vehicle)
}

#[test]
fn lands_like_the_rust_loop_bit_for_bit() {
    let mut config = LoomingAutopilotConfig::default();
    assert_eq!(
        unsafe { looming_autopilot_config_default(&mut config) },
        LOOMING_OK
    );
    config.ekf.height_floor_m = f64::NAN;
    let (phases, vehicle) = fly_both(&config, 600);
    assert!(vehicle.height_m <= 0.0, "no touchdown");
    assert!(
        -vehicle.velocity_mps < 0.5,
        "touchdown at {}",
        -vehicle.velocity_mps
    );
    assert_eq!(phases.first(), Some(&LOOMING_PHASE_CONSTANT_DIVERGENCE));
    assert!(phases.contains(&LOOMING_PHASE_TOUCHDOWN));
}

/// Every strategy, with every estimator setting away from its default:
/// the C loop is the Rust loop bit for bit.
#[test]
fn every_strategy_and_estimator_setting_reaches_the_rust_loop() {
    let mut base = LoomingAutopilotConfig::default();
    unsafe { looming_autopilot_config_default(&mut base) };
    base.velocity0_mps = -0.05;
    base.var_velocity0 = 0.5;
    base.ekf.accel_noise_var = 0.02;
    base.ekf.divergence_noise_var = 2e-4;
    base.ekf.height_floor_m = 0.05;
    for (strategy, doublet) in [
        (LOOMING_STRATEGY_CONSTANT_DIVERGENCE, 0),
        (LOOMING_STRATEGY_EXCITATION_START, 0),
        (LOOMING_STRATEGY_EXCITATION_START, 1),
        (LOOMING_STRATEGY_DIVERGENCE_START, 0),
    ] {
        let config = LoomingAutopilotConfig {
            strategy,
            doublet,
            ..base
        };
        let (phases, _) = fly_both(&config, 400);
        assert!(phases.len() > 100, "strategy {strategy}: {phases:?}");
    }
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
            LoomingAutopilotConfig {
                accel_limit_mps2: 0.0,
                ..Default::default()
            },
            LoomingAutopilotConfig {
                accel_limit_mps2: f64::INFINITY,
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
