//! `looming estimate SEQUENCE_DIR_OR_VIDEO --imu IMU.csv`: vision and the
//! estimator in one streaming pass over a recorded flight.
//!
//! Each frame goes through the vision pipeline with its rotation from the
//! IMU log removed and its tilt corrected ([`super::frame_vision`]). A
//! frame pair's divergence is its mean over the pair's interval, so it is
//! given to the flight loop ([`Autopilot`] with an [`ExternalInput`]: the
//! vehicle was flown by someone else) at the interval's middle; the loop
//! predicts between middles with the accelerometer's time-weighted mean
//! over that span, then updates. (Measured on a rendered oscillating
//! hover: stepping at the frame times instead, half an interval late,
//! gives 0.93 % height error and NEES 3.5 instead of 0.61 % and 1.6.) Output: one row per frame, the
//! `estimate` columns plus `divergence` (the measurement used, derotated;
//! 1/s), `accel_bias` for the bias-estimating filter (m/s²) and
//! `height_observable` (1 when the filter's own height uncertainty is at
//! most [`OBSERVABLE_REL_STD`] of the height, else 0). A summary line on
//! standard error says whether and from when the height was observable.

use std::fmt::Write as _;

use anyhow::{Context, Result};
use looming_core::estimation::{Estimator, EstimatorConfig};
use looming_core::flight::{Autopilot, ExternalInput, LoopConfig};

use crate::io::atomic::write_atomically;
use crate::io::csv_table::optional_cell;
use crate::io::frames;
use crate::io::imu::ImuLog;
use crate::io::overwrite::refuse_overwriting_inputs;

use super::estimate::{EstimateArgs, flight_error};
use super::frame_vision::FrameVision;
use super::simulate::progress_bar;

/// The height counts as observable while `σ_Z / Z` (the filter's own
/// standard deviation over its estimate) is at most this.
pub const OBSERVABLE_REL_STD: f64 = 0.1;

/// Runs the one-pass estimate over the frames at `args.input` with the IMU
/// log at `imu_path`.
pub fn run(
    args: &EstimateArgs,
    imu_path: &std::path::Path,
    config: &EstimatorConfig,
) -> Result<()> {
    let imu = ImuLog::read(imu_path)?;
    let mut vision =
        FrameVision::with_vision(args.camera.clone(), &args.vision, Some(imu.clone()))?;
    let (mut previous_t_s, mut previous_sample_t_s) = (None::<f64>, None::<f64>);
    let estimator = Estimator::new(config).context("invalid filter settings")?;
    let mut flight = Autopilot::new(estimator, ExternalInput::default(), LoopConfig::default())
        .context("invalid filter settings")?;
    let mut source = frames::open_with(&args.input, None, args.allow_outside)?;
    let mut inputs = source.input_files();
    inputs.push(imu_path.to_path_buf());
    refuse_overwriting_inputs(&args.output, &inputs)?;
    let frame_count = source.frame_count_hint().unwrap_or(0);
    let progress = progress_bar(frame_count as u64, "estimating");

    let mut csv = String::with_capacity(frame_count * 160);
    csv.push_str(
        "t,height,velocity,innovation,var_height,cov_height_velocity,var_velocity,divergence",
    );
    if config.accel_bias.is_some() {
        csv.push_str(",accel_bias");
    }
    csv.push_str(",height_observable\n");
    let (mut frames_seen, mut observable_frames) = (0usize, 0usize);
    let mut observable_since_s: Option<f64> = None;
    let mut last_rel_std = f64::NAN;
    while let Some(frame) = source.next_frame()? {
        let origin = frame.origin.to_string();
        let t_s = frame.t_s;
        let measurement = vision.process(&frame)?;
        let divergence_per_s = measurement.divergence_per_s;
        // A frame pair's divergence is its mean over the interval: it
        // belongs to the interval's middle. The estimator steps there,
        // predicting with the accelerometer's mean between the middles.
        let sample_t_s = match previous_t_s {
            Some(previous_t_s) => 0.5 * (previous_t_s + t_s),
            None => t_s,
        };
        if let Some(previous_sample_t_s) = previous_sample_t_s {
            let motion = imu
                .frame_motion(previous_sample_t_s, sample_t_s)
                .with_context(|| origin.clone())?;
            flight
                .hold_measured_input(motion.mean_accel_mps2)
                .map_err(flight_error)
                .with_context(|| origin.clone())?;
        }
        previous_t_s = Some(t_s);
        previous_sample_t_s = Some(sample_t_s);
        let step = flight
            .on_measurement(sample_t_s, divergence_per_s, measurement.uncertainty_per_s)
            .map_err(flight_error)
            .with_context(|| origin.clone())?;
        let state = step.estimate.state;
        let covariance = state.covariance;
        last_rel_std = covariance.var_height.sqrt() / state.height_m;
        let observable = last_rel_std <= OBSERVABLE_REL_STD;
        frames_seen += 1;
        if observable {
            observable_frames += 1;
            observable_since_s.get_or_insert(t_s);
        } else {
            observable_since_s = None;
        }
        // Writing to a String cannot fail.
        let _ = write!(
            csv,
            "{t_s},{},{},{},{},{},{},{}",
            state.height_m,
            state.velocity_mps,
            optional_cell(step.estimate.innovation_per_s),
            covariance.var_height,
            covariance.cov_height_velocity,
            covariance.var_velocity,
            optional_cell(divergence_per_s),
        );
        if let Some((bias_mps2, _)) = step.accel_bias {
            let _ = write!(csv, ",{bias_mps2}");
        }
        let _ = writeln!(csv, ",{}", u8::from(observable));
        progress.inc(1);
    }
    progress.finish_and_clear();
    if frames_seen == 0 {
        anyhow::bail!("{}: no frames", args.input.display());
    }
    write_atomically(&args.output, csv.as_bytes())?;
    let percent = 100.0 * OBSERVABLE_REL_STD;
    match observable_since_s {
        Some(since_s) => eprintln!(
            "height observable (σ/Z ≤ {percent:.0} %) from t = {since_s:.2} s to the end: {observable_frames} of {frames_seen} frames"
        ),
        None => eprintln!(
            "warning: the height is NOT observable at the end of this flight (σ/Z = {:.0} % > {percent:.0} %; observable on {observable_frames} of {frames_seen} frames): excite the vertical motion (an oscillation or a block input) or give a better --height0",
            100.0 * last_rel_std
        ),
    }
    if let Some(gate) = flight.estimator().gate() {
        eprintln!(
            "gate: rejected {} measurements (ν²/S > {})",
            gate.rejected(),
            gate.config().nis_threshold
        );
    }
    Ok(())
}
