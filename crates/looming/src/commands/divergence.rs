//! `looming divergence`: flow divergence of every frame pair of a sequence.
//!
//! Reads a sequence directory (see [`crate::io::sequence`]) or a video file
//! (see [`crate::io::video`]) through [`crate::io::frames`], runs the
//! vision [`Pipeline`](looming_vision::Pipeline) (FAST corners, pyramidal Lucas–Kanade, divergence)
//! frame by frame with the input's own time stamps, low-passes the raw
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
//! the vision time per frame (decoding excluded) to standard error, and
//! beside it the time spent waiting for each frame to be read and decoded.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Result;
use clap::Args;
use looming_core::filter::{DIVERGENCE_LOW_PASS_S, LowPass};
use looming_sim::trajectory::mean_divergence_per_s;
use looming_vision::Measurement;

use crate::args::camera::CameraArgs;
use crate::args::vision::VisionArgs;
use crate::io::atomic::write_atomically;
use crate::io::csv_table::optional_cell;
use crate::io::frames::{self, FrameTruth};
use crate::io::imu::ImuLog;
use crate::io::overwrite::refuse_overwriting_inputs;

use super::frame_vision::FrameVision;

/// Time constant of the `divergence_filtered` column's low-pass (s): the
/// one default of the project, [`DIVERGENCE_LOW_PASS_S`] (the simulator's
/// camera and the C API's flight loop use it too).
pub const LOW_PASS_TIME_CONSTANT_S: f64 = DIVERGENCE_LOW_PASS_S;

/// Arguments of `looming divergence`.
#[derive(Debug, Args)]
#[command(
    after_help = "Output columns: t, divergence, divergence_filtered (1/s, empty when not \
                  measured), corners, tracked, quality, dt, and divergence_true when frames.csv \
                  has a height or divergence column.\n\n\
                  Example: looming render seq --duration 2 && looming divergence seq -o div.csv --timing"
)]
pub struct DivergenceArgs {
    /// Sequence directory (images and frames.csv with columns file,t) or a
    /// video file (MP4, MKV, AVI, …; decoded by FFmpeg, frame times from
    /// the container).
    #[arg(value_name = "SEQUENCE_DIR_OR_VIDEO")]
    input: PathBuf,
    /// Output CSV; `-` or absent writes to standard output.
    #[arg(short = 'o', long = "output", default_value = "-")]
    output: PathBuf,
    /// Without frames.csv: take the folder's images in file-name order at
    /// this frame rate (frames per second). Ignored when frames.csv exists;
    /// refused for a video.
    #[arg(long, allow_negative_numbers = true)]
    fps: Option<f64>,
    /// IMU log (t, gyro_x,gyro_y,gyro_z and/or roll,pitch, accel; see
    /// docs/formats.md): the rotation between frames is removed from every
    /// tracked point and, with roll and pitch, the tilt corrected, so the
    /// divergence is Vz/Z of the vertical height. Needs --hfov-deg or
    /// --focal-px.
    #[arg(long, value_name = "IMU.csv")]
    imu: Option<PathBuf>,
    #[command(flatten)]
    camera: CameraArgs,
    #[command(flatten)]
    vision: VisionArgs,
    /// Time constant of the `divergence_filtered` column's low-pass (s,
    /// ≥ 0; 0 passes the raw divergence through).
    #[arg(long, value_name = "S", allow_negative_numbers = true, default_value_t = LOW_PASS_TIME_CONSTANT_S)]
    low_pass_s: f64,
    /// Print the vision time per frame (median, mean, max; decoding
    /// excluded), and the time to read and decode a frame, to standard
    /// error.
    #[arg(long)]
    timing: bool,
    /// frames.csv may name images outside the sequence folder (an absolute
    /// path or `..`), refused otherwise.
    #[arg(long)]
    allow_outside: bool,
}

