//! `looming.simulate(scenario)`: a simulation scenario's runs as arrays.
//!
//! `scenario` is a built-in name (`"fig3"` … `"fig9"`, see
//! `looming.BUILTIN_SCENARIOS`), the path of a scenario TOML file, or the
//! TOML text itself. The result is `summary.json`'s object with each run
//! expanded:
//!
//! ```text
//! {"scenario": str, "description": str,
//!  "runs": [{"name": str, "summary": {…summary.json's run fields…},
//!            "trace": {column: ndarray}}]}
//! ```
//!
//! The trace has `trace.csv`'s columns (without `run`): times s, heights m,
//! velocities m/s, divergences 1/s, accelerations m/s², NaN where the CSV
//! has an empty cell; `phase` is a string array. The simulation runs with
//! the GIL released.

use std::path::Path;

use anyhow::{Context, Result};
use looming::commands::simulate::load_scenario;
use looming_sim::metrics::RunSummary;
use looming_sim::scenario::Scenario;
use looming_sim::trace::RunTrace;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::columns::Columns;
use crate::error::to_py_err;

/// Reads `scenario`: a file path or a built-in name as the CLI does, else,
/// when it looks like TOML (has a `=` or a line break), the TOML text.
pub fn scenario_from(scenario: &str) -> Result<Scenario> {
    let is_text = !Path::new(scenario).is_file()
        && looming_sim::scenario::builtin(scenario).is_none()
        && (scenario.contains('=') || scenario.contains('\n'));
    if is_text {
        return Scenario::from_toml(scenario).context("scenario TOML text");
    }
    load_scenario(scenario)
}

/// The trace of one run as a dict of arrays.
fn trace_columns<'py>(py: Python<'py>, run: &RunTrace) -> PyResult<Bound<'py, PyDict>> {
    let samples = &run.samples;
    let columns = Columns::new(py);
    let count = |value: Option<usize>| value.map(|n| n as f64);
    columns.numbers("t", samples.iter().map(|s| s.t_s).collect())?;
    columns.numbers("height", samples.iter().map(|s| s.height_m).collect())?;
    columns.numbers("velocity", samples.iter().map(|s| s.velocity_mps).collect())?;
    columns.numbers(
        "divergence",
        samples.iter().map(|s| s.divergence_per_s).collect(),
    )?;
    columns.optional_numbers(
        "divergence_measured",
        samples.iter().map(|s| s.divergence_measured_per_s),
    )?;
    columns.numbers(
        "height_est",
        samples.iter().map(|s| s.height_est_m).collect(),
    )?;
    columns.numbers(
        "velocity_est",
        samples.iter().map(|s| s.velocity_est_mps).collect(),
    )?;
    columns.optional_numbers("innovation", samples.iter().map(|s| s.innovation_per_s))?;
    columns.numbers(
        "accel_cmd",
        samples.iter().map(|s| s.accel_cmd_mps2).collect(),
    )?;
    columns.optional_numbers("height_ref", samples.iter().map(|s| s.height_ref_m))?;
    columns.texts("phase", samples.iter().map(|s| s.phase))?;
    columns.optional_numbers("corners", samples.iter().map(|s| count(s.corners)))?;
    columns.optional_numbers("tracked", samples.iter().map(|s| count(s.tracked)))?;
    columns.optional_numbers(
        "accel_bias_est",
        samples.iter().map(|s| s.accel_bias_est_mps2),
    )?;
    columns.optional_numbers("gain", samples.iter().map(|s| s.gain))?;
    columns.optional_numbers(
        "oscillation_cov",
        samples.iter().map(|s| s.oscillation_covariance),
    )?;
    columns.optional_numbers(
        "height_observed",
        samples.iter().map(|s| s.height_observed_m),
    )?;
    Ok(columns.into_dict())
}

/// A run's summary as a dict with `summary.json`'s fields.
fn summary_dict<'py>(py: Python<'py>, run: &RunTrace) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_string(&RunSummary::of(run))
        .context("cannot encode the summary")
        .map_err(|error| to_py_err(py, &error))?;
    py.import("json")?.getattr("loads")?.call1((json,))
}

/// Runs a scenario (built-in name, TOML file path or TOML text) and
/// returns its runs' traces and summaries.
#[pyfunction]
pub fn simulate<'py>(py: Python<'py>, scenario: &str) -> PyResult<Bound<'py, PyDict>> {
    let scenario = scenario_from(scenario).map_err(|error| to_py_err(py, &error))?;
    let runs = py
        .detach(|| {
            looming_sim::run::simulate(&scenario, &|_| {})
                .with_context(|| format!("scenario {}", scenario.name))
        })
        .map_err(|error| to_py_err(py, &error))?;
    let run_list = PyList::empty(py);
    for run in &runs {
        let entry = PyDict::new(py);
        entry.set_item("name", &run.name)?;
        entry.set_item("summary", summary_dict(py, run)?)?;
        entry.set_item("trace", trace_columns(py, run)?)?;
        run_list.append(entry)?;
    }
    let result = PyDict::new(py);
    result.set_item("scenario", &scenario.name)?;
    result.set_item("description", &scenario.description)?;
    result.set_item("runs", run_list)?;
    Ok(result)
}
