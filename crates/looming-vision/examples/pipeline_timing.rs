//! Times `Pipeline::process` per frame on the benchmark frames, the same way
//! `scripts/opencv_compare.py` times OpenCV: ping-pong through the 30
//! frames of `synthetic::approach_sequence`, median of the per-frame wall
//! times (robust to the preemptions of a shared machine), and the RMS error
//! of the raw divergence on the forward steps.
//!
//! A second line times the same vision chain without the divergence
//! estimate: the pyramid, LK and FAST calls `Pipeline::process` makes, with
//! its settings, the work that OpenCV's FAST + `calcOpticalFlowPyrLK`
//! calls do (OpenCV builds its pyramids inside `calcOpticalFlowPyrLK`).
//!
//! An optional fourth argument runs `Pipeline::process_rotated` instead,
//! with an attitude and a gyro rotation every frame: `pinhole` (a 60°
//! camera without distortion) or `distorted` (k1 = −0.12, k2 = 0.02, whose
//! undistortion iterates); `none` (the default) runs `Pipeline::process`,
//! `uncorrected` the same without the tracker's interpolation correction
//! (`LkConfig::interpolation_correction`), for its cost.
//!
//! `cargo run --release -p looming-vision --example pipeline_timing -- [WIDTH HEIGHT [PASSES [none|uncorrected|pinhole|distorted]]]`

use std::error::Error;
use std::time::Instant;

use looming_vision::synthetic::{APPROACH_FPS, Texture, approach_sequence};
use looming_vision::{
    CameraModel, FastDetector, FrameRotation, GrayBuffer, LkTracker, Pipeline, PipelineConfig,
    Pyramid, Rotation3, VisionError,
};

fn percentile(sorted: &[f64], fraction: f64) -> f64 {
    let index = ((sorted.len() - 1) as f64 * fraction).round() as usize;
    sorted.get(index).copied().unwrap_or(f64::NAN)
}

fn main() -> Result<(), Box<dyn Error>> {
    let mut args = std::env::args().skip(1);
    let width: usize = args.next().map_or(Ok(320), |s| s.parse())?;
    let height: usize = args.next().map_or(Ok(240), |s| s.parse())?;
    let passes: usize = args.next().map_or(Ok(10), |s| s.parse())?;
    let mode = args.next().unwrap_or_else(|| "none".to_owned());
    let pinhole = CameraModel::from_hfov(width, height, 60f64.to_radians())?;
    let camera = match mode.as_str() {
        "none" | "uncorrected" => None,
        "pinhole" => Some(pinhole),
        "distorted" => Some(CameraModel {
            distortion: [-0.12, 0.02],
            ..pinhole
        }),
        other => {
            return Err(
                format!("unknown mode {other:?} (none, uncorrected, pinhole, distorted)").into(),
            );
        }
    };
    let mut lk = PipelineConfig::default().lk;
    lk.interpolation_correction = mode != "uncorrected";
    let count = 30;
    let frames = approach_sequence(&Texture::new(1), width, height, count);
    let ping_pong: Vec<usize> = (0..count).chain((1..count - 1).rev()).collect();
    let mut pipeline = Pipeline::new(PipelineConfig {
        camera,
        lk,
        ..PipelineConfig::default()
    })?;
    let mut times_us = Vec::new();
    let (mut sum_sq, mut measured) = (0.0, 0usize);
    let mut previous: Option<usize> = None;
    for pass in 0..=passes {
        for (step, &index) in ping_pong.iter().enumerate() {
            let t = (pass * ping_pong.len() + step) as f64 / APPROACH_FPS;
            // A small wobble: the frames are level, so the estimate is off
            // by the tilt; only the cost is measured here.
            let rotation = FrameRotation {
                attitude: Some(Rotation3::from_roll_pitch(1e-3 * t.sin(), 1e-3 * t.cos())),
                since_previous: Some(Rotation3::from_rotation_vector([1e-5, -1e-5, 1e-5])),
            };
            let frame = frames[index].view();
            let start = Instant::now();
            let m = match camera {
                Some(_) => pipeline.process_rotated(frame, t, &rotation)?,
                None => pipeline.process(frame, t)?,
            };
            let elapsed = start.elapsed();
            // Pass 0 warms up.
            if pass > 0 {
                times_us.push(elapsed.as_secs_f64() * 1e6);
                let forward = previous.is_some_and(|p| p + 1 == index);
                if let (true, Some(d)) = (forward, m.divergence_per_s) {
                    let truth = -1.0 / (5.0 - index as f64 / APPROACH_FPS);
                    sum_sq += (d - truth) * (d - truth);
                    measured += 1;
                }
            }
            previous = Some(index);
        }
    }
    let chain_us = chain_times(&frames, &ping_pong, passes)?;
    times_us.sort_by(f64::total_cmp);
    println!(
        "looming {width}x{height} (rotation: {mode}), {} frames: median {:.1} us/frame (p10 {:.1}, p90 {:.1}); \
         divergence RMS error {:.4} 1/s over {measured} frame pairs",
        times_us.len(),
        percentile(&times_us, 0.5),
        percentile(&times_us, 0.1),
        percentile(&times_us, 0.9),
        (sum_sq / measured.max(1) as f64).sqrt(),
    );
    println!(
        "looming {width}x{height}, pyramid + LK + FAST only (no divergence estimate): \
         median {:.1} us/frame (p10 {:.1}, p90 {:.1})",
        percentile(&chain_us, 0.5),
        percentile(&chain_us, 0.1),
        percentile(&chain_us, 0.9),
    );
    Ok(())
}

/// Per-frame times (µs, sorted) of the pyramid, LK and FAST calls of
/// `Pipeline::process` with the default settings, ping-ponging as above.
fn chain_times(
    frames: &[GrayBuffer],
    order: &[usize],
    passes: usize,
) -> Result<Vec<f64>, VisionError> {
    let config = PipelineConfig::default();
    let mut detector = FastDetector::new(config.fast)?;
    let mut tracker = LkTracker::new(config.lk)?;
    let (mut previous, mut current) = (Pyramid::new(), Pyramid::new());
    let mut tracks = Vec::new();
    let mut have_previous = false;
    let mut times_us = Vec::new();
    for pass in 0..=passes {
        for &index in order {
            let start = Instant::now();
            current.build(frames[index].view(), config.lk.levels);
            if have_previous {
                let points = detector.corners().iter().map(|c| [c.x as f32, c.y as f32]);
                tracker.track(&previous, &current, points, &mut tracks);
            }
            if let Some(level0) = current.level(0) {
                detector.detect(level0);
            }
            std::mem::swap(&mut previous, &mut current);
            have_previous = true;
            let elapsed = start.elapsed();
            if pass > 0 {
                times_us.push(elapsed.as_secs_f64() * 1e6);
            }
        }
    }
    times_us.sort_by(f64::total_cmp);
    Ok(times_us)
}
