//! Drives the extern functions as a C caller would: null pointers, bad
//! frames, non-increasing times, and agreement with the Rust types they
//! wrap (bit for bit) on synthetic ground truth.
//!
//! SAFETY (whole file): every handle passed comes from its `_new` and is
//! freed once by a guard's `Drop`; every pixel pointer covers the frame's
//! `(H − 1)·stride + W` bytes (asserted in `Handle::process`); every output
//! pointer is a live local.
#![allow(unsafe_code, clippy::undocumented_unsafe_blocks, clippy::panic)]

use std::ptr;

use looming_core::estimation::{Covariance2, DivergenceEkf, EkfConfig, StateAndCovariance};
use looming_ffi::*;
use looming_vision::synthetic::{Texture, render};
use looming_vision::{GrayBuffer, Pipeline, PipelineConfig};
use proptest::prelude::*;

const W: u32 = 160;
const H: u32 = 120;

/// A descent at constant divergence −0.3 1/s, 30 frames per second, with
/// a slow drift: `count` frames and their times.
fn approach(seed: u64, count: usize) -> Vec<(f64, GrayBuffer)> {
    let texture = Texture::new(seed);
    (0..count)
        .map(|k| {
            let t_s = k as f64 / 30.0;
            let scale = (0.3 * t_s).exp(); // Z0 / Z(t) for D = −0.3
            let shift = [0.2 * k as f64, -0.1 * k as f64];
            (t_s, render(&texture, W as usize, H as usize, scale, shift))
        })
        .collect()
}

/// A pipeline handle, freed on drop (also when an assertion fails).
struct Handle(*mut LoomingPipeline);

impl Handle {
    fn new() -> Self {
        let pipeline = looming_pipeline_new();
        assert!(!pipeline.is_null());
        Self(pipeline)
    }

    fn process(&self, pixels: &[u8], stride: usize, t_s: f64, out: &mut LoomingMeasurement) -> i32 {
        assert!(pixels.len() >= (H as usize - 1) * stride + W as usize);
        unsafe { looming_pipeline_process(self.0, pixels.as_ptr(), W, H, stride, t_s, out) }
    }
}

impl Drop for Handle {
    fn drop(&mut self) {
        unsafe { looming_pipeline_free(self.0) };
    }
}

#[test]
fn pipeline_agrees_with_the_rust_pipeline_bit_for_bit() {
    let frames = approach(5, 12);
    let handle = Handle::new();
    let mut rust = Pipeline::new(PipelineConfig::default()).unwrap_or_else(|e| panic!("{e}"));
    let mut measured = 0;
    for (t_s, frame) in &frames {
        let mut out = LoomingMeasurement::default();
        assert_eq!(
            handle.process(frame.as_slice(), W as usize, *t_s, &mut out),
            LOOMING_OK
        );
        let expected = rust
            .process(frame.view(), *t_s)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(out.t_s.to_bits(), expected.t_s.to_bits());
        assert_eq!(out.dt_s.to_bits(), expected.dt_s.to_bits());
        match expected.divergence_per_s {
            Some(d) => {
                assert_eq!(out.divergence_per_s.to_bits(), d.to_bits());
                assert_eq!(out.quality, LOOMING_QUALITY_GOOD);
                measured += 1;
            }
            None => assert!(out.divergence_per_s.is_nan()),
        }
        assert_eq!(out.corners as usize, expected.corners);
        assert_eq!(out.tracked as usize, expected.tracked);
    }
    assert_eq!(measured, frames.len() - 1);
}

