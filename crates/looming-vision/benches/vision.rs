//! Criterion benches of the vision chain on rendered textured frames
//! ([`looming_vision::synthetic::approach_sequence`]), at 320×240 and
//! 640×480, with the default settings (50 corners, 11×11 window, 3 levels,
//! 10 iterations, forward–backward check, median divergence).
//!
//! `cargo bench -p looming-vision --bench vision`

#![allow(missing_docs)] // criterion_group! generates an undocumented pub fn
#![allow(clippy::unwrap_used)] // set-up of default configs

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use looming_vision::divergence::{RobustConfig, RobustPairs};
use looming_vision::synthetic::{APPROACH_FPS, Texture, approach_sequence};
use looming_vision::{
    CameraModel, FastConfig, FastDetector, FrameRotation, GrayBuffer, LkConfig, LkTracker,
    Pipeline, PipelineConfig, Pyramid, Rotation3, Track,
};

const SIZES: [(usize, usize); 2] = [(320, 240), (640, 480)];
const FRAMES: usize = 30;

fn frames(width: usize, height: usize) -> Vec<GrayBuffer> {
    approach_sequence(&Texture::new(1), width, height, FRAMES)
}

fn label(width: usize, height: usize) -> String {
    format!("{width}x{height}")
}

/// The pyramids of frames 0 and 1 and the corners of frame 0 (after the
/// adaptive threshold has settled): the input of the `lk` bench.
fn first_pair(frames: &[GrayBuffer]) -> (Pyramid, Pyramid, Vec<[f32; 2]>) {
    let (mut previous, mut current) = (Pyramid::new(), Pyramid::new());
    previous.build(frames[0].view(), 3);
    current.build(frames[1].view(), 3);
    let mut detector = FastDetector::new(FastConfig::default()).unwrap();
    for _ in 0..20 {
        detector.detect(frames[0].view());
    }
    let points = detector
        .corners()
        .iter()
        .map(|c| [c.x as f32, c.y as f32])
        .collect();
    (previous, current, points)
}

fn benches(c: &mut Criterion) {
    for (width, height) in SIZES {
        let frames = frames(width, height);
        let id = label(width, height);

        c.bench_with_input(BenchmarkId::new("pyramid", &id), &frames, |b, frames| {
            let mut pyramid = Pyramid::new();
            b.iter(|| pyramid.build(black_box(frames[0].view()), 3));
        });

        c.bench_with_input(BenchmarkId::new("fast", &id), &frames, |b, frames| {
            let mut detector = FastDetector::new(FastConfig::default()).unwrap();
            for _ in 0..20 {
                detector.detect(frames[0].view()); // let the threshold settle
            }
            b.iter(|| black_box(detector.detect(black_box(frames[0].view())).len()));
        });

        // The same detector through the 30-frame ping-pong sequence: a
        // fresh frame each time, so data-dependent branches cost what they
        // cost in the pipeline (one frame over and over is partly learnt
        // by the branch predictor).
        c.bench_with_input(
            BenchmarkId::new("fast_sequence", &id),
            &frames,
            |b, frames| {
                let order: Vec<usize> = (0..FRAMES).chain((1..FRAMES - 1).rev()).collect();
                let mut detector = FastDetector::new(FastConfig::default()).unwrap();
                for &index in &order {
                    detector.detect(frames[index].view());
                }
                let mut step = 0usize;
                b.iter(|| {
                    let index = order[step % order.len()];
                    step += 1;
                    black_box(detector.detect(black_box(frames[index].view())).len())
                });
            },
        );

        c.bench_with_input(BenchmarkId::new("lk", &id), &frames, |b, frames| {
            let (previous, current, points) = first_pair(frames);
            let mut tracker = LkTracker::new(LkConfig::default()).unwrap();
            let mut tracks: Vec<Track> = Vec::with_capacity(points.len());
            b.iter(|| {
                tracker.track(&previous, &current, points.iter().copied(), &mut tracks);
                black_box(tracks.len())
            });
        });

        // The default estimator (median over all pairs ≥ 20 px apart) on
        // the tracks of the `lk` bench.
        c.bench_with_input(BenchmarkId::new("divergence", &id), &frames, |b, frames| {
            let (previous, current, points) = first_pair(frames);
            let mut tracker = LkTracker::new(LkConfig::default()).unwrap();
            let mut tracks: Vec<Track> = Vec::new();
            tracker.track(&previous, &current, points, &mut tracks);
            tracks.retain(|t| t.is_tracked());
            let mut estimator = RobustPairs::new(RobustConfig::default()).unwrap();
            b.iter(|| black_box(estimator.estimate(black_box(&tracks), 1.0 / APPROACH_FPS)));
        });

        // The whole pipeline, without rotation and with the per-vector
        // derotation and tilt correction (attitude and gyro rotation every
        // frame; pinhole, and with radial distortion, whose undistortion
        // iterates), in the same run.
        let camera = CameraModel::from_hfov(width, height, 60f64.to_radians()).unwrap();
        let lens = CameraModel {
            distortion: [-0.12, 0.02],
            ..camera
        };
        // `pipeline_unfiltered`: the default chain without the
        // interpolation correction, pre-smoothing and consistency checks
        // (`PipelineConfig::unfiltered`); `pipeline_uncorrected`: the
        // default without the interpolation correction alone; their cost
        // measured in the same run.
        let mut uncorrected = PipelineConfig::default();
        uncorrected.lk.interpolation_correction = false;
        let variants = [
            ("pipeline", None, PipelineConfig::default()),
            ("pipeline_uncorrected", None, uncorrected),
            ("pipeline_unfiltered", None, PipelineConfig::unfiltered()),
            ("pipeline_rotated", Some(camera), PipelineConfig::default()),
            (
                "pipeline_rotated_distorted",
                Some(lens),
                PipelineConfig::default(),
            ),
        ];
        for (name, camera, base) in variants {
            c.bench_with_input(BenchmarkId::new(name, &id), &frames, |b, frames| {
                let config = PipelineConfig { camera, ..base };
                let mut pipeline = Pipeline::new(config).unwrap();
                // Ping-pong through the sequence so consecutive frames are
                // always neighbours.
                let order: Vec<usize> = (0..FRAMES).chain((1..FRAMES - 1).rev()).collect();
                let mut step = 0usize;
                let mut process = move |pipeline: &mut Pipeline| {
                    let index = order[step % order.len()];
                    step += 1;
                    let t = step as f64 / APPROACH_FPS;
                    let frame = frames[index].view();
                    let rotation = FrameRotation {
                        attitude: Some(Rotation3::from_roll_pitch(0.05 * t.sin(), 0.04 * t.cos())),
                        since_previous: Some(Rotation3::from_rotation_vector([2e-3, -1e-3, 5e-4])),
                    };
                    match camera {
                        Some(_) => pipeline.process_rotated(frame, t, &rotation).ok(),
                        None => pipeline.process(frame, t).ok(),
                    }
                };
                for _ in 0..10 {
                    let _ = process(&mut pipeline);
                }
                b.iter(|| black_box(process(&mut pipeline)));
            });
        }
    }
}

criterion_group! {
    name = vision;
    config = Criterion::default()
        .sample_size(60)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(3));
    targets = benches
}
criterion_main!(vision);
