//! Tests of the filter: known trajectories, every guard against the
//! step-by-step reference implementation kept here, random runs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;
use approx::assert_relative_eq;

fn initial(height_m: f64, velocity_mps: f64) -> StateAndCovariance {
    StateAndCovariance {
        height_m,
        velocity_mps,
        covariance: Covariance2::diagonal(4.0, 1.0),
    }
}

#[test]
fn first_step_updates_without_prediction() {
    let mut ekf = DivergenceEkf::new(EkfConfig::default(), initial(2.0, 0.0)).unwrap();
    // A large acceleration on the first row must not move the state:
    // there is no interval to integrate it over.
    let out = ekf.step(10.0, 5.0, None).unwrap();
    assert_eq!(out.state, initial(2.0, 0.0));
    assert_eq!(out.innovation_per_s, None);
}

#[test]
fn prediction_holds_previous_acceleration_over_real_dt() {
    let config = EkfConfig {
        accel_noise_var: 0.5,
        ..EkfConfig::default()
    };
    let mut ekf = DivergenceEkf::new(config, initial(2.0, -0.5)).unwrap();
    ekf.step(1.0, 0.4, None).unwrap();
    // Input given at the second row applies only from then on.
    let out = ekf.step(1.3, -9.0, None).unwrap();
    let dt = 0.3;
    assert_relative_eq!(out.state.height_m, 2.0 - 0.5 * dt + 0.5 * 0.4 * dt * dt);
    assert_relative_eq!(out.state.velocity_mps, -0.5 + 0.4 * dt);
    let p = out.state.covariance;
    assert_relative_eq!(p.var_height, 4.0 + dt * dt * 1.0 + 0.5 * dt.powi(4) / 4.0);
    assert_relative_eq!(p.cov_height_velocity, dt * 1.0 + 0.5 * dt.powi(3) / 2.0);
    assert_relative_eq!(p.var_velocity, 1.0 + 0.5 * dt * dt);
}

#[test]
fn update_moves_prediction_towards_measurement() {
    let mut ekf = DivergenceEkf::new(EkfConfig::default(), initial(2.0, 0.0)).unwrap();
    let out = ekf.step(0.0, 0.0, Some(-0.2)).unwrap();
    let innovation = out.innovation_per_s.unwrap();
    assert_relative_eq!(innovation, -0.2);
    assert!(out.state.divergence_per_s() < 0.0);
    assert!(out.state.divergence_per_s() > -0.2);
    assert!(out.state.covariance.is_positive_definite());
    assert!(out.state.covariance.var_velocity < 1.0);
}

#[test]
fn refused_steps_leave_the_filter_unchanged() {
    let mut ekf = DivergenceEkf::new(EkfConfig::default(), initial(2.0, -0.3)).unwrap();
    ekf.step(0.0, 0.0, Some(-0.15)).unwrap();
    let before = ekf.clone();
    assert!(matches!(
        ekf.step(0.0, 0.0, None),
        Err(EkfError::NonIncreasingTime { .. })
    ));
    assert!(matches!(
        ekf.step(f64::NAN, 0.0, None),
        Err(EkfError::NonFiniteTime { .. })
    ));
    assert!(matches!(
        ekf.step(0.1, f64::INFINITY, None),
        Err(EkfError::NonFiniteInput { .. })
    ));
    assert!(matches!(
        ekf.step(0.1, 0.0, Some(f64::NAN)),
        Err(EkfError::NonFiniteMeasurement { .. })
    ));
    // Predicting 10 s at −0.3 m/s from 2 m goes below the ground.
    assert!(matches!(
        ekf.step(10.0, 0.0, None),
        Err(EkfError::HeightNotPositive { .. })
    ));
    assert_eq!(ekf, before);
}

/// The step as it was before the fast path (checks interleaved with
/// the math, Joseph form as three matrix products), kept as the
/// reference for the order of the errors.
#[derive(Debug, Clone, PartialEq)]
struct Reference {
    config: EkfConfig,
    state: StateAndCovariance,
    last_t_s: Option<f64>,
    held_accel_mps2: f64,
}

