//! The paper's computer simulations (Section 4): Fig. 3 and Fig. 5.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::metrics::{RunSummary, height_rel_rmse};
use looming_sim::run::simulate;
use looming_sim::scenario::{Scenario, builtin};

fn run(name: &str) -> (Scenario, looming_sim::trace::RunTrace) {
    let scenario = Scenario::from_toml(builtin(name).unwrap()).unwrap();
    let mut runs = simulate(&scenario, &|_| {}).unwrap();
    assert_eq!(runs.len(), 1);
    (scenario, runs.remove(0))
}

#[test]
fn fig5_ekf_converges_from_50_percent_off_with_zero_mean_innovation() {
    let (scenario, run) = run("fig5");
    // 3000 samples at 0.05 s, as in the paper.
    assert_eq!(run.samples.len(), 3000);
    assert!((run.samples[1].t_s - 0.05).abs() < 1e-12);
    // Started 50 % off.
    let start = run.samples[0];
    assert!((scenario.estimator.height_m / start.height_m - 1.5).abs() < 1e-12);
    // Stays airborne.
    assert!(run.touchdown.is_none());
    assert!(run.samples.iter().all(|s| s.height_m > 1.0));

    let rel_rmse = height_rel_rmse(&run, 5.0, 0.0).unwrap();
    assert!(rel_rmse < 0.01, "height relative RMS after 5 s: {rel_rmse}");

    // Innovation mean indistinguishable from zero: within three standard
    // errors (after the initial transient).
    let innovations: Vec<f64> = run
        .samples
        .iter()
        .filter(|s| s.t_s >= 5.0)
        .filter_map(|s| s.innovation_per_s)
        .collect();
    let n = innovations.len() as f64;
    let mean = innovations.iter().sum::<f64>() / n;
    let std = (innovations.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    assert!(
        mean.abs() < 3.0 * std / n.sqrt(),
        "innovation mean {mean}, std {std}"
    );
    // And its spread is the sensor noise (std 0.001 1/s), not a bias.
    assert!(std < 0.0015, "innovation std {std}");
    let summary = RunSummary::of(&run);
    eprintln!("fig5: {summary:?}, rel rmse after 5 s {rel_rmse}");
}

#[test]
fn fig3_accelerates_then_brakes_and_decays_exponentially() {
    let (scenario, run) = run("fig3");
    let samples = &run.samples;
    // Fastest descent (most negative velocity) some time after the start,
    // then braking: velocity decays towards 0.
    let (peak_index, peak) = samples
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.velocity_mps.total_cmp(&b.1.velocity_mps))
        .unwrap();
    eprintln!(
        "fig3 peak descent {:.3} m/s at {:.2} s",
        peak.velocity_mps, peak.t_s
    );
    assert!(peak.t_s > 1.0 && peak.t_s < 5.0, "peak at {}", peak.t_s);
    assert!(
        samples[..peak_index]
            .iter()
            .all(|s| s.accel_cmd_mps2 < 0.0 || s.t_s == 0.0)
    );
    let last = samples.last().unwrap();
    assert!(last.height_m < 0.05 * scenario.vehicle.height_m);
    assert!(last.velocity_mps.abs() < 0.05 * peak.velocity_mps.abs());
    // After the transient the divergence holds near the set-point: Z decays
    // as e^(D* t). The P controller leaves a steady-state error
    // μ/kp = D*²·Z/kp, which vanishes as Z → 0.
    for s in samples.iter().filter(|s| s.t_s > 8.0) {
        let error = s.divergence_per_s - (-0.3);
        assert!(
            error.abs() < 0.05,
            "divergence {} at {}",
            s.divergence_per_s,
            s.t_s
        );
    }
}
