//! Either filter behind one type, for code that lets its user choose, with
//! an optional innovation gate in front of it.

use super::{
    BiasEkf, DivergenceEkf, EkfError, GateConfig, InnovationGate, InverseDepthEkf,
    StateAndCovariance, StepOutput,
};

/// The paper's EKF, the three-state one or the inverse-depth one, with the
/// same step API, and optionally an [`InnovationGate`].
///
/// # Examples
///
/// ```
/// use looming_core::estimation::{
///     BiasConfig, BiasEkf, Covariance2, EkfConfig, Estimator, StateAndCovariance,
/// };
///
/// let initial = StateAndCovariance {
///     height_m: 2.0,
///     velocity_mps: 0.0,
///     covariance: Covariance2::diagonal(1.0, 0.1),
/// };
/// let filter = BiasEkf::new(EkfConfig::default(), BiasConfig::default(), initial)?;
/// let mut estimator = Estimator::from(filter);
/// estimator.step(0.0, Some(-0.1))?;
/// estimator.hold_input(-0.2)?;
/// assert!(estimator.state().height_m > 0.0);
/// # Ok::<(), looming_core::estimation::EkfError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Estimator {
    filter: Filter,
    gate: Option<InnovationGate>,
    /// Whether a measurement's reported uncertainty adds to `r`.
    adaptive_noise: bool,
}

/// The filters [`Estimator`] can run.
#[derive(Debug, Clone, PartialEq)]
enum Filter {
    /// Eqs. 7–13 of the paper.
    Paper(DivergenceEkf),
    /// [Z, Vz, b], also estimating the acceleration bias.
    Bias(BiasEkf),
    /// [D, 1/Z, b] in inverse depth, with or without the bias.
    InverseDepth(InverseDepthEkf),
}

impl From<DivergenceEkf> for Estimator {
    fn from(filter: DivergenceEkf) -> Self {
        Self::ungated(Filter::Paper(filter))
    }
}

impl From<BiasEkf> for Estimator {
    fn from(filter: BiasEkf) -> Self {
        Self::ungated(Filter::Bias(filter))
    }
}

impl From<InverseDepthEkf> for Estimator {
    fn from(filter: InverseDepthEkf) -> Self {
        Self::ungated(Filter::InverseDepth(filter))
    }
}

impl Filter {
    fn config(&self) -> &super::EkfConfig {
        match self {
            Self::Paper(filter) => filter.config(),
            Self::Bias(filter) => filter.config(),
            Self::InverseDepth(filter) => filter.config(),
        }
    }

    /// Sets the measurement noise variance r (1/s²).
    fn set_divergence_noise_var(&mut self, r: f64) {
        match self {
            Self::Paper(filter) => filter.set_divergence_noise_var(r),
            Self::Bias(filter) => filter.set_divergence_noise_var(r),
            Self::InverseDepth(filter) => filter.set_divergence_noise_var(r),
        }
    }

    fn step(&mut self, t_s: f64, divergence_per_s: Option<f64>) -> Result<StepOutput, EkfError> {
        match self {
            Self::Paper(filter) => filter.step(t_s, divergence_per_s),
            Self::Bias(filter) => filter.step(t_s, divergence_per_s),
            Self::InverseDepth(filter) => filter.step(t_s, divergence_per_s),
        }
    }
}

impl Estimator {
    fn ungated(filter: Filter) -> Self {
        Self {
            filter,
            gate: None,
            adaptive_noise: false,
        }
    }

    /// The same estimator, adding (`true`) or not each measurement's
    /// reported variance to `r` in [`Self::step_with_uncertainty`].
    pub fn with_adaptive_noise(mut self, adaptive_noise: bool) -> Self {
        self.adaptive_noise = adaptive_noise;
        self
    }

