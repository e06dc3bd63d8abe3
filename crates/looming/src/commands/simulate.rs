//! `looming simulate`: run a scenario (built-in name or TOML file) and
//! write `trace.csv`, `summary.json` and `plot.png` into the output folder.

use std::io::IsTerminal as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use looming_sim::metrics::RunSummary;
use looming_sim::scenario::{BUILTIN_NAMES, Scenario, builtin};

use crate::io::atomic::write_atomically;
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

/// Loads a scenario by file path or built-in name.
pub fn load_scenario(name_or_path: &str) -> Result<Scenario> {
    let path = Path::new(name_or_path);
    if path.is_file() {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        return Scenario::from_toml(&text).with_context(|| format!("{}", path.display()));
    }
    match builtin(name_or_path) {
        Some(text) => {
            Scenario::from_toml(text).with_context(|| format!("built-in scenario {name_or_path}"))
        }
        None => bail!(
            "unknown scenario `{name_or_path}`: no such file, and not a built-in ({})",
            BUILTIN_NAMES.join(", ")
        ),
    }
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

/// Runs `looming simulate`.
pub fn run(args: &SimulateArgs) -> Result<()> {
    let scenario = load_scenario(&args.scenario)?;
    let output = args
        .output
        .clone()
        .unwrap_or_else(|| Path::new("out").join(&scenario.name));
    let summaries = run_scenario(&scenario, &output)?;
    for run in &summaries {
        println!("{}", describe(run));
    }
    println!("wrote {}", output.display());
    Ok(())
}

/// Simulates `scenario` and writes `trace.csv`, `summary.json` and
/// `plot.png` into `output`; returns the runs' summaries.
pub fn run_scenario(scenario: &Scenario, output: &Path) -> Result<Vec<RunSummary>> {
    std::fs::create_dir_all(output)
        .with_context(|| format!("cannot create {}", output.display()))?;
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
    write_atomically(&output.join("trace.csv"), trace_csv(&runs).as_bytes())?;
    write_atomically(&output.join("summary.json"), format!("{json}\n").as_bytes())?;
    let title = if scenario.description.is_empty() {
        scenario.name.clone()
    } else {
        scenario.description.clone()
    };
    write_png(&landing_figure(&title, &runs), &output.join("plot.png"))?;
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
