//! A level vehicle flies bit-identically: digests of every built-in
//! paper scenario's traces (fig3–fig9, no `[vehicle.attitude]`), as the
//! simulator produced them before it learnt attitude dynamics (measured on
//! commit ea30529 of main).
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
        ("fig6", 0xcbdc_8125_6af2_10e0),
        ("fig7", 0xe624_012a_5504_e84d),
        ("fig8", 0xd87a_24f8_262f_e203),
        ("fig9", 0xd256_7b08_51ef_566e),
    ];
    let mut got = Vec::new();
    for (name, _) in expected {
        let scenario = Scenario::from_toml(builtin(name).unwrap()).unwrap();
        let runs = simulate(&scenario, &|_| {}).unwrap();
        got.push((name, digest(&runs)));
    }
    for ((name, digest), (_, expected)) in got.iter().zip(expected) {
        assert_eq!(*digest, expected, "{name}: {digest:#018x}");
    }
}
