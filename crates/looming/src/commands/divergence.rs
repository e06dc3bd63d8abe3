//! `looming divergence`: flow divergence of every frame pair of a sequence.
//!
//! Reads a sequence directory (see [`crate::io::sequence`]), runs the
//! vision [`Pipeline`] (FAST corners, pyramidal Lucas–Kanade, divergence)
//! frame by frame with the sequence's own time stamps, low-passes the raw
//! divergence ([`LowPass`], τ = [`LOW_PASS_TIME_CONSTANT_S`], α from the time
//! since the last measured frame), and writes one CSV row per frame from the
//! second frame on:
//!
//! | column | meaning |
//! | --- | --- |
//! | `t` | time of the later frame of the pair (s) |
//! | `divergence` | raw divergence of the pair (1/s, < 0 approaching; empty when not measured) |
//! | `divergence_filtered` | low-passed divergence (1/s; empty when not measured) |
//! | `corners` | corners detected in the earlier frame |
//! | `tracked` | of those, tracked into the later frame |
//! | `quality` | why there is or is not a divergence (`good`, `too few corners tracked`, …) |
//! | `dt` | time between the two frames (s) |
//! | `divergence_true` | only when the sequence has ground truth: the pair's true mean divergence `ln(Z_k / Z_(k−1)) / dt` from a `height` column, else the mean of the two frames' `divergence` cells (1/s) |
//!
//! Every frame is accounted for: a frame the vision cannot measure gets a
//! row with empty divergence cells and its reason. The output is written
//! whole once every frame is processed, or not at all. `--timing` prints
//! the vision time per frame (decoding excluded) to standard error.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use clap::Args;
use looming_core::filter::LowPass;
use looming_sim::trajectory::mean_divergence_per_s;
use looming_vision::{GrayImage, Measurement, Pipeline, PipelineConfig};

use crate::io::atomic::write_atomically;
use crate::io::csv_table::optional_cell;
use crate::io::sequence::{FrameEntry, FrameLoader, read_sequence_index};

/// Time constant of the `divergence_filtered` column's low-pass (s).
pub const LOW_PASS_TIME_CONSTANT_S: f64 = 0.1;

/// Arguments of `looming divergence`.
#[derive(Debug, Args)]
#[command(
    after_help = "Output columns: t, divergence, divergence_filtered (1/s, empty when not \
                  measured), corners, tracked, quality, dt, and divergence_true when frames.csv \
                  has a height or divergence column.\n\n\
                  Example: looming render seq --duration 2 && looming divergence seq -o div.csv --timing"
)]
pub struct DivergenceArgs {
    /// Sequence directory: images and frames.csv (columns file,t).
    sequence_dir: PathBuf,
    /// Output CSV; `-` or absent writes to standard output.
    #[arg(short = 'o', long = "output", default_value = "-")]
    output: PathBuf,
    /// Without frames.csv: take the folder's images in file-name order at
    /// this frame rate (frames per second). Ignored when frames.csv exists.
    #[arg(long, allow_negative_numbers = true)]
    fps: Option<f64>,
    /// Print the vision time per frame (median, mean, max; decoding
    /// excluded) to standard error.
    #[arg(long)]
    timing: bool,
}

