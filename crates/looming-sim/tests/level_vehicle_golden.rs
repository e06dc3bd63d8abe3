//! A level vehicle flies bit-identically: digests of every built-in
//! paper scenario's traces (fig3–fig9, no `[vehicle.attitude]`), as the
//! simulator produced them before it learnt attitude dynamics (measured on
//! commit ea30529 of main; the camera scenarios fig6–fig9 re-pinned when the
//! vision pipeline gained its consistency check, with the same landings to
//! the reported digits: fig6 0.208 m/s, 1.58 %; fig7 0.99–5.61 %; fig8
//! 0.178 m/s, 1.24 %; fig9 0.210 m/s, 14.09 %).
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
        ("fig3", 0x9d87_0eb0_860e_a956),
        ("fig5", 0xd599_df0f_be9d_9be1),
        ("fig6", 0x96ee_c44e_ead1_6544),
        ("fig7", 0x6389_3b69_eb1a_7739),
        ("fig8", 0x2c3c_23e2_f634_7b67),
        ("fig9", 0x8424_181a_0447_0e1a),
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
