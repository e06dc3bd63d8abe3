//! `looming sweep`: a Monte Carlo sweep of a scenario — `--runs N`
//! landings, each with its settings drawn from the scenario's `[sweep]`
//! distributions and its randomness from (seed, run index) — streamed to
//! `runs.csv` in run order and summarised in `summary.json`,
//! `summary.md` and two CDF plots.
//!
//! Memory stays bounded whatever N: runs are flown in parallel a chunk at
//! a time, each keeps only its figures (no trace unless `--traces K` asks
//! for the first K), rows go to the file as each chunk ends, and the
//! summary is read back from `runs.csv` in one pass with a bounded sketch.
//!
//! Output folder: `runs.csv`, `summary.json`, `summary.md`,
//! `cdf-touchdown-speed.png`, `cdf-height-error.png`, and what `--resume`
//! and `--merge` need: `sweep.json` (runs, seed, shard, traces, columns)
//! and `scenario.toml` (the scenario's text); `traces/run-NNNNNN.csv` with
//! `--traces`. While running, rows go to `runs.csv.partial`, renamed to
//! `runs.csv` at the end or on Ctrl-C (in-flight runs finish first; a
//! second Ctrl-C quits at once).
//!
//! `--shard I/K` flies the runs with index ≡ I (mod K); `--merge DIR… -o
//! DIR` merges shards into exactly the files one unsharded sweep writes.

use std::fs;
use std::io::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use looming_sim::scenario::{BUILTIN_NAMES, SensorConfig, builtin};
use looming_sim::sweep::stats::{GroupAccumulator, GroupSummary, Stats, SummaryBuilder};
use looming_sim::sweep::{Sweep, estimator_label, fly_and_judge, strategy_label};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::simulate::progress_bar;
use crate::io::atomic::write_atomically;
use crate::io::runs_csv::{self, RunCells, RunsReader};
use crate::io::trace_csv::trace_csv;
use crate::plot::{cdf_figure, write_png};

/// Runs flown per chunk with an ideal sensor (a few ms of work each).
const CHUNK_IDEAL: usize = 4096;
/// Runs flown per chunk and thread with the camera in the loop (seconds
/// each: rows reach the file often).
const CHUNK_CAMERA_PER_THREAD: usize = 2;

/// Arguments of `looming sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// A built-in scenario (fig3, fig7, …) or a scenario TOML file, with
    /// a `[sweep]` table of distributions (without one only the seeds vary).
    #[arg(
        required_unless_present_any = ["merge", "resume"],
        conflicts_with_all = ["merge", "resume"]
    )]
    scenario: Option<String>,
    /// Number of runs (≥ 1), over all shards.
    #[arg(long, required_unless_present_any = ["merge", "resume"], conflicts_with_all = ["merge", "resume"])]
    runs: Option<u64>,
    /// Seed of the whole sweep: run i draws from the stream of (seed, i).
    #[arg(long, default_value_t = 0, conflicts_with_all = ["merge", "resume"])]
    seed: u64,
    /// Fly only the runs with index ≡ I (mod K), e.g. `--shard 0/4`.
    #[arg(long, value_name = "I/K", value_parser = parse_shard, conflicts_with_all = ["merge", "resume"])]
    shard: Option<[u64; 2]>,
    /// Output folder (default `out/sweep-<scenario name>`).
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    /// Also write the whole trace of the runs with index below K
    /// (`traces/run-NNNNNN.csv`, the `trace.csv` columns).
    #[arg(long, value_name = "K", default_value_t = 0, conflicts_with_all = ["merge", "resume"])]
    traces: u64,
    /// Merge the output folders of shards into `-o DIR`.
    #[arg(long, value_name = "DIR", num_args = 1.., requires = "output", conflicts_with = "resume")]
    merge: Vec<PathBuf>,
    /// Finish an interrupted sweep in its output folder.
    #[arg(long, value_name = "DIR", conflicts_with = "output")]
    resume: Option<PathBuf>,
    /// Worker threads (default: one per core).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
}

