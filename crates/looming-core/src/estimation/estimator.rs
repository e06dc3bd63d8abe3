//! Either filter behind one type, for code that lets its user choose.

use super::{BiasEkf, DivergenceEkf, EkfError, StateAndCovariance, StepOutput};

/// The paper's EKF or the three-state one, with the same step API.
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
pub enum Estimator {
    /// Eqs. 7–13 of the paper.
    Paper(DivergenceEkf),
    /// [Z, Vz, b], also estimating the acceleration bias.
    Bias(BiasEkf),
}

impl From<DivergenceEkf> for Estimator {
    fn from(filter: DivergenceEkf) -> Self {
        Self::Paper(filter)
    }
}

impl From<BiasEkf> for Estimator {
    fn from(filter: BiasEkf) -> Self {
        Self::Bias(filter)
    }
}

impl Estimator {
    /// See [`DivergenceEkf::step`].
    pub fn step(
        &mut self,
        t_s: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<StepOutput, EkfError> {
        match self {
            Self::Paper(filter) => filter.step(t_s, divergence_per_s),
            Self::Bias(filter) => filter.step(t_s, divergence_per_s),
        }
    }

    /// See [`DivergenceEkf::hold_input`].
    pub fn hold_input(&mut self, accel_mps2: f64) -> Result<(), EkfError> {
        match self {
            Self::Paper(filter) => filter.hold_input(accel_mps2),
            Self::Bias(filter) => filter.hold_input(accel_mps2),
        }
    }

    /// Observes the height directly (m) with variance `var_m2` (m²): see
    /// [`DivergenceEkf::observe_height`].
    pub fn observe_height(&mut self, height_m: f64, var_m2: f64) -> Result<(), EkfError> {
        match self {
            Self::Paper(filter) => filter.observe_height(height_m, var_m2),
            Self::Bias(filter) => filter.observe_height(height_m, var_m2),
        }
    }

    /// The acceleration-bias estimate and its variance (m/s², m²/s⁴), for
    /// the filter that has one.
    pub fn accel_bias(&self) -> Option<(f64, f64)> {
        match self {
            Self::Paper(_) => None,
            Self::Bias(filter) => Some(filter.accel_bias()),
        }
    }

    /// The estimate of [Z, Vz].
    pub fn state(&self) -> StateAndCovariance {
        match self {
            Self::Paper(filter) => filter.state(),
            Self::Bias(filter) => filter.state(),
        }
    }
}
