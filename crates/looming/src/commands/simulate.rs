//! `looming simulate`: run a scenario (built-in name or TOML file) and
//! write `trace.csv`, `summary.json` and `plot.png` into the output folder.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use looming_sim::metrics::RunSummary;
use looming_sim::scenario::{BUILTIN_NAMES, Scenario, ScenarioError, builtin};

use crate::io::atomic::write_atomically;
use crate::io::overwrite::refuse_overwriting_inputs;
use crate::io::staging::StagedFolder;
use crate::io::trace_csv::trace_csv;
use crate::plot::{landing_figure, write_png};

/// Arguments of `looming simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    #[arg(help = crate::args::choices::scenario_help())]
    scenario: String,
    /// Output folder (default `out/<scenario name>`).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
}

/// What `summary.json` holds.
#[derive(Debug, serde::Serialize)]
struct Summary<'a> {
    scenario: &'a str,
    description: &'a str,
    runs: Vec<RunSummary>,
}

/// Largest scenario file read (bytes): a scenario is a page of settings,
/// and a bigger file (a million `[[runs]]`) would only exhaust memory.
pub const MAX_SCENARIO_BYTES: u64 = 1 << 20;

/// Loads a scenario by file path or built-in name.
pub fn load_scenario(name_or_path: &str) -> Result<Scenario> {
    let path = Path::new(name_or_path);
    let name = path.display();
    if let Some(text) = builtin(name_or_path)
        && !path.exists()
    {
        return parse_scenario(text, &format!("built-in scenario {name_or_path}"));
    }
    let metadata = match std::fs::metadata(path) {
        Ok(metadata) => metadata,
        Err(_) => bail!(
            "unknown scenario `{name_or_path}`: no such file, and not a built-in ({})",
            BUILTIN_NAMES.join(", ")
        ),
    };
    if metadata.is_dir() {
        bail!(
            "{name} is a folder, not a scenario file (a TOML file, or a built-in: {})",
            BUILTIN_NAMES.join(", ")
        );
    }
    if metadata.len() > MAX_SCENARIO_BYTES {
        bail!(
            "{name}: {} bytes is more than the {MAX_SCENARIO_BYTES} bytes a scenario file may have",
            metadata.len()
        );
    }
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {name}"))?;
    let text = String::from_utf8(bytes).map_err(|error| {
        anyhow::anyhow!(
            "{name}: not UTF-8 text (invalid byte at offset {})",
            error.utf8_error().valid_up_to()
        )
    })?;
    parse_scenario(&text, &name.to_string())
}

/// Parses a scenario; a TOML error is one line (`--verbose` adds the
/// snippet that shows where).
fn parse_scenario(text: &str, name: &str) -> Result<Scenario> {
    Scenario::from_toml(text).map_err(|error| {
        let snippet = match &error {
            ScenarioError::Parse(message) if crate::args::verbose() => {
                format!("\n{}", message.snippet())
            }
            _ => String::new(),
        };
        anyhow::anyhow!("{name}: {error}{snippet}")
    })
}

/// A progress bar on a terminal, hidden otherwise.
pub fn progress_bar(total: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    if let Ok(style) = ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} ({eta})") {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_message(what.to_owned());
    bar
}

/// The files `simulate` and `demo` write into their output folder.
pub const OUTPUT_FILES: [&str; 3] = ["trace.csv", "summary.json", "plot.png"];

/// Runs `looming simulate`.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let scenario = load_scenario(&args.scenario)?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scenario.name));
    let scenario_file = Path::new(&args.scenario);
    if scenario_file.is_file() {
        for file in OUTPUT_FILES {
            refuse_overwriting_inputs(&output.join(file), &[scenario_file.to_path_buf()])?;
        }
    }
    let summaries = run_scenario(&scenario, &output)?;
    for run in &summaries {
        println!("{}", describe(run));
    }
    println!("wrote {}", output.display());
    Ok(())
}

/// Simulates `scenario` and writes `trace.csv`, `summary.json` and
/// `plot.png` into `output`, all three or none (see
/// [`crate::io::staging`]); returns the runs' summaries.
pub fn run_scenario(scenario: &Scenario, output: &Path) -> Result<Vec<RunSummary>> {
    let mut folder = StagedFolder::new(output)?;
    let bar = progress_bar(
        looming_sim::run::total_sample_count(scenario) as u64,
        &scenario.name,
    );
    let runs = looming_sim::run::simulate(scenario, &|done| bar.inc(done))
        .with_context(|| format!("scenario {}", scenario.name))?;
    bar.finish_and_clear();

    let summary = Summary {
        scenario: &scenario.name,
        description: &scenario.description,
        runs: runs.iter().map(RunSummary::of).collect(),
    };
    let json = serde_json::to_string_pretty(&summary).context("cannot encode the summary")?;
    let [trace, summary_json, plot] = OUTPUT_FILES;
    write_atomically(&folder.file(trace), trace_csv(&runs).as_bytes())?;
    write_atomically(&folder.file(summary_json), format!("{json}\n").as_bytes())?;
    let title = if scenario.description.is_empty() {
        scenario.name.clone()
    } else {
        scenario.description.clone()
    };
    write_png(&landing_figure(&title, &runs), &folder.file(plot))?;
    folder.commit()?;
    Ok(summary.runs)
}

/// One line about a run: touchdown and height error.
pub fn describe(run: &RunSummary) -> String {
    let touchdown = match (run.touchdown_time_s, run.touchdown_speed_mps) {
        (Some(time_s), Some(speed_mps)) => {
            format!("touchdown at {time_s:.2} s, {speed_mps:.3} m/s")
        }
        _ => format!(
            "no touchdown (final height {:.3} m)",
            run.final_height_m.unwrap_or(f64::NAN)
        ),
    };
    let height = run
        .height_rel_rmse
        .map_or_else(|| "n/a".to_owned(), |e| format!("{:.2} %", 100.0 * e));
    format!(
        "{}: {touchdown}; height error (rel. RMS) {height}",
        run.name
    )
}
