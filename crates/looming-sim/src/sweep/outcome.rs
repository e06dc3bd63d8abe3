//! Flying one run of a sweep and judging it, without keeping its trace.
//!
//! The figures are kept as the samples go by ([`RunningFigures`]): the
//! same height and velocity errors as `summary.json`'s (`height_rel_rmse`,
//! `velocity_rmse_mps`: RMS while the true height is above
//! [`METRIC_MIN_HEIGHT_M`] after [`METRIC_SETTLE_S`]), bit-identical to
//! [`crate::metrics::RunSummary`]'s over the whole trace.
//!
//! Outcomes:
//! - `landed` — touched down at or below the crash speed;
//! - `crashed` — touched down faster;
//! - `timeout` — still in the air at the end of `duration_s`;
//! - `diverged` — the vehicle flew away (above `max_height_factor` × its
//!   initial height), or the estimator, the controller or the vision
//!   refused a step (a non-finite or impossible state).

use std::ops::ControlFlow;

use super::plan::{Judging, PlannedRun};
use crate::SimError;
use crate::metrics::{METRIC_MIN_HEIGHT_M, METRIC_SETTLE_S};
use crate::run::{SampleSink, fly};
use crate::trace::{RunTrace, Sample};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Outcome {
    /// Touched down at or below the crash speed.
    Landed,
    /// Still in the air at the end.
    Timeout,
    /// Touched down faster than the crash speed.
    Crashed,
    /// Flew away, or the loop refused a step.
    Diverged,
}

impl Outcome {
    /// Every outcome, in column order.
    pub const ALL: [Outcome; 4] = [
        Outcome::Landed,
        Outcome::Timeout,
        Outcome::Crashed,
        Outcome::Diverged,
    ];

    /// Its name in `runs.csv`.
    pub fn name(self) -> &'static str {
        match self {
            Outcome::Landed => "landed",
            Outcome::Timeout => "timeout",
            Outcome::Crashed => "crashed",
            Outcome::Diverged => "diverged",
        }
    }

    /// The outcome named `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|outcome| outcome.name() == name)
    }
}

/// What a sweep keeps of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// How it ended.
    pub outcome: Outcome,
    /// Time of ground contact from the start (s): the time to land, the
    /// run starting at its initial height at t = 0.
    pub touchdown_time_s: Option<f64>,
    /// |Vz| at contact (m/s).
    pub touchdown_speed_mps: Option<f64>,
    /// RMS of (Ẑ − Z)/Z in the metric window.
    pub height_rel_rmse: Option<f64>,
    /// RMS of V̂z − Vz in the metric window (m/s).
    pub velocity_rmse_mps: Option<f64>,
    /// Ẑ − Z at the last sample (m).
    pub final_height_error_m: Option<f64>,
    /// Time of the last sample (s).
    pub end_time_s: f64,
    /// Why the loop refused a step (diverged runs), on one line.
    pub failure: Option<String>,
}

/// Running sums of a run's errors, and the stop when it flies away.
#[derive(Debug, Clone, Default)]
pub struct RunningFigures {
    height_sum_sq: f64,
    velocity_sum_sq: f64,
    count: usize,
    last_height_error_m: Option<f64>,
    ceiling_m: f64,
    flew_away: bool,
}

impl RunningFigures {
    /// Figures of a run that flies away above `ceiling_m`.
    pub fn new(ceiling_m: f64) -> Self {
        Self {
            ceiling_m,
            ..Self::default()
        }
    }

    fn rms(sum_sq: f64, count: usize) -> Option<f64> {
        (count > 0).then(|| (sum_sq / count as f64).sqrt())
    }
}

impl SampleSink for RunningFigures {
    fn record(&mut self, sample: &Sample) -> ControlFlow<()> {
        if sample.t_s >= METRIC_SETTLE_S && sample.height_m > METRIC_MIN_HEIGHT_M {
            let relative = (sample.height_est_m - sample.height_m) / sample.height_m;
            let velocity = sample.velocity_est_mps - sample.velocity_mps;
            self.height_sum_sq += relative * relative;
            self.velocity_sum_sq += velocity * velocity;
            self.count += 1;
        }
        self.last_height_error_m = Some(sample.height_est_m - sample.height_m);
        if sample.height_m > self.ceiling_m || !sample.height_m.is_finite() {
            self.flew_away = true;
            return ControlFlow::Break(());
        }
        ControlFlow::Continue(())
    }
}

/// The figures, and the whole trace when asked for.
struct Both<'a> {
    figures: &'a mut RunningFigures,
    trace: Option<&'a mut Vec<Sample>>,
}

impl SampleSink for Both<'_> {
    fn record(&mut self, sample: &Sample) -> ControlFlow<()> {
        if let Some(trace) = &mut self.trace {
            trace.push(*sample);
        }
        self.figures.record(sample)
    }
}

