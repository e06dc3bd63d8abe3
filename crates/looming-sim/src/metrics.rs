//! Accuracy and landing figures of a run (the `summary.json` contract).
//!
//! Estimation errors are measured where the estimate matters and the
//! truth is meaningful: while the true height is above
//! [`METRIC_MIN_HEIGHT_M`] and after the first [`METRIC_SETTLE_S`] seconds.

use crate::trace::{RunTrace, Sample, Touchdown};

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
        let mut builder = RunSummaryBuilder::default();
        for sample in &run.samples {
            builder.record(sample);
        }
        let mean = builder.innovation_mean_per_s();
        let squared_deviations = mean.map(|mean| {
            run.samples
                .iter()
                .filter_map(|s| s.innovation_per_s)
                .map(|v| (v - mean) * (v - mean))
                .sum::<f64>()
        });
        builder.finish(&run.name, run.touchdown, squared_deviations)
    }
}

/// A run's [`RunSummary`] built as its samples go by, in bounded memory
/// (the trace need not be kept): the same figures, bit for bit, as
/// [`RunSummary::of`] over the whole trace. The innovation's standard
/// deviation is the one figure that needs a second pass: the sum of the
/// squared deviations from [`RunSummaryBuilder::innovation_mean_per_s`],
/// in sample order, handed to [`RunSummaryBuilder::finish`] (e.g. read
/// back from the trace file the samples went to).
#[derive(Debug, Clone, Default)]
pub struct RunSummaryBuilder {
    height_sum_sq: f64,
    velocity_sum_sq: f64,
    metric_count: usize,
    innovation_sum_per_s: Option<f64>,
    innovation_count: usize,
    final_height_m: Option<f64>,
    samples: usize,
    first_height_observation: Option<HeightAtObservation>,
    height_observations: usize,
}

impl RunSummaryBuilder {
    /// Takes the next sample.
    pub fn record(&mut self, s: &Sample) {
        if s.t_s >= METRIC_SETTLE_S && s.height_m > METRIC_MIN_HEIGHT_M {
            let relative = (s.height_est_m - s.height_m) / s.height_m;
            let velocity = s.velocity_est_mps - s.velocity_mps;
            self.height_sum_sq += relative * relative;
            self.velocity_sum_sq += velocity * velocity;
            self.metric_count += 1;
        }
        if let Some(innovation) = s.innovation_per_s {
            // `Sum` of f64 starts from −0.0.
            self.innovation_sum_per_s =
                Some(self.innovation_sum_per_s.unwrap_or(-0.0) + innovation);
            self.innovation_count += 1;
        }
        if let Some(height_observed_m) = s.height_observed_m {
            self.height_observations += 1;
            self.first_height_observation
                .get_or_insert(HeightAtObservation {
                    t_s: s.t_s,
                    gain: s.gain,
                    height_observed_m,
                    height_true_m: s.height_m,
                    height_est_m: s.height_est_m,
                });
        }
        self.final_height_m = Some(s.height_m);
        self.samples += 1;
    }

    /// The mean innovation so far (1/s), `None` without any.
    pub fn innovation_mean_per_s(&self) -> Option<f64> {
        self.innovation_sum_per_s
            .map(|sum| sum / self.innovation_count as f64)
    }

    /// The summary of run `name`, given its touchdown and the sum of the
    /// squared deviations of its innovations from their mean (1/s²).
    pub fn finish(
        &self,
        name: &str,
        touchdown: Option<Touchdown>,
        innovation_squared_deviations: Option<f64>,
    ) -> RunSummary {
        let rms = |sum_sq: f64| {
            (self.metric_count > 0).then(|| (sum_sq / self.metric_count as f64).sqrt())
        };
        RunSummary {
            name: name.to_owned(),
            touchdown_time_s: touchdown.map(|t| t.time_s),
            touchdown_speed_mps: touchdown.map(|t| t.speed_mps),
            height_rel_rmse: rms(self.height_sum_sq),
            velocity_rmse_mps: rms(self.velocity_sum_sq),
            innovation_mean_per_s: self.innovation_mean_per_s(),
            innovation_std_per_s: innovation_squared_deviations
                .filter(|_| self.innovation_count > 0)
                .map(|sum| (sum / self.innovation_count as f64).sqrt()),
            final_height_m: self.final_height_m,
            samples: self.samples,
            first_height_observation: self.first_height_observation,
            height_observations: (self.height_observations > 0).then_some(self.height_observations),
        }
    }
}
