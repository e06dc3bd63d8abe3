//! A processing delay between a sensor and the loop: a reading taken at
//! sample `k` is delivered at sample `k + n`; the first `n` samples
//! deliver no measurement (vision still busy with its first frames).

use std::collections::VecDeque;

use super::Reading;

/// A fixed delay of whole samples.
///
/// # Examples
///
/// ```
/// use looming_sim::sensor::{DelayLine, Reading};
///
/// let reading = |d| Reading {
///     divergence_per_s: Some(d),
///     corners: None,
///     tracked: None,
///     uncertainty_per_s: None,
/// };
/// let mut delay = DelayLine::new(1);
/// assert_eq!(delay.pass(reading(-0.1)).divergence_per_s, None);
/// assert_eq!(delay.pass(reading(-0.2)).divergence_per_s, Some(-0.1));
/// ```
#[derive(Debug, Clone)]
pub struct DelayLine {
    samples: usize,
    queue: VecDeque<Reading>,
}

impl DelayLine {
    /// A delay of `samples` samples (0: readings pass at once).
    pub fn new(samples: usize) -> Self {
        Self {
            samples,
            queue: VecDeque::with_capacity(samples + 1),
        }
    }

    /// Takes this sample's reading and returns the one due now.
    pub fn pass(&mut self, reading: Reading) -> Reading {
        if self.samples == 0 {
            return reading;
        }
        self.queue.push_back(reading);
        if self.queue.len() > self.samples {
            self.queue.pop_front().unwrap_or(NOTHING)
        } else {
            NOTHING
        }
    }
}

const NOTHING: Reading = Reading {
    divergence_per_s: None,
    corners: None,
    tracked: None,
    uncertainty_per_s: None,
};
