//! Height from the oscillation onset, with the camera in the loop: a hover
//! whose gain grows until the loop oscillates (`oscillation-hover`), the
//! onset gain turned into a height by a calibration fitted on hover tests
//! at other heights and seeds.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_core::oscillation::{CalibrationPoint, OnsetCalibration};
use looming_sim::metrics::RunSummary;
use looming_sim::run::simulate;
use looming_sim::scenario::{RunOverride, Scenario, builtin};

fn hover() -> Scenario {
    Scenario::from_toml(builtin("oscillation-hover").unwrap()).unwrap()
}

/// (onset gain, true height then, estimate after the observation) per run.
fn onsets(scenario: &Scenario) -> Vec<(String, f64, f64, f64)> {
    simulate(scenario, &|_| {})
        .unwrap()
        .iter()
        .map(|run| {
            let onset = RunSummary::of(run).first_height_observation.unwrap();
            (
                run.name.clone(),
                onset.gain.unwrap(),
                onset.height_true_m,
                onset.height_est_m,
            )
        })
        .collect()
}

#[test]
fn the_onset_gives_the_height_within_10_percent_from_1_to_8_m() {
    // Calibration: hover tests at 1.5, 2.5, 3, 5 and 6 m with their own
    // seeds.
    let mut calibration_runs = hover();
    calibration_runs.runs = [(1.5, 301), (2.5, 302), (3.0, 303), (5.0, 304), (6.0, 305)]
        .into_iter()
        .map(|(height_m, seed)| RunOverride {
            name: format!("cal{height_m}"),
            vehicle_height_m: Some(height_m),
            setpoint_per_s: None,
            seed: Some(seed),
        })
        .collect();
    let points: Vec<CalibrationPoint> = onsets(&calibration_runs)
        .into_iter()
        .map(|(_, gain, height_m, _)| CalibrationPoint { gain, height_m })
        .collect();
    // The loop model's form, `Z = slope · K`: the onset reads high by a
    // factor, not by a height. A line with a free offset through five
    // noisy tests (spread 2.6 %) extrapolates to 1 m 15 % low: its offset,
    // −0.13 m, is noise, and weighs most at the lowest height.
    let calibration = OnsetCalibration::fit_through_origin(&points).unwrap();
    let with_offset = OnsetCalibration::fit(&points).unwrap();
    // The detector fires after the critical gain: the fitted slope is
    // below the loop model's 1/g_c, by less than the detection lag allows.
    let model_slope_s = 1.0 / hover().loop_model().unwrap().critical_gain_per_m().unwrap();
    eprintln!(
        "calibration {calibration:?} (with an offset: {with_offset:?}), loop model slope {model_slope_s}"
    );
    assert!(
        calibration.slope_s < model_slope_s && calibration.slope_s > 0.6 * model_slope_s,
        "{calibration:?} vs {model_slope_s}"
    );
    // The held-out hovers at 1, 2, 4 and 8 m.
    for (name, gain, height_m, _) in onsets(&hover()) {
        let from_onset_m = calibration.height_m(gain);
        let error = (from_onset_m - height_m) / height_m;
        let line_m = with_offset.height_m(gain);
        eprintln!(
            "{name}: onset gain {gain:.2}, true {height_m:.3} m, from onset {from_onset_m:.3} m ({:+.1} %; with an offset {line_m:.3} m, {:+.1} %)",
            100.0 * error,
            100.0 * (line_m - height_m) / height_m
        );
        assert!(error.abs() < 0.10, "{name}: {error}");
    }
}
