//! Divergence accuracy of the vision chain against the renderer's ground
//! truth, per ground texture, frame rate, height, divergence and blur, and
//! with a moving object in view.
//!
//! Each case is a constant-divergence descent `Z = Z0 · e^(D t)` (so the
//! truth of every frame pair is `ln(Z_k / Z_(k−1)) / dt = D`) with a slow
//! sideways drift (about 0.3 px per frame at 30 fps), 320×240 frames of the
//! default 60° camera over a 2 m tile of 1024 texels, 11 frames.
//!
//! The full table (before = [`PipelineConfig::unfiltered`], the chain
//! without pre-smoothing, log ratio and consistency checks; after = the
//! default):
//!
//! ```text
//! cargo test -p looming-sim --test divergence_accuracy -- --ignored --nocapture
//! ```
#![allow(clippy::unwrap_used, missing_docs)]

use std::collections::HashMap;

use looming_sim::camera::{
    CameraPose, MovingPatch, PinholeCamera, RenderOptions, Renderer, Texture, TextureKind,
};
use looming_vision::{
    ConsistencyConfig, DivergenceMethod, GrayImage, LkConfig, Pipeline, PipelineConfig,
    Presmoothing, RatioForm, RobustConfig,
};

const FRAMES: usize = 11;
const TILE_M: f64 = 2.0;
const TILE_PX: usize = 1024;

/// One rendered approach.
#[derive(Clone, Copy, Debug)]
struct Case {
    texture: TextureKind,
    fps: f64,
    height0_m: f64,
    divergence_per_s: f64,
    blur_px: f64,
}

/// Error figures of one configuration on one case.
#[derive(Clone, Copy, Debug, Default)]
struct Stats {
    /// RMS error of the measured pairs (1/s); NaN when none was measured.
    rms_per_s: f64,
    /// Mean error (1/s).
    bias_per_s: f64,
    /// Fraction of the frame pairs measured.
    measured: f64,
    /// Mean predicted standard error over the measured pairs (1/s).
    uncertainty_per_s: f64,
}

struct Textures(HashMap<(TextureKind, u64), Texture>);

impl Textures {
    fn get(&mut self, kind: TextureKind, seed: u64) -> &Texture {
        self.0
            .entry((kind, seed))
            .or_insert_with(|| Texture::procedural(kind, TILE_PX, TILE_M, seed).unwrap())
    }
}

/// The frames of `case` over `texture`, with `patch` in view if given.
fn render(
    texture: &Texture,
    case: &Case,
    patch: Option<&MovingPatch>,
    frames: usize,
) -> Vec<Vec<u8>> {
    let options = RenderOptions {
        blur_sigma_px: case.blur_px,
        ..RenderOptions::default()
    };
    let mut renderer = Renderer::new(PinholeCamera::default(), options).unwrap();
    (0..frames)
        .map(|k| {
            let t_s = k as f64 / case.fps;
            let height_m = case.height0_m * (case.divergence_per_s * t_s).exp();
            let pose = CameraPose {
                x_m: 0.035 * case.height0_m * t_s,
                y_m: 0.3 + 0.01 * case.height0_m * t_s,
                ..CameraPose::at_height(height_m)
            };
            let mut frame = vec![0u8; renderer.camera().pixel_count()];
            renderer
                .render_with_patch(texture, pose, patch, t_s, k as u64, &mut frame)
                .unwrap();
            frame
        })
        .collect()
}

