//! `looming estimate LOG.csv -o OUT.csv` with the bytes as the log: the
//! measurements reader, then the whole estimator loop and the output
//! writer. The first byte's low bits (also part of the CSV) pick the
//! options, so every estimator path is fuzzed: bit 0 `--filter ekf-bias`
//! (else `ekf`), bit 1 `--gate`, bit 2 `--height-floor 0.1`, bit 3
//! `--update-iterations 3`.

use clap::Parser;
use looming::commands::estimate::{self, EstimateArgs};

#[derive(Debug, Parser)]
struct Cli {
    #[command(flatten)]
    args: EstimateArgs,
}

/// Runs one input (see the module doc).
pub fn run(data: &[u8]) {
    let Ok(dir) = tempfile::tempdir() else { return };
    let log = dir.path().join("log.csv");
    let out = dir.path().join("out.csv");
    if std::fs::write(&log, data).is_err() {
        return;
    }
    let (Some(log), Some(out)) = (log.to_str(), out.to_str()) else {
        return;
    };
    let options = data.first().copied().unwrap_or(0);
    let mut argv = vec!["estimate", log, "-o", out, "--filter"];
    argv.push(if options & 1 == 1 { "ekf-bias" } else { "ekf" });
    if options & 2 == 2 {
        argv.push("--gate");
    }
    if options & 4 == 4 {
        argv.extend(["--height-floor", "0.1"]);
    }
    if options & 8 == 8 {
        argv.extend(["--update-iterations", "3"]);
    }
    if let Ok(cli) = Cli::try_parse_from(argv) {
        let _ = estimate::run(&cli.args);
    }
}