fn parse_shard(text: &str) -> Result<[u64; 2], String> {
    let (i, k) = text
        .split_once('/')
        .ok_or_else(|| format!("`{text}` is not I/K (e.g. 0/4)"))?;
    let (i, k): (u64, u64) = match (i.trim().parse(), k.trim().parse()) {
        (Ok(i), Ok(k)) => (i, k),
        _ => return Err(format!("`{text}` is not I/K with whole numbers (e.g. 0/4)")),
    };
    if k == 0 || i >= k {
        return Err(format!("shard {i}/{k}: need K ≥ 1 and 0 ≤ I < K"));
    }
    Ok([i, k])
}

/// `sweep.json`: what a sweep is, for `--resume` and `--merge`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Manifest {
    /// Scenario name.
    scenario: String,
    /// Runs over all shards.
    runs: u64,
    /// Seed of the sweep.
    seed: u64,
    /// [I, K] of a shard; null for a whole sweep.
    shard: Option<[u64; 2]>,
    /// Runs with an index below this have their trace written.
    traces: u64,
    /// The columns of `runs.csv`.
    columns: Vec<String>,
}

impl Manifest {
    fn indices(&self) -> impl Iterator<Item = u64> + use<> {
        let [first, step] = self.shard.unwrap_or([0, 1]);
        (first..self.runs).step_by(step as usize)
    }

    fn planned(&self) -> u64 {
        let [first, step] = self.shard.unwrap_or([0, 1]);
        if first >= self.runs {
            0
        } else {
            (self.runs - first).div_ceil(step)
        }
    }
}

/// The text of a scenario by file path or built-in name.
fn scenario_text(name_or_path: &str) -> Result<String> {
    let path = Path::new(name_or_path);
    if path.is_file() {
        return fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()));
    }
    builtin(name_or_path).map(str::to_owned).ok_or_else(|| {
        anyhow!(
            "unknown scenario `{name_or_path}`: no such file, and not a built-in ({})",
            BUILTIN_NAMES.join(", ")
        )
    })
}

fn read_manifest(dir: &Path) -> Result<(Manifest, String)> {
    let path = dir.join("sweep.json");
    let text = fs::read_to_string(&path).with_context(|| {
        format!(
            "cannot read {}: not a sweep's output folder",
            path.display()
        )
    })?;
    let manifest: Manifest = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a sweep manifest", path.display()))?;
    let scenario_path = dir.join("scenario.toml");
    let scenario = fs::read_to_string(&scenario_path)
        .with_context(|| format!("cannot read {}", scenario_path.display()))?;
    Ok((manifest, scenario))
}

fn write_manifest(dir: &Path, manifest: &Manifest, scenario: &str) -> Result<()> {
    let json = serde_json::to_string_pretty(manifest).context("cannot encode sweep.json")?;
    write_atomically(&dir.join("scenario.toml"), scenario.as_bytes())?;
    write_atomically(&dir.join("sweep.json"), format!("{json}\n").as_bytes())
}

fn refuse_existing(dir: &Path) -> Result<()> {
    for name in ["sweep.json", "runs.csv"] {
        if dir.join(name).exists() {
            bail!(
                "{} already holds a sweep: `looming sweep --resume {}` finishes it, or choose another -o",
                dir.display(),
                dir.display()
            );
        }
    }
    Ok(())
}

