//! One EKF predict + update step, and a predict-only step, on a realistic
//! log: a vehicle oscillating between 1.6 and 5 m seen at 20 Hz with noisy
//! divergence (the paper's Section 4.1 setting), replayed in a loop.
//!
//! A third bench is a floor, not a filter: the bare `f64` arithmetic of one
//! predict + Joseph-form update on the same log and loop, with no input
//! checks, no guards, no covariance test and no output but the innovation.
//! It shows how much of the step is the arithmetic's own step-to-step
//! dependency chain.
//!
//! Run: `cargo bench -p looming-core --bench ekf`.
#![allow(missing_docs, clippy::unwrap_used)]

mod common;

use std::hint::black_box;

use common::{DT_S, ROWS, config, initial, log};
use criterion::{Criterion, criterion_group, criterion_main};
use looming_core::estimation::DivergenceEkf;

fn ekf_step(c: &mut Criterion) {
    let config = config();
    let rows = log();
    for (name, with_measurement) in [("ekf predict+update", true), ("ekf predict only", false)] {
        c.bench_function(name, |b| {
            let mut ekf = DivergenceEkf::new(config, initial()).unwrap();
            let mut index = 0;
            let mut t_s = 0.0;
            b.iter(|| {
                let (accel, divergence) = rows[index];
                let measurement = with_measurement.then_some(divergence);
                let result = ekf.step(black_box(t_s), black_box(measurement));
                black_box(ekf.hold_input(black_box(accel))).ok();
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

/// The filter's state for the floor bench: [Z, Vz], P = [[a, b], [b, c]],
/// the last time and the held input.
#[derive(Clone, Copy)]
struct BareState {
    z: f64,
    v: f64,
    a: f64,
    b: f64,
    c: f64,
    t_s: f64,
    held_accel: f64,
}

/// Eqs. 7–13 with nothing else: predict over the real dt with the held
/// input, Eq. 11 Jacobian, gain, Joseph form `A P Aᵀ + K r Kᵀ`. Returns
/// the innovation.
#[inline]
fn bare_step(s: &mut BareState, (q, r): (f64, f64), t_s: f64, accel: f64, divergence: f64) -> f64 {
    let dt = t_s - s.t_s;
    let dt2 = dt * dt;
    let z = s.z + s.v * dt + 0.5 * s.held_accel * dt2;
    let v = s.v + s.held_accel * dt;
    let a = s.a + dt * (2.0 * s.b + dt * s.c) + 0.25 * q * dt2 * dt2;
    let b = s.b + dt * s.c + 0.5 * q * dt2 * dt;
    let c = s.c + q * dt2;
    let inv_z = 1.0 / z;
    let z2 = z * z;
    let (p0, p1) = (b * z - a * v, c * z - b * v);
    let u_p_ut = a * v * v - 2.0 * b * v * z + c * z2;
    let gain_scale = z2 / (u_p_ut + r * z2 * z2);
    let (k0, k1) = (p0 * gain_scale, p1 * gain_scale);
    let inv_z2 = inv_z * inv_z;
    let (ph0, ph1) = (p0 * inv_z2, p1 * inv_z2);
    let innovation = divergence - v * inv_z;
    let (h0, h1) = (-v * inv_z2, inv_z);
    let (a00, a01, a10, a11) = (1.0 - k0 * h0, -k0 * h1, -k1 * h0, 1.0 - k1 * h1);
    let (ap00, ap01) = (a - k0 * ph0, b - k0 * ph1);
    let (ap10, ap11) = (b - k1 * ph0, c - k1 * ph1);
    s.a = ap00 * a00 + ap01 * a01 + r * k0 * k0;
    s.b = ap00 * a10 + ap01 * a11 + r * k0 * k1;
    s.c = ap10 * a10 + ap11 * a11 + r * k1 * k1;
    s.z = z + k0 * innovation;
    s.v = v + k1 * innovation;
    s.t_s = t_s;
    s.held_accel = accel;
    innovation
}

fn bare_math_floor(c: &mut Criterion) {
    let rows = log();
    let tuning = config();
    let noise = (tuning.accel_noise_var, tuning.divergence_noise_var);
    let start = initial();
    let initial_state = BareState {
        z: start.height_m,
        v: start.velocity_mps,
        a: start.covariance.var_height,
        b: start.covariance.cov_height_velocity,
        c: start.covariance.var_velocity,
        t_s: -DT_S,
        held_accel: 0.0,
    };
    c.bench_function("bare f64 math of predict+update (floor)", |b| {
        let mut state = initial_state;
        let mut index = 0;
        let mut t_s = 0.0;
        b.iter(|| {
            let (accel, divergence) = rows[index];
            let innovation = bare_step(
                &mut state,
                noise,
                black_box(t_s),
                black_box(accel),
                black_box(divergence),
            );
            black_box(innovation);
            index += 1;
            t_s += DT_S;
            if index == ROWS {
                index = 0;
                t_s = 0.0;
                state = initial_state;
            }
        });
    });
}

criterion_group!(benches, ekf_step, bare_math_floor);
criterion_main!(benches);