/// Flies `run` and judges it; with `keep_trace`, also returns its trace.
/// Errors are those of a scenario that cannot fly at all (a camera that
/// cannot be built); a loop that refuses a step is a `diverged` run.
pub fn fly_and_judge(
    run: &PlannedRun,
    judging: &Judging,
    keep_trace: bool,
) -> Result<(RunFigures, Option<RunTrace>), SimError> {
    let mut figures =
        RunningFigures::new(judging.max_height_factor * run.scenario.vehicle.height_m);
    let mut samples = Vec::new();
    let result = {
        let mut sink = Both {
            figures: &mut figures,
            trace: keep_trace.then_some(&mut samples),
        };
        fly(&run.scenario, &mut sink, &|_| {})
    };
    let (touchdown, end_time_s, failure) = match result {
        Ok(end) => (
            end.touchdown,
            end.touchdown.map_or(end.last_sample_s, |t| t.time_s),
            None,
        ),
        Err(
            error @ (SimError::Estimator { t_s, .. }
            | SimError::Controller { t_s, .. }
            | SimError::Vision { t_s, .. }),
        ) => (None, t_s, Some(error.to_string().replace('\n', " "))),
        Err(other) => return Err(other),
    };
    let outcome = match (touchdown, figures.flew_away || failure.is_some()) {
        (_, true) => Outcome::Diverged,
        (Some(t), false) if t.speed_mps <= judging.crash_speed_mps => Outcome::Landed,
        (Some(_), false) => Outcome::Crashed,
        (None, false) => Outcome::Timeout,
    };
    let trace = keep_trace.then(|| RunTrace {
        name: run.index.to_string(),
        samples,
        touchdown,
    });
    Ok((
        RunFigures {
            outcome,
            touchdown_time_s: touchdown.map(|t| t.time_s),
            touchdown_speed_mps: touchdown.map(|t| t.speed_mps),
            height_rel_rmse: RunningFigures::rms(figures.height_sum_sq, figures.count),
            velocity_rmse_mps: RunningFigures::rms(figures.velocity_sum_sq, figures.count),
            final_height_error_m: figures.last_height_error_m,
            end_time_s,
            failure,
        },
        trace,
    ))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::metrics::RunSummary;
    use crate::scenario::builtin;
    use crate::sweep::Sweep;

    /// The running figures are those of the whole trace, bit for bit.
    #[test]
    fn running_figures_match_the_trace_summary() {
        let sweep = Sweep::from_toml(
            builtin("fig7")
                .unwrap()
                .replace(
                    "kind = \"camera\"\ntexture = \"fine\"\nnoise_std_gray = 2.0",
                    "kind = \"ideal\"\nnoise_std_per_s = 0.01",
                )
                .as_str(),
        )
        .unwrap();
        let judging = sweep.judging;
        for index in 0..6 {
            let run = sweep.plan(1, index).unwrap();
            let (figures, trace) = fly_and_judge(&run, &judging, true).unwrap();
            let summary = RunSummary::of(&trace.unwrap());
            assert_eq!(figures.height_rel_rmse, summary.height_rel_rmse);
            assert_eq!(figures.velocity_rmse_mps, summary.velocity_rmse_mps);
            assert_eq!(figures.touchdown_speed_mps, summary.touchdown_speed_mps);
            assert_eq!(figures.outcome, Outcome::Landed, "{index}: {figures:?}");
        }
    }

    #[test]
    fn outcomes_are_told_apart() {
        let base = builtin("fig3").unwrap();
        let sweep = Sweep::from_toml(base).unwrap();
        // fig3 has no touchdown handling and a P controller: it never
        // reaches the ground in 20 s.
        let run = sweep.plan(0, 0).unwrap();
        let (figures, _) = fly_and_judge(&run, &sweep.judging, false).unwrap();
        assert_eq!(figures.outcome, Outcome::Timeout);
        // Pushed up by a strong updraft through the drag: it flies away.
        let updraft = base.replacen(
            "velocity_mps = 0.0\n",
            "velocity_mps = 0.0\ndrag_per_s = 1.0\nwind_mps = 20.0\n",
            1,
        );
        let sweep = Sweep::from_toml(&updraft).unwrap();
        let (figures, _) =
            fly_and_judge(&sweep.plan(0, 0).unwrap(), &sweep.judging, false).unwrap();
        assert_eq!(figures.outcome, Outcome::Diverged);
        // A fast descent with a slow controller hits the ground hard.
        let fast = base
            .replacen("velocity_mps = 0.0\n", "velocity_mps = -3.0\n", 1)
            .replace("kp = 2.0", "kp = 0.1");
        let sweep = Sweep::from_toml(&fast).unwrap();
        let (figures, _) =
            fly_and_judge(&sweep.plan(0, 0).unwrap(), &sweep.judging, false).unwrap();
        assert_eq!(figures.outcome, Outcome::Crashed, "{figures:?}");
    }
}
