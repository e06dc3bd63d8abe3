//! One EKF predict + update step, and a predict-only step.
//!
//! Run: `cargo bench -p looming-core --bench ekf`.
#![allow(missing_docs, clippy::unwrap_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};

fn initial() -> StateAndCovariance {
    StateAndCovariance {
        height_m: 3.0,
        velocity_mps: -0.2,
        covariance: Covariance2::diagonal(1.0, 0.1),
    }
}

fn ekf_step(c: &mut Criterion) {
    let config = EkfConfig {
        height_floor_m: Some(0.05),
        ..EkfConfig::default()
    };
    c.bench_function("ekf predict+update", |b| {
        let mut ekf = DivergenceEkf::new(config, initial()).unwrap();
        let mut t_s = 0.0;
        b.iter(|| {
            t_s += 0.05;
            // Restart rather than bench error paths, should the filter ever
            // refuse a step over millions of iterations.
            if ekf
                .step(black_box(t_s), black_box(0.1), black_box(Some(-0.1)))
                .is_err()
            {
                ekf = DivergenceEkf::new(config, initial()).unwrap();
            }
        });
    });
    c.bench_function("ekf predict only", |b| {
        let mut ekf = DivergenceEkf::new(config, initial()).unwrap();
        let mut t_s = 0.0;
        b.iter(|| {
            t_s += 0.05;
            if ekf.step(black_box(t_s), black_box(0.0), None).is_err() {
                ekf = DivergenceEkf::new(config, initial()).unwrap();
            }
        });
    });
}

criterion_group!(benches, ekf_step);
criterion_main!(benches);
