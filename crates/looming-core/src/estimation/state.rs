//! The estimate of [Z, Vz] and its covariance, as a value.

use super::EkfError;

/// Symmetric 2×2 covariance of [Z, Vz], stored as its three distinct
/// entries so that it is symmetric by construction.
///
/// Units: `var_height` m², `cov_height_velocity` m²/s, `var_velocity` m²/s².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covariance2 {
    /// Variance of the height error (m²).
    pub var_height: f64,
    /// Covariance of height and velocity errors (m²/s).
    pub cov_height_velocity: f64,
    /// Variance of the velocity error (m²/s²).
    pub var_velocity: f64,
}

impl Covariance2 {
    /// A diagonal covariance.
    pub const fn diagonal(var_height: f64, var_velocity: f64) -> Self {
        Self {
            var_height,
            cov_height_velocity: 0.0,
            var_velocity,
        }
    }

    /// The full matrix, row-major.
    pub const fn to_matrix(&self) -> [[f64; 2]; 2] {
        [
            [self.var_height, self.cov_height_velocity],
            [self.cov_height_velocity, self.var_velocity],
        ]
    }

    /// The symmetric part `(M + Mᵀ)/2` of a full matrix.
    pub fn from_matrix_symmetrised(m: [[f64; 2]; 2]) -> Self {
        Self {
            var_height: m[0][0],
            cov_height_velocity: 0.5 * (m[0][1] + m[1][0]),
            var_velocity: m[1][1],
        }
    }

    /// The determinant (m⁴/s²).
    pub fn determinant(&self) -> f64 {
        self.var_height * self.var_velocity - self.cov_height_velocity * self.cov_height_velocity
    }

    /// True when all entries are finite and the matrix is positive definite
    /// (both diagonal entries and the determinant strictly positive).
    pub fn is_positive_definite(&self) -> bool {
        let entries_finite = self.var_height.is_finite()
            && self.cov_height_velocity.is_finite()
            && self.var_velocity.is_finite();
        entries_finite
            && self.var_height > 0.0
            && self.var_velocity > 0.0
            && self.determinant() > 0.0
    }

    /// `Ok(self)` when positive definite, else
    /// [`EkfError::CovarianceNotPositiveDefinite`].
    pub fn checked(self) -> Result<Self, EkfError> {
        if self.is_positive_definite() {
            Ok(self)
        } else {
            Err(EkfError::CovarianceNotPositiveDefinite {
                var_height: self.var_height,
                cov_height_velocity: self.cov_height_velocity,
                var_velocity: self.var_velocity,
            })
        }
    }
}

/// An estimate of height and vertical velocity with its covariance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateAndCovariance {
    /// Height above the surface Z (m, > 0).
    pub height_m: f64,
    /// Vertical velocity Vz = dZ/dt (m/s, < 0 descending).
    pub velocity_mps: f64,
    /// Covariance of the estimation error.
    pub covariance: Covariance2,
}

impl StateAndCovariance {
    /// The divergence this state predicts, `Vz / Z` (1/s).
    pub fn divergence_per_s(&self) -> f64 {
        self.velocity_mps / self.height_m
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn positive_definite_check_rejects_every_bad_case() {
        let pd = Covariance2 {
            var_height: 2.0,
            cov_height_velocity: 0.5,
            var_velocity: 1.0,
        };
        assert!(pd.is_positive_definite());
        let cases = [
            (0.0, 0.0, 1.0),
            (-1.0, 0.0, -1.0),
            (1.0, 2.0, 1.0),
            (1.0, 1.0, 1.0),
            (f64::NAN, 0.0, 1.0),
            (1.0, f64::NAN, 1.0),
            (1.0, 0.0, f64::NAN),
            (f64::INFINITY, 0.0, 1.0),
            (1.0, f64::INFINITY, 1.0),
            (1.0, 0.0, f64::INFINITY),
            (1.0, 0.0, f64::NEG_INFINITY),
        ];
        for (var_height, cov_height_velocity, var_velocity) in cases {
            let c = Covariance2 {
                var_height,
                cov_height_velocity,
                var_velocity,
            };
            assert!(!c.is_positive_definite(), "{c:?}");
        }
    }
}
