//! End-to-end tests of `looming estimate SEQUENCE_DIR --imu IMU.csv`: vision
//! and the estimator in one pass over flights rendered by `looming render`
//! with attitude wobble (±5°, roll 1.3 Hz, pitch 0.9 Hz), a 0.3 m/s
//! sideways drift and an accelerometer biased by 0.05 m/s² (noise
//! 0.02 m/s² at 200 Hz); the truth comes from the sequence's frames.csv.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod common;

use std::path::Path;

use common::{assert_fails, assert_success, looming, read_csv};

/// Renders a flight into `dir` with the wobble, drift and biased IMU.
fn render(dir: &Path, trajectory: &[&str], duration_s: &str) {
    let mut args = vec!["render", dir.to_str().unwrap()];
    args.extend_from_slice(trajectory);
    args.extend_from_slice(&[
        "--wobble-deg",
        "5",
        "--drift-mps",
        "0.3",
        "--imu",
        "--accel-bias",
        "0.05",
        "--accel-noise",
        "0.02",
        "--duration",
        duration_s,
        "--fps",
        "30",
    ]);
    assert_success(&looming(&args));
}

/// The true height at `t_s`, interpolated between frames.
fn true_height(frames: &[(f64, f64)], t_s: f64) -> f64 {
    let after = frames
        .partition_point(|&(t, _)| t < t_s)
        .clamp(1, frames.len() - 1);
    let ((t0, z0), (t1, z1)) = (frames[after - 1], frames[after]);
    z0 + (t_s - t0) / (t1 - t0) * (z1 - z0)
}

/// One output row with the truth at its time: (t s, height m, var_height
/// m², height_observable, true height m).
type Row = (f64, f64, f64, bool, f64);

/// Rows of the estimate, and its standard error.
fn estimate(dir: &Path, extra: &[&str]) -> (Vec<Row>, String) {
    let (header, rows) = read_csv(&dir.join("frames.csv"));
    let (t_col, z_col) = (
        header.iter().position(|c| c == "t").unwrap(),
        header.iter().position(|c| c == "height").unwrap(),
    );
    let frames: Vec<(f64, f64)> = rows
        .iter()
        .map(|row| (row[t_col].parse().unwrap(), row[z_col].parse().unwrap()))
        .collect();
    let out = dir.join("estimate.csv");
    let imu = dir.join("imu.csv");
    let mut args = vec![
        "estimate",
        dir.to_str().unwrap(),
        "--imu",
        imu.to_str().unwrap(),
        "--hfov-deg",
        "60",
        "-o",
        out.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let output = looming(&args);
    assert_success(&output);
    let (header, rows) = read_csv(&out);
    let col = |name: &str| header.iter().position(|c| c == name).unwrap();
    for name in [
        "divergence",
        "accel_bias",
        "height_observable",
        "innovation",
    ] {
        col(name);
    }
    let (t, z, var, observable) = (
        col("t"),
        col("height"),
        col("var_height"),
        col("height_observable"),
    );
    let rows = rows
        .iter()
        .map(|row| {
            let t_s: f64 = row[t].parse().unwrap();
            (
                t_s,
                row[z].parse().unwrap(),
                row[var].parse().unwrap(),
                row[observable] == "1",
                true_height(&frames, t_s),
            )
        })
        .collect();
    (rows, String::from_utf8_lossy(&output.stderr).into_owned())
}

#[test]
fn an_oscillating_hover_with_wobble_drift_and_a_biased_imu_gives_the_height_within_2_percent() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("hover");
    render(
        &seq,
        &[
            "--trajectory",
            "oscillate",
            "--height0",
            "2",
            "--amplitude",
            "0.25",
            "--period",
            "2",
        ],
        "12",
    );
    // Started 50 % off.
    let rms_after_5_s = |rows: &[Row]| {
        let errors: Vec<f64> = rows
            .iter()
            .filter(|row| row.0 >= 5.0)
            .map(|&(_, z, _, _, truth)| ((z - truth) / truth).powi(2))
            .collect();
        (errors.iter().sum::<f64>() / errors.len() as f64).sqrt()
    };
    let (rows, stderr) = estimate(&seq, &["--height0", "3"]);
    let rms = rms_after_5_s(&rows);
    eprintln!("height error after 5 s: {:.2} % RMS", 100.0 * rms);
    assert!(rms < 0.02, "height error {rms}");
    assert!(rows.iter().filter(|row| row.0 >= 5.0).all(|row| row.3));
    assert!(stderr.contains("height observable"), "{stderr}");
    // With the vision's own per-frame variance added to r: on this
    // well-textured ground the vision is sure of every frame, so the
    // estimate barely moves.
    let (adaptive, _) = estimate(&seq, &["--height0", "3", "--adaptive-noise"]);
    let adaptive_rms = rms_after_5_s(&adaptive);
    eprintln!("with --adaptive-noise: {:.2} % RMS", 100.0 * adaptive_rms);
    assert!(adaptive_rms < 0.02, "height error {adaptive_rms}");
    assert!(
        (adaptive_rms - rms).abs() < 0.002,
        "{adaptive_rms} vs {rms}"
    );
    // ... but it does act: the added variance widens the height's.
    let wider = adaptive
        .iter()
        .zip(&rows)
        .filter(|(adaptive, fixed)| adaptive.2 > fixed.2)
        .count();
    assert!(wider > rows.len() / 2, "{wider} of {} rows", rows.len());
}

