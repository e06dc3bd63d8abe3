//! `looming.Ekf` and `looming.estimate`: the estimators of
//! `looming estimate`, sample by sample or over whole arrays.
//!
//! The state is [Z, Vz]: height above the surface (m, > 0) and vertical
//! velocity (m/s, < 0 descending). Each step takes the time `t` (s,
//! strictly increasing), the acceleration `accel` commanded from `t` until
//! the next step (m/s², > 0 up, gravity compensated) and the divergence
//! `D = Vz/Z` measured at `t` (1/s, < 0 approaching; `None` or NaN = no
//! measurement). `filter="ekf"` is exactly the paper's EKF (Eqs. 7–13): the
//! first step is an update without prediction, every later one predicts
//! from the previous time with the previous step's acceleration held, then
//! updates with the Jacobian of Eq. 11 and the Joseph form of Eq. 13.
//! `filter="ekf-bias"` also estimates an acceleration bias (m/s²);
//! `"inverse-depth"` and `"inverse-depth-bias"` are the same models in
//! [D, 1/Z]. `gate=NIS` rejects measurements whose normalised innovation
//! squared exceeds NIS (the CLI's `--gate`, at most 5 in a row); each
//! step's `rejected` then says which.
//!
//! The options and their defaults are the CLI's: `height0` 2 m,
//! `velocity0` 0 m/s, `var_height0` 4 m², `var_velocity0` 1 m²/s², `q`
//! (acceleration noise variance, m²/s⁴) and `r` (divergence noise
//! variance, 1/s²) from the core's `EkfConfig::default()`, no height floor.

use anyhow::{Context, Result, bail};
use looming::commands::estimate::{EstimatorNumbers, check_limits, flight_error};
use looming_core::estimation::{
    BiasConfig, EkfConfig, EkfError, Estimator, EstimatorConfig, GateConfig, StateForm,
};
use looming_core::flight::{Autopilot, ExternalInput, FlightStep, LoopConfig};
use numpy::PyArray2;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::columns::{Columns, float_vector};
use crate::error::to_py_err;

/// The CLI's default initial height (m).
pub const DEFAULT_HEIGHT0_M: f64 = 2.0;
/// The CLI's default initial height variance (m²).
pub const DEFAULT_VAR_HEIGHT0: f64 = 4.0;
/// The CLI's default initial velocity variance (m²/s²).
pub const DEFAULT_VAR_VELOCITY0: f64 = 1.0;

/// Everything that defines an estimator, as the CLI's options.
#[derive(Debug, Clone, PartialEq)]
pub struct EstimatorOptions {
    /// `"ekf"` (the paper's), `"ekf-bias"`, `"inverse-depth"` or
    /// `"inverse-depth-bias"` (the CLI's `--filter`).
    pub filter: String,
    /// Initial height (m).
    pub height0_m: f64,
    /// Initial velocity (m/s).
    pub velocity0_mps: f64,
    /// Initial height variance (m²).
    pub var_height0: f64,
    /// Initial velocity variance (m²/s²).
    pub var_velocity0: f64,
    /// Acceleration noise variance q (m²/s⁴).
    pub q: f64,
    /// Divergence noise variance r (1/s²).
    pub r: f64,
    /// Clamp the height to at least this (m) instead of failing at zero.
    pub height_floor_m: Option<f64>,
    /// `ekf-bias`: initial bias variance (m²/s⁴).
    pub var_bias0: f64,
    /// `ekf-bias`: random-walk spectral density of the bias (m²/s⁵).
    pub bias_noise: f64,
    /// Gauss–Newton iterations of each update (1 = the paper's EKF, the
    /// CLI's default on a measurements log).
    pub update_iterations: u32,
    /// Reject measurements whose ν²/S exceeds this (the CLI's `--gate`
    /// NIS); `None`: every measurement is used.
    pub gate: Option<f64>,
}

