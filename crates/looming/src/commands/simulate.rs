//! `looming simulate`: run a scenario (built-in name or TOML file) and
//! write `trace.csv`, `summary.json` and `plot.png` into the output folder.

use std::fs;
use std::io::{BufRead as _, BufReader, BufWriter, IsTerminal as _, Write as _};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use looming_sim::metrics::{RunSummary, RunSummaryBuilder};
use looming_sim::run::SampleSink;
use looming_sim::scenario::{BUILTIN_NAMES, Scenario, ScenarioError, builtin};
use looming_sim::trace::{RunTrace, Sample};
use rayon::prelude::*;

use crate::io::atomic::{plain, write_atomically};
use crate::io::overwrite::refuse_overwriting_inputs;
use crate::io::staging::StagedFolder;
use crate::io::trace_csv::{INNOVATION_COLUMN, TRACE_HEADER, push_row};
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
    // A built-in name is the built-in unless a file has that name: a
    // folder of the same name (`-o fig8` of an earlier run) is not a
    // scenario.
    if let Some(text) = builtin(name_or_path)
        && !path.is_file()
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

/// Samples of all runs together kept for `plot.png` (about 200 bytes
/// each): a run of `n` samples keeps every k-th, k = ⌈n / budget⌉, with
/// the budget this shared among the runs (at most
/// [`PLOT_SAMPLES_PER_RUN`] each). `trace.csv` has every sample.
pub const PLOT_SAMPLES: usize = 200_000;
/// At most this many samples of one run are kept for the plot.
pub const PLOT_SAMPLES_PER_RUN: usize = 20_000;

/// Simulates `scenario` and writes `trace.csv`, `summary.json` and
/// `plot.png` into `output`, all three or none (see
/// [`crate::io::staging`]); returns the runs' summaries.
///
/// The runs fly in parallel, each streaming its rows to a file of its own
/// in the staging folder (joined into `trace.csv` in run order at the
/// end) and its figures to a [`RunSummaryBuilder`]: memory holds the
/// plot's samples only ([`PLOT_SAMPLES`]), whatever the runs' length.
pub fn run_scenario(scenario: &Scenario, output: &Path) -> Result<Vec<RunSummary>> {
    scenario
        .validate()
        .with_context(|| format!("scenario {}", scenario.name))?;
    let mut folder = StagedFolder::new(output)?;
    let [trace, summary_json, plot] = OUTPUT_FILES;
    let trace_path = folder.file(trace);
    let runs = scenario.expand_runs();
    let bar = progress_bar(
        looming_sim::run::total_sample_count(scenario) as u64,
        &scenario.name,
    );
    let per_run = (PLOT_SAMPLES / runs.len().max(1)).clamp(1, PLOT_SAMPLES_PER_RUN);
    let parts: Vec<PathBuf> = (0..runs.len())
        .map(|index| trace_path.with_file_name(format!(".trace-{index}.part")))
        .collect();
    let flown: Vec<Result<(RunSummary, RunTrace)>> = runs
        .par_iter()
        .zip(&parts)
        .map(|((name, run), part)| stream_run(run, name, part, per_run, &|done| bar.inc(done)))
        .collect();
    bar.finish_and_clear();
    let mut summaries = Vec::with_capacity(flown.len());
    let mut plotted = Vec::with_capacity(flown.len());
    for result in flown {
        let (summary, kept) = result.with_context(|| format!("scenario {}", scenario.name))?;
        summaries.push(summary);
        plotted.push(kept);
    }
    join_parts(&trace_path, &parts)?;

    let summary = Summary {
        scenario: &scenario.name,
        description: &scenario.description,
        runs: summaries,
    };
    let json = serde_json::to_string_pretty(&summary).context("cannot encode the summary")?;
    write_atomically(&folder.file(summary_json), format!("{json}\n").as_bytes())?;
    let title = if scenario.description.is_empty() {
        scenario.name.clone()
    } else {
        scenario.description.clone()
    };
    write_png(&landing_figure(&title, &plotted), &folder.file(plot))?;
    folder.commit()?;
    Ok(summary.runs)
}

/// Where a run's samples go: its rows to its part of `trace.csv`, its
/// figures to the summary, every `stride`-th sample (and the last) to the
/// plot.
struct StreamedRun<'a> {
    name: &'a str,
    writer: BufWriter<fs::File>,
    row: String,
    summary: RunSummaryBuilder,
    plot: Vec<Sample>,
    stride: usize,
    seen: usize,
    last: Option<Sample>,
    error: Option<std::io::Error>,
}

