//! The critical gain of a constant-divergence loop, from its delay and
//! lags (the derivation is in `docs/oscillation.md`).
//!
//! Linearised about a hover (or a slow descent) at height Z, the loop is
//!
//! ```text
//! Vz = a/s,   a = μ/(1 + τ_a s),   D = Vz/Z,
//! D_m = D · e^(−s τ_d) / Π (1 + τ_i s),   μ = −K · D_m
//! ```
//!
//! with τ_a the actuator lag, τ_d the pure delay and τ_i the other lags
//! (a low-pass on the divergence). The open loop is
//! `L(s) = (K/Z) · e^(−s τ_d) / (s · Π_j (1 + τ_j s))` over all lags τ_j.
//! Its phase reaches −π at the critical frequency ω_c solving
//!
//! ```text
//! ω τ_d + Σ_j atan(ω τ_j) = π/2
//! ```
//!
//! (the left side grows with ω, so one root), and |L(jω_c)| = 1 gives
//!
//! ```text
//! K_c = g_c · Z,   g_c = ω_c · Π_j √(1 + ω_c² τ_j²)   (1/s)
//! ```
//!
//! The camera's delay: the divergence of the frame pair ending at `t_k`
//! is the mean over the frame interval T (T/2 late), the command is held
//! over the next interval (T/2 more), and processing adds `n` frames:
//! `τ_d = (n + 1)·T` ([`LoopModel::camera`]).

use super::OscillationError;

/// Most lags a [`LoopModel`] holds.
const MAX_LAGS: usize = 4;

/// A loop's pure delay and first-order lags.
///
/// # Examples
///
/// ```
/// use looming_core::oscillation::LoopModel;
///
/// // 30 Hz camera, no processing delay, 0.05 s actuator, 0.03 s low-pass.
/// let model = LoopModel::camera(1.0 / 30.0, 0, 0.05, 0.03)?;
/// let gain_per_m = model.critical_gain_per_m()?;
/// assert!((gain_per_m - 20.66).abs() < 0.01); // docs/oscillation.md
/// // A hover at 4 m oscillates from K = 4·g_c on.
/// assert!((model.height_m(4.0 * gain_per_m)? - 4.0).abs() < 1e-9);
/// # Ok::<(), looming_core::oscillation::OscillationError>(())
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoopModel {
    delay_s: f64,
    lags_s: [f64; MAX_LAGS],
}

impl LoopModel {
    /// A loop with pure delay `delay_s` (s, ≥ 0) and first-order lags
    /// `lags_s` (s, ≥ 0, at most four; zeros are ignored).
    pub fn new(delay_s: f64, lags_s: &[f64]) -> Result<Self, OscillationError> {
        if !(delay_s.is_finite() && delay_s >= 0.0) {
            return Err(OscillationError::InvalidConfig {
                parameter: "delay_s",
                value: delay_s,
            });
        }
        if lags_s.len() > MAX_LAGS {
            return Err(OscillationError::InvalidConfig {
                parameter: "number of lags",
                value: lags_s.len() as f64,
            });
        }
        let mut stored = [0.0; MAX_LAGS];
        for (slot, &lag_s) in stored.iter_mut().zip(lags_s) {
            if !(lag_s.is_finite() && lag_s >= 0.0) {
                return Err(OscillationError::InvalidConfig {
                    parameter: "lag time constant",
                    value: lag_s,
                });
            }
            *slot = lag_s;
        }
        Ok(Self {
            delay_s,
            lags_s: stored,
        })
    }

    /// The loop of a camera at frame period `frame_period_s` (s, > 0)
    /// whose divergence arrives `delay_frames` frames after its frame
    /// pair, an actuator lag `actuator_time_constant_s` and a low-pass
    /// `low_pass_time_constant_s` on the divergence:
    /// `τ_d = (delay_frames + 1)·T`.
    pub fn camera(
        frame_period_s: f64,
        delay_frames: usize,
        actuator_time_constant_s: f64,
        low_pass_time_constant_s: f64,
    ) -> Result<Self, OscillationError> {
        if !(frame_period_s.is_finite() && frame_period_s > 0.0) {
            return Err(OscillationError::InvalidConfig {
                parameter: "frame_period_s",
                value: frame_period_s,
            });
        }
        Self::new(
            (delay_frames as f64 + 1.0) * frame_period_s,
            &[actuator_time_constant_s, low_pass_time_constant_s],
        )
    }