#[test]
fn a_padded_stride_reads_the_same_pixels() {
    let frames = approach(9, 4);
    let stride = W as usize + 13;
    let (packed, padded) = (Handle::new(), Handle::new());
    for (t_s, frame) in &frames {
        let mut rows = vec![0xAAu8; stride * H as usize];
        for (y, row) in frame.as_slice().chunks_exact(W as usize).enumerate() {
            rows[y * stride..y * stride + W as usize].copy_from_slice(row);
        }
        let (mut a, mut b) = (LoomingMeasurement::default(), LoomingMeasurement::default());
        assert_eq!(
            packed.process(frame.as_slice(), W as usize, *t_s, &mut a),
            LOOMING_OK
        );
        // Only (H − 1)·stride + W bytes may be read: pass exactly those.
        let span = (H as usize - 1) * stride + W as usize;
        assert_eq!(
            padded.process(&rows[..span], stride, *t_s, &mut b),
            LOOMING_OK
        );
        assert_eq!(a.divergence_per_s.to_bits(), b.divergence_per_s.to_bits());
        assert_eq!(
            (a.corners, a.tracked, a.quality),
            (b.corners, b.tracked, b.quality)
        );
    }
}

#[test]
fn null_pointers_are_refused() {
    let frames = approach(1, 1);
    let pixels = frames[0].1.as_slice();
    let handle = Handle::new();
    let mut out = LoomingMeasurement::default();
    unsafe {
        let null_handle = ptr::null_mut();
        let status = looming_pipeline_process(
            null_handle,
            pixels.as_ptr(),
            W,
            H,
            W as usize,
            0.0,
            &mut out,
        );
        assert_eq!(status, LOOMING_ERR_NULL_POINTER);
        let status =
            looming_pipeline_process(handle.0, ptr::null(), W, H, W as usize, 0.0, &mut out);
        assert_eq!(status, LOOMING_ERR_NULL_POINTER);
        let status = looming_pipeline_process(
            handle.0,
            pixels.as_ptr(),
            W,
            H,
            W as usize,
            0.0,
            ptr::null_mut(),
        );
        assert_eq!(status, LOOMING_ERR_NULL_POINTER);
        assert_eq!(
            looming_pipeline_reset(ptr::null_mut()),
            LOOMING_ERR_NULL_POINTER
        );
        looming_pipeline_free(ptr::null_mut()); // allowed, does nothing
        let mut estimate = LoomingEkfEstimate::default();
        assert_eq!(
            looming_ekf_step(ptr::null_mut(), 0.0, 0.0, 0.0, &mut estimate),
            LOOMING_ERR_NULL_POINTER
        );
        let ekf = looming_ekf_new(ptr::null(), 2.0, 0.0, 1.0, 1.0);
        assert!(!ekf.is_null());
        assert_eq!(
            looming_ekf_step(ekf, 0.0, 0.0, 0.0, ptr::null_mut()),
            LOOMING_ERR_NULL_POINTER
        );
        looming_ekf_free(ekf);
        looming_ekf_free(ptr::null_mut());
        assert_eq!(
            looming_ekf_config_default(ptr::null_mut()),
            LOOMING_ERR_NULL_POINTER
        );
    }
    // Refused calls left `out` unwritten.
    assert!(out.t_s.is_nan());
}

