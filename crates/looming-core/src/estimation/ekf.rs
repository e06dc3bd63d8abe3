//! The paper's extended Kalman filter on [Z, Vz] (Ho, de Croon & Chu 2016,
//! Eqs. 7–13).
//!
//! ## Model
//!
//! Vertical double integrator (Eq. 3) driven by the commanded acceleration μ
//! (m/s², > 0 up), observed through the flow divergence (Eq. 4):
//!
//! ```text
//! Ż = Vz,  V̇z = μ + w,      D = Vz / Z + v
//! ```
//!
//! with `w` white acceleration noise of variance `q` (m²/s⁴) and `v` white
//! divergence noise of variance `r` (1/s²).
//!
//! ## One step (the `looming estimate` contract)
//!
//! The first call only updates (there is no interval to predict over). Each
//! later call at time `t_k` first predicts from `t_(k−1)` with the
//! acceleration given at the previous call held over the interval
//! (`dt = t_k − t_(k−1)` from the real timestamps, Eq. 9):
//!
//! ```text
//! Z  += Vz·dt + μ·dt²/2,   Vz += μ·dt
//! P   = Φ P Φᵀ + Γ q Γᵀ,   Φ = [[1, dt], [0, 1]],  Γ = [dt²/2, dt]ᵀ
//! ```
//!
//! then, if a divergence was measured, updates with the Jacobian of Eq. 11,
//! `H = [−Vz/Z², 1/Z]`, the gain of Eq. 10, and the Joseph form of Eq. 13:
//!
//! ```text
//! S = H P Hᵀ + r,  K = P Hᵀ / S,  x += K (D − Vz/Z)
//! P = (I − K H) P (I − K H)ᵀ + K r Kᵀ
//! ```
//!
//! ## Guards
//!
//! Every step is validated before anything changes: a non-finite or
//! non-increasing time, a non-finite acceleration or measurement, a
//! height estimate at or below zero, or a covariance that is not positive
//! definite is reported as an [`EkfError`] and the filter is left exactly as
//! it was. The covariance is kept symmetric by construction
//! ([`Covariance2`]). Where on-board code prefers to keep running near the
//! ground, [`EkfConfig::height_floor_m`] clamps the height estimate to a
//! floor instead of refusing the step (a documented departure from the
//! paper's equations that only acts at the floor).

use super::{Covariance2, EkfError, StateAndCovariance};

/// Tuning of [`DivergenceEkf`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EkfConfig {
    /// Variance `q` of the acceleration noise (m²/s⁴), ≥ 0.
    pub accel_noise_var: f64,
    /// Variance `r` of the divergence noise (1/s²), > 0.
    pub divergence_noise_var: f64,
    /// `None` (the paper's filter): a height estimate ≤ 0 is an error.
    /// `Some(floor_m)`: the height estimate is clamped to at least
    /// `floor_m` (m, > 0) after prediction and after update.
    pub height_floor_m: Option<f64>,
}

impl Default for EkfConfig {
    /// `q = 0.01` m²/s⁴ (acceleration noise std 0.1 m/s²), `r = 1e-4`
    /// 1/s² (divergence noise std 0.01 1/s, typical of a filtered vision
    /// divergence; the paper's noise-free simulation of Section 4.1 used
    /// std 0.001 1/s), no height floor.
    fn default() -> Self {
        Self {
            accel_noise_var: 0.01,
            divergence_noise_var: 1e-4,
            height_floor_m: None,
        }
    }
}

impl EkfConfig {
    fn validate(&self) -> Result<(), EkfError> {
        if !(self.accel_noise_var.is_finite() && self.accel_noise_var >= 0.0) {
            return Err(EkfError::InvalidConfig {
                parameter: "accel_noise_var (q)",
                value: self.accel_noise_var,
            });
        }
        if !(self.divergence_noise_var.is_finite() && self.divergence_noise_var > 0.0) {
            return Err(EkfError::InvalidConfig {
                parameter: "divergence_noise_var (r)",
                value: self.divergence_noise_var,
            });
        }
        if let Some(floor_m) = self.height_floor_m
            && !(floor_m.is_finite() && floor_m > 0.0)
        {
            return Err(EkfError::InvalidConfig {
                parameter: "height_floor_m",
                value: floor_m,
            });
        }
        Ok(())
    }
}