impl EstimatorOptions {
    /// The estimator these options describe, inside the flight loop with
    /// an external input as `looming estimate` runs it (the logged
    /// acceleration is the input, the divergence is used as logged), or
    /// the CLI's error (`q -1: must be at least 0 …`, `invalid filter
    /// settings: …`).
    pub fn build(&self) -> Result<EstimatorLoop> {
        // The CLI's limits, named as the keywords (`var_height0`).
        let numbers = EstimatorNumbers {
            height0: self.height0_m,
            velocity0: self.velocity0_mps,
            var_height0: self.var_height0,
            var_velocity0: self.var_velocity0,
            q: self.q,
            r: self.r,
            var_bias0: self.var_bias0,
            bias_noise: self.bias_noise,
            height_floor: self.height_floor_m,
        };
        check_limits(&numbers, &|flag| flag.replace('-', "_"))?;
        let bias = BiasConfig {
            bias0_mps2: 0.0,
            var_bias0: self.var_bias0,
            bias_noise_density: self.bias_noise,
        };
        let (accel_bias, state_form) = match self.filter.as_str() {
            "ekf" => (None, StateForm::HeightVelocity),
            "ekf-bias" => (Some(bias), StateForm::HeightVelocity),
            "inverse-depth" => (None, StateForm::InverseDepth),
            "inverse-depth-bias" => (Some(bias), StateForm::InverseDepth),
            other => bail!(
                "unknown filter `{other}` (possible values: ekf, ekf-bias, inverse-depth, inverse-depth-bias)"
            ),
        };
        let config = EstimatorConfig {
            height_m: self.height0_m,
            velocity_mps: self.velocity0_mps,
            var_height: self.var_height0,
            var_velocity: self.var_velocity0,
            accel_noise_var: self.q,
            divergence_noise_var: self.r,
            height_floor_m: self.height_floor_m,
            accel_bias,
            update_iterations: self.update_iterations,
            state_form,
            gate: self.gate.map(|nis_threshold| GateConfig {
                nis_threshold,
                ..GateConfig::default()
            }),
            adaptive_noise: false,
        };
        let estimator = Estimator::new(&config).context("invalid filter settings")?;
        let flight = Autopilot::new(estimator, ExternalInput::default(), LoopConfig::default())
            .context("invalid filter settings")?;
        Ok(EstimatorLoop { flight })
    }
}

/// The CLI's estimation loop: row k is predicted with accel(k−1) held and
/// updated with D(k), then accel(k) is held until row k+1.
#[derive(Debug, Clone)]
pub struct EstimatorLoop {
    flight: Autopilot<ExternalInput>,
}

impl EstimatorLoop {
    /// One row: time (s), acceleration commanded from it (m/s²),
    /// divergence measured at it (1/s). On error nothing changes.
    pub fn step(
        &mut self,
        t_s: f64,
        accel_mps2: f64,
        divergence_per_s: Option<f64>,
    ) -> Result<FlightStep> {
        // A non-finite acceleration is refused here, with the filter's own
        // message and before the estimator steps (the external input
        // would refuse it only after the step); the loop refuses a
        // non-finite divergence itself.
        if !accel_mps2.is_finite() {
            return Err(anyhow::Error::new(EkfError::NonFiniteInput { accel_mps2 }));
        }
        self.flight.pilot_mut().set(accel_mps2);
        self.flight
            .on_sample(t_s, divergence_per_s)
            .map_err(flight_error)
    }

    /// The current estimate of [Z, Vz].
    pub fn state(&self) -> looming_core::estimation::StateAndCovariance {
        self.flight.estimator().state()
    }

    /// With a gate: whether the last step's measurement was rejected
    /// (`false` for a step without one); `None` without a gate.
    pub fn last_rejected(&self, measured: bool) -> Option<bool> {
        self.flight
            .estimator()
            .gate()
            .map(|gate| measured && gate.last_rejected())
    }
}

/// A divergence argument: `None` and NaN mean no measurement.
fn measured(divergence_per_s: Option<f64>) -> Option<f64> {
    divergence_per_s.filter(|d| !d.is_nan())
}

