//! `looming.divergence(path, fps=None)`: the divergence of every frame pair
//! of a sequence directory or video file, as `looming divergence` computes
//! it.
//!
//! It reads the frames with the CLI's reader (a directory with `frames.csv`
//! with columns `file,t`, or its images in file-name order at `fps` frames
//! per second; or a video file, timed by its container, decoded by
//! `ffmpeg`), runs the CLI's vision pass on them ([`FrameVision`], the
//! CLI's settings, no camera flags or IMU log) and low-passes the divergence with the CLI's
//! [`FilteredDivergence`], so every number equals the CLI's output bit for
//! bit. One row per frame from the second frame on; columns:
//!
//! | key | dtype | meaning |
//! | --- | --- | --- |
//! | `t` | float64 | time of the later frame of the pair (s) |
//! | `divergence` | float64 | raw divergence of the pair (1/s, < 0 approaching; NaN when not measured) |
//! | `divergence_filtered` | float64 | low-passed divergence (1/s; NaN when not measured) |
//! | `corners` | int64 | corners detected in the earlier frame |
//! | `tracked` | int64 | of those, tracked into the later frame |
//! | `quality` | str | why there is or is not a divergence |
//! | `dt` | float64 | time between the two frames (s) |
//! | `divergence_true` | float64 | only when the sequence has ground truth: the pair's true mean divergence (1/s) |

use std::path::Path;

use anyhow::Result;
use looming::args::camera::CameraArgs;
use looming::commands::divergence::{FilteredDivergence, true_divergence};
use looming::commands::frame_vision::FrameVision;
use looming::io::frames::{self, FrameTruth};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::columns::Columns;
use crate::error::to_py_err;

/// One output row.
#[derive(Debug, Clone, PartialEq)]
pub struct PairRow {
    /// Time of the later frame (s).
    pub t_s: f64,
    /// Raw divergence (1/s), if measured.
    pub divergence_per_s: Option<f64>,
    /// Low-passed divergence (1/s), if measured.
    pub divergence_filtered_per_s: Option<f64>,
    /// Corners detected in the earlier frame.
    pub corners: usize,
    /// Of those, tracked into the later frame.
    pub tracked: usize,
    /// Why there is or is not a divergence.
    pub quality: &'static str,
    /// Time between the two frames (s).
    pub dt_s: f64,
    /// True mean divergence of the pair (1/s), when the sequence has truth.
    pub divergence_true_per_s: Option<f64>,
}

/// The rows of a sequence, and whether it has ground truth.
#[derive(Debug, Clone, PartialEq)]
pub struct SequenceDivergence {
    /// One row per frame from the second frame on.
    pub rows: Vec<PairRow>,
    /// The sequence has a `height` or `divergence` column.
    pub has_truth: bool,
}

/// Runs the vision pipeline over the sequence directory or video at
/// `path`, as the CLI does (without `--imu` or camera flags).
pub fn sequence_divergence(path: &Path, fps: Option<f64>) -> Result<SequenceDivergence> {
    let mut source = frames::open(path, fps)?;
    let has_truth = source.has_truth();
    let mut rows = Vec::with_capacity(source.frame_count_hint().unwrap_or(0));
    let mut vision = FrameVision::new(CameraArgs::default(), None)?;
    let mut filter = FilteredDivergence::default();
    let mut previous: Option<(f64, FrameTruth)> = None;
    while let Some(frame) = source.next_frame()? {
        let measurement = vision.process(&frame)?;
        let Some((previous_t_s, previous_truth)) = previous.replace((frame.t_s, frame.truth))
        else {
            continue;
        };
        let dt_s = frame.t_s - previous_t_s;
        rows.push(PairRow {
            t_s: frame.t_s,
            divergence_per_s: measurement.divergence_per_s,
            divergence_filtered_per_s: filter.update(&measurement),
            corners: measurement.corners,
            tracked: measurement.tracked,
            quality: measurement.quality.reason(),
            dt_s,
            divergence_true_per_s: if has_truth {
                true_divergence(&previous_truth, &frame.truth, dt_s)
            } else {
                None
            },
        });
    }
    Ok(SequenceDivergence { rows, has_truth })
}

/// `looming divergence` on the sequence directory or video `path`: the CLI's
/// columns as a dict of NumPy arrays (NaN where the CLI's cell is empty).
#[pyfunction]
#[pyo3(signature = (path, fps = None))]
pub fn divergence(
    py: Python<'_>,
    path: std::path::PathBuf,
    fps: Option<f64>,
) -> PyResult<Bound<'_, PyDict>> {
    let result = py
        .detach(|| sequence_divergence(&path, fps))
        .map_err(|error| to_py_err(py, &error))?;
    let rows = &result.rows;
    let columns = Columns::new(py);
    columns.numbers("t", rows.iter().map(|row| row.t_s).collect())?;
    columns.optional_numbers("divergence", rows.iter().map(|row| row.divergence_per_s))?;
    columns.optional_numbers(
        "divergence_filtered",
        rows.iter().map(|row| row.divergence_filtered_per_s),
    )?;
    columns.counts("corners", rows.iter().map(|row| row.corners))?;
    columns.counts("tracked", rows.iter().map(|row| row.tracked))?;
    columns.texts("quality", rows.iter().map(|row| row.quality))?;
    columns.numbers("dt", rows.iter().map(|row| row.dt_s).collect())?;
    if result.has_truth {
        columns.optional_numbers(
            "divergence_true",
            rows.iter().map(|row| row.divergence_true_per_s),
        )?;
    }
    Ok(columns.into_dict())
}
