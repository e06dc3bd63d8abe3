//! One setting's distribution in a `[sweep.vary]` table, and its draws.
//!
//! ```toml
//! "vehicle.height_m" = { uniform = [1.0, 5.0] }          # low ≤ x ≤ high
//! "estimator.height_m" = { log-uniform = [1.0, 10.0] }   # ln x uniform, 0 < low
//! "sensor.noise_std_per_s" = { normal = [0.01, 0.004], min = 0.0 }  # [mean, std]
//! "sensor.texture" = { choice = ["fine", "coarse"], weights = [3, 1] }
//! ```
//!
//! `normal` may be bounded by `min` and/or `max` (a truncated normal,
//! drawn by rejection). `choice` takes any TOML values — numbers,
//! strings, whole tables (e.g. several `strategy` tables) — with optional
//! non-negative `weights`. A setting whose scenario value is an integer
//! (or, when the scenario leaves it to its default, whose bounds are both
//! written as integers) is drawn as an integer: uniform over the integers
//! of `[low, high]`, a normal rounded to the nearest.

use looming_core::rng::SplitMix64;
use toml::Value;

/// Rejection attempts of a bounded normal before clamping.
const NORMAL_REJECTION_TRIES: usize = 64;
/// An unbounded normal is validated this many standard deviations out.
pub const NORMAL_CHECK_SIGMAS: f64 = 5.0;

/// A setting's distribution.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound (≥ low).
        high: f64,
    },
    /// `ln x` uniform on `[ln low, ln high]`, 0 < low ≤ high.
    LogUniform {
        /// Lower bound (> 0).
        low: f64,
        /// Upper bound (≥ low).
        high: f64,
    },
    /// Gaussian, optionally truncated to `[min, max]`.
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (≥ 0).
        std: f64,
        /// Lower bound, if any.
        min: Option<f64>,
        /// Upper bound, if any.
        max: Option<f64>,
    },
    /// One of the values, with the given weights (all equal by default).
    Choice {
        /// The values.
        values: Vec<Value>,
        /// Cumulative weights, normalised to end at 1.
        cumulative: Vec<f64>,
    },
}

/// A distribution's numbers were not usable; the message says which.
#[derive(Debug, Clone, PartialEq)]
pub struct DistributionError(pub String);

fn number(value: &Value) -> Option<f64> {
    match value {
        Value::Float(x) => Some(*x),
        Value::Integer(n) => Some(*n as f64),
        _ => None,
    }
}

fn pair(value: &Value, what: &str) -> Result<(f64, f64), DistributionError> {
    let error = || DistributionError(format!("`{what}` must be [a, b], two finite numbers"));
    let Value::Array(items) = value else {
        return Err(error());
    };
    match items.as_slice() {
        [a, b] => match (number(a), number(b)) {
            (Some(a), Some(b)) if a.is_finite() && b.is_finite() => Ok((a, b)),
            _ => Err(error()),
        },
        _ => Err(error()),
    }
}

fn bound(table: &toml::Table, key: &str) -> Result<Option<f64>, DistributionError> {
    match table.get(key) {
        None => Ok(None),
        Some(value) => match number(value) {
            Some(x) if x.is_finite() => Ok(Some(x)),
            _ => Err(DistributionError(format!(
                "`{key}` must be a finite number"
            ))),
        },
    }
}

/// Whether both bounds of a `uniform`/`log-uniform`/`normal` are written
/// as TOML integers.
pub fn written_as_integers(table: &toml::Table) -> bool {
    ["uniform", "log-uniform"].iter().any(|key| {
        matches!(table.get(*key), Some(Value::Array(items))
            if items.iter().all(|item| matches!(item, Value::Integer(_))))
    })
}

/// The keys that make a table a distribution rather than a path segment.
pub const KINDS: &[&str] = &["uniform", "log-uniform", "normal", "choice"];

