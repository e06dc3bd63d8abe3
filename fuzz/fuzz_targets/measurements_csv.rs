//! `looming estimate LOG.csv -o OUT.csv` on arbitrary bytes as the log:
//! the measurements reader and the whole estimator loop (both filters)
//! must answer with an error or an output, never a panic.
#![no_main]

use clap::Parser;
use libfuzzer_sys::fuzz_target;
use looming::commands::estimate::EstimateArgs;

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: EstimateArgs,
}

fuzz_target!(|data: &[u8]| {
    let Ok(dir) = tempfile::tempdir() else { return };
    let log = dir.path().join("log.csv");
    let out = dir.path().join("out.csv");
    if std::fs::write(&log, data).is_err() {
        return;
    }
    // The first byte picks the filter, so both are fuzzed.
    let filter = if data.first().is_some_and(|b| b & 1 == 1) { "ekf-bias" } else { "ekf" };
    let argv = ["estimate", log.to_str().unwrap_or(""), "-o", out.to_str().unwrap_or(""), "--filter", filter];
    if let Ok(cli) = Cli::try_parse_from(argv) {
        let _ = looming::commands::estimate::run(&cli.args);
    }
});
