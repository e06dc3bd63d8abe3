//! Tests of the filter: known trajectories, every guard against a
//! textbook reference written with nalgebra matrices, random runs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;
use approx::assert_relative_eq;
use nalgebra::{Matrix2, RowVector2, Vector2};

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
    ekf.hold_input(5.0).unwrap();
    let out = ekf.step(10.0, None).unwrap();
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
    ekf.step(1.0, None).unwrap();
    ekf.hold_input(0.4).unwrap();
    let out = ekf.step(1.3, None).unwrap();
    // Input held at the second row applies only from then on.
    ekf.hold_input(-9.0).unwrap();
    assert_eq!(ekf.state(), out.state);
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
    let out = ekf.step(0.0, Some(-0.2)).unwrap();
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
    ekf.step(0.0, Some(-0.15)).unwrap();
    let before = ekf.clone();
    assert!(matches!(
        ekf.step(0.0, None),
        Err(EkfError::NonIncreasingTime { .. })
    ));
    assert!(matches!(
        ekf.step(f64::NAN, None),
        Err(EkfError::NonFiniteTime { .. })
    ));
    assert!(matches!(
        ekf.hold_input(f64::INFINITY),
        Err(EkfError::NonFiniteInput { .. })
    ));
    assert!(matches!(
        ekf.step(0.1, Some(f64::NAN)),
        Err(EkfError::NonFiniteMeasurement { .. })
    ));
    // Predicting 10 s at −0.3 m/s from 2 m goes below the ground.
    assert!(matches!(
        ekf.step(10.0, None),
        Err(EkfError::HeightNotPositive { .. })
    ));
    assert_eq!(ekf, before);
}

/// The textbook filter with nalgebra matrices (Φ P Φᵀ + Γ q Γᵀ, K = P Hᵀ
/// S⁻¹, the Joseph form as matrix products): an independent reference for
/// the values and the order of the errors.
#[derive(Debug, Clone, PartialEq)]
struct Reference {
    config: EkfConfig,
    x: Vector2<f64>,
    p: Matrix2<f64>,
    last_t_s: Option<f64>,
    held_accel_mps2: f64,
}

impl Reference {
    fn new(config: EkfConfig, state: StateAndCovariance) -> Self {
        let c = state.covariance;
        Self {
            config,
            x: Vector2::new(state.height_m, state.velocity_mps),
            p: Matrix2::new(
                c.var_height,
                c.cov_height_velocity,
                c.cov_height_velocity,
                c.var_velocity,
            ),
            last_t_s: None,
            held_accel_mps2: 0.0,
        }
    }

    fn state(&self) -> StateAndCovariance {
        StateAndCovariance {
            height_m: self.x[0],
            velocity_mps: self.x[1],
            covariance: Covariance2::from_matrix_symmetrised([
                [self.p[(0, 0)], self.p[(0, 1)]],
                [self.p[(1, 0)], self.p[(1, 1)]],
            ]),
        }
    }

    fn checked(p: &Matrix2<f64>) -> Result<(), EkfError> {
        Covariance2::from_matrix_symmetrised([[p[(0, 0)], p[(0, 1)]], [p[(1, 0)], p[(1, 1)]]])
            .checked()
            .map(|_| ())
    }

