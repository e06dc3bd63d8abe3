//! Property tests of the EKF: on any sequence of inputs it either refuses
//! a step with a typed error or produces a finite state with a symmetric
//! positive-definite covariance — never a NaN.
#![allow(clippy::unwrap_used)]

use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};
use proptest::prelude::*;

/// One random log row: time step, acceleration, optional divergence.
fn row() -> impl Strategy<Value = (f64, f64, Option<f64>)> {
    (
        1e-4..0.5f64,
        -5.0..5.0f64,
        prop_oneof![Just(None), (-3.0..3.0f64).prop_map(Some)],
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn covariance_stays_positive_definite_and_state_finite(
        height0 in 0.2..20.0f64,
        velocity0 in -3.0..3.0f64,
        var_height0 in 1e-4..100.0f64,
        var_velocity0 in 1e-4..10.0f64,
        q in 0.0..10.0f64,
        r in 1e-8..1.0f64,
        floor in prop_oneof![Just(None), Just(Some(0.05))],
        rows in proptest::collection::vec(row(), 1..300),
    ) {
        let config = EkfConfig { accel_noise_var: q, divergence_noise_var: r, height_floor_m: floor };
        let initial = StateAndCovariance {
            height_m: height0,
            velocity_mps: velocity0,
            covariance: Covariance2::diagonal(var_height0, var_velocity0),
        };
        let mut ekf = DivergenceEkf::new(config, initial).unwrap();
        let mut t_s = 0.0;
        for (dt_s, accel, divergence) in rows {
            t_s += dt_s;
            let before = ekf.clone();
            match ekf.step(t_s, divergence) {
                Ok(out) => {
                    ekf.hold_input(accel).unwrap();
                    let state = out.state;
                    prop_assert!(state.height_m.is_finite() && state.height_m > 0.0);
                    prop_assert!(state.velocity_mps.is_finite());
                    prop_assert!(state.covariance.is_positive_definite());
                    let m = state.covariance.to_matrix();
                    prop_assert_eq!(m[0][1], m[1][0]);
                    if let Some(innovation) = out.innovation_per_s {
                        prop_assert!(innovation.is_finite());
                    }
                }
                Err(_) => {
                    // A refused step changes nothing; the run ends here as
                    // a user's would (they must reset).
                    prop_assert_eq!(&ekf, &before);
                    break;
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn bias_filter_covariance_stays_positive_definite_and_state_finite(
        height0 in 0.2..20.0f64,
        velocity0 in -3.0..3.0f64,
        q in 0.0..10.0f64,
        r in 1e-8..1.0f64,
        var_bias0 in 1e-6..1.0f64,
        bias_noise_density in 0.0..1e-2f64,
        rows in proptest::collection::vec(row(), 1..300),
    ) {
        use looming_core::estimation::{BiasConfig, BiasEkf};
        let config = EkfConfig { accel_noise_var: q, divergence_noise_var: r, height_floor_m: Some(0.05) };
        let initial = StateAndCovariance {
            height_m: height0,
            velocity_mps: velocity0,
            covariance: Covariance2::diagonal(1.0, 1.0),
        };
        let bias = BiasConfig { bias0_mps2: 0.0, var_bias0, bias_noise_density };
        let mut ekf = BiasEkf::new(config, bias, initial).unwrap();
        let mut t_s = 0.0;
        for (dt_s, accel, divergence) in rows {
            t_s += dt_s;
            let before = ekf.clone();
            match ekf.step(t_s, divergence) {
                Ok(out) => {
                    ekf.hold_input(accel).unwrap();
                    prop_assert!(out.state.height_m.is_finite() && out.state.height_m > 0.0);
                    prop_assert!(out.state.velocity_mps.is_finite());
                    prop_assert!(out.state.covariance.is_positive_definite());
                    let (bias, var_bias) = ekf.accel_bias();
                    prop_assert!(bias.is_finite() && var_bias > 0.0);
                }
                Err(_) => {
                    prop_assert_eq!(&ekf, &before);
                    break;
                }
            }
        }
    }
}
