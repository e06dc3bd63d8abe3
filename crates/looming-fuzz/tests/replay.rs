//! The fuzz targets' bodies on the stable compiler: every checked-in input
//! (`fuzz/seeds/`, `fuzz/corpus/`, `fuzz/regressions/`, and the repo's
//! scenarios and example log) and a bounded number of seeded mutations of
//! them. A panic fails the test and names the input (generated ones are
//! written to `target/fuzz-failures/`, to add to `fuzz/regressions/`); so
//! does an input that takes longer than the target's `timeout_s`
//! (libFuzzer's `-timeout` in `scripts/fuzz.sh`).
//!
//! `LOOMING_FUZZ_INPUTS` (default 100) is the number of generated inputs
//! per target, `LOOMING_FUZZ_SEED` (default 1) their seed.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use looming_core::rng::SplitMix64;
use looming_fuzz::{Target, mutate::mutate, target};

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn files_in(dir: &Path, extension: Option<&str>) -> Vec<PathBuf> {
    let Ok(items) = std::fs::read_dir(dir) else {
        return Vec::new();
    };
    let mut files: Vec<PathBuf> = items
        .map(|item| item.unwrap().path())
        .filter(|path| path.is_file())
        .filter(|path| extension.is_none_or(|e| path.extension().is_some_and(|x| x == e)))
        .collect();
    files.sort();
    files
}

/// Every checked-in input of `target`, with its path.
fn checked_in(target: &Target) -> Vec<(PathBuf, Vec<u8>)> {
    let fuzz = repo().join("fuzz");
    let mut paths = Vec::new();
    for folder in ["seeds", "corpus", "regressions"] {
        paths.extend(files_in(&fuzz.join(folder).join(target.name), None));
    }
    match target.name {
        "scenario_toml" => {
            paths.extend(files_in(&repo().join("scenarios"), Some("toml")));
            paths.extend(files_in(&repo().join("examples"), Some("toml")));
        }
        "measurements_csv" => paths.push(repo().join("examples/flight.csv")),
        _ => {}
    }
    paths
        .into_iter()
        .map(|path| (path.clone(), std::fs::read(&path).unwrap()))
        .collect()
}

/// Runs one input; a panic or a timeout is an error naming `label`.
fn run_one(target: &Target, data: &[u8], label: &str) -> Result<(), String> {
    let timeout = Duration::from_secs(target.timeout_s);
    let start = Instant::now();
    let outcome = catch_unwind(AssertUnwindSafe(|| (target.body)(data)));
    let elapsed = start.elapsed();
    if outcome.is_err() {
        return Err(format!("{}: {label} panicked", target.name));
    }
    if elapsed > timeout {
        return Err(format!(
            "{}: {label} took {elapsed:?} (limit {timeout:?})",
            target.name
        ));
    }
    Ok(())
}

fn env_number(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn replay_checked_in(name: &str) {
    let target = target(name).unwrap();
    let inputs = checked_in(target);
    assert!(
        !inputs.is_empty(),
        "{name}: no checked-in inputs (fuzz/corpus/{name}/ is missing)"
    );
    let failures: Vec<String> = inputs
        .iter()
        .filter_map(|(path, data)| run_one(target, data, &path.display().to_string()).err())
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} inputs failed:\n{}",
        failures.len(),
        inputs.len(),
        failures.join("\n")
    );
    eprintln!("{name}: {} checked-in inputs ran cleanly", inputs.len());
}

fn replay_generated(name: &str) {
    let target = target(name).unwrap();
    let inputs = checked_in(target);
    assert!(!inputs.is_empty(), "{name}: no checked-in inputs to mutate");
    let count = env_number("LOOMING_FUZZ_INPUTS", 100);
    let seed = env_number("LOOMING_FUZZ_SEED", 1);
    let mut rng = SplitMix64::new(
        seed ^ name
            .bytes()
            .fold(0u64, |h, b| h.wrapping_mul(31) ^ u64::from(b)),
    );
    let start = Instant::now();
    let mut failures = Vec::new();
    for k in 0..count {
        let base = &inputs[rng.next_below(inputs.len() as u32) as usize].1;
        let other = &inputs[rng.next_below(inputs.len() as u32) as usize].1;
        let data = mutate(base, other, target.max_len, &mut rng);
        if let Err(error) = run_one(target, &data, &format!("generated input {k} (seed {seed})")) {
            let dir = repo().join("target/fuzz-failures");
            let path = dir.join(format!("{name}-seed{seed}-{k}"));
            let _ = std::fs::create_dir_all(&dir).and_then(|()| std::fs::write(&path, &data));
            failures.push(format!("{error}; input written to {}", path.display()));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {count} generated inputs failed:\n{}",
        failures.len(),
        failures.join("\n")
    );
    eprintln!(
        "{name}: {count} generated inputs (seed {seed}) ran cleanly in {:?}",
        start.elapsed()
    );
}

macro_rules! replay_tests {
    ($($name:ident),* $(,)?) => {
        mod checked_in {
            $(#[test] fn $name() { super::replay_checked_in(stringify!($name)); })*
        }
        mod generated {
            $(#[test] fn $name() { super::replay_generated(stringify!($name)); })*
        }
    };
}

replay_tests!(
    measurements_csv,
    imu_csv,
    frames_csv,
    scenario_toml,
    sequence_image,
    pipeline_process
);

#[test]
fn every_target_is_replayed() {
    let replayed = [
        "measurements_csv",
        "imu_csv",
        "frames_csv",
        "scenario_toml",
        "sequence_image",
        "pipeline_process",
    ];
    let names: Vec<&str> = looming_fuzz::TARGETS.iter().map(|t| t.name).collect();
    assert_eq!(names, replayed);
}