/// The result of one estimator step.
#[pyclass(module = "looming", name = "EkfStep", frozen, get_all)]
#[derive(Debug, Clone, PartialEq)]
pub struct EkfStep {
    /// Time of the step (s).
    pub t: f64,
    /// Height estimate (m).
    pub height: f64,
    /// Vertical velocity estimate (m/s, < 0 descending).
    pub velocity: f64,
    /// Measured minus predicted divergence (1/s); `None` without a
    /// measurement.
    pub innovation: Option<f64>,
    /// Variance of the innovation (1/s²); `None` without a measurement.
    pub innovation_var: Option<f64>,
    /// Height variance (m²).
    pub var_height: f64,
    /// Height–velocity covariance (m²/s).
    pub cov_height_velocity: f64,
    /// Velocity variance (m²/s²).
    pub var_velocity: f64,
    /// The bias filters only: the acceleration bias estimate (m/s²).
    pub accel_bias: Option<f64>,
    /// With `gate`: whether this step's measurement was rejected; `None`
    /// without a gate.
    pub rejected: Option<bool>,
}

impl EkfStep {
    fn new(t_s: f64, step: &FlightStep, rejected: Option<bool>) -> Self {
        let out = &step.estimate;
        let state = out.state;
        Self {
            t: t_s,
            height: state.height_m,
            velocity: state.velocity_mps,
            innovation: out.innovation_per_s,
            innovation_var: out.innovation_var,
            var_height: state.covariance.var_height,
            cov_height_velocity: state.covariance.cov_height_velocity,
            var_velocity: state.covariance.var_velocity,
            accel_bias: step.accel_bias.map(|(bias_mps2, _)| bias_mps2),
            rejected,
        }
    }
}

#[pymethods]
impl EkfStep {
    /// The 2×2 covariance of [height, velocity] as a NumPy array.
    #[getter]
    fn covariance<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows = [
            vec![self.var_height, self.cov_height_velocity],
            vec![self.cov_height_velocity, self.var_velocity],
        ];
        PyArray2::from_vec2(py, &rows).map_err(|error| {
            pyo3::exceptions::PyValueError::new_err(format!("covariance: {error}"))
        })
    }

    fn __repr__(&self) -> String {
        format!(
            "EkfStep(t={:?}, height={:?}, velocity={:?}, innovation={:?}, var_height={:?}, var_velocity={:?})",
            self.t, self.height, self.velocity, self.innovation, self.var_height, self.var_velocity
        )
    }
}

/// The estimator of `looming estimate`, one sample at a time.
#[pyclass(module = "looming", name = "Ekf")]
#[derive(Debug, Clone)]
pub struct Ekf {
    native: EstimatorLoop,
}

#[pymethods]
impl Ekf {
    /// An estimator starting at `height0` (m) and `velocity0` (m/s) with
    /// the given variances; `q`, `r` as in the CLI.
    #[new]
    #[pyo3(signature = (
        height0,
        velocity0 = 0.0,
        var_height0 = DEFAULT_VAR_HEIGHT0,
        var_velocity0 = DEFAULT_VAR_VELOCITY0,
        q = EkfConfig::default().accel_noise_var,
        r = EkfConfig::default().divergence_noise_var,
        *,
        filter = "ekf".to_owned(),
        height_floor = None,
        var_bias0 = BiasConfig::default().var_bias0,
        bias_noise = BiasConfig::default().bias_noise_density,
        update_iterations = 1,
        gate = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        height0: f64,
        velocity0: f64,
        var_height0: f64,
        var_velocity0: f64,
        q: f64,
        r: f64,
        filter: String,
        height_floor: Option<f64>,
        var_bias0: f64,
        bias_noise: f64,
        update_iterations: u32,
        gate: Option<f64>,
    ) -> PyResult<Self> {
        let options = EstimatorOptions {
            filter,
            height0_m: height0,
            velocity0_mps: velocity0,
            var_height0,
            var_velocity0,
            q,
            r,
            height_floor_m: height_floor,
            var_bias0,
            bias_noise,
            update_iterations,
            gate,
        };
        let native = options.build().map_err(|error| to_py_err(py, &error))?;
        Ok(Self { native })
    }

    /// One step at time `t` (s) with the acceleration `accel` (m/s²)
    /// commanded from `t` until the next step and the divergence measured
    /// at `t` (1/s; `None` or NaN = none). A refused step raises and
    /// leaves the estimator unchanged.
    #[pyo3(signature = (t, accel, divergence = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        t: f64,
        accel: f64,
        divergence: Option<f64>,
    ) -> PyResult<EkfStep> {
        let divergence = measured(divergence);
        let step = self
            .native
            .step(t, accel, divergence)
            .map_err(|error| to_py_err(py, &error))?;
        let rejected = self.native.last_rejected(divergence.is_some());
        Ok(EkfStep::new(t, &step, rejected))
    }

    /// The current height estimate (m).
    #[getter]
    fn height(&self) -> f64 {
        self.native.state().height_m
    }

    /// The current velocity estimate (m/s).
    #[getter]
    fn velocity(&self) -> f64 {
        self.native.state().velocity_mps
    }
}

