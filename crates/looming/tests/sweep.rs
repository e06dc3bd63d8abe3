//! End-to-end tests of `looming sweep`: determinism over threads and
//! shards, merge, resume, interruption, traces, and refused specs.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

mod common;

use std::path::{Path, PathBuf};

use common::{assert_fails, assert_success, looming};

/// fig7's landings with an ideal sensor and a few varied settings.
fn scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig7.toml"
    ))
    .unwrap()
    .replace(
        "kind = \"camera\"\ntexture = \"fine\"\nnoise_std_gray = 2.0",
        "kind = \"ideal\"\nnoise_std_per_s = 0.01",
    );
    let path = dir.join("sweep.toml");
    std::fs::write(
        &path,
        format!(
            "{text}\n[sweep.vary]\n\"estimator.height_m\" = {{ log-uniform = [1.0, 6.0] }}\n\"vehicle.trim_bias_mps2\" = {{ normal = [0.0, 0.05], min = -0.1, max = 0.1 }}\n\"timing.jitter_std_s\" = {{ uniform = [0.0, 0.004] }}\n\"sensor.noise_proportional\" = {{ uniform = [0.0, 0.1] }}\n"
        ),
    )
    .unwrap();
    path
}

fn sweep(args: &[&str]) {
    let mut all = vec!["sweep"];
    all.extend_from_slice(args);
    assert_success(&looming(&all));
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|error| panic!("{}: {error}", path.display()))
}

const OUTPUTS: [&str; 6] = [
    "runs.csv",
    "summary.json",
    "summary.md",
    "sweep.json",
    "cdf-touchdown-speed.png",
    "cdf-height-error.png",
];

#[test]
fn runs_do_not_depend_on_threads_or_shards() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path());
    let file = file.to_str().unwrap();
    let one = dir.path().join("one");
    let two = dir.path().join("two");
    sweep(&[
        file,
        "--runs",
        "60",
        "--seed",
        "5",
        "--threads",
        "1",
        "-o",
        one.to_str().unwrap(),
    ]);
    sweep(&[
        file,
        "--runs",
        "60",
        "--seed",
        "5",
        "--threads",
        "2",
        "-o",
        two.to_str().unwrap(),
    ]);
    for name in OUTPUTS {
        assert_eq!(read(&one.join(name)), read(&two.join(name)), "{name}");
    }
    let csv = String::from_utf8(read(&one.join("runs.csv"))).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with(
        "run,landing,estimator.height_m,sensor.noise_proportional,timing.jitter_std_s,vehicle.trim_bias_mps2,strategy,estimator,outcome,touchdown_time_s,touchdown_speed_mps,"
    ), "{header}");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 60);
    for (index, row) in rows.iter().enumerate() {
        assert!(row.starts_with(&format!("{index},")), "{row}");
    }
    let summary: serde_json::Value =
        serde_json::from_str(&String::from_utf8(read(&one.join("summary.json"))).unwrap()).unwrap();
    assert_eq!(summary["finished"], 60);
    assert_eq!(summary["complete"], true);
    // fig7's six landings in turn: one group each.
    assert_eq!(summary["groups"].as_array().unwrap().len(), 6);
    assert!(
        summary["overall"]["success_rate"].as_f64().unwrap() > 0.9,
        "{summary}"
    );

    // Four shards, merged, are the unsharded sweep.
    let mut shards = Vec::new();
    for shard in 0..4 {
        let out = dir.path().join(format!("shard{shard}"));
        let spec = format!("{shard}/4");
        sweep(&[
            file,
            "--runs",
            "60",
            "--seed",
            "5",
            "--shard",
            &spec,
            "-o",
            out.to_str().unwrap(),
        ]);
        shards.push(out);
    }
    let merged = dir.path().join("merged");
    let mut args = vec!["--merge"];
    args.extend(shards.iter().map(|s| s.to_str().unwrap()));
    args.extend(["-o", merged.to_str().unwrap()]);
    sweep(&args);
    for name in OUTPUTS {
        assert_eq!(read(&one.join(name)), read(&merged.join(name)), "{name}");
    }
    // A shard twice is refused.
    let again = dir.path().join("again");
    assert_fails(
        &looming(&[
            "sweep",
            "--merge",
            shards[0].to_str().unwrap(),
            shards[0].to_str().unwrap(),
            "-o",
            again.to_str().unwrap(),
        ]),
        &["given twice"],
    );
}