    fn step(&mut self, t_s: f64, d: Option<f64>) -> Result<StepOutput, EkfError> {
        check_step_inputs(t_s, d)?;
        let floor = self.config.height_floor_m;
        let (mut x, mut p) = (self.x, self.p);
        if let Some(previous_t_s) = self.last_t_s {
            let dt = t_s - previous_t_s;
            if dt <= 0.0 {
                return Err(EkfError::NonIncreasingTime { previous_t_s, t_s });
            }
            let phi = Matrix2::new(1.0, dt, 0.0, 1.0);
            let gamma = Vector2::new(0.5 * dt * dt, dt);
            x = phi * x + gamma * self.held_accel_mps2;
            p = phi * p * phi.transpose() + gamma * self.config.accel_noise_var * gamma.transpose();
            x[0] = guarded_height(floor, x[0])?;
        }
        let (mut innovation_per_s, mut innovation_var) = (None, None);
        match d {
            None => Self::checked(&p)?,
            Some(d) => {
                let (z, v) = (x[0], x[1]);
                let r = self.config.divergence_noise_var;
                let h = RowVector2::new(-v / (z * z), 1.0 / z);
                let s = (h * p * h.transpose())[(0, 0)] + r;
                let k = p * h.transpose() / s;
                let e = d - v / z;
                x += k * e;
                let a = Matrix2::identity() - k * h;
                p = a * p * a.transpose() + k * r * k.transpose();
                Self::checked(&p)?;
                if !(x[0].is_finite() && x[1].is_finite()) {
                    return Err(EkfError::StateNotFinite {
                        height_m: x[0],
                        velocity_mps: x[1],
                    });
                }
                x[0] = guarded_height(floor, x[0])?;
                innovation_per_s = Some(e);
                innovation_var = Some(s);
            }
        }
        self.x = x;
        self.p = p;
        self.last_t_s = Some(t_s);
        Ok(StepOutput {
            state: self.state(),
            innovation_per_s,
            innovation_var,
        })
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
            StateNotFinite {
                height_m: x,
                velocity_mps: u,
            },
            StateNotFinite {
                height_m: y,
                velocity_mps: w,
            },
        ) => near(x, y) && near(u, w),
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

/// One log row: time, divergence, then the acceleration held from then on.
type Row = (f64, Option<f64>, f64);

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
    for &(t_s, d, accel) in steps {
        let before = ekf.clone();
        let got = ekf.step(t_s, d);
        let want = reference.step(t_s, d);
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
                assert!(same_state(&ekf.state(), &reference.state()));
                ekf.hold_input(accel).unwrap();
                reference.held_accel_mps2 = accel;
            }
            (Err(g), Err(w)) => {
                assert!(same_error(g, w), "step {t_s} {d:?}: {g:?} vs {w:?}");
                assert_eq!(ekf, before, "a refused step changed the filter");
            }
            _ => panic!("step {t_s} {d:?}: {got:?} vs {want:?}"),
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
    let warm = (0.0, Some(-0.15), 0.0);
    // (config, bad step after `warm`, expected error variant).
    let cases: &[(EkfConfig, Row, &str)] = &[
        // Inputs first, in the order time, measurement, even when the
        // time also does not increase.
        (no_floor, (nan, Some(nan), 0.0), "NonFiniteTime"),
        (no_floor, (inf, None, 0.0), "NonFiniteTime"),
        (no_floor, (-inf, Some(0.1), 0.0), "NonFiniteTime"),
        (no_floor, (-1.0, Some(nan), 0.0), "NonFiniteMeasurement"),
        (no_floor, (0.1, Some(inf), 0.0), "NonFiniteMeasurement"),
        (floor, (0.1, Some(-inf), 0.0), "NonFiniteMeasurement"),
        // Then the time, before the prediction it would give.
        (no_floor, (0.0, None, 0.0), "NonIncreasingTime"),
        (no_floor, (-5.0, Some(0.1), 0.0), "NonIncreasingTime"),
        (floor, (-0.0, Some(0.1), 0.0), "NonIncreasingTime"),
        // Then the predicted height (10 s at −0.3 m/s from 2 m), with
        // or without a measurement.
        (no_floor, (10.0, None, 0.0), "HeightNotPositive"),
        (no_floor, (10.0, Some(-0.1), 0.0), "HeightNotPositive"),
        // A NaN predicted height (dt² overflows, 0·∞): refused without
        // a floor, floored with one, and then the covariance fails.
        (no_floor, (1e300, None, 0.0), "HeightNotPositive"),
        (floor, (1e300, None, 0.0), "CovarianceNotPositiveDefinite"),
        (
            floor,
            (1e300, Some(-0.1), 0.0),
            "CovarianceNotPositiveDefinite",
        ),
        // A posterior height below zero.
        (no_floor, (0.05, Some(-40.0), 0.0), "HeightNotPositive"),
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
            let result = agree(config, uncertain, &[(0.0, Some(d), 0.0)]);
            assert!(
                matches!(result, Err(StateNotFinite { .. })),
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
    let result = agree(floor, skewed, &[(0.0, Some(-1e308), 0.0)]);
    assert!(
        matches!(result, Err(StateNotFinite { height_m, .. }) if height_m == f64::NEG_INFINITY),
        "{result:?}"
    );
    // Where the floor clamps instead, both accept.
    for bad in [
        (10.0, None, 0.0),
        (10.0, Some(-0.1), 0.0),
        (0.05, Some(-40.0), 0.0),
    ] {
        let out = agree(floor, start, &[warm, bad]).unwrap();
        assert!(out.state.height_m >= 0.05, "{bad:?}: {out:?}");
    }
    // Before the first step there is no time to compare with, and the
    // state is used as it is (even below the floor).
    let low = initial(0.01, 0.0);
    let out = agree(floor, low, &[(-3.0, None, 1.0)]).unwrap();
    assert_eq!(out.state, low);
    assert!(agree(floor, low, &[(-3.0, Some(0.0), 1.0)]).is_ok());
    assert!(matches!(
        agree(no_floor, start, &[(nan, None, 0.0)]),
        Err(NonFiniteTime { .. })
    ));
}

#[test]
fn a_huge_but_finite_covariance_is_accepted() {
    // det = 1e400 overflows to ∞, but every entry is finite and the
    // matrix positive definite: the filter and the reference accept it.
    let huge = StateAndCovariance {
        covariance: Covariance2::diagonal(1e200, 1e200),
        ..initial(2.0, -0.3)
    };
    let out = agree(EkfConfig::default(), huge, &[(0.0, None, 0.0)]).unwrap();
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
        steps.push((t_s, d, accel));
        t_s += 0.02 + 0.03 * noise.next_f64();
    }
    // `agree` compares every step at 1e-9.
    agree(config, initial(5.0, -0.2), &steps).unwrap();
}

#[test]
fn height_floor_clamps_instead_of_failing() {
    let config = EkfConfig {
        height_floor_m: Some(0.05),
        ..EkfConfig::default()
    };
    let mut ekf = DivergenceEkf::new(config, initial(2.0, -0.3)).unwrap();
    ekf.step(0.0, None).unwrap();
    let out = ekf.step(10.0, None).unwrap();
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

#[test]
fn each_setting_is_checked_at_its_bound() {
    let with = |accel_noise_var: f64, divergence_noise_var: f64, height_floor_m: Option<f64>| {
        DivergenceEkf::new(
            EkfConfig {
                accel_noise_var,
                divergence_noise_var,
                height_floor_m,
            },
            initial(2.0, 0.0),
        )
        .map(|_| ())
    };
    // q ≥ 0, r > 0, a floor > 0, all finite.
    assert!(with(0.0, 1e-4, Some(1e-3)).is_ok());
    for (q, r, floor) in [
        (-1.0, 1e-4, None),
        (f64::INFINITY, 1e-4, None),
        (0.01, 0.0, None),
        (0.01, -1e-4, None),
        (0.01, f64::INFINITY, None),
        (0.01, 1e-4, Some(0.0)),
        (0.01, 1e-4, Some(-0.05)),
        (0.01, 1e-4, Some(f64::INFINITY)),
    ] {
        assert!(
            matches!(with(q, r, floor), Err(EkfError::InvalidConfig { .. })),
            "q {q}, r {r}, floor {floor:?}"
        );
    }
}

#[test]
fn accessors_report_the_settings_and_the_last_step() {
    let config = EkfConfig {
        accel_noise_var: 0.02,
        divergence_noise_var: 3e-4,
        height_floor_m: Some(0.1),
    };
    let mut ekf = DivergenceEkf::new(config, initial(2.0, 0.0)).unwrap();
    assert_eq!(ekf.config(), &config);
    assert_eq!(ekf.update_iterations(), 1);
    assert_eq!(ekf.last_time_s(), None);
    ekf.step(2.5, Some(-0.1)).unwrap();
    ekf.hold_input(0.75).unwrap();
    assert_eq!(ekf.last_time_s(), Some(2.5));
    assert_eq!(ekf.held_input_mps2(), 0.75);
    let iterated = ekf.with_update_iterations(4).unwrap();
    assert_eq!(iterated.update_iterations(), 4);
}

#[test]
fn reset_restarts_from_the_new_guess_with_the_same_tuning() {
    let config = EkfConfig {
        height_floor_m: Some(0.1),
        ..EkfConfig::default()
    };
    let mut ekf = DivergenceEkf::new(config, initial(2.0, 0.0)).unwrap();
    ekf.step(0.0, Some(-0.2)).unwrap();
    ekf.hold_input(0.5).unwrap();
    ekf.reset(initial(3.0, -0.1)).unwrap();
    assert_eq!(ekf.state(), initial(3.0, -0.1));
    assert_eq!(ekf.last_time_s(), None);
    assert_eq!(ekf.held_input_mps2(), 0.0);
    assert_eq!(ekf.config(), &config);
    // A refused guess leaves the filter as it was.
    assert!(ekf.reset(initial(-1.0, 0.0)).is_err());
    assert_eq!(ekf.state(), initial(3.0, -0.1));
}
