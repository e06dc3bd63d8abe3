//! Persistent excitation: a small sinusoid added to the landing's command
//! so that the height stays observable all the way down.
//!
//! In a constant-divergence descent the divergence is constant, and the
//! efference copy `μ` is all the estimator has to split `D = Vz/Z` into
//! height and velocity. When the copy lies — a hover-trim error `b`, a
//! drag `−c·Vz` — the split drifts: with `D` constant, `Z = Z₀e^(Dt)`, the
//! command is `μ = D(D + c)·Z − b`, which a filter modelling `Z̈ = μ + b̂`
//! explains just as well with the height `(1 + c/D)·Z` (too low, for a
//! descent against drag). That is the direction a constant divergence
//! cannot observe; the longer the descent, the closer the estimate
//! drifts towards it.
//!
//! A sinusoid `μ_d = A·sin(2π f t)` added to the command moves the
//! divergence by `δD ≈ A/(2π f·Z)` at a frequency far above the
//! divergence loop's bandwidth (K/Z, under 1 rad/s for the paper's gains)
//! and the drag's (`c`, 0.1 1/s): the ratio of the known `μ_d` to the
//! measured `δD` gives `Z`, and neither a constant bias nor a drag moves
//! it. The amplitude follows the estimated height, `A = 2π f·δD*·Ẑ`, so
//! the divergence swings by about `δD*` at every height (and the velocity
//! by `δD*·Ẑ`, which vanishes at touchdown).
//!
//! The sine's phase counts from the start of each dithered phase, so the
//! command has no step there; the velocity it adds is
//! `(A/ω)·(1 − cos ωt)`: a climb of `A/ω = δD*·Ẑ` on average, which the
//! divergence loop then takes out. That start works as an excitation of
//! its own, when the estimate is least certain: on `fig7-bias` the sine
//! gives 1.8–2.9 % height error where a cosine (no mean velocity, but a
//! step of `A` in the command) gave up to 3.7 % and a cosine ramped in
//! over its first period up to 4.0 % (docs/oscillation.md). Each command is the sine at the
//! middle of the interval it is held for (taken as the last step's
//! length: a constant control rate), so the zero-order hold integrates it
//! to second order instead of lagging it by half a step.
//!
//! Units: `divergence_amplitude_per_s` in 1/s, `frequency_hz` in Hz,
//! accelerations in m/s² (> 0 up).

use core::f64::consts::TAU;

/// The excitation's parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct DitherConfig {
    /// Divergence swing it aims at, `δD*` (1/s, > 0): the acceleration
    /// amplitude is `2π f·δD*·Ẑ`.
    pub divergence_amplitude_per_s: f64,
    /// Frequency f of the sinusoid (Hz, > 0, below half the control
    /// rate).
    pub frequency_hz: f64,
}

impl DitherConfig {
    /// Whether both parameters are finite and positive.
    pub fn is_valid(&self) -> bool {
        self.divergence_amplitude_per_s.is_finite()
            && self.divergence_amplitude_per_s > 0.0
            && self.frequency_hz.is_finite()
            && self.frequency_hz > 0.0
    }