impl Reference {
    fn new(config: EkfConfig, state: StateAndCovariance) -> Self {
        Self {
            config,
            state,
            last_t_s: None,
            held_accel_mps2: 0.0,
        }
    }

    fn step(&mut self, t_s: f64, accel: f64, d: Option<f64>) -> Result<StepOutput, EkfError> {
        check_step_inputs(t_s, accel, d)?;
        let floor = self.config.height_floor_m;
        let prior = match self.last_t_s {
            None => self.state,
            Some(previous_t_s) => {
                let dt = t_s - previous_t_s;
                if dt <= 0.0 {
                    return Err(EkfError::NonIncreasingTime { previous_t_s, t_s });
                }
                let StateAndCovariance {
                    height_m: z,
                    velocity_mps: v,
                    covariance: p,
                } = self.state;
                let (a, b, c) = (p.var_height, p.cov_height_velocity, p.var_velocity);
                let (dt2, q, mu) = (dt * dt, self.config.accel_noise_var, self.held_accel_mps2);
                StateAndCovariance {
                    height_m: guarded_height(floor, z + v * dt + 0.5 * mu * dt2)?,
                    velocity_mps: v + mu * dt,
                    covariance: Covariance2 {
                        var_height: a + 2.0 * dt * b + dt2 * c + q * 0.25 * dt2 * dt2,
                        cov_height_velocity: b + dt * c + q * 0.5 * dt2 * dt,
                        var_velocity: c + q * dt2,
                    },
                }
            }
        };
        let output = match d {
            None => StepOutput {
                state: StateAndCovariance {
                    covariance: prior.covariance.checked()?,
                    ..prior
                },
                innovation_per_s: None,
                innovation_var: None,
                accel_bias_mps2: None,
            },
            Some(d) => {
                let (z, v) = (prior.height_m, prior.velocity_mps);
                let p = prior.covariance.to_matrix();
                let r = self.config.divergence_noise_var;
                let h = [-v / (z * z), 1.0 / z];
                let p_ht = [
                    p[0][0] * h[0] + p[0][1] * h[1],
                    p[1][0] * h[0] + p[1][1] * h[1],
                ];
                let s = h[0] * p_ht[0] + h[1] * p_ht[1] + r;
                let k = [p_ht[0] / s, p_ht[1] / s];
                let e = d - v / z;
                let (z, v) = (z + k[0] * e, v + k[1] * e);
                let a = [
                    [1.0 - k[0] * h[0], -k[0] * h[1]],
                    [-k[1] * h[0], 1.0 - k[1] * h[1]],
                ];
                let ap = [
                    [
                        a[0][0] * p[0][0] + a[0][1] * p[1][0],
                        a[0][0] * p[0][1] + a[0][1] * p[1][1],
                    ],
                    [
                        a[1][0] * p[0][0] + a[1][1] * p[1][0],
                        a[1][0] * p[0][1] + a[1][1] * p[1][1],
                    ],
                ];
                let mut joseph = [[0.0; 2]; 2];
                for i in 0..2 {
                    for j in 0..2 {
                        joseph[i][j] = ap[i][0] * a[j][0] + ap[i][1] * a[j][1] + k[i] * r * k[j];
                    }
                }
                let covariance = Covariance2::from_matrix_symmetrised(joseph).checked()?;
                if !(z.is_finite() && v.is_finite()) {
                    return Err(EkfError::HeightNotPositive { height_m: z });
                }
                StepOutput {
                    state: StateAndCovariance {
                        height_m: guarded_height(floor, z)?,
                        velocity_mps: v,
                        covariance,
                    },
                    innovation_per_s: Some(e),
                    innovation_var: Some(s),
                    accel_bias_mps2: None,
                }
            }
        };
        self.state = output.state;
        self.last_t_s = Some(t_s);
        self.held_accel_mps2 = accel;
        Ok(output)
    }
}