/// What one [`DivergenceEkf::step`] produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// The posterior estimate.
    pub state: StateAndCovariance,
    /// `D − Vz/Z` at the predicted state (1/s), when a measurement was used.
    pub innovation_per_s: Option<f64>,
    /// Its predicted variance `S = H P Hᵀ + r` (1/s²).
    pub innovation_var: Option<f64>,
    /// The acceleration-bias estimate (m/s²), for filters that have one
    /// ([`super::BiasEkf`]).
    pub accel_bias_mps2: Option<f64>,
}

/// The paper's EKF on [Z, Vz] with the commanded acceleration as input.
///
/// # Examples
///
/// ```
/// use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};
///
/// let initial = StateAndCovariance {
///     height_m: 3.0,
///     velocity_mps: 0.0,
///     covariance: Covariance2::diagonal(1.0, 0.1),
/// };
/// let mut ekf = DivergenceEkf::new(EkfConfig::default(), initial)?;
/// // A 2 m high vehicle descending at 0.5 m/s sees D = −0.25 1/s.
/// for k in 0..200 {
///     let t_s = k as f64 * 0.05;
///     let true_height_m = 2.0 - 0.5 * t_s;
///     if true_height_m < 0.5 { break; }
///     ekf.step(t_s, 0.0, Some(-0.5 / true_height_m))?;
/// }
/// assert!(ekf.state().divergence_per_s() < 0.0);
/// # Ok::<(), looming_core::estimation::EkfError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DivergenceEkf {
    config: EkfConfig,
    state: StateAndCovariance,
    /// Time of the last accepted step (s); `None` before the first.
    last_t_s: Option<f64>,
    /// Acceleration given at the last step, held until the next (m/s²).
    held_accel_mps2: f64,
}

impl DivergenceEkf {
    /// A filter started from `initial` (height > 0, covariance positive
    /// definite) with the tuning `config`.
    pub fn new(config: EkfConfig, initial: StateAndCovariance) -> Result<Self, EkfError> {
        config.validate()?;
        if !(initial.height_m.is_finite() && initial.height_m > 0.0) {
            return Err(EkfError::HeightNotPositive {
                height_m: initial.height_m,
            });
        }
        if !initial.velocity_mps.is_finite() {
            return Err(EkfError::InvalidConfig {
                parameter: "initial velocity",
                value: initial.velocity_mps,
            });
        }
        initial.covariance.checked()?;
        Ok(Self {
            config,
            state: initial,
            last_t_s: None,
            held_accel_mps2: 0.0,
        })
    }

    /// The current estimate.
    pub fn state(&self) -> &StateAndCovariance {
        &self.state
    }

    /// The tuning.
    pub fn config(&self) -> &EkfConfig {
        &self.config
    }

    /// Time of the last accepted step (s), `None` before the first.
    pub fn last_time_s(&self) -> Option<f64> {
        self.last_t_s
    }

    /// Restarts the filter from `initial`, forgetting the time base.
    pub fn reset(&mut self, initial: StateAndCovariance) -> Result<(), EkfError> {
        *self = Self::new(self.config, initial)?;
        Ok(())
    }

    /// Replaces the acceleration held from the last step until the next
    /// (m/s²). A closed loop calls [`Self::step`] with the measurement,
    /// computes its command from the posterior, then holds that command
    /// here, so that the next prediction integrates what was really
    /// commanded.
    pub fn hold_input(&mut self, accel_mps2: f64) -> Result<(), EkfError> {
        if !accel_mps2.is_finite() {
            return Err(EkfError::NonFiniteInput { accel_mps2 });
        }
        self.held_accel_mps2 = accel_mps2;
        Ok(())
    }