/// Runs `looming divergence`.
pub fn run(args: &DivergenceArgs) -> Result<()> {
    let imu = args.imu.as_deref().map(ImuLog::read).transpose()?;
    if !(args.low_pass_s.is_finite() && args.low_pass_s >= 0.0) {
        anyhow::bail!(
            "--low-pass-s {}: the time constant must be a finite number of seconds ≥ 0",
            args.low_pass_s
        );
    }
    let mut vision = FrameVision::with_vision(args.camera.clone(), &args.vision, imu)?;
    let mut source = frames::open_with(&args.input, args.fps, args.allow_outside)?;
    let mut inputs = source.input_files();
    inputs.extend(args.imu.iter().cloned());
    refuse_overwriting_inputs(&args.output, &inputs)?;
    let has_truth = source.has_truth();
    let frame_count = source.frame_count_hint().unwrap_or(0);
    let mut csv = String::with_capacity(frame_count * 80);
    csv.push_str("t,divergence,divergence_filtered,corners,tracked,quality,dt");
    csv.push_str(if has_truth {
        ",divergence_true\n"
    } else {
        "\n"
    });

    let mut filter = FilteredDivergence::new(args.low_pass_s);
    let mut vision_times = Vec::with_capacity(frame_count);
    let mut reading_times = Vec::with_capacity(frame_count);
    let mut previous: Option<(f64, FrameTruth)> = None;
    loop {
        let reading_start = Instant::now();
        let Some(frame) = source.next_frame()? else {
            break;
        };
        reading_times.push(reading_start.elapsed());
        let start = Instant::now();
        let measurement = vision.process(&frame)?;
        vision_times.push(start.elapsed());
        let Some((previous_t_s, previous_truth)) = previous.replace((frame.t_s, frame.truth))
        else {
            continue;
        };
        let filtered = filter.update(&measurement);
        // Writing to a String cannot fail.
        let _ = write!(
            csv,
            "{},{},{},{},{},{},{}",
            frame.t_s,
            optional_cell(measurement.divergence_per_s),
            optional_cell(filtered),
            measurement.corners,
            measurement.tracked,
            measurement.quality.reason(),
            frame.t_s - previous_t_s,
        );
        if has_truth {
            let dt_s = frame.t_s - previous_t_s;
            let truth = true_divergence(&previous_truth, &frame.truth, dt_s);
            let _ = write!(csv, ",{}", optional_cell(truth));
        }
        csv.push('\n');
    }
    write_atomically(&args.output, csv.as_bytes())?;
    if args.timing {
        let (vision, reading) = (
            statistics_ms(&mut vision_times),
            statistics_ms(&mut reading_times),
        );
        eprintln!(
            "vision time per frame (decoding excluded): median {:.3} ms, mean {:.3} ms, max {:.3} ms over {} frames; reading and decoding: median {:.3} ms, mean {:.3} ms per frame",
            vision.median,
            vision.mean,
            vision.max,
            vision_times.len(),
            reading.median,
            reading.mean
        );
    }
    Ok(())
}

/// The `divergence_filtered` column: the raw divergence through a
/// [`LowPass`] (by default τ = [`LOW_PASS_TIME_CONSTANT_S`]). Only measured frames
/// feed the filter (α from the time since the last one); the column is
/// empty where the frame was not measured.
#[derive(Debug, Clone)]
pub struct FilteredDivergence {
    filter: LowPass,
    last_measured_t_s: Option<f64>,
}

impl Default for FilteredDivergence {
    fn default() -> Self {
        Self::new(LOW_PASS_TIME_CONSTANT_S)
    }
}

impl FilteredDivergence {
    /// The column with time constant `time_constant_s` (s; 0 passes the
    /// raw divergence through).
    pub fn new(time_constant_s: f64) -> Self {
        Self {
            filter: LowPass::new(time_constant_s),
            last_measured_t_s: None,
        }
    }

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

/// True mean divergence between two frames `dt_s` apart (1/s), from their
/// heights when both have one, else the mean of their divergences.
pub fn true_divergence(previous: &FrameTruth, current: &FrameTruth, dt_s: f64) -> Option<f64> {
    match (previous.height_m, current.height_m) {
        (Some(height_prev_m), Some(height_curr_m)) => {
            mean_divergence_per_s(height_prev_m, height_curr_m, dt_s)
        }
        _ => Some((previous.divergence_per_s? + current.divergence_per_s?) / 2.0),
    }
}

/// Median, mean and maximum of some durations (ms).
struct Statistics {
    median: f64,
    mean: f64,
    max: f64,
}

/// The [`Statistics`] of `times` (sorted in place); zeros when empty.
fn statistics_ms(times: &mut [Duration]) -> Statistics {
    times.sort_unstable();
    let milliseconds = |duration: Duration| duration.as_secs_f64() * 1e3;
    let count = times.len();
    let median = match count {
        0 => 0.0,
        _ if count % 2 == 1 => milliseconds(times[count / 2]),
        _ => (milliseconds(times[count / 2 - 1]) + milliseconds(times[count / 2])) / 2.0,
    };
    Statistics {
        median,
        mean: times.iter().map(|&t| milliseconds(t)).sum::<f64>() / count.max(1) as f64,
        max: times.last().map_or(0.0, |&t| milliseconds(t)),
    }
}
