//! An EKF that also estimates the acceleration bias: [Z, Vz, b].
//!
//! The paper's filter ([`super::DivergenceEkf`]) trusts the commanded
//! acceleration. On a real vehicle the hover trim is never exact and drag
//! acts: the real acceleration is `μ + b` with an unknown, slowly varying
//! `b` (m/s²). In a slow constant-divergence landing the braking input
//! `μ = D²Z` is as small as such a bias (0.02 m/s² at D = −0.1 1/s, 2 m),
//! and the paper's filter then misjudges the height by tens of percent.
//! This filter adds `b` to the state as a random walk:
//!
//! ```text
//! Ż = Vz,  V̇z = μ + b + w,  ḃ = w_b,      D = Vz/Z + v
//! ```
//!
//! with `w` of variance `q` (m²/s⁴), `w_b` of spectral density `q_b`
//! (m²/s⁵) and `v` of variance `r` (1/s²). Discretised over the real `dt`
//! with the input held:
//!
//! ```text
//! Φ = [[1, dt, dt²/2], [0, 1, dt], [0, 0, 1]],  Γ = [dt²/2, dt, 0]ᵀ
//! x = Φ x + Γ μ,   P = Φ P Φᵀ + Γ q Γᵀ + diag(0, 0, q_b·dt)
//! ```
//!
//! The update is Eqs. 10–13 with `H = [−Vz/Z², 1/Z, 0]` (Joseph form). Step
//! order, guards and the height floor are those of the paper's filter; the
//! step API is the same ([`super::DivergenceEkf::step`]), so either filter
//! can run in the same place.

use nalgebra::{Matrix3, RowVector3, Vector3};

use super::ekf::{check_step_inputs, checked_input, guarded_height};
use super::{Covariance2, EkfConfig, EkfError, StateAndCovariance, StepOutput};

/// Tuning of the bias state of [`BiasEkf`]. In settings files the keys
/// are `bias0_mps2` (optional, default 0), `var_bias` and `noise_density`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct BiasConfig {
    /// Initial bias estimate (m/s²).
    #[cfg_attr(feature = "serde", serde(default))]
    pub bias0_mps2: f64,
    /// Initial bias variance (m²/s⁴, > 0).
    #[cfg_attr(feature = "serde", serde(rename = "var_bias"))]
    pub var_bias0: f64,
    /// Spectral density of the bias random walk q_b (m²/s⁵, ≥ 0).
    #[cfg_attr(feature = "serde", serde(rename = "noise_density"))]
    pub bias_noise_density: f64,
}

impl Default for BiasConfig {
    /// No initial bias, std 0.1 m/s², random walk 1e-4 m²/s⁵ (the bias can
    /// drift by about 0.01 m/s² per second).
    fn default() -> Self {
        Self {
            bias0_mps2: 0.0,
            var_bias0: 0.01,
            bias_noise_density: 1e-4,
        }
    }
}

/// EKF on [Z, Vz, b] with the commanded acceleration as input.
///
/// # Examples
///
/// ```
/// use looming_core::estimation::{BiasConfig, BiasEkf, Covariance2, EkfConfig, StateAndCovariance};
///
/// let initial = StateAndCovariance {
///     height_m: 3.0,
///     velocity_mps: 0.0,
///     covariance: Covariance2::diagonal(1.0, 0.1),
/// };
/// let mut ekf = BiasEkf::new(EkfConfig::default(), BiasConfig::default(), initial)?;
/// ekf.step(0.0, Some(-0.1))?;
/// let (bias_mps2, var_bias) = ekf.accel_bias();
/// assert!(bias_mps2.is_finite() && var_bias > 0.0);
/// # Ok::<(), looming_core::estimation::EkfError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct BiasEkf {
    config: EkfConfig,
    bias_noise_density: f64,
    x: Vector3<f64>,
    p: Matrix3<f64>,
    last_t_s: Option<f64>,
    held_accel_mps2: f64,
    update_iterations: u32,
}