    /// Processes one sample: time `t_s` (s), acceleration `accel_mps2`
    /// commanded from `t_s` until the next step (m/s²), and the divergence
    /// measured at `t_s` (1/s) if any. See the module docs for the exact
    /// order of operations. On error nothing changes.
    pub fn step(
        &mut self,
        t_s: f64,
        accel_mps2: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        check_step_inputs(t_s, accel_mps2, divergence_per_s)?;
        let prior = match self.last_t_s {
            None => self.state,
            Some(previous_t_s) => {
                let dt_s = t_s - previous_t_s;
                // Both times are finite here, so `dt_s` is too.
                if dt_s <= 0.0 {
                    return Err(EkfError::NonIncreasingTime { previous_t_s, t_s });
                }
                self.predicted(dt_s, self.held_accel_mps2)?
            }
        };
        let output = match divergence_per_s {
            None => {
                prior.covariance.checked()?;
                StepOutput {
                    state: prior,
                    innovation_per_s: None,
                    innovation_var: None,
                    accel_bias_mps2: None,
                }
            }
            // The update checks the covariance it produces.
            Some(divergence_per_s) => self.updated(&prior, divergence_per_s)?,
        };
        self.state = output.state;
        self.last_t_s = Some(t_s);
        self.held_accel_mps2 = accel_mps2;
        Ok(output)
    }

    /// The prediction over `dt_s` with `accel_mps2` held (Eqs. 7–9).
    fn predicted(&self, dt_s: f64, accel_mps2: f64) -> Result<StateAndCovariance, EkfError> {
        let StateAndCovariance {
            height_m,
            velocity_mps,
            covariance,
        } = self.state;
        let dt2 = dt_s * dt_s;
        let height_m = height_m + velocity_mps * dt_s + 0.5 * accel_mps2 * dt2;
        let velocity_mps = velocity_mps + accel_mps2 * dt_s;
        let (a, b, c) = (
            covariance.var_height,
            covariance.cov_height_velocity,
            covariance.var_velocity,
        );
        let q = self.config.accel_noise_var;
        let covariance = Covariance2 {
            var_height: a + 2.0 * dt_s * b + dt2 * c + q * 0.25 * dt2 * dt2,
            cov_height_velocity: b + dt_s * c + q * 0.5 * dt2 * dt_s,
            var_velocity: c + q * dt2,
        };
        // Positive definiteness is checked once per step, on the covariance
        // the step returns (see `step`).
        self.guard_height(StateAndCovariance {
            height_m,
            velocity_mps,
            covariance,
        })
    }

