//! Sweep speed: landings per second.
//!
//! **Ideal sensor, fig7-like**: the landings of `looming sweep` on fig7's
//! six landings with an ideal sensor (σ = 0.01 1/s): one landing as a
//! sweep flies it (`fly_and_judge`: figures only, no trace), against the
//! same landing collecting its whole trace (`simulate_run`'s way, the
//! baseline), and a batch of 256 landings over the machine's cores
//! (rayon) for the throughput.
//!
//! **Camera in the loop**: fig7's first landing (D* = −0.1 1/s from 2 m,
//! 320×240 over the fine texture) whole, and where its time goes: the
//! same frames rendered alone, and the vision pipeline alone on those
//! frames rendered beforehand (the loop, estimator and physics are the
//! rest).
#![allow(missing_docs, clippy::unwrap_used, clippy::panic)]

use criterion::{Criterion, black_box, criterion_group, criterion_main};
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
    let text = builtin("fig7").unwrap().replace(
        "kind = \"camera\"\ntexture = \"fine\"\nnoise_std_gray = 2.0",
        "kind = \"ideal\"\nnoise_std_per_s = 0.01",
    );
    Sweep::from_toml(&text).unwrap()
}

fn bench_ideal(c: &mut Criterion) {
    let sweep = ideal_fig7();
    let mut group = c.benchmark_group("sweep_ideal_fig7");
    let mut index = 0u64;
    group.bench_function("one_landing_figures_only", |b| {
        b.iter(|| {
            index += 1;
            let run = sweep.plan(1, index).unwrap();
            black_box(fly_and_judge(&run, &sweep.judging, false).unwrap());
        });
    });
    let mut index = 0u64;
    group.bench_function("one_landing_whole_trace_baseline", |b| {
        b.iter(|| {
            index += 1;
            let run = sweep.plan(1, index).unwrap();
            let mut samples: Vec<Sample> = Vec::new();
            black_box(fly(&run.scenario, &mut samples, &|_| {}).unwrap());
            black_box(samples);
        });
    });
    let mut batch = 0u64;
    group.bench_function("batch_256_landings_all_cores", |b| {
        b.iter(|| {
            batch += 1;
            let figures: Vec<_> = (batch * 256..(batch + 1) * 256)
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

criterion_group!(benches, bench_ideal, bench_camera);
criterion_main!(benches);
