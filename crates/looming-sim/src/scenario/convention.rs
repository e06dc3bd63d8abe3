//! The divergence convention a scenario's parameters are written in.
//!
//! looming's divergence is `D = Vz/Z` (1/s, < 0 approaching). Part of the
//! literature and its code (gym-quad, the spiking-network landings of
//! Hagenaars et al.) uses `D' = 2·Vz/Z`, and their set-points, gains and
//! noise levels mean something else there: a set-point of −0.6 in that
//! convention is −0.3 here. A scenario that imports such parameters says
//! so with `divergence_convention = "two-vz-over-z"`; the simulator then
//! converts every divergence-valued setting to `D = Vz/Z` before flying
//! (nothing is converted silently, and nothing else changes: the camera
//! and the estimator always work in `D = Vz/Z`):
//!
//! | setting | unit | converted as |
//! | --- | --- | --- |
//! | `strategy.setpoint_per_s`, `runs.setpoint_per_s` | 1/s | D* = D'*/2 |
//! | `strategy.kp`, `strategy.ki` (on divergence) | m/s, m | k = 2·k' (μ = k'·ΔD' = 2k'·ΔD) |
//! | `sensor.noise_std_per_s` | 1/s | σ = σ'/2 |
//! | `estimator.divergence_noise_var` | 1/s² | R = R'/4 |
//! | `dither.divergence_amplitude_per_s` | 1/s | δD* = δD*'/2 |
//!
//! Dimensionless settings (`sensor.noise_proportional`) and those on
//! heights and velocities are the same in both conventions.

use serde::{Deserialize, Serialize};

use super::{Scenario, SensorConfig, Strategy};

/// How the scenario's divergence-valued parameters are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DivergenceConvention {
    /// `D = Vz/Z`, looming's own (and the paper's).
    #[default]
    VzOverZ,
    /// `D = 2·Vz/Z` (gym-quad): converted on flying.
    TwoVzOverZ,
}

impl DivergenceConvention {
    /// Divergence in this convention per divergence `Vz/Z`.
    pub fn scale(self) -> f64 {
        match self {
            Self::VzOverZ => 1.0,
            Self::TwoVzOverZ => 2.0,
        }
    }
}

impl Scenario {
    /// The scenario with every divergence-valued setting in looming's
    /// `D = Vz/Z` (itself when it already is).
    pub fn in_project_convention(&self) -> Scenario {
        let mut scenario = self.clone();
        let scale = self.divergence_convention.scale();
        if scale == 1.0 {
            return scenario;
        }
        scenario.divergence_convention = DivergenceConvention::VzOverZ;
        match &mut scenario.strategy {
            Strategy::ConstantDivergence {
                setpoint_per_s,
                kp,
                ki,
                ..
            }
            | Strategy::DivergenceStart {
                setpoint_per_s,
                kp,
                ki,
                ..
            } => {
                *setpoint_per_s /= scale;
                *kp *= scale;
                *ki *= scale;
            }
            // The gain strategies' set-point and gains convert the same way;
            // their detector, calibration and covariance set-point are
            // looming's own settings, always in D = Vz/Z.
            Strategy::FixedGain {
                setpoint_per_s,
                gain,
                ki,
                ..
            } => {
                *setpoint_per_s /= scale;
                *gain *= scale;
                *ki *= scale;
            }
            Strategy::AdaptiveGain {
                setpoint_per_s,
                initial_gain,
                ki,
                min_gain,
                max_gain,
                ..
            } => {
                *setpoint_per_s /= scale;
                *initial_gain *= scale;
                *ki *= scale;
                *min_gain *= scale;
                *max_gain *= scale;
            }
            Strategy::ExponentialGain {
                setpoint_per_s,
                initial_gain,
                ki,
                ..
            } => {
                *setpoint_per_s /= scale;
                *initial_gain *= scale;
                *ki *= scale;
            }
            Strategy::ScheduledGain {
                setpoint_per_s,
                gain_per_m,
                ki,
                min_gain,
                max_gain,
                ..
            } => {
                *setpoint_per_s /= scale;
                *gain_per_m *= scale;
                *ki *= scale;
                *min_gain *= scale;
                *max_gain *= scale;
            }
            Strategy::OpenLoop { .. } | Strategy::ExcitationStart { .. } => {}
        }
        for run in &mut scenario.runs {
            if let Some(setpoint_per_s) = &mut run.setpoint_per_s {
                *setpoint_per_s /= scale;
            }
        }
        if let SensorConfig::Ideal {
            noise_std_per_s, ..
        } = &mut scenario.sensor
        {
            *noise_std_per_s /= scale;
        }
        scenario.estimator.divergence_noise_var /= scale * scale;
        if let Some(dither) = &mut scenario.dither {
            dither.divergence_amplitude_per_s /= scale;
        }
        scenario
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use crate::run::simulate;
    use crate::scenario::{Scenario, builtin};

    /// fig7's landings written in the 2·Vz/Z convention fly exactly as the
    /// original once converted (set-point, gains, noise, R).
    #[test]
    fn two_vz_over_z_parameters_fly_as_their_vz_over_z_equivalents() {
        let mut original = Scenario::from_toml(builtin("fig3").unwrap()).unwrap();
        original.runs.clear();
        original.strategy = crate::scenario::Strategy::ConstantDivergence {
            setpoint_per_s: -0.3,
            kp: 1.0,
            ki: 0.25,
            accel_limit_mps2: 3.0,
        };
        original.duration_s = 20.0;
        let mut imported = original.clone();
        imported.divergence_convention = super::DivergenceConvention::TwoVzOverZ;
        imported.strategy = crate::scenario::Strategy::ConstantDivergence {
            setpoint_per_s: -0.6,
            kp: 0.5,
            ki: 0.125,
            accel_limit_mps2: 3.0,
        };
        if let crate::scenario::SensorConfig::Ideal {
            noise_std_per_s, ..
        } = &mut imported.sensor
        {
            *noise_std_per_s *= 2.0;
        }
        imported.estimator.divergence_noise_var *= 4.0;
        let a = simulate(&original, &|_| {}).unwrap();
        let b = simulate(&imported, &|_| {}).unwrap();
        assert_eq!(a[0].samples.len(), b[0].samples.len());
        for (x, y) in a[0].samples.iter().zip(&b[0].samples) {
            assert!((x.height_m - y.height_m).abs() < 1e-12);
            assert!((x.height_est_m - y.height_est_m).abs() < 1e-9);
        }
        // Left unconverted, the same numbers would fly twice as fast.
        let mut unconverted = imported.clone();
        unconverted.divergence_convention = super::DivergenceConvention::VzOverZ;
        let c = simulate(&unconverted, &|_| {}).unwrap();
        let (a_end, c_end) = (a[0].samples.last().unwrap(), c[0].samples.last().unwrap());
        assert!((a_end.height_m - c_end.height_m).abs() > 1e-3);
    }
}
