//! `trace.csv`: every sample of every run of a simulation.
//!
//! Columns: `run,t,height,velocity,divergence,divergence_measured,
//! height_est,velocity_est,innovation,accel_cmd,height_ref,phase,corners,tracked,accel_bias_est,
//! gain,oscillation_cov,height_observed` — times s,
//! heights m, velocities m/s, divergences 1/s, acceleration m/s²; empty
//! cells where a value does not exist (no measurement, no reference).
//! `gain` (m/s) and `oscillation_cov` (the detector's covariance) exist
//! for the gain strategies; `height_observed` (m) is a height the strategy
//! measured from its gain and handed to the estimator at that sample.

use std::fmt::Write as _;

use looming_sim::trace::{RunTrace, Sample};

use super::csv_table::optional_cell;

/// The header row.
pub const TRACE_HEADER: &str = "run,t,height,velocity,divergence,divergence_measured,height_est,velocity_est,innovation,accel_cmd,height_ref,phase,corners,tracked,accel_bias_est,gain,oscillation_cov,height_observed";

/// The CSV text of `runs`.
pub fn trace_csv(runs: &[RunTrace]) -> String {
    let rows: usize = runs.iter().map(|r| r.samples.len()).sum();
    let mut csv = String::with_capacity(64 + rows * 160);
    csv.push_str(TRACE_HEADER);
    csv.push('\n');
    for run in runs {
        for sample in &run.samples {
            push_row(&mut csv, &run.name, sample);
        }
    }
    csv
}

/// Appends the row of `s`, a sample of run `run`, to `csv`.
pub fn push_row(csv: &mut String, run: &str, s: &Sample) {
    // Writing to a String cannot fail.
    let _ = writeln!(
        csv,
        "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
        run,
        s.t_s,
        s.height_m,
        s.velocity_mps,
        s.divergence_per_s,
        optional_cell(s.divergence_measured_per_s),
        s.height_est_m,
        s.velocity_est_mps,
        optional_cell(s.innovation_per_s),
        s.accel_cmd_mps2,
        optional_cell(s.height_ref_m),
        s.phase,
        optional_cell(s.corners),
        optional_cell(s.tracked),
        optional_cell(s.accel_bias_est_mps2),
        optional_cell(s.gain),
        optional_cell(s.oscillation_covariance),
        optional_cell(s.height_observed_m)
    );
}

/// The column of `innovation` (0-based), after `run` and `t` and the six
/// before it.
pub const INNOVATION_COLUMN: usize = 8;
