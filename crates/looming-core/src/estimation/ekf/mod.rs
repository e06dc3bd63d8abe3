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
//! The input is held: [`DivergenceEkf::hold_input`] says which
//! acceleration acts from now until the next step. Each
//! [`DivergenceEkf::step`] at time `t_k` then
//!
//! 1. predicts from `t_(k−1)` with the held acceleration (`dt = t_k −
//!    t_(k−1)` from the real timestamps; no prediction on the first step,
//!    which has no interval), Eqs. 7–9:
//!
//!    ```text
//!    Z  += Vz·dt + μ·dt²/2,   Vz += μ·dt
//!    P   = Φ P Φᵀ + Γ q Γᵀ,   Φ = [[1, dt], [0, 1]],  Γ = [dt²/2, dt]ᵀ
//!    ```
//!
//! 2. if a divergence was measured, updates with the Jacobian of Eq. 11,
//!    the gain of Eq. 10, the innovation of Eq. 12 and the Joseph form of
//!    Eq. 13:
//!
//!    ```text
//!    H = [−Vz/Z², 1/Z],   S = H P Hᵀ + r,   K = P Hᵀ / S
//!    x += K (D − Vz/Z),   P = (I − K H) P (I − K H)ᵀ + K r Kᵀ
//!    ```
//!
//! A log row `(t_k, D_k, μ_k)` is therefore `step(t_k, D_k)` followed by
//! `hold_input(μ_k)`; a closed loop steps with the measurement, computes
//! its command from the posterior, and holds that command.
//!
//! ## Guards
//!
//! A step is refused with an [`EkfError`], leaving the filter exactly as it
//! was, for the first of: a non-finite time, a non-finite measurement, a
//! time not later than the last step's, a predicted height at or below
//! zero (or NaN), then a covariance that is not positive definite (the
//! predicted one without a measurement, the updated one with), a
//! non-finite updated state, an updated height at or below zero. Where
//! on-board code prefers to keep running near the ground,
//! [`EkfConfig::height_floor_m`] clamps the height estimate to a floor
//! instead of refusing the step (a documented departure from the paper's
//! equations that only acts at the floor; a NaN height becomes the floor).
//! The covariance is symmetric by construction ([`Covariance2`]).
//!
//! The code is written as the equations read. A version that reordered the
//! arithmetic for latency ran one step in 39 ns instead of about 50 ns;
//! nothing that calls the filter (30–100 Hz on board, a Monte Carlo sweep
//! whose runs are dominated by the vehicle and the sensor) needs that.

use super::{Covariance2, EkfError, StateAndCovariance};

/// Tuning of [`DivergenceEkf`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct EkfConfig {
    /// Variance `q` of the acceleration noise (m²/s⁴), ≥ 0.
    pub accel_noise_var: f64,
    /// Variance `r` of the divergence noise (1/s²), > 0.
    pub divergence_noise_var: f64,
    /// `None` (the paper's filter): a height estimate ≤ 0 is an error.
    /// `Some(floor_m)`: the height estimate is clamped to at least
    /// `floor_m` (m, > 0) after prediction and after update.
    #[cfg_attr(feature = "serde", serde(default))]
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

/// Most update iterations a filter accepts.
pub const MAX_UPDATE_ITERATIONS: u32 = 50;

/// What one [`DivergenceEkf::step`] produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepOutput {
    /// The posterior estimate.
    pub state: StateAndCovariance,
    /// `D − Vz/Z` at the predicted state (1/s), when a measurement was used.
    pub innovation_per_s: Option<f64>,
    /// Its predicted variance `S = H P Hᵀ + r` (1/s²).
    pub innovation_var: Option<f64>,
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
/// // A 2 m high vehicle descending at 0.5 m/s sees D = −0.25 1/s; it
/// // commands no acceleration (the default held input is 0).
/// for k in 0..200 {
///     let t_s = k as f64 * 0.05;
///     let true_height_m = 2.0 - 0.5 * t_s;
///     if true_height_m < 0.5 { break; }
///     ekf.step(t_s, Some(-0.5 / true_height_m))?;
///     ekf.hold_input(0.0)?;
/// }
/// assert!(ekf.state().divergence_per_s() < 0.0);
/// # Ok::<(), looming_core::estimation::EkfError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct DivergenceEkf {
    config: EkfConfig,
    /// The current estimate x = [Z, Vz] and its covariance P.
    state: StateAndCovariance,
    /// Time of the last accepted step (s); `None` before the first.
    last_t_s: Option<f64>,
    /// Acceleration μ held from the last step until the next (m/s²).
    held_accel_mps2: f64,
    /// Gauss–Newton iterations of the update (1: the paper's EKF).
    update_iterations: u32,
}

