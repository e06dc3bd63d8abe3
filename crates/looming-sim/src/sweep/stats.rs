//! A sweep's summary: success rate and percentiles, overall and per
//! group, in memory bounded whatever the number of runs.
//!
//! Percentiles come from a log-bucket sketch ([`QuantileSketch`]): each
//! value falls in the bucket `⌈ln x / ln γ⌉` with γ = (1 + α)/(1 − α),
//! α = [`RELATIVE_ACCURACY`], and a percentile is the midpoint of the
//! bucket holding its rank (nearest rank), so it is within α of the exact
//! one; counts, minimum, maximum and mean are exact. Buckets only count,
//! so the sketch does not depend on the order of the runs; the mean is
//! summed in the order the runs are given (by run index).

use std::collections::BTreeMap;

use serde::Serialize;

use super::outcome::Outcome;

/// Relative accuracy α of the percentiles.
pub const RELATIVE_ACCURACY: f64 = 0.005;
/// Values below this (in magnitude) count as 0.
const ZERO_BELOW: f64 = 1e-12;
/// The percentiles reported.
pub const PERCENTILES: [f64; 6] = [5.0, 25.0, 50.0, 75.0, 95.0, 99.0];

/// Percentiles of non-negative values within [`RELATIVE_ACCURACY`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct QuantileSketch {
    buckets: BTreeMap<i32, u64>,
    zeros: u64,
    count: u64,
    sum: f64,
    min: f64,
    max: f64,
}

fn ln_gamma() -> f64 {
    ((1.0 + RELATIVE_ACCURACY) / (1.0 - RELATIVE_ACCURACY)).ln()
}

impl QuantileSketch {
    /// Adds a value (negative values count by their magnitude; non-finite
    /// ones are left out).
    pub fn add(&mut self, value: f64) {
        if !value.is_finite() {
            return;
        }
        let magnitude = value.abs();
        if self.count == 0 {
            (self.min, self.max) = (magnitude, magnitude);
        } else {
            self.min = self.min.min(magnitude);
            self.max = self.max.max(magnitude);
        }
        self.count += 1;
        self.sum += magnitude;
        if magnitude < ZERO_BELOW {
            self.zeros += 1;
        } else {
            let bucket = (magnitude.ln() / ln_gamma()).ceil() as i32;
            *self.buckets.entry(bucket).or_insert(0) += 1;
        }
    }

    /// Values added.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// The `percent`-th percentile (nearest rank), `None` when empty.
    pub fn percentile(&self, percent: f64) -> Option<f64> {
        if self.count == 0 {
            return None;
        }
        let rank = ((percent / 100.0 * self.count as f64).ceil() as u64).clamp(1, self.count);
        if rank <= self.zeros {
            return Some(0.0);
        }
        let gamma = ln_gamma().exp();
        let mut seen = self.zeros;
        for (bucket, count) in &self.buckets {
            seen += count;
            if seen >= rank {
                let upper = (f64::from(*bucket) * ln_gamma()).exp();
                let midpoint = 2.0 * upper / (gamma + 1.0);
                return Some(midpoint.clamp(self.min, self.max));
            }
        }
        Some(self.max)
    }

    /// Count, mean, minimum, percentiles and maximum.
    pub fn stats(&self) -> Option<Stats> {
        (self.count > 0).then(|| Stats {
            count: self.count,
            mean: self.sum / self.count as f64,
            min: self.min,
            p5: self.percentile(5.0).unwrap_or(f64::NAN),
            p25: self.percentile(25.0).unwrap_or(f64::NAN),
            p50: self.percentile(50.0).unwrap_or(f64::NAN),
            p75: self.percentile(75.0).unwrap_or(f64::NAN),
            p95: self.percentile(95.0).unwrap_or(f64::NAN),
            p99: self.percentile(99.0).unwrap_or(f64::NAN),
            max: self.max,
        })
    }