    /// The measurement update with `divergence_per_s` (Eqs. 10–13).
    fn updated(
        &self,
        prior: &StateAndCovariance,
        divergence_per_s: f64,
    ) -> Result<StepOutput, EkfError> {
        let (z, v) = (prior.height_m, prior.velocity_mps);
        let p = prior.covariance.to_matrix();
        let r = self.config.divergence_noise_var;
        // Eq. 11, H = [−Vz/Z², 1/Z] = u/Z² with u = [−Vz, Z]. Written this
        // way the gain needs one division that does not wait for another:
        // K = P Hᵀ / S = P uᵀ · Z² / (u P uᵀ + r Z⁴).
        let inv_z = 1.0 / z;
        let z2 = z * z;
        let u = [-v, z];
        let p_ut = [
            p[0][0] * u[0] + p[0][1] * u[1],
            p[1][0] * u[0] + p[1][1] * u[1],
        ];
        let u_p_ut = u[0] * p_ut[0] + u[1] * p_ut[1];
        let gain_scale = z2 / (u_p_ut + r * z2 * z2);
        // Eq. 10.
        let gain = [p_ut[0] * gain_scale, p_ut[1] * gain_scale];
        let inv_z2 = inv_z * inv_z;
        let h = [u[0] * inv_z2, u[1] * inv_z2];
        let innovation_var = u_p_ut * inv_z2 * inv_z2 + r;
        let predicted_divergence = v * inv_z;
        // Eq. 12.
        let innovation_per_s = divergence_per_s - predicted_divergence;
        let height_m = z + gain[0] * innovation_per_s;
        let velocity_mps = v + gain[1] * innovation_per_s;
        // Eq. 13, Joseph form: A P Aᵀ + K r Kᵀ with A = I − K H.
        let a = [
            [1.0 - gain[0] * h[0], -gain[0] * h[1]],
            [-gain[1] * h[0], 1.0 - gain[1] * h[1]],
        ];
        let ap = multiply(a, p);
        let mut joseph = multiply_transposed(ap, a);
        for (row, gain_row) in joseph.iter_mut().zip(gain) {
            for (entry, gain_col) in row.iter_mut().zip(gain) {
                *entry += gain_row * r * gain_col;
            }
        }
        let covariance = Covariance2::from_matrix_symmetrised(joseph).checked()?;
        if !(height_m.is_finite() && velocity_mps.is_finite()) {
            return Err(EkfError::HeightNotPositive { height_m });
        }
        let state = self.guard_height(StateAndCovariance {
            height_m,
            velocity_mps,
            covariance,
        })?;
        Ok(StepOutput {
            state,
            innovation_per_s: Some(innovation_per_s),
            innovation_var: Some(innovation_var),
            accel_bias_mps2: None,
        })
    }

    /// Applies the height floor, or refuses a non-positive height.
    fn guard_height(&self, state: StateAndCovariance) -> Result<StateAndCovariance, EkfError> {
        Ok(StateAndCovariance {
            height_m: guarded_height(self.config.height_floor_m, state.height_m)?,
            ..state
        })
    }
}

/// Refuses a non-finite time, input or measurement (shared by every filter
/// with this step API).
pub(super) fn check_step_inputs(
    t_s: f64,
    accel_mps2: f64,
    divergence_per_s: Option<f64>,
) -> Result<(), EkfError> {
    if !t_s.is_finite() {
        return Err(EkfError::NonFiniteTime { t_s });
    }
    if !accel_mps2.is_finite() {
        return Err(EkfError::NonFiniteInput { accel_mps2 });
    }
    if let Some(divergence_per_s) = divergence_per_s
        && !divergence_per_s.is_finite()
    {
        return Err(EkfError::NonFiniteMeasurement { divergence_per_s });
    }
    Ok(())
}

/// The height after the floor (`Some`: clamped up to it) or the refusal of
/// a non-positive height (`None`).
pub(super) fn guarded_height(floor_m: Option<f64>, height_m: f64) -> Result<f64, EkfError> {
    match floor_m {
        Some(floor_m) if height_m.is_nan() || height_m < floor_m => Ok(floor_m),
        _ if height_m.is_nan() || height_m <= 0.0 => Err(EkfError::HeightNotPositive { height_m }),
        _ => Ok(height_m),
    }
}

/// `m · n` for 2×2 matrices.
fn multiply(m: [[f64; 2]; 2], n: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [
            m[0][0] * n[0][0] + m[0][1] * n[1][0],
            m[0][0] * n[0][1] + m[0][1] * n[1][1],
        ],
        [
            m[1][0] * n[0][0] + m[1][1] * n[1][0],
            m[1][0] * n[0][1] + m[1][1] * n[1][1],
        ],
    ]
}

/// `m · nᵀ` for 2×2 matrices.
fn multiply_transposed(m: [[f64; 2]; 2], n: [[f64; 2]; 2]) -> [[f64; 2]; 2] {
    [
        [
            m[0][0] * n[0][0] + m[0][1] * n[0][1],
            m[0][0] * n[1][0] + m[0][1] * n[1][1],
        ],
        [
            m[1][0] * n[0][0] + m[1][1] * n[0][1],
            m[1][0] * n[1][0] + m[1][1] * n[1][1],
        ],
    ]
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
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
}
