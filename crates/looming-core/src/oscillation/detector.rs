//! Oscillation detection from covariances over a sliding window
//! (Paparazzi's `optical_flow_landing.c` detects the same way; the code
//! here is written from the description).
//!
//! Each control sample gives the (filtered) divergence `D_k` (1/s) and
//! the command `μ_k` (m/s²) computed from it. Over the last `W =
//! window_samples` samples the detector computes one of
//!
//! ```text
//! thrust:           c = cov(D_k, μ_k)                   (m/s³)
//! past divergence:  c = cov(D_k, D_(k−d)),  d = delay_samples   (1/s²)
//! ```
//!
//! (population covariances, divided by `W`). Both are negative in an
//! oscillation: `μ = K(D* − D)` opposes `D`, and `D` half a period ago
//! has the opposite sign — choose `d` near half the oscillation period
//! ([`super::LoopModel::half_period_samples`]). The loop is oscillating
//! when `c ≤ −threshold`. The thrust covariance also grows with `K`
//! (it is `−K·var(D)` for a P law), the past-divergence one does not: it
//! reads the same oscillation amplitude at any height, which is why it is
//! the default. Pure sensor noise gives `c ≈ 0` with the past divergence
//! (white noise is uncorrelated over `d ≥ 1` samples).

use super::OscillationError;

/// Longest window the detector holds (samples).
pub const MAX_WINDOW_SAMPLES: usize = 64;
/// Longest delay of the past-divergence covariance (samples).
pub const MAX_DELAY_SAMPLES: usize = 64;
const HISTORY: usize = MAX_WINDOW_SAMPLES + MAX_DELAY_SAMPLES;

/// Which covariance the detector computes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(rename_all = "kebab-case")
)]
pub enum CovarianceMethod {
    /// `cov(D_k, μ_k)` (m/s³).
    Thrust,
    /// `cov(D_k, D_(k−d))` (1/s²).
    PastDivergence,
}

/// Parameters of [`OscillationDetector`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct OscillationConfig {
    /// The covariance computed.
    pub method: CovarianceMethod,
    /// Samples in the window `W` (2..=[`MAX_WINDOW_SAMPLES`]; Paparazzi:
    /// 30).
    pub window_samples: usize,
    /// Delay `d` of the past divergence (1..=[`MAX_DELAY_SAMPLES`]; unused
    /// by the thrust method; Paparazzi: 15 at its loop's rate).
    pub delay_samples: usize,
    /// Oscillating when the covariance is at or below `−threshold` (> 0;
    /// 1/s² for the past divergence, m/s³ for the thrust).
    pub threshold: f64,
}

impl Default for OscillationConfig {
    /// The past divergence over 30 samples (1 s at 30 Hz) with a delay of
    /// 10 samples (half the period of the simulated loop's oscillation
    /// without processing delay, about 0.6 s), oscillating below −2e−5
    /// 1/s² (a divergence swinging about ±0.006 1/s, ten times the
    /// camera-in-the-loop's noise at hover).
    fn default() -> Self {
        Self {
            method: CovarianceMethod::PastDivergence,
            window_samples: 30,
            delay_samples: 10,
            threshold: 2e-5,
        }
    }
}

impl OscillationConfig {
    /// Checks every parameter against its documented domain.
    pub fn validate(&self) -> Result<(), OscillationError> {
        if !(2..=MAX_WINDOW_SAMPLES).contains(&self.window_samples) {
            return Err(OscillationError::InvalidConfig {
                parameter: "window_samples",
                value: self.window_samples as f64,
            });
        }
        if !(1..=MAX_DELAY_SAMPLES).contains(&self.delay_samples) {
            return Err(OscillationError::InvalidConfig {
                parameter: "delay_samples",
                value: self.delay_samples as f64,
            });
        }
        if !(self.threshold.is_finite() && self.threshold > 0.0) {
            return Err(OscillationError::InvalidConfig {
                parameter: "threshold",
                value: self.threshold,
            });
        }
        Ok(())
    }
}

