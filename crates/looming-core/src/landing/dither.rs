//! Persistent excitation: a small sinusoid added to the landing's command
//! so that the height stays observable all the way down.
//!
//! In a constant-divergence descent the divergence is constant, and the
//! efference copy `μ` is all the estimator has to split `D = Vz/Z` into
//! height and velocity. When the copy lies — a hover-trim error `b`, a
//! drag `−c·Vz` — the split is wrong for good: with `D` constant,
//! `Z = Z₀e^(Dt)`, the command is `μ = D(D + c)·Z − b`, and a filter that
//! models `Z̈ = μ + b̂` reads the height `(1 + c/D)` times too high or low
//! whatever `b̂` it finds. No estimator can undo that from a constant `D`.
//!
//! A sinusoid `μ_d = A·sin(2π f t)` added to the command moves the
//! divergence by `δD ≈ A/(2π f·Z)` at a frequency far above the
//! divergence loop's bandwidth (K/Z, under 1 rad/s for the paper's gains)
//! and the drag's (`c`, 0.1 1/s): the ratio of the known `μ_d` to the
//! measured `δD` gives `Z`, and neither a constant bias nor a drag moves
//! it. The amplitude follows the estimated height, `A = 2π f·δD*·Ẑ`, so
//! the divergence swings by about `δD*` at every height (and the velocity
//! by `δD*·Ẑ`, which vanishes at touchdown). The sinusoid is sampled at
//! the middle of each control interval, so its zero-order hold carries no
//! mean offset into the velocity.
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

    /// The acceleration added to the command held from `t_s` for `dt_s`
    /// seconds (m/s²), at the estimated height `height_m`: the sinusoid
    /// at the middle of the interval, its phase counted from `start_s`.
    pub fn accel_mps2(&self, start_s: f64, t_s: f64, dt_s: f64, height_m: f64) -> f64 {
        let omega_rad_per_s = TAU * self.frequency_hz;
        let amplitude_mps2 = omega_rad_per_s * self.divergence_amplitude_per_s * height_m.max(0.0);
        let phase_rad = omega_rad_per_s * (t_s + 0.5 * dt_s - start_s);
        amplitude_mps2 * libm::sin(phase_rad)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DITHER: DitherConfig = DitherConfig {
        divergence_amplitude_per_s: 0.02,
        frequency_hz: 1.5,
    };

    #[test]
    fn the_amplitude_scales_with_the_height_and_the_frequency() {
        // A quarter period in: the peak, 2π·1.5·0.02·Z.
        let quarter_s = 0.25 / DITHER.frequency_hz;
        for height_m in [0.5, 2.0, 8.0] {
            let peak = DITHER.accel_mps2(0.0, quarter_s, 0.0, height_m);
            assert!((peak - TAU * 1.5 * 0.02 * height_m).abs() < 1e-12);
        }
        assert_eq!(DITHER.accel_mps2(0.0, quarter_s, 0.0, -1.0), 0.0);
    }

    #[test]
    fn a_held_dither_integrates_to_no_velocity_over_a_period() {
        // 30 Hz hold, 1.5 Hz: 20 samples a period; the velocity a unit
        // height's dither adds over whole periods is zero to rounding.
        let dt_s = 1.0 / 30.0;
        let velocity_mps: f64 = (0..60)
            .map(|k| DITHER.accel_mps2(0.0, k as f64 * dt_s, dt_s, 1.0) * dt_s)
            .sum();
        assert!(velocity_mps.abs() < 1e-12, "{velocity_mps}");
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
}
