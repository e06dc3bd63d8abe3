//! Sweep speed: landings per second.
//!
//! **Ideal sensor, fig7-like**: the landings of `looming sweep` on fig7's
//! six landings with an ideal sensor (σ = 0.01 1/s,
//! `scenarios/fig7-ideal.toml`): one landing as a sweep flies it
//! (`fly_and_judge`: figures only, no trace), the same landing collecting
//! its whole trace (`simulate`'s way), and a batch of 256 landings over
//! the machine's cores (rayon): its throughput is the landings per second.
//!
//! **Robustness**: the same for `scenarios/robustness.toml` (the three
//! strategies from 1.5–6 m under lag, trim, drag, wind, gusts, noise and
//! jitter: longer landings, with the gusts drawn at 600 Hz), batches of 64.
//!
//! **Camera in the loop**: fig7's first landing (D* = −0.1 1/s from 2 m,
//! 320×240 over the fine texture) whole, and where its time goes: the
//! same frames rendered alone, and the vision pipeline alone on those
//! frames rendered beforehand (the loop, estimator and physics are the
//! rest).
//!
//! The baseline (main's code before the exact vehicle step) is a
//! whole-command timing, docs/benchmarks.md "Sweeps".
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use criterion::{Criterion, Throughput, black_box, criterion_group, criterion_main};
use looming_sim::camera::{
    CameraPose, DEFAULT_PROCEDURAL_SIZE_PX, DEFAULT_TEXTURE_WIDTH_M, PinholeCamera, RenderOptions,
    Renderer, Texture, TextureKind,
};
use looming_sim::run::fly;
use looming_sim::scenario::{SensorConfig, builtin};
use looming_sim::sweep::{Sweep, fly_and_judge};
use looming_sim::trace::Sample;
use looming_vision::{GrayImage, Pipeline, PipelineConfig};
use rayon::prelude::*;

fn ideal_fig7() -> Sweep {
    Sweep::from_toml(include_str!("../../../scenarios/fig7-ideal.toml")).unwrap()
}

fn robustness() -> Sweep {
    Sweep::from_toml(include_str!("../../../scenarios/robustness.toml")).unwrap()
}

/// One landing figures-only, one with its whole trace, and `batch`
/// landings over all cores (throughput: landings per second).
fn bench_landings(c: &mut Criterion, name: &str, sweep: &Sweep, batch: u64) {
    let mut group = c.benchmark_group(name);
    let mut index = 0u64;
    group.bench_function("one_landing_figures_only", |b| {
        b.iter(|| {
            index += 1;
            let run = sweep.plan(1, index).unwrap();
            black_box(fly_and_judge(&run, &sweep.judging, false).unwrap());
        });
    });
    let mut index = 0u64;
    group.bench_function("one_landing_whole_trace", |b| {
        b.iter(|| {
            index += 1;
            let run = sweep.plan(1, index).unwrap();
            let mut samples: Vec<Sample> = Vec::new();
            black_box(fly(&run.scenario, &mut samples, &|_| {}).unwrap());
            black_box(samples);
        });
    });
    group.throughput(Throughput::Elements(batch));
    let mut round = 0u64;
    group.bench_function(format!("batch_{batch}_landings_all_cores"), |b| {
        b.iter(|| {
            round += 1;
            let figures: Vec<_> = (round * batch..(round + 1) * batch)
                .into_par_iter()
                .map(|index| {
                    let run = sweep.plan(1, index).unwrap();
                    fly_and_judge(&run, &sweep.judging, false).unwrap().0
                })
                .collect();
            black_box(figures);
        });
    });
    group.finish();
}

fn bench_ideal(c: &mut Criterion) {
    bench_landings(c, "sweep_ideal_fig7", &ideal_fig7(), 256);
}

fn bench_robustness(c: &mut Criterion) {
    bench_landings(c, "sweep_robustness", &robustness(), 64);
}

fn bench_camera(c: &mut Criterion) {
    let sweep = Sweep::from_toml(builtin("fig7").unwrap()).unwrap();
    let run = sweep.plan(1, 0).unwrap();
    let SensorConfig::Camera(camera) = &run.scenario.sensor else {
        panic!("fig7 has a camera");
    };
    // The landing's heights and times, to render the same frames.
    let mut trace: Vec<Sample> = Vec::new();
    fly(&run.scenario, &mut trace, &|_| {}).unwrap();
    let texture = Texture::procedural(
        TextureKind::Fine,
        DEFAULT_PROCEDURAL_SIZE_PX,
        DEFAULT_TEXTURE_WIDTH_M,
        camera.texture_seed,
    )
    .unwrap();
    let pinhole = PinholeCamera::default();
    let options = RenderOptions {
        noise_std_gray: camera.noise_std_gray,
        seed: camera.seed,
        ..RenderOptions::default()
    };
    let mut renderer = Renderer::new(pinhole, options).unwrap();
    let (width, height) = (320, 240);
    let frames: Vec<Vec<u8>> = trace
        .iter()
        .enumerate()
        .filter(|(_, s)| s.height_m >= looming_sim::sensor::MIN_RENDER_HEIGHT_M)
        .map(|(k, s)| {
            let mut frame = vec![0u8; width * height];
            renderer
                .render(
                    &texture,
                    CameraPose::at_height(s.height_m),
                    s.t_s,
                    k as u64,
                    &mut frame,
                )
                .unwrap();
            frame
        })
        .collect();
    println!(
        "camera landing: {} samples, {} frames rendered",
        trace.len(),
        frames.len()
    );
    let mut group = c.benchmark_group("sweep_camera_fig7_landing");
    group.sample_size(10);
    group.bench_function("whole_landing", |b| {
        b.iter(|| black_box(fly_and_judge(&run, &sweep.judging, false).unwrap()));
    });
    let mut frame = vec![0u8; width * height];
    group.bench_function("render_only", |b| {
        b.iter(|| {
            for (k, s) in trace.iter().enumerate() {
                if s.height_m >= looming_sim::sensor::MIN_RENDER_HEIGHT_M {
                    renderer
                        .render(
                            &texture,
                            CameraPose::at_height(s.height_m),
                            s.t_s,
                            k as u64,
                            &mut frame,
                        )
                        .unwrap();
                }
            }
            black_box(&frame);
        });
    });
    group.bench_function("vision_only", |b| {
        b.iter(|| {
            let mut pipeline = Pipeline::new(PipelineConfig {
                min_tracks: camera.min_tracks,
                ..PipelineConfig::default()
            })
            .unwrap();
            for (frame, s) in frames.iter().zip(&trace) {
                let image = GrayImage::new(frame, width, height, width).unwrap();
                black_box(pipeline.process(image, s.t_s).unwrap());
            }
        });
    });
    group.finish();
}

criterion_group!(benches, bench_ideal, bench_robustness, bench_camera);
criterion_main!(benches);