/// Runs `looming sweep`.
pub fn run(args: &SweepArgs) -> Result<()> {
    let pool = {
        let mut builder = rayon::ThreadPoolBuilder::new();
        if let Some(threads) = args.threads {
            if threads == 0 {
                bail!("--threads must be at least 1");
            }
            builder = builder.num_threads(threads);
        }
        builder.build().context("cannot start the worker threads")?
    };
    if !args.merge.is_empty() {
        let output = args
            .output
            .as_deref()
            .ok_or_else(|| anyhow!("--merge needs -o DIR"))?;
        return merge(&args.merge, output);
    }
    let (dir, manifest, text, sweep, resuming) = if let Some(dir) = &args.resume {
        let (manifest, text) = read_manifest(dir)?;
        let sweep = Sweep::from_toml(&text)
            .with_context(|| format!("{}", dir.join("scenario.toml").display()))?;
        (dir.clone(), manifest, text, sweep, true)
    } else {
        let name = args.scenario.as_deref().unwrap_or_default();
        let text = scenario_text(name)?;
        let sweep = Sweep::from_toml(&text).with_context(|| format!("scenario {name}"))?;
        let runs = args.runs.unwrap_or(0);
        if runs == 0 {
            bail!("--runs must be at least 1");
        }
        let dir = args
            .output
            .clone()
            .unwrap_or_else(|| Path::new("out").join(format!("sweep-{}", sweep.name())));
        refuse_existing(&dir)?;
        let parameters: Vec<String> = sweep.parameters().iter().map(|p| p.path.clone()).collect();
        let manifest = Manifest {
            scenario: sweep.name().to_owned(),
            runs,
            seed: args.seed,
            shard: args.shard,
            traces: args.traces,
            columns: runs_csv::header(sweep.has_landings(), &parameters),
        };
        (dir, manifest, text, sweep, false)
    };
    fs::create_dir_all(&dir).with_context(|| format!("cannot create {}", dir.display()))?;
    if !resuming {
        write_manifest(&dir, &manifest, &text)?;
    }
    // Ctrl-C: no new run starts; a second one quits at once
    // (runs.csv.partial then holds the finished chunks).
    crate::io::cleanup::finish_on_interrupt();
    let report = pool.install(|| execute(&dir, &sweep, &manifest, resuming))?;
    let summary = write_summary(&dir, &manifest)?;
    println!(
        "{}: {} of {} runs, {:.1} % landed (≤ {} m/s); wrote {}",
        manifest.scenario,
        summary.overall.runs,
        manifest.planned(),
        100.0 * summary.overall.success_rate,
        sweep.judging.crash_speed_mps,
        dir.display()
    );
    if let Some(error) = report.error {
        return Err(error);
    }
    if report.interrupted {
        bail!(
            "interrupted after {} of {} runs: {} holds them and their summary; `looming sweep --resume {}` finishes the rest",
            summary.overall.runs,
            manifest.planned(),
            dir.join("runs.csv").display(),
            dir.display()
        );
    }
    Ok(())
}

/// How the flying ended.
struct Report {
    interrupted: bool,
    error: Option<anyhow::Error>,
}

/// Flies one run: its row (and its trace file, when asked).
fn fly_one(sweep: &Sweep, manifest: &Manifest, dir: &Path, index: u64) -> Result<RunCells> {
    let planned = sweep.plan(manifest.seed, index)?;
    let keep_trace = index < manifest.traces;
    let (figures, trace) = fly_and_judge(&planned, &sweep.judging, keep_trace)
        .with_context(|| format!("run {index}"))?;
    if let Some(trace) = trace {
        let traces = dir.join("traces");
        fs::create_dir_all(&traces)
            .with_context(|| format!("cannot create {}", traces.display()))?;
        write_atomically(
            &traces.join(format!("run-{index:06}.csv")),
            trace_csv(&[trace]).as_bytes(),
        )?;
    }
    Ok(runs_csv::row(
        index,
        planned.landing.as_deref(),
        &planned.cells,
        strategy_label(&planned.scenario),
        estimator_label(&planned.scenario),
        &figures,
    ))
}

