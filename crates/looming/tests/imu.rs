//! End-to-end tests of `looming divergence --imu`: a rendered flight with
//! attitude wobble and sideways drift, its IMU log at the IMU's own rate,
//! and bad logs and camera flags (exit status 2, one line, no output).
//!
//! The flight: a camera descends at constant divergence (Z = 2 m·e^(−0.3 t),
//! D = −0.3 1/s) at 30 frames per second over procedural ground while
//! drifting at 0.3 m/s, its attitude wobbling ±5° (roll at 1.3 Hz, pitch at
//! 0.9 Hz), rendered exactly by `looming_vision::synthetic`. The IMU log
//! runs at 200 Hz starting 1.7 ms off the frames' grid, with the body rates
//! of that attitude, ω = (ṙ, ṗ cos r, −ṗ sin r) for R = Ry(p)·Rx(r).
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod common;

use std::f64::consts::TAU;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use common::{
    LOSSLESS_H264, assert_fails, assert_success, encode, ffmpeg_ready, looming, read_csv,
    render_small,
};
use looming_vision::synthetic::{GroundPose, Texture, render_pose_into};
use looming_vision::{CameraModel, GrayBuffer, Rotation3};

const WIDTH_PX: usize = 320;
const HEIGHT_PX: usize = 240;
const HFOV_DEG: f64 = 60.0;
const FPS: f64 = 30.0;
const FRAMES: usize = 46;
const HEIGHT0_M: f64 = 2.0;
const DIVERGENCE_PER_S: f64 = -0.3;
const DRIFT_MPS: f64 = 0.3;
const IMU_RATE_HZ: f64 = 200.0;
const IMU_OFFSET_S: f64 = 0.0017;

/// Roll and pitch (rad) and their rates (rad/s) at `t_s`.
fn attitude(t_s: f64, wobble: bool) -> ([f64; 2], [f64; 2]) {
    if !wobble {
        return ([0.0; 2], [0.0; 2]);
    }
    let amplitude_rad = 5f64.to_radians();
    let (roll_phase, pitch_phase) = (TAU * 1.3 * t_s, TAU * 0.9 * t_s + 0.5);
    (
        [
            amplitude_rad * roll_phase.sin(),
            amplitude_rad * pitch_phase.sin(),
        ],
        [
            amplitude_rad * TAU * 1.3 * roll_phase.cos(),
            amplitude_rad * TAU * 0.9 * pitch_phase.cos(),
        ],
    )
}

fn height_m(t_s: f64) -> f64 {
    HEIGHT0_M * (DIVERGENCE_PER_S * t_s).exp()
}

/// Renders the flight into `folder/name` (PNG frames and frames.csv with
/// the true height) and writes its IMU log beside it as `name.imu.csv`.
fn fly(folder: &Path, name: &str, wobble: bool) -> (PathBuf, PathBuf) {
    let sequence = folder.join(name);
    std::fs::create_dir(&sequence).unwrap();
    let camera = CameraModel::from_hfov(WIDTH_PX, HEIGHT_PX, HFOV_DEG.to_radians()).unwrap();
    let texture = Texture::new(7);
    let mut frames_csv = String::from("file,t,height\n");
    let mut frame = GrayBuffer::default();
    for k in 0..FRAMES {
        let t_s = k as f64 / FPS;
        let ([roll, pitch], _) = attitude(t_s, wobble);
        let pose = GroundPose {
            position_m: [DRIFT_MPS * t_s, 0.1 * DRIFT_MPS * t_s],
            height_m: height_m(t_s),
            attitude: Rotation3::from_roll_pitch(roll, pitch),
        };
        let units_per_m = camera.focal_px / HEIGHT0_M;
        render_pose_into(
            &texture,
            &camera,
            WIDTH_PX,
            HEIGHT_PX,
            &pose,
            units_per_m,
            &mut frame,
        );
        let file = format!("frame_{k:05}.png");
        image::GrayImage::from_raw(WIDTH_PX as u32, HEIGHT_PX as u32, frame.as_slice().to_vec())
            .unwrap()
            .save(sequence.join(&file))
            .unwrap();
        writeln!(frames_csv, "{file},{t_s},{}", pose.height_m).unwrap();
    }
    std::fs::write(sequence.join("frames.csv"), frames_csv).unwrap();

    // The IMU: from before the first frame to after the last, off-grid.
    let mut imu_csv = String::from("t,gyro_x,gyro_y,gyro_z,roll,pitch,accel,note\n");
    let end_s = (FRAMES - 1) as f64 / FPS + 0.05;
    let mut index = 0;
    loop {
        let t_s = -0.05 + IMU_OFFSET_S + index as f64 / IMU_RATE_HZ;
        if t_s > end_s {
            break;
        }
        let ([roll, pitch], [roll_rate, pitch_rate]) = attitude(t_s, wobble);
        let gyro = [roll_rate, pitch_rate * roll.cos(), -pitch_rate * roll.sin()];
        // Z'' = D²·Z: up positive, decelerating the descent.
        let accel = DIVERGENCE_PER_S * DIVERGENCE_PER_S * height_m(t_s);
        writeln!(
            imu_csv,
            "{t_s},{},{},{},{roll},{pitch},{accel},x",
            gyro[0], gyro[1], gyro[2]
        )
        .unwrap();
        index += 1;
    }
    let imu = folder.join(format!("{name}.imu.csv"));
    std::fs::write(&imu, imu_csv).unwrap();
    (sequence, imu)
}

