//! Parameters of the gain strategies: constant-divergence landings whose
//! gain is fixed, adapted, ramped or scheduled (see [`super::gain`]).
//!
//! Gains `K` are in m/s ((m/s²) per (1/s)), integral gains `ki` in m,
//! divergences in 1/s (< 0 descending), covariances in the detector's
//! unit ([`crate::oscillation::OscillationConfig`]).

use crate::oscillation::{OnsetCalibration, OscillationConfig, OscillationError};

/// Fixed gain; the oscillation onset (reached where `K` becomes critical,
/// at `Z ≈ K/g_c`) gives the estimator that height and starts the final
/// landing (de Croon 2016; Paparazzi's fixed-gain mode).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct FixedGainConfig {
    /// Divergence set-point D* (1/s, < 0).
    pub setpoint_per_s: f64,
    /// Proportional gain K (m/s, > 0).
    pub gain: f64,
    /// Integral gain (m, ≥ 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub ki: f64,
    /// The onset detector.
    pub detector: OscillationConfig,
    /// Height from the gain at the onset.
    pub calibration: OnsetCalibration,
    /// Onsets are ignored for this long after the start (s, ≥ 0): the
    /// step from hover to D* overshoots, and an overshoot looks like half
    /// an oscillation (Paparazzi waits 2.5 s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub arm_after_s: f64,
}

/// Adaptive gain (Ho et al., T-RO 2018; Paparazzi's adaptive mode): the
/// gain is driven so that the oscillation covariance stays at a small
/// negative set-point, i.e. the loop stays at the edge of oscillation all
/// the way down; the gain then tracks the critical gain, hence the height.
///
/// With `e = clamp((c* − c)/|c*|, −1, 1)` (c the covariance, c* the
/// set-point): `d ln K/dt = −adaptation_rate_per_s · e`, and the gain
/// flown is `K·(1 − proportional · e)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct AdaptiveGainConfig {
    /// Divergence set-point D* (1/s, < 0).
    pub setpoint_per_s: f64,
    /// Gain at the start (m/s, > 0): below the critical gain.
    pub initial_gain: f64,
    /// Integral gain (m, ≥ 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub ki: f64,
    /// Covariance set-point c* (< 0, the detector's unit).
    pub covariance_setpoint: f64,
    /// Rate of the gain's adaptation (1/s, > 0).
    pub adaptation_rate_per_s: f64,
    /// Proportional part of the adaptation (≥ 0, < 1).
    #[cfg_attr(feature = "serde", serde(default))]
    pub proportional: f64,
    /// Gain bounds (m/s, 0 < min ≤ max).
    pub min_gain: f64,
    /// Highest gain (m/s).
    pub max_gain: f64,
    /// The covariance detector (its threshold is unused: the set-point
    /// replaces it).
    pub detector: OscillationConfig,
    /// Height from the adapted gain.
    pub calibration: OnsetCalibration,
    /// Interval between two heights handed to the estimator (s, > 0),
    /// once the loop has first reached the set-point.
    pub observe_every_s: f64,
}

/// Exponential gain in phases (Paparazzi's exponential mode): hover while
/// the gain grows as `K₀·e^(r t)` until the onset; the onset gives the
/// height; hover `hover_s` with the gain reduced; then descend at D* with
/// `K(t) = K_h·e^(D* t)`, which keeps `K/Z` constant as `Z = Z₀·e^(D* t)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct ExponentialGainConfig {
    /// Divergence set-point of the descent D* (1/s, < 0).
    pub setpoint_per_s: f64,
    /// Gain at the start of the ramp K₀ (m/s, > 0).
    pub initial_gain: f64,
    /// Growth rate of the ramp r (1/s, > 0).
    pub ramp_rate_per_s: f64,
    /// Gain after the onset, as a fraction of the onset's (0 < f < 1).
    pub reduction: f64,
    /// Hover after the onset (s, ≥ 0).
    pub hover_s: f64,
    /// Integral gain (m, ≥ 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub ki: f64,
    /// The onset detector.
    pub detector: OscillationConfig,
    /// Height from the gain at the onset.
    pub calibration: OnsetCalibration,
}

