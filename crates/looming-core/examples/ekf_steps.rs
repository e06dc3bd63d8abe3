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

#[path = "../benches/common/mod.rs"]
mod common;

use std::hint::black_box;

use common::{DT_S, ROWS, config, initial, log};
use looming_core::estimation::DivergenceEkf;

fn main() {
    let mut args = std::env::args().skip(1);
    let steps: usize = args
        .next()
        .map_or(1_000_000, |s| s.parse().expect("step count"));
    let mode = args.next().unwrap_or_else(|| "update".into());
    let (config, initial) = (config(), initial());
    let rows = log();
    let mut ekf = DivergenceEkf::new(config, initial).unwrap();
    if mode == "log" {
        for (index, &(accel, divergence)) in rows.iter().enumerate() {
            let t_s = index as f64 * DT_S;
            let out = ekf.step(t_s, Some(divergence)).unwrap();
            ekf.hold_input(accel).unwrap();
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
    let with_measurement = mode == "update" || mode == "pair";
    let make = || DivergenceEkf::new(config, initial).unwrap();
    let steps_run = if mode == "pair" {
        // Two independent filters stepped in turn.
        run([make(), make()], &rows, steps / 2, with_measurement, make)
    } else {
        run([make()], &rows, steps, with_measurement, make)
    };
    let elapsed_s = steps_run.as_secs_f64();
    eprintln!("{:.2} ns/step", elapsed_s * 1e9 / steps.max(1) as f64);
}

/// Steps each of the `N` filters `iterations` times over the replayed log
/// (with or without the measurement), restarting them at each replay, and
/// returns the wall time. Generic over `N` so that one filter runs the
/// bench's loop exactly, with no loop over the filters.
fn run<const N: usize>(
    mut filters: [DivergenceEkf; N],
    rows: &[(f64, f64)],
    iterations: usize,
    with_measurement: bool,
    make: impl Fn() -> DivergenceEkf,
) -> std::time::Duration {
    let (mut index, mut t_s) = (0, 0.0);
    let started = std::time::Instant::now();
    for _ in 0..iterations {
        let (accel, divergence) = rows[index];
        let measurement = with_measurement.then_some(divergence);
        for ekf in &mut filters {
            let result = ekf.step(black_box(t_s), black_box(measurement));
            black_box(&result);
            black_box(ekf.hold_input(black_box(accel))).ok();
        }
        index += 1;
        t_s += DT_S;
        if index == ROWS {
            index = 0;
            t_s = 0.0;
            filters = core::array::from_fn(|_| make());
        }
    }
    started.elapsed()
}