/// The log without the columns `dropped` (and their cells).
fn without_columns(imu: &Path, dropped: &[&str], name: &str) -> PathBuf {
    let text = std::fs::read_to_string(imu).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&index| !dropped.contains(&header[index]))
        .collect();
    let pick = |line: &str| {
        let cells: Vec<&str> = line.split(',').collect();
        keep.iter().map(|&i| cells[i]).collect::<Vec<_>>().join(",")
    };
    let mut out = pick(&header.join(",")) + "\n";
    for line in lines {
        out.push_str(&pick(line));
        out.push('\n');
    }
    let path = imu.with_file_name(name);
    std::fs::write(&path, out).unwrap();
    path
}

/// `looming divergence input [extra]`: RMS error against
/// `divergence_true` (1/s), pairs measured, and the output's rows.
fn run(input: &Path, truth_from: &Path, extra: &[&str]) -> (f64, usize, Vec<Vec<String>>) {
    let out = input.with_extension(format!("{}.csv", extra.len()));
    let mut args = vec!["divergence", input.to_str().unwrap(), "-o"];
    args.push(out.to_str().unwrap());
    args.extend_from_slice(extra);
    assert_success(&looming(&args));
    let (header, rows) = read_csv(&out);
    let measured = header.iter().position(|h| h == "divergence").unwrap();
    // The truth of pair k from the frames' heights: ln(Z_k / Z_(k−1)) / dt.
    let (truth_header, truth_rows) = read_csv(&truth_from.join("frames.csv"));
    let height = truth_header.iter().position(|h| h == "height").unwrap();
    let heights: Vec<f64> = truth_rows
        .iter()
        .map(|row| row[height].parse().unwrap())
        .collect();
    let errors: Vec<f64> = rows
        .iter()
        .enumerate()
        .filter(|(_, row)| !row[measured].is_empty())
        .map(|(k, row)| {
            let truth = (heights[k + 1] / heights[k]).ln() * FPS;
            row[measured].parse::<f64>().unwrap() - truth
        })
        .collect();
    let rms = (errors.iter().map(|e| e * e).sum::<f64>() / errors.len() as f64).sqrt();
    (rms, errors.len(), rows)
}

/// Measured (this flight, texture seed 7): level flight 0.0014 1/s RMS
/// without an IMU; the wobbling flight 0.0395 without, 0.0017 with the full
/// log, 0.0017 with roll and pitch only, and 0.0173 with the rates only (no
/// tilt correction: a tilted camera sees the drift as divergence).
/// Bounds: the full log within 2× of level flight (the demand), the
/// uncorrected flight at least 10× worse, every pair measured.
#[test]
fn imu_log_removes_the_wobble_from_the_divergence() {
    let folder = tempfile::tempdir().unwrap();
    let (level, _) = fly(folder.path(), "level", false);
    let (wobble, imu) = fly(folder.path(), "wobble", true);
    let camera = ["--hfov-deg", "60"];
    let imu_text = imu.to_str().unwrap();
    let (level_rms, level_count, _) = run(&level, &level, &[]);
    // The camera flags alone: points undistorted (a pinhole: unchanged).
    let (level_camera_rms, _, _) = run(&level, &level, &camera);
    assert!(
        (level_camera_rms - level_rms).abs() < 1e-6,
        "camera flags alone: {level_camera_rms} vs {level_rms}"
    );
    let (raw_rms, _, _) = run(&wobble, &wobble, &[]);
    let (full_rms, full_count, full_rows) =
        run(&wobble, &wobble, &["--imu", imu_text, camera[0], camera[1]]);
    let attitude_only = without_columns(&imu, &["gyro_x", "gyro_y", "gyro_z"], "attitude.csv");
    let (attitude_rms, _, _) = run(
        &wobble,
        &wobble,
        &[
            "--imu",
            attitude_only.to_str().unwrap(),
            "--focal-px",
            "277.128",
        ],
    );
    let rates_only = without_columns(&imu, &["roll", "pitch"], "rates.csv");
    let (rates_rms, _, _) = run(
        &wobble,
        &wobble,
        &["--imu", rates_only.to_str().unwrap(), camera[0], camera[1]],
    );
    eprintln!(
        "RMS 1/s: level {level_rms:.4}, wobble without IMU {raw_rms:.4}, with the log {full_rms:.4}, attitude only {attitude_rms:.4}, rates only {rates_rms:.4}"
    );
    assert_eq!((level_count, full_count), (FRAMES - 1, FRAMES - 1));
    assert_eq!(
        full_rows.len(),
        FRAMES - 1,
        "the same rows as without --imu"
    );
    assert!(
        full_rms <= 2.0 * level_rms,
        "{full_rms} vs level {level_rms}"
    );
    assert!(
        raw_rms >= 10.0 * full_rms,
        "{raw_rms} vs corrected {full_rms}"
    );
    assert!(
        attitude_rms <= 2.0 * level_rms,
        "attitude only {attitude_rms}"
    );
    assert!(
        rates_rms < raw_rms && rates_rms > 2.0 * level_rms,
        "rates alone derotate but cannot correct the tilt: {rates_rms}"
    );

    // A lossless video of the same frames, with the same log: the same
    // output.
    if ffmpeg_ready() {
        let video = folder.path().join("wobble.mp4");
        encode(&wobble, "30", &LOSSLESS_H264, &video);
        let (_, _, video_rows) = run(&video, &wobble, &["--imu", imu_text, camera[0], camera[1]]);
        let contract = |rows: &[Vec<String>]| -> Vec<Vec<String>> {
            rows.iter().map(|row| row[..7].to_vec()).collect()
        };
        assert_eq!(contract(&video_rows), contract(&full_rows));
    }
}

