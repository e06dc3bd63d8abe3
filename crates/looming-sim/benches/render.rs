//! Renderer speed: one 320×240 frame of the default camera over the fine
//! texture, low (magnified texels) and high (mip-mapped, two levels
//! blended), with and without 2×2 supersampling, blur and noise; and tilted
//! (roll 5°, pitch −4°: a ray–plane intersection per pixel) against the
//! level view from the same height. Baseline in the same run: filling the
//! frame buffer with `fill`, i.e. the cost of touching every output byte
//! once.
#![allow(missing_docs, clippy::unwrap_used)]

use criterion::{Criterion, black_box, criterion_group, criterion_main};
use looming_sim::attitude::Attitude;
use looming_sim::camera::{
    CameraPose, PinholeCamera, RenderOptions, Renderer, Texture, TextureKind,
};

fn bench_render(c: &mut Criterion) {
    let texture = Texture::procedural(TextureKind::Fine, 2048, 4.0, 1).unwrap();
    let camera = PinholeCamera::default();
    let mut frame = vec![0u8; camera.pixel_count()];
    let mut group = c.benchmark_group("render_320x240");
    group.bench_function("baseline_fill", |b| {
        let mut value = 0u8;
        b.iter(|| {
            value = value.wrapping_add(1);
            frame.fill(black_box(value));
            black_box(&frame);
        });
    });
    let cases = [
        ("plain_0.5m", RenderOptions::default(), 0.5),
        ("plain_20m", RenderOptions::default(), 20.0),
        (
            "supersample2_20m",
            RenderOptions {
                supersampling: 2,
                ..RenderOptions::default()
            },
            20.0,
        ),
        (
            "blur1_20m",
            RenderOptions {
                blur_sigma_px: 1.0,
                ..RenderOptions::default()
            },
            20.0,
        ),
        (
            "noise3_20m",
            RenderOptions {
                noise_std_gray: 3.0,
                ..RenderOptions::default()
            },
            20.0,
        ),
        (
            "blur1_noise3_20m",
            RenderOptions {
                blur_sigma_px: 1.0,
                noise_std_gray: 3.0,
                ..RenderOptions::default()
            },
            20.0,
        ),
    ];
    for (name, options, height_m) in cases {
        let mut renderer = Renderer::new(camera, options).unwrap();
        let mut frame_index = 0u64;
        group.bench_function(name, |b| {
            b.iter(|| {
                frame_index += 1;
                renderer
                    .render(
                        &texture,
                        CameraPose::at_height(black_box(height_m)),
                        0.0,
                        frame_index,
                        &mut frame,
                    )
                    .unwrap();
                black_box(&frame);
            });
        });
    }
    let mut renderer = Renderer::new(camera, RenderOptions::default()).unwrap();
    let tilt = Attitude {
        roll_rad: 5f64.to_radians(),
        pitch_rad: -4f64.to_radians(),
        yaw_rad: 0.0,
    };
    for (name, attitude) in [("level_2m", Attitude::LEVEL), ("tilted_2m", tilt)] {
        let pose = CameraPose {
            attitude,
            ..CameraPose::at_height(2.0)
        };
        group.bench_function(name, |b| {
            b.iter(|| {
                renderer
                    .render(&texture, black_box(pose), 0.0, 0, &mut frame)
                    .unwrap();
                black_box(&frame);
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
