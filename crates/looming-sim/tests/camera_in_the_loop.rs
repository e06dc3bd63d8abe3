//! The flight experiments with the camera in the loop: rendered frames of
//! a textured ground through the real vision pipeline, on three textures.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::metrics::RunSummary;
use looming_sim::run::simulate;
use looming_sim::scenario::{Scenario, SensorConfig, builtin};

/// The built-in scenario with its camera looking at `texture`.
fn on_texture(name: &str, texture: &str) -> Scenario {
    let mut scenario = Scenario::from_toml(builtin(name).unwrap()).unwrap();
    let SensorConfig::Camera(camera) = &mut scenario.sensor else {
        unreachable!("{name} has the camera in the loop")
    };
    camera.texture = texture.to_owned();
    scenario
}

#[test]
fn fig6_and_fig8_land_on_three_textures() {
    for name in ["fig6", "fig8"] {
        for texture in ["fine", "coarse", "checker"] {
            let runs = simulate(&on_texture(name, texture), &|_| {}).unwrap();
            let summary = RunSummary::of(&runs[0]);
            eprintln!("{name} on {texture}: {summary:?}");
            let speed = summary.touchdown_speed_mps.unwrap();
            assert!(speed < 0.5, "{name} on {texture}: touchdown at {speed} m/s");
            let error = summary.height_rel_rmse.unwrap();
            assert!(error < 0.10, "{name} on {texture}: height error {error}");
            // The vision measured at least 90 % of the frames above 0.3 m (the
            // checkerboard, periodic and with few true corners, is the hardest:
            // 93 % on fig6).
            let high: Vec<_> = runs[0]
                .samples
                .iter()
                .filter(|s| s.height_m > 0.3)
                .collect();
            let measured = high
                .iter()
                .filter(|s| s.divergence_measured_per_s.is_some())
                .count();
            assert!(
                measured * 100 >= high.len() * 90,
                "{name} on {texture}: {measured} of {} frames measured",
                high.len()
            );
        }
    }
}