/// Runs `config` over `frames` (`fps`), against the constant truth.
fn evaluate(frames: &[Vec<u8>], fps: f64, truth_per_s: f64, config: PipelineConfig) -> Stats {
    let camera = PinholeCamera::default();
    let mut pipeline = Pipeline::new(config).unwrap();
    let (mut sum, mut sum_sq, mut uncertainty, mut measured) = (0.0, 0.0, 0.0, 0usize);
    for (k, frame) in frames.iter().enumerate() {
        let image = GrayImage::from_slice(frame, camera.width_px, camera.height_px).unwrap();
        let m = pipeline.process(image, k as f64 / fps).unwrap();
        if let Some(d) = m.divergence_per_s {
            let e = d - truth_per_s;
            sum += e;
            sum_sq += e * e;
            uncertainty += m.uncertainty_per_s.unwrap_or(f64::NAN);
            measured += 1;
        }
    }
    let n = measured as f64;
    Stats {
        rms_per_s: if measured > 0 {
            (sum_sq / n).sqrt()
        } else {
            f64::NAN
        },
        bias_per_s: sum / n,
        measured: n / (frames.len() - 1) as f64,
        uncertainty_per_s: uncertainty / n,
    }
}

/// The variants compared in the table: before, after (the default), the
/// default with the exact log ratio instead of Eq. 14, and with the
/// (contrast-gated) `[1 2 1]` pre-smoothing.
fn variants() -> Vec<(&'static str, PipelineConfig)> {
    let after = PipelineConfig::default();
    let mut uncorrected = after;
    uncorrected.lk.interpolation_correction = false;
    vec![
        ("before (unfiltered)", PipelineConfig::unfiltered()),
        (
            "previous default (no interpolation correction)",
            uncorrected,
        ),
        ("after (default)", after),
        (
            "after, pre-smoothing [1 2 1]",
            PipelineConfig {
                presmoothing: Presmoothing::Binomial3,
                ..after
            },
        ),
        (
            "after, log ratio",
            PipelineConfig {
                divergence: DivergenceMethod::Robust(RobustConfig {
                    form: RatioForm::LogRatio,
                    ..RobustConfig::default()
                }),
                ..after
            },
        ),
    ]
}

fn format_rms(stats: &Stats) -> String {
    if stats.rms_per_s.is_finite() {
        format!("{:.4}", stats.rms_per_s)
    } else {
        "—".to_owned()
    }
}

fn table_cases() -> Vec<Case> {
    let mut cases = Vec::new();
    for texture in [
        TextureKind::Fine,
        TextureKind::Coarse,
        TextureKind::Grass,
        TextureKind::LowContrast,
        TextureKind::Checker,
        TextureKind::Tiles,
        TextureKind::Sand,
    ] {
        for blur_px in [0.0, 1.0] {
            for fps in [30.0, 60.0] {
                for height0_m in [0.3, 1.0, 5.0] {
                    for divergence_per_s in [-0.05, -0.2, -0.5] {
                        cases.push(Case {
                            texture,
                            fps,
                            height0_m,
                            divergence_per_s,
                            blur_px,
                        });
                    }
                }
            }
        }
    }
    cases
}

