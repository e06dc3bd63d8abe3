//! A loop of EKF steps on the bench's log, for instruction counts that do
//! not depend on machine load:
//!
//! ```text
//! cargo build --release -p looming-core --example ekf_steps
//! valgrind --tool=callgrind target/release/examples/ekf_steps 1000000 update
//! valgrind --tool=callgrind target/release/examples/ekf_steps 1000000 predict
//! ```
//!
//! Instructions per step: the difference of two runs with different step
//! counts, divided by the difference of the counts (this removes start-up).
//!
//! Also prints the wall time per step to stderr (a rough figure: the
//! criterion bench is the measurement). Other modes:
//!
//! - `pair`: steps two independent filters in turn. If the time per step
//!   drops, the single loop was bound by the step-to-step dependency
//!   chain. If it stays the same, it is bound by throughput, or the
//!   out-of-order window (a few hundred instructions, about one step) does
//!   not reach the other filter's step: inconclusive on its own.
//! - `log`: prints every posterior of one 3000-row replay as CSV (t,
//!   height, velocity, innovation, var_height, cov_height_velocity,
//!   var_velocity, divergence), to compare two builds' numbers.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};
use looming_core::model::DoubleIntegrator;
use looming_core::rng::SplitMix64;

const DT_S: f64 = 0.05;
const ROWS: usize = 3000;

/// (accel, divergence) rows at 20 Hz, as in `benches/ekf.rs`.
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

fn main() {
    let mut args = std::env::args().skip(1);
    let steps: usize = args
        .next()
        .map_or(1_000_000, |s| s.parse().expect("step count"));
    let mode = args.next().unwrap_or_else(|| "update".into());
    let config = EkfConfig {
        accel_noise_var: 1e-5,
        divergence_noise_var: 1e-6,
        height_floor_m: Some(0.05),
    };
    let initial = StateAndCovariance {
        height_m: 7.5,
        velocity_mps: -0.5,
        covariance: Covariance2::diagonal(9.0, 1.0),
    };
    let rows = log();
    let mut ekf = DivergenceEkf::new(config, initial).unwrap();
    if mode == "log" {
        for (index, &(accel, divergence)) in rows.iter().enumerate() {
            let t_s = index as f64 * DT_S;
            let out = ekf.step(t_s, accel, Some(divergence)).unwrap();
            let s = out.state;
            let c = s.covariance;
            println!(
                "{t_s:e},{:e},{:e},{:e},{:e},{:e},{:e},{divergence:e}",
                s.height_m,
                s.velocity_mps,
                out.innovation_per_s.unwrap(),
                c.var_height,
                c.cov_height_velocity,
                c.var_velocity
            );
        }
        return;
    }
    if mode == "pair" {
        let mut other = DivergenceEkf::new(config, initial).unwrap();
        let (mut index, mut t_s) = (0, 0.0);
        let started = std::time::Instant::now();
        for _ in 0..steps / 2 {
            let (accel, divergence) = rows[index];
            let a = ekf.step(
                black_box(t_s),
                black_box(accel),
                black_box(Some(divergence)),
            );
            let b = other.step(
                black_box(t_s),
                black_box(accel),
                black_box(Some(divergence)),
            );
            black_box(&a);
            black_box(&b);
            index += 1;
            t_s += DT_S;
            if index == ROWS {
                index = 0;
                t_s = 0.0;
                ekf = DivergenceEkf::new(config, initial).unwrap();
                other = DivergenceEkf::new(config, initial).unwrap();
            }
        }
        eprintln!(
            "{:.2} ns/step",
            started.elapsed().as_secs_f64() * 1e9 / steps as f64
        );
        return;
    }
    let with_measurement = mode == "update";
    let (mut index, mut t_s) = (0, 0.0);
    let started = std::time::Instant::now();
    for _ in 0..steps {
        let (accel, divergence) = rows[index];
        let measurement = with_measurement.then_some(divergence);
        let result = ekf.step(black_box(t_s), black_box(accel), black_box(measurement));
        black_box(&result);
        index += 1;
        t_s += DT_S;
        if index == ROWS {
            index = 0;
            t_s = 0.0;
            ekf = DivergenceEkf::new(config, initial).unwrap();
        }
    }
    let elapsed_s = started.elapsed().as_secs_f64();
    eprintln!("{:.2} ns/step", elapsed_s * 1e9 / steps.max(1) as f64);
}