#[test]
fn bad_frames_and_times_are_refused_and_leave_the_pipeline_unchanged() {
    let frames = approach(3, 3);
    let handle = Handle::new();
    let mut out = LoomingMeasurement::default();
    let pixels = frames[0].1.as_slice();
    unsafe {
        for (width, height, stride) in [
            (0, H, W as usize),
            (W, 0, W as usize),
            (W, H, W as usize - 1),
        ] {
            let status = looming_pipeline_process(
                handle.0,
                pixels.as_ptr(),
                width,
                height,
                stride,
                0.0,
                &mut out,
            );
            assert_eq!(
                status, LOOMING_ERR_BAD_FRAME,
                "{width}×{height} stride {stride}"
            );
        }
        // A stride so large that the frame's span overflows.
        let status = looming_pipeline_process(
            handle.0,
            pixels.as_ptr(),
            W,
            H,
            usize::MAX / 2,
            0.0,
            &mut out,
        );
        assert_eq!(status, LOOMING_ERR_BAD_FRAME);
    }
    assert!(out.t_s.is_nan());
    assert_eq!(
        handle.process(pixels, W as usize, f64::NAN, &mut out),
        LOOMING_ERR_INVALID_ARGUMENT
    );
    assert_eq!(
        handle.process(pixels, W as usize, f64::INFINITY, &mut out),
        LOOMING_ERR_INVALID_ARGUMENT
    );
    assert_eq!(
        handle.process(pixels, W as usize, 1.0, &mut out),
        LOOMING_OK
    );
    assert_eq!(out.quality, LOOMING_QUALITY_FIRST_FRAME);
    let next = frames[1].1.as_slice();
    assert_eq!(
        handle.process(next, W as usize, 1.0, &mut out),
        LOOMING_ERR_NON_INCREASING_TIME
    );
    assert_eq!(
        handle.process(next, W as usize, 0.5, &mut out),
        LOOMING_ERR_NON_INCREASING_TIME
    );
    // A smaller frame in the same sequence.
    let status = unsafe {
        looming_pipeline_process(
            handle.0,
            next.as_ptr(),
            W / 2,
            H / 2,
            W as usize,
            2.0,
            &mut out,
        )
    };
    assert_eq!(status, LOOMING_ERR_BAD_FRAME);
    // The refused calls changed nothing: the next good frame is measured
    // against the first one, 1/30 s later.
    assert_eq!(
        handle.process(next, W as usize, 1.0 + 1.0 / 30.0, &mut out),
        LOOMING_OK
    );
    assert_eq!(out.quality, LOOMING_QUALITY_GOOD);
    assert!((out.dt_s - 1.0 / 30.0).abs() < 1e-12);
    assert!(
        (out.divergence_per_s + 0.3).abs() < 0.05,
        "{}",
        out.divergence_per_s
    );
    // After a reset, any size and time start a new sequence.
    assert_eq!(unsafe { looming_pipeline_reset(handle.0) }, LOOMING_OK);
    assert_eq!(handle.process(next, W as usize, 0.0, &mut out), LOOMING_OK);
    assert_eq!(out.quality, LOOMING_QUALITY_FIRST_FRAME);
}

#[test]
fn blank_frames_give_nan_not_errors() {
    let blank = vec![128u8; (W * H) as usize];
    let handle = Handle::new();
    let mut out = LoomingMeasurement::default();
    for k in 0..4 {
        assert_eq!(
            handle.process(&blank, W as usize, f64::from(k) * 0.1, &mut out),
            LOOMING_OK
        );
        assert!(out.divergence_per_s.is_nan());
    }
    assert_eq!(out.quality, LOOMING_QUALITY_TEXTURELESS);
}

/// An EKF handle, freed on drop.
struct Ekf(*mut LoomingEkf);

impl Drop for Ekf {
    fn drop(&mut self) {
        unsafe { looming_ekf_free(self.0) };
    }
}