/// The whole table (slow: 252 cases × 4 variants). Prints the markdown of
/// `docs/benchmarks.md`.
#[test]
#[ignore = "slow: the full accuracy table; run with -- --ignored --nocapture"]
fn accuracy_table() {
    let mut textures = Textures(HashMap::new());
    let variants = variants();
    let cases = table_cases();
    let mut results: Vec<Vec<Stats>> = Vec::new();
    println!(
        "| texture | blur | fps | Z0 (m) | D (1/s) | before RMS | previous default RMS | after RMS | after, pre-smoothed | after, log ratio | after bias | after σ̂ | measured before / after |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for case in &cases {
        let frames = render(textures.get(case.texture, 1), case, None, FRAMES);
        let row: Vec<Stats> = variants
            .iter()
            .map(|(_, config)| evaluate(&frames, case.fps, case.divergence_per_s, *config))
            .collect();
        let (before, previous, after, smoothed, log) =
            (&row[0], &row[1], &row[2], &row[3], &row[4]);
        println!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:+.4} | {:.4} | {:.0} % / {:.0} % |",
            case.texture.name(),
            if case.blur_px > 0.0 {
                "σ 1 px"
            } else {
                "sharp"
            },
            case.fps,
            case.height0_m,
            case.divergence_per_s,
            format_rms(before),
            format_rms(previous),
            format_rms(after),
            format_rms(smoothed),
            format_rms(log),
            after.bias_per_s,
            after.uncertainty_per_s,
            100.0 * before.measured,
            100.0 * after.measured,
        );
        results.push(row);
    }
    println!();
    println!(
        "| variant | RMS over all measured pairs | median of per-case RMS | cases measured | pairs measured |"
    );
    println!("| --- | --- | --- | --- | --- |");
    for (index, (name, _)) in variants.iter().enumerate() {
        let column: Vec<Stats> = results.iter().map(|row| row[index]).collect();
        let measured: Vec<&Stats> = column.iter().filter(|s| s.rms_per_s.is_finite()).collect();
        let total = measured
            .iter()
            .map(|s| s.rms_per_s * s.rms_per_s * s.measured)
            .sum::<f64>()
            / measured.iter().map(|s| s.measured).sum::<f64>();
        let mut rms: Vec<f64> = measured.iter().map(|s| s.rms_per_s).collect();
        rms.sort_by(f64::total_cmp);
        let pairs = column.iter().map(|s| s.measured).sum::<f64>() / column.len() as f64;
        println!(
            "| {name} | {:.4} | {:.4} | {} of {} | {:.1} % |",
            total.sqrt(),
            rms.get(rms.len() / 2).copied().unwrap_or(f64::NAN),
            measured.len(),
            column.len(),
            100.0 * pairs
        );
    }
    // Per case, the new default against the previous one and against
    // before (to 0.0001 1/s; cases neither measures are left out).
    for (index, name) in [(0, "before"), (1, "the previous default")] {
        let (mut better, mut equal, mut worse) = (0, 0, 0);
        for row in &results {
            let (old, new) = (row[index].rms_per_s, row[2].rms_per_s);
            match (old.is_finite(), new.is_finite()) {
                (false, false) => continue,
                (true, false) => worse += 1,
                (false, true) => better += 1,
                _ if new < old - 1e-4 => better += 1,
                _ if new > old + 1e-4 => worse += 1,
                _ => equal += 1,
            }
        }
        println!("after against {name}: {better} better, {equal} equal, {worse} worse");
    }
    println!();
    println!(
        "| texture | before: median RMS | previous default: median RMS | after: median RMS | after: median σ̂ |"
    );
    println!("| --- | --- | --- | --- | --- |");
    for texture in TextureKind::ALL {
        let median = |index: usize, f: fn(&Stats) -> f64| {
            let mut values: Vec<f64> = cases
                .iter()
                .zip(&results)
                .filter(|(case, _)| case.texture == texture)
                .map(|(_, row)| f(&row[index]))
                .filter(|v| v.is_finite())
                .collect();
            values.sort_by(f64::total_cmp);
            values.get(values.len() / 2).copied().unwrap_or(f64::NAN)
        };
        let after = 2;
        println!(
            "| {} | {:.4} | {:.4} | {:.4} | {:.4} |",
            texture.name(),
            median(0, |s| s.rms_per_s),
            median(1, |s| s.rms_per_s),
            median(after, |s| s.rms_per_s),
            median(after, |s| s.uncertainty_per_s),
        );
    }
}

/// A band a third of the view wide, at a constant distance (divergence 0),
/// drifting right at 1 px per frame, showing the ground texture at the
/// ground's scale at the start: the hardest moving object.
fn moving_band(case: &Case) -> MovingPatch {
    let camera = PinholeCamera::default();
    MovingPatch {
        origin_px: [60.0, 0.0],
        size_px: [camera.width_px as f64 / 3.0, camera.height_px as f64],
        velocity_px_per_s: [case.fps, 0.0],
        texture_origin_m: [0.71, 1.13],
        footprint_m: camera.pixel_footprint_m(case.height0_m),
    }
}

