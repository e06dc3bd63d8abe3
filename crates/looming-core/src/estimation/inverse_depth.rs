//! An EKF in inverse depth: [D, ρ, b] with ρ = 1/Z, whose measurement is
//! linear.
//!
//! ## Why
//!
//! The paper's state [Z, Vz] sees the divergence through the nonlinear
//! `h(x) = Vz/Z`. When the height is only weakly observable (a hover that
//! oscillates by a few centimetres, a slow descent) that nonlinearity
//! biases the filter as soon as its measurement noise `r` is set to the
//! real noise of the vision: fed the true divergence of a rendered ±5 cm
//! hover at 1.5 m plus white noise of std 0.002 1/s with `r` = 0.002², the
//! paper's EKF settles 16 % high and its iterated form 14 % low, with NEES
//! 20–30. Both are right only when `r` is inflated 25 times above the real
//! noise, and their variances are then 10 times too large: honest neither
//! way. Put in inverse depth (as monocular SLAM does for its features:
//! Civera, Davison & Montiel 2008), the measured quantity is a state and
//! the update is the exact linear Kalman update; the nonlinearity moves to
//! the prediction, where it acts over one frame interval only. On the same
//! data this filter is within 1–2 % with NEES about 1.
//!
//! ## Model
//!
//! With `D = Vz/Z` (1/s, < 0 approaching), `ρ = 1/Z` (1/m, > 0) and the
//! acceleration bias `b` (m/s²), the double integrator `Ż = Vz`,
//! `V̇z = μ + b + w` reads
//!
//! ```text
//! Ḋ = (μ + b)·ρ − D²,   ρ̇ = −D·ρ,   ḃ = w_b,      measured: D + v
//! ```
//!
//! with the held command μ (m/s², > 0 up), `w` the acceleration noise of
//! variance `q` held over each step as in the paper's Eq. 9, `w_b` a random
//! walk of density `q_b` and `v` of variance `r`. A step over `dt`
//!
//! 1. integrates the state with the midpoint rule in substeps of at most
//!    [`MAX_SUBSTEP_S`], and shorter where the dynamics are fast (each
//!    substep at most [`MAX_SUBSTEP_RATE`] divided by the fastest rate
//!    `max(|D|, √|(μ + b)·ρ|)`: near touchdown |D| reaches tens of 1/s),
//!    and the transition Φ as the product of the
//!    substeps' `I + h·A` (A the Jacobian of the right-hand side), then
//!    `P = Φ P Φᵀ + G q Gᵀ + diag(0, 0, q_b·dt)` with
//!    `G = [ρ·dt, −ρ²·dt²/2, 0]ᵀ` (an acceleration error held over the
//!    step moves Vz by w·dt and Z by w·dt²/2);
//! 2. updates with `H = [1, 0, 0]`: `S = P₀₀ + r`, `K = P Hᵀ/S`,
//!    `x += K (D − x₀)`, Joseph form for P. No relinearisation is needed.
//!
//! The estimate is reported as [Z, Vz] = [1/ρ, D/ρ] with the covariance
//! carried through the Jacobian of that map (first order: honest while
//! `σ_ρ/ρ` is small, which is when a height is worth reporting).
//!
//! Without a bias (`bias: None`) `b` stays exactly 0 (zero variance, no
//! random walk): the paper's model in other coordinates.
//!
//! Step order and guards are those of [`super::DivergenceEkf`]: a refused
//! step leaves the filter as it was. A height floor caps ρ at `1/floor`.

use nalgebra::{Matrix2, Matrix3, Vector3};

use super::ekf::{check_step_inputs, checked_input, guarded_height};
use super::{BiasConfig, Covariance2, EkfConfig, EkfError, StateAndCovariance, StepOutput};

/// Longest substep of the prediction's integration (s).
pub const MAX_SUBSTEP_S: f64 = 0.01;