/// Flies the runs of `manifest` not yet in `dir/runs.csv` (all of them
/// unless resuming), chunk by chunk, writing every row in run order to
/// `runs.csv.partial`, renamed to `runs.csv` at the end.
fn execute(dir: &Path, sweep: &Sweep, manifest: &Manifest, resuming: bool) -> Result<Report> {
    let runs_path = dir.join("runs.csv");
    let mut existing = if resuming && runs_path.exists() {
        let reader = RunsReader::open(&runs_path)?;
        if reader
            .header
            .iter()
            .ne(manifest.columns.iter().map(String::as_str))
        {
            bail!(
                "{}: its columns are not those of the sweep in {}",
                runs_path.display(),
                dir.join("sweep.json").display()
            );
        }
        Some(reader)
    } else {
        None
    };
    let mut pending: Option<(u64, csv::StringRecord)> = None;
    let partial_path = dir.join("runs.csv.partial");
    let mut partial = fs::File::create(&partial_path)
        .with_context(|| format!("cannot create {}", partial_path.display()))?;
    let mut bytes = Vec::new();
    runs_csv::write_rows(&mut bytes, std::iter::once(manifest.columns.as_slice()))?;
    let camera = matches!(sweep.base_scenario().sensor, SensorConfig::Camera(_));
    let chunk = if camera {
        CHUNK_CAMERA_PER_THREAD * rayon::current_num_threads()
    } else {
        CHUNK_IDEAL
    };
    let bar = progress_bar(manifest.planned(), &manifest.scenario);
    let mut indices = manifest.indices().peekable();
    let mut error: Option<anyhow::Error> = None;
    let mut stop = false;
    while indices.peek().is_some() {
        let batch: Vec<u64> = indices.by_ref().take(chunk).collect();
        let last = batch[batch.len() - 1];
        // The rows of this chunk already in runs.csv (when resuming).
        let mut done: Vec<(u64, csv::StringRecord)> = Vec::new();
        if let Some(reader) = &mut existing {
            loop {
                let next = match pending.take() {
                    Some(row) => Some(row),
                    None => reader.next_row()?.map(|(index, record, _)| (index, record)),
                };
                match next {
                    Some((index, record)) if index <= last => {
                        if batch.binary_search(&index).is_err() {
                            bail!("{}: run {index} is not a run of this sweep", reader.file());
                        }
                        done.push((index, record));
                    }
                    Some(later) => {
                        pending = Some(later);
                        break;
                    }
                    None => break,
                }
            }
        }
        let to_fly: Vec<u64> = batch
            .iter()
            .copied()
            .filter(|index| done.binary_search_by_key(index, |(i, _)| *i).is_err())
            .collect();
        let flown: Vec<Option<Result<RunCells>>> = if stop {
            Vec::new()
        } else {
            to_fly
                .par_iter()
                .map(|&index| {
                    if crate::io::cleanup::stop_requested() {
                        return None;
                    }
                    let result = fly_one(sweep, manifest, dir, index);
                    bar.inc(1);
                    Some(result)
                })
                .collect()
        };
        bar.inc(done.len() as u64);
        let mut flown = to_fly
            .iter()
            .zip(flown.into_iter().chain(std::iter::repeat_with(|| None)));
        let mut next_flown = flown.next();
        let mut done = done.into_iter().peekable();
        let mut rows: Vec<Vec<String>> = Vec::with_capacity(batch.len());
        for index in &batch {
            if done.peek().is_some_and(|(i, _)| i == index) {
                if let Some((_, record)) = done.next() {
                    rows.push(record.iter().map(str::to_owned).collect());
                }
                continue;
            }
            if let Some((flown_index, result)) = next_flown.take() {
                debug_assert_eq!(flown_index, index);
                match result {
                    Some(Ok(cells)) => rows.push(cells.cells),
                    Some(Err(run_error)) if error.is_none() => error = Some(run_error),
                    Some(Err(_)) | None => {}
                }
                next_flown = flown.next();
            }
        }
        runs_csv::write_rows(&mut bytes, rows.iter().map(Vec::as_slice))?;
        partial
            .write_all(&bytes)
            .with_context(|| format!("cannot write {}", partial_path.display()))?;
        bytes.clear();
        if error.is_some() || crate::io::cleanup::stop_requested() {
            // Keep copying the rows already done (resuming), fly no more.
            stop = true;
        }
    }
    bar.finish_and_clear();
    partial
        .sync_all()
        .with_context(|| format!("cannot write {}", partial_path.display()))?;
    drop(partial);
    fs::rename(&partial_path, &runs_path)
        .with_context(|| format!("cannot write {}", runs_path.display()))?;
    Ok(Report {
        interrupted: stop && error.is_none(),
        error,
    })
}

/// `summary.json`.
#[derive(Debug, Serialize)]
struct SummaryFile {
    scenario: String,
    runs: u64,
    seed: u64,
    shard: Option<[u64; 2]>,
    /// Runs in `runs.csv`.
    finished: u64,
    /// Every planned run is in `runs.csv`.
    complete: bool,
    /// Percentiles are within this relative accuracy.
    percentile_relative_accuracy: f64,
    overall: GroupSummary,
    /// Per strategy / estimator / landing, when they vary.
    groups: Vec<NamedGroup>,
}

#[derive(Debug, Serialize)]
struct NamedGroup {
    group: String,
    #[serde(flatten)]
    summary: GroupSummary,
}

