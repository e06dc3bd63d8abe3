//! The paper's flight experiments (Section 5, Figs. 6–9) in the closed
//! loop with an ideal divergence sensor (D = Vz/Z + noise, std 0.01 1/s):
//! fast checks of the landing logic and the estimator. The same scenarios
//! with the camera in the loop are checked in `camera_in_the_loop.rs`.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::metrics::RunSummary;
use looming_sim::run::simulate;
use looming_sim::scenario::{Scenario, SensorConfig, builtin};
use looming_sim::trace::RunTrace;

/// The built-in scenario with an ideal sensor of std 0.01 1/s.
fn ideal(name: &str) -> Scenario {
    let mut scenario = Scenario::from_toml(builtin(name).unwrap()).unwrap();
    scenario.sensor = SensorConfig::Ideal {
        noise_std_per_s: 0.01,
        noise_proportional: 0.0,
        seed: 11,
        delay_samples: 0,
    };
    scenario
}

fn run(scenario: &Scenario) -> Vec<RunTrace> {
    simulate(scenario, &|_| {}).unwrap()
}

#[test]
fn fig7_six_landings_touch_down_softly_with_accurate_height() {
    let runs = run(&ideal("fig7"));
    assert_eq!(runs.len(), 6);
    for run in &runs {
        let summary = RunSummary::of(run);
        eprintln!("{summary:?}");
        let speed = summary.touchdown_speed_mps.unwrap();
        assert!(speed < 0.3, "{}: touchdown at {speed} m/s", run.name);
        let error = summary.height_rel_rmse.unwrap();
        assert!(error < 0.05, "{}: height error {error}", run.name);
    }
    // A larger set-point lands faster (the paper's Fig. 7).
    let time = |name: &str| {
        let run = runs.iter().find(|r| r.name == name).unwrap();
        run.touchdown.unwrap().time_s
    };
    assert!(time("D-0.3_Z2") < time("D-0.2_Z2"));
    assert!(time("D-0.2_Z2") < time("D-0.1_Z2"));
}

#[test]
fn fig8_tracks_the_ramp_and_lands() {
    let runs = run(&ideal("fig8"));
    let run = &runs[0];
    let summary = RunSummary::of(run);
    eprintln!("{summary:?}");
    // The true height follows the ramp: RMS of Z − Z* over the tracking
    // phase.
    let errors: Vec<f64> = run
        .samples
        .iter()
        .filter(|s| s.phase == "track-profile")
        .filter_map(|s| s.height_ref_m.map(|r| s.height_m - r))
        .collect();
    assert!(errors.len() > 100);
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    assert!(rms < 0.1, "ramp tracking RMS {rms} m");
    // The phases come in order: excitation (1 s), tracking, touchdown.
    let first = |phase: &str| run.samples.iter().position(|s| s.phase == phase).unwrap();
    assert_eq!(first("excitation"), 0);
    assert!((run.samples[first("track-profile")].t_s - 1.0).abs() < 0.05);
    assert!(first("touchdown") > first("track-profile"));
    assert!(summary.touchdown_speed_mps.unwrap() < 0.3);
    assert!(summary.height_rel_rmse.unwrap() < 0.05);
}

#[test]
fn fig6_and_fig9_land() {
    for name in ["fig6", "fig9"] {
        let runs = run(&ideal(name));
        let summary = RunSummary::of(&runs[0]);
        eprintln!("{summary:?}");
        let speed = summary.touchdown_speed_mps.unwrap();
        assert!(speed < 0.3, "{name}: touchdown at {speed} m/s");
    }
    // fig6: the EKF, started at 3 m for a 2 m vehicle, converges.
    let runs = run(&ideal("fig6"));
    assert!(RunSummary::of(&runs[0]).height_rel_rmse.unwrap() < 0.05);
}

#[test]
fn fig9_switches_to_a_profile_from_the_velocity_estimate() {
    let runs = run(&ideal("fig9"));
    let run = &runs[0];
    let switch = run
        .samples
        .iter()
        .find(|s| s.phase == "track-profile")
        .unwrap();
    assert!((switch.t_s - 2.0).abs() < 0.05, "switch at {}", switch.t_s);
    assert!(
        run.samples
            .iter()
            .all(|s| s.t_s >= 2.0 - 1e-9 || s.phase == "constant-divergence")
    );
}