    /// The pure delay τ_d (s).
    pub fn delay_s(&self) -> f64 {
        self.delay_s
    }

    fn phase_lag_rad(&self, omega: f64) -> f64 {
        omega * self.delay_s
            + self
                .lags_s
                .iter()
                .map(|&lag_s| libm::atan(omega * lag_s))
                .sum::<f64>()
    }

    /// The critical frequency ω_c (rad/s), where the loop's phase is −π.
    pub fn critical_frequency_rad_s(&self) -> Result<f64, OscillationError> {
        let target = core::f64::consts::FRAC_PI_2;
        if self.delay_s == 0.0 && self.lags_s.iter().filter(|&&lag| lag > 0.0).count() < 2 {
            // One lag alone tends to π/2 without reaching it.
            return Err(OscillationError::NoCriticalGain);
        }
        // Bracket the root, then bisect (the phase lag grows with ω).
        let mut high = 1.0;
        while self.phase_lag_rad(high) < target {
            high *= 2.0;
            if high > 1e9 {
                return Err(OscillationError::NoCriticalGain);
            }
        }
        let mut low = 0.0;
        for _ in 0..200 {
            let mid = 0.5 * (low + high);
            if self.phase_lag_rad(mid) < target {
                low = mid;
            } else {
                high = mid;
            }
        }
        Ok(0.5 * (low + high))
    }

    /// `g_c = K_c / Z` (1/s): the critical gain per metre of height.
    pub fn critical_gain_per_m(&self) -> Result<f64, OscillationError> {
        let omega = self.critical_frequency_rad_s()?;
        Ok(omega
            * self
                .lags_s
                .iter()
                .map(|&lag_s| libm::sqrt(1.0 + omega * omega * lag_s * lag_s))
                .product::<f64>())
    }

    /// The height (m) at which gain `gain` (m/s, > 0) is critical.
    pub fn height_m(&self, gain: f64) -> Result<f64, OscillationError> {
        if !(gain.is_finite() && gain > 0.0) {
            return Err(OscillationError::NonFiniteSample {
                input: "gain",
                value: gain,
            });
        }
        Ok(gain / self.critical_gain_per_m()?)
    }

    /// Half the oscillation period, in samples of `sample_period_s`: the
    /// delay that makes the past-divergence covariance most negative.
    pub fn half_period_samples(&self, sample_period_s: f64) -> Result<usize, OscillationError> {
        let omega = self.critical_frequency_rad_s()?;
        let half_period_s = core::f64::consts::PI / omega;
        Ok(libm::round(half_period_s / sample_period_s).max(1.0) as usize)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn a_pure_delay_has_the_textbook_critical_point() {
        // L = (K/Z) e^(−sτ)/s: ω_c = π/(2τ), K_c/Z = ω_c.
        let model = LoopModel::new(0.1, &[]).unwrap();
        let omega = model.critical_frequency_rad_s().unwrap();
        assert!((omega - core::f64::consts::PI / 0.2).abs() < 1e-9);
        assert!((model.critical_gain_per_m().unwrap() - omega).abs() < 1e-9);
    }

    #[test]
    fn two_equal_lags_cross_at_their_corner() {
        // atan(ωτ)·2 = π/2 at ωτ = 1; |L| = 1 at K/Z = ω·2.
        let model = LoopModel::new(0.0, &[0.05, 0.05]).unwrap();
        assert!((model.critical_frequency_rad_s().unwrap() - 20.0).abs() < 1e-9);
        assert!((model.critical_gain_per_m().unwrap() - 40.0).abs() < 1e-9);
    }

    #[test]
    fn a_loop_without_delay_never_oscillates() {
        for lags in [&[][..], &[0.05][..], &[0.0, 0.1][..]] {
            let model = LoopModel::new(0.0, lags).unwrap();
            assert_eq!(
                model.critical_gain_per_m(),
                Err(OscillationError::NoCriticalGain)
            );
        }
        assert!(LoopModel::new(-0.1, &[]).is_err());
        assert!(LoopModel::new(0.1, &[f64::NAN]).is_err());
        assert!(LoopModel::camera(0.0, 0, 0.05, 0.0).is_err());
    }
}
