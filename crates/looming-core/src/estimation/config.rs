//! Which estimator to run, with its tuning and initial guess, as one
//! value (what a scenario's `[estimator]` table holds).

use super::{
    BiasConfig, BiasEkf, Covariance2, DivergenceEkf, EkfConfig, EkfError, Estimator, GateConfig,
    InverseDepthEkf, StateAndCovariance,
};

/// The coordinates a filter estimates in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum StateForm {
    /// [Z, Vz] (and b): the paper's EKF, or [`BiasEkf`].
    #[default]
    HeightVelocity,
    /// [D, 1/Z] (and b): [`InverseDepthEkf`], whose measurement is linear
    /// and which stays unbiased and honest where the height is only weakly
    /// observable.
    InverseDepth,
}

/// The estimator's tuning and initial guess: the paper's EKF, or the
/// three-state filter when `accel_bias` is set; in inverse depth when
/// `state_form` says so.
///
/// # Examples
///
/// ```
/// use looming_core::estimation::{Estimator, EstimatorConfig};
///
/// let config = EstimatorConfig {
///     height_m: 3.0,
///     var_height: 4.0,
///     ..EstimatorConfig::default()
/// };
/// let estimator = Estimator::new(&config)?;
/// assert_eq!(estimator.state().height_m, 3.0);
/// # Ok::<(), looming_core::estimation::EkfError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct EstimatorConfig {
    /// Initial height guess (m, > 0).
    pub height_m: f64,
    /// Initial velocity guess (m/s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub velocity_mps: f64,
    /// Initial height variance (m², > 0).
    pub var_height: f64,
    /// Initial velocity variance (m²/s², > 0).
    pub var_velocity: f64,
    /// Acceleration noise variance q (m²/s⁴, ≥ 0).
    pub accel_noise_var: f64,
    /// Divergence noise variance r (1/s², > 0).
    pub divergence_noise_var: f64,
    /// Clamp the height estimate to at least this (m, > 0); none: the
    /// paper's filter, which refuses a step whose height reaches 0.
    #[cfg_attr(feature = "serde", serde(default))]
    pub height_floor_m: Option<f64>,
    /// Also estimate an acceleration bias (trim error, drag) with
    /// [`BiasEkf`]; none: the paper's EKF.
    #[cfg_attr(feature = "serde", serde(default))]
    pub accel_bias: Option<BiasConfig>,
    /// Gauss–Newton iterations of each measurement update (1..=50; 1 is
    /// the paper's EKF, more an iterated EKF that stays honest when the
    /// initial guess is far off: see
    /// [`DivergenceEkf::with_update_iterations`]).
    #[cfg_attr(feature = "serde", serde(default = "one_iteration"))]
    pub update_iterations: u32,
    /// The filter's coordinates ([Z, Vz] by default). The inverse-depth
    /// filter's update is linear: `update_iterations` does not apply to it.
    #[cfg_attr(feature = "serde", serde(default))]
    pub state_form: StateForm,
    /// Reject measurements whose innovation the filter finds implausible
    /// ([`super::InnovationGate`]); none: every measurement is used, as in
    /// the paper.
    #[cfg_attr(feature = "serde", serde(default))]
    pub gate: Option<GateConfig>,
    /// Add each measurement's own variance, as the vision reports it
    /// (the pipeline's `uncertainty_per_s`, squared), to `r` for that
    /// update ([`Estimator::step_with_uncertainty`]); `false`: the fixed
    /// `r` of the paper.
    #[cfg_attr(feature = "serde", serde(default))]
    pub adaptive_noise: bool,
}

#[cfg(feature = "serde")]
fn one_iteration() -> u32 {
    1
}

impl Default for EstimatorConfig {
    /// The paper's EKF with [`EkfConfig::default`], started at 1 m and at
    /// rest with variances 1 m² and 1 m²/s².
    fn default() -> Self {
        let ekf = EkfConfig::default();
        Self {
            height_m: 1.0,
            velocity_mps: 0.0,
            var_height: 1.0,
            var_velocity: 1.0,
            accel_noise_var: ekf.accel_noise_var,
            divergence_noise_var: ekf.divergence_noise_var,
            height_floor_m: ekf.height_floor_m,
            accel_bias: None,
            update_iterations: 1,
            state_form: StateForm::HeightVelocity,
            gate: None,
            adaptive_noise: false,
        }
    }
}

impl EstimatorConfig {
    /// The filter's tuning.
    pub fn ekf(&self) -> EkfConfig {
        EkfConfig {
            accel_noise_var: self.accel_noise_var,
            divergence_noise_var: self.divergence_noise_var,
            height_floor_m: self.height_floor_m,
        }
    }

    /// The initial estimate.
    pub fn initial(&self) -> StateAndCovariance {
        StateAndCovariance {
            height_m: self.height_m,
            velocity_mps: self.velocity_mps,
            covariance: Covariance2::diagonal(self.var_height, self.var_velocity),
        }
    }
}

impl Estimator {
    /// The estimator `config` describes; every value is checked.
    pub fn new(config: &EstimatorConfig) -> Result<Self, EkfError> {
        let estimator: Estimator = match (config.state_form, config.accel_bias) {
            (StateForm::InverseDepth, bias) => {
                InverseDepthEkf::new(config.ekf(), bias, config.initial())?.into()
            }
            (StateForm::HeightVelocity, None) => {
                DivergenceEkf::new(config.ekf(), config.initial())?
                    .with_update_iterations(config.update_iterations)?
                    .into()
            }
            (StateForm::HeightVelocity, Some(bias)) => {
                BiasEkf::new(config.ekf(), bias, config.initial())?
                    .with_update_iterations(config.update_iterations)?
                    .into()
            }
        };
        let estimator = estimator.with_adaptive_noise(config.adaptive_noise);
        match config.gate {
            None => Ok(estimator),
            Some(gate) => estimator.with_gate(gate),
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn the_filter_tuning_is_the_configured_one() {
        let config = EstimatorConfig {
            accel_noise_var: 0.02,
            divergence_noise_var: 3e-4,
            height_floor_m: Some(0.1),
            ..EstimatorConfig::default()
        };
        assert_eq!(
            config.ekf(),
            EkfConfig {
                accel_noise_var: 0.02,
                divergence_noise_var: 3e-4,
                height_floor_m: Some(0.1),
            }
        );
    }

    /// Left out of a settings file, the update is the paper's single
    /// iteration, at [Z, Vz], without bias, gate or adaptive noise.
    #[cfg(feature = "serde")]
    #[test]
    fn omitted_settings_take_the_papers_defaults() {
        use serde::Deserialize;
        use serde::de::value::{Error, MapDeserializer};
        let required = [
            ("height_m", 2.0),
            ("var_height", 1.0),
            ("var_velocity", 1.0),
            ("accel_noise_var", 0.01),
            ("divergence_noise_var", 1e-4),
        ];
        let config =
            EstimatorConfig::deserialize(MapDeserializer::<_, Error>::new(required.into_iter()))
                .unwrap();
        assert_eq!(
            config,
            EstimatorConfig {
                height_m: 2.0,
                ..EstimatorConfig::default()
            }
        );
        assert_eq!(config.update_iterations, 1);
    }
}