    /// [`Self::step`] with the measurement's own standard error
    /// (1/s, as the vision pipeline reports it): with adaptive noise on,
    /// this update uses `r + uncertainty²` (`r` alone for a missing,
    /// negative or non-finite uncertainty, or one whose square overflows);
    /// off, it is [`Self::step`].
    /// `r` covers what the measurement's own spread does not (the
    /// model's errors), so the sum only de-weights the frames the vision
    /// itself finds poor.
    pub fn step_with_uncertainty(
        &mut self,
        t_s: f64,
        divergence_per_s: Option<f64>,
        uncertainty_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        let r = self.filter.config().divergence_noise_var;
        // An uncertainty so large that r + u² overflows is ignored too.
        let extra_var = uncertainty_per_s
            .filter(|u| self.adaptive_noise && u.is_finite() && *u >= 0.0)
            .map(|u| u * u)
            .filter(|extra_var| (r + extra_var).is_finite());
        let Some(extra_var) = extra_var else {
            return self.step(t_s, divergence_per_s);
        };
        self.filter.set_divergence_noise_var(r + extra_var);
        let output = self.step(t_s, divergence_per_s);
        self.filter.set_divergence_noise_var(r);
        output
    }

    /// The same estimator with an innovation gate (see
    /// [`super::InnovationGate`]); refuses settings out of range.
    pub fn with_gate(mut self, config: GateConfig) -> Result<Self, EkfError> {
        let gate = InnovationGate::new(config)
            .map_err(|(parameter, value)| EkfError::InvalidConfig { parameter, value })?;
        self.gate = Some(gate);
        Ok(self)
    }

    /// The gate, when there is one: what it rejected.
    pub fn gate(&self) -> Option<&InnovationGate> {
        self.gate.as_ref()
    }

    /// See [`DivergenceEkf::step`]. With a gate, a measurement it rejects
    /// is not used (the step only predicts); the output still carries the
    /// rejected sample's innovation and its variance.
    pub fn step(
        &mut self,
        t_s: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        let (Some(gate), Some(divergence_per_s)) = (self.gate.as_mut(), divergence_per_s) else {
            return self.filter.step(t_s, divergence_per_s);
        };
        // The innovation at the prediction and its variance
        // S = H P Hᵀ + r, H = [−Vz/Z², 1/Z] (the same for every filter:
        // each reports its estimate in [Z, Vz]).
        let mut predicted = self.filter.clone();
        let prior = predicted.step(t_s, None)?;
        let StateAndCovariance {
            height_m: z,
            velocity_mps: v,
            covariance: p,
        } = prior.state;
        let h = [-v / (z * z), 1.0 / z];
        let innovation_per_s = divergence_per_s - v / z;
        let innovation_var = h[0] * h[0] * p.var_height
            + 2.0 * h[0] * h[1] * p.cov_height_velocity
            + h[1] * h[1] * p.var_velocity
            + self.filter.config().divergence_noise_var;
        if gate.admits(innovation_per_s, innovation_var) {
            return self.filter.step(t_s, Some(divergence_per_s));
        }
        self.filter = predicted;
        Ok(StepOutput {
            innovation_per_s: Some(innovation_per_s),
            innovation_var: Some(innovation_var),
            ..prior
        })
    }

    /// See [`DivergenceEkf::hold_input`].
    pub fn hold_input(&mut self, accel_mps2: f64) -> Result<(), EkfError> {
        match &mut self.filter {
            Filter::Paper(filter) => filter.hold_input(accel_mps2),
            Filter::Bias(filter) => filter.hold_input(accel_mps2),
            Filter::InverseDepth(filter) => filter.hold_input(accel_mps2),
        }
    }

    /// Observes the height directly (m) with variance `var_m2` (m²): see
    /// [`DivergenceEkf::observe_height`].
    pub fn observe_height(&mut self, height_m: f64, var_m2: f64) -> Result<(), EkfError> {
        match &mut self.filter {
            Filter::Paper(filter) => filter.observe_height(height_m, var_m2),
            Filter::Bias(filter) => filter.observe_height(height_m, var_m2),
            Filter::InverseDepth(filter) => filter.observe_height(height_m, var_m2),
        }
    }

    /// The acceleration-bias estimate and its variance (m/s², m²/s⁴), for
    /// the filters that have one.
    pub fn accel_bias(&self) -> Option<(f64, f64)> {
        match &self.filter {
            Filter::Paper(_) => None,
            Filter::Bias(filter) => Some(filter.accel_bias()),
            Filter::InverseDepth(filter) => filter.estimates_bias().then(|| filter.accel_bias()),
        }
    }

