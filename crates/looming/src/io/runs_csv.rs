//! `runs.csv`: one row per run of a sweep, in run-index order.
//!
//! Columns: `run` (the run index), `landing` (only when the scenario has
//! `[[runs]]`: the landing flown), one column per varied setting named by
//! its dotted path (the drawn value; `#k` for the k-th of a choice of
//! tables), then `strategy`, `estimator`, `outcome` (landed, timeout,
//! crashed, diverged), `touchdown_time_s`, `touchdown_speed_mps`,
//! `height_rel_rmse`, `velocity_rmse_mps`, `final_height_error_m`,
//! `end_time_s`, `failure` (why the loop refused a step, for diverged
//! runs). Empty cells where a value does not exist. Numbers are written
//! in the shortest form that reads back to the same `f64`, so the file
//! does not depend on the machine or the thread count.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};
use looming_sim::sweep::stats::RunRow;
use looming_sim::sweep::{Outcome, RunFigures};

use super::csv_table::optional_cell;

/// The result columns, after the run, landing and setting columns.
pub const RESULT_COLUMNS: [&str; 10] = [
    "strategy",
    "estimator",
    "outcome",
    "touchdown_time_s",
    "touchdown_speed_mps",
    "height_rel_rmse",
    "velocity_rmse_mps",
    "final_height_error_m",
    "end_time_s",
    "failure",
];

/// The header of a sweep's `runs.csv`.
pub fn header(landings: bool, parameters: &[String]) -> Vec<String> {
    let mut columns = vec!["run".to_owned()];
    if landings {
        columns.push("landing".to_owned());
    }
    columns.extend(parameters.iter().cloned());
    columns.extend(RESULT_COLUMNS.iter().map(|c| (*c).to_owned()));
    columns
}

/// One finished run, as its row's cells.
#[derive(Debug, Clone, PartialEq)]
pub struct RunCells {
    /// Run index.
    pub index: u64,
    /// All cells, `run` first.
    pub cells: Vec<String>,
}

/// The cells of a run.
pub fn row(
    index: u64,
    landing: Option<&str>,
    drawn: &[String],
    strategy: &str,
    estimator: &str,
    figures: &RunFigures,
) -> RunCells {
    let mut cells = Vec::with_capacity(drawn.len() + 13);
    cells.push(index.to_string());
    if let Some(landing) = landing {
        cells.push(landing.to_owned());
    }
    cells.extend(drawn.iter().cloned());
    cells.push(strategy.to_owned());
    cells.push(estimator.to_owned());
    cells.push(figures.outcome.name().to_owned());
    cells.push(optional_cell(figures.touchdown_time_s));
    cells.push(optional_cell(figures.touchdown_speed_mps));
    cells.push(optional_cell(figures.height_rel_rmse));
    cells.push(optional_cell(figures.velocity_rmse_mps));
    cells.push(optional_cell(figures.final_height_error_m));
    cells.push(figures.end_time_s.to_string());
    cells.push(figures.failure.clone().unwrap_or_default());
    RunCells { index, cells }
}

/// Appends rows to `out` as CSV (quoted where a cell needs it).
pub fn write_rows<'a>(out: &mut Vec<u8>, rows: impl Iterator<Item = &'a [String]>) -> Result<()> {
    let mut writer = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(Vec::new());
    for cells in rows {
        writer
            .write_record(cells)
            .context("cannot encode a row of runs.csv")?;
    }
    let bytes = writer
        .into_inner()
        .map_err(|error| anyhow!("cannot encode runs.csv: {error}"))?;
    out.extend_from_slice(&bytes);
    Ok(())
}

/// Column positions of a `runs.csv`.
#[derive(Debug, Clone)]
pub struct Columns {
    run: usize,
    landing: Option<usize>,
    strategy: usize,
    estimator: usize,
    outcome: usize,
    touchdown_time_s: usize,
    touchdown_speed_mps: usize,
    height_rel_rmse: usize,
    velocity_rmse_mps: usize,
}

