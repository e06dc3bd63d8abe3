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
    /// Longer error messages (a scenario's TOML error with the line it is on).
    #[arg(long, global = true)]
    verbose: bool,
    #[command(subcommand)]
    command: Command,
}

// Every subcommand takes negative numbers as values the same way
// (`--height-floor -1` reaches the command's own range check, as
// `--q -1` does); no subcommand has a short flag that is a digit.
#[derive(Debug, Subcommand)]
enum Command {
    /// The main job: a camera-in-the-loop landing (the paper's Fig. 8) with plots.
    #[command(allow_negative_numbers = true)]
    Demo(commands::demo::DemoArgs),
    /// Estimate height and velocity from a measurements log (t,divergence,accel),
    /// or from a recorded flight (frames or video) with its IMU log.
    #[command(allow_negative_numbers = true)]
    Estimate(commands::estimate::EstimateArgs),
    /// Render a synthetic downward-camera sequence with ground truth.
    #[command(allow_negative_numbers = true)]
    Render(Box<commands::render::RenderArgs>),
    /// Flow divergence of every frame pair of a sequence directory or video.
    #[command(allow_negative_numbers = true)]
    Divergence(commands::divergence::DivergenceArgs),
    /// Run a simulation scenario (a built-in, see `simulate --help`, or a TOML file) and plot it.
    #[command(allow_negative_numbers = true)]
    Simulate(commands::simulate::SimulateArgs),
    /// Monte Carlo sweep of a scenario: N landings with settings drawn from its [sweep] table.
    #[command(allow_negative_numbers = true)]
    Sweep(Box<commands::sweep::SweepArgs>),
    /// Fit the height-from-oscillation-onset relation from hover tests
    /// (logs with columns gain,height, or simulated scenarios).
    #[command(allow_negative_numbers = true)]
    CalibrateOscillation(commands::calibrate_oscillation::CalibrateOscillationArgs),
}

/// Exit status for any failure: bad input, unreadable or unwritable files.
const EXIT_FAILURE: u8 = 2;

fn main() -> ExitCode {
    let cli: Cli = match args::parse(ExitCode::from(EXIT_FAILURE)) {
        Ok(cli) => cli,
        Err(code) => return code,
    };
    args::set_verbose(cli.verbose);
    looming::io::cleanup::install_interrupt_handler();
    let result = match cli.command {
        Command::Demo(args) => commands::demo::run(&args),
        Command::Estimate(args) => commands::estimate::run(&args),
        Command::Render(args) => commands::render::run(&args),
        Command::Divergence(args) => commands::divergence::run(&args),
        Command::Simulate(args) => commands::simulate::run(&args),
        Command::Sweep(args) => commands::sweep::run(&args),
        Command::CalibrateOscillation(args) => commands::calibrate_oscillation::run(&args),
    };
    looming::io::cleanup::wait_if_interrupted();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {}", args::error_line(&error));
            ExitCode::from(EXIT_FAILURE)
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory as _;

    use super::Cli;

    /// Negative numbers parse the same way in every subcommand.
    #[test]
    fn every_subcommand_takes_negative_numbers() {
        let cli = Cli::command();
        for subcommand in cli.get_subcommands() {
            assert!(
                subcommand.is_allow_negative_numbers_set(),
                "looming {} does not take negative numbers",
                subcommand.get_name()
            );
        }
    }
}
