//! `Pipeline::process` and `process_rotated` on frames of arbitrary size,
//! stride, pixels and times, with arbitrary settings within what
//! `PipelineConfig::validate` accepts or refuses: an error or a
//! measurement, never a panic, and the buffers reused across frames.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use looming_vision::{CameraModel, FrameRotation, GrayImage, Pipeline, PipelineConfig, Rotation3};

#[derive(Debug, Arbitrary)]
struct Input {
    width: u8,
    height: u8,
    stride_extra: u8,
    window_size: u8,
    levels: u8,
    max_corners: u8,
    rotated: bool,
    rotation: [f32; 3],
    times_s: [f64; 3],
    pixels: Vec<u8>,
}

fuzz_target!(|input: Input| {
    let width = usize::from(input.width);
    let height = usize::from(input.height);
    let stride = width + usize::from(input.stride_extra % 8);
    let mut config = PipelineConfig::default();
    config.lk.window_size = usize::from(input.window_size % 32);
    config.lk.levels = usize::from(input.levels % 8);
    config.fast.max_corners = usize::from(input.max_corners);
    if input.rotated {
        config.camera = CameraModel::from_hfov(width.max(1), height.max(1), 1.0).ok();
    }
    let Ok(mut pipeline) = Pipeline::new(config) else { return };
    // Three frames cut from the bytes (repeated when short).
    let needed = stride * height.max(1);
    if input.pixels.is_empty() {
        return;
    }
    for (index, t_s) in input.times_s.iter().enumerate() {
        let frame: Vec<u8> = input
            .pixels
            .iter()
            .cycle()
            .skip(index * 7)
            .take(needed)
            .copied()
            .collect();
        let Ok(image) = GrayImage::new(&frame, width, height, stride) else { return };
        let _ = if input.rotated {
            let [x, y, z] = input.rotation.map(f64::from);
            let rotation = FrameRotation {
                attitude: Some(Rotation3::from_roll_pitch(x, y)),
                since_previous: Some(Rotation3::from_rotation_vector([x, y, z])),
            };
            pipeline.process_rotated(image, *t_s, &rotation)
        } else {
            pipeline.process(image, *t_s)
        };
    }
});