#[test]
fn ekf_refuses_bad_settings() {
    let mut config = LoomingEkfConfig::default();
    assert_eq!(
        unsafe { looming_ekf_config_default(&mut config) },
        LOOMING_OK
    );
    assert!(config.height_floor_m.is_nan());
    let new = |config: &LoomingEkfConfig, h0: f64, var_h: f64| unsafe {
        looming_ekf_new(config, h0, 0.0, var_h, 1.0)
    };
    assert!(new(&config, 0.0, 1.0).is_null());
    assert!(new(&config, f64::NAN, 1.0).is_null());
    assert!(new(&config, 2.0, -1.0).is_null());
    let bad_r = LoomingEkfConfig {
        divergence_noise_var: 0.0,
        ..config
    };
    assert!(new(&bad_r, 2.0, 1.0).is_null());
    let bad_floor = LoomingEkfConfig {
        height_floor_m: -0.1,
        ..config
    };
    assert!(new(&bad_floor, 2.0, 1.0).is_null());
    let ekf = Ekf(new(&config, 2.0, 1.0));
    assert!(!ekf.0.is_null());
    let mut out = LoomingEkfEstimate::default();
    unsafe {
        assert_eq!(
            looming_ekf_step(ekf.0, f64::NAN, 0.0, -0.1, &mut out),
            LOOMING_ERR_INVALID_ARGUMENT
        );
        assert_eq!(
            looming_ekf_step(ekf.0, 0.0, f64::INFINITY, -0.1, &mut out),
            LOOMING_ERR_INVALID_ARGUMENT
        );
        assert_eq!(
            looming_ekf_step(ekf.0, 0.0, 0.0, f64::INFINITY, &mut out),
            LOOMING_ERR_INVALID_ARGUMENT
        );
        assert!(out.t_s.is_nan());
        assert_eq!(
            looming_ekf_step(ekf.0, 1.0, 0.0, -0.1, &mut out),
            LOOMING_OK
        );
        assert_eq!(
            looming_ekf_step(ekf.0, 1.0, 0.0, -0.1, &mut out),
            LOOMING_ERR_NON_INCREASING_TIME
        );
        // A hard descent the height cannot follow: predicted height ≤ 0.
        assert_eq!(
            looming_ekf_step(ekf.0, 1.1, -1e6, f64::NAN, &mut out),
            LOOMING_OK
        );
        assert_eq!(
            looming_ekf_step(ekf.0, 2.1, 0.0, f64::NAN, &mut out),
            LOOMING_ERR_ESTIMATE_DIVERGED
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// The C EKF is `DivergenceEkf::step` row by row (the `looming
    /// estimate --filter ekf` loop), bit for bit, NaN meaning no
    /// measurement, for any log of increasing times.
    #[test]
    fn ekf_agrees_with_the_core_filter_bit_for_bit(
        rows in prop::collection::vec((0.001f64..0.2, -2.0f64..2.0, prop::option::of(-1.0f64..0.5)), 1..60),
        height0_m in 0.5f64..10.0,
        velocity0_mps in -2.0f64..2.0,
    ) {
        let config = LoomingEkfConfig::default();
        let ekf = Ekf(unsafe { looming_ekf_new(&config, height0_m, velocity0_mps, 4.0, 1.0) });
        prop_assert!(!ekf.0.is_null());
        let initial = StateAndCovariance {
            height_m: height0_m,
            velocity_mps: velocity0_mps,
            covariance: Covariance2::diagonal(4.0, 1.0),
        };
        let mut core = DivergenceEkf::new(EkfConfig::default(), initial).map_err(|e| TestCaseError::fail(e.to_string()))?;
        let mut t_s = 0.0;
        for (dt_s, accel_mps2, divergence_per_s) in rows {
            t_s += dt_s;
            let mut out = LoomingEkfEstimate::default();
            let status = unsafe { looming_ekf_step(ekf.0, t_s, accel_mps2, divergence_per_s.unwrap_or(f64::NAN), &mut out) };
            match core.step(t_s, divergence_per_s) {
                Ok(step) => {
                    core.hold_input(accel_mps2).map_err(|e| TestCaseError::fail(e.to_string()))?;
                    prop_assert_eq!(status, LOOMING_OK);
                    let s = step.state;
                    prop_assert_eq!(out.t_s.to_bits(), t_s.to_bits());
                    prop_assert_eq!(out.height_m.to_bits(), s.height_m.to_bits());
                    prop_assert_eq!(out.velocity_mps.to_bits(), s.velocity_mps.to_bits());
                    prop_assert_eq!(out.var_height.to_bits(), s.covariance.var_height.to_bits());
                    prop_assert_eq!(out.cov_height_velocity.to_bits(), s.covariance.cov_height_velocity.to_bits());
                    prop_assert_eq!(out.var_velocity.to_bits(), s.covariance.var_velocity.to_bits());
                    prop_assert_eq!(out.innovation_per_s.to_bits(), step.innovation_per_s.unwrap_or(f64::NAN).to_bits());
                    prop_assert_eq!(out.innovation_var.to_bits(), step.innovation_var.unwrap_or(f64::NAN).to_bits());
                }
                Err(_) => {
                    prop_assert_eq!(status, LOOMING_ERR_ESTIMATE_DIVERGED);
                    break;
                }
            }
        }
    }
}
