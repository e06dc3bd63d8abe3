//! [`Pipeline::process`] and [`Pipeline::process_rotated`] on three frames
//! of arbitrary width, height, stride, pixels and times, with arbitrary
//! settings (valid or not: [`Pipeline::new`] must refuse what it cannot
//! run), the buffers reused from frame to frame.
//!
//! The bytes decode field by field ([`ByteReader`]): width and height
//! (`u16` each, taken modulo 400 px, so 0 too), the stride's extra bytes,
//! LK window, pyramid levels, FAST's corner count and threshold, minimum
//! corners and tracks, a flag byte, the estimator's choice, a rotation
//! vector (3 × `f32`, rad) and three frame times (3 × `f64`, s); the rest
//! are the pixels, repeated to fill each frame and shifted by 7 bytes from
//! one frame to the next. Flags: bit 0 `process_rotated` with a camera
//! model, bit 1 the raw times (else 0, dt, 2 dt with dt from the first
//! time's low byte), bit 2 pre-smoothing, bit 3 no consistency check, bit
//! 4 the third frame transposed in size, bit 5 no adaptive threshold.

use looming_vision::divergence::{FlowFitConfig, PairsConfig};
use looming_vision::{
    CameraModel, DivergenceMethod, FrameRotation, GrayImage, Pipeline, PipelineConfig,
    Presmoothing, Rotation3,
};

use crate::bytes::ByteReader;

/// Largest frame side generated (pixels): real frames are 320×240 or so.
const MAX_SIDE_PX: u16 = 400;

/// Runs one input (see the module doc).
pub fn run(data: &[u8]) {
    let mut reader = ByteReader::new(data);
    let width = usize::from(reader.u16() % MAX_SIDE_PX);
    let height = usize::from(reader.u16() % MAX_SIDE_PX);
    let stride_extra = usize::from(reader.u8() % 8);
    let mut config = PipelineConfig::default();
    config.lk.window_size = usize::from(reader.u8() % 32);
    config.lk.levels = usize::from(reader.u8() % 8);
    config.fast.max_corners = usize::from(reader.u8());
    config.fast.threshold = reader.u8();
    config.min_corners = usize::from(reader.u8() % 64);
    config.min_tracks = usize::from(reader.u8() % 64);
    let flags = reader.u8();
    config.divergence = match reader.u8() % 3 {
        0 => DivergenceMethod::default(),
        1 => DivergenceMethod::PairsMean(PairsConfig::default()),
        _ => DivergenceMethod::FlowFit(FlowFitConfig::default()),
    };
    let rotated = flags & 1 != 0;
    if rotated {
        config.camera = CameraModel::from_hfov(width.max(1), height.max(1), 1.0).ok();
    }
    if flags & 4 != 0 {
        config.presmoothing = Presmoothing::Binomial3;
    }
    if flags & 8 != 0 {
        config.consistency = None;
    }
    if flags & 32 != 0 {
        config.fast.adaptive = None;
    }
    let rotation = [reader.f32(), reader.f32(), reader.f32()].map(f64::from);
    let raw_times_s = [reader.f64(), reader.f64(), reader.f64()];
    let dt_s = f64::from((raw_times_s[0].to_bits() & 0xff) as u8) / 1000.0 + 0.001;
    let pixels = reader.rest();
    let Ok(mut pipeline) = Pipeline::new(config) else {
        return;
    };
    if pixels.is_empty() {
        return;
    }
    let mut frame = Vec::new();
    for (index, raw_t_s) in raw_times_s.iter().enumerate() {
        let (w, h) = if index == 2 && flags & 16 != 0 {
            (height, width)
        } else {
            (width, height)
        };
        let stride = w + stride_extra;
        frame.clear();
        frame.extend(
            pixels
                .iter()
                .cycle()
                .skip(index * 7)
                .take(stride * h.max(1)),
        );
        let Ok(image) = GrayImage::new(&frame, w, h, stride) else {
            return;
        };
        let t_s = if flags & 2 != 0 {
            *raw_t_s
        } else {
            dt_s * index as f64
        };
        let _ = if rotated {
            let [x, y, z] = rotation;
            let frame_rotation = FrameRotation {
                attitude: Some(Rotation3::from_roll_pitch(x, y)),
                since_previous: Some(Rotation3::from_rotation_vector([x, y, z])),
            };
            pipeline.process_rotated(image, t_s, &frame_rotation)
        } else {
            pipeline.process(image, t_s)
        };
    }
}
