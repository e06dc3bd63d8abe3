//! End-to-end tests of `looming estimate`: agreement with an independent
//! implementation of Eqs. 7–13 (general nalgebra matrices, no code shared
//! with the filter), and bad input.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::fmt::Write as _;
use std::path::Path;

use common::{assert_fails, looming};

use looming_core::rng::SplitMix64;
use nalgebra::{Matrix2, RowVector2, Vector2};

/// A 3000-row log at 0.05 s with jittered timestamps, an exciting input and
/// noisy divergence; every 17th divergence cell empty.
fn write_log(path: &Path) -> Vec<(f64, Option<f64>, f64)> {
    let mut rng = SplitMix64::new(5);
    let (mut z, mut v) = (4.0f64, 0.0f64);
    let mut rows = Vec::new();
    let mut t = 0.0;
    for k in 0..3000 {
        let accel = 0.1 * (std::f64::consts::TAU * t / 25.0).cos()
            + 0.1 * (std::f64::consts::TAU * t / 7.0).cos();
        let divergence = (k % 17 != 5).then(|| v / z + 0.001 * rng.next_gaussian());
        rows.push((t, divergence, accel));
        let dt = 0.05 + 0.01 * (rng.next_f64() - 0.5);
        z += v * dt + 0.5 * accel * dt * dt;
        v += accel * dt;
        t += dt;
    }
    let mut csv = String::from("t,divergence,accel,comment\n");
    for (t, d, a) in &rows {
        let d = d.map(|d| format!("{d:e}")).unwrap_or_default();
        writeln!(csv, "{t},{d},{a},x").unwrap();
    }
    std::fs::write(path, csv).unwrap();
    rows
}

/// Eqs. 7–13 with general matrices.
fn reference(
    rows: &[(f64, Option<f64>, f64)],
    x0: Vector2<f64>,
    p0: Matrix2<f64>,
    q: f64,
    r: f64,
) -> Vec<[f64; 7]> {
    let (mut x, mut p) = (x0, p0);
    let mut out = Vec::new();
    for (k, &(t, divergence, _)) in rows.iter().enumerate() {
        if k > 0 {
            let (t_prev, _, accel_prev) = rows[k - 1];
            let dt = t - t_prev;
            let phi = Matrix2::new(1.0, dt, 0.0, 1.0);
            let gamma = Vector2::new(dt * dt / 2.0, dt);
            x = phi * x + gamma * accel_prev;
            p = phi * p * phi.transpose() + gamma * q * gamma.transpose();
        }
        let mut innovation = f64::NAN;
        if let Some(d) = divergence {
            let h = RowVector2::new(-x[1] / (x[0] * x[0]), 1.0 / x[0]);
            let s = (h * p * h.transpose())[(0, 0)] + r;
            let gain = p * h.transpose() / s;
            innovation = d - x[1] / x[0];
            x += gain * innovation;
            let a = Matrix2::identity() - gain * h;
            p = a * p * a.transpose() + gain * r * gain.transpose();
        }
        out.push([t, x[0], x[1], innovation, p[(0, 0)], p[(0, 1)], p[(1, 1)]]);
    }
    out
}

/// Equal to 1e-9 relative to `scale` (at least the values themselves).
fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(scale) + 1e-300
}

#[test]
fn agrees_with_independent_implementation_on_3000_rows() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    let out = dir.path().join("out.csv");
    let rows = write_log(&log);
    let result = looming(&[
        "estimate",
        log.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--filter",
        "ekf",
        "--height0",
        "6",
        "--velocity0",
        "-0.5",
        "--var-height0",
        "9",
        "--var-velocity0",
        "1",
        "--q",
        "0.001",
        "--r",
        "1e-6",
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let expected = reference(
        &rows,
        Vector2::new(6.0, -0.5),
        Matrix2::new(9.0, 0.0, 0.0, 1.0),
        0.001,
        1e-6,
    );
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,height,velocity,innovation,var_height,cov_height_velocity,var_velocity"
    );
    let mut count = 0;
    for (line, want) in lines.zip(&expected) {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells.len(), 7);
        for (column, (cell, want)) in cells.iter().zip(want).enumerate() {
            if want.is_nan() {
                assert_eq!(*cell, "", "row {count} column {column}");
            } else {
                let got: f64 = cell.parse().unwrap();
                // The innovation D − Vz/Z is a difference of near-equal
                // numbers: its rounding error is relative to D, not to
                // itself.
                let scale = if column == 3 {
                    rows[count].1.unwrap().abs()
                } else {
                    0.0
                };
                assert!(
                    close(got, *want, scale),
                    "row {count} column {column}: {got} vs {want}"
                );
            }
        }
        count += 1;
    }
    assert_eq!(count, 3000);
}

