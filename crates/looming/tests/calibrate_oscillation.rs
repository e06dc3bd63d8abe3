//! End-to-end tests of `looming calibrate-oscillation` on hover-test logs:
//! the line with an offset and the one through the origin, the table it
//! writes, and bad rows.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use common::{assert_fails, assert_success, looming};

/// Hover tests on `Z = 0.05 s · K`, 2 % high and low in turn.
const LOG: &str = "gain,height,note\n20.4,1,a\n39.2,2,b\n61.2,3,c\n78.4,4,d\n102,5,e\n";

/// The `slope_s` and `offset_m` of a written `[strategy.calibration]`.
fn slope_and_offset(toml_text: &str) -> (f64, f64) {
    let value: toml::Table = toml::from_str(toml_text).unwrap();
    let table = &value["strategy"]["calibration"];
    (
        table["slope_s"].as_float().unwrap(),
        table["offset_m"].as_float().unwrap(),
    )
}

#[test]
fn fits_a_log_with_and_without_the_offset() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("hover-tests.csv");
    std::fs::write(&log, LOG).unwrap();
    let line = dir.path().join("line.toml");
    let origin = dir.path().join("origin.toml");
    let log_arg = log.to_str().unwrap();
    assert_success(&looming(&[
        "calibrate-oscillation",
        log_arg,
        "-o",
        line.to_str().unwrap(),
    ]));
    let output = looming(&[
        "calibrate-oscillation",
        log_arg,
        "--through-origin",
        "-o",
        origin.to_str().unwrap(),
    ]);
    assert_success(&output);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(stdout.contains("fit over 5 tests"), "{stdout}");
    let origin_text = std::fs::read_to_string(&origin).unwrap();
    assert!(
        origin_text.starts_with("# looming calibrate-oscillation "),
        "{origin_text}"
    );
    assert!(
        origin_text
            .lines()
            .next()
            .unwrap()
            .contains("--through-origin")
    );
    let (slope, offset) = slope_and_offset(&origin_text);
    assert_eq!(offset, 0.0);
    assert!((slope - 0.05).abs() < 0.001, "{slope}");
    let (line_slope, line_offset) = slope_and_offset(&std::fs::read_to_string(&line).unwrap());
    assert!(
        line_offset != 0.0 && line_offset.abs() < 0.1,
        "{line_offset}"
    );
    assert!((line_slope - 0.05).abs() < 0.003, "{line_slope}");
}

#[test]
fn a_bad_row_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("hover-tests.csv");
    std::fs::write(&log, "gain,height\n20,1\n-3,2\n").unwrap();
    let output = looming(&[
        "calibrate-oscillation",
        log.to_str().unwrap(),
        "--through-origin",
    ]);
    assert_fails(&output, &["hover-tests.csv", "gain", "-3"]);
}