/// A moving object covering a third of the view: the divergence error
/// stays within 2× that of the same flight without it, on three textures.
#[test]
fn moving_object_keeps_the_error_within_twice_the_static_scene() {
    let mut textures = Textures(HashMap::new());
    for texture in [TextureKind::Fine, TextureKind::Coarse, TextureKind::Grass] {
        let case = Case {
            texture,
            fps: 30.0,
            height0_m: 2.0,
            divergence_per_s: -0.3,
            blur_px: 1.0,
        };
        let frames = 61;
        let ground = textures.get(texture, 3);
        let static_frames = render(ground, &case, None, frames);
        let moving_frames = render(ground, &case, Some(&moving_band(&case)), frames);
        let truth = case.divergence_per_s;
        let config = PipelineConfig::default();
        let still = evaluate(&static_frames, case.fps, truth, config);
        let moving = evaluate(&moving_frames, case.fps, truth, config);
        let before = evaluate(
            &moving_frames,
            case.fps,
            truth,
            PipelineConfig::unfiltered(),
        );
        eprintln!(
            "{}: static {:.4}, moving object {:.4} ({:.0} % measured), before {:.4}",
            texture.name(),
            still.rms_per_s,
            moving.rms_per_s,
            100.0 * moving.measured,
            before.rms_per_s
        );
        assert!(
            still.measured > 0.95 && moving.measured > 0.9,
            "{texture:?}"
        );
        assert!(
            moving.rms_per_s <= 2.0 * still.rms_per_s,
            "{texture:?}: {} vs static {}",
            moving.rms_per_s,
            still.rms_per_s
        );
    }
}

/// Each change alone, on the noise-limited textures and the fine one
/// (the attribution in `docs/benchmarks.md`).
#[test]
#[ignore = "slow: run with -- --ignored --nocapture"]
fn attribution_table() {
    let mut textures = Textures(HashMap::new());
    let before = PipelineConfig::unfiltered();
    let variants = [
        ("before", before),
        (
            "pre-smoothing [1 2 1] only",
            PipelineConfig {
                presmoothing: Presmoothing::Binomial3,
                ..before
            },
        ),
        (
            "pre-smoothing [1 4 6 4 1] only",
            PipelineConfig {
                presmoothing: Presmoothing::Binomial5,
                ..before
            },
        ),
        (
            "consistency only",
            PipelineConfig {
                consistency: Some(ConsistencyConfig::default()),
                ..before
            },
        ),
        (
            "interpolation correction only",
            PipelineConfig {
                lk: LkConfig {
                    interpolation_correction: true,
                    ..before.lk
                },
                ..before
            },
        ),
        ("after (default)", PipelineConfig::default()),
    ];
    let cases: Vec<Case> = table_cases()
        .into_iter()
        .filter(|c| c.divergence_per_s == -0.2 || c.divergence_per_s == -0.05)
        .filter(|c| c.height0_m != 5.0)
        .collect();
    println!("| texture | blur | variant | median RMS | RMS over all |");
    println!("| --- | --- | --- | --- | --- |");
    for texture in TextureKind::ALL {
        for blur_px in [0.0, 1.0] {
            let selected: Vec<&Case> = cases
                .iter()
                .filter(|c| c.texture == texture && c.blur_px == blur_px)
                .collect();
            let sequences: Vec<Vec<Vec<u8>>> = selected
                .iter()
                .map(|case| render(textures.get(texture, 1), case, None, FRAMES))
                .collect();
            for (name, config) in variants {
                let mut rms: Vec<f64> = selected
                    .iter()
                    .zip(&sequences)
                    .map(|(case, frames)| {
                        evaluate(frames, case.fps, case.divergence_per_s, config).rms_per_s
                    })
                    .filter(|r| r.is_finite())
                    .collect();
                let all = (rms.iter().map(|r| r * r).sum::<f64>() / rms.len() as f64).sqrt();
                rms.sort_by(f64::total_cmp);
                println!(
                    "| {} | {} | {name} | {:.4} | {all:.4} |",
                    texture.name(),
                    if blur_px > 0.0 { "σ 1 px" } else { "sharp" },
                    rms.get(rms.len() / 2).copied().unwrap_or(f64::NAN),
                );
            }
        }
    }
}

