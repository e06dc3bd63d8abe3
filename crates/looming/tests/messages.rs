//! End-to-end tests of error messages: each says what is wrong, once, on
//! one line, in the unit of the flag, with the limit when a value is out
//! of range; ignored columns are ignored; dithered frames are flagged.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::path::Path;

use common::{assert_fails, assert_success, looming, read_csv, render_small};

fn path(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Runs `looming estimate` on a log with `text` as its content.
fn estimate_text(text: &[u8], extra: &[&str]) -> std::process::Output {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, text).unwrap();
    let mut args = vec!["estimate", path(&log)];
    args.extend_from_slice(extra);
    looming(&args)
}

/// No part of the message appears twice (a cause printed by its context
/// and again as itself).
fn assert_said_once(output: &std::process::Output) {
    let stderr = String::from_utf8_lossy(&output.stderr);
    let parts: Vec<&str> = stderr.trim().split(": ").collect();
    for (index, part) in parts.iter().enumerate() {
        assert!(
            !parts[index + 1..].contains(part),
            "{part:?} twice in: {stderr}"
        );
    }
}

#[test]
fn absurd_log_values_are_refused_with_the_limit() {
    let result = estimate_text(b"t,divergence,accel\n0,-0.1,0\n0.1,1e308,0\n", &[]);
    assert_fails(
        &result,
        &["log.csv line 3", "divergence", "limit of ±1000 1/s"],
    );
    let result = estimate_text(b"t,divergence,accel\n0,-0.1,0\n1e300,-0.1,0\n", &[]);
    assert_fails(&result, &["log.csv line 3", "limit of 3600 s"]);
    let result = estimate_text(b"t,divergence,accel\n0,-0.1,1e9\n", &[]);
    assert_fails(&result, &["log.csv line 2", "accel", "limit"]);
}

#[test]
fn absurd_flags_are_refused_with_the_limit_and_negative_numbers_parse() {
    let log = b"t,divergence,accel\n0,-0.1,0\n0.1,-0.1,0\n";
    for (flag, value, expected) in [
        ("--q", "1e308", "at most 10000 m²/s⁴"),
        ("--q", "-1", "--q -1"),
        ("--height-floor", "-1", "--height-floor -1: must be above 0"),
        ("--height-floor", "100", "at most 10 m"),
        ("--height0", "1e308", "at most 10000 m"),
        ("--r", "0", "--r 0: must be above 0"),
    ] {
        let result = estimate_text(log, &[flag, value]);
        assert_fails(&result, &[expected]);
        let stderr = String::from_utf8_lossy(&result.stderr);
        assert!(stderr.len() < 200, "{stderr}");
    }
    let result = estimate_text(log, &["--height0", "3", "--height-floor", "5"]);
    assert_fails(&result, &["below the initial height"]);
}

#[test]
fn an_empty_log_says_it_is_empty() {
    for text in [&b""[..], b"\n\n"] {
        let result = estimate_text(text, &[]);
        assert_fails(&result, &["log.csv is empty", "t,divergence,accel"]);
    }
}

#[test]
fn output_folder_errors_name_the_output_once() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("log.csv");
    std::fs::write(&log, "t,divergence,accel\n0,-0.1,0\n").unwrap();
    let missing = dir.path().join("missing").join("out.csv");
    let result = looming(&["estimate", path(&log), "-o", path(&missing)]);
    assert_fails(&result, &["missing", "does not exist"]);
    // Not the temporary file (`.looming-*.tmp`) it would have written first.
    assert!(!String::from_utf8_lossy(&result.stderr).contains(".looming-"));
    let result = looming(&["estimate", path(&log), "-o", path(dir.path())]);
    assert_fails(&result, &["is a folder"]);
    assert_said_once(&result);
}

#[test]
fn field_of_view_errors_are_in_degrees() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    let result = looming(&["render", path(&seq), "--fov-deg", "180"]);
    assert_fails(&result, &["180°", "180°"]);
    assert!(!String::from_utf8_lossy(&result.stderr).contains("rad"));
    render_small(&seq, 2);
    let result = looming(&["divergence", path(&seq), "--hfov-deg", "180"]);
    assert_fails(&result, &["--hfov-deg 180", "degrees"]);
    assert!(!String::from_utf8_lossy(&result.stderr).contains("π"));
}