/// Reads `dir/runs.csv` back and writes the summary files and plots.
fn write_summary(dir: &Path, manifest: &Manifest) -> Result<SummaryFile> {
    let runs_path = dir.join("runs.csv");
    let mut reader = RunsReader::open(&runs_path)?;
    let mut builder = SummaryBuilder::default();
    while let Some((_, record, line)) = reader.next_row()? {
        let row = reader.columns.run_row(&record, reader.file(), line)?;
        builder.add(&row);
    }
    let groups = builder.groups();
    let overall = builder.overall().summary();
    let summary = SummaryFile {
        scenario: manifest.scenario.clone(),
        runs: manifest.runs,
        seed: manifest.seed,
        shard: manifest.shard,
        finished: overall.runs,
        complete: overall.runs == manifest.planned(),
        percentile_relative_accuracy: looming_sim::sweep::stats::RELATIVE_ACCURACY,
        overall,
        groups: groups
            .iter()
            .map(|(group, accumulator)| NamedGroup {
                group: group.clone(),
                summary: accumulator.summary(),
            })
            .collect(),
    };
    let json = serde_json::to_string_pretty(&summary).context("cannot encode the summary")?;
    write_atomically(&dir.join("summary.json"), format!("{json}\n").as_bytes())?;
    write_atomically(
        &dir.join("summary.md"),
        summary_markdown(&summary).as_bytes(),
    )?;
    let curves = |cdf: fn(&GroupAccumulator) -> Vec<(f64, f64)>| -> Vec<(String, Vec<(f64, f64)>)> {
        if groups.is_empty() {
            vec![("all runs".to_owned(), cdf(builder.overall()))]
        } else {
            groups
                .iter()
                .map(|(label, group)| (label.clone(), cdf(group)))
                .collect()
        }
    };
    write_png(
        &cdf_figure(
            &format!(
                "{}: touchdown speed of the runs that touched down",
                manifest.scenario
            ),
            "touchdown speed (m/s)",
            curves(GroupAccumulator::touchdown_speed_cdf),
        ),
        &dir.join("cdf-touchdown-speed.png"),
    )?;
    write_png(
        &cdf_figure(
            &format!(
                "{}: height error (relative RMS, estimate vs truth)",
                manifest.scenario
            ),
            "height error, relative RMS",
            curves(GroupAccumulator::height_error_cdf),
        ),
        &dir.join("cdf-height-error.png"),
    )?;
    Ok(summary)
}

fn percentiles(stats: &Option<Stats>, scale: f64, digits: usize) -> String {
    match stats {
        Some(s) => format!(
            "{:.digits$} / {:.digits$} / {:.digits$}",
            s.p50 * scale,
            s.p95 * scale,
            s.p99 * scale
        ),
        None => "–".to_owned(),
    }
}

fn summary_markdown(summary: &SummaryFile) -> String {
    let mut text = format!(
        "# Sweep `{}`: {} of {} runs, seed {}{}\n\n",
        summary.scenario,
        summary.finished,
        summary.runs,
        summary.seed,
        summary
            .shard
            .map(|[i, k]| format!(", shard {i}/{k}"))
            .unwrap_or_default()
    );
    text.push_str(
        "| group | runs | landed | timeout | crashed | diverged | touchdown speed p50 / p95 / p99 (m/s) | time to land p50 / p95 / p99 (s) | height error p50 / p95 / p99 (%) |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |\n",
    );
    let line = |label: &str, g: &GroupSummary| {
        format!(
            "| {label} | {} | {:.1} % | {} | {} | {} | {} | {} | {} |\n",
            g.runs,
            100.0 * g.success_rate,
            g.timeout,
            g.crashed,
            g.diverged,
            percentiles(&g.touchdown_speed_mps, 1.0, 3),
            percentiles(&g.time_to_land_s, 1.0, 1),
            percentiles(&g.height_rel_rmse, 100.0, 2),
        )
    };
    text.push_str(&line("all", &summary.overall));
    for group in &summary.groups {
        text.push_str(&line(&group.group, &group.summary));
    }
    text.push_str(&format!(
        "\nPercentiles within {} % (log-bucket sketch); touchdown speed over every run that touched down, time to land over the landed runs.\n",
        100.0 * summary.percentile_relative_accuracy
    ));
    text
}

