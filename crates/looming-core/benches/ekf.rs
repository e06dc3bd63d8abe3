//! One EKF predict + update step, and a predict-only step, on a realistic
//! log: a vehicle oscillating between 1.6 and 5 m seen at 20 Hz with noisy
//! divergence (the paper's Section 4.1 setting), replayed in a loop.
//!
//! Run: `cargo bench -p looming-core --bench ekf`.
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};
use looming_core::model::DoubleIntegrator;
use looming_core::rng::SplitMix64;

const DT_S: f64 = 0.05;
const ROWS: usize = 3000;

/// (accel, divergence) rows at 20 Hz.
fn log() -> Vec<(f64, f64)> {
    let mut vehicle = DoubleIntegrator::new(5.0, 0.0);
    let mut noise = SplitMix64::new(1);
    (0..ROWS)
        .map(|k| {
            let t = k as f64 * DT_S;
            let accel = -0.1 * (std::f64::consts::TAU * t / 25.0).cos()
                - 0.2 * (std::f64::consts::TAU * t / 7.0).cos();
            let divergence = vehicle.divergence_per_s() + 0.001 * noise.next_gaussian();
            vehicle.step(accel, DT_S);
            (accel, divergence)
        })
        .collect()
}

fn initial() -> StateAndCovariance {
    StateAndCovariance {
        height_m: 7.5,
        velocity_mps: -0.5,
        covariance: Covariance2::diagonal(9.0, 1.0),
    }
}

fn ekf_step(c: &mut Criterion) {
    let config = EkfConfig {
        accel_noise_var: 1e-5,
        divergence_noise_var: 1e-6,
        height_floor_m: Some(0.05),
    };
    let rows = log();
    for (name, with_measurement) in [("ekf predict+update", true), ("ekf predict only", false)] {
        c.bench_function(name, |b| {
            let mut ekf = DivergenceEkf::new(config, initial()).unwrap();
            let mut index = 0;
            let mut t_s = 0.0;
            b.iter(|| {
                let (accel, divergence) = rows[index];
                let measurement = with_measurement.then_some(divergence);
                let result = ekf.step(black_box(t_s), black_box(accel), black_box(measurement));
                black_box(&result);
                index += 1;
                t_s += DT_S;
                if index == ROWS {
                    // Replay: once per 3000 steps.
                    index = 0;
                    t_s = 0.0;
                    ekf = DivergenceEkf::new(config, initial()).unwrap();
                }
            });
        });
    }
}

criterion_group!(benches, ekf_step);
criterion_main!(benches);
