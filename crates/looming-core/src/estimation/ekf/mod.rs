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
//! How the numbers are computed (each an exact rewriting; the results
//! differ from the textbook order only by rounding, below 1e-12 relative on
//! the bench log):
//!
//! - `K = P uᵀ · Z² / (u P uᵀ + r Z⁴)` with `u = [−Vz, Z] = Z² H`, so that
//!   the two divisions (this one and `1/Z`) do not wait for each other.
//! - The Joseph form as `A P Aᵀ + K r Kᵀ`, `A = I − K H`, with the rows of
//!   `A P` computed as `P_i − K_i (P Hᵀ)ᵀ`: valid for any gain `K` (it is not
//!   `P − K S Kᵀ`, which holds only for the optimal one), as accurate as the
//!   matrix products when the update shrinks `P` by orders of magnitude
//!   (where the expansion `P − K(PHᵀ)ᵀ − (PHᵀ)Kᵀ + K S Kᵀ` loses as many
//!   digits as `P` shrinks: 8 of 16 for a factor 1e8), and symmetric by
//!   construction (the off-diagonal entry is computed once).
//! - Sums ordered so that the terms that depend on the previous step come
//!   last: the step is a chain (each step needs the last one's result), so
//!   its latency, not its operation count, sets the speed. For the same
//!   reason the state is kept one number per 16-byte slot between steps,
//!   so that no read of it can span two of the last step's writes (which
//!   the store buffer cannot forward).
//!
//! ## Guards
//!
//! A step is refused with an [`EkfError`], leaving the filter exactly as it
//! was, for the first of: a non-finite time, a non-finite acceleration, a
//! non-finite measurement, a time not later than the last step's, a
//! predicted height at or below zero (or NaN), then a covariance that is
//! not positive definite (the predicted one without a measurement, the
//! updated one with), a non-finite updated state, an updated height at or
//! below zero. Where on-board code prefers to keep running near the
//! ground, [`EkfConfig::height_floor_m`] clamps the height estimate to a
//! floor instead of refusing the step (a documented departure from the
//! paper's equations that only acts at the floor; a NaN height becomes the
//! floor).
//!
//! The step does not test these one by one. It computes the whole step
//! (predict, floor, update) without branching on the data, then makes one
//! combined test: the sum of the inputs, the posterior state (its height
//! taken before the floor) and the posterior determinant is finite; the time increased; the prior and
//! posterior heights are positive; `var_height > 0` and `det > 0` (a
//! positive, finite determinant and a positive `var_height` imply a
//! positive `var_velocity` and finite entries). Only when this test fails
//! does a cold function work out which of the errors above applies, in
//! that order, by re-running the same prediction and update functions; it
//! also accepts the rare valid step that the combined test doubts (a sum
//! of huge finite numbers that overflows, a determinant beyond `f64::MAX`).
//! The covariance is kept symmetric by construction ([`Covariance2`]).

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
    /// The current estimate, one number per 16-byte slot (see [`Slots`]).
    state: Slots,
    /// Time of the last accepted step (s); `None` before the first.
    last_t_s: Option<f64>,
    /// Acceleration given at the last step, held until the next (m/s²).
    held_accel_mps2: f64,
    /// `config.height_floor_m`, or −∞ without a floor (kept so that the
    /// step need not test the `Option`).
    height_lower_bound_m: f64,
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
            state: Slots::from(initial),
            last_t_s: None,
            held_accel_mps2: 0.0,
            height_lower_bound_m: config.height_floor_m.unwrap_or(f64::NEG_INFINITY),
        })
    }

    /// The current estimate.
    pub fn state(&self) -> StateAndCovariance {
        self.state.get()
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
    /// order of operations, and for how the step is validated (one combined
    /// test of the result, then a diagnosis only when it fails). On error
    /// nothing changes.
    #[inline]
    pub fn step(
        &mut self,
        t_s: f64,
        accel_mps2: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        let prior = self.prior(t_s);
        // `raw_height_m`: the updated height before the floor, which must
        // be finite (the floor would turn −∞ or NaN into a finite height).
        // Without a measurement the reference checks no state finiteness:
        // the prior height stands in (a non-finite one only sends the step
        // to the diagnosis, which decides as before).
        let (posterior, raw_height_m, innovation_per_s, innovation_var) = match divergence_per_s {
            None => (prior.state, prior.state.height_m, None, None),
            Some(divergence_per_s) => {
                let update = self.updated(&prior.state, divergence_per_s);
                (
                    update.state,
                    update.raw_height_m,
                    Some(update.innovation_per_s),
                    Some(update.innovation_var),
                )
            }
        };
        let p = posterior.covariance;
        let determinant = p.determinant();
        // A sum of finite numbers is finite unless it overflows, and a sum
        // with a NaN or ±∞ term is NaN or ±∞: `sum * 0.0 == 0.0` is false
        // whenever a term is not finite (and, harmlessly, when a sum of
        // huge finite terms overflows: the diagnosis then accepts).
        let sum = t_s
            + accel_mps2
            + divergence_per_s.unwrap_or(0.0)
            + raw_height_m
            + posterior.velocity_mps
            + determinant;
        let finite = sum * 0.0 == 0.0;
        // var_height > 0 and a finite det > 0 imply var_velocity > 0 and
        // all three entries finite (the test
        // `fast_covariance_test_implies_positive_definite`).
        let accepted = finite
            && prior.time_increases
            && prior.state.height_m > 0.0
            && posterior.height_m > 0.0
            && p.var_height > 0.0
            && determinant > 0.0;
        if !accepted {
            // Nothing has changed yet: the diagnosis recomputes what it
            // needs with the same functions, so that no intermediate has
            // to stay live across the test.
            self.diagnose(t_s, accel_mps2, divergence_per_s)?;
        }
        self.state = Slots::from(posterior);
        self.last_t_s = Some(t_s);
        self.held_accel_mps2 = accel_mps2;
        Ok(StepOutput {
            state: posterior,
            innovation_per_s,
            innovation_var,
            accel_bias_mps2: None,
        })
    }

    /// The prior of a step at `t_s`: the current state on the first step,
    /// else the prediction from the last step's time (Eqs. 7–9), with the
    /// height floor applied. Not checked.
    #[inline]
    fn prior(&self, t_s: f64) -> Prior {
        match self.last_t_s {
            None => Prior {
                raw_height_m: self.state.height_m.0,
                state: self.state.get(),
                time_increases: true,
            },
            Some(previous_t_s) => {
                let dt_s = t_s - previous_t_s;
                let predicted = self.predicted(dt_s, self.held_accel_mps2);
                Prior {
                    raw_height_m: predicted.height_m,
                    state: StateAndCovariance {
                        height_m: self.floored(predicted.height_m),
                        ..predicted
                    },
                    time_increases: dt_s > 0.0,
                }
            }
        }
    }

    /// The height after the floor, as `guarded_height` gives it when it
    /// accepts; without a floor, the height itself, or −∞ for NaN (either
    /// way not > 0 when `guarded_height` would refuse it).
    #[inline]
    fn floored(&self, height_m: f64) -> f64 {
        let floor_m = self.height_lower_bound_m;
        // NaN → floor, like `f64::max`; written as a comparison so that it
        // compiles to one `maxsd`.
        if floor_m < height_m {
            height_m
        } else {
            floor_m
        }
    }

    /// The prediction over `dt_s` with `accel_mps2` held (Eqs. 7–9), before
    /// any guard.
    #[inline]
    fn predicted(&self, dt_s: f64, accel_mps2: f64) -> StateAndCovariance {
        let StateAndCovariance {
            height_m,
            velocity_mps,
            covariance,
        } = self.state.get();
        let dt2 = dt_s * dt_s;
        let (a, b, c) = (
            covariance.var_height,
            covariance.cov_height_velocity,
            covariance.var_velocity,
        );
        let q = self.config.accel_noise_var;
        // Each sum is ordered so that the terms that arrive last (the
        // previous step's posterior) are added last and in parallel.
        StateAndCovariance {
            height_m: (height_m + 0.5 * accel_mps2 * dt2) + velocity_mps * dt_s,
            velocity_mps: velocity_mps + accel_mps2 * dt_s,
            covariance: Covariance2 {
                var_height: ((a + q * 0.25 * dt2 * dt2) + dt2 * c) + 2.0 * dt_s * b,
                cov_height_velocity: (b + q * 0.5 * dt2 * dt_s) + dt_s * c,
                var_velocity: c + q * dt2,
            },
        }
    }

    /// The measurement update of `prior` with `divergence_per_s`
    /// (Eqs. 10–13), height floor applied, not checked.
    #[inline]
    fn updated(&self, prior: &StateAndCovariance, divergence_per_s: f64) -> Update {
        let StateAndCovariance {
            height_m: z,
            velocity_mps: v,
            covariance:
                Covariance2 {
                    var_height: a,
                    cov_height_velocity: b,
                    var_velocity: c,
                },
        } = *prior;
        let r = self.config.divergence_noise_var;
        // Eq. 11, H = [−Vz/Z², 1/Z] = u/Z² with u = [−Vz, Z]. Written this
        // way the gain needs one division that does not wait for another:
        // K = P Hᵀ / S = P uᵀ · Z² / (u P uᵀ + r Z⁴).
        let inv_z = 1.0 / z;
        let z2 = z * z;
        let p_ut = [b * z - a * v, c * z - b * v];
        // u P uᵀ = a Vz² − 2 b Vz Z + c Z², summed straight from the prior
        // rather than as u · (P uᵀ), which would put two more dependent
        // operations between the prior and the division.
        let var_part = a * (v * v) - b * (2.0 * v * z);
        let u_p_ut = var_part + c * z2;
        let gain_scale = z2 / (var_part + (c * z2 + r * z2 * z2));
        // Eq. 10.
        let gain = [p_ut[0] * gain_scale, p_ut[1] * gain_scale];
        let inv_z2 = inv_z * inv_z;
        // P Hᵀ and S = H P Hᵀ + r.
        let p_ht = [p_ut[0] * inv_z2, p_ut[1] * inv_z2];
        let innovation_var = u_p_ut * inv_z2 * inv_z2 + r;
        // Eq. 12.
        let innovation_per_s = divergence_per_s - v * inv_z;
        let height_m = z + gain[0] * innovation_per_s;
        let velocity_mps = v + gain[1] * innovation_per_s;
        // Eq. 13, Joseph form A P Aᵀ + K r Kᵀ with A = I − K H, for any K:
        // the rows of A P are P_i − K_i (P Hᵀ)ᵀ (H P = (P Hᵀ)ᵀ, P being
        // symmetric), then P'_ij = (A P)_i · A_j + r K_i K_j. Each entry
        // depends on K through three multiply-add levels instead of the
        // five of two matrix products and a sum, and, unlike the expansion
        // P − K(PHᵀ)ᵀ − (PHᵀ)Kᵀ + K S Kᵀ, it keeps the accuracy of the
        // product form when the update shrinks P by orders of magnitude.
        // The off-diagonal entry is (A P)_0 · A_1 + r K_0 K_1, symmetric by
        // construction.
        let h = [-v * inv_z2, z * inv_z2];
        let rows_a = [
            [1.0 - gain[0] * h[0], -gain[0] * h[1]],
            [-gain[1] * h[0], 1.0 - gain[1] * h[1]],
        ];
        let rows_ap = [
            [a - gain[0] * p_ht[0], b - gain[0] * p_ht[1]],
            [b - gain[1] * p_ht[0], c - gain[1] * p_ht[1]],
        ];
        let joseph = |i: usize, j: usize| {
            (rows_ap[i][0] * rows_a[j][0] + rows_ap[i][1] * rows_a[j][1]) + r * gain[i] * gain[j]
        };
        let covariance = Covariance2 {
            var_height: joseph(0, 0),
            cov_height_velocity: joseph(0, 1),
            var_velocity: joseph(1, 1),
        };
        Update {
            state: StateAndCovariance {
                height_m: self.floored(height_m),
                velocity_mps,
                covariance,
            },
            raw_height_m: height_m,
            innovation_per_s,
            innovation_var,
        }
    }

    /// Why the step `(t_s, accel_mps2, divergence_per_s)` that failed the
    /// fast test must be refused: the first failing check, in the order of
    /// the module docs (inputs, time, predicted height, then the
    /// covariance and the posterior state), or `Ok` when the fast test was
    /// only conservative and the step is valid after all. The prior and the
    /// update are recomputed by the same functions as in [`Self::step`]
    /// (deterministic, so the same numbers), not by a second copy of the
    /// math.
    #[cold]
    #[inline(never)]
    fn diagnose(
        &self,
        t_s: f64,
        accel_mps2: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<(), EkfError> {
        check_step_inputs(t_s, accel_mps2, divergence_per_s)?;
        let floor_m = self.config.height_floor_m;
        if let Some(previous_t_s) = self.last_t_s {
            // Both times are finite here, so the difference is not NaN.
            if t_s - previous_t_s <= 0.0 {
                return Err(EkfError::NonIncreasingTime { previous_t_s, t_s });
            }
        }
        let prior = self.prior(t_s);
        if self.last_t_s.is_some() {
            guarded_height(floor_m, prior.raw_height_m)?;
        }
        match divergence_per_s {
            None => {
                prior.state.covariance.checked()?;
            }
            Some(divergence_per_s) => {
                let update = self.updated(&prior.state, divergence_per_s);
                update.state.covariance.checked()?;
                let height_m = update.raw_height_m;
                if !(height_m.is_finite() && update.state.velocity_mps.is_finite()) {
                    return Err(EkfError::HeightNotPositive { height_m });
                }
                guarded_height(floor_m, height_m)?;
            }
        }
        Ok(())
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

/// One `f64` alone in 16 bytes.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(16))]
struct Slot(f64);

/// The filter's state as it is kept between steps: each number in its own
/// 16-byte slot, so that the compiler cannot merge two neighbours into one
/// 128-bit load or store. Each step reads what the previous one wrote: a
/// 128-bit read that spans two 64-bit writes (or the halves of two 128-bit
/// writes) cannot be forwarded from the store buffer and waits until the
/// writes reach the cache, which costs tens of cycles on the loop-carried
/// path; single 64-bit reads always forward.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Slots {
    height_m: Slot,
    velocity_mps: Slot,
    var_height: Slot,
    cov_height_velocity: Slot,
    var_velocity: Slot,
}

impl From<StateAndCovariance> for Slots {
    #[inline]
    fn from(state: StateAndCovariance) -> Self {
        let c = state.covariance;
        Self {
            height_m: Slot(state.height_m),
            velocity_mps: Slot(state.velocity_mps),
            var_height: Slot(c.var_height),
            cov_height_velocity: Slot(c.cov_height_velocity),
            var_velocity: Slot(c.var_velocity),
        }
    }
}

impl Slots {
    #[inline]
    fn get(&self) -> StateAndCovariance {
        StateAndCovariance {
            height_m: self.height_m.0,
            velocity_mps: self.velocity_mps.0,
            covariance: Covariance2 {
                var_height: self.var_height.0,
                cov_height_velocity: self.cov_height_velocity.0,
                var_velocity: self.var_velocity.0,
            },
        }
    }
}

/// The prior of one step, before any check.
#[derive(Debug, Clone, Copy)]
struct Prior {
    /// The predicted height before the floor (m); the current height on the
    /// first step.
    raw_height_m: f64,
    /// What the update starts from: the prediction with the height floored
    /// (without a floor, a NaN height reads −∞), or the current state on
    /// the first step.
    state: StateAndCovariance,
    /// The time increased since the last step (true on the first step).
    time_increases: bool,
}

/// The result of one measurement update, before any check.
#[derive(Debug, Clone, Copy)]
struct Update {
    /// The posterior, height floored as in [`Prior::state`].
    state: StateAndCovariance,
    /// The posterior height before the floor (m).
    raw_height_m: f64,
    /// `D − Vz/Z` at the prior (1/s).
    innovation_per_s: f64,
    /// `S = H P Hᵀ + r` (1/s²).
    innovation_var: f64,
}

#[cfg(test)]
mod tests;