/// The sliding-window covariance detector.
///
/// # Examples
///
/// ```
/// use looming_core::oscillation::{OscillationConfig, OscillationDetector};
///
/// let mut detector = OscillationDetector::new(OscillationConfig::default())?;
/// // A divergence swinging ±0.1 1/s with a period of 20 samples.
/// for k in 0..60 {
///     let divergence = 0.1 * (core::f64::consts::TAU * k as f64 / 20.0).sin();
///     detector.push(divergence, -5.0 * divergence)?;
/// }
/// assert!(detector.is_oscillating());
/// # Ok::<(), looming_core::oscillation::OscillationError>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct OscillationDetector {
    config: OscillationConfig,
    divergence_per_s: [f64; HISTORY],
    thrust_mps2: [f64; MAX_WINDOW_SAMPLES],
    /// Samples pushed so far (saturating).
    count: usize,
    covariance: Option<f64>,
}

impl OscillationDetector {
    /// A detector with an empty window; `config` is checked.
    pub fn new(config: OscillationConfig) -> Result<Self, OscillationError> {
        config.validate()?;
        Ok(Self::clamped(config))
    }

    /// A detector whose window and delay are clamped into their domains
    /// (a threshold that is not a positive number never reports an
    /// oscillation): for callers that cannot fail, whose configuration is
    /// checked elsewhere with [`OscillationConfig::validate`].
    pub fn clamped(config: OscillationConfig) -> Self {
        let config = OscillationConfig {
            window_samples: config.window_samples.clamp(2, MAX_WINDOW_SAMPLES),
            delay_samples: config.delay_samples.clamp(1, MAX_DELAY_SAMPLES),
            ..config
        };
        Self {
            config,
            divergence_per_s: [0.0; HISTORY],
            thrust_mps2: [0.0; MAX_WINDOW_SAMPLES],
            count: 0,
            covariance: None,
        }
    }

    /// The parameters.
    pub fn config(&self) -> &OscillationConfig {
        &self.config
    }

    /// Empties the window.
    pub fn reset(&mut self) {
        self.count = 0;
        self.covariance = None;
    }

    /// Samples needed before the covariance exists.
    pub fn samples_needed(&self) -> usize {
        match self.config.method {
            CovarianceMethod::Thrust => self.config.window_samples,
            CovarianceMethod::PastDivergence => {
                self.config.window_samples + self.config.delay_samples
            }
        }
    }

    /// Adds one sample: the divergence (1/s) and the command computed from
    /// it (m/s²). Returns the covariance once the window is full. A
    /// non-finite sample is refused and changes nothing.
    pub fn push(
        &mut self,
        divergence_per_s: f64,
        thrust_mps2: f64,
    ) -> Result<Option<f64>, OscillationError> {
        if !divergence_per_s.is_finite() {
            return Err(OscillationError::NonFiniteSample {
                input: "divergence",
                value: divergence_per_s,
            });
        }
        if !thrust_mps2.is_finite() {
            return Err(OscillationError::NonFiniteSample {
                input: "thrust",
                value: thrust_mps2,
            });
        }
        self.divergence_per_s[self.count % HISTORY] = divergence_per_s;
        self.thrust_mps2[self.count % MAX_WINDOW_SAMPLES] = thrust_mps2;
        // HISTORY is a multiple of MAX_WINDOW_SAMPLES, so the wrap keeps
        // both rings' indices consistent.
        self.count = if self.count + 1 >= 1 << 30 {
            (self.count + 1) % HISTORY + HISTORY
        } else {
            self.count + 1
        };
        self.covariance = (self.count >= self.samples_needed()).then(|| self.compute());
        Ok(self.covariance)
    }

    /// The covariance of the current window, once full.
    pub fn covariance(&self) -> Option<f64> {
        self.covariance
    }

    /// Whether the covariance is at or below `−threshold`.
    pub fn is_oscillating(&self) -> bool {
        self.covariance
            .is_some_and(|covariance| covariance <= -self.config.threshold)
    }

