//! The built-in scenarios: the repository's `scenarios/*.toml`, compiled in
//! (the paper's figures, and `fig7-real`/`fig8-real`: the same flights on a
//! vehicle that tilts, wobbles and drifts, with an IMU in the loop; the
//! oscillation-based strategies and `fig7-bias`, fig7 on a vehicle whose
//! efference copy lies).

/// Names accepted by [`builtin`].
pub const BUILTIN_NAMES: &[&str] = &[
    "fig3",
    "fig5",
    "fig6",
    "fig7",
    "fig8",
    "fig9",
    "fig7-real",
    "fig8-real",
    "fig7-bias",
    "oscillation-hover",
    "fixed-gain",
    "adaptive-gain",
    "exponential-gain",
    "scheduled-gain",
];

/// The TOML text of a built-in scenario, by name.
pub fn builtin(name: &str) -> Option<&'static str> {
    match name {
        "fig3" => Some(include_str!("../../../../scenarios/fig3.toml")),
        "fig5" => Some(include_str!("../../../../scenarios/fig5.toml")),
        "fig6" => Some(include_str!("../../../../scenarios/fig6.toml")),
        "fig7" => Some(include_str!("../../../../scenarios/fig7.toml")),
        "fig8" => Some(include_str!("../../../../scenarios/fig8.toml")),
        "fig9" => Some(include_str!("../../../../scenarios/fig9.toml")),
        "fig7-real" => Some(include_str!("../../../../scenarios/fig7-real.toml")),
        "fig8-real" => Some(include_str!("../../../../scenarios/fig8-real.toml")),
        "fig7-bias" => Some(include_str!("../../../../scenarios/fig7-bias.toml")),
        "oscillation-hover" => Some(include_str!("../../../../scenarios/oscillation-hover.toml")),
        "fixed-gain" => Some(include_str!("../../../../scenarios/fixed-gain.toml")),
        "adaptive-gain" => Some(include_str!("../../../../scenarios/adaptive-gain.toml")),
        "exponential-gain" => Some(include_str!("../../../../scenarios/exponential-gain.toml")),
        "scheduled-gain" => Some(include_str!("../../../../scenarios/scheduled-gain.toml")),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn every_builtin_parses_and_validates() {
        for name in BUILTIN_NAMES {
            let text = builtin(name);
            assert!(text.is_some(), "{name}");
            let scenario = Scenario::from_toml(text.unwrap_or_default());
            assert!(scenario.is_ok(), "{name}: {scenario:?}");
        }
    }
}