/// Equal, or both NaN, or within 1e-9 relative.
fn near(a: f64, b: f64) -> bool {
    (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

fn same_state(a: &StateAndCovariance, b: &StateAndCovariance) -> bool {
    near(a.height_m, b.height_m)
        && near(a.velocity_mps, b.velocity_mps)
        && near(a.covariance.var_height, b.covariance.var_height)
        && near(
            a.covariance.cov_height_velocity,
            b.covariance.cov_height_velocity,
        )
        && near(a.covariance.var_velocity, b.covariance.var_velocity)
}

/// Same error variant with the same payload (to rounding).
fn same_error(a: &EkfError, b: &EkfError) -> bool {
    use EkfError::*;
    match (*a, *b) {
        (NonFiniteTime { t_s: x }, NonFiniteTime { t_s: y }) => near(x, y),
        (
            NonIncreasingTime {
                previous_t_s: p,
                t_s: x,
            },
            NonIncreasingTime {
                previous_t_s: q,
                t_s: y,
            },
        ) => near(p, q) && near(x, y),
        (NonFiniteInput { accel_mps2: x }, NonFiniteInput { accel_mps2: y }) => near(x, y),
        (
            NonFiniteMeasurement {
                divergence_per_s: x,
            },
            NonFiniteMeasurement {
                divergence_per_s: y,
            },
        ) => near(x, y),
        (HeightNotPositive { height_m: x }, HeightNotPositive { height_m: y }) => near(x, y),
        (
            CovarianceNotPositiveDefinite {
                var_height: a0,
                cov_height_velocity: a1,
                var_velocity: a2,
            },
            CovarianceNotPositiveDefinite {
                var_height: b0,
                cov_height_velocity: b1,
                var_velocity: b2,
            },
        ) => near(a0, b0) && near(a1, b1) && near(a2, b2),
        _ => false,
    }
}

/// One step's arguments: time, acceleration, divergence.
type Row = (f64, f64, Option<f64>);

/// Runs `steps` on the filter and on the reference; every result must
/// agree (same error, or outputs within 1e-9), and a refused step must
/// leave the filter exactly as it was. Returns the last result.
fn agree(
    config: EkfConfig,
    initial: StateAndCovariance,
    steps: &[Row],
) -> Result<StepOutput, EkfError> {
    let mut ekf = DivergenceEkf::new(config, initial).unwrap();
    let mut reference = Reference::new(config, initial);
    let mut last = Err(EkfError::NonFiniteTime { t_s: f64::NAN });
    for &(t_s, accel, d) in steps {
        let before = ekf.clone();
        let got = ekf.step(t_s, accel, d);
        let want = reference.step(t_s, accel, d);
        match (&got, &want) {
            (Ok(g), Ok(w)) => {
                assert!(same_state(&g.state, &w.state), "{g:?} vs {w:?}");
                assert_eq!(g.innovation_per_s.is_some(), w.innovation_per_s.is_some());
                if let (Some(x), Some(y)) = (g.innovation_per_s, w.innovation_per_s) {
                    // A difference of near-equal numbers: compare to D.
                    assert!(
                        (x - y).abs() <= 1e-9 * d.unwrap().abs().max(x.abs()),
                        "{x} vs {y}"
                    );
                }
                assert!(near(
                    g.innovation_var.unwrap_or(0.0),
                    w.innovation_var.unwrap_or(0.0)
                ));
                assert!(same_state(&ekf.state(), &reference.state));
            }
            (Err(g), Err(w)) => {
                assert!(same_error(g, w), "step {t_s} {accel} {d:?}: {g:?} vs {w:?}");
                assert_eq!(ekf, before, "a refused step changed the filter");
            }
            _ => panic!("step {t_s} {accel} {d:?}: {got:?} vs {want:?}"),
        }
        last = got;
    }
    last
}

#[test]
fn errors_and_their_order_match_the_reference() {
    use EkfError::*;
    let (nan, inf) = (f64::NAN, f64::INFINITY);
    let no_floor = EkfConfig::default();
    let floor = EkfConfig {
        height_floor_m: Some(0.05),
        ..EkfConfig::default()
    };
    let start = initial(2.0, -0.3);
    let warm = (0.0, 0.0, Some(-0.15));
    // (config, bad step after `warm`, expected error variant).
    let cases: &[(EkfConfig, Row, &str)] = &[
        // Inputs first, in the order time, input, measurement, even when
        // the time also does not increase.
        (no_floor, (nan, nan, Some(nan)), "NonFiniteTime"),
        (no_floor, (inf, 0.0, None), "NonFiniteTime"),
        (no_floor, (-inf, 0.0, Some(0.1)), "NonFiniteTime"),
        (no_floor, (-1.0, nan, Some(nan)), "NonFiniteInput"),
        (no_floor, (0.1, -inf, None), "NonFiniteInput"),
        (no_floor, (-1.0, 0.0, Some(nan)), "NonFiniteMeasurement"),
        (no_floor, (0.1, 0.0, Some(inf)), "NonFiniteMeasurement"),
        (floor, (0.1, 0.0, Some(-inf)), "NonFiniteMeasurement"),
        // Then the time, before the prediction it would give.
        (no_floor, (0.0, 0.0, None), "NonIncreasingTime"),
        (no_floor, (-5.0, 0.0, Some(0.1)), "NonIncreasingTime"),
        (floor, (-0.0, 0.0, Some(0.1)), "NonIncreasingTime"),
        // Then the predicted height (10 s at −0.3 m/s from 2 m), with
        // or without a measurement.
        (no_floor, (10.0, 0.0, None), "HeightNotPositive"),
        (no_floor, (10.0, 0.0, Some(-0.1)), "HeightNotPositive"),
        // A NaN predicted height (dt² overflows, 0·∞): refused without
        // a floor, floored with one, and then the covariance fails.
        (no_floor, (1e300, 0.0, None), "HeightNotPositive"),
        (floor, (1e300, 0.0, None), "CovarianceNotPositiveDefinite"),
        (
            floor,
            (1e300, 0.0, Some(-0.1)),
            "CovarianceNotPositiveDefinite",
        ),
        // A posterior height below zero.
        (no_floor, (0.05, 0.0, Some(-40.0)), "HeightNotPositive"),
    ];
    for &(config, bad, expected) in cases {
        let result = agree(config, start, &[warm, bad]);
        let error = result.expect_err(expected);
        assert!(
            format!("{error:?}").starts_with(expected),
            "{bad:?}: {error:?}"
        );
    }
    // A finite covariance but a posterior state that overflows (a
    // large velocity variance, so that |K| > 1).
    let uncertain = StateAndCovariance {
        covariance: Covariance2::diagonal(4.0, 100.0),
        ..start
    };
    for config in [no_floor, floor] {
        for d in [f64::MAX, -f64::MAX] {
            let result = agree(config, uncertain, &[(0.0, 0.0, Some(d))]);
            assert!(
                matches!(result, Err(HeightNotPositive { .. })),
                "{d}: {result:?}"
            );
        }
    }
    // An updated height that overflows to −∞ while the velocity stays
    // finite (|K_0| > 2, |K_1| < 1): refused even with a floor, which
    // would otherwise turn −∞ into a finite height.
    let skewed = StateAndCovariance {
        height_m: 0.5,
        velocity_mps: 0.0,
        covariance: Covariance2 {
            var_height: 100.0,
            cov_height_velocity: 1.0,
            var_velocity: 0.2,
        },
    };
    let result = agree(floor, skewed, &[(0.0, 0.0, Some(-1e308))]);
    assert!(
        matches!(result, Err(HeightNotPositive { height_m }) if height_m == f64::NEG_INFINITY),
        "{result:?}"
    );
    // Where the floor clamps instead, both accept.
    for bad in [
        (10.0, 0.0, None),
        (10.0, 0.0, Some(-0.1)),
        (0.05, 0.0, Some(-40.0)),
    ] {
        let out = agree(floor, start, &[warm, bad]).unwrap();
        assert!(out.state.height_m >= 0.05, "{bad:?}: {out:?}");
    }
    // Before the first step there is no time to compare with, and the
    // state is used as it is (even below the floor).
    let low = initial(0.01, 0.0);
    let out = agree(floor, low, &[(-3.0, 1.0, None)]).unwrap();
    assert_eq!(out.state, low);
    assert!(agree(floor, low, &[(-3.0, 1.0, Some(0.0))]).is_ok());
    assert!(matches!(
        agree(no_floor, start, &[(nan, 0.0, None)]),
        Err(NonFiniteTime { .. })
    ));
}

#[test]
fn a_valid_step_the_fast_test_doubts_is_accepted() {
    // det = 1e400 overflows to ∞: the fast test refuses it, the
    // diagnosis finds the covariance positive definite after all (all
    // entries finite, det > 0), as the reference does.
    let huge = StateAndCovariance {
        covariance: Covariance2::diagonal(1e200, 1e200),
        ..initial(2.0, -0.3)
    };
    let out = agree(EkfConfig::default(), huge, &[(0.0, 0.0, None)]).unwrap();
    assert!(out.state.covariance.determinant().is_infinite());
}

#[test]
fn agrees_with_the_reference_over_a_long_random_run() {
    let config = EkfConfig {
        accel_noise_var: 1e-3,
        divergence_noise_var: 1e-5,
        height_floor_m: Some(0.05),
    };
    let mut noise = crate::rng::SplitMix64::new(11);
    let mut steps = std::vec::Vec::new();
    let mut t_s = 0.0;
    for k in 0..3000 {
        let accel = 0.3 * (k as f64 * 0.01).sin();
        let d = (k % 13 != 0).then(|| -0.1 + 0.05 * noise.next_gaussian());
        steps.push((t_s, accel, d));
        t_s += 0.02 + 0.03 * noise.next_f64();
    }
    // `agree` compares every step at 1e-9.
    agree(config, initial(5.0, -0.2), &steps).unwrap();
}

#[test]
fn fast_covariance_test_implies_positive_definite() {
    let values = [
        f64::NEG_INFINITY,
        -f64::MAX,
        -1.0,
        -f64::MIN_POSITIVE,
        -0.0,
        0.0,
        f64::MIN_POSITIVE * 1e-10,
        f64::MIN_POSITIVE,
        1e-200,
        0.5,
        1.0,
        2.0,
        1e154,
        1e200,
        f64::MAX,
        f64::INFINITY,
        f64::NAN,
    ];
    for var_height in values {
        for cov_height_velocity in values {
            for var_velocity in values {
                let c = Covariance2 {
                    var_height,
                    cov_height_velocity,
                    var_velocity,
                };
                let det = c.determinant();
                // The test of `DivergenceEkf::step`.
                let fast = var_height > 0.0 && det > 0.0 && det * 0.0 == 0.0;
                if fast {
                    assert!(c.is_positive_definite(), "{c:?}");
                }
            }
        }
    }
}

#[test]
fn height_floor_clamps_instead_of_failing() {
    let config = EkfConfig {
        height_floor_m: Some(0.05),
        ..EkfConfig::default()
    };
    let mut ekf = DivergenceEkf::new(config, initial(2.0, -0.3)).unwrap();
    ekf.step(0.0, 0.0, None).unwrap();
    let out = ekf.step(10.0, 0.0, None).unwrap();
    assert_eq!(out.state.height_m, 0.05);
}

#[test]
fn invalid_configuration_is_refused() {
    let bad_r = EkfConfig {
        divergence_noise_var: 0.0,
        ..EkfConfig::default()
    };
    assert!(matches!(
        DivergenceEkf::new(bad_r, initial(2.0, 0.0)),
        Err(EkfError::InvalidConfig { .. })
    ));
    assert!(matches!(
        DivergenceEkf::new(EkfConfig::default(), initial(-1.0, 0.0)),
        Err(EkfError::HeightNotPositive { .. })
    ));
    let singular = StateAndCovariance {
        covariance: Covariance2 {
            var_height: 1.0,
            cov_height_velocity: 1.0,
            var_velocity: 1.0,
        },
        ..initial(2.0, 0.0)
    };
    assert!(matches!(
        DivergenceEkf::new(EkfConfig::default(), singular),
        Err(EkfError::CovarianceNotPositiveDefinite { .. })
    ));
}
