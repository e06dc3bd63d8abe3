//! `trace.csv`: every sample of every run of a simulation.
//!
//! Columns: `run,t,height,velocity,divergence,divergence_measured,
//! height_est,velocity_est,innovation,accel_cmd,height_ref,phase,corners,tracked,accel_bias_est` — times s,
//! heights m, velocities m/s, divergences 1/s, acceleration m/s²; empty
//! cells where a value does not exist (no measurement, no reference).

use std::fmt::Write as _;

use looming_sim::trace::RunTrace;

/// The header row.
pub const TRACE_HEADER: &str = "run,t,height,velocity,divergence,divergence_measured,height_est,velocity_est,innovation,accel_cmd,height_ref,phase,corners,tracked,accel_bias_est";

fn optional(value: Option<f64>) -> String {
    value.map(|v| v.to_string()).unwrap_or_default()
}

fn count(value: Option<usize>) -> String {
    value.map(|v| v.to_string()).unwrap_or_default()
}

/// The CSV text of `runs`.
pub fn trace_csv(runs: &[RunTrace]) -> String {
    let rows: usize = runs.iter().map(|r| r.samples.len()).sum();
    let mut csv = String::with_capacity(64 + rows * 160);
    csv.push_str(TRACE_HEADER);
    csv.push('\n');
    for run in runs {
        for s in &run.samples {
            // Writing to a String cannot fail.
            let _ = writeln!(
                csv,
                "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
                run.name,
                s.t_s,
                s.height_m,
                s.velocity_mps,
                s.divergence_per_s,
                optional(s.divergence_measured_per_s),
                s.height_est_m,
                s.velocity_est_mps,
                optional(s.innovation_per_s),
                s.accel_cmd_mps2,
                optional(s.height_ref_m),
                s.phase,
                count(s.corners),
                count(s.tracked),
                optional(s.accel_bias_est_mps2)
            );
        }
    }
    csv
}