/// Runs `options`' estimator over whole arrays; row `i` errors say
/// `row i: …` (0-based, the arrays' index).
pub fn estimate_rows(
    options: &EstimatorOptions,
    t_s: &[f64],
    divergence_per_s: &[f64],
    accel_mps2: &[f64],
) -> Result<Vec<EkfStep>> {
    if divergence_per_s.len() != t_s.len() || accel_mps2.len() != t_s.len() {
        bail!(
            "t, divergence and accel must have the same length, got {}, {} and {}",
            t_s.len(),
            divergence_per_s.len(),
            accel_mps2.len()
        );
    }
    if t_s.is_empty() {
        bail!("no samples: t is empty");
    }
    let mut estimator = options.build()?;
    let mut steps = Vec::with_capacity(t_s.len());
    for (row, ((&t_s, &divergence_per_s), &accel_mps2)) in
        t_s.iter().zip(divergence_per_s).zip(accel_mps2).enumerate()
    {
        let divergence_per_s = measured(Some(divergence_per_s));
        let step = estimator
            .step(t_s, accel_mps2, divergence_per_s)
            .with_context(|| format!("row {row}"))?;
        let rejected = estimator.last_rejected(divergence_per_s.is_some());
        steps.push(EkfStep::new(t_s, &step, rejected));
    }
    Ok(steps)
}

