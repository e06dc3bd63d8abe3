//! Derotation and tilt correction on exact synthetic flights.
//!
//! A camera descends at constant divergence (`Z = 2 m · e^(−0.3 t)`, so
//! `D = −0.3 1/s`) over textured ground at 30 frames per second while
//! drifting sideways at 0.3 m/s, either level or with its attitude wobbling
//! ±5° (roll at 1.3 Hz, pitch at 0.9 Hz), rendered exactly by
//! [`render_pose_into`]. The per-pair truth is `(1 − Z_prev / Z_curr) / dt`,
//! what every estimator returns for a pure scaling. With the attitude, the
//! corrected chain must stay within 2.5× of the level flight's RMS error on
//! the same texture; without any correction the wobble must hurt it badly.

#![allow(clippy::unwrap_used)]

use looming_vision::synthetic::{GroundPose, Texture, render_pose_into};
use looming_vision::{
    CameraModel, FrameRotation, GrayBuffer, Pipeline, PipelineConfig, Rotation3, VisionError,
};

const WIDTH: usize = 320;
const HEIGHT: usize = 240;
const FPS: f64 = 30.0;
const FRAMES: usize = 61;
const START_HEIGHT_M: f64 = 2.0;
const DIVERGENCE_PER_S: f64 = -0.3;
const DRIFT_MPS: f64 = 0.3;
const WOBBLE_RAD: f64 = 5.0 * core::f64::consts::PI / 180.0;

/// One rendered flight: frames, times, heights and attitudes.
struct Flight {
    frames: Vec<GrayBuffer>,
    times_s: Vec<f64>,
    heights_m: Vec<f64>,
    attitudes: Vec<Rotation3>,
}

fn attitude_at(t_s: f64, wobble: bool) -> Rotation3 {
    if !wobble {
        return Rotation3::identity();
    }
    let tau = core::f64::consts::TAU;
    Rotation3::from_roll_pitch(
        WOBBLE_RAD * (tau * 1.3 * t_s).sin(),
        WOBBLE_RAD * (tau * 0.9 * t_s + 0.5).sin(),
    )
}

fn fly(texture: &Texture, camera: &CameraModel, wobble: bool) -> Flight {
    let units_per_m = camera.focal_px / START_HEIGHT_M;
    let mut flight = Flight {
        frames: Vec::new(),
        times_s: Vec::new(),
        heights_m: Vec::new(),
        attitudes: Vec::new(),
    };
    for k in 0..FRAMES {
        let t_s = k as f64 / FPS;
        let pose = GroundPose {
            position_m: [DRIFT_MPS * t_s, 0.1 * DRIFT_MPS * t_s],
            height_m: START_HEIGHT_M * (DIVERGENCE_PER_S * t_s).exp(),
            attitude: attitude_at(t_s, wobble),
        };
        let mut frame = GrayBuffer::default();
        render_pose_into(
            texture,
            camera,
            WIDTH,
            HEIGHT,
            &pose,
            units_per_m,
            &mut frame,
        );
        flight.frames.push(frame);
        flight.times_s.push(t_s);
        flight.heights_m.push(pose.height_m);
        flight.attitudes.push(pose.attitude);
    }
    flight
}

/// How the rotation is handed to the pipeline.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Correction {
    /// `Pipeline::process`: pixels as they are.
    None,
    /// The attitude at every frame (tilt correction).
    Attitude,
    /// The exact rotation since the previous frame only (gyro).
    Rates,
    /// Both.
    Both,
}

/// RMS error (1/s) of the divergence over the flight and the number of
/// frame pairs measured.
fn rms_error(flight: &Flight, camera: &CameraModel, correction: Correction) -> (f64, usize) {
    let config = PipelineConfig {
        camera: Some(*camera),
        ..PipelineConfig::default()
    };
    let mut pipeline = Pipeline::new(config).unwrap();
    let (mut sum_sq, mut measured) = (0.0, 0);
    for k in 0..FRAMES {
        let (frame, t_s) = (flight.frames[k].view(), flight.times_s[k]);
        let since_previous = (k > 0).then(|| {
            flight.attitudes[k - 1]
                .transpose()
                .mul(&flight.attitudes[k])
        });
        let attitude = Some(flight.attitudes[k]);
        let m = match correction {
            Correction::None => pipeline.process(frame, t_s),
            Correction::Attitude => pipeline.process_rotated(
                frame,
                t_s,
                &FrameRotation {
                    attitude,
                    since_previous: None,
                },
            ),
            Correction::Rates => pipeline.process_rotated(
                frame,
                t_s,
                &FrameRotation {
                    attitude: None,
                    since_previous,
                },
            ),
            Correction::Both => pipeline.process_rotated(
                frame,
                t_s,
                &FrameRotation {
                    attitude,
                    since_previous,
                },
            ),
        }
        .unwrap();
        if k == 0 {
            continue;
        }
        let dt_s = t_s - flight.times_s[k - 1];
        let truth = (1.0 - flight.heights_m[k - 1] / flight.heights_m[k]) / dt_s;
        if let Some(d) = m.divergence_per_s {
            sum_sq += (d - truth) * (d - truth);
            measured += 1;
        }
    }
    ((sum_sq / measured.max(1) as f64).sqrt(), measured)
}