/// Largest substep times the fastest rate of the dynamics (dimensionless):
/// the midpoint rule is accurate and stable well inside it.
pub const MAX_SUBSTEP_RATE: f64 = 0.05;

/// Most substeps one prediction takes (a longer gap is integrated in this
/// many longer substeps).
const MAX_SUBSTEPS: usize = 10_000;

/// The inverse-depth EKF on [D, ρ, b].
///
/// # Examples
///
/// ```
/// use looming_core::estimation::{Covariance2, EkfConfig, InverseDepthEkf, StateAndCovariance};
///
/// let initial = StateAndCovariance {
///     height_m: 3.0,
///     velocity_mps: 0.0,
///     covariance: Covariance2::diagonal(1.0, 0.1),
/// };
/// let mut filter = InverseDepthEkf::new(EkfConfig::default(), None, initial)?;
/// // A 2 m high vehicle descending at 0.5 m/s sees D = −0.25 1/s.
/// for k in 0..60 {
///     let t_s = k as f64 / 30.0;
///     filter.step(t_s, Some(-0.5 / (2.0 - 0.5 * t_s)))?;
///     filter.hold_input(0.0)?;
/// }
/// assert!(filter.state().divergence_per_s() < 0.0);
/// # Ok::<(), looming_core::estimation::EkfError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDepthEkf {
    config: EkfConfig,
    /// Density q_b of the bias random walk (m²/s⁵); 0 without a bias.
    bias_noise_density: f64,
    /// [D (1/s), ρ (1/m), b (m/s²)].
    x: Vector3<f64>,
    /// Its covariance.
    p: Matrix3<f64>,
    last_t_s: Option<f64>,
    held_accel_mps2: f64,
}

impl InverseDepthEkf {
    /// A filter started from `initial` (in [Z, Vz], converted to first
    /// order), estimating the acceleration bias when `bias` is set.
    pub fn new(
        config: EkfConfig,
        bias: Option<BiasConfig>,
        initial: StateAndCovariance,
    ) -> Result<Self, EkfError> {
        // The paper's filter validates everything it shares with us.
        super::DivergenceEkf::new(config, initial)?;
        let (bias0_mps2, var_bias0, bias_noise_density) = match bias {
            None => (0.0, 0.0, 0.0),
            Some(bias) => {
                // So does the bias filter for the bias settings.
                super::BiasEkf::new(config, bias, initial)?;
                (bias.bias0_mps2, bias.var_bias0, bias.bias_noise_density)
            }
        };
        let (z, v) = (initial.height_m, initial.velocity_mps);
        let c = initial.covariance;
        // d(D, ρ)/d(Z, Vz) at the initial guess.
        let j = Matrix2::new(-v / (z * z), 1.0 / z, -1.0 / (z * z), 0.0);
        let p2 =
            j * Matrix2::new(
                c.var_height,
                c.cov_height_velocity,
                c.cov_height_velocity,
                c.var_velocity,
            ) * j.transpose();
        let mut p = Matrix3::zeros();
        p.fixed_view_mut::<2, 2>(0, 0).copy_from(&p2);
        p[(2, 2)] = var_bias0;
        Ok(Self {
            config,
            bias_noise_density,
            x: Vector3::new(v / z, 1.0 / z, bias0_mps2),
            p,
            last_t_s: None,
            held_accel_mps2: 0.0,
        })
    }

