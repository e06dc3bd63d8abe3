//! `looming.Pipeline`: the per-frame vision chain on NumPy frames.
//!
//! `Pipeline().process(frame, t)` runs FAST corners, pyramidal
//! Lucas–Kanade from the previous frame and the divergence estimate on one
//! 2-D `numpy.uint8` frame taken at `t` seconds (strictly increasing), and
//! returns a [`Measurement`]: the raw divergence `D = Vz/Z` of the frame
//! pair (1/s, negative when approaching; `None` when it could not be
//! measured), the corner and track counts, and why (`quality`). The frame
//! is read in place (see [`crate::frame`]) and the native work runs with
//! the GIL released, so other Python threads run meanwhile.

use looming_vision::{Pipeline as NativePipeline, PipelineConfig};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::error::{invalid_input, to_py_err};
use crate::frame::{borrow_frame, gray_image};

/// What the vision chain measured on one frame.
#[pyclass(module = "looming", name = "Measurement", frozen, get_all)]
#[derive(Debug, Clone, PartialEq)]
pub struct Measurement {
    /// Raw divergence of this frame pair (1/s, < 0 approaching), or `None`
    /// when it could not be measured (see `quality`).
    pub divergence: Option<f64>,
    /// Corners detected in the previous frame (the ones tracked).
    pub corners: usize,
    /// Of those, how many survived tracking and the forward–backward check.
    pub tracked: usize,
    /// Why there is or is not a divergence: `"good"`, `"first frame"`,
    /// `"too few corners tracked"`, … (the CLI's `quality` column).
    pub quality: &'static str,
    /// Time of this frame (s).
    pub t: f64,
    /// Time since the previous frame (s); 0 on the first frame.
    pub dt: f64,
}

#[pymethods]
impl Measurement {
    /// `Measurement(divergence=…, corners=…, tracked=…, quality='…', t=…, dt=…)`.
    fn __repr__(&self) -> String {
        let divergence = self
            .divergence
            .map_or_else(|| "None".to_owned(), |d| format!("{d:?}"));
        format!(
            "Measurement(divergence={divergence}, corners={}, tracked={}, quality={:?}, t={:?}, dt={:?})",
            self.corners, self.tracked, self.quality, self.t, self.dt
        )
    }
}

impl From<looming_vision::Measurement> for Measurement {
    fn from(native: looming_vision::Measurement) -> Self {
        Self {
            divergence: native.divergence_per_s,
            corners: native.corners,
            tracked: native.tracked,
            quality: native.quality.reason(),
            t: native.t_s,
            dt: native.dt_s,
        }
    }
}

/// The per-frame vision chain: corners, tracking and divergence.
///
/// `Pipeline()` has the CLI's settings. Feed frames in time order with
/// `process`; `reset` starts a new sequence (and allows another frame
/// size) while keeping the buffers.
#[pyclass(module = "looming", name = "Pipeline")]
#[derive(Debug)]
pub struct Pipeline {
    native: NativePipeline,
    /// Copy of a frame whose layout cannot be read in place.
    scratch: Vec<u8>,
}

#[pymethods]
impl Pipeline {
    /// A pipeline with the CLI's settings, changed by `config`: the
    /// fields of the vision crate's `PipelineConfig`, nested as in a
    /// scenario file, e.g. `Pipeline(min_tracks=10, lk={"window_size": 15})`.
    /// An unknown or invalid setting raises `InvalidInputError`.
    #[new]
    #[pyo3(signature = (**config))]
    fn new(py: Python<'_>, config: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let settings = match config {
            Some(config) if !config.is_empty() => pipeline_config(config)?,
            _ => PipelineConfig::default(),
        };
        let native = NativePipeline::new(settings).map_err(|error| {
            to_py_err(
                py,
                &anyhow::Error::new(error).context("vision pipeline settings"),
            )
        })?;
        Ok(Self {
            native,
            scratch: Vec::new(),
        })
    }

    /// The settings, as a dict of the same shape as the constructor's
    /// keyword arguments.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let json = serde_json::to_string(self.native.config())
            .map_err(|error| invalid_input(py, format!("cannot encode the settings: {error}")))?;
        py.import("json")?.getattr("loads")?.call1((json,))
    }

    /// Processes one frame (2-D `numpy.uint8`, height × width) taken at
    /// `t` seconds; returns its `Measurement`. `t` must increase strictly
    /// and the size stay the same (else `ValueError`, and the pipeline is
    /// unchanged).
    fn process(&mut self, frame: &Bound<'_, PyAny>, t: f64) -> PyResult<Measurement> {
        let py = frame.py();
        let pixels = borrow_frame(frame)?;
        let Self { native, scratch } = self;
        let image = gray_image(&pixels, scratch).map_err(|error| vision_error(py, error))?;
        py.detach(|| native.process(image, t))
            .map(Measurement::from)
            .map_err(|error| vision_error(py, error))
    }

    /// Forgets the sequence (previous frame, time, frame size, adaptive
    /// threshold) but keeps the buffers.
    fn reset(&mut self) {
        self.native.reset();
    }

    fn __repr__(&self) -> String {
        format!("Pipeline({:?})", self.native.config())
    }
}

/// `PipelineConfig` from keyword arguments (through JSON, so that nested
/// dicts, lists and `None` mean what they mean in a scenario file).
fn pipeline_config(config: &Bound<'_, PyDict>) -> PyResult<PipelineConfig> {
    let py = config.py();
    let json: String = py
        .import("json")?
        .getattr("dumps")?
        .call1((config,))
        .and_then(|text| text.extract())
        .map_err(|error| invalid_input(py, format!("Pipeline settings: {error}")))?;
    serde_json::from_str(&json)
        .map_err(|error| invalid_input(py, format!("Pipeline settings: {error}")))
}

/// A vision error as `looming.InvalidInputError` (a `ValueError`).
fn vision_error(py: Python<'_>, error: looming_vision::VisionError) -> PyErr {
    invalid_input(py, error.to_string())
}