impl BiasEkf {
    /// A filter started from `initial` and `bias.bias0_mps2`.
    pub fn new(
        config: EkfConfig,
        bias: BiasConfig,
        initial: StateAndCovariance,
    ) -> Result<Self, EkfError> {
        // The two-state filter validates everything it shares with us.
        super::DivergenceEkf::new(config, initial)?;
        let invalid = |parameter, value| EkfError::InvalidConfig { parameter, value };
        if !(bias.bias0_mps2.is_finite()) {
            return Err(invalid("bias0_mps2", bias.bias0_mps2));
        }
        if !(bias.var_bias0.is_finite() && bias.var_bias0 > 0.0) {
            return Err(invalid("var_bias0", bias.var_bias0));
        }
        if !(bias.bias_noise_density.is_finite() && bias.bias_noise_density >= 0.0) {
            return Err(invalid("bias_noise_density", bias.bias_noise_density));
        }
        let c = initial.covariance;
        Ok(Self {
            config,
            bias_noise_density: bias.bias_noise_density,
            x: Vector3::new(initial.height_m, initial.velocity_mps, bias.bias0_mps2),
            p: Matrix3::new(
                c.var_height,
                c.cov_height_velocity,
                0.0,
                c.cov_height_velocity,
                c.var_velocity,
                0.0,
                0.0,
                0.0,
                bias.var_bias0,
            ),
            last_t_s: None,
            held_accel_mps2: 0.0,
            update_iterations: 1,
        })
    }

    /// The same filter with an iterated update; see
    /// [`super::DivergenceEkf::with_update_iterations`].
    pub fn with_update_iterations(mut self, iterations: u32) -> Result<Self, EkfError> {
        if !(1..=super::ekf::MAX_UPDATE_ITERATIONS).contains(&iterations) {
            return Err(EkfError::InvalidConfig {
                parameter: "update_iterations",
                value: f64::from(iterations),
            });
        }
        self.update_iterations = iterations;
        Ok(self)
    }

