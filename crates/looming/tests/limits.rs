//! End-to-end tests of the documented size limits: refused up front, on one
//! line naming the limit, instead of an allocation abort, a hang or
//! exhausted memory; and the estimator's collapse on an unexplained
//! constant divergence, explained.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

use common::{assert_fails, assert_success, looming, read_csv};

fn path(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// fig3's scenario text with `key = value` set.
fn fig3_with(key: &str, value: &str) -> String {
    let fig3 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig3.toml"
    ))
    .unwrap();
    let prefix = format!("{key} =");
    fig3.lines()
        .map(|line| {
            if line.starts_with(&prefix) {
                format!("{key} = {value}")
            } else {
                line.to_owned()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn simulate_text(text: &str) -> std::process::Output {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("big.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.path().join("out");
    let started = Instant::now();
    let result = looming(&["simulate", path(&file), "-o", path(&out)]);
    assert!(
        started.elapsed() < Duration::from_secs(10),
        "not refused up front"
    );
    assert!(!out.exists());
    result
}

#[test]
fn oversized_simulations_are_refused_up_front() {
    assert_fails(
        &simulate_text(&fig3_with("duration_s", "1e9")),
        &["sensor samples per run", "limit of 1000000"],
    );
    assert_fails(
        &simulate_text(&fig3_with("physics_rate_hz", "1e12")),
        &["physics steps per run", "limit of 1000000000"],
    );
    let mut runs = fig3_with("duration_s", "1");
    for index in 0..1001 {
        write!(runs, "\n[[runs]]\nname = \"r{index}\"\n").unwrap();
    }
    assert_fails(&simulate_text(&runs), &["[[runs]]", "limit of 1000"]);
    let fig6 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig6.toml"
    ))
    .unwrap();
    let huge_camera = fig6.replacen(
        "kind = \"camera\"",
        "kind = \"camera\"\nwidth_px = 100000\nheight_px = 100000",
        1,
    );
    assert_ne!(huge_camera, fig6);
    assert_fails(&simulate_text(&huge_camera), &["pixels per frame", "limit"]);
    // A scenario file is a page of settings, not megabytes.
    let padded = format!(
        "{}\n#{}\n",
        fig3_with("duration_s", "1"),
        "x".repeat(2 << 20)
    );
    assert_fails(&simulate_text(&padded), &["bytes a scenario file may have"]);
}

#[test]
fn oversized_renders_are_refused_up_front() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    let started = Instant::now();
    let result = looming(&[
        "render",
        path(&seq),
        "--width",
        "100000",
        "--height-px",
        "100000",
    ]);
    assert_fails(&result, &["100000×100000", "limit"]);
    let result = looming(&["render", path(&seq), "--frames", "100000000"]);
    assert_fails(&result, &["1000000"]);
    assert!(started.elapsed() < Duration::from_secs(10));
    assert!(!seq.exists());
}

/// A PNG whose header claims `width × height` pixels (its data is cut
/// short: the size alone must be refused, before decoding).
fn png_header(file: &Path, width: u32, height: u32) {
    fn crc32(bytes: &[u8]) -> u32 {
        let mut crc = 0xFFFF_FFFFu32;
        for &byte in bytes {
            crc ^= u32::from(byte);
            for _ in 0..8 {
                crc = if crc & 1 == 1 {
                    (crc >> 1) ^ 0xEDB8_8320
                } else {
                    crc >> 1
                };
            }
        }
        !crc
    }
    let mut header = width.to_be_bytes().to_vec();
    header.extend_from_slice(&height.to_be_bytes());
    header.extend_from_slice(&[8, 0, 0, 0, 0]); // 8-bit gray
    let mut png = b"\x89PNG\r\n\x1a\n".to_vec();
    // The decoder reads up to the first image data: a few bytes of it.
    for (kind, data) in [
        (&b"IHDR"[..], &header[..]),
        (b"IDAT", &[0x78, 0x9c, 0x03, 0x00]),
    ] {
        let mut chunk = kind.to_vec();
        chunk.extend_from_slice(data);
        png.extend_from_slice(&u32::try_from(data.len()).unwrap().to_be_bytes());
        png.extend_from_slice(&chunk);
        png.extend_from_slice(&crc32(&chunk).to_be_bytes());
    }
    std::fs::write(file, png).unwrap();
}

#[test]
fn huge_images_are_refused_from_their_header() {
    let dir = tempfile::tempdir().unwrap();
    let seq = dir.path().join("seq");
    std::fs::create_dir(&seq).unwrap();
    png_header(&seq.join("a.png"), 30000, 30000);
    png_header(&seq.join("b.png"), 30000, 30000);
    std::fs::write(seq.join("frames.csv"), "file,t\na.png,0\nb.png,0.1\n").unwrap();
    let result = looming(&["divergence", path(&seq)]);
    assert_fails(&result, &["frames.csv line 2", "30000×30000", "limit"]);
    let texture = dir.path().join("texture.png");
    png_header(&texture, 30000, 30000);
    let out = dir.path().join("out");
    let result = looming(&["render", path(&out), "--texture", path(&texture)]);
    assert_fails(&result, &["--texture", "30000×30000", "limit"]);
}

/// A constant divergence with no acceleration: the height estimate must
/// fall to zero (a constant D needs an acceleration D²·Z), and the paper's
/// filter's covariance collapses with it.
fn constant_divergence_log(file: &Path, rows: usize) {
    let mut csv = String::from("t,divergence,accel\n");
    for row in 0..rows {
        writeln!(csv, "{},-0.3,0", row as f64 / 30.0).unwrap();
    }
    std::fs::write(file, csv).unwrap();
}

#[test]
fn a_collapsing_filter_is_explained_and_a_floor_keeps_it_running() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("constant.csv");
    constant_divergence_log(&log, 200_000);
    let result = looming(&["estimate", path(&log), "-o", "-"]);
    assert_fails(
        &result,
        &["constant.csv line", "collapsed", "--height-floor", "--q"],
    );
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert!(stderr.len() < 600, "{} characters: {stderr}", stderr.len());

    let out = dir.path().join("estimates.csv");
    let result = looming(&[
        "estimate",
        path(&log),
        "-o",
        path(&out),
        "--height-floor",
        "0.05",
    ]);
    assert_success(&result);
    let (_, rows) = read_csv(&out);
    assert_eq!(rows.len(), 200_000);
    let last_height: f64 = rows[rows.len() - 1][1].parse().unwrap();
    assert!((0.05..1.0).contains(&last_height), "{last_height}");
}