    fn compute(&self) -> f64 {
        let window = self.config.window_samples;
        let newest = self.count - 1;
        let pair = |i: usize| -> (f64, f64) {
            let index = newest - i;
            let a = self.divergence_per_s[index % HISTORY];
            let b = match self.config.method {
                CovarianceMethod::Thrust => self.thrust_mps2[index % MAX_WINDOW_SAMPLES],
                CovarianceMethod::PastDivergence => {
                    self.divergence_per_s[(index - self.config.delay_samples) % HISTORY]
                }
            };
            (a, b)
        };
        let (mut sum_a, mut sum_b) = (0.0, 0.0);
        for i in 0..window {
            let (a, b) = pair(i);
            sum_a += a;
            sum_b += b;
        }
        let n = window as f64;
        let (mean_a, mean_b) = (sum_a / n, sum_b / n);
        let mut sum = 0.0;
        for i in 0..window {
            let (a, b) = pair(i);
            sum += (a - mean_a) * (b - mean_b);
        }
        sum / n
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A P loop on a delayed, lagged double integrator at a fixed height:
    /// `D = Vz/Z` measured `delay` samples late, `μ = −K·D`, first-order
    /// actuator; the gain steps from `gain_before` to `gain_after` at
    /// sample `onset`. Returns the first sample the detector reports an
    /// oscillation, if any.
    fn first_detection(
        config: OscillationConfig,
        gain_before: f64,
        gain_after: f64,
        onset: usize,
    ) -> Option<usize> {
        let dt = 1.0 / 30.0;
        let height_m = 2.0;
        let (mut velocity, mut actuator) = (0.0, 0.0);
        let mut delay_line = [0.0; 2];
        let mut noise = SplitMix64::new(5);
        let mut detector = OscillationDetector::new(config).unwrap();
        for k in 0..600 {
            let measured = delay_line[k % 2] + 0.005 * noise.next_gaussian();
            delay_line[k % 2] = velocity / height_m;
            let gain = if k < onset { gain_before } else { gain_after };
            let command = (-gain * measured).clamp(-5.0, 5.0);
            detector.push(measured, command).unwrap();
            if detector.is_oscillating() {
                return Some(k);
            }
            for _ in 0..10 {
                actuator += (command - actuator) * (dt / 10.0) / 0.05;
                velocity += actuator * dt / 10.0;
            }
        }
        None
    }

    #[test]
    fn a_stable_loop_is_quiet_and_an_unstable_one_is_found_within_3_s_of_its_onset() {
        // This loop: 2 samples of delay and a command held over the next
        // (2.5 samples in all) at 30 Hz, a 0.05 s actuator lag, Z = 2 m.
        let model = super::super::LoopModel::new(2.5 / 30.0, &[0.05]).unwrap();
        let critical = model.critical_gain_per_m().unwrap() * 2.0;
        for method in [CovarianceMethod::PastDivergence, CovarianceMethod::Thrust] {
            let config = OscillationConfig {
                method,
                threshold: match method {
                    // This loop's noise (0.005 1/s) is ten times the camera's.
                    CovarianceMethod::PastDivergence => 1e-3,
                    CovarianceMethod::Thrust => 0.05,
                },
                ..OscillationConfig::default()
            };
            let stable = 0.5 * critical;
            assert_eq!(
                first_detection(config, stable, stable, 0),
                None,
                "{method:?}"
            );
            let found = first_detection(config, stable, 1.5 * critical, 300);
            assert!(
                found.is_some_and(|k| (300..390).contains(&k)),
                "{method:?}: {found:?} (critical gain {critical})"
            );
            // Just below the critical gain the loop rings but is stable.
            let below = first_detection(config, stable, 0.8 * critical, 300);
            assert_eq!(below, None, "{method:?}");
        }
    }

    #[test]
    fn the_past_divergence_covariance_of_a_sine_is_its_autocovariance() {
        let config = OscillationConfig {
            window_samples: 40,
            delay_samples: 5,
            ..OscillationConfig::default()
        };
        let mut detector = OscillationDetector::new(config).unwrap();
        // Period 20 samples, delay 5 = a quarter period: cov = 0.
        for k in 0..200 {
            let d = (core::f64::consts::TAU * k as f64 / 20.0).sin();
            detector.push(d, 0.0).unwrap();
        }
        assert!(detector.covariance().unwrap().abs() < 1e-12);
    }

    #[test]
    fn refuses_bad_samples_and_bad_configs() {
        let mut detector = OscillationDetector::new(OscillationConfig::default()).unwrap();
        detector.push(0.1, 0.0).unwrap();
        let before = detector.clone();
        assert!(detector.push(f64::NAN, 0.0).is_err());
        assert!(detector.push(0.0, f64::INFINITY).is_err());
        assert_eq!(detector, before);
        for config in [
            OscillationConfig {
                window_samples: 1,
                ..OscillationConfig::default()
            },
            OscillationConfig {
                window_samples: MAX_WINDOW_SAMPLES + 1,
                ..OscillationConfig::default()
            },
            OscillationConfig {
                delay_samples: 0,
                ..OscillationConfig::default()
            },
            OscillationConfig {
                threshold: -1.0,
                ..OscillationConfig::default()
            },
        ] {
            assert!(OscillationDetector::new(config).is_err(), "{config:?}");
        }
    }

    #[test]
    fn the_window_slides_without_end() {
        let mut detector = OscillationDetector::clamped(OscillationConfig::default());
        detector.count = (1 << 30) - 3;
        for k in 0..300 {
            detector
                .push(if k % 2 == 0 { 0.1 } else { -0.1 }, 0.0)
                .unwrap();
            assert!(detector.count < 1 << 30);
        }
        // Delay 10 (even): D and D 10 samples ago are equal: cov = +0.01.
        assert!((detector.covariance().unwrap() - 0.01).abs() < 1e-12);
    }

    /// Every covariance the detector reports equals the direct formula on
    /// the last `W` samples, `mean((a − ā)(b − b̄))`, for both methods, from
    /// the first full window on; nothing before.
    #[test]
    fn the_covariance_is_the_windowed_sample_covariance() {
        let mut noise = SplitMix64::new(3);
        let samples: std::vec::Vec<(f64, f64)> = (0..200)
            .map(|_| (noise.next_gaussian(), 2.0 * noise.next_gaussian()))
            .collect();
        for (method, window, delay) in [
            (CovarianceMethod::PastDivergence, 30, 10),
            (CovarianceMethod::PastDivergence, 7, 1),
            (CovarianceMethod::Thrust, 12, 5),
        ] {
            let config = OscillationConfig {
                method,
                window_samples: window,
                delay_samples: delay,
                threshold: 1e-3,
            };
            let mut detector = OscillationDetector::new(config).unwrap();
            assert_eq!(detector.config(), &config);
            for (n, &(d, mu)) in samples.iter().enumerate() {
                let got = detector.push(d, mu).unwrap();
                let count = n + 1;
                if count < detector.samples_needed() {
                    assert_eq!(got, None, "{method:?} after {count}");
                    continue;
                }
                let pair = |i: usize| match method {
                    CovarianceMethod::Thrust => (samples[n - i].0, samples[n - i].1),
                    CovarianceMethod::PastDivergence => {
                        (samples[n - i].0, samples[n - i - delay].0)
                    }
                };
                let w = window as f64;
                let mean_a = (0..window).map(|i| pair(i).0).sum::<f64>() / w;
                let mean_b = (0..window).map(|i| pair(i).1).sum::<f64>() / w;
                let expected = (0..window)
                    .map(|i| (pair(i).0 - mean_a) * (pair(i).1 - mean_b))
                    .sum::<f64>()
                    / w;
                let got = got.unwrap();
                assert!(
                    (got - expected).abs() < 1e-12,
                    "{method:?} at {count}: {got} vs {expected}"
                );
            }
            detector.reset();
            assert_eq!(detector.covariance(), None);
            assert_eq!(detector.push(0.1, 0.2).unwrap(), None);
        }
        // Clamped into the detector's bounds.
        let clamped = OscillationDetector::clamped(OscillationConfig {
            window_samples: 1000,
            delay_samples: 0,
            ..OscillationConfig::default()
        });
        assert_eq!(clamped.config().window_samples, MAX_WINDOW_SAMPLES);
        assert_eq!(clamped.config().delay_samples, 1);
    }
}