impl DivergenceEkf {
    /// A filter started from `initial` (height > 0, covariance positive
    /// definite) with the tuning `config`. The held input starts at 0.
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
            update_iterations: 1,
        })
    }

    /// The same filter with an iterated update (an IEKF): the update is
    /// relinearised `iterations` times at its own result (Gauss–Newton on
    /// the posterior), 1 being the paper's EKF. Iterating matters where
    /// the prior is far off: the paper's update linearises `Vz/Z` at the
    /// prior, so a first measurement from a hover (Vz ≈ 0) constrains Vz
    /// alone, the next one a different line, and their crossing makes the
    /// covariance collapse onto a wrong height (measured on a rendered
    /// constant-divergence descent started 50 % off: 44 % error with σ/Z
    /// below 1 %). Relinearised, each update keeps the uncertainty along
    /// the measured ray `Vz = D·Z`.
    pub fn with_update_iterations(mut self, iterations: u32) -> Result<Self, EkfError> {
        if !(1..=MAX_UPDATE_ITERATIONS).contains(&iterations) {
            return Err(EkfError::InvalidConfig {
                parameter: "update_iterations",
                value: f64::from(iterations),
            });
        }
        self.update_iterations = iterations;
        Ok(self)
    }

    /// Gauss–Newton iterations of each update (1: the paper's EKF).
    pub fn update_iterations(&self) -> u32 {
        self.update_iterations
    }

    /// The current estimate.
    pub fn state(&self) -> StateAndCovariance {
        self.state
    }

    /// The tuning.
    pub fn config(&self) -> &EkfConfig {
        &self.config
    }

    /// Replaces the measurement noise variance r (1/s², finite and
    /// positive: the caller's sum of the validated r and a variance).
    pub(crate) fn set_divergence_noise_var(&mut self, r: f64) {
        debug_assert!(r.is_finite() && r > 0.0);
        self.config.divergence_noise_var = r;
    }

    /// Time of the last accepted step (s).
    pub fn last_time_s(&self) -> Option<f64> {
        self.last_t_s
    }

    /// The acceleration held until the next step (m/s²).
    pub fn held_input_mps2(&self) -> f64 {
        self.held_accel_mps2
    }

    /// Restarts from `initial`, keeping the tuning.
    pub fn reset(&mut self, initial: StateAndCovariance) -> Result<(), EkfError> {
        *self = Self::new(self.config, initial)?;
        Ok(())
    }

    /// Sets the acceleration μ (m/s²) that acts from the last step until
    /// the next: the next [`Self::step`] predicts with it.
    pub fn hold_input(&mut self, accel_mps2: f64) -> Result<(), EkfError> {
        self.held_accel_mps2 = checked_input(accel_mps2)?;
        Ok(())
    }

    /// Observes the height directly (`height_m` > 0) with variance
    /// `var_m2` (m², positive), at the time of the last step (see
    /// `estimation/height_measurement.rs`); on error nothing changes.
    pub fn observe_height(&mut self, height_m: f64, var_m2: f64) -> Result<(), EkfError> {
        self.state = super::height_measurement::updated_two_state(
            &self.state,
            height_m,
            var_m2,
            self.config.height_floor_m,
        )?;
        Ok(())
    }

    /// One sample at time `t_s` (s) with the divergence measured then
    /// (1/s), if any: the prediction with the held input (none on the
    /// first step), then the update. See the module docs for the order of
    /// the checks; on error nothing changes.
    pub fn step(
        &mut self,
        t_s: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        check_step_inputs(t_s, divergence_per_s)?;
        let floor_m = self.config.height_floor_m;
        let prior = match self.last_t_s {
            None => self.state,
            Some(previous_t_s) => {
                let dt_s = t_s - previous_t_s;
                if dt_s <= 0.0 {
                    return Err(EkfError::NonIncreasingTime { previous_t_s, t_s });
                }
                let predicted = self.predicted(dt_s);
                StateAndCovariance {
                    height_m: guarded_height(floor_m, predicted.height_m)?,
                    ..predicted
                }
            }
        };
        let output = match divergence_per_s {
            None => StepOutput {
                state: StateAndCovariance {
                    covariance: prior.covariance.checked()?,
                    ..prior
                },
                innovation_per_s: None,
                innovation_var: None,
            },
            Some(divergence_per_s) => self.updated(&prior, divergence_per_s)?,
        };
        self.state = output.state;
        self.last_t_s = Some(t_s);
        Ok(output)
    }

    /// Eqs. 7–9: the state and covariance `dt_s` later with the held
    /// acceleration μ, `x = Φ x + Γ μ`, `P = Φ P Φᵀ + Γ q Γᵀ`.
    fn predicted(&self, dt_s: f64) -> StateAndCovariance {
        let StateAndCovariance {
            height_m: z,
            velocity_mps: v,
            covariance: p,
        } = self.state;
        let mu = self.held_accel_mps2;
        let q = self.config.accel_noise_var;
        let phi = [[1.0, dt_s], [0.0, 1.0]];
        let gamma = [0.5 * dt_s * dt_s, dt_s];
        let p = p.to_matrix();
        // Φ P Φᵀ + Γ q Γᵀ, entry by entry.
        let phi_p_phit = |i: usize, j: usize| -> f64 {
            (0..2)
                .map(|k| (0..2).map(|l| phi[i][k] * p[k][l] * phi[j][l]).sum::<f64>())
                .sum::<f64>()
                + gamma[i] * q * gamma[j]
        };
        StateAndCovariance {
            height_m: z + v * dt_s + gamma[0] * mu,
            velocity_mps: v + gamma[1] * mu,
            covariance: Covariance2 {
                var_height: phi_p_phit(0, 0),
                cov_height_velocity: phi_p_phit(0, 1),
                var_velocity: phi_p_phit(1, 1),
            },
        }
    }

    /// Eqs. 10–13: the update of `prior` with the measured divergence —
    /// iterated when [`Self::update_iterations`] > 1 (see
    /// [`Self::with_update_iterations`]; one iteration is the paper's).
    fn updated(
        &self,
        prior: &StateAndCovariance,
        divergence_per_s: f64,
    ) -> Result<StepOutput, EkfError> {
        let p = prior.covariance.to_matrix();
        let r = self.config.divergence_noise_var;
        let (z0, v0) = (prior.height_m, prior.velocity_mps);
        // Eq. 12's innovation, at the prior.
        let innovation_per_s = divergence_per_s - v0 / z0;
        let (mut z, mut v) = (z0, v0);
        let (mut h, mut k, mut innovation_var) = ([0.0; 2], [0.0; 2], 0.0);
        let (mut height_m, mut velocity_mps) = (z0, v0);
        for _ in 0..self.update_iterations {
            // Eq. 11: the Jacobian of h(x) = Vz/Z, at the current iterate.
            h = [-v / (z * z), 1.0 / z];
            let p_ht = [
                p[0][0] * h[0] + p[0][1] * h[1],
                p[1][0] * h[0] + p[1][1] * h[1],
            ];
            innovation_var = h[0] * p_ht[0] + h[1] * p_ht[1] + r;
            // Eq. 10: the gain.
            k = [p_ht[0] / innovation_var, p_ht[1] / innovation_var];
            // Eq. 12, relinearised at the iterate (Gauss–Newton): at the
            // first iterate (the prior) the correction term is zero.
            let residual = (divergence_per_s - v / z) - (h[0] * (z0 - z) + h[1] * (v0 - v));
            height_m = z0 + k[0] * residual;
            velocity_mps = v0 + k[1] * residual;
            if !(height_m > 0.0 && velocity_mps.is_finite()) {
                break;
            }
            (z, v) = (height_m, velocity_mps);
        }
        // Eq. 13, Joseph form: P = A P Aᵀ + K r Kᵀ with A = I − K H.
        let a = [
            [1.0 - k[0] * h[0], -k[0] * h[1]],
            [-k[1] * h[0], 1.0 - k[1] * h[1]],
        ];
        let joseph = |i: usize, j: usize| -> f64 {
            (0..2)
                .map(|m| (0..2).map(|n| a[i][m] * p[m][n] * a[j][n]).sum::<f64>())
                .sum::<f64>()
                + k[i] * r * k[j]
        };
        let covariance = Covariance2 {
            var_height: joseph(0, 0),
            cov_height_velocity: joseph(0, 1),
            var_velocity: joseph(1, 1),
        }
        .checked()?;
        EkfError::check_finite_state(
            height_m.is_finite() && velocity_mps.is_finite(),
            height_m,
            velocity_mps,
        )?;
        Ok(StepOutput {
            state: StateAndCovariance {
                height_m: guarded_height(self.config.height_floor_m, height_m)?,
                velocity_mps,
                covariance,
            },
            innovation_per_s: Some(innovation_per_s),
            innovation_var: Some(innovation_var),
        })
    }
}

/// Refuses a non-finite time or measurement (shared by every filter with
/// this step API).
pub(super) fn check_step_inputs(t_s: f64, divergence_per_s: Option<f64>) -> Result<(), EkfError> {
    if !t_s.is_finite() {
        return Err(EkfError::NonFiniteTime { t_s });
    }
    if let Some(divergence_per_s) = divergence_per_s
        && !divergence_per_s.is_finite()
    {
        return Err(EkfError::NonFiniteMeasurement { divergence_per_s });
    }
    Ok(())
}

/// The acceleration input (m/s²) to hold, or the refusal of a non-finite
/// one (every filter's `hold_input`).
pub(super) fn checked_input(accel_mps2: f64) -> Result<f64, EkfError> {
    if accel_mps2.is_finite() {
        Ok(accel_mps2)
    } else {
        Err(EkfError::NonFiniteInput { accel_mps2 })
    }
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

#[cfg(test)]
mod tests;