impl Distribution {
    /// Reads a distribution table (`{ uniform = [a, b] }`, …).
    pub fn from_table(table: &toml::Table) -> Result<Self, DistributionError> {
        let kinds: Vec<&str> = KINDS
            .iter()
            .copied()
            .filter(|kind| table.contains_key(*kind))
            .collect();
        let kind = match kinds.as_slice() {
            [kind] => *kind,
            [] => {
                return Err(DistributionError(format!(
                    "no distribution: give one of {}",
                    KINDS.join(", ")
                )));
            }
            _ => {
                return Err(DistributionError(format!(
                    "several distributions ({}): give one",
                    kinds.join(", ")
                )));
            }
        };
        let allowed: &[&str] = match kind {
            "normal" => &["normal", "min", "max"],
            "choice" => &["choice", "weights"],
            _ => &[kind],
        };
        if let Some(unknown) = table.keys().find(|key| !allowed.contains(&key.as_str())) {
            return Err(DistributionError(format!(
                "unknown key `{unknown}` in a {kind} distribution (allowed: {})",
                allowed.join(", ")
            )));
        }
        let value = &table[kind];
        match kind {
            "uniform" => {
                let (low, high) = pair(value, "uniform")?;
                if low > high {
                    return Err(DistributionError(format!(
                        "empty range: uniform = [{low}, {high}] has low > high"
                    )));
                }
                Ok(Self::Uniform { low, high })
            }
            "log-uniform" => {
                let (low, high) = pair(value, "log-uniform")?;
                if low <= 0.0 {
                    return Err(DistributionError(format!(
                        "log-uniform = [{low}, {high}] needs 0 < low"
                    )));
                }
                if low > high {
                    return Err(DistributionError(format!(
                        "empty range: log-uniform = [{low}, {high}] has low > high"
                    )));
                }
                Ok(Self::LogUniform { low, high })
            }
            "normal" => {
                let (mean, std) = pair(value, "normal")?;
                if std < 0.0 {
                    return Err(DistributionError(format!(
                        "normal = [{mean}, {std}]: negative standard deviation (variance must be ≥ 0)"
                    )));
                }
                let (min, max) = (bound(table, "min")?, bound(table, "max")?);
                if let (Some(min), Some(max)) = (min, max)
                    && min > max
                {
                    return Err(DistributionError(format!(
                        "empty range: min = {min} > max = {max}"
                    )));
                }
                Ok(Self::Normal {
                    mean,
                    std,
                    min,
                    max,
                })
            }
            _ => {
                let Value::Array(values) = value else {
                    return Err(DistributionError(
                        "`choice` must be an array of values".to_owned(),
                    ));
                };
                if values.is_empty() {
                    return Err(DistributionError(
                        "empty range: `choice` has no values".to_owned(),
                    ));
                }
                let weights: Vec<f64> = match table.get("weights") {
                    None => vec![1.0; values.len()],
                    Some(Value::Array(weights)) => weights
                        .iter()
                        .map(|w| number(w).filter(|w| w.is_finite() && *w >= 0.0))
                        .collect::<Option<Vec<f64>>>()
                        .ok_or_else(|| {
                            DistributionError(
                                "`weights` must be finite numbers, 0 or above".to_owned(),
                            )
                        })?,
                    Some(_) => {
                        return Err(DistributionError(
                            "`weights` must be an array of numbers".to_owned(),
                        ));
                    }
                };
                if weights.len() != values.len() {
                    return Err(DistributionError(format!(
                        "{} weights for {} values",
                        weights.len(),
                        values.len()
                    )));
                }
                let total: f64 = weights.iter().sum();
                if total <= 0.0 {
                    return Err(DistributionError("the weights add up to 0".to_owned()));
                }
                let mut running = 0.0;
                let cumulative = weights
                    .iter()
                    .map(|w| {
                        running += w;
                        running / total
                    })
                    .collect();
                Ok(Self::Choice {
                    values: values.clone(),
                    cumulative,
                })
            }
        }
    }

    /// The values validated up front: the ends of the range (for an
    /// unbounded normal, [`NORMAL_CHECK_SIGMAS`] standard deviations out),
    /// every choice.
    pub fn extremes(&self, integer: bool) -> Vec<Value> {
        let as_value = |x: f64| {
            if integer {
                Value::Integer(x.round() as i64)
            } else {
                Value::Float(x)
            }
        };
        match self {
            Self::Uniform { low, high } | Self::LogUniform { low, high } => {
                vec![as_value(*low), as_value(*high)]
            }
            Self::Normal {
                mean,
                std,
                min,
                max,
            } => vec![
                as_value(min.unwrap_or(mean - NORMAL_CHECK_SIGMAS * std)),
                as_value(max.unwrap_or(mean + NORMAL_CHECK_SIGMAS * std)),
            ],
            Self::Choice { values, .. } => values.clone(),
        }
    }

