//! The scenario's estimator: the paper's EKF, or the one that also
//! estimates an acceleration bias.

use looming_core::estimation::{
    BiasConfig, BiasEkf, Covariance2, DivergenceEkf, EkfConfig, EkfError, Estimator,
    StateAndCovariance,
};

use crate::scenario::EstimatorConfig;

/// The estimator described by `config`.
pub(crate) fn estimator(config: &EstimatorConfig) -> Result<Estimator, EkfError> {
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
        None => DivergenceEkf::new(ekf_config, initial)?.into(),
        Some(bias) => BiasEkf::new(
            ekf_config,
            BiasConfig {
                bias0_mps2: 0.0,
                var_bias0: bias.var_bias,
                bias_noise_density: bias.noise_density,
            },
            initial,
        )?
        .into(),
    })
}