    /// The acceleration added to the command held for `dt_s` seconds from
    /// `in_phase_s` seconds into the dithered phase (m/s²), at the
    /// estimated height `height_m` (m): the sine at the middle of the
    /// interval.
    pub fn accel_mps2(&self, in_phase_s: f64, dt_s: f64, height_m: f64) -> f64 {
        let omega_rad_per_s = TAU * self.frequency_hz;
        let amplitude_mps2 = omega_rad_per_s * self.divergence_amplitude_per_s * height_m.max(0.0);
        amplitude_mps2 * libm::sin(omega_rad_per_s * (in_phase_s + 0.5 * dt_s))
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    const DITHER: DitherConfig = DitherConfig {
        divergence_amplitude_per_s: 0.02,
        frequency_hz: 0.7,
    };

    fn amplitude_mps2(height_m: f64) -> f64 {
        TAU * DITHER.frequency_hz * DITHER.divergence_amplitude_per_s * height_m
    }

    #[test]
    fn the_amplitude_scales_with_the_height_and_the_frequency() {
        let period_s = 1.0 / DITHER.frequency_hz;
        for height_m in [0.5, 2.0, 8.0] {
            let a = amplitude_mps2(height_m);
            // A quarter period in: the peak; three quarters: the trough.
            let peak = DITHER.accel_mps2(0.25 * period_s, 0.0, height_m);
            assert!((peak - a).abs() < 1e-12, "{peak}");
            let trough = DITHER.accel_mps2(2.75 * period_s, 0.0, height_m);
            assert!((trough + a).abs() < 1e-12, "{trough}");
        }
        assert_eq!(DITHER.accel_mps2(0.0, 0.0, 2.0), 0.0);
        assert_eq!(DITHER.accel_mps2(0.25 * period_s, 0.0, -1.0), 0.0);
    }

    #[test]
    fn the_held_dither_follows_the_continuous_velocity() {
        // 0.7 Hz held at 30 Hz (not a whole number of samples a period):
        // the held commands integrate to the continuous velocity
        // (A/ω)(1 − cos ωt) to 4.1e-4·A; holding the value at each
        // interval's start instead would be 0.017·A off.
        let dt_s = 1.0 / 30.0;
        let omega = TAU * DITHER.frequency_hz;
        let height_m = 1.0 / (omega * DITHER.divergence_amplitude_per_s); // A = 1
        let mut velocity_mps = 0.0;
        for k in 0..90 {
            let t_s = k as f64 * dt_s;
            velocity_mps += DITHER.accel_mps2(t_s, dt_s, height_m) * dt_s;
            let continuous = (1.0 - libm::cos(omega * (t_s + dt_s))) / omega;
            let error = (velocity_mps - continuous).abs();
            assert!(error < 5e-4, "step {k}: {error}");
        }
    }

    #[test]
    fn invalid_parameters_are_refused() {
        assert!(DITHER.is_valid());
        for (amplitude, frequency) in [
            (0.0, 1.0),
            (0.02, 0.0),
            (f64::NAN, 1.0),
            (0.02, f64::INFINITY),
        ] {
            let config = DitherConfig {
                divergence_amplitude_per_s: amplitude,
                frequency_hz: frequency,
            };
            assert!(!config.is_valid());
        }
    }

    #[test]
    fn a_lander_dithers_its_constant_divergence_phase_not_its_touchdown() {
        use crate::control::{ControlError, PiGains};
        use crate::estimation::{Covariance2, StateAndCovariance};
        use crate::landing::{Lander, LandingConfig, LandingStrategy, Phase, TouchdownConfig};

        let config = |dither| LandingConfig {
            strategy: LandingStrategy::ConstantDivergence {
                setpoint_per_s: -0.2,
                gains: PiGains { kp: 1.0, ki: 0.0 },
            },
            touchdown: Some(TouchdownConfig::default()),
            accel_limit_mps2: 3.0,
            dither,
        };
        let at = |height_m| StateAndCovariance {
            height_m,
            velocity_mps: -0.2 * height_m,
            covariance: Covariance2::diagonal(0.1, 0.01),
        };
        let (mut plain, mut dithered) =
            (Lander::new(config(None)), Lander::new(config(Some(DITHER))));
        let dt_s = 1.0 / 30.0;
        for k in 0..60 {
            let t_s = k as f64 * dt_s;
            let p = plain.update(t_s, dt_s, Some(-0.2), &at(2.0)).unwrap();
            let d = dithered.update(t_s, dt_s, Some(-0.2), &at(2.0)).unwrap();
            assert_eq!(d.phase, Phase::ConstantDivergence);
            let expected = DITHER.accel_mps2(t_s, dt_s, 2.0);
            assert!(
                (d.accel_mps2 - p.accel_mps2 - expected).abs() < 1e-12,
                "step {k}"
            );
        }
        // Below the touchdown height: no dither.
        let t_s = 2.0;
        let p = plain.update(t_s, dt_s, Some(-0.2), &at(0.1)).unwrap();
        let d = dithered.update(t_s, dt_s, Some(-0.2), &at(0.1)).unwrap();
        assert_eq!(d.phase, Phase::Touchdown);
        assert_eq!(d.accel_mps2, p.accel_mps2);

        let bad = DitherConfig {
            frequency_hz: 0.0,
            ..DITHER
        };
        let mut refused = Lander::new(config(Some(bad)));
        assert!(matches!(
            refused.update(0.0, dt_s, Some(-0.2), &at(2.0)),
            Err(ControlError::InvalidSetting {
                setting: "dither.frequency_hz",
                ..
            })
        ));
    }
}
