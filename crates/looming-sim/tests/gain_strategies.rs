//! The gain strategies (fixed, adaptive, exponential, scheduled) land from
//! 2, 4 and 8 m with the camera in the loop, gently.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::metrics::RunSummary;
use looming_sim::run::simulate;
use looming_sim::scenario::{Scenario, builtin};

#[test]
fn every_gain_strategy_lands_from_2_4_and_8_m_below_0_3_m_per_s() {
    for name in [
        "fixed-gain",
        "adaptive-gain",
        "exponential-gain",
        "scheduled-gain",
    ] {
        let scenario = Scenario::from_toml(builtin(name).unwrap()).unwrap();
        let runs = simulate(&scenario, &|_| {}).unwrap();
        assert_eq!(runs.len(), 3, "{name}");
        for run in &runs {
            let summary = RunSummary::of(run);
            eprintln!("{name} {}: {summary:?}", run.name);
            let speed = summary.touchdown_speed_mps.unwrap();
            assert!(
                speed <= 0.3,
                "{name} {}: touchdown at {speed} m/s",
                run.name
            );
        }
    }
}
