//! Command-line parsing with one-line errors.
//!
//! clap reports a usage error over several lines (message, tip, usage,
//! "for more information"). looming prints every error once, on one line,
//! and exits with status 2; this keeps clap's message and tip on that line
//! and drops the usage block (`--help` has it). `--help` and `--version`
//! print as usual and exit with status 0.

pub mod camera;
pub mod choices;
pub mod vision;

use std::process::ExitCode;

use clap::Parser;
use clap::error::ErrorKind;

/// Parses the command line, or prints the error on one line and returns
/// the exit code to leave with.
pub fn parse<T: Parser>(failure: ExitCode) -> Result<T, ExitCode> {
    let error = match T::try_parse() {
        Ok(parsed) => return Ok(parsed),
        Err(error) => error,
    };
    if !error.use_stderr() {
        // --help, --version.
        let _ = error.print();
        return Err(ExitCode::SUCCESS);
    }
    if error.kind() == ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand {
        // `looming` alone: the help is the useful answer.
        let _ = error.print();
        return Err(failure);
    }
    eprintln!("{}", one_line(&error.render().to_string()));
    Err(failure)
}

/// clap's message and tip on one line, without the usage block.
fn one_line(rendered: &str) -> String {
    let parts: Vec<&str> = rendered
        .lines()
        .map(str::trim)
        .take_while(|line| !line.starts_with("Usage:") && !line.starts_with("For more information"))
        .filter(|line| !line.is_empty())
        .collect();
    let line = parts.join(" ");
    if line.starts_with("error:") {
        line
    } else {
        format!("error: {line}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_message_and_tip_drops_usage() {
        let rendered = "error: unexpected argument '-1' found\n\n  tip: to pass '-1' as a value, use '-- -1'\n\nUsage: looming render [OPTIONS] <OUT_DIR>\n\nFor more information, try '--help'.\n";
        assert_eq!(
            one_line(rendered),
            "error: unexpected argument '-1' found tip: to pass '-1' as a value, use '-- -1'"
        );
        let missing = "error: the following required arguments were not provided:\n  <OUT_DIR>\n\nUsage: looming render <OUT_DIR>\n";
        assert_eq!(
            one_line(missing),
            "error: the following required arguments were not provided: <OUT_DIR>"
        );
    }
}
