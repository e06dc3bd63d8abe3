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

#[test]
fn fig7_bias_lands_all_six_gently() {
    let scenario = Scenario::from_toml(builtin("fig7-bias").unwrap()).unwrap();
    assert_eq!(scenario.vehicle.trim_bias_mps2, -0.05);
    assert_eq!(scenario.vehicle.drag_per_s, 0.1);
    let runs = simulate(&scenario, &|_| {}).unwrap();
    assert_eq!(runs.len(), 6);
    for run in &runs {
        let summary = RunSummary::of(run);
        eprintln!("fig7-bias {}: {summary:?}", run.name);
        let speed = summary.touchdown_speed_mps.unwrap();
        assert!(speed <= 0.3, "{}: touchdown at {speed} m/s", run.name);
        // Measured 1.0–17.2 % (docs/oscillation.md); the paper's EKF
        // reaches 22 %.
        let error = summary.height_rel_rmse.unwrap();
        assert!(error < 0.2, "{}: height error {error}", run.name);
    }
}
