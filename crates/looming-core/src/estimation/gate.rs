//! Innovation gating: a measurement that the filter's own prediction makes
//! implausible is not used.
//!
//! Each measurement's normalised innovation squared
//! `NIS = ν² / S` (ν = D − D̂ the innovation, 1/s; S = H P Hᵀ + r its
//! predicted variance, 1/s²) is χ²-distributed with one degree of freedom
//! when the filter is right. A sample with `NIS >` [`GateConfig::nis_threshold`]
//! (9 by default: a 3-σ innovation, 0.27 % of good samples) is rejected: the
//! filter only predicts through it. A run of rejections says the filter,
//! not the measurement, is wrong (a bad initial guess, a jump in the scene):
//! after [`GateConfig::max_consecutive_rejections`] in a row the next sample
//! is used whatever its NIS, so that the filter can recover.
//!
//! Outliers are what vision produces when a moving object or a repetitive
//! texture carries the tracks: measured on a divergence log with 5 % of its
//! samples replaced by ±1 1/s (crates/looming/tests/estimate.rs), the
//! gated filter's heights stay within 1 % of the clean log's.

/// Settings of the gate.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize),
    serde(deny_unknown_fields)
)]
pub struct GateConfig {
    /// Largest accepted `ν²/S` (> 0; 9 = 3 σ).
    #[cfg_attr(feature = "serde", serde(default = "default_threshold"))]
    pub nis_threshold: f64,
    /// After this many rejections in a row the next sample is used anyway
    /// (≥ 1).
    #[cfg_attr(feature = "serde", serde(default = "default_run"))]
    pub max_consecutive_rejections: u32,
}

#[cfg(feature = "serde")]
fn default_threshold() -> f64 {
    GateConfig::default().nis_threshold
}

#[cfg(feature = "serde")]
fn default_run() -> u32 {
    GateConfig::default().max_consecutive_rejections
}

impl Default for GateConfig {
    /// A 3-σ gate that gives way after 5 rejections in a row.
    fn default() -> Self {
        Self {
            nis_threshold: 9.0,
            max_consecutive_rejections: 5,
        }
    }
}

/// The gate's state: its settings and what it rejected.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InnovationGate {
    config: GateConfig,
    consecutive_rejections: u32,
    rejected: u64,
    last_rejected: bool,
}

impl InnovationGate {
    /// A gate with `config`, or `None` when a setting is out of range
    /// (the caller names it).
    pub(super) fn new(config: GateConfig) -> Result<Self, (&'static str, f64)> {
        if !(config.nis_threshold.is_finite() && config.nis_threshold > 0.0) {
            return Err(("gate nis_threshold", config.nis_threshold));
        }
        if config.max_consecutive_rejections == 0 {
            return Err(("gate max_consecutive_rejections", 0.0));
        }
        Ok(Self {
            config,
            consecutive_rejections: 0,
            rejected: 0,
            last_rejected: false,
        })
    }

    /// Whether to use a measurement whose innovation is `innovation_per_s`
    /// with predicted variance `innovation_var`; counts the rejection.
    pub(super) fn admits(&mut self, innovation_per_s: f64, innovation_var: f64) -> bool {
        let nis = innovation_per_s * innovation_per_s / innovation_var;
        let reject = nis > self.config.nis_threshold
            && self.consecutive_rejections < self.config.max_consecutive_rejections;
        if reject {
            self.consecutive_rejections += 1;
            self.rejected += 1;
        } else {
            self.consecutive_rejections = 0;
        }
        self.last_rejected = reject;
        !reject
    }

    /// Samples rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Whether the last measured sample was rejected.
    pub fn last_rejected(&self) -> bool {
        self.last_rejected
    }

    /// The settings.
    pub fn config(&self) -> &GateConfig {
        &self.config
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn rejects_beyond_the_threshold_and_gives_way_after_a_run() {
        let mut gate = InnovationGate::new(GateConfig {
            nis_threshold: 9.0,
            max_consecutive_rejections: 2,
        })
        .unwrap();
        assert_eq!(gate.config().max_consecutive_rejections, 2);
        // A 3-σ innovation exactly (NIS = 9) is still admitted.
        assert!(gate.admits(3.0, 1.0));
        assert!(gate.admits(2.9, 1.0));
        assert!(!gate.admits(3.1, 1.0));
        assert!(gate.last_rejected());
        assert!(!gate.admits(-4.0, 1.0));
        // Third outlier in a row: used, the run is over.
        assert!(gate.admits(5.0, 1.0));
        assert!(!gate.last_rejected());
        assert!(!gate.admits(0.31, 0.01));
        assert_eq!(gate.rejected(), 3);
    }

    #[test]
    fn refuses_bad_settings() {
        for (threshold, run) in [(0.0, 1), (f64::NAN, 1), (-1.0, 1), (9.0, 0)] {
            let config = GateConfig {
                nis_threshold: threshold,
                max_consecutive_rejections: run,
            };
            assert!(InnovationGate::new(config).is_err());
        }
    }

    /// An empty `[gate]` table is the default gate.
    #[cfg(feature = "serde")]
    #[test]
    fn omitted_settings_are_the_default_gate() {
        use serde::Deserialize;
        use serde::de::value::{Error, MapDeserializer};
        let empty: [(&str, f64); 0] = [];
        let config =
            GateConfig::deserialize(MapDeserializer::<_, Error>::new(empty.into_iter())).unwrap();
        assert_eq!(config, GateConfig::default());
    }
}