/// `looming sweep --merge DIR… -o OUT`.
fn merge(inputs: &[PathBuf], output: &Path) -> Result<()> {
    let mut manifests = Vec::with_capacity(inputs.len());
    for dir in inputs {
        if dir == output {
            bail!(
                "--merge: the output {} is one of the inputs",
                output.display()
            );
        }
        manifests.push(read_manifest(dir)?);
    }
    let (first, text) = manifests[0].clone();
    let mut shards = Vec::new();
    for ((manifest, scenario), dir) in manifests.iter().zip(inputs) {
        let same = Manifest {
            shard: None,
            ..manifest.clone()
        } == Manifest {
            shard: None,
            ..first.clone()
        };
        if !same || *scenario != text {
            bail!(
                "--merge: {} is not a shard of the same sweep as {} (scenario, runs, seed, traces and columns must agree)",
                dir.display(),
                inputs[0].display()
            );
        }
        let shard = manifest.shard.unwrap_or([0, 1]);
        if shards.contains(&shard) {
            bail!(
                "--merge: shard {}/{} is given twice ({})",
                shard[0],
                shard[1],
                dir.display()
            );
        }
        shards.push(shard);
    }
    if shards.iter().any(|s| s[1] != shards[0][1]) {
        bail!("--merge: the shards are not of one split (different K)");
    }
    refuse_existing(output)?;
    fs::create_dir_all(output).with_context(|| format!("cannot create {}", output.display()))?;
    let merged = Manifest {
        shard: None,
        ..first
    };
    let mut readers = inputs
        .iter()
        .map(|dir| RunsReader::open(&dir.join("runs.csv")))
        .collect::<Result<Vec<_>>>()?;
    for reader in &readers {
        if reader
            .header
            .iter()
            .ne(merged.columns.iter().map(String::as_str))
        {
            bail!("{}: its columns are not those of sweep.json", reader.file());
        }
    }
    let mut heads = Vec::with_capacity(readers.len());
    for reader in &mut readers {
        heads.push(reader.next_row()?);
    }
    let partial_path = output.join("runs.csv.partial");
    let mut partial = fs::File::create(&partial_path)
        .with_context(|| format!("cannot create {}", partial_path.display()))?;
    let mut bytes = Vec::new();
    runs_csv::write_rows(&mut bytes, std::iter::once(merged.columns.as_slice()))?;
    let mut last: Option<u64> = None;
    loop {
        let next = heads
            .iter()
            .enumerate()
            .filter_map(|(k, head)| head.as_ref().map(|(index, _, _)| (*index, k)))
            .min();
        let Some((index, k)) = next else {
            break;
        };
        if last == Some(index) {
            bail!(
                "--merge: run {index} is in two shards ({})",
                readers[k].file()
            );
        }
        last = Some(index);
        if let Some((_, record, _)) = heads[k].take() {
            let cells: Vec<String> = record.iter().map(str::to_owned).collect();
            runs_csv::write_rows(&mut bytes, std::iter::once(cells.as_slice()))?;
        }
        heads[k] = readers[k].next_row()?;
        if bytes.len() > 1 << 20 {
            partial
                .write_all(&bytes)
                .with_context(|| format!("cannot write {}", partial_path.display()))?;
            bytes.clear();
        }
    }
    partial
        .write_all(&bytes)
        .and_then(|()| partial.sync_all())
        .with_context(|| format!("cannot write {}", partial_path.display()))?;
    drop(partial);
    for dir in inputs {
        let traces = dir.join("traces");
        if traces.is_dir() {
            let target = output.join("traces");
            fs::create_dir_all(&target)
                .with_context(|| format!("cannot create {}", target.display()))?;
            for entry in fs::read_dir(&traces)
                .with_context(|| format!("cannot read {}", traces.display()))?
            {
                let entry = entry.with_context(|| format!("cannot read {}", traces.display()))?;
                let bytes = fs::read(entry.path())
                    .with_context(|| format!("cannot read {}", entry.path().display()))?;
                write_atomically(&target.join(entry.file_name()), &bytes)?;
            }
        }
    }
    fs::rename(&partial_path, output.join("runs.csv"))
        .with_context(|| format!("cannot write {}", output.join("runs.csv").display()))?;
    write_manifest(output, &merged, &text)?;
    let summary = write_summary(output, &merged)?;
    println!(
        "{}: merged {} shards, {} of {} runs, {:.1} % landed; wrote {}",
        merged.scenario,
        inputs.len(),
        summary.finished,
        merged.runs,
        100.0 * summary.overall.success_rate,
        output.display()
    );
    Ok(())
}