    /// The estimate of [Z, Vz].
    pub fn state(&self) -> StateAndCovariance {
        match &self.filter {
            Filter::Paper(filter) => filter.state(),
            Filter::Bias(filter) => filter.state(),
            Filter::InverseDepth(filter) => filter.state(),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::estimation::{Covariance2, EkfConfig};
    use crate::model::DoubleIntegrator;
    use crate::rng::SplitMix64;

    #[test]
    fn a_gated_estimator_ignores_outliers_and_matches_the_clean_run() {
        let initial = StateAndCovariance {
            height_m: 3.0,
            velocity_mps: 0.0,
            covariance: Covariance2::diagonal(1.0, 0.1),
        };
        let make = || {
            Estimator::from(DivergenceEkf::new(EkfConfig::default(), initial).unwrap())
                .with_gate(GateConfig::default())
                .unwrap()
        };
        let (mut clean, mut dirty) = (make(), make());
        let mut vehicle = DoubleIntegrator::new(2.0, 0.0);
        let mut noise = SplitMix64::new(5);
        let dt_s = 1.0 / 30.0;
        let mut outliers = 0;
        for k in 0..900 {
            let t_s = k as f64 * dt_s;
            let accel = -0.5 * (core::f64::consts::TAU * t_s / 2.0).cos();
            let measured = vehicle.divergence_per_s() + 0.01 * noise.next_gaussian();
            let corrupted = if k > 30 && noise.next_below(20) == 0 {
                outliers += 1;
                if noise.next_below(2) == 0 { 1.0 } else { -1.0 }
            } else {
                measured
            };
            clean.step(t_s, Some(measured)).unwrap();
            dirty.step(t_s, Some(corrupted)).unwrap();
            clean.hold_input(accel).unwrap();
            dirty.hold_input(accel).unwrap();
            vehicle.step(accel, dt_s);
        }
        let (a, b) = (clean.state().height_m, dirty.state().height_m);
        assert!((a - b).abs() / a < 0.01, "{a} vs {b}");
        let rejected = dirty.gate().unwrap().rejected();
        assert!(
            rejected >= outliers,
            "{rejected} rejected of {outliers} outliers"
        );
        assert!(
            rejected < outliers + 10,
            "{rejected} rejected of {outliers} outliers"
        );
    }

    /// A rejected sample is reported with the innovation and variance the
    /// ungated filter computes for it (S with the configured r), and the
    /// filter only predicts through it.
    #[test]
    fn a_rejected_sample_reports_the_filters_own_innovation() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.3,
            covariance: Covariance2::diagonal(0.05, 0.01),
        };
        let config = EkfConfig {
            divergence_noise_var: 4e-4,
            height_floor_m: Some(0.05),
            ..EkfConfig::default()
        };
        let filter = DivergenceEkf::new(config, initial).unwrap();
        let mut gated = Estimator::from(filter.clone())
            .with_gate(GateConfig::default())
            .unwrap();
        let (mut ungated, mut predicted) = (filter.clone(), filter);
        gated.step(0.0, Some(-0.15)).unwrap();
        ungated.step(0.0, Some(-0.15)).unwrap();
        predicted.step(0.0, Some(-0.15)).unwrap();
        for filter in [&mut ungated, &mut predicted] {
            filter.hold_input(0.2).unwrap();
        }
        gated.hold_input(0.2).unwrap();
        let outlier = 0.2;
        let got = gated.step(0.1, Some(outlier)).unwrap();
        let want = ungated.step(0.1, Some(outlier)).unwrap();
        assert_eq!(gated.gate().unwrap().rejected(), 1);
        let near = |a: f64, b: f64| (a - b).abs() <= 1e-12 * a.abs().max(b.abs());
        assert!(near(
            got.innovation_per_s.unwrap(),
            want.innovation_per_s.unwrap()
        ));
        assert!(near(
            got.innovation_var.unwrap(),
            want.innovation_var.unwrap()
        ));
        assert_eq!(got.state, predicted.step(0.1, None).unwrap().state);
    }

