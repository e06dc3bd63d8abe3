//! fig7's six landings on a vehicle whose efference copy lies (a hover-trim
//! error and a drag): with the persistent excitation and the bias filter,
//! every height error ≤ 5 % rel-RMS and every touchdown ≤ 0.3 m/s, for
//! `fig7-bias`'s bias and drag and for others of the same size; without
//! the excitation the same filter is fooled.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::metrics::RunSummary;
use looming_sim::run::simulate;
use looming_sim::scenario::{Scenario, builtin};

/// Height error (rel-RMS) and touchdown speed (m/s) of each landing.
fn landings(scenario: &Scenario) -> Vec<(String, f64, f64)> {
    simulate(scenario, &|_| {})
        .unwrap()
        .iter()
        .map(|run| {
            let summary = RunSummary::of(run);
            (
                run.name.clone(),
                summary.height_rel_rmse.unwrap(),
                summary.touchdown_speed_mps.unwrap(),
            )
        })
        .collect()
}

fn fig7_bias() -> Scenario {
    Scenario::from_toml(builtin("fig7-bias").unwrap()).unwrap()
}

fn assert_all_within(label: &str, landings: &[(String, f64, f64)]) {
    assert_eq!(landings.len(), 6, "{label}");
    for (name, error, speed) in landings {
        eprintln!("{label} {name}: height error {error:.4}, touchdown {speed:.3} m/s");
        assert!(*error <= 0.05, "{label} {name}: height error {error}");
        assert!(*speed <= 0.3, "{label} {name}: touchdown at {speed} m/s");
    }
}

#[test]
fn fig7_bias_lands_all_six_within_5_percent() {
    let scenario = fig7_bias();
    assert_eq!(scenario.vehicle.trim_bias_mps2, -0.05);
    assert_eq!(scenario.vehicle.drag_per_s, 0.1);
    // Measured 0.7–3.0 % (docs/oscillation.md).
    assert_all_within("fig7-bias", &landings(&scenario));
}

#[test]
fn other_biases_and_drags_of_the_same_size_also_pass() {
    // Measured 0.7–3.7 % over these four (docs/oscillation.md).
    let variants = [(0.05, 0.05), (0.05, 0.15), (-0.05, 0.05), (-0.05, 0.15)];
    std::thread::scope(|scope| {
        let handles: Vec<_> = variants
            .iter()
            .map(|&(trim_bias_mps2, drag_per_s)| {
                scope.spawn(move || {
                    let mut scenario = fig7_bias();
                    scenario.vehicle.trim_bias_mps2 = trim_bias_mps2;
                    scenario.vehicle.drag_per_s = drag_per_s;
                    let label = format!("trim {trim_bias_mps2}, drag {drag_per_s}");
                    (label, landings(&scenario))
                })
            })
            .collect();
        for handle in handles {
            let (label, landings) = handle.join().unwrap();
            assert_all_within(&label, &landings);
        }
    });
}

#[test]
fn without_the_excitation_the_bias_filter_is_fooled() {
    // The same filter on the same vehicle, no dither: 4.8–10.7 % (6.7,
    // 5.8, 4.8, 10.7, 10.1, 9.6), four of the six above 6 %, twice the
    // worst dithered landing (3.0 %). (Before the tracker's interpolation
    // correction the vision's own bias added to it: 1.1–17.2 %.)
    let mut scenario = fig7_bias();
    scenario.dither = None;
    let fooled = landings(&scenario)
        .into_iter()
        .filter(|(_, error, _)| *error > 0.06)
        .count();
    assert!(fooled >= 4, "only {fooled} landings above 6 %");
}
