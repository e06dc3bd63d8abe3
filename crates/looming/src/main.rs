//! `looming`: height and vertical velocity from flow divergence, on the
//! command line. Each subcommand lives in its own file under `commands/`;
//! this file only parses the command line and reports errors.
//!
//! Errors are printed once, on one line (`error: <context>: <cause>`), and
//! the process exits with status 2. Output files are written whole or not
//! at all (see [`looming::io::atomic`]).

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use looming::{args, commands};

/// Height and vertical velocity from a downward camera's flow divergence.
#[derive(Debug, Parser)]
#[command(name = "looming", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// The main job: a camera-in-the-loop landing (the paper's Fig. 8) with plots.
    Demo(commands::demo::DemoArgs),
    /// Estimate height and velocity from a measurements log (t,divergence,accel),
    /// or from a recorded flight (frames or video) with its IMU log.
    Estimate(commands::estimate::EstimateArgs),
    /// Render a synthetic downward-camera sequence with ground truth.
    Render(Box<commands::render::RenderArgs>),
    /// Flow divergence of every frame pair of a sequence directory or video.
    Divergence(commands::divergence::DivergenceArgs),
    /// Run a simulation scenario (a built-in, see `simulate --help`, or a TOML file) and plot it.
    Simulate(commands::simulate::SimulateArgs),
}

/// Exit status for any failure: bad input, unreadable or unwritable files.
const EXIT_FAILURE: u8 = 2;

fn main() -> ExitCode {
    let cli: Cli = match args::parse(ExitCode::from(EXIT_FAILURE)) {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    let result = match cli.command {
        Command::Demo(args) => commands::demo::run(&args),
        Command::Estimate(args) => commands::estimate::run(&args),
        Command::Render(args) => commands::render::run(&args),
        Command::Divergence(args) => commands::divergence::run(&args),
        Command::Simulate(args) => commands::simulate::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error:#}");
            ExitCode::from(EXIT_FAILURE)
        }
    }
}