/// Bounds on a held-out seed (the table uses seed 1): per texture, sharp
/// and blurred, the error after the changes, and the predicted standard
/// error tracking the measured one.
#[test]
fn bounds_on_held_out_ground() {
    let mut textures = Textures(HashMap::new());
    let case = |texture, blur_px, fps, height0_m, divergence_per_s| Case {
        texture,
        fps,
        height0_m,
        divergence_per_s,
        blur_px,
    };
    use TextureKind::{Checker, Coarse, Fine, Grass, LowContrast, Sand, Tiles};
    // (case, bound on the RMS error after, 1/s)
    let cases = [
        (case(Fine, 0.0, 30.0, 1.0, -0.2), 0.004),
        (case(Fine, 1.0, 60.0, 0.3, -0.05), 0.004),
        (case(Coarse, 0.0, 60.0, 1.0, -0.05), 0.005),
        (case(Coarse, 1.0, 30.0, 5.0, -0.5), 0.008),
        (case(Grass, 0.0, 30.0, 1.0, -0.05), 0.005),
        (case(Grass, 1.0, 60.0, 5.0, -0.2), 0.008),
        (case(Checker, 0.0, 30.0, 1.0, -0.2), 0.012),
        (case(Checker, 1.0, 30.0, 0.3, -0.5), 0.012),
        (case(LowContrast, 0.0, 30.0, 1.0, -0.2), 0.010),
        (case(LowContrast, 1.0, 60.0, 1.0, -0.05), 0.012),
        (case(Sand, 0.0, 30.0, 1.0, -0.2), 0.008),
        (case(Sand, 1.0, 60.0, 0.3, -0.2), 0.010),
        (case(Tiles, 0.0, 60.0, 1.0, -0.2), 0.03),
        (case(Tiles, 1.0, 60.0, 1.0, -0.05), 0.03),
    ];
    let mut rows = Vec::new();
    for (case, bound) in cases {
        let frames = render(textures.get(case.texture, 2), &case, None, FRAMES);
        let truth = case.divergence_per_s;
        let before = evaluate(&frames, case.fps, truth, PipelineConfig::unfiltered());
        let after = evaluate(&frames, case.fps, truth, PipelineConfig::default());
        eprintln!(
            "{case:?}: before {:.4} ({:.0} %), after {:.4} ({:.0} %), predicted σ {:.4}",
            before.rms_per_s,
            100.0 * before.measured,
            after.rms_per_s,
            100.0 * after.measured,
            after.uncertainty_per_s
        );
        assert!(after.measured >= 0.8, "{case:?}: {after:?}");
        assert!(after.rms_per_s < bound, "{case:?}: {after:?}");
        rows.push((after.rms_per_s, after.uncertainty_per_s));
    }
    // The predicted standard error ranks the cases as the measured error
    // does (Spearman ρ) and is within a factor 3 of it on most of them.
    let rank = |values: Vec<f64>| {
        let mut order: Vec<usize> = (0..values.len()).collect();
        order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
        let mut ranks = vec![0.0; values.len()];
        for (r, &index) in order.iter().enumerate() {
            ranks[index] = r as f64;
        }
        ranks
    };
    let measured = rank(rows.iter().map(|r| r.0).collect());
    let predicted = rank(rows.iter().map(|r| r.1).collect());
    let n = rows.len() as f64;
    let d2: f64 = measured
        .iter()
        .zip(&predicted)
        .map(|(a, b)| (a - b).powi(2))
        .sum();
    let spearman = 1.0 - 6.0 * d2 / (n * (n * n - 1.0));
    let within = rows
        .iter()
        .filter(|(rms, sigma)| rms / sigma < 3.0 && sigma / rms < 3.0)
        .count();
    eprintln!("Spearman ρ(predicted σ, RMS error) = {spearman:.2}; within 3×: {within} of {n}");
    assert!(spearman > 0.5, "{spearman}");
    assert!(within as f64 >= 0.7 * n, "{within}");
}