impl Columns {
    /// The positions in `header`, or an error naming `file`. The result
    /// columns are the last ten, in their fixed order (a varied setting
    /// may be named like one of them: `strategy`, a whole table).
    pub fn find(header: &csv::StringRecord, file: &str) -> Result<Self> {
        let not_ours = || {
            anyhow!(
                "{file}: not a sweep's runs.csv (its columns are not run, …, {})",
                RESULT_COLUMNS.join(", ")
            )
        };
        let count = header.len();
        if count < 1 + RESULT_COLUMNS.len() || header.get(0) != Some("run") {
            return Err(not_ours());
        }
        let first = count - RESULT_COLUMNS.len();
        for (offset, name) in RESULT_COLUMNS.iter().enumerate() {
            if header.get(first + offset) != Some(*name) {
                return Err(not_ours());
            }
        }
        let at = |name: &str| first + RESULT_COLUMNS.iter().position(|c| *c == name).unwrap_or(0);
        Ok(Self {
            run: 0,
            landing: (header.get(1) == Some("landing")).then_some(1),
            strategy: at("strategy"),
            estimator: at("estimator"),
            outcome: at("outcome"),
            touchdown_time_s: at("touchdown_time_s"),
            touchdown_speed_mps: at("touchdown_speed_mps"),
            height_rel_rmse: at("height_rel_rmse"),
            velocity_rmse_mps: at("velocity_rmse_mps"),
        })
    }

    /// The run index of `record`.
    pub fn index(&self, record: &csv::StringRecord, file: &str, line: u64) -> Result<u64> {
        record
            .get(self.run)
            .and_then(|cell| cell.parse().ok())
            .ok_or_else(|| anyhow!("{file} line {line}: `run` is not a run index"))
    }

    /// The summary's view of `record`.
    pub fn run_row<'a>(
        &self,
        record: &'a csv::StringRecord,
        file: &str,
        line: u64,
    ) -> Result<RunRow<'a>> {
        let cell = |column: usize| record.get(column).unwrap_or("");
        let number = |column: usize, name: &str| -> Result<Option<f64>> {
            let text = cell(column);
            if text.is_empty() {
                return Ok(None);
            }
            text.parse()
                .map(Some)
                .map_err(|_| anyhow!("{file} line {line}: `{name}` = {text:?} is not a number"))
        };
        let outcome = Outcome::from_name(cell(self.outcome)).ok_or_else(|| {
            anyhow!(
                "{file} line {line}: unknown outcome {:?}",
                cell(self.outcome)
            )
        })?;
        Ok(RunRow {
            strategy: cell(self.strategy),
            estimator: cell(self.estimator),
            landing: self.landing.map(cell),
            outcome,
            touchdown_time_s: number(self.touchdown_time_s, "touchdown_time_s")?,
            touchdown_speed_mps: number(self.touchdown_speed_mps, "touchdown_speed_mps")?,
            height_rel_rmse: number(self.height_rel_rmse, "height_rel_rmse")?,
            velocity_rmse_mps: number(self.velocity_rmse_mps, "velocity_rmse_mps")?,
        })
    }
}

/// A `runs.csv` read row by row (it may be far larger than memory).
pub struct RunsReader {
    file: String,
    reader: csv::Reader<std::io::BufReader<std::fs::File>>,
    /// The header row.
    pub header: csv::StringRecord,
    /// Its columns.
    pub columns: Columns,
    last_index: Option<u64>,
}

impl RunsReader {
    /// Opens `path`.
    pub fn open(path: &Path) -> Result<Self> {
        let file = path.display().to_string();
        let handle = std::fs::File::open(path).with_context(|| format!("cannot read {file}"))?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .from_reader(std::io::BufReader::new(handle));
        let header = reader
            .headers()
            .with_context(|| format!("{file}: cannot read the header row"))?
            .clone();
        let columns = Columns::find(&header, &file)?;
        Ok(Self {
            file,
            reader,
            header,
            columns,
            last_index: None,
        })
    }

    /// The file's name, for messages.
    pub fn file(&self) -> &str {
        &self.file
    }

    /// The next row and its run index; run indices must increase.
    pub fn next_row(&mut self) -> Result<Option<(u64, csv::StringRecord, u64)>> {
        let mut record = csv::StringRecord::new();
        let more = self.reader.read_record(&mut record).map_err(|error| {
            let line = error.position().map_or(0, csv::Position::line);
            anyhow!("{} line {line}: {error}", self.file)
        })?;
        if !more {
            return Ok(None);
        }
        let line = record.position().map_or(0, csv::Position::line);
        let index = self.columns.index(&record, &self.file, line)?;
        if let Some(last) = self.last_index
            && index <= last
        {
            bail!(
                "{} line {line}: run {index} after run {last}: rows must be in increasing run order",
                self.file
            );
        }
        self.last_index = Some(index);
        Ok(Some((index, record, line)))
    }
}