#[test]
fn bad_logs_and_camera_flags_fail_with_one_line_and_no_output() {
    let folder = tempfile::tempdir().unwrap();
    // A short flight: 46 frames are not needed to check the input.
    let sequence = folder.path().join("seq");
    render_small(&sequence, 5);
    let out = folder.path().join("out.csv");
    let imu = folder.path().join("imu.csv");
    let run_with = |log: &str, extra: &[&str]| {
        std::fs::write(&imu, log).unwrap();
        let mut args = vec![
            "divergence",
            sequence.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--imu",
            imu.to_str().unwrap(),
        ];
        args.extend_from_slice(extra);
        looming(&args)
    };
    let check = |log: &str, extra: &[&str], expected: &[&str]| {
        assert_fails(&run_with(log, extra), expected);
        assert!(!out.exists(), "no output for {log:?} {extra:?}");
    };
    // Frames at 0 … 4/30 s; a good log covers them.
    let good = "t,gyro_x,gyro_y,gyro_z,accel\n-0.01,0,0,0,0\n0.05,0,0,0,0\n0.2,0,0,0,0\n";
    let hfov = ["--hfov-deg", "60"];

    check(
        "t,gyro_x,gyro_y,gyro_z,accel\n-0.01,0,0,0,0\n0.1,0,0,0,0\n",
        &hfov,
        // Frame 3 at t = 0.1 s is the log's last row: covered.
        &[
            "frames.csv line 6 (frame_00004.png)",
            "imu.csv covers t = -0.01 s to 0.1 s",
            "t = 0.1333",
        ],
    );
    check(
        "t,gyro_x,gyro_y,gyro_z,accel\n0.01,0,0,0,0\n0.2,0,0,0,0\n",
        &hfov,
        &["frames.csv line 2 (frame_00000.png)", "covers t = 0.01 s"],
    );
    check(
        "t,gyro_x,gyro_y,gyro_z,accel\n0,0,0,0,0\n0.2,0,0,0,0\n0.1,0,0,0,0\n",
        &hfov,
        &["imu.csv line 4", "does not increase"],
    );
    check(
        "t,gyro_x,gyro_y,gyro_z,accel\n0,0,0,0,0\n0.1,NaN,0,0,0\n0.2,0,0,0,0\n",
        &hfov,
        &["imu.csv line 3", "`gyro_x`", "not a finite number"],
    );
    check(
        "time,gyro_x,gyro_y,gyro_z,accel\n0,0,0,0,0\n0.2,0,0,0,0\n",
        &hfov,
        &["imu.csv", "missing column `t`"],
    );
    check(
        "t,gyro_x,gyro_y,accel\n0,0,0,0\n0.2,0,0,0\n",
        &hfov,
        &["imu.csv", "gyro_z"],
    );
    check(
        "t,accel\n0,0\n0.2,0\n",
        &hfov,
        &["imu.csv", "neither gyro", "roll,pitch"],
    );
    check(good, &[], &["--imu needs", "--hfov-deg", "--focal-px"]);
    check(
        good,
        &["--hfov-deg", "60", "--focal-px", "300"],
        &["--hfov-deg", "cannot be used with", "--focal-px"],
    );
    check(good, &["--hfov-deg", "200"], &["--hfov-deg 200"]);
    check(
        good,
        &["--focal-px", "100", "--principal-point", "100,20"],
        &["--principal-point 100,20", "outside the 80×60 frames"],
    );
    check(
        good,
        &["--focal-px", "100", "--distortion", "0.1"],
        &["--distortion", "comma"],
    );
    assert_success(&run_with(
        good,
        &["--focal-px", "69.3", "--distortion=-0.05,0.01"],
    ));
    assert_eq!(read_csv(&out).1.len(), 4);
}