impl SampleSink for StreamedRun<'_> {
    fn record(&mut self, sample: &Sample) -> ControlFlow<()> {
        self.row.clear();
        push_row(&mut self.row, self.name, sample);
        if let Err(error) = self.writer.write_all(self.row.as_bytes()) {
            self.error = Some(error);
            return ControlFlow::Break(());
        }
        self.summary.record(sample);
        if self.seen.is_multiple_of(self.stride) {
            self.plot.push(*sample);
            self.last = None;
        } else {
            self.last = Some(*sample);
        }
        self.seen += 1;
        ControlFlow::Continue(())
    }
}

/// Flies one run, its rows streamed to `part`; returns its summary and
/// the samples kept for the plot (at most about `plot_samples`).
fn stream_run(
    run: &Scenario,
    name: &str,
    part: &Path,
    plot_samples: usize,
    on_samples: &(dyn Fn(u64) + Sync),
) -> Result<(RunSummary, RunTrace)> {
    let file =
        fs::File::create(part).with_context(|| format!("cannot create {}", part.display()))?;
    let total = looming_sim::run::sample_count(run);
    let stride = total.div_ceil(plot_samples.max(1)).max(1);
    let mut sink = StreamedRun {
        name,
        writer: BufWriter::new(file),
        row: String::with_capacity(256),
        summary: RunSummaryBuilder::default(),
        plot: Vec::with_capacity(total.div_ceil(stride) + 1),
        stride,
        seen: 0,
        last: None,
        error: None,
    };
    let end = looming_sim::run::fly(run, &mut sink, on_samples)?;
    if let Some(error) = sink.error.take() {
        bail!("cannot write {}: {}", part.display(), plain(&error));
    }
    sink.writer
        .flush()
        .with_context(|| format!("cannot write {}", part.display()))?;
    if let Some(last) = sink.last.take() {
        sink.plot.push(last);
    }
    // The innovation's spread about its mean: a second pass, over the rows
    // just written (each number in its shortest exact form).
    let squared_deviations = match sink.summary.innovation_mean_per_s() {
        None => None,
        Some(mean) => Some(innovation_squared_deviations(part, name, mean)?),
    };
    let summary = sink.summary.finish(name, end.touchdown, squared_deviations);
    let kept = RunTrace {
        name: name.to_owned(),
        samples: sink.plot,
        touchdown: end.touchdown,
    };
    Ok((summary, kept))
}

/// Σ(ν − mean)² over the innovations of the rows in `part` (run `name`),
/// in row order.
fn innovation_squared_deviations(part: &Path, name: &str, mean: f64) -> Result<f64> {
    let file = fs::File::open(part).with_context(|| format!("cannot read {}", part.display()))?;
    let prefix_len = name.len() + 1;
    let mut sum = -0.0;
    for line in BufReader::new(file).lines() {
        let line = line.with_context(|| format!("cannot read {}", part.display()))?;
        // The run's name may hold anything; the cells after it are numbers.
        let cell = line
            .get(prefix_len..)
            .and_then(|cells| cells.split(',').nth(INNOVATION_COLUMN - 1))
            .unwrap_or("");
        if cell.is_empty() {
            continue;
        }
        let innovation: f64 = cell
            .parse()
            .with_context(|| format!("{}: `{cell}` is not an innovation", part.display()))?;
        sum += (innovation - mean) * (innovation - mean);
    }
    Ok(sum)
}

/// `trace.csv`: the header, then each run's part in run order (the parts
/// are removed).
fn join_parts(trace_path: &Path, parts: &[PathBuf]) -> Result<()> {
    let name = trace_path.display();
    let file = fs::File::create(trace_path).with_context(|| format!("cannot create {name}"))?;
    let mut writer = BufWriter::new(file);
    writeln!(writer, "{TRACE_HEADER}").with_context(|| format!("cannot write {name}"))?;
    for part in parts {
        let mut reader =
            fs::File::open(part).with_context(|| format!("cannot read {}", part.display()))?;
        std::io::copy(&mut reader, &mut writer).with_context(|| format!("cannot write {name}"))?;
        fs::remove_file(part).with_context(|| format!("cannot remove {}", part.display()))?;
    }
    let file = writer
        .into_inner()
        .map_err(|error| anyhow::anyhow!("cannot write {name}: {}", plain(error.error())))?;
    file.sync_all()
        .with_context(|| format!("cannot write {name}"))?;
    Ok(())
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