#[test]
fn a_constant_divergence_descent_from_a_wrong_guess_never_claims_a_wrong_height() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("descent");
    render(
        &seq,
        &[
            "--trajectory",
            "constant-divergence",
            "--height0",
            "3",
            "--divergence",
            "-0.3",
        ],
        "6",
    );
    // Where the output calls the height observable, the truth is within
    // three of its standard deviations.
    let wrongly_sure = |rows: &[Row]| {
        rows.iter()
            .filter(|&&(_, z, var, observable, truth)| {
                observable && (z - truth).abs() > 3.0 * var.sqrt()
            })
            .count()
    };
    let (rows, _) = estimate(&seq, &["--height0", "4.5"]);
    assert_eq!(wrongly_sure(&rows), 0);
    // The paper's single-iteration update collapses its variance onto the
    // wrong height after two frames: what the iterated default removes.
    let (rows, _) = estimate(&seq, &["--height0", "4.5", "--update-iterations", "1"]);
    assert!(
        wrongly_sure(&rows) > rows.len() / 2,
        "{}",
        wrongly_sure(&rows)
    );
}

#[test]
fn a_flight_needs_its_imu_log_and_camera_and_a_log_takes_no_imu() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("short");
    render(
        &seq,
        &["--trajectory", "oscillate", "--height0", "2"],
        "0.5",
    );
    let seq_str = seq.to_str().unwrap();
    let imu = seq.join("imu.csv");
    let imu_str = imu.to_str().unwrap();
    let out = dir.path().join("out.csv");
    let out_str = out.to_str().unwrap();
    assert_fails(&looming(&["estimate", seq_str, "-o", out_str]), &["--imu"]);
    assert_fails(
        &looming(&["estimate", seq_str, "--imu", imu_str, "-o", out_str]),
        &["--hfov-deg", "--focal-px"],
    );
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "t,divergence,accel\n0,-0.1,0\n0.1,-0.1,0\n").unwrap();
    assert_fails(
        &looming(&[
            "estimate",
            log.to_str().unwrap(),
            "--imu",
            imu_str,
            "-o",
            out_str,
        ]),
        &["--imu", "log.csv"],
    );
    assert_fails(
        &looming(&[
            "estimate",
            log.to_str().unwrap(),
            "--adaptive-noise",
            "-o",
            out_str,
        ]),
        &["--adaptive-noise", "--imu"],
    );
    assert!(!out.exists());
}