    /// The estimate of [Z, Vz] = [1/ρ, D/ρ] with its covariance (first
    /// order).
    pub fn state(&self) -> StateAndCovariance {
        let (d, rho) = (self.x[0], self.x[1]);
        // d(Z, Vz)/d(D, ρ).
        let j = Matrix2::new(0.0, -1.0 / (rho * rho), 1.0 / rho, -d / (rho * rho));
        let c = j * self.p.fixed_view::<2, 2>(0, 0) * j.transpose();
        StateAndCovariance {
            height_m: 1.0 / rho,
            velocity_mps: d / rho,
            covariance: Covariance2 {
                var_height: c[(0, 0)],
                cov_height_velocity: 0.5 * (c[(0, 1)] + c[(1, 0)]),
                var_velocity: c[(1, 1)],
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

    /// The bias estimate b (m/s²) and its variance (m²/s⁴); (0, 0) for a
    /// filter without a bias.
    pub fn accel_bias(&self) -> (f64, f64) {
        (self.x[2], self.p[(2, 2)])
    }

    /// Whether the filter estimates an acceleration bias.
    pub fn estimates_bias(&self) -> bool {
        self.p[(2, 2)] > 0.0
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
            let dt_s = t_s - previous_t_s;
            if dt_s <= 0.0 {
                return Err(EkfError::NonIncreasingTime { previous_t_s, t_s });
            }
            (x, p) = self.predicted(dt_s);
            x[1] = self.guarded_inverse_depth(x[1])?;
        }
        let mut innovation_per_s = None;
        let mut innovation_var = None;
        if let Some(divergence_per_s) = divergence_per_s {
            let r = self.config.divergence_noise_var;
            // H = [1, 0, 0]: S = P₀₀ + r, K = P Hᵀ / S.
            let innovation = divergence_per_s - x[0];
            let s = p[(0, 0)] + r;
            let gain = p.column(0) / s;
            x += gain * innovation;
            let mut a = Matrix3::identity();
            a.column_mut(0).axpy(-1.0, &gain, 1.0);
            p = a * p * a.transpose() + gain * r * gain.transpose();
            x[1] = self.guarded_inverse_depth(x[1])?;
            innovation_per_s = Some(innovation);
            innovation_var = Some(s);
        }
        p = 0.5 * (p + p.transpose());
        let block_positive = p.fixed_view::<2, 2>(0, 0).into_owned().cholesky().is_some();
        EkfError::check_finite_state(x.iter().all(|v| v.is_finite()), 1.0 / x[1], x[0] / x[1])?;
        if !(p.iter().all(|v| v.is_finite()) && block_positive && p[(2, 2)] >= 0.0) {
            let state = Self {
                x,
                p,
                ..self.clone()
            }
            .state();
            return Err(EkfError::CovarianceNotPositiveDefinite {
                var_height: state.covariance.var_height,
                cov_height_velocity: state.covariance.cov_height_velocity,
                var_velocity: state.covariance.var_velocity,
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

    /// The state and covariance `dt_s` later with the held input: the
    /// model's equations integrated by the midpoint rule, Φ the product of
    /// the substeps' linearisations (module docs).
    fn predicted(&self, dt_s: f64) -> (Vector3<f64>, Matrix3<f64>) {
        let mu = self.held_accel_mps2;
        let (d, rho, b) = (self.x[0], self.x[1], self.x[2]);
        let fastest_rate_per_s = d.abs().max(libm::sqrt(((mu + b) * rho).abs()));
        let longest_substep_s = MAX_SUBSTEP_S.min(MAX_SUBSTEP_RATE / fastest_rate_per_s);
        let substeps = (libm::ceil(dt_s / longest_substep_s) as usize).clamp(1, MAX_SUBSTEPS);
        let h = dt_s / substeps as f64;
        let rate = |x: &Vector3<f64>| {
            let (d, rho, b) = (x[0], x[1], x[2]);
            Vector3::new((mu + b) * rho - d * d, -d * rho, 0.0)
        };
        let jacobian = |x: &Vector3<f64>| {
            let (d, rho, b) = (x[0], x[1], x[2]);
            Matrix3::new(-2.0 * d, mu + b, rho, -rho, -d, 0.0, 0.0, 0.0, 0.0)
        };
        let mut x = self.x;
        let mut phi = Matrix3::identity();
        for _ in 0..substeps {
            let midpoint = x + rate(&x) * (0.5 * h);
            phi = (Matrix3::identity() + jacobian(&midpoint) * h) * phi;
            x += rate(&midpoint) * h;
        }
        let rho = self.x[1];
        let g = Vector3::new(rho * dt_s, -0.5 * rho * rho * dt_s * dt_s, 0.0);
        let mut p =
            phi * self.p * phi.transpose() + g * self.config.accel_noise_var * g.transpose();
        p[(2, 2)] += self.bias_noise_density * dt_s;
        (x, p)
    }

    /// Observes the height directly (m) with variance `var_m2` (m²), as
    /// the two-coordinate filters do ([`super::DivergenceEkf::observe_height`]),
    /// here as the inverse depth it implies: `ρ_obs = 1/Z_obs` with variance
    /// `var_m2 / Z_obs⁴` (first order), `H = [0, 1, 0]`, Joseph form. On
    /// error nothing changes.
    pub fn observe_height(&mut self, height_m: f64, var_m2: f64) -> Result<(), EkfError> {
        super::height_measurement::checked(height_m, var_m2)?;
        let observed_rho = 1.0 / height_m;
        let var_rho = var_m2 / (height_m * height_m * height_m * height_m);
        let (mut x, p) = (self.x, self.p);
        let s = p[(1, 1)] + var_rho;
        let gain = p.column(1) / s;
        x += gain * (observed_rho - x[1]);
        let mut a = Matrix3::identity();
        a.column_mut(1).axpy(-1.0, &gain, 1.0);
        let mut p = a * p * a.transpose() + gain * var_rho * gain.transpose();
        p = 0.5 * (p + p.transpose());
        x[1] = self.guarded_inverse_depth(x[1])?;
        EkfError::check_finite_state(x.iter().all(|v| v.is_finite()), 1.0 / x[1], x[0] / x[1])?;
        if p.fixed_view::<2, 2>(0, 0).into_owned().cholesky().is_none() {
            return Err(EkfError::CovarianceNotPositiveDefinite {
                var_height: p[(1, 1)] / (x[1] * x[1] * x[1] * x[1]),
                cov_height_velocity: f64::NAN,
                var_velocity: f64::NAN,
            });
        }
        self.x = x;
        self.p = p;
        Ok(())
    }

    /// ρ after the height floor (capped at `1/floor`) or the refusal of a
    /// non-positive height.
    fn guarded_inverse_depth(&self, rho_per_m: f64) -> Result<f64, EkfError> {
        if rho_per_m.is_nan() || rho_per_m <= 0.0 {
            // A non-positive ρ is a height at or beyond infinity: no floor
            // recovers that.
            return Err(EkfError::HeightNotPositive {
                height_m: 1.0 / rho_per_m,
            });
        }
        Ok(1.0 / guarded_height(self.config.height_floor_m, 1.0 / rho_per_m)?)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::estimation::DivergenceEkf;
    use crate::model::DoubleIntegrator;
    use crate::rng::SplitMix64;

    const DT_S: f64 = 1.0 / 30.0;

    /// A hover at 1.5 m oscillating by ±5 cm with a 3 s period (the
    /// weakly observable case of the module docs), its true divergence
    /// plus white noise of std `noise_per_s`, and the exact command; the
    /// filter is told `q = accel_noise_var` and the true `r`. Runs the
    /// filter `make` gives for 20 s from a 50 % high guess and returns its
    /// mean relative height error and mean NEES after 10 s.
    fn hover(
        noise_per_s: f64,
        accel_noise_var: f64,
        seed: u64,
        make: impl Fn(EkfConfig, StateAndCovariance) -> Filter,
    ) -> (f64, f64) {
        let config = EkfConfig {
            accel_noise_var,
            divergence_noise_var: noise_per_s * noise_per_s,
            height_floor_m: None,
        };
        let initial = StateAndCovariance {
            height_m: 2.25,
            velocity_mps: 0.0,
            covariance: Covariance2::diagonal(0.75 * 0.75, 1.0),
        };
        let mut filter = make(config, initial);
        let omega = core::f64::consts::TAU / 3.0;
        let amplitude_m = 0.05;
        let mut vehicle = DoubleIntegrator::new(1.5, amplitude_m * omega);
        let mut noise = SplitMix64::new(seed);
        let (mut error_sum, mut nees_sum, mut count) = (0.0, 0.0, 0);
        for k in 0..600 {
            let t_s = k as f64 * DT_S;
            let accel = -amplitude_m * omega * omega * (omega * t_s).sin();
            let measured = vehicle.divergence_per_s() + noise_per_s * noise.next_gaussian();
            let state = filter.step(t_s, measured);
            filter.hold(accel);
            if t_s > 10.0 {
                let error_m = state.height_m - vehicle.height_m;
                error_sum += error_m / vehicle.height_m;
                nees_sum += error_m * error_m / state.covariance.var_height;
                count += 1;
            }
            vehicle.step(accel, DT_S);
        }
        (error_sum / count as f64, nees_sum / count as f64)
    }

    enum Filter {
        Paper(DivergenceEkf),
        Inverse(InverseDepthEkf),
    }

    impl Filter {
        fn step(&mut self, t_s: f64, measured: f64) -> StateAndCovariance {
            match self {
                Self::Paper(f) => f.step(t_s, Some(measured)).unwrap().state,
                Self::Inverse(f) => f.step(t_s, Some(measured)).unwrap().state,
            }
        }
        fn hold(&mut self, accel: f64) {
            match self {
                Self::Paper(f) => f.hold_input(accel).unwrap(),
                Self::Inverse(f) => f.hold_input(accel).unwrap(),
            }
        }
    }

    /// Mean error and NEES over eight noise seeds of the inverse-depth
    /// filter and of the iterated paper EKF.
    fn hover_over_seeds(accel_noise_var: f64) -> [(f64, f64); 2] {
        let mut sums = [(0.0, 0.0); 2];
        let seeds = 1..=8u64;
        let n = seeds.clone().count() as f64;
        for seed in seeds {
            let runs = [
                hover(0.002, accel_noise_var, seed, |config, initial| {
                    Filter::Inverse(InverseDepthEkf::new(config, None, initial).unwrap())
                }),
                hover(0.002, accel_noise_var, seed, |config, initial| {
                    Filter::Paper(
                        DivergenceEkf::new(config, initial)
                            .unwrap()
                            .with_update_iterations(5)
                            .unwrap(),
                    )
                }),
            ];
            for (sum, (error, nees)) in sums.iter_mut().zip(runs) {
                sum.0 += error / n;
                sum.1 += nees / n;
            }
        }
        std::eprintln!(
            "q = {accel_noise_var}: inverse depth error {:+.4}, NEES {:.2}; \
             iterated paper EKF error {:+.4}, NEES {:.2}",
            sums[0].0,
            sums[0].1,
            sums[1].0,
            sums[1].1
        );
        sums
    }

    #[test]
    fn a_weakly_excited_hover_is_honest_when_its_noise_is_known() {
        let [(error, nees), _] = hover_over_seeds(1e-6);
        assert!(error.abs() < 0.01, "{error}");
        assert!((0.5..2.0).contains(&nees), "{nees}");
    }

    #[test]
    fn an_overstated_acceleration_noise_biases_the_paper_form_but_not_this_one() {
        // q = 0.01 (the command-line default) where the command is exact.
        let [(error, nees), (paper_error, paper_nees)] = hover_over_seeds(0.01);
        assert!(error.abs() < 0.02, "{error}");
        assert!(nees < 2.0, "{nees}");
        assert!(paper_error.abs() > 0.05, "{paper_error}");
        assert!(paper_nees > 4.0, "{paper_nees}");
    }

    #[test]
    fn estimates_an_unknown_trim_bias() {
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
        let bias_mps2 = 0.05;
        let mut filter = InverseDepthEkf::new(config, Some(bias), initial).unwrap();
        let mut vehicle = DoubleIntegrator::new(2.0, 0.0);
        let mut noise = SplitMix64::new(3);
        let (mut sum, mut count) = (0.0, 0);
        for k in 0..1800 {
            let t_s = k as f64 * DT_S;
            let accel = -0.1 * (core::f64::consts::TAU * t_s / 6.0).cos() - bias_mps2;
            let measured = vehicle.divergence_per_s() + 0.01 * noise.next_gaussian();
            let state = filter.step(t_s, Some(measured)).unwrap().state;
            filter.hold_input(accel).unwrap();
            if t_s > 20.0 {
                sum += ((state.height_m - vehicle.height_m) / vehicle.height_m).powi(2);
                count += 1;
            }
            vehicle.step(accel + bias_mps2, DT_S);
        }
        let rms = (sum / f64::from(count)).sqrt();
        let (estimated_bias, _) = filter.accel_bias();
        assert!(rms < 0.02, "height error {rms}");
        assert!(
            (estimated_bias - bias_mps2).abs() < 0.01,
            "{estimated_bias}"
        );
    }

    #[test]
    fn reports_the_state_it_was_started_from() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.4,
            covariance: Covariance2 {
                var_height: 0.5,
                cov_height_velocity: 0.05,
                var_velocity: 0.2,
            },
        };
        let filter = InverseDepthEkf::new(EkfConfig::default(), None, initial).unwrap();
        let state = filter.state();
        assert!((state.height_m - 2.0).abs() < 1e-12);
        assert!((state.velocity_mps + 0.4).abs() < 1e-12);
        // The two first-order maps are each other's inverse.
        assert!((state.covariance.var_height - 0.5).abs() < 1e-12);
        assert!((state.covariance.cov_height_velocity - 0.05).abs() < 1e-12);
        assert!((state.covariance.var_velocity - 0.2).abs() < 1e-12);
        assert!(!filter.estimates_bias());
    }

    #[test]
    fn predicts_a_known_fall_exactly() {
        // From 2 m at −0.5 m/s with a constant 0.1 m/s² up, noise-free:
        // the integrated state after 1 s is the double integrator's.
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.5,
            covariance: Covariance2::diagonal(0.1, 0.1),
        };
        let mut filter = InverseDepthEkf::new(EkfConfig::default(), None, initial).unwrap();
        filter.step(0.0, None).unwrap();
        filter.hold_input(0.1).unwrap();
        let state = filter.step(1.0, None).unwrap().state;
        let (z, v) = (2.0 - 0.5 + 0.05, -0.5 + 0.1);
        assert!((state.height_m - z).abs() < 1e-4, "{}", state.height_m);
        assert!(
            (state.velocity_mps - v).abs() < 1e-4,
            "{}",
            state.velocity_mps
        );
    }

    #[test]
    fn a_height_observation_pulls_the_height_and_shrinks_its_variance() {
        let initial = StateAndCovariance {
            height_m: 3.0,
            velocity_mps: 0.0,
            covariance: Covariance2::diagonal(1.0, 0.1),
        };
        let mut filter = InverseDepthEkf::new(EkfConfig::default(), None, initial).unwrap();
        filter.observe_height(2.0, 0.01).unwrap();
        let state = filter.state();
        assert!((state.height_m - 2.0).abs() < 0.05, "{}", state.height_m);
        assert!(state.covariance.var_height < 0.02, "{:?}", state.covariance);
        let before = filter.clone();
        assert!(filter.observe_height(-1.0, 0.01).is_err());
        assert!(filter.observe_height(2.0, f64::NAN).is_err());
        assert_eq!(filter, before);
    }

    /// The height fix is the linear Kalman update of ρ with the observed
    /// `1/Z` and its first-order variance `σ²/Z⁴`; the floor caps ρ.
    #[test]
    fn a_height_observation_is_the_linear_update_of_the_inverse_depth() {
        let initial = StateAndCovariance {
            height_m: 3.0,
            velocity_mps: -0.3,
            covariance: Covariance2 {
                var_height: 1.0,
                cov_height_velocity: 0.1,
                var_velocity: 0.1,
            },
        };
        let mut filter = InverseDepthEkf::new(EkfConfig::default(), None, initial).unwrap();
        let (x0, p0) = (filter.x, filter.p);
        let (height_m, var_m2) = (2.0, 0.01);
        filter.observe_height(height_m, var_m2).unwrap();
        let var_rho = var_m2 / height_m.powi(4);
        let s = p0[(1, 1)] + var_rho;
        let gain = p0.column(1) / s;
        let x = x0 + gain * (1.0 / height_m - x0[1]);
        let p = p0 - gain * gain.transpose() * s;
        for i in 0..3 {
            assert!(
                (filter.x[i] - x[i]).abs() < 1e-12,
                "{:?} vs {x:?}",
                filter.x
            );
            for j in 0..3 {
                assert!(
                    (filter.p[(i, j)] - p[(i, j)]).abs() < 1e-12,
                    "{:?} vs {p:?}",
                    filter.p
                );
            }
        }
        // Below the floor: the height is the floor.
        let floored = EkfConfig {
            height_floor_m: Some(0.5),
            ..EkfConfig::default()
        };
        let mut filter = InverseDepthEkf::new(floored, None, initial).unwrap();
        filter.observe_height(0.1, 1e-8).unwrap();
        assert!(
            (filter.state().height_m - 0.5).abs() < 1e-12,
            "{:?}",
            filter.state()
        );
    }

    /// From an almost exactly known state, one prediction adds the
    /// acceleration noise as the [Z, Vz] filter does, `q Γ Γᵀ` with
    /// Γ = [dt²/2, dt] (to first order in dt).
    #[test]
    fn the_prediction_adds_the_acceleration_noise_of_the_height_form() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.5,
            covariance: Covariance2::diagonal(1e-16, 1e-16),
        };
        let config = EkfConfig {
            accel_noise_var: 1.0,
            ..EkfConfig::default()
        };
        let mut filter = InverseDepthEkf::new(config, None, initial).unwrap();
        let dt_s = 0.02;
        filter.step(0.0, None).unwrap();
        let c = filter.step(dt_s, None).unwrap().state.covariance;
        let expected = [0.25 * dt_s.powi(4), 0.5 * dt_s.powi(3), dt_s * dt_s];
        let got = [c.var_height, c.cov_height_velocity, c.var_velocity];
        for (g, e) in got.iter().zip(expected) {
            assert!((g - e).abs() < 0.05 * e, "{got:?} vs {expected:?}");
        }
    }

    /// Φ is the linearisation of the predicted state: the covariance it
    /// propagates (q = 0) matches the finite-difference Jacobian of the
    /// filter's own prediction, Φ_fd P Φ_fdᵀ, to the midpoint rule's
    /// second-order difference.
    #[test]
    fn the_prediction_propagates_the_covariance_by_its_own_jacobian() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -1.0,
            covariance: Covariance2 {
                var_height: 0.3,
                cov_height_velocity: 0.05,
                var_velocity: 0.1,
            },
        };
        let config = EkfConfig {
            accel_noise_var: 0.0,
            ..EkfConfig::default()
        };
        let bias = BiasConfig {
            bias0_mps2: 0.3,
            var_bias0: 0.02,
            bias_noise_density: 0.0,
        };
        let mut filter = InverseDepthEkf::new(config, Some(bias), initial).unwrap();
        filter.hold_input(0.8).unwrap();
        let dt_s = 0.2;
        let (_, p) = filter.predicted(dt_s);
        let mut phi = Matrix3::zeros();
        for j in 0..3 {
            let step = 1e-6 * filter.x[j].abs().max(1.0);
            let mut plus = filter.clone();
            let mut minus = filter.clone();
            plus.x[j] += step;
            minus.x[j] -= step;
            let column = (plus.predicted(dt_s).0 - minus.predicted(dt_s).0) / (2.0 * step);
            phi.set_column(j, &column);
        }
        let expected = phi * filter.p * phi.transpose();
        for i in 0..3 {
            for j in 0..3 {
                let scale = (expected[(i, i)] * expected[(j, j)]).sqrt();
                assert!(
                    (p[(i, j)] - expected[(i, j)]).abs() < 0.02 * scale,
                    "({i}, {j}): {p:?} vs {expected:?}"
                );
            }
        }
    }