#[test]
fn tilt_correction_recovers_level_flight_accuracy_under_wobble_and_drift() {
    let camera = CameraModel::from_hfov(WIDTH, HEIGHT, 60f64.to_radians()).unwrap();
    for seed in [1, 5] {
        let texture = Texture::new(seed);
        let level = fly(&texture, &camera, false);
        let wobbling = fly(&texture, &camera, true);
        let (rms_level, measured_level) = rms_error(&level, &camera, Correction::None);
        let (rms_none, _) = rms_error(&wobbling, &camera, Correction::None);
        let (rms_attitude, measured) = rms_error(&wobbling, &camera, Correction::Attitude);
        let (rms_both, _) = rms_error(&wobbling, &camera, Correction::Both);
        let (rms_rates, _) = rms_error(&wobbling, &camera, Correction::Rates);
        eprintln!(
            "texture {seed}: RMS 1/s level {rms_level:.5}, wobble uncorrected {rms_none:.5}, \
             attitude {rms_attitude:.5}, attitude+rates {rms_both:.5}, rates only {rms_rates:.5}"
        );
        assert_eq!(measured_level, FRAMES - 1);
        assert_eq!(measured, FRAMES - 1, "a frame was lost");
        // Within 2.5× of level flight (measured 1.6× and 2.0×): level
        // flight moves the frame by nearly the same sub-pixel fraction
        // everywhere, which the tracker's interpolation correction made
        // 1.2–1.4× more accurate; the wobble's large, varied displacements
        // never had that bias (attitude-corrected 0.00085 and 0.00095 1/s,
        // against 0.00101 and 0.00086 without the correction).
        assert!(
            rms_attitude <= 2.5 * rms_level,
            "{rms_attitude} vs level {rms_level}"
        );
        assert!(
            rms_both <= 2.5 * rms_level,
            "{rms_both} vs level {rms_level}"
        );
        assert!(
            rms_none >= 5.0 * rms_level,
            "{rms_none} vs level {rms_level}"
        );
        // Rates alone remove the inter-frame rotation, not the tilt.
        assert!(rms_rates < rms_none, "{rms_rates} vs {rms_none}");
    }
}

/// Frames rendered through a distorting lens: with the model's
/// distortion, the corrected chain is as accurate as with a pinhole lens.
#[test]
fn distortion_is_removed_from_the_tracked_points() {
    let pinhole = CameraModel::from_hfov(WIDTH, HEIGHT, 60f64.to_radians()).unwrap();
    let lens = CameraModel {
        distortion: [-0.12, 0.02],
        ..pinhole
    };
    let texture = Texture::new(3);
    let (rms_pinhole, _) = rms_error(
        &fly(&texture, &pinhole, true),
        &pinhole,
        Correction::Attitude,
    );
    let distorted = fly(&texture, &lens, true);
    let (rms_lens, measured) = rms_error(&distorted, &lens, Correction::Attitude);
    let (rms_ignored, _) = rms_error(&distorted, &pinhole, Correction::Attitude);
    eprintln!(
        "distortion: RMS 1/s pinhole {rms_pinhole:.5}, modelled {rms_lens:.5}, ignored {rms_ignored:.5}"
    );
    assert_eq!(measured, FRAMES - 1);
    assert!(rms_lens <= 1.5 * rms_pinhole, "{rms_lens} vs {rms_pinhole}");
    assert!(rms_ignored > rms_lens, "{rms_ignored} vs {rms_lens}");
}

#[test]
fn rotation_needs_a_camera_model_that_fits_the_frame() {
    let texture = Texture::new(2);
    let camera = CameraModel::from_hfov(WIDTH, HEIGHT, 1.0).unwrap();
    let flight = fly(&texture, &camera, false);
    let frame = flight.frames[0].view();
    let rotation = FrameRotation::default();
    let mut pipeline = Pipeline::new(PipelineConfig::default()).unwrap();
    assert_eq!(
        pipeline.process_rotated(frame, 0.0, &rotation),
        Err(VisionError::MissingCameraModel)
    );
    let big = CameraModel::from_hfov(2 * WIDTH, 2 * HEIGHT, 1.0).unwrap();
    let mut pipeline = Pipeline::new(PipelineConfig {
        camera: Some(big),
        ..PipelineConfig::default()
    })
    .unwrap();
    assert!(matches!(
        pipeline.process_rotated(frame, 0.0, &rotation),
        Err(VisionError::CameraModelMismatch { .. })
    ));
    // Nothing was consumed: the same time is still accepted.
    let mut pipeline = Pipeline::new(PipelineConfig {
        camera: Some(camera),
        ..PipelineConfig::default()
    })
    .unwrap();
    pipeline.process_rotated(frame, 0.0, &rotation).unwrap();
}

/// A level camera with the identity attitude: the corrected chain gives
/// the plain chain's divergence (the virtual camera is the real one).
#[test]
fn identity_rotation_matches_the_plain_chain() {
    let texture = Texture::new(4);
    let camera = CameraModel::from_hfov(WIDTH, HEIGHT, 60f64.to_radians()).unwrap();
    let flight = fly(&texture, &camera, false);
    let config = PipelineConfig {
        camera: Some(camera),
        ..PipelineConfig::default()
    };
    let mut plain = Pipeline::new(config).unwrap();
    let mut rotated = Pipeline::new(config).unwrap();
    let level = FrameRotation {
        attitude: Some(Rotation3::identity()),
        since_previous: Some(Rotation3::identity()),
    };
    for k in 0..10 {
        let (frame, t_s) = (flight.frames[k].view(), flight.times_s[k]);
        let a = plain.process(frame, t_s).unwrap();
        let b = rotated.process_rotated(frame, t_s, &level).unwrap();
        assert_eq!(
            (a.corners, a.tracked, a.quality),
            (b.corners, b.tracked, b.quality)
        );
        match (a.divergence_per_s, b.divergence_per_s) {
            (Some(a), Some(b)) => assert!((a - b).abs() < 1e-4, "{a} {b}"),
            (a, b) => assert_eq!(a, b),
        }
    }
}