#[test]
fn writes_to_stdout_without_output_flag() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "accel,t,divergence\n0,0,-0.1\n0,0.1,\n0,0.2,-0.1\n").unwrap();
    let result = looming(&["estimate", log.to_str().unwrap()]);
    assert!(result.status.success());
    let text = String::from_utf8(result.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 4);
    // No measurement on the second row: empty innovation cell.
    assert_eq!(lines[2].split(',').nth(3), Some(""));
}

/// Runs `looming estimate` on `content` and returns its stderr, checking
/// exit status 2, a single line, and no output file.
fn bad_input(content: Option<&[u8]>) -> String {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("bad.csv");
    if let Some(content) = content {
        std::fs::write(&log, content).unwrap();
    }
    let out = dir.path().join("out.csv");
    let result = looming(&[
        "estimate",
        log.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_fails(&result, &["bad.csv"]);
    let stderr = String::from_utf8(result.stderr).unwrap();
    assert!(!out.exists(), "partial output written");
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        usize::from(content.is_some())
    );
    stderr
}

#[test]
fn bad_input_is_reported_with_file_and_line() {
    let missing_column = bad_input(Some(b"t,divergence\n0,-0.1\n"));
    assert!(
        missing_column.contains("missing column `accel`"),
        "{missing_column}"
    );

    let non_numeric = bad_input(Some(b"t,divergence,accel\n0,-0.1,0\n0.1,abc,0\n"));
    assert!(non_numeric.contains("line 3"), "{non_numeric}");
    assert!(non_numeric.contains("`divergence`"), "{non_numeric}");

    let non_increasing = bad_input(Some(
        b"t,divergence,accel\n0,-0.1,0\n0.1,-0.1,0\n0.1,-0.1,0\n",
    ));
    assert!(non_increasing.contains("line 4"), "{non_increasing}");
    assert!(
        non_increasing.contains("does not increase"),
        "{non_increasing}"
    );

    let nan = bad_input(Some(b"t,divergence,accel\n0,NaN,0\n"));
    assert!(nan.contains("not a finite number"), "{nan}");

    let ragged = bad_input(Some(b"t,divergence,accel\n0,-0.1\n"));
    assert!(ragged.contains("line 2"), "{ragged}");

    let empty = bad_input(Some(b"t,divergence,accel\n"));
    assert!(empty.contains("no data rows"), "{empty}");

    let unreadable = bad_input(None);
    assert!(unreadable.contains("cannot read"), "{unreadable}");

    let not_utf8 = bad_input(Some(b"t,divergence,accel\n0,\xff\xfe,0\n"));
    assert!(not_utf8.contains("line 2"), "{not_utf8}");
}

#[test]
fn filter_failure_is_reported_with_line() {
    // A height estimate driven below zero stops the run on that line.
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("falls.csv");
    std::fs::write(&log, "t,divergence,accel\n0,,-50\n1,,0\n2,,0\n").unwrap();
    let out = dir.path().join("out.csv");
    let result = looming(&[
        "estimate",
        log.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8(result.stderr).unwrap();
    assert!(stderr.contains("falls.csv line 3"), "{stderr}");
    assert!(stderr.contains("not positive"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn bias_filter_adds_a_bias_column_and_finds_the_bias() {
    // A hovering-and-bobbing vehicle whose real acceleration is the logged
    // command plus 0.05 m/s².
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("biased.csv");
    let mut rng = SplitMix64::new(9);
    let (mut z, mut v) = (2.0f64, 0.0f64);
    let mut csv = String::from("t,divergence,accel\n");
    let dt = 1.0 / 30.0;
    for k in 0..1800 {
        let t = f64::from(k) * dt;
        let accel = -0.1 * (std::f64::consts::TAU * t / 6.0).cos() - 0.05;
        writeln!(csv, "{t},{},{accel}", v / z + 0.01 * rng.next_gaussian()).unwrap();
        let real = accel + 0.05;
        z += v * dt + 0.5 * real * dt * dt;
        v += real * dt;
    }
    std::fs::write(&log, csv).unwrap();
    let result = looming(&[
        "estimate",
        log.to_str().unwrap(),
        "--filter",
        "ekf-bias",
        "--height0",
        "3",
        "--q",
        "1e-4",
        "--r",
        "1e-4",
        "--bias-noise",
        "1e-5",
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let text = String::from_utf8(result.stdout).unwrap();
    let mut lines = text.lines();
    assert!(lines.next().unwrap().ends_with(",var_velocity,accel_bias"));
    let last: Vec<f64> = lines
        .last()
        .unwrap()
        .split(',')
        .map(|cell| cell.parse().unwrap())
        .collect();
    assert_eq!(last.len(), 8);
    assert!((last[7] - 0.05).abs() < 0.01, "bias estimate {}", last[7]);
}

/// The heights of `looming estimate LOG` with the extra options, and its
/// standard error.
fn estimated_heights(log: &Path, extra: &[&str]) -> (Vec<f64>, Vec<String>, String) {
    let mut args = vec!["estimate", log.to_str().unwrap(), "--height0", "3"];
    args.extend_from_slice(extra);
    let output = looming(&args);
    assert!(output.status.success(), "{output:?}");
    let text = String::from_utf8(output.stdout.clone()).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let height = header.iter().position(|c| *c == "height").unwrap();
    let rejected = header.iter().position(|c| *c == "rejected");
    let (mut heights, mut flags) = (Vec::new(), Vec::new());
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        heights.push(cells[height].parse().unwrap());
        if let Some(column) = rejected {
            flags.push(cells[column].to_owned());
        }
    }
    (heights, flags, String::from_utf8(output.stderr).unwrap())
}

#[test]
fn the_gate_keeps_the_height_of_a_log_with_five_percent_outliers_within_one_percent() {
    let dir = tempfile::tempdir().unwrap();
    let clean = dir.path().join("clean.csv");
    let rows = write_log(&clean);
    // 5 % of the measured rows replaced by ±1 1/s.
    let mut rng = SplitMix64::new(17);
    let mut csv = String::from("t,divergence,accel\n");
    let mut outliers = Vec::new();
    for (k, (t, d, a)) in rows.iter().enumerate() {
        let d = match d {
            Some(_) if k > 20 && rng.next_below(20) == 0 => {
                outliers.push(k);
                Some(if rng.next_below(2) == 0 { 1.0 } else { -1.0 })
            }
            other => *other,
        };
        let d = d.map(|d| format!("{d:e}")).unwrap_or_default();
        writeln!(csv, "{t},{d},{a}").unwrap();
    }
    let dirty = dir.path().join("dirty.csv");
    std::fs::write(&dirty, csv).unwrap();

    let (reference, _, _) = estimated_heights(&clean, &["--gate"]);
    let (gated, flags, stderr) = estimated_heights(&dirty, &["--gate"]);
    // Without the gate the first outlier drives the paper's filter through
    // zero height; with a floor it runs, and is far off.
    let (ungated, _, _) = estimated_heights(&dirty, &["--height-floor", "0.05"]);
    // After the first 20 s (the filter's convergence from 3 m).
    let worst = |heights: &[f64]| {
        reference
            .iter()
            .zip(heights)
            .skip(400)
            .map(|(a, b)| (a - b).abs() / a)
            .fold(0.0, f64::max)
    };
    assert!(worst(&gated) < 0.01, "gated: {}", worst(&gated));
    assert!(worst(&ungated) > 0.05, "ungated: {}", worst(&ungated));
    // Every outlier is flagged, and few good samples are.
    let flagged: Vec<usize> = (0..flags.len()).filter(|&k| flags[k] == "1").collect();
    assert!(
        outliers.iter().all(|k| flagged.contains(k)),
        "{outliers:?} vs {flagged:?}"
    );
    assert!(
        flagged.len() < outliers.len() + 30,
        "{} flagged",
        flagged.len()
    );
    assert!(
        stderr.contains(&format!("gate: rejected {} of", flagged.len())),
        "{stderr}"
    );
}
