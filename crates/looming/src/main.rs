//! `looming`: height and vertical velocity from flow divergence, on the
//! command line.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Height and vertical velocity from a downward camera's flow divergence.
#[derive(Debug, Parser)]
#[command(name = "looming", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {}
}