    /// The empirical CDF at the buckets' upper edges: (value, share ≤ it).
    pub fn cdf(&self) -> Vec<(f64, f64)> {
        let mut points = Vec::with_capacity(self.buckets.len() + 1);
        if self.count == 0 {
            return points;
        }
        let mut seen = self.zeros;
        if self.zeros > 0 {
            points.push((0.0, seen as f64 / self.count as f64));
        }
        for (bucket, count) in &self.buckets {
            seen += count;
            let upper = (f64::from(*bucket) * ln_gamma()).exp().min(self.max);
            points.push((upper, seen as f64 / self.count as f64));
        }
        points
    }
}

/// Figures of one quantity over the runs that have it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Stats {
    /// Runs with a value.
    pub count: u64,
    /// Mean (exact).
    pub mean: f64,
    /// Minimum (exact).
    pub min: f64,
    /// 5th percentile.
    pub p5: f64,
    /// 25th percentile.
    pub p25: f64,
    /// Median.
    pub p50: f64,
    /// 75th percentile.
    pub p75: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Maximum (exact).
    pub max: f64,
}

/// One run's figures as the summary reads them (from `runs.csv`).
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow<'a> {
    /// Strategy label.
    pub strategy: &'a str,
    /// Estimator label.
    pub estimator: &'a str,
    /// Landing of the base scenario's `[[runs]]`, if any.
    pub landing: Option<&'a str>,
    /// Outcome.
    pub outcome: Outcome,
    /// Touchdown time (s).
    pub touchdown_time_s: Option<f64>,
    /// Touchdown speed (m/s).
    pub touchdown_speed_mps: Option<f64>,
    /// Relative height RMS error.
    pub height_rel_rmse: Option<f64>,
    /// Velocity RMS error (m/s).
    pub velocity_rmse_mps: Option<f64>,
}

/// Running figures of a group of runs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct GroupAccumulator {
    outcomes: [u64; 4],
    touchdown_speed_mps: QuantileSketch,
    landed_touchdown_speed_mps: QuantileSketch,
    touchdown_time_s: QuantileSketch,
    height_rel_rmse: QuantileSketch,
    velocity_rmse_mps: QuantileSketch,
}

impl GroupAccumulator {
    /// Adds a run.
    pub fn add(&mut self, row: &RunRow<'_>) {
        self.outcomes[row.outcome as usize] += 1;
        if let Some(speed) = row.touchdown_speed_mps {
            self.touchdown_speed_mps.add(speed);
            if row.outcome == Outcome::Landed {
                self.landed_touchdown_speed_mps.add(speed);
            }
        }
        if let (Some(time), Outcome::Landed) = (row.touchdown_time_s, row.outcome) {
            self.touchdown_time_s.add(time);
        }
        if let Some(error) = row.height_rel_rmse {
            self.height_rel_rmse.add(error);
        }
        if let Some(error) = row.velocity_rmse_mps {
            self.velocity_rmse_mps.add(error);
        }
    }

    /// Runs added.
    pub fn runs(&self) -> u64 {
        self.outcomes.iter().sum()
    }

    /// The CDF of the touchdown speed of every run that touched down.
    pub fn touchdown_speed_cdf(&self) -> Vec<(f64, f64)> {
        self.touchdown_speed_mps.cdf()
    }

    /// The CDF of the relative height RMS error.
    pub fn height_error_cdf(&self) -> Vec<(f64, f64)> {
        self.height_rel_rmse.cdf()
    }

    /// The group's summary.
    pub fn summary(&self) -> GroupSummary {
        let runs = self.runs();
        let [landed, timeout, crashed, diverged] = self.outcomes;
        GroupSummary {
            runs,
            landed,
            timeout,
            crashed,
            diverged,
            success_rate: if runs == 0 {
                0.0
            } else {
                landed as f64 / runs as f64
            },
            touchdown_speed_mps: self.touchdown_speed_mps.stats(),
            landed_touchdown_speed_mps: self.landed_touchdown_speed_mps.stats(),
            time_to_land_s: self.touchdown_time_s.stats(),
            height_rel_rmse: self.height_rel_rmse.stats(),
            velocity_rmse_mps: self.velocity_rmse_mps.stats(),
        }
    }
}

