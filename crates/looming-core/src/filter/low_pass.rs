//! First-order low-pass filter defined by a time constant.
//!
//! Model: the discretised RC filter `y_k = y_(k−1) + α (x_k − y_(k−1))` with
//! `α = dt / (τ + dt)`, where `dt` is the real time since the previous sample
//! (s) and `τ` the time constant (s). Because α is recomputed from each `dt`,
//! the filter has the same corner frequency `1/(2πτ)` at any sample rate —
//! unlike a fixed-α filter, whose smoothing changes with the frame rate.
//! `τ = 0` passes the input through unchanged.

/// The project's one default time constant for the low-pass on the
/// divergence a pilot flies on (s): `looming divergence`'s
/// `divergence_filtered` column, the simulator's camera
/// (`low_pass_time_constant_s`) and the C API's flight loop use it.
///
/// Not for the EKF: the flight loop gives the estimator the raw divergence,
/// because a low-pass adds a lag its model does not know. Measured
/// (docs/benchmarks.md, "Low-pass time constant"): the demo (Fig. 8,
/// camera in the loop) gives 3.2 % height error with the EKF on the 0.03 s
/// low-passed divergence and 1.1 % on the raw one; with the raw EKF the
/// pilot's τ changes fig6–fig8 by less than 0.1 point between 0 and 0.1 s.
pub const DIVERGENCE_LOW_PASS_S: f64 = 0.03;

/// First-order low-pass filter with a time constant in seconds.
///
/// # Examples
///
/// ```
/// use looming_core::filter::LowPass;
///
/// let mut filter = LowPass::new(0.1);
/// assert_eq!(filter.update(1.0, 0.1), 1.0); // first sample initialises
/// let y = filter.update(0.0, 0.1); // α = 0.1 / (0.1 + 0.1) = 0.5
/// assert!((y - 0.5).abs() < 1e-12);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowPass {
    time_constant_s: f64,
    output: Option<f64>,
}

impl LowPass {
    /// A filter with time constant `time_constant_s` (s). A negative or
    /// non-finite value is treated as 0 (no filtering).
    pub fn new(time_constant_s: f64) -> Self {
        let time_constant_s = if time_constant_s.is_finite() && time_constant_s > 0.0 {
            time_constant_s
        } else {
            0.0
        };
        Self {
            time_constant_s,
            output: None,
        }
    }

    /// The time constant τ (s).
    pub fn time_constant_s(&self) -> f64 {
        self.time_constant_s
    }

    /// Feeds one sample `input` taken `dt_s` seconds after the previous one
    /// and returns the filtered value. The first sample initialises the
    /// output. A non-finite `input` is ignored (the previous output is
    /// returned, or NaN before any valid sample); a non-positive or
    /// non-finite `dt_s` leaves the output unchanged.
    pub fn update(&mut self, input: f64, dt_s: f64) -> f64 {
        if !input.is_finite() {
            return self.output.unwrap_or(f64::NAN);
        }
        let next = match self.output {
            None => input,
            Some(previous) if dt_s.is_finite() && dt_s > 0.0 => {
                let alpha = dt_s / (self.time_constant_s + dt_s);
                previous + alpha * (input - previous)
            }
            Some(previous) => previous,
        };
        self.output = Some(next);
        next
    }

    /// The steady-state ratio of the output's variance to the input's for
    /// white input noise at a sample step `dt_s` (s): `α/(2 − α)`,
    /// `α = dt/(τ + dt)`; 1 without filtering.
    pub fn variance_ratio(&self, dt_s: f64) -> f64 {
        if !(dt_s.is_finite() && dt_s > 0.0) {
            return 1.0;
        }
        let alpha = dt_s / (self.time_constant_s + dt_s);
        alpha / (2.0 - alpha)
    }

    /// The last output, if any sample was accepted.
    pub fn output(&self) -> Option<f64> {
        self.output
    }

    /// Forgets the state; the next sample initialises the output again.
    pub fn reset(&mut self) {
        self.output = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn step_response_matches_time_constant_at_any_rate() {
        // After t = τ, a first-order filter reaches 1 − e^(−1) ≈ 63 % of a
        // step; the discretisation error shrinks with dt.
        for rate_hz in [30.0, 100.0, 1000.0] {
            let dt = 1.0 / rate_hz;
            let mut filter = LowPass::new(0.5);
            filter.update(0.0, dt);
            let steps = (0.5 / dt).round() as usize;
            let mut y = 0.0;
            for _ in 0..steps {
                y = filter.update(1.0, dt);
            }
            assert_relative_eq!(y, 1.0 - (-1.0f64).exp(), epsilon = 0.02);
        }
    }

    #[test]
    fn zero_time_constant_passes_through_and_nan_is_ignored() {
        let mut filter = LowPass::new(0.0);
        assert_eq!(filter.update(2.0, 0.1), 2.0);
        assert_eq!(filter.update(-3.0, 0.1), -3.0);
        assert_eq!(filter.update(f64::NAN, 0.1), -3.0);
        filter.reset();
        assert!(filter.output().is_none());
    }

    #[test]
    fn a_step_that_is_not_positive_and_finite_leaves_the_output() {
        let filter = LowPass::new(0.25);
        assert_eq!(filter.time_constant_s(), 0.25);
        for dt_s in [0.0, -0.1, f64::NAN, f64::INFINITY] {
            let mut filter = filter;
            filter.update(1.0, 0.05);
            assert_eq!(filter.update(5.0, dt_s), 1.0, "dt = {dt_s}");
        }
    }

    /// α = 0.05/(0.25 + 0.05) = 1/6: the output's variance is α/(2 − α) =
    /// 1/11 of the input's; 1 without filtering or without a step.
    #[test]
    fn variance_ratio_is_alpha_over_two_minus_alpha() {
        let filter = LowPass::new(0.25);
        assert_relative_eq!(filter.variance_ratio(0.05), 1.0 / 11.0, epsilon = 1e-15);
        assert_eq!(LowPass::new(0.0).variance_ratio(0.05), 1.0);
        assert_eq!(filter.variance_ratio(0.0), 1.0);
        assert_eq!(filter.variance_ratio(f64::NAN), 1.0);
    }

    #[test]
    fn output_and_reset() {
        let mut filter = LowPass::new(0.25);
        assert_eq!(filter.output(), None);
        filter.update(2.0, 0.05);
        assert_eq!(filter.output(), Some(2.0));
        filter.reset();
        assert_eq!(filter.output(), None);
        assert_eq!(filter.update(-1.0, 0.05), -1.0, "the first sample again");
    }
}