/// Runs `looming divergence`.
pub fn run(args: &DivergenceArgs) -> Result<()> {
    let index = read_sequence_index(&args.sequence_dir, args.fps)?;
    let frames = &index.frames;
    let has_truth = frames
        .iter()
        .any(|frame| frame.height_m.is_some() || frame.divergence_per_s.is_some());
    let mut csv = String::with_capacity(frames.len() * 80);
    csv.push_str("t,divergence,divergence_filtered,corners,tracked,quality,dt");
    csv.push_str(if has_truth {
        ",divergence_true\n"
    } else {
        "\n"
    });

    let mut loader = FrameLoader::default();
    let mut pipeline =
        Pipeline::new(PipelineConfig::default()).context("vision pipeline settings")?;
    let mut filter = FilteredDivergence::default();
    let mut vision_times = Vec::with_capacity(frames.len());
    let mut previous: Option<&FrameEntry> = None;
    for entry in frames {
        let frame = loader.load(entry)?;
        let image = GrayImage::new(&frame.data, frame.width, frame.height, frame.width)
            .with_context(|| format!("{}: image", entry.origin))?;
        let start = Instant::now();
        let measurement = pipeline
            .process(image, entry.t_s)
            .with_context(|| format!("{}: vision", entry.origin))?;
        vision_times.push(start.elapsed());
        let Some(previous_entry) = previous.replace(entry) else {
            continue;
        };
        let filtered = filter.update(&measurement);
        // Writing to a String cannot fail.
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{}",
            entry.t_s,
            optional_cell(measurement.divergence_per_s),
            optional_cell(filtered),
            measurement.corners,
            measurement.tracked,
            measurement.quality.reason(),
            entry.t_s - previous_entry.t_s,
        );
        if has_truth {
            let _ = write!(
                csv,
                ",{}",
                optional_cell(true_divergence(previous_entry, entry))
            );
        }
        csv.push('\n');
    }
    write_atomically(&args.output, csv.as_bytes())?;
    if args.timing {
        eprintln!("{}", timing_summary(&mut vision_times));
    }
    Ok(())
}

/// The `divergence_filtered` column: the raw divergence through a
/// [`LowPass`] with τ = [`LOW_PASS_TIME_CONSTANT_S`]. Only measured frames
/// feed the filter (α from the time since the last one); the column is
/// empty where the frame was not measured.
#[derive(Debug, Clone)]
pub struct FilteredDivergence {
    filter: LowPass,
    last_measured_t_s: Option<f64>,
}

impl Default for FilteredDivergence {
    fn default() -> Self {
        Self {
            filter: LowPass::new(LOW_PASS_TIME_CONSTANT_S),
            last_measured_t_s: None,
        }
    }
}

impl FilteredDivergence {
    /// The filtered divergence after `measurement` (1/s), `None` when it
    /// has no divergence.
    pub fn update(&mut self, measurement: &Measurement) -> Option<f64> {
        let raw = measurement.divergence_per_s?;
        let t_s = measurement.t_s;
        let since_s = self
            .last_measured_t_s
            .map_or(measurement.dt_s, |last| t_s - last);
        self.last_measured_t_s = Some(t_s);
        Some(self.filter.update(raw, since_s)).filter(|value| value.is_finite())
    }
}

/// True mean divergence between two frames (1/s), from their heights when
/// both have one, else the mean of their divergences.
pub fn true_divergence(previous: &FrameEntry, current: &FrameEntry) -> Option<f64> {
    let dt_s = current.t_s - previous.t_s;
    match (previous.height_m, current.height_m) {
        (Some(height_prev_m), Some(height_curr_m)) => {
            mean_divergence_per_s(height_prev_m, height_curr_m, dt_s)
        }
        _ => Some((previous.divergence_per_s? + current.divergence_per_s?) / 2.0),
    }
}

/// `vision time per frame (decoding excluded): median …, mean …, max … ms over N frames`.
fn timing_summary(times: &mut [Duration]) -> String {
    times.sort_unstable();
    let milliseconds = |duration: Duration| duration.as_secs_f64() * 1e3;
    let count = times.len();
    let median = match count {
        0 => 0.0,
        _ if count % 2 == 1 => milliseconds(times[count / 2]),
        _ => (milliseconds(times[count / 2 - 1]) + milliseconds(times[count / 2])) / 2.0,
    };
    let mean = times.iter().map(|&t| milliseconds(t)).sum::<f64>() / count.max(1) as f64;
    let max = times.last().map_or(0.0, |&t| milliseconds(t));
    format!(
        "vision time per frame (decoding excluded): median {median:.3} ms, mean {mean:.3} ms, max {max:.3} ms over {count} frames"
    )
}