/// The summary of a group of runs (`summary.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupSummary {
    /// Runs.
    pub runs: u64,
    /// Runs that landed.
    pub landed: u64,
    /// Runs still in the air at the end.
    pub timeout: u64,
    /// Runs that touched down too fast.
    pub crashed: u64,
    /// Runs that flew away or whose loop refused a step.
    pub diverged: u64,
    /// landed / runs.
    pub success_rate: f64,
    /// Touchdown speed of every run that touched down (m/s).
    pub touchdown_speed_mps: Option<Stats>,
    /// Touchdown speed of the landed runs (m/s).
    pub landed_touchdown_speed_mps: Option<Stats>,
    /// Touchdown time of the landed runs (s).
    pub time_to_land_s: Option<Stats>,
    /// Relative height RMS error (estimate vs truth, metric window).
    pub height_rel_rmse: Option<Stats>,
    /// Velocity RMS error (m/s).
    pub velocity_rmse_mps: Option<Stats>,
}

/// Key of a group: strategy, estimator, landing.
pub type GroupKey = (String, String, Option<String>);

/// The summary of a whole sweep, built run by run.
#[derive(Debug, Clone, Default)]
pub struct SummaryBuilder {
    overall: GroupAccumulator,
    groups: BTreeMap<GroupKey, GroupAccumulator>,
}

impl SummaryBuilder {
    /// Adds a run.
    pub fn add(&mut self, row: &RunRow<'_>) {
        self.overall.add(row);
        let key = (
            row.strategy.to_owned(),
            row.estimator.to_owned(),
            row.landing.map(str::to_owned),
        );
        self.groups.entry(key).or_default().add(row);
    }

    /// All runs.
    pub fn overall(&self) -> &GroupAccumulator {
        &self.overall
    }

    /// The groups, each with a label naming only what varies between
    /// them (e.g. `constant-divergence / ekf`); empty when every run is
    /// of one group.
    pub fn groups(&self) -> Vec<(String, &GroupAccumulator)> {
        if self.groups.len() < 2 {
            return Vec::new();
        }
        let keys: Vec<&GroupKey> = self.groups.keys().collect();
        let varies =
            |part: fn(&GroupKey) -> Option<&str>| keys.iter().any(|key| part(key) != part(keys[0]));
        let strategy = varies(|key| Some(key.0.as_str()));
        let estimator = varies(|key| Some(key.1.as_str()));
        let landing = varies(|key| key.2.as_deref());
        self.groups
            .iter()
            .map(|(key, group)| {
                let mut parts = Vec::new();
                if strategy {
                    parts.push(key.0.clone());
                }
                if estimator {
                    parts.push(key.1.clone());
                }
                if landing && let Some(name) = &key.2 {
                    parts.push(name.clone());
                }
                (parts.join(" / "), group)
            })
            .collect()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use looming_core::rng::SplitMix64;

    #[test]
    fn percentiles_are_within_the_relative_accuracy() {
        let mut rng = SplitMix64::new(4);
        let mut sketch = QuantileSketch::default();
        let mut values: Vec<f64> = (0..10_001)
            .map(|_| (-(1.0 - rng.next_f64()).ln()) * 0.3)
            .collect();
        for v in &values {
            sketch.add(*v);
        }
        values.sort_by(f64::total_cmp);
        for percent in PERCENTILES {
            let rank = (percent / 100.0 * values.len() as f64).ceil() as usize;
            let exact = values[rank - 1];
            let got = sketch.percentile(percent).unwrap();
            assert!(
                (got - exact).abs() <= RELATIVE_ACCURACY * exact * 1.0001,
                "p{percent}: {got} vs {exact}"
            );
        }
        let stats = sketch.stats().unwrap();
        assert_eq!(stats.min, values[0]);
        assert_eq!(stats.max, values[values.len() - 1]);
    }

    #[test]
    fn order_of_the_values_does_not_matter_to_the_buckets() {
        let values = [0.3, 0.1, 0.0, 2.0, 0.25];
        let (mut a, mut b) = (QuantileSketch::default(), QuantileSketch::default());
        values.iter().for_each(|v| a.add(*v));
        values.iter().rev().for_each(|v| b.add(*v));
        assert_eq!(a.percentile(50.0), b.percentile(50.0));
        assert_eq!(a.cdf(), b.cdf());
    }
}
