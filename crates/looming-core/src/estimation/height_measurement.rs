//! A direct height measurement as a second update of the estimators: the
//! height from an oscillation onset ([`crate::oscillation`]), or any other
//! height source (a range sensor, a known take-off height).
//!
//! Linear measurement `y = Z + n`, `n` of variance `σ²` (m²), applied at
//! the time of the last step (no prediction): `H = [1, 0]` on [Z, Vz]
//! (`[1, 0, 0]` on [Z, Vz, b]),
//!
//! ```text
//! S = P₀₀ + σ²,   K = P Hᵀ / S,   x += K (y − Z),   P = (I − K H) P (I − K H)ᵀ + K σ² Kᵀ
//! ```
//!
//! (the Joseph form, as the divergence update). Because the height and
//! velocity errors are correlated (the divergence ties them along
//! `Vz = D·Z`), a height fix also corrects the velocity — and, in the
//! bias filter, the bias whose effect the height error was absorbing.

use nalgebra::{Matrix3, RowVector3, Vector3};

use super::{Covariance2, EkfError, StateAndCovariance};

/// Refuses a height that is not positive and finite, or a variance that
/// is not.
pub(super) fn checked(height_m: f64, var_m2: f64) -> Result<(), EkfError> {
    if !(height_m.is_finite() && height_m > 0.0) {
        return Err(EkfError::InvalidConfig {
            parameter: "observed height_m",
            value: height_m,
        });
    }
    if !(var_m2.is_finite() && var_m2 > 0.0) {
        return Err(EkfError::InvalidConfig {
            parameter: "observed height variance (m²)",
            value: var_m2,
        });
    }
    Ok(())
}

/// The two-state posterior after observing `height_m` with variance
/// `var_m2`; the height floor, as in the divergence update.
pub(super) fn updated_two_state(
    state: &StateAndCovariance,
    height_m: f64,
    var_m2: f64,
    floor_m: Option<f64>,
) -> Result<StateAndCovariance, EkfError> {
    checked(height_m, var_m2)?;
    let p = state.covariance.to_matrix();
    let s = p[0][0] + var_m2;
    let k = [p[0][0] / s, p[1][0] / s];
    let innovation_m = height_m - state.height_m;
    // A = I − K H with H = [1, 0].
    let a = [[1.0 - k[0], 0.0], [-k[1], 1.0]];
    let joseph = |i: usize, j: usize| -> f64 {
        (0..2)
            .map(|m| (0..2).map(|n| a[i][m] * p[m][n] * a[j][n]).sum::<f64>())
            .sum::<f64>()
            + k[i] * var_m2 * k[j]
    };
    let covariance = Covariance2 {
        var_height: joseph(0, 0),
        cov_height_velocity: joseph(0, 1),
        var_velocity: joseph(1, 1),
    }
    .checked()?;
    let velocity_mps = state.velocity_mps + k[1] * innovation_m;
    let updated_height_m = state.height_m + k[0] * innovation_m;
    EkfError::check_finite_state(
        velocity_mps.is_finite() && updated_height_m.is_finite(),
        updated_height_m,
        velocity_mps,
    )?;
    Ok(StateAndCovariance {
        height_m: super::ekf::guarded_height(floor_m, updated_height_m)?,
        velocity_mps,
        covariance,
    })
}

