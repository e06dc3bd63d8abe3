//! A level vehicle flies bit-identically: digests of every built-in
//! paper scenario's traces (fig3–fig9, no `[vehicle.attitude]`). First
//! measured on commit ea30529 of main; the camera scenarios fig6–fig9
//! re-pinned when the vision pipeline gained its consistency check (same
//! landings to the reported digits); all six re-pinned when the level
//! vehicle's step became exact (one step per control period instead of 20
//! semi-implicit ones at 600 Hz): fig3 and fig5 (ideal sensor) and every
//! touchdown time and speed unchanged to the reported digits (fig6
//! 8.85 s, 0.208 m/s; fig7 0.208–0.222 m/s; fig8 13.58 s, 0.178 m/s; fig9
//! 17.32 s, 0.210 m/s); the camera landings' height errors moved in their
//! last digit (fig6 1.58 → 1.61 %, fig8 1.24 → 1.16 %, fig9 14.09 →
//! 14.18 %), as they do when the old scheme is run 100 times finer
//! (60 kHz: fig6 1.61 %, fig8 1.18 %): the rendered frames follow the
//! heights, and the vision's errors follow the frames. fig9 (gusts) once
//! more when a gusty control period became one exact step plus the
//! response to its 20 gust values: rounding only, its summary's figures
//! equal to 13 digits. fig5–fig9 when the estimator began to take the raw
//! divergence (the low-pass only feeds the pilot) and the tracker gained
//! its interpolation correction: fig5 (ideal sensor, τ = 0) in the last
//! bit of its innovations only; fig6 8.82 s, 0.208 m/s, 2.65 % (the
//! actuator lag the EKF does not know, which the tracker's old bias had
//! offset); fig7 1.56–2.66 % (was 0.98–5.61 %), 0.208–0.215 m/s; fig8
//! 13.55 s, 0.178 m/s, 1.31 %; fig9 17.03 s, 0.245 m/s, 14.78 %.
#![allow(clippy::unwrap_used, missing_docs)]

use looming_sim::run::simulate;
use looming_sim::scenario::{Scenario, builtin};
use looming_sim::trace::RunTrace;

/// FNV-1a, 64 bits, over the bits of every recorded value.
fn digest(runs: &[RunTrace]) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    let mut eat = |value: u64| {
        for byte in value.to_le_bytes() {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let optional = |value: Option<f64>| value.map_or(u64::MAX, f64::to_bits);
    for run in runs {
        for sample in &run.samples {
            for value in [
                sample.t_s,
                sample.height_m,
                sample.velocity_mps,
                sample.divergence_per_s,
                sample.height_est_m,
                sample.velocity_est_mps,
                sample.accel_cmd_mps2,
            ] {
                eat(value.to_bits());
            }
            for value in [
                sample.divergence_measured_per_s,
                sample.accel_bias_est_mps2,
                sample.innovation_per_s,
                sample.height_ref_m,
            ] {
                eat(optional(value));
            }
            eat(sample.corners.map_or(u64::MAX, |c| c as u64));
            eat(sample.tracked.map_or(u64::MAX, |c| c as u64));
        }
        eat(optional(run.touchdown.map(|t| t.time_s)));
        eat(optional(run.touchdown.map(|t| t.speed_mps)));
    }
    hash
}

#[test]
fn level_vehicle_traces_are_unchanged() {
    let expected: [(&str, u64); 6] = [
        ("fig3", 0x24d7_6687_e01e_0aea),
        ("fig5", 0x28ad_ba7c_9fc8_3ddd),
        ("fig6", 0xd670_aac9_b325_5f55),
        ("fig7", 0x4b13_8ff6_1144_45b6),
        ("fig8", 0xf5eb_0157_de36_746a),
        ("fig9", 0xd7b4_473a_551b_8ce6),
    ];
    let mut got = Vec::new();
    for (name, _) in expected {
        let scenario = Scenario::from_toml(builtin(name).unwrap()).unwrap();
        let runs = simulate(&scenario, &|_| {}).unwrap();
        got.push((name, digest(&runs)));
    }
    let changed: Vec<String> = got
        .iter()
        .zip(expected)
        .filter(|((_, digest), (_, expected))| digest != expected)
        .map(|((name, digest), _)| format!("{name}: {digest:#018x}"))
        .collect();
    assert!(changed.is_empty(), "changed traces: {}", changed.join(", "));
}
