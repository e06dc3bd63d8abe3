//! The `looming` command-line tool's modules as a library: the file
//! formats and safe output ([`io`]), the subcommands ([`commands`]), plots
//! ([`plot`]) and one-line argument errors ([`args`]).
//!
//! The binary (`src/main.rs`) only parses the command line and reports
//! errors; the Python package (`crates/looming-py`) calls the same readers
//! and commands, so both give the same numbers and the same messages.

pub mod args;
pub mod commands;
pub mod io;
pub mod plot;