/// The three-state posterior after observing `height_m` with variance
/// `var_m2`.
pub(super) fn updated_three_state(
    x: &Vector3<f64>,
    p: &Matrix3<f64>,
    height_m: f64,
    var_m2: f64,
    floor_m: Option<f64>,
) -> Result<(Vector3<f64>, Matrix3<f64>), EkfError> {
    checked(height_m, var_m2)?;
    let h = RowVector3::new(1.0, 0.0, 0.0);
    let s = p[(0, 0)] + var_m2;
    let gain = p * h.transpose() / s;
    let mut x = x + gain * (height_m - x[0]);
    let a = Matrix3::identity() - gain * h;
    let mut p = a * p * a.transpose() + gain * var_m2 * gain.transpose();
    p = 0.5 * (p + p.transpose());
    EkfError::check_finite_state(x.iter().all(|v| v.is_finite()), x[0], x[1])?;
    if !p.iter().all(|v| v.is_finite()) || p.cholesky().is_none() {
        return Err(EkfError::CovarianceNotPositiveDefinite {
            var_height: p[(0, 0)],
            cov_height_velocity: p[(0, 1)],
            var_velocity: p[(1, 1)],
        });
    }
    x[0] = super::ekf::guarded_height(floor_m, x[0])?;
    Ok((x, p))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::estimation::{
        BiasConfig, BiasEkf, Covariance2, DivergenceEkf, EkfConfig, EkfError, Estimator,
        StateAndCovariance,
    };

    fn initial() -> StateAndCovariance {
        StateAndCovariance {
            height_m: 3.0,
            velocity_mps: -0.3,
            covariance: Covariance2 {
                var_height: 4.0,
                cov_height_velocity: 0.3,
                var_velocity: 1.0,
            },
        }
    }

    #[test]
    fn a_precise_height_pulls_the_estimate_and_its_correlated_velocity() {
        let paper = DivergenceEkf::new(EkfConfig::default(), initial()).unwrap();
        let bias = BiasEkf::new(EkfConfig::default(), BiasConfig::default(), initial()).unwrap();
        for mut estimator in [Estimator::from(paper), Estimator::from(bias)] {
            estimator.observe_height(2.0, 1e-4).unwrap();
            let state = estimator.state();
            assert!((state.height_m - 2.0).abs() < 1e-3, "{state:?}");
            // cov/var = 0.075 m/s per m of correction.
            assert!(
                (state.velocity_mps - (-0.3 - 0.075)).abs() < 1e-3,
                "{state:?}"
            );
            assert!(state.covariance.var_height < 1e-4);
        }
    }

    /// The Joseph form is the textbook update for the optimal gain:
    /// `S = P₀₀ + σ²`, `x += P H ᵀ (y − Z) / S`, `P −= P Hᵀ H P / S`;
    /// the three-state update with an uncorrelated bias is the two-state
    /// one and leaves the bias alone.
    #[test]
    fn the_update_is_the_textbook_kalman_update() {
        let (z, v, p00, p01, p11) = (2.0, -0.3, 0.5, 0.1, 0.2);
        let (y, var_m2) = (2.4, 0.04);
        let state = StateAndCovariance {
            height_m: z,
            velocity_mps: v,
            covariance: Covariance2 {
                var_height: p00,
                cov_height_velocity: p01,
                var_velocity: p11,
            },
        };
        let s = p00 + var_m2;
        let expected = StateAndCovariance {
            height_m: z + p00 / s * (y - z),
            velocity_mps: v + p01 / s * (y - z),
            covariance: Covariance2 {
                var_height: p00 - p00 * p00 / s,
                cov_height_velocity: p01 - p00 * p01 / s,
                var_velocity: p11 - p01 * p01 / s,
            },
        };
        let close = |a: &StateAndCovariance, b: &StateAndCovariance| {
            let pairs = [
                (a.height_m, b.height_m),
                (a.velocity_mps, b.velocity_mps),
                (a.covariance.var_height, b.covariance.var_height),
                (
                    a.covariance.cov_height_velocity,
                    b.covariance.cov_height_velocity,
                ),
                (a.covariance.var_velocity, b.covariance.var_velocity),
            ];
            pairs.iter().all(|(x, y)| (x - y).abs() < 1e-12)
        };
        let two = super::updated_two_state(&state, y, var_m2, None).unwrap();
        assert!(close(&two, &expected), "{two:?} vs {expected:?}");
        let x = nalgebra::Vector3::new(z, v, 0.05);
        let p = nalgebra::Matrix3::new(p00, p01, 0.0, p01, p11, 0.0, 0.0, 0.0, 0.01);
        let (x, p) = super::updated_three_state(&x, &p, y, var_m2, None).unwrap();
        let three = StateAndCovariance {
            height_m: x[0],
            velocity_mps: x[1],
            covariance: Covariance2 {
                var_height: p[(0, 0)],
                cov_height_velocity: p[(0, 1)],
                var_velocity: p[(1, 1)],
            },
        };
        assert!(close(&three, &expected), "{three:?} vs {expected:?}");
        assert_eq!((x[2], p[(2, 2)], p[(0, 2)]), (0.05, 0.01, 0.0));
    }

    /// A height fix so far off that the correlated velocity overflows is
    /// refused as an overflow, by both forms.
    #[test]
    fn an_overflowing_update_is_refused_as_such() {
        let state = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: 0.0,
            covariance: Covariance2 {
                var_height: 1.0,
                cov_height_velocity: 10.0,
                var_velocity: 200.0,
            },
        };
        let two = super::updated_two_state(&state, 1e308, 1e-6, None);
        assert!(
            matches!(two, Err(EkfError::StateNotFinite { .. })),
            "{two:?}"
        );
        let x = nalgebra::Vector3::new(2.0, 0.0, 0.0);
        let p = nalgebra::Matrix3::new(1.0, 10.0, 0.0, 10.0, 200.0, 0.0, 0.0, 0.0, 0.01);
        let three = super::updated_three_state(&x, &p, 1e308, 1e-6, None);
        assert!(
            matches!(three, Err(EkfError::StateNotFinite { .. })),
            "{three:?}"
        );
    }

    #[test]
    fn a_bad_height_is_refused_and_changes_nothing() {
        let mut estimator =
            Estimator::from(DivergenceEkf::new(EkfConfig::default(), initial()).unwrap());
        let before = estimator.clone();
        for (height_m, var_m2) in [
            (f64::NAN, 1.0),
            (-1.0, 1.0),
            (2.0, 0.0),
            (2.0, f64::INFINITY),
        ] {
            let refused = estimator.observe_height(height_m, var_m2);
            assert!(
                matches!(refused, Err(EkfError::InvalidConfig { .. })),
                "{height_m} m, {var_m2} m²: {refused:?}"
            );
            assert_eq!(estimator, before);
        }
    }
}