#[test]
fn a_folder_is_not_a_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let result = looming(&["simulate", path(dir.path())]);
    assert_fails(&result, &["is a folder, not a scenario file"]);
}

/// A folder named like a built-in (the `-o fig3` of an earlier run) does
/// not hide the built-in.
#[test]
fn a_folder_named_like_a_built_in_does_not_hide_it() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("fig3")).unwrap();
    let output = std::process::Command::new(env!("CARGO_BIN_EXE_looming"))
        .args(["simulate", "fig3", "-o", "fig3"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(dir.path().join("fig3").join("summary.json").is_file());
}

#[test]
fn a_mid_run_simulation_error_is_said_once() {
    let dir = tempfile::tempdir().unwrap();
    let fig3 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig3.toml"
    ))
    .unwrap();
    let text = fig3
        .replace("accel_noise_var = 0.01", "accel_noise_var = 0.0")
        .replace(
            "divergence_noise_var = 1e-6",
            "divergence_noise_var = 1e-300",
        );
    let file = dir.path().join("failing.toml");
    std::fs::write(&file, text).unwrap();
    let result = looming(&["simulate", path(&file), "-o", path(&dir.path().join("out"))]);
    assert_fails(&result, &["scenario fig3", "estimator at t ="]);
    assert_said_once(&result);
}

#[test]
fn toml_errors_are_one_line_with_the_snippet_under_verbose() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("bad.toml");
    std::fs::write(&file, "name = \"x\"\nduration_s = = 3\n").unwrap();
    let result = looming(&["simulate", path(&file)]);
    assert_fails(&result, &["bad.toml", "line 2, column"]);
    let verbose = looming(&["simulate", path(&file), "--verbose"]);
    assert_eq!(verbose.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&verbose.stderr);
    assert!(stderr.lines().count() >= 3, "{stderr}");
    assert!(
        stderr.contains("duration_s = = 3") && stderr.contains('^'),
        "{stderr}"
    );
}

#[test]
fn ignored_columns_may_hold_any_bytes() {
    let mut log = b"t,divergence,accel,comment\n0,-0.1,0,caf".to_vec();
    log.push(0xE9); // Latin-1 'é'
    log.extend_from_slice(b"\n0.1,-0.1,0,ok\n");
    let result = estimate_text(&log, &[]);
    assert_success(&result);
    assert_eq!(String::from_utf8_lossy(&result.stdout).lines().count(), 3);
    // In a column that is read, the same byte is named.
    let result = estimate_text(b"t,divergence,accel\n0,-0.1\xE9,0\n", &[]);
    assert_fails(&result, &["log.csv line 2", "divergence", "not UTF-8"]);
}

/// Ordered 1-bit dither of a gray image.
fn dither(image: &image::GrayImage) -> image::GrayImage {
    const BAYER: [[u8; 4]; 4] = [[0, 8, 2, 10], [12, 4, 14, 6], [3, 11, 1, 9], [15, 7, 13, 5]];
    image::GrayImage::from_fn(image.width(), image.height(), |x, y| {
        let threshold = BAYER[y as usize % 4][x as usize % 4] * 16 + 8;
        image::Luma([if image.get_pixel(x, y)[0] > threshold {
            255
        } else {
            0
        }])
    })
}

#[test]
fn dithered_frames_are_flagged_not_measured() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    render_small(&seq, 6);
    let clean = looming(&[
        "divergence",
        path(&seq),
        "-o",
        path(&dir.path().join("clean.csv")),
    ]);
    assert_success(&clean);
    let (header, rows) = read_csv(&dir.path().join("clean.csv"));
    let quality = header.iter().position(|name| name == "quality").unwrap();
    assert!(rows.iter().all(|row| row[quality] == "good"), "{rows:?}");
    for index in 0..6 {
        let file = seq.join(format!("frame_{index:05}.png"));
        dither(&image::open(&file).unwrap().into_luma8())
            .save(&file)
            .unwrap();
    }
    let out = dir.path().join("dithered.csv");
    assert_success(&looming(&["divergence", path(&seq), "-o", path(&out)]));
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 5);
    for row in &rows {
        assert_eq!(
            row[quality],
            "too few gray levels (dithered or binary image)"
        );
        assert_eq!(row[1], "", "no divergence: {row:?}");
    }
}
