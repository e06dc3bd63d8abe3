//! Jump limiter: rejects implausible steps in a measurement.
//!
//! A vision divergence estimate occasionally jumps (a bad frame, a lost
//! track set). The limiter bounds the rate of change of its output to
//! `max_rate_per_s` units per second: `y_k = y_(k−1) + clamp(x_k − y_(k−1),
//! ±max_rate_per_s · dt)`. For divergence (1/s) the rate is in 1/s².

/// Bounds the rate of change of a signal.
///
/// # Examples
///
/// ```
/// use looming_core::filter::JumpLimiter;
///
/// let mut limiter = JumpLimiter::new(1.0); // at most 1 unit per second
/// assert_eq!(limiter.update(0.0, 0.1), 0.0);
/// assert!((limiter.update(5.0, 0.1) - 0.1).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct JumpLimiter {
    max_rate_per_s: f64,
    output: Option<f64>,
}

impl JumpLimiter {
    /// A limiter allowing at most `max_rate_per_s` change per second. A
    /// non-positive or non-finite rate disables limiting.
    pub fn new(max_rate_per_s: f64) -> Self {
        let max_rate_per_s = if max_rate_per_s.is_finite() && max_rate_per_s > 0.0 {
            max_rate_per_s
        } else {
            f64::INFINITY
        };
        Self {
            max_rate_per_s,
            output: None,
        }
    }

    /// Feeds `input` taken `dt_s` seconds after the previous sample and
    /// returns the limited value. The first sample passes unchanged; a
    /// non-finite `input` is ignored; a non-positive `dt_s` allows no change.
    pub fn update(&mut self, input: f64, dt_s: f64) -> f64 {
        if !input.is_finite() {
            return self.output.unwrap_or(f64::NAN);
        }
        let next = match self.output {
            None => input,
            Some(previous) => {
                let max_step = if dt_s.is_finite() && dt_s > 0.0 {
                    self.max_rate_per_s * dt_s
                } else {
                    0.0
                };
                previous + (input - previous).clamp(-max_step, max_step)
            }
        };
        self.output = Some(next);
        next
    }

    /// The last output, if any.
    pub fn output(&self) -> Option<f64> {
        self.output
    }

    /// Forgets the state.
    pub fn reset(&mut self) {
        self.output = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_rate_and_follows_small_changes() {
        let mut limiter = JumpLimiter::new(2.0);
        limiter.update(0.0, 0.05);
        assert!((limiter.update(0.05, 0.05) - 0.05).abs() < 1e-12);
        assert!((limiter.update(10.0, 0.05) - 0.15).abs() < 1e-12);
        assert!((limiter.update(-10.0, 0.05) - 0.05).abs() < 1e-12);
    }

    #[test]
    fn disabled_when_rate_not_positive() {
        let mut limiter = JumpLimiter::new(0.0);
        limiter.update(0.0, 0.1);
        assert_eq!(limiter.update(100.0, 0.1), 100.0);
    }

    #[test]
    fn small_changes_from_a_nonzero_output_pass_exactly() {
        let mut limiter = JumpLimiter::new(2.0);
        assert_eq!(limiter.output(), None);
        limiter.update(1.0, 0.05);
        // Within the 0.1 allowed per 0.05 s: taken as it is.
        assert!((limiter.update(1.08, 0.05) - 1.08).abs() < 1e-12);
        assert_eq!(limiter.output(), Some(limiter.update(1.08, 0.05)));
        limiter.reset();
        assert_eq!(limiter.output(), None);
        assert_eq!(limiter.update(-3.0, 0.05), -3.0, "the first sample passes");
    }

    #[test]
    fn a_step_that_is_not_positive_and_finite_allows_no_change() {
        for dt_s in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let mut limiter = JumpLimiter::new(2.0);
            limiter.update(1.0, 0.05);
            assert_eq!(limiter.update(5.0, dt_s), 1.0, "dt = {dt_s}");
        }
        let mut limiter = JumpLimiter::new(2.0);
        limiter.update(1.0, 0.05);
        assert_eq!(limiter.update(f64::NAN, 0.05), 1.0, "NaN input ignored");
    }
}
