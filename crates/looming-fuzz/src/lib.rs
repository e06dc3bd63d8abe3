//! The bodies of looming's fuzz targets: each takes arbitrary bytes and
//! feeds them to one way data gets into looming (a CSV reader, the
//! scenario and sweep parsers, image decoding into the vision pipeline,
//! [`looming_vision::Pipeline::process`]). The rule they check is the
//! project's: bad input gives an error, never a panic, a hang or unbounded
//! memory. A body returns nothing; a bug shows as a panic (or an abort).
//!
//! Two drivers run them: `fuzz/` (cargo-fuzz, libFuzzer, a nightly
//! compiler) wraps each body in `fuzz_target!`, and this crate's
//! `tests/replay.rs` replays the checked-in corpus and regressions
//! (`fuzz/corpus/TARGET/`, `fuzz/regressions/TARGET/`) plus pseudo-random
//! mutations of them ([`mutate`]) on the stable compiler, in CI.
//! docs/fuzzing.md has the commands, the run times and what was found.

pub mod bytes;
pub mod frames_csv;
pub mod imu_csv;
pub mod measurements_csv;
pub mod mutate;
pub mod pipeline_process;
pub mod scenario_toml;
pub mod sequence_image;

/// A fuzz target: its name (the folder of its corpus) and its body.
#[derive(Debug, Clone, Copy)]
pub struct Target {
    /// The cargo-fuzz target's name, also `fuzz/corpus/NAME/`.
    pub name: &'static str,
    /// Runs one input.
    pub body: fn(&[u8]),
    /// The longest input worth generating (bytes; libFuzzer's `-max_len`).
    pub max_len: usize,
    /// The longest one input may run (s; libFuzzer's `-timeout`). The
    /// largest frame looming decodes (8192² px) takes 7.4 s of CPU through
    /// `looming divergence`, so `sequence_image` gets 60 s, the others 10.
    pub timeout_s: u64,
}

/// Every target, in the order `scripts/fuzz.sh` runs them.
pub const TARGETS: &[Target] = &[
    Target {
        name: "measurements_csv",
        body: measurements_csv::run,
        max_len: 16_384,
        timeout_s: 10,
    },
    Target {
        name: "imu_csv",
        body: imu_csv::run,
        max_len: 16_384,
        timeout_s: 10,
    },
    Target {
        name: "frames_csv",
        body: frames_csv::run,
        max_len: 4_096,
        timeout_s: 10,
    },
    Target {
        name: "scenario_toml",
        body: scenario_toml::run,
        max_len: 16_384,
        timeout_s: 10,
    },
    Target {
        name: "sequence_image",
        body: sequence_image::run,
        max_len: 262_144,
        timeout_s: 60,
    },
    Target {
        name: "pipeline_process",
        body: pipeline_process::run,
        max_len: 65_536,
        timeout_s: 10,
    },
];

/// The target called `name`, if any.
pub fn target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|target| target.name == name)
}