    /// The estimate of [Z, Vz] with its marginal covariance.
    pub fn state(&self) -> StateAndCovariance {
        StateAndCovariance {
            height_m: self.x[0],
            velocity_mps: self.x[1],
            covariance: Covariance2 {
                var_height: self.p[(0, 0)],
                cov_height_velocity: self.p[(0, 1)],
                var_velocity: self.p[(1, 1)],
            },
        }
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

    /// The bias estimate b (m/s²) and its variance (m²/s⁴).
    pub fn accel_bias(&self) -> (f64, f64) {
        (self.x[2], self.p[(2, 2)])
    }

    /// See [`super::DivergenceEkf::hold_input`].
    pub fn hold_input(&mut self, accel_mps2: f64) -> Result<(), EkfError> {
        self.held_accel_mps2 = checked_input(accel_mps2)?;
        Ok(())
    }

    /// See [`super::DivergenceEkf::step`]: the same order of operations
    /// and guards; on error nothing changes.
    pub fn step(
        &mut self,
        t_s: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        check_step_inputs(t_s, divergence_per_s)?;
        let (mut x, mut p) = (self.x, self.p);
        if let Some(previous_t_s) = self.last_t_s {
            let dt = t_s - previous_t_s;
            if dt <= 0.0 {
                return Err(EkfError::NonIncreasingTime { previous_t_s, t_s });
            }
            let phi = Matrix3::new(1.0, dt, 0.5 * dt * dt, 0.0, 1.0, dt, 0.0, 0.0, 1.0);
            let gamma = Vector3::new(0.5 * dt * dt, dt, 0.0);
            x = phi * x + gamma * self.held_accel_mps2;
            p = phi * p * phi.transpose() + gamma * self.config.accel_noise_var * gamma.transpose();
            p[(2, 2)] += self.bias_noise_density * dt;
            x[0] = self.guard_height(x[0])?;
        }
        let mut innovation_per_s = None;
        let mut innovation_var = None;
        if let Some(divergence_per_s) = divergence_per_s {
            let prior = x;
            let r = self.config.divergence_noise_var;
            let innovation = divergence_per_s - prior[1] / prior[0];
            let (mut h, mut gain, mut s) = (RowVector3::zeros(), Vector3::zeros(), r);
            // Iterated as in `DivergenceEkf::with_update_iterations`; one
            // iteration is the plain EKF update.
            for _ in 0..self.update_iterations {
                let (z, v) = (x[0], x[1]);
                h = RowVector3::new(-v / (z * z), 1.0 / z, 0.0);
                let p_ht = p * h.transpose();
                s = (h * p_ht)[(0, 0)] + r;
                gain = p_ht / s;
                let residual = (divergence_per_s - v / z) - (h * (prior - x))[(0, 0)];
                let next = prior + gain * residual;
                x = next;
                if !(next[0] > 0.0 && next[1].is_finite()) {
                    break;
                }
            }
            let a = Matrix3::identity() - gain * h;
            p = a * p * a.transpose() + gain * r * gain.transpose();
            x[0] = self.guard_height(x[0])?;
            innovation_per_s = Some(innovation);
            innovation_var = Some(s);
        }
        p = 0.5 * (p + p.transpose());
        EkfError::check_finite_state(x.iter().all(|v| v.is_finite()), x[0], x[1])?;
        if !p.iter().all(|v| v.is_finite()) || p.cholesky().is_none() {
            return Err(EkfError::CovarianceNotPositiveDefinite {
                var_height: p[(0, 0)],
                cov_height_velocity: p[(0, 1)],
                var_velocity: p[(1, 1)],
            });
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

    /// See [`super::DivergenceEkf::observe_height`].
    pub fn observe_height(&mut self, height_m: f64, var_m2: f64) -> Result<(), EkfError> {
        (self.x, self.p) = super::height_measurement::updated_three_state(
            &self.x,
            &self.p,
            height_m,
            var_m2,
            self.config.height_floor_m,
        )?;
        Ok(())
    }

    fn guard_height(&self, height_m: f64) -> Result<f64, EkfError> {
        guarded_height(self.config.height_floor_m, height_m)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::estimation::DivergenceEkf;
    use crate::model::DoubleIntegrator;
    use crate::rng::SplitMix64;

    /// A vehicle near 2 m excited by a small command, whose real
    /// acceleration is the command plus a bias the filters are not told
    /// about. Returns the RMS relative height errors of the paper's filter
    /// and of this one after 20 s, and this one's final bias estimate.
    fn relative_errors(bias_mps2: f64) -> (f64, f64, f64) {
        let config = EkfConfig {
            accel_noise_var: 1e-4,
            divergence_noise_var: 1e-4,
            height_floor_m: Some(0.05),
        };
        let initial = StateAndCovariance {
            height_m: 3.0,
            velocity_mps: 0.0,
            covariance: Covariance2::diagonal(4.0, 1.0),
        };
        let bias = BiasConfig {
            bias_noise_density: 1e-5,
            ..BiasConfig::default()
        };
        let mut paper = DivergenceEkf::new(config, initial).unwrap();
        let mut biased = BiasEkf::new(config, bias, initial).unwrap();
        let mut vehicle = DoubleIntegrator::new(2.0, 0.0);
        let mut noise = SplitMix64::new(3);
        let dt = 1.0 / 30.0;
        let (mut sum_paper, mut sum_biased, mut count) = (0.0, 0.0, 0);
        for k in 0..1800 {
            let t = k as f64 * dt;
            // Cancel the bias in the command so that the vehicle's real
            // motion is the same small oscillation in both cases.
            let accel = -0.1 * (core::f64::consts::TAU * t / 6.0).cos() - bias_mps2;
            let measured = vehicle.divergence_per_s() + 0.01 * noise.next_gaussian();
            let a = paper.step(t, Some(measured)).unwrap().state;
            let b = biased.step(t, Some(measured)).unwrap().state;
            paper.hold_input(accel).unwrap();
            biased.hold_input(accel).unwrap();
            if t > 20.0 {
                sum_paper += ((a.height_m - vehicle.height_m) / vehicle.height_m).powi(2);
                sum_biased += ((b.height_m - vehicle.height_m) / vehicle.height_m).powi(2);
                count += 1;
            }
            vehicle.step(accel + bias_mps2, dt);
        }
        (
            (sum_paper / count as f64).sqrt(),
            (sum_biased / count as f64).sqrt(),
            biased.accel_bias().0,
        )
    }

    #[test]
    fn estimates_an_unknown_trim_bias() {
        let (paper, biased, bias) = relative_errors(0.05);
        std::eprintln!("bias 0.05: paper {paper}, bias EKF {biased}, b = {bias}");
        assert!(biased < 0.02, "bias EKF height error {biased}");
        assert!(
            paper > 2.0 * biased,
            "paper EKF {paper} vs bias EKF {biased}"
        );
        assert!((bias - 0.05).abs() < 0.01, "bias estimate {bias}");
    }

    #[test]
    fn matches_the_paper_filter_without_bias() {
        let (paper, biased, bias) = relative_errors(0.0);
        assert!(paper < 0.02 && biased < 0.02, "{paper} {biased}");
        assert!(bias.abs() < 0.01, "bias estimate {bias}");
    }

    #[test]
    fn refused_steps_leave_the_filter_unchanged() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.3,
            covariance: Covariance2::diagonal(1.0, 1.0),
        };
        let mut ekf = BiasEkf::new(EkfConfig::default(), BiasConfig::default(), initial).unwrap();
        ekf.step(0.0, Some(-0.15)).unwrap();
        let before = ekf.clone();
        assert!(ekf.step(0.0, None).is_err());
        assert!(ekf.hold_input(f64::NAN).is_err());
        assert!(ekf.step(0.1, Some(f64::NAN)).is_err());
        assert!(ekf.step(100.0, None).is_err());
        assert_eq!(ekf, before);
    }
    /// Relative agreement to 1e-9 (or both NaN, or equal).
    fn near(a: f64, b: f64) -> bool {
        (a.is_nan() && b.is_nan()) || a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
    }

    /// With the bias known to be zero (a negligible variance that never
    /// grows) the three-state filter is the paper's, step by step: the
    /// state, the innovation and its variance, with one update iteration
    /// and with three, and the same refusals, leaving it unchanged.
    #[test]
    #[allow(clippy::panic)]
    fn with_a_known_zero_bias_it_is_the_paper_filter_step_by_step() {
        let config = EkfConfig {
            accel_noise_var: 1e-3,
            divergence_noise_var: 1e-5,
            height_floor_m: Some(0.05),
        };
        let known = BiasConfig {
            bias0_mps2: 0.0,
            var_bias0: 1e-300,
            bias_noise_density: 0.0,
        };
        let initial = StateAndCovariance {
            height_m: 5.0,
            velocity_mps: -0.2,
            covariance: Covariance2::diagonal(4.0, 1.0),
        };
        let mut noise = SplitMix64::new(11);
        let mut steps = std::vec::Vec::new();
        let mut t_s = 0.0;
        for k in 0..600 {
            let accel = 0.3 * (k as f64 * 0.05).sin();
            let d = (k % 13 != 0).then(|| -0.1 + 0.05 * noise.next_gaussian());
            steps.push((t_s, d, accel));
            t_s += 0.02 + 0.03 * noise.next_f64();
        }
        // Refusals: time not increasing, a NaN measurement, a height
        // driven below zero without a floor is floored here instead, and
        // a measurement so large the velocity overflows.
        steps.push((t_s - 1.0, Some(-0.1), 0.0));
        steps.push((t_s + 0.1, Some(f64::NAN), 0.0));
        steps.push((t_s + 0.2, Some(f64::MAX), 0.0));
        for iterations in [1, 3] {
            let mut paper = DivergenceEkf::new(config, initial)
                .unwrap()
                .with_update_iterations(iterations)
                .unwrap();
            let mut biased = BiasEkf::new(config, known, initial)
                .unwrap()
                .with_update_iterations(iterations)
                .unwrap();
            assert_eq!(biased.config(), &config);
            for &(t_s, d, accel) in &steps {
                let before = biased.clone();
                match (paper.step(t_s, d), biased.step(t_s, d)) {
                    (Ok(want), Ok(got)) => {
                        let (w, g) = (want.state, got.state);
                        assert!(near(w.height_m, g.height_m), "{t_s}: {w:?} vs {g:?}");
                        assert!(
                            near(w.velocity_mps, g.velocity_mps),
                            "{t_s}: {w:?} vs {g:?}"
                        );
                        let (wc, gc) = (w.covariance, g.covariance);
                        assert!(near(wc.var_height, gc.var_height), "{wc:?} vs {gc:?}");
                        assert!(near(wc.var_velocity, gc.var_velocity), "{wc:?} vs {gc:?}");
                        assert_eq!(want.innovation_per_s.is_some(), d.is_some());
                        assert!(near(
                            want.innovation_per_s.unwrap_or(0.0),
                            got.innovation_per_s.unwrap_or(0.0)
                        ));
                        assert!(near(
                            want.innovation_var.unwrap_or(0.0),
                            got.innovation_var.unwrap_or(0.0)
                        ));
                        paper.hold_input(accel).unwrap();
                        biased.hold_input(accel).unwrap();
                    }
                    (Err(want), Err(got)) => {
                        assert_eq!(
                            core::mem::discriminant(&want),
                            core::mem::discriminant(&got),
                            "{t_s} {d:?}: {want:?} vs {got:?}"
                        );
                        assert_eq!(biased, before, "a refused step changed the filter");
                    }
                    (want, got) => panic!("{t_s} {d:?}: {want:?} vs {got:?}"),
                }
            }
        }
    }

    #[test]
    fn update_iterations_are_checked() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: 0.0,
            covariance: Covariance2::diagonal(1.0, 1.0),
        };
        let ekf = BiasEkf::new(EkfConfig::default(), BiasConfig::default(), initial).unwrap();
        assert!(ekf.clone().with_update_iterations(0).is_err());
        assert!(ekf.clone().with_update_iterations(3).is_ok());
        let too_many = crate::estimation::ekf::MAX_UPDATE_ITERATIONS + 1;
        assert!(ekf.with_update_iterations(too_many).is_err());
    }
}