/// Gain scheduled from the estimated height, `K = gain_per_m · Ẑ`, so that
/// the loop gain `K/Z` stays constant as long as the estimate is right
/// (the authors' EKF code).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct ScheduledGainConfig {
    /// Divergence set-point D* (1/s, < 0).
    pub setpoint_per_s: f64,
    /// Gain per metre of estimated height (1/s, > 0).
    pub gain_per_m: f64,
    /// Integral gain (m, ≥ 0).
    #[cfg_attr(feature = "serde", serde(default))]
    pub ki: f64,
    /// Gain bounds (m/s, 0 < min ≤ max).
    pub min_gain: f64,
    /// Highest gain (m/s).
    pub max_gain: f64,
}

fn check(parameter: &'static str, value: f64, ok: bool) -> Result<(), OscillationError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(OscillationError::InvalidConfig { parameter, value })
    }
}

fn check_setpoint_and_ki(setpoint_per_s: f64, ki: f64) -> Result<(), OscillationError> {
    check("setpoint_per_s", setpoint_per_s, setpoint_per_s < 0.0)?;
    check("ki", ki, ki >= 0.0)
}

impl FixedGainConfig {
    /// Checks every parameter against its documented domain.
    pub fn validate(&self) -> Result<(), OscillationError> {
        check_setpoint_and_ki(self.setpoint_per_s, self.ki)?;
        check("gain", self.gain, self.gain > 0.0)?;
        check("arm_after_s", self.arm_after_s, self.arm_after_s >= 0.0)?;
        self.detector.validate()?;
        self.calibration.validate()
    }
}

impl AdaptiveGainConfig {
    /// Checks every parameter against its documented domain.
    pub fn validate(&self) -> Result<(), OscillationError> {
        check_setpoint_and_ki(self.setpoint_per_s, self.ki)?;
        check("initial_gain", self.initial_gain, self.initial_gain > 0.0)?;
        check(
            "covariance_setpoint",
            self.covariance_setpoint,
            self.covariance_setpoint < 0.0,
        )?;
        check(
            "adaptation_rate_per_s",
            self.adaptation_rate_per_s,
            self.adaptation_rate_per_s > 0.0,
        )?;
        check(
            "proportional",
            self.proportional,
            (0.0..1.0).contains(&self.proportional),
        )?;
        check("min_gain", self.min_gain, self.min_gain > 0.0)?;
        check("max_gain", self.max_gain, self.max_gain >= self.min_gain)?;
        check(
            "observe_every_s",
            self.observe_every_s,
            self.observe_every_s > 0.0,
        )?;
        self.detector.validate()?;
        self.calibration.validate()
    }
}

impl ExponentialGainConfig {
    /// Checks every parameter against its documented domain.
    pub fn validate(&self) -> Result<(), OscillationError> {
        check_setpoint_and_ki(self.setpoint_per_s, self.ki)?;
        check("initial_gain", self.initial_gain, self.initial_gain > 0.0)?;
        check(
            "ramp_rate_per_s",
            self.ramp_rate_per_s,
            self.ramp_rate_per_s > 0.0,
        )?;
        check(
            "reduction",
            self.reduction,
            self.reduction > 0.0 && self.reduction < 1.0,
        )?;
        check("hover_s", self.hover_s, self.hover_s >= 0.0)?;
        self.detector.validate()?;
        self.calibration.validate()
    }
}

impl ScheduledGainConfig {
    /// Checks every parameter against its documented domain.
    pub fn validate(&self) -> Result<(), OscillationError> {
        check_setpoint_and_ki(self.setpoint_per_s, self.ki)?;
        check("gain_per_m", self.gain_per_m, self.gain_per_m > 0.0)?;
        check("min_gain", self.min_gain, self.min_gain > 0.0)?;
        check("max_gain", self.max_gain, self.max_gain >= self.min_gain)
    }
}
