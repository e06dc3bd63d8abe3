//! Divergence accuracy of the whole chain on rendered approach sequences,
//! per estimator. Prints a table (`cargo test -p looming-vision --test
//! accuracy -- --nocapture`) and checks the bounds and the choice of the
//! default estimator.
#![allow(clippy::unwrap_used)]

use looming_vision::rng::SeededRng;
use looming_vision::synthetic::{Texture, render_into, render_similarity_into};
use looming_vision::{
    DivergenceMethod, FlowFitConfig, GrayBuffer, PairSampling, PairsConfig, Pipeline,
    PipelineConfig, RobustConfig, RobustStatistic,
};

const WIDTH: usize = 320;
const HEIGHT: usize = 240;

/// A rendered sequence with the true divergence Vz/Z at each frame.
struct Sequence {
    name: String,
    frames: Vec<GrayBuffer>,
    times_s: Vec<f64>,
    truth_per_s: Vec<f64>,
}

/// Height and vertical velocity over time for one trajectory.
#[derive(Clone, Copy)]
enum Trajectory {
    /// Constant velocity from `z0` (m) at `vz` (m/s).
    ConstantVelocity { z0: f64, vz: f64 },
    /// Constant divergence `d` (1/s) from `z0`: Z = z0·e^(d t).
    ConstantDivergence { z0: f64, d: f64 },
}

impl Trajectory {
    fn state(self, t: f64) -> (f64, f64) {
        match self {
            Self::ConstantVelocity { z0, vz } => (z0 + vz * t, vz),
            Self::ConstantDivergence { z0, d } => {
                let z = z0 * (d * t).exp();
                (z, d * z)
            }
        }
    }
}

/// Disturbances added to a sequence.
#[derive(Clone, Copy, Default)]
struct Conditions {
    /// Sideways image drift (pixels per frame).
    drift_px_per_frame: [f64; 2],
    /// Yaw rate (radians per frame).
    yaw_rad_per_frame: f64,
    /// Standard deviation of additive Gaussian pixel noise (gray levels).
    noise_gray: f64,
    /// A 100×70 px object of another texture crossing the view at 3 px per
    /// frame, not scaling with the ground (a moving outlier group).
    moving_object: bool,
    /// Contrast multiplier of the ground texture (0 = default 1).
    contrast: f64,
}

fn sequence(
    name: &str,
    seed: u64,
    trajectory: Trajectory,
    fps: f64,
    frames: usize,
    conditions: Conditions,
) -> Sequence {
    let mut texture = Texture::new(seed);
    if conditions.contrast > 0.0 {
        texture = texture.with_contrast(128.0, conditions.contrast);
    }
    let object_texture = Texture::new(seed + 1000);
    let mut rng = SeededRng::new(seed);
    let (z0, _) = trajectory.state(0.0);
    let mut out = Sequence {
        name: name.to_string(),
        frames: Vec::new(),
        times_s: Vec::new(),
        truth_per_s: Vec::new(),
    };
    let mut object = GrayBuffer::default();
    for k in 0..frames {
        let t = k as f64 / fps;
        let (z, vz) = trajectory.state(t);
        let shift = [
            conditions.drift_px_per_frame[0] * k as f64,
            conditions.drift_px_per_frame[1] * k as f64,
        ];
        let mut frame = GrayBuffer::default();
        render_similarity_into(
            &texture,
            WIDTH,
            HEIGHT,
            z0 / z,
            conditions.yaw_rad_per_frame * k as f64,
            shift,
            &mut frame,
        );
        if conditions.moving_object {
            render_into(
                &object_texture,
                100,
                70,
                1.0,
                [3.0 * k as f64, 0.0],
                &mut object,
            );
            let left = 20 + 3 * k;
            for y in 0..70 {
                let row = &mut frame.row_mut(90 + y)[..];
                for x in 0..100 {
                    if let (Some(pixel), Some(value)) =
                        (row.get_mut(left + x), object.view().get(x, y))
                    {
                        *pixel = value;
                    }
                }
            }
        }
        if conditions.noise_gray > 0.0 {
            for pixel in frame.as_mut_slice() {
                let value = f64::from(*pixel) + conditions.noise_gray * rng.next_gaussian();
                *pixel = value.round().clamp(0.0, 255.0) as u8;
            }
        }
        out.frames.push(frame);
        out.times_s.push(t);
        out.truth_per_s.push(vz / z);
    }
    out
}