    #[test]
    fn a_fast_final_approach_stays_finite() {
        // Down to 5 cm at 0.5 m/s: D reaches −10 1/s, 3 × the 1/MAX_SUBSTEP_S
        // that a fixed substep would need.
        let initial = StateAndCovariance {
            height_m: 1.0,
            velocity_mps: -0.5,
            covariance: Covariance2::diagonal(0.1, 0.1),
        };
        let config = EkfConfig {
            height_floor_m: Some(0.02),
            ..EkfConfig::default()
        };
        let mut filter =
            InverseDepthEkf::new(config, Some(BiasConfig::default()), initial).unwrap();
        let mut vehicle = DoubleIntegrator::new(1.0, -0.5);
        for k in 0..57 {
            let out = filter
                .step(k as f64 * DT_S, Some(vehicle.divergence_per_s()))
                .unwrap();
            assert!(out.state.height_m.is_finite() && out.state.covariance.is_positive_definite());
            filter.hold_input(0.0).unwrap();
            vehicle.step(0.0, DT_S);
        }
        assert!(vehicle.height_m < 0.1);
        assert!((filter.state().height_m - vehicle.height_m).abs() < 0.02);
    }

    #[test]
    fn refused_steps_leave_the_filter_unchanged() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.3,
            covariance: Covariance2::diagonal(1.0, 1.0),
        };
        let mut filter =
            InverseDepthEkf::new(EkfConfig::default(), Some(BiasConfig::default()), initial)
                .unwrap();
        filter.step(0.0, Some(-0.15)).unwrap();
        let before = filter.clone();
        assert!(filter.step(0.0, None).is_err());
        assert!(filter.hold_input(f64::NAN).is_err());
        assert!(filter.step(0.1, Some(f64::NAN)).is_err());
        assert_eq!(filter, before);
    }

    #[test]
    fn covariance_stays_symmetric_and_positive_on_noisy_descents() {
        let mut noise = SplitMix64::new(11);
        for _ in 0..20 {
            let height_m = 2.0 + 2.0 * noise.next_f64();
            let initial = StateAndCovariance {
                height_m,
                velocity_mps: noise.next_gaussian() * 0.3,
                covariance: Covariance2::diagonal((0.4 * height_m).powi(2), 0.25),
            };
            let mut filter =
                InverseDepthEkf::new(EkfConfig::default(), Some(BiasConfig::default()), initial)
                    .unwrap();
            let mut vehicle = DoubleIntegrator::new(3.0, -0.3);
            for k in 0..150 {
                let measured = vehicle.divergence_per_s() + 0.01 * noise.next_gaussian();
                let out = filter.step(k as f64 * DT_S, Some(measured)).unwrap();
                let c = out.state.covariance;
                assert!(c.is_positive_definite(), "{c:?}");
                assert!(out.state.height_m > 0.0);
                // A measured command: the vehicle's plus accelerometer noise.
                filter
                    .hold_input(0.05 + 0.1 * noise.next_gaussian())
                    .unwrap();
                vehicle.step(0.05, DT_S);
            }
        }
    }
}
