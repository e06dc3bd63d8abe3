//! The scenario's estimator: the paper's EKF, or the one that also
//! estimates an acceleration bias.

use looming_core::estimation::{
    BiasConfig, BiasEkf, Covariance2, DivergenceEkf, EkfConfig, EkfError, StateAndCovariance,
    StepOutput,
};

use crate::scenario::EstimatorConfig;

/// A running estimator.
#[derive(Debug, Clone)]
pub(crate) enum Estimator {
    Paper(DivergenceEkf),
    Bias(Box<BiasEkf>),
}

impl Estimator {
    pub(crate) fn new(config: &EstimatorConfig) -> Result<Self, EkfError> {
        let ekf_config = EkfConfig {
            accel_noise_var: config.accel_noise_var,
            divergence_noise_var: config.divergence_noise_var,
            height_floor_m: config.height_floor_m,
        };
        let initial = StateAndCovariance {
            height_m: config.height_m,
            velocity_mps: config.velocity_mps,
            covariance: Covariance2::diagonal(config.var_height, config.var_velocity),
        };
        Ok(match config.accel_bias {
            None => Self::Paper(DivergenceEkf::new(ekf_config, initial)?),
            Some(bias) => Self::Bias(Box::new(BiasEkf::new(
                ekf_config,
                BiasConfig {
                    bias0_mps2: 0.0,
                    var_bias0: bias.var_bias,
                    bias_noise_density: bias.noise_density,
                },
                initial,
            )?)),
        })
    }

    pub(crate) fn step(
        &mut self,
        t_s: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        // The input is set right after, by `hold_input`.
        match self {
            Self::Paper(ekf) => ekf.step(t_s, 0.0, divergence_per_s),
            Self::Bias(ekf) => ekf.step(t_s, 0.0, divergence_per_s),
        }
    }

    pub(crate) fn hold_input(&mut self, accel_mps2: f64) -> Result<(), EkfError> {
        match self {
            Self::Paper(ekf) => ekf.hold_input(accel_mps2),
            Self::Bias(ekf) => ekf.hold_input(accel_mps2),
        }
    }
}