/// Mean tracking error (px) along x of the default FAST corners of a level
/// frame over `texture` from `height_m`, into the same view shifted by
/// `shift_px` to the right, with `config`.
fn shift_error(
    texture: &Texture,
    height_m: f64,
    blur_px: f64,
    shift_px: f64,
    config: LkConfig,
) -> f64 {
    use looming_vision::{FastConfig, FastDetector, LkTracker, Pyramid};
    let camera = PinholeCamera::default();
    let options = RenderOptions {
        blur_sigma_px: blur_px,
        ..RenderOptions::default()
    };
    let mut renderer = Renderer::new(camera, options).unwrap();
    let pose = CameraPose {
        y_m: 0.3,
        ..CameraPose::at_height(height_m)
    };
    // The camera moving left by `shift_px` pixels' footprint: the image
    // moves right.
    let shifted = CameraPose {
        x_m: -shift_px * camera.pixel_footprint_m(height_m),
        ..pose
    };
    let mut frames = [
        vec![0u8; camera.pixel_count()],
        vec![0u8; camera.pixel_count()],
    ];
    for (k, (frame, pose)) in frames.iter_mut().zip([pose, shifted]).enumerate() {
        renderer
            .render(texture, pose, 0.0, k as u64, frame)
            .unwrap();
    }
    let images = frames
        .each_ref()
        .map(|f| GrayImage::from_slice(f, camera.width_px, camera.height_px).unwrap());
    let mut pyramids = [Pyramid::new(), Pyramid::new()];
    for (pyramid, image) in pyramids.iter_mut().zip(images) {
        pyramid.build(image, config.levels);
    }
    let mut detector = FastDetector::new(FastConfig {
        max_corners: 200,
        ..FastConfig::default()
    })
    .unwrap();
    let points: Vec<[f32; 2]> = detector
        .detect(images[0])
        .iter()
        .map(|c| [c.x as f32, c.y as f32])
        .collect();
    let mut tracks = Vec::new();
    LkTracker::new(config)
        .unwrap()
        .track(&pyramids[0], &pyramids[1], points, &mut tracks);
    let errors: Vec<f64> = tracks
        .iter()
        .filter(|t| t.is_tracked())
        .map(|t| f64::from(t.to[0] - t.from[0]) - shift_px)
        .collect();
    errors.iter().sum::<f64>() / errors.len() as f64
}

/// The tracker's error on a sub-pixel shift, per fraction of a pixel, with
/// and without the interpolation correction (`docs/accuracy.md`).
#[test]
#[ignore = "slow: run with -- --ignored --nocapture"]
fn interpolation_bias_table() {
    let mut textures = Textures(HashMap::new());
    let plain = LkConfig {
        interpolation_correction: false,
        ..LkConfig::default()
    };
    let shifts = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9];
    let header: Vec<String> = shifts.iter().map(|s| format!("{s} px")).collect();
    println!(
        "| texture | Z (m) | blur | tracker | {} |",
        header.join(" | ")
    );
    println!("| --- | --- | --- | --- |{}", " --- |".repeat(shifts.len()));
    for texture in [TextureKind::Fine, TextureKind::Sand, TextureKind::Grass] {
        for height_m in [0.3, 1.0, 5.0] {
            for blur_px in [0.0, 1.0] {
                for (name, config) in [("plain", plain), ("corrected", LkConfig::default())] {
                    let ground = textures.get(texture, 1);
                    let cells: Vec<String> = shifts
                        .iter()
                        .map(|&s| {
                            format!("{:+.4}", shift_error(ground, height_m, blur_px, s, config))
                        })
                        .collect();
                    println!(
                        "| {} | {height_m} | {} | {name} | {} |",
                        texture.name(),
                        if blur_px > 0.0 { "σ 1 px" } else { "sharp" },
                        cells.join(" | ")
                    );
                }
            }
        }
    }
}
