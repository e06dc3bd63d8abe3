//! Accuracy and landing figures of a run (the `summary.json` contract).
//!
//! Estimation errors are measured where the estimate matters and the
//! truth is meaningful: while the true height is above
//! [`METRIC_MIN_HEIGHT_M`] and after the first [`METRIC_SETTLE_S`] seconds.

use crate::trace::RunTrace;

/// Estimation errors are measured only above this true height (m).
pub const METRIC_MIN_HEIGHT_M: f64 = 0.3;
/// … and only after this time from the start of the run (s).
pub const METRIC_SETTLE_S: f64 = 2.0;

/// Summary figures of one run.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Run name.
    pub name: String,
    /// Time of ground contact (s), `None` if it never touched down.
    pub touchdown_time_s: Option<f64>,
    /// Speed at ground contact (m/s), `None` if it never touched down.
    pub touchdown_speed_mps: Option<f64>,
    /// RMS of (Ẑ − Z)/Z in the metric window.
    pub height_rel_rmse: Option<f64>,
    /// RMS of V̂z − Vz in the metric window (m/s).
    pub velocity_rmse_mps: Option<f64>,
    /// Mean innovation over the run (1/s).
    pub innovation_mean_per_s: Option<f64>,
    /// Standard deviation of the innovation over the run (1/s).
    pub innovation_std_per_s: Option<f64>,
    /// True height at the end of the run (m).
    pub final_height_m: Option<f64>,
    /// Samples in the run.
    pub samples: usize,
    /// The first height a gain strategy measured from its gain (the
    /// oscillation onset), with the truth and the estimate then.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub first_height_observation: Option<HeightAtObservation>,
    /// How many heights the strategy handed to the estimator.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub height_observations: Option<usize>,
}

/// A height measured from the loop's gain, beside the truth.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HeightAtObservation {
    /// When (s).
    pub t_s: f64,
    /// The gain it came from (m/s).
    pub gain: Option<f64>,
    /// The height from the gain (m).
    pub height_observed_m: f64,
    /// The true height then (m).
    pub height_true_m: f64,
    /// The estimate after observing it (m).
    pub height_est_m: f64,
}

impl HeightAtObservation {
    /// `(observed − true)/true`.
    pub fn relative_error(&self) -> f64 {
        (self.height_observed_m - self.height_true_m) / self.height_true_m
    }
}

/// RMS of the values, `None` when empty.
fn rms(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, count) = values.fold((0.0, 0usize), |(sum, count), v| (sum + v * v, count + 1));
    (count > 0).then(|| (sum / count as f64).sqrt())
}

/// Relative height RMS error of `run` from `settle_s` on, above
/// `min_height_m`.
pub fn height_rel_rmse(run: &RunTrace, settle_s: f64, min_height_m: f64) -> Option<f64> {
    rms(run
        .samples
        .iter()
        .filter(|s| s.t_s >= settle_s && s.height_m > min_height_m)
        .map(|s| (s.height_est_m - s.height_m) / s.height_m))
}

/// Velocity RMS error (m/s) of `run` from `settle_s` on, above
/// `min_height_m`.
pub fn velocity_rmse_mps(run: &RunTrace, settle_s: f64, min_height_m: f64) -> Option<f64> {
    rms(run
        .samples
        .iter()
        .filter(|s| s.t_s >= settle_s && s.height_m > min_height_m)
        .map(|s| s.velocity_est_mps - s.velocity_mps))
}

impl RunSummary {
    /// The figures of `run`.
    pub fn of(run: &RunTrace) -> Self {
        let innovations: Vec<f64> = run
            .samples
            .iter()
            .filter_map(|s| s.innovation_per_s)
            .collect();
        let count = innovations.len() as f64;
        let mean = (!innovations.is_empty()).then(|| innovations.iter().sum::<f64>() / count);
        let std = mean.map(|mean| {
            (innovations
                .iter()
                .map(|v| (v - mean) * (v - mean))
                .sum::<f64>()
                / count)
                .sqrt()
        });
        Self {
            name: run.name.clone(),
            touchdown_time_s: run.touchdown.map(|t| t.time_s),
            touchdown_speed_mps: run.touchdown.map(|t| t.speed_mps),
            height_rel_rmse: height_rel_rmse(run, METRIC_SETTLE_S, METRIC_MIN_HEIGHT_M),
            velocity_rmse_mps: velocity_rmse_mps(run, METRIC_SETTLE_S, METRIC_MIN_HEIGHT_M),
            innovation_mean_per_s: mean,
            innovation_std_per_s: std,
            final_height_m: run.samples.last().map(|s| s.height_m),
            samples: run.samples.len(),
            first_height_observation: run.samples.iter().find_map(|s| {
                s.height_observed_m
                    .map(|height_observed_m| HeightAtObservation {
                        t_s: s.t_s,
                        gain: s.gain,
                        height_observed_m,
                        height_true_m: s.height_m,
                        height_est_m: s.height_est_m,
                    })
            }),
            height_observations: {
                let count = run
                    .samples
                    .iter()
                    .filter(|s| s.height_observed_m.is_some())
                    .count();
                (count > 0).then_some(count)
            },
        }
    }
}