/// `looming estimate` over arrays: `t` (s), `divergence` (1/s, NaN = no
/// measurement) and `accel` (m/s²) of equal length; returns the CLI's
/// columns `t, height, velocity, innovation (NaN without a measurement),
/// var_height, cov_height_velocity, var_velocity` (and `accel_bias` for
/// the bias filters, `rejected` (1.0 where the gate rejected the
/// measurement, else 0.0) with `gate`) as a dict of float64 arrays.
#[pyfunction]
#[pyo3(signature = (
    t,
    divergence,
    accel,
    *,
    filter = "ekf".to_owned(),
    height0 = DEFAULT_HEIGHT0_M,
    velocity0 = 0.0,
    var_height0 = DEFAULT_VAR_HEIGHT0,
    var_velocity0 = DEFAULT_VAR_VELOCITY0,
    q = EkfConfig::default().accel_noise_var,
    r = EkfConfig::default().divergence_noise_var,
    height_floor = None,
    var_bias0 = BiasConfig::default().var_bias0,
    bias_noise = BiasConfig::default().bias_noise_density,
    update_iterations = 1,
    gate = None,
))]
#[allow(clippy::too_many_arguments)]
pub fn estimate<'py>(
    py: Python<'py>,
    t: &Bound<'py, PyAny>,
    divergence: &Bound<'py, PyAny>,
    accel: &Bound<'py, PyAny>,
    filter: String,
    height0: f64,
    velocity0: f64,
    var_height0: f64,
    var_velocity0: f64,
    q: f64,
    r: f64,
    height_floor: Option<f64>,
    var_bias0: f64,
    bias_noise: f64,
    update_iterations: u32,
    gate: Option<f64>,
) -> PyResult<Bound<'py, PyDict>> {
    let options = EstimatorOptions {
        filter,
        height0_m: height0,
        velocity0_mps: velocity0,
        var_height0,
        var_velocity0,
        q,
        r,
        height_floor_m: height_floor,
        var_bias0,
        bias_noise,
        update_iterations,
        gate,
    };
    let with_bias = options.filter.ends_with("-bias");
    let (t, divergence, accel) = (
        float_vector(t, "t")?,
        float_vector(divergence, "divergence")?,
        float_vector(accel, "accel")?,
    );
    let steps = py
        .detach(|| estimate_rows(&options, &t, &divergence, &accel))
        .map_err(|error| to_py_err(py, &error))?;
    let columns = Columns::new(py);
    columns.numbers("t", steps.iter().map(|s| s.t).collect())?;
    columns.numbers("height", steps.iter().map(|s| s.height).collect())?;
    columns.numbers("velocity", steps.iter().map(|s| s.velocity).collect())?;
    columns.optional_numbers("innovation", steps.iter().map(|s| s.innovation))?;
    columns.numbers("var_height", steps.iter().map(|s| s.var_height).collect())?;
    columns.numbers(
        "cov_height_velocity",
        steps.iter().map(|s| s.cov_height_velocity).collect(),
    )?;
    columns.numbers(
        "var_velocity",
        steps.iter().map(|s| s.var_velocity).collect(),
    )?;
    if with_bias {
        columns.optional_numbers("accel_bias", steps.iter().map(|s| s.accel_bias))?;
    }
    if options.gate.is_some() {
        columns.numbers(
            "rejected",
            steps
                .iter()
                .map(|s| f64::from(u8::from(s.rejected == Some(true))))
                .collect(),
        )?;
    }
    Ok(columns.into_dict())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> EstimatorOptions {
        EstimatorOptions {
            filter: "ekf".to_owned(),
            height0_m: DEFAULT_HEIGHT0_M,
            velocity0_mps: 0.0,
            var_height0: DEFAULT_VAR_HEIGHT0,
            var_velocity0: DEFAULT_VAR_VELOCITY0,
            q: EkfConfig::default().accel_noise_var,
            r: EkfConfig::default().divergence_noise_var,
            height_floor_m: None,
            var_bias0: BiasConfig::default().var_bias0,
            bias_noise: BiasConfig::default().bias_noise_density,
            update_iterations: 1,
            gate: None,
        }
    }

    #[test]
    fn nan_divergence_is_no_measurement_and_rows_match_the_native_filter() -> Result<()> {
        let t_s = [0.0, 0.1, 0.2, 0.3];
        let divergence_per_s = [-0.2, f64::NAN, -0.21, -0.22];
        let accel_mps2 = [0.1, 0.0, -0.1, 0.0];
        let rows = estimate_rows(&options(), &t_s, &divergence_per_s, &accel_mps2)?;
        let mut native = options().build()?;
        for (k, row) in rows.iter().enumerate() {
            let divergence = (k != 1).then_some(divergence_per_s[k]);
            let step = native.step(t_s[k], accel_mps2[k], divergence)?;
            assert_eq!(*row, EkfStep::new(t_s[k], &step, None));
            assert_eq!(row.innovation.is_none(), k == 1);
        }
        Ok(())
    }

    #[test]
    fn errors_name_the_row_and_lengths_must_agree() {
        let error = estimate_rows(&options(), &[0.0, 0.2, 0.1], &[0.0; 3], &[0.0; 3])
            .err()
            .map(|error| format!("{error:#}"));
        assert_eq!(
            error.as_deref(),
            Some("row 2: time 0.1 s does not increase (previous step at 0.2 s)")
        );
        let error = estimate_rows(&options(), &[0.0, 0.1], &[0.0], &[0.0; 2])
            .err()
            .map(|error| error.to_string());
        assert_eq!(
            error.as_deref(),
            Some("t, divergence and accel must have the same length, got 2, 1 and 2")
        );
        let unknown = EstimatorOptions {
            filter: "kalman".to_owned(),
            ..options()
        };
        assert!(unknown.build().is_err());
    }
}
