//! The Python package `looming`: the vision pipeline, the estimators, the
//! whole-sequence divergence and the simulator of the `looming` CLI, on
//! NumPy arrays.
//!
//! Conventions are the project's: height Z (m, > 0), vertical velocity Vz
//! (m/s, < 0 descending), divergence D = Vz/Z (1/s, < 0 approaching),
//! acceleration (m/s², > 0 up, gravity compensated), times in seconds from
//! the data's own clock. Missing values are `None` in single results and
//! NaN in arrays.
//!
//! | Python | file | what |
//! | --- | --- | --- |
//! | `Pipeline`, `Measurement` | [`pipeline`] | per-frame vision on a `uint8` frame |
//! | `divergence(path, fps=None)` | [`sequence`] | `looming divergence` as arrays |
//! | `Ekf`, `EkfStep`, `estimate(t, divergence, accel, …)` | [`estimate`] | `looming estimate` step by step or over arrays |
//! | `simulate(scenario)` | [`simulate`] | `looming simulate`: traces and summaries |
//! | `LoomingError`, `InvalidInputError`, `FileError` | [`error`] | the CLI's errors as exceptions |
//!
//! The native module is `looming._looming`; `python/looming/__init__.py`
//! re-exports it, and the stubs beside it (`_looming.pyi`) type it.

use pyo3::prelude::*;

pub mod autopilot;
pub mod columns;
pub mod error;
pub mod estimate;
pub mod frame;
pub mod pipeline;
pub mod sequence;
pub mod simulate;
pub mod simulator;

/// The native module `looming._looming`.
#[pymodule]
fn _looming(module: &Bound<'_, PyModule>) -> PyResult<()> {
    module.add("__version__", env!("CARGO_PKG_VERSION"))?;
    module.add(
        "BUILTIN_SCENARIOS",
        looming_sim::scenario::BUILTIN_NAMES.to_vec(),
    )?;
    error::register(module)?;
    module.add_class::<pipeline::Pipeline>()?;
    module.add_class::<pipeline::Measurement>()?;
    module.add_class::<estimate::Ekf>()?;
    module.add_class::<estimate::EkfStep>()?;
    module.add_function(wrap_pyfunction!(estimate::estimate, module)?)?;
    module.add_function(wrap_pyfunction!(sequence::divergence, module)?)?;
    module.add_function(wrap_pyfunction!(simulate::simulate, module)?)?;
    module.add_class::<simulator::Simulator>()?;
    module.add_class::<autopilot::Autopilot>()?;
    module.add_class::<autopilot::Command>()?;
    Ok(())
}
