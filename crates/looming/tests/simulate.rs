//! End-to-end tests of `looming simulate` on the built-in paper scenarios
//! and on bad scenario files.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use common::looming;

#[test]
fn fig5_writes_trace_summary_and_plot() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("fig5");
    let result = looming(&["simulate", "fig5", "-o", out.to_str().unwrap()]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let run = &summary["runs"][0];
    assert_eq!(run["name"], "fig5");
    assert!(run["touchdown_time_s"].is_null());
    assert!(run["height_rel_rmse"].as_f64().unwrap() < 0.02);
    assert!(run["velocity_rmse_mps"].as_f64().is_some());
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), 3001);
    assert!(trace.starts_with("run,t,height,velocity,divergence,divergence_measured,"));
    let png = std::fs::read(out.join("plot.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
    let image = image::load_from_memory(&png).unwrap();
    assert!(image.height() > 1000, "five panels");
}

#[test]
fn fig3_scenario_file_runs_like_the_builtin() {
    let dir = tempfile::tempdir().unwrap();
    let file = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenarios/fig3.toml");
    for (source, folder) in [("fig3", "builtin"), (file, "file")] {
        let out = dir.path().join(folder);
        let result = looming(&["simulate", source, "-o", out.to_str().unwrap()]);
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
    }
    let builtin = std::fs::read(dir.path().join("builtin/trace.csv")).unwrap();
    let file = std::fs::read(dir.path().join("file/trace.csv")).unwrap();
    assert_eq!(builtin, file);
}

#[test]
fn streamed_trace_and_summary_equal_those_of_the_whole_traces() {
    // Six runs in parallel, each streamed to its own part of trace.csv.
    let dir = tempfile::tempdir().unwrap();
    let file = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig7-ideal.toml"
    );
    let out = dir.path().join("fig7-ideal");
    let result = looming(&["simulate", file, "-o", out.to_str().unwrap()]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let scenario =
        looming_sim::scenario::Scenario::from_toml(&std::fs::read_to_string(file).unwrap())
            .unwrap();
    let runs = looming_sim::run::simulate(&scenario, &|_| {}).unwrap();
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert!(
        trace == looming::io::trace_csv::trace_csv(&runs),
        "trace.csv differs"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    // Through text both ways: serde_json's parser may round the last bit.
    let expected: Vec<serde_json::Value> = runs
        .iter()
        .map(|run| {
            let text = serde_json::to_string(&looming_sim::metrics::RunSummary::of(run)).unwrap();
            serde_json::from_str(&text).unwrap()
        })
        .collect();
    assert_eq!(summary["runs"], serde_json::Value::Array(expected));
    let mut files: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|entry| entry.unwrap().file_name().into_string().unwrap())
        .collect();
    files.sort();
    assert_eq!(files, ["plot.png", "summary.json", "trace.csv"]);
}

#[test]
fn a_long_run_is_written_whole_and_plotted_decimated() {
    // 40,001 samples at 20 Hz: twice what the plot keeps of one run.
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig5.toml"
    ))
    .unwrap();
    let duration = text
        .lines()
        .find(|line| line.starts_with("duration_s"))
        .unwrap();
    let file = dir.path().join("long.toml");
    std::fs::write(&file, text.replace(duration, "duration_s = 2000.0")).unwrap();
    let out = dir.path().join("long");
    let result = looming(&[
        "simulate",
        file.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let samples = summary["runs"][0]["samples"].as_u64().unwrap() as usize;
    assert!(samples > 20_000, "{samples} samples");
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    assert_eq!(trace.lines().count(), samples + 1);
    let png = std::fs::read(out.join("plot.png")).unwrap();
    assert_eq!(&png[1..4], b"PNG");
}

fn refused(toml: &str) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, toml).unwrap();
    let out = dir.path().join("out");
    let result = looming(&[
        "simulate",
        path.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(result.status.code(), Some(2));
    assert!(!out.exists(), "output written for a refused scenario");
    let stderr = String::from_utf8(result.stderr).unwrap();
    assert!(stderr.contains("bad.toml"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    stderr
}

#[test]
fn bad_scenarios_are_refused_naming_the_key() {
    let fig3 = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig3.toml"
    ))
    .unwrap();
    let unknown = refused(&fig3.replace("[vehicle]", "[vehicle]\nheigth_m = 2.0"));
    assert!(unknown.contains("heigth_m"), "{unknown}");
    let missing = refused(&fig3.replace("sample_rate_hz = 100.0", ""));
    assert!(missing.contains("sample_rate_hz"), "{missing}");
    let negative = refused(&fig3.replace("height_m = 4.0", "height_m = -4.0"));
    assert!(negative.contains("vehicle.height_m"), "{negative}");
    let zero_rate = refused(&fig3.replace("sample_rate_hz = 100.0", "sample_rate_hz = 0.0"));
    assert!(zero_rate.contains("sample_rate_hz"), "{zero_rate}");
}

#[test]
fn unknown_scenario_name_lists_the_builtins() {
    let result = looming(&["simulate", "fig42"]);
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8(result.stderr).unwrap();
    assert!(
        stderr.contains("fig3") && stderr.contains("fig5"),
        "{stderr}"
    );
}

#[test]
fn demo_lands_with_the_camera_in_the_loop() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let result = looming(&["demo", "-o", out.to_str().unwrap()]);
    assert!(
        result.status.success(),
        "{}",
        String::from_utf8_lossy(&result.stderr)
    );
    let stdout = String::from_utf8(result.stdout).unwrap();
    assert!(stdout.contains("touchdown at"), "{stdout}");
    assert!(stdout.contains("plot.png"), "{stdout}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let run = &summary["runs"][0];
    assert!(run["touchdown_speed_mps"].as_f64().unwrap() < 0.5);
    assert!(run["height_rel_rmse"].as_f64().unwrap() < 0.10);
    // The trace has the vision's corner counts.
    let trace = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let second: Vec<&str> = trace.lines().nth(2).unwrap().split(',').collect();
    let corners: usize = second[12].parse().unwrap();
    let tracked: usize = second[13].parse().unwrap();
    assert!(
        corners >= 20 && tracked >= 20 && tracked <= corners,
        "{second:?}"
    );
}

#[test]
fn demo_refuses_an_unknown_texture() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let result = looming(&["demo", "--texture", "marble", "-o", out.to_str().unwrap()]);
    assert_eq!(result.status.code(), Some(2));
    let stderr = String::from_utf8(result.stderr).unwrap();
    assert!(stderr.contains("marble"), "{stderr}");
    assert!(!out.exists());
}