#[test]
fn resume_finishes_what_is_missing() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path());
    let file = file.to_str().unwrap();
    let full = dir.path().join("full");
    sweep(&[
        file,
        "--runs",
        "30",
        "--seed",
        "2",
        "--traces",
        "2",
        "-o",
        full.to_str().unwrap(),
    ]);
    assert!(full.join("traces/run-000000.csv").is_file());
    assert!(full.join("traces/run-000001.csv").is_file());
    assert!(!full.join("traces/run-000002.csv").exists());
    // An interrupted sweep: some rows, not all.
    let cut = dir.path().join("cut");
    std::fs::create_dir(&cut).unwrap();
    for name in ["sweep.json", "scenario.toml"] {
        std::fs::copy(full.join(name), cut.join(name)).unwrap();
    }
    let csv = String::from_utf8(read(&full.join("runs.csv"))).unwrap();
    let kept: Vec<&str> = csv
        .lines()
        .enumerate()
        .filter(|(line, _)| *line == 0 || (*line > 3 && *line % 3 != 0 && *line < 25))
        .map(|(_, text)| text)
        .collect();
    std::fs::write(cut.join("runs.csv"), kept.join("\n") + "\n").unwrap();
    sweep(&["--resume", cut.to_str().unwrap()]);
    for name in OUTPUTS {
        assert_eq!(read(&full.join(name)), read(&cut.join(name)), "{name}");
    }
    assert_eq!(
        read(&full.join("traces/run-000001.csv")),
        read(&cut.join("traces/run-000001.csv"))
    );
    // A finished sweep is not started again over its files.
    assert_fails(
        &looming(&["sweep", file, "--runs", "30", "-o", full.to_str().unwrap()]),
        &["already holds a sweep", "--resume"],
    );
}

#[cfg(unix)]
#[test]
fn ctrl_c_leaves_the_finished_runs_and_resume_completes_them() {
    let dir = tempfile::tempdir().unwrap();
    let file = scenario(dir.path());
    let out = dir.path().join("out");
    let child = std::process::Command::new(env!("CARGO_BIN_EXE_looming"))
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--runs",
            "400000",
            "-o",
            out.to_str().unwrap(),
        ])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Let it write a chunk or more.
    let partial = out.join("runs.csv.partial");
    let start = std::time::Instant::now();
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 200_000 {
        assert!(start.elapsed().as_secs() < 120, "no rows after 2 minutes");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let killed = std::process::Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let output = child.wait_with_output().unwrap();
    assert_fails(&output_last_line(output), &["interrupted", "--resume"]);
    let csv = String::from_utf8(read(&out.join("runs.csv"))).unwrap();
    let rows = csv.lines().count() - 1;
    assert!(rows > 0 && rows < 400_000, "{rows} rows");
    // Finished runs, in increasing order (the chunk in flight may leave
    // gaps that --resume fills).
    let indices: Vec<u64> = csv
        .lines()
        .skip(1)
        .map(|row| row.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(indices.windows(2).all(|w| w[0] < w[1]));
    let summary: serde_json::Value =
        serde_json::from_str(&String::from_utf8(read(&out.join("summary.json"))).unwrap()).unwrap();
    assert_eq!(summary["finished"].as_u64().unwrap() as usize, rows);
    assert_eq!(summary["complete"], false);
    // The first rows are those of any sweep with the same seed.
    let small = dir.path().join("small");
    sweep(&[
        file.to_str().unwrap(),
        "--runs",
        "50",
        "-o",
        small.to_str().unwrap(),
    ]);
    let small_csv = String::from_utf8(read(&small.join("runs.csv"))).unwrap();
    let head: Vec<&str> = csv.lines().take(51).collect();
    assert_eq!(head, small_csv.lines().collect::<Vec<_>>());
}

/// The process's output with only the last stderr line (the progress
/// message "interrupted: finishing…" comes first).
fn output_last_line(output: std::process::Output) -> std::process::Output {
    let stderr = String::from_utf8_lossy(&output.stderr).to_string();
    let last = stderr.lines().last().unwrap_or_default().to_owned() + "\n";
    std::process::Output {
        stderr: last.into_bytes(),
        ..output
    }
}

#[test]
fn bad_specs_are_refused_with_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../scenarios/fig3.toml"
    ))
    .unwrap();
    for (sweep, runs, says) in [
        (
            "\"vehicle.heigth_m\" = { uniform = [1.0, 2.0] }",
            "10",
            vec!["vehicle.heigth_m", "heigth_m"],
        ),
        (
            "\"vehicle.height_m\" = { uniform = [2.0, 1.0] }",
            "10",
            vec!["vehicle.height_m", "empty range"],
        ),
        (
            "\"sensor.noise_std_per_s\" = { normal = [0.01, -0.1] }",
            "10",
            vec!["negative"],
        ),
        (
            "\"vehicle.height_m\" = { uniform = [1.0, 2.0] }",
            "0",
            vec!["--runs"],
        ),
        (
            "\"vehicle.height_m\" = { uniform = [-1.0, 2.0] }",
            "10",
            vec!["vehicle.height_m", "-1"],
        ),
    ] {
        let path = dir.path().join("bad.toml");
        std::fs::write(&path, format!("{base}\n[sweep.vary]\n{sweep}\n")).unwrap();
        let out = dir.path().join("out");
        let result = looming(&[
            "sweep",
            path.to_str().unwrap(),
            "--runs",
            runs,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert_fails(&result, &says);
        assert!(!out.exists(), "{sweep}: output written");
    }
    let out = dir.path().join("out");
    assert_fails(
        &looming(&[
            "sweep",
            "fig3",
            "--runs",
            "5",
            "--shard",
            "4/4",
            "-o",
            out.to_str().unwrap(),
        ]),
        &["shard"],
    );
    assert!(!out.exists());
}
