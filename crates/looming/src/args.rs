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
use std::sync::atomic::{AtomicBool, Ordering};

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

/// A number for a message: as Rust prints it when that is short, else in
/// scientific notation (`1e308`, not 309 digits).
pub fn number(value: f64) -> String {
    let plain = value.to_string();
    if plain.len() <= 16 {
        plain
    } else {
        format!("{value:e}")
    }
}

/// Whether `--verbose` was given.
static VERBOSE: AtomicBool = AtomicBool::new(false);

/// Records `--verbose` (the binary calls this once after parsing).
pub fn set_verbose(verbose: bool) {
    VERBOSE.store(verbose, Ordering::Relaxed);
}

/// Whether `--verbose` was given: errors then add detail (a TOML
/// snippet) on further lines.
pub fn verbose() -> bool {
    VERBOSE.load(Ordering::Relaxed)
}

/// An error and its causes on one line, `context: cause: cause`, each
/// cause once: a cause whose text the line already ends with (a library
/// error that prints its source and also reports it as its source) is not
/// repeated.
pub fn error_line(error: &anyhow::Error) -> String {
    let mut line = String::new();
    for cause in error.chain() {
        let text = cause.to_string();
        if text.is_empty() || line.ends_with(&text) {
            continue;
        }
        if !line.is_empty() {
            line.push_str(": ");
        }
        line.push_str(&text);
    }
    line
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
    fn long_numbers_are_printed_short() {
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(-1.0), "-1");
        assert_eq!(number(1e308), "1e308");
        assert_eq!(number(1.5e-30), "1.5e-30");
    }

    #[test]
    fn error_line_names_each_cause_once() {
        #[derive(Debug)]
        struct Inner;
        impl std::fmt::Display for Inner {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("height estimate 0 m is not positive")
            }
        }
        impl std::error::Error for Inner {}
        #[derive(Debug)]
        struct Outer(Inner);
        impl std::fmt::Display for Outer {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, "estimator at t = 1.000 s: {}", self.0)
            }
        }
        impl std::error::Error for Outer {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        let error = anyhow::Error::new(Outer(Inner)).context("scenario fig3");
        assert_eq!(
            error_line(&error),
            "scenario fig3: estimator at t = 1.000 s: height estimate 0 m is not positive"
        );
    }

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
