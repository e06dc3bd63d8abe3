//! Camera-in-the-loop landings on a vehicle that flies like a real one
//! (issue 10): attitude dynamics, ±5° wobble, 0.3 m/s sideways drift,
//! horizontal gusts, and a biased 200 Hz IMU whose rotation derotates
//! every frame (`fig7-real`, `fig8-real`). Without derotation the same
//! flights are measurably worse.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::metrics::RunSummary;
use looming_sim::run::simulate;
use looming_sim::scenario::{BiasConfig, EstimatorInput, Scenario, SensorConfig, builtin};
use looming_sim::trace::RunTrace;

fn scenario(name: &str, derotate: bool) -> Scenario {
    let mut scenario = Scenario::from_toml(builtin(name).unwrap()).unwrap();
    let SensorConfig::Camera(camera) = &mut scenario.sensor else {
        unreachable!("{name} has the camera in the loop")
    };
    assert!(camera.imu.is_some() && scenario.vehicle.attitude.is_some());
    camera.derotate = derotate;
    scenario
}

/// RMS of the measured minus the true divergence (1/s) over the frames
/// measured above 0.3 m, and the share of those frames measured.
fn divergence_error(run: &RunTrace) -> (f64, f64) {
    let high: Vec<_> = run.samples.iter().filter(|s| s.height_m > 0.3).collect();
    let errors: Vec<f64> = high
        .iter()
        .filter_map(|s| Some(s.divergence_measured_per_s? - s.divergence_per_s))
        .collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    (rms, errors.len() as f64 / high.len() as f64)
}

fn report(label: &str, runs: &[RunTrace]) -> Vec<(RunSummary, f64)> {
    runs.iter()
        .map(|run| {
            let summary = RunSummary::of(run);
            let (rms, measured) = divergence_error(run);
            eprintln!(
                "{label} {}: touchdown {:?} m/s, height error {:?}, divergence RMS {rms:.4} 1/s, {:.0} % measured",
                run.name,
                summary.touchdown_speed_mps,
                summary.height_rel_rmse,
                measured * 100.0
            );
            (summary, rms)
        })
        .collect()
}

/// Each derotated landing meets issue 10's bounds (touchdown ≤ 0.3 m/s,
/// height error ≤ 10 %) with ≥ 95 % of the frames above 0.3 m measured;
/// without derotation each divergence RMS is at least 3× and each height
/// error larger. Measured: see docs/paper-reproduction.md.
fn check(name: &str, derotated: &[RunTrace], raw: &[RunTrace]) {
    let derotated = report(name, derotated);
    let raw = report(&format!("{name} without derotation"), raw);
    assert_eq!(derotated.len(), raw.len());
    for ((with, with_rms), (without, without_rms)) in derotated.iter().zip(&raw) {
        let run = &with.name;
        let speed = with.touchdown_speed_mps.unwrap();
        assert!(speed <= 0.3, "{run}: touchdown at {speed} m/s");
        let error = with.height_rel_rmse.unwrap();
        assert!(error <= 0.10, "{run}: height error {error}");
        assert!(
            *without_rms >= 3.0 * with_rms,
            "{run}: divergence RMS {without_rms} without derotation, {with_rms} with"
        );
        let raw_error = without.height_rel_rmse.unwrap();
        assert!(
            raw_error > error,
            "{run}: height error {raw_error} without, {error} with"
        );
    }
}

#[test]
fn fig8_real_lands_and_derotation_matters() {
    let derotated = simulate(&scenario("fig8-real", true), &|_| {}).unwrap();
    let raw = simulate(&scenario("fig8-real", false), &|_| {}).unwrap();
    for run in &derotated {
        assert!(divergence_error(run).1 >= 0.95, "{}", run.name);
    }
    check("fig8-real", &derotated, &raw);
}

/// All six landings derotated; the comparison without derotation on the
/// three from 2 m (the test's time).
#[test]
fn fig7_real_lands_and_derotation_matters() {
    let derotated = simulate(&scenario("fig7-real", true), &|_| {}).unwrap();
    for run in &derotated {
        assert!(divergence_error(run).1 >= 0.95, "{}", run.name);
        let summary = RunSummary::of(run);
        assert!(summary.touchdown_speed_mps.unwrap() <= 0.3, "{summary:?}");
        assert!(summary.height_rel_rmse.unwrap() <= 0.10, "{summary:?}");
    }
    let mut from_2m = scenario("fig7-real", false);
    from_2m.runs.retain(|run| run.name.ends_with("_Z2"));
    let raw = simulate(&from_2m, &|_| {}).unwrap();
    let derotated_2m: Vec<RunTrace> = derotated
        .into_iter()
        .filter(|run| run.name.ends_with("_Z2"))
        .collect();
    check("fig7-real", &derotated_2m, &raw);
}

/// With `estimator_input = "imu"` the EKF predicts with the IMU's measured
/// acceleration instead of the command: exact but for the accelerometer's
/// bias, which the paper's EKF cannot tell from a wrong height (measured
/// 0.48 % unbiased, 18.1 % with the 0.05 m/s² bias) and the three-state
/// filter estimates (0.94 %).
#[test]
fn fig8_real_on_the_measured_acceleration() {
    let mut measured = scenario("fig8-real", true);
    measured.estimator_input = EstimatorInput::Imu;
    let height_error = |scenario: &Scenario, label: &str| {
        let (summary, _) = report(label, &simulate(scenario, &|_| {}).unwrap()).remove(0);
        (
            summary.height_rel_rmse.unwrap(),
            summary.touchdown_speed_mps.unwrap(),
        )
    };
    let (biased, _) = height_error(&measured, "fig8-real on the IMU");
    let mut unbiased = measured.clone();
    if let SensorConfig::Camera(camera) = &mut unbiased.sensor {
        camera.imu.as_mut().unwrap().accel_bias_mps2 = 0.0;
    }
    let (exact, exact_speed) = height_error(&unbiased, "fig8-real on an unbiased IMU");
    let mut bias_ekf = measured.clone();
    bias_ekf.estimator.accel_bias = Some(BiasConfig {
        var_bias0: 0.01,
        bias_noise_density: 1e-5,
        ..BiasConfig::default()
    });
    let (with_bias_state, speed) = height_error(&bias_ekf, "fig8-real on the IMU, bias EKF");
    assert!(exact < 0.02 && exact_speed <= 0.3, "{exact} {exact_speed}");
    assert!(
        with_bias_state < 0.03 && speed <= 0.3,
        "{with_bias_state} {speed}"
    );
    assert!(biased > 0.05 && biased > 3.0 * with_bias_state, "{biased}");
}