    #[test]
    fn the_bias_estimate_comes_from_the_filters_that_have_one() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: 0.0,
            covariance: Covariance2::diagonal(1.0, 1.0),
        };
        let bias = super::super::BiasConfig {
            bias0_mps2: 0.25,
            var_bias0: 0.04,
            ..super::super::BiasConfig::default()
        };
        let paper = Estimator::from(DivergenceEkf::new(EkfConfig::default(), initial).unwrap());
        assert_eq!(paper.accel_bias(), None);
        let biased = BiasEkf::new(EkfConfig::default(), bias, initial).unwrap();
        assert_eq!(Estimator::from(biased).accel_bias(), Some((0.25, 0.04)));
        let inverse = |bias| InverseDepthEkf::new(EkfConfig::default(), bias, initial).unwrap();
        assert_eq!(Estimator::from(inverse(None)).accel_bias(), None);
        let inverse_biased = Estimator::from(inverse(Some(bias)));
        assert_eq!(inverse_biased.accel_bias(), Some((0.25, 0.04)));
    }

    /// The inverse-depth filter too: adaptive noise on it is its fixed
    /// filter with r + u², and its tuning is the configured one.
    #[test]
    fn adaptive_noise_on_the_inverse_depth_filter() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.2,
            covariance: Covariance2::diagonal(1.0, 0.1),
        };
        let base = EkfConfig {
            divergence_noise_var: 2e-4,
            ..EkfConfig::default()
        };
        let u = 0.02;
        let inflated = EkfConfig {
            divergence_noise_var: base.divergence_noise_var + u * u,
            ..base
        };
        let make = |config| Estimator::from(InverseDepthEkf::new(config, None, initial).unwrap());
        let mut adaptive = make(base).with_adaptive_noise(true);
        let mut reference = make(inflated);
        for k in 0..20 {
            let t_s = k as f64 / 30.0;
            let d = -0.1 - 0.002 * k as f64;
            let a = adaptive
                .step_with_uncertainty(t_s, Some(d), Some(u))
                .unwrap();
            assert_eq!(a, reference.step(t_s, Some(d)).unwrap(), "step {k}");
        }
        // r is back to the configured value after each update.
        assert_eq!(adaptive.filter.config(), &base);
    }

    #[test]
    fn adaptive_noise_adds_the_reported_variance_to_r_for_that_update_only() {
        let initial = StateAndCovariance {
            height_m: 2.0,
            velocity_mps: -0.2,
            covariance: Covariance2::diagonal(1.0, 0.1),
        };
        let base = EkfConfig::default();
        let uncertainty_per_s = 0.02;
        let inflated = EkfConfig {
            divergence_noise_var: base.divergence_noise_var + uncertainty_per_s * uncertainty_per_s,
            ..base
        };
        for with_bias in [false, true] {
            let make = |config: EkfConfig| -> Estimator {
                if with_bias {
                    BiasEkf::new(config, super::super::BiasConfig::default(), initial)
                        .unwrap()
                        .into()
                } else {
                    DivergenceEkf::new(config, initial).unwrap().into()
                }
            };
            let mut adaptive = make(base).with_adaptive_noise(true);
            let mut reference = make(inflated);
            let mut fixed = make(base);
            let (mut plain, mut plain_reference) =
                (make(base).with_adaptive_noise(true), make(base));
            for k in 0..20 {
                let t_s = k as f64 / 30.0;
                let d = -0.1 - 0.002 * k as f64;
                let a = adaptive
                    .step_with_uncertainty(t_s, Some(d), Some(uncertainty_per_s))
                    .unwrap();
                let r = reference.step(t_s, Some(d)).unwrap();
                assert_eq!(a, r, "step {k}");
                // Off: the uncertainty is ignored.
                let f = fixed
                    .step_with_uncertainty(t_s, Some(d), Some(uncertainty_per_s))
                    .unwrap();
                // On, but no usable uncertainty: the fixed r.
                let bad = [
                    None,
                    Some(f64::NAN),
                    Some(-1.0),
                    Some(f64::INFINITY),
                    Some(1e200),
                ][k % 5];
                let p = plain.step_with_uncertainty(t_s, Some(d), bad).unwrap();
                let q = plain_reference.step(t_s, Some(d)).unwrap();
                assert_eq!(p, q, "step {k}");
                assert_ne!(f, a, "step {k}");
                for estimator in [
                    &mut adaptive,
                    &mut reference,
                    &mut fixed,
                    &mut plain,
                    &mut plain_reference,
                ] {
                    estimator.hold_input(-0.05).unwrap();
                }
            }
            // r itself is unchanged after the inflated updates.
            assert_eq!(
                adaptive.filter.config().divergence_noise_var,
                base.divergence_noise_var
            );
        }
    }
}