/// RMS and max error of the raw divergence, and the fraction of frames
/// measured.
fn evaluate(sequence: &Sequence, method: DivergenceMethod) -> (f64, f64, f64) {
    let mut pipeline = Pipeline::new(PipelineConfig {
        divergence: method,
        ..PipelineConfig::default()
    })
    .unwrap();
    let (mut sum_sq, mut max, mut measured) = (0.0, 0.0f64, 0usize);
    for ((frame, &t), &truth) in sequence
        .frames
        .iter()
        .zip(&sequence.times_s)
        .zip(&sequence.truth_per_s)
    {
        let m = pipeline.process(frame.view(), t).unwrap();
        if let Some(d) = m.divergence_per_s {
            let e = d - truth;
            sum_sq += e * e;
            max = max.max(e.abs());
            measured += 1;
        }
    }
    let pairs = sequence.frames.len() - 1;
    (
        (sum_sq / measured.max(1) as f64).sqrt(),
        max,
        measured as f64 / pairs as f64,
    )
}

#[test]
fn estimators_on_rendered_approaches() {
    let plain = Conditions::default();
    let sequences = [
        sequence(
            "Vz −1 m/s from 5 m, 30 fps",
            1,
            Trajectory::ConstantVelocity { z0: 5.0, vz: -1.0 },
            30.0,
            45,
            plain,
        ),
        sequence(
            "D −0.3/s from 4 m, 30 fps, drift (0.5, −0.3) px/frame",
            2,
            Trajectory::ConstantDivergence { z0: 4.0, d: -0.3 },
            30.0,
            45,
            Conditions {
                drift_px_per_frame: [0.5, -0.3],
                ..plain
            },
        ),
        sequence(
            "Vz −0.5 m/s from 3 m, 60 fps",
            3,
            Trajectory::ConstantVelocity { z0: 3.0, vz: -0.5 },
            60.0,
            45,
            Conditions {
                drift_px_per_frame: [0.0, 0.2],
                ..plain
            },
        ),
        sequence(
            "climb Vz +0.8 m/s from 2 m, 30 fps",
            4,
            Trajectory::ConstantVelocity { z0: 2.0, vz: 0.8 },
            30.0,
            45,
            Conditions {
                drift_px_per_frame: [-0.3, 0.0],
                ..plain
            },
        ),
        sequence(
            "D −0.3/s, yaw 2°/frame, 30 fps",
            5,
            Trajectory::ConstantDivergence { z0: 4.0, d: -0.3 },
            30.0,
            45,
            Conditions {
                yaw_rad_per_frame: 2f64.to_radians(),
                ..plain
            },
        ),
        sequence(
            "Vz −1 m/s from 5 m, pixel noise σ 4, contrast 0.4",
            6,
            Trajectory::ConstantVelocity { z0: 5.0, vz: -1.0 },
            30.0,
            45,
            Conditions {
                noise_gray: 4.0,
                contrast: 0.4,
                ..plain
            },
        ),
        sequence(
            "Vz −1 m/s from 5 m, moving object",
            7,
            Trajectory::ConstantVelocity { z0: 5.0, vz: -1.0 },
            30.0,
            45,
            Conditions {
                moving_object: true,
                ..plain
            },
        ),
    ];
    let methods: [(&str, DivergenceMethod); 7] = [
        (
            "Eq. 14 mean, all pairs",
            DivergenceMethod::PairsMean(PairsConfig::default()),
        ),
        (
            "Eq. 14 mean, 100 random pairs",
            DivergenceMethod::PairsMean(PairsConfig {
                sampling: PairSampling::Random { pairs: 100 },
                ..PairsConfig::default()
            }),
        ),
        (
            "median, baseline ≥ 20 px",
            DivergenceMethod::Robust(RobustConfig::default()),
        ),
        (
            "interquartile mean, ≥ 20 px",
            DivergenceMethod::Robust(RobustConfig {
                statistic: RobustStatistic::TrimmedMean {
                    trim_fraction: 0.25,
                },
                ..RobustConfig::default()
            }),
        ),
        (
            "RANSAC flow fit, 0.3 px",
            DivergenceMethod::FlowFit(FlowFitConfig::default()),
        ),
        (
            "RANSAC flow fit, 0.6 px",
            DivergenceMethod::FlowFit(FlowFitConfig {
                inlier_threshold_px: 0.6,
                ..FlowFitConfig::default()
            }),
        ),
        (
            "RANSAC flow fit, 0.15 px",
            DivergenceMethod::FlowFit(FlowFitConfig {
                inlier_threshold_px: 0.15,
                ..FlowFitConfig::default()
            }),
        ),
    ];
    const DEFAULT: usize = 2;
    assert_eq!(methods[DEFAULT].1, DivergenceMethod::default());
    let mut table = vec![vec![0.0f64; methods.len()]; sequences.len()];
    eprintln!("| sequence | estimator | RMS error (1/s) | max error (1/s) | measured |");
    eprintln!("| --- | --- | --- | --- | --- |");
    for (row, sequence) in table.iter_mut().zip(&sequences) {
        for (cell, (name, method)) in row.iter_mut().zip(&methods) {
            let (rms, max, measured) = evaluate(sequence, *method);
            eprintln!(
                "| {} | {name} | {rms:.4} | {max:.4} | {:.0} % |",
                sequence.name,
                100.0 * measured
            );
            assert!(measured > 0.95, "{name} on {}: {measured}", sequence.name);
            assert!(rms < 0.2, "{name} on {}: RMS {rms}", sequence.name);
            *cell = rms;
        }
    }
    eprintln!();
    eprintln!("| estimator | RMS over all | median of per-sequence RMS | sequences won |");
    eprintln!("| --- | --- | --- | --- |");
    let mut wins = vec![0usize; methods.len()];
    for row in &table {
        let best = row.iter().copied().fold(f64::INFINITY, f64::min);
        for (win, &rms) in wins.iter_mut().zip(row) {
            if rms <= best * 1.0001 {
                *win += 1;
            }
        }
    }
    let mut medians = Vec::new();
    for (index, (name, _)) in methods.iter().enumerate() {
        let mut column: Vec<f64> = table.iter().map(|row| row[index]).collect();
        let all = (column.iter().map(|r| r * r).sum::<f64>() / column.len() as f64).sqrt();
        column.sort_by(f64::total_cmp);
        let median = column[column.len() / 2];
        medians.push(median);
        eprintln!("| {name} | {all:.4} | {median:.4} | {} |", wins[index]);
    }
    // The default has the lowest typical error and is never far from the
    // best on any sequence.
    let best_median = medians.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(medians[DEFAULT] <= best_median * 1.0001, "{medians:?}");
    for (row, sequence) in table.iter().zip(&sequences) {
        let best = row.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(
            row[DEFAULT] <= 1.15 * best + 1e-4,
            "{}: {row:?}",
            sequence.name
        );
    }
    // Clean sequences: every estimator within 0.005 /s RMS.
    for row in &table[..5] {
        assert!(row.iter().all(|&rms| rms < 0.005), "{row:?}");
    }
    // A moving object: the median does at least as well as the plain mean
    // (which the object's few surviving tracks used to break: 0.0052 1/s
    // RMS against the median's 0.0007, before the forward–backward check
    // ran half a pixel off and rejected them), and stays within 2× of the
    // same descent without the object.
    let moving = &table[6];
    assert!(moving[DEFAULT] <= moving[0], "{moving:?}");
    assert!(
        moving[DEFAULT] <= 2.0 * table[0][DEFAULT],
        "{moving:?} vs {:?}",
        table[0]
    );
}