    /// One draw, and the index of the choice it made (choices only).
    pub fn draw(&self, rng: &mut SplitMix64, integer: bool) -> (Value, Option<usize>) {
        let as_value = |x: f64| {
            if integer {
                Value::Integer(x.round() as i64)
            } else {
                Value::Float(x)
            }
        };
        match self {
            Self::Uniform { low, high } => {
                if integer {
                    let (low, high) = (low.ceil(), high.floor());
                    let span = (high - low).max(0.0) as u32;
                    let k = rng.next_below(span.saturating_add(1));
                    (Value::Integer(low as i64 + i64::from(k)), None)
                } else {
                    (Value::Float(low + (high - low) * rng.next_f64()), None)
                }
            }
            Self::LogUniform { low, high } => {
                let (a, b) = (low.ln(), high.ln());
                (as_value((a + (b - a) * rng.next_f64()).exp()), None)
            }
            Self::Normal {
                mean,
                std,
                min,
                max,
            } => {
                let (lo, hi) = (
                    min.unwrap_or(f64::NEG_INFINITY),
                    max.unwrap_or(f64::INFINITY),
                );
                let mut x = mean + std * rng.next_gaussian();
                for _ in 0..NORMAL_REJECTION_TRIES {
                    if (lo..=hi).contains(&x) {
                        break;
                    }
                    x = mean + std * rng.next_gaussian();
                }
                (as_value(x.clamp(lo, hi)), None)
            }
            Self::Choice { values, cumulative } => {
                let u = rng.next_f64();
                let index = cumulative
                    .iter()
                    .position(|c| u < *c)
                    .unwrap_or(values.len() - 1);
                (values[index].clone(), Some(index))
            }
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::panic)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Distribution, DistributionError> {
        let table: toml::Table = toml::from_str(&format!("d = {text}")).unwrap();
        let Value::Table(inner) = &table["d"] else {
            panic!("not a table")
        };
        Distribution::from_table(inner)
    }

    #[test]
    fn draws_stay_in_their_ranges_with_the_right_moments() {
        let mut rng = SplitMix64::new(5);
        let uniform = parse("{ uniform = [1.0, 3.0] }").unwrap();
        let log = parse("{ log-uniform = [0.1, 10.0] }").unwrap();
        let normal = parse("{ normal = [2.0, 0.5], min = 1.5 }").unwrap();
        let integers = parse("{ uniform = [0, 3] }").unwrap();
        let n = 40_000;
        let (mut u_sum, mut log_sum, mut below_one, mut counts) = (0.0, 0.0, 0, [0usize; 4]);
        for _ in 0..n {
            let Value::Float(u) = uniform.draw(&mut rng, false).0 else {
                panic!()
            };
            assert!((1.0..=3.0).contains(&u));
            u_sum += u;
            let Value::Float(l) = log.draw(&mut rng, false).0 else {
                panic!()
            };
            assert!((0.1..=10.0).contains(&l));
            log_sum += l.ln();
            below_one += usize::from(l < 1.0);
            let Value::Float(x) = normal.draw(&mut rng, false).0 else {
                panic!()
            };
            assert!(x >= 1.5);
            let Value::Integer(k) = integers.draw(&mut rng, true).0 else {
                panic!()
            };
            counts[k as usize] += 1;
        }
        assert!((u_sum / n as f64 - 2.0).abs() < 0.02);
        assert!((log_sum / n as f64).abs() < 0.03);
        assert!((below_one as f64 / n as f64 - 0.5).abs() < 0.01);
        for count in counts {
            assert!((count as f64 / n as f64 - 0.25).abs() < 0.01, "{counts:?}");
        }
    }

    #[test]
    fn weighted_choice_follows_its_weights() {
        let mut rng = SplitMix64::new(9);
        let choice = parse(r#"{ choice = ["a", "b"], weights = [3, 1] }"#).unwrap();
        let n = 20_000;
        let a = (0..n)
            .filter(|_| choice.draw(&mut rng, false).1 == Some(0))
            .count();
        assert!((a as f64 / n as f64 - 0.75).abs() < 0.01);
    }

    #[test]
    fn bad_distributions_say_why() {
        for (text, says) in [
            ("{ uniform = [3.0, 1.0] }", "empty range"),
            ("{ normal = [0.0, -1.0] }", "negative standard deviation"),
            ("{ log-uniform = [0.0, 1.0] }", "0 < low"),
            ("{ choice = [] }", "empty range"),
            ("{ uniform = [1.0] }", "two finite numbers"),
            ("{ uniform = [1.0, 2.0], normal = [1.0, 1.0] }", "several"),
            ("{ unifrom = [1.0, 2.0] }", "no distribution"),
            ("{ normal = [1.0, 1.0], mni = 0.0 }", "unknown key `mni`"),
            (
                "{ choice = [1, 2], weights = [1] }",
                "1 weights for 2 values",
            ),
            (
                "{ normal = [1.0, 1.0], min = 2.0, max = 1.0 }",
                "empty range",
            ),
        ] {
            let error = parse(text).unwrap_err().0;
            assert!(error.contains(says), "{text}: {error}");
        }
    }
}
