//! The measurements CSV: input of `looming estimate`.
//!
//! A header row, then one row per sample with columns `t` (s, strictly
//! increasing), `divergence` (1/s, < 0 approaching; an empty cell means no
//! measurement at that time) and `accel` (m/s², > 0 up, gravity
//! compensated, commanded from `t` until the next row). Extra columns are
//! ignored; column order is free. Every error names the file and the line.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};

/// One row of a measurements file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeasurementRow {
    /// Line number in the file (1 = the header).
    pub line: u64,
    /// Time (s).
    pub t_s: f64,
    /// Divergence (1/s), `None` where the cell was empty.
    pub divergence_per_s: Option<f64>,
    /// Commanded acceleration (m/s²).
    pub accel_mps2: f64,
}

/// Reads and validates a whole measurements file.
pub fn read_measurements(path: &Path) -> Result<Vec<MeasurementRow>> {
    let name = path.display();
    let bytes = std::fs::read(path).with_context(|| format!("cannot read {name}"))?;
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_reader(bytes.as_slice());
    let headers = reader
        .headers()
        .with_context(|| format!("{name}: cannot read the header row"))?
        .clone();
    let column = |wanted: &str| {
        headers.iter().position(|h| h == wanted).ok_or_else(|| {
            anyhow!(
                "{name}: missing column `{wanted}` (the header has: {})",
                headers.iter().collect::<Vec<_>>().join(", ")
            )
        })
    };
    let (t_column, divergence_column, accel_column) =
        (column("t")?, column("divergence")?, column("accel")?);

    let mut rows = Vec::new();
    let mut previous_t_s: Option<f64> = None;
    for record in reader.records() {
        let record = record.map_err(|error| {
            let line = error.position().map_or(0, csv::Position::line);
            anyhow!("{name} line {line}: {error}")
        })?;
        let line = record.position().map_or(0, csv::Position::line);
        let cell = |index: usize, column_name: &str| -> Result<Option<f64>> {
            let text = record.get(index).unwrap_or("");
            if text.is_empty() {
                return Ok(None);
            }
            let value: f64 = text.parse().map_err(|_| {
                anyhow!("{name} line {line}: column `{column_name}`: {text:?} is not a number")
            })?;
            if !value.is_finite() {
                bail!(
                    "{name} line {line}: column `{column_name}`: {text:?} is not a finite number"
                );
            }
            Ok(Some(value))
        };
        let required = |index: usize, column_name: &str| -> Result<f64> {
            cell(index, column_name)?
                .ok_or_else(|| anyhow!("{name} line {line}: column `{column_name}` is empty"))
        };
        let t_s = required(t_column, "t")?;
        if let Some(previous_t_s) = previous_t_s
            && t_s <= previous_t_s
        {
            bail!(
                "{name} line {line}: t = {t_s} s does not increase (previous row has t = {previous_t_s} s)"
            );
        }
        previous_t_s = Some(t_s);
        rows.push(MeasurementRow {
            line,
            t_s,
            divergence_per_s: cell(divergence_column, "divergence")?,
            accel_mps2: required(accel_column, "accel")?,
        });
    }
    if rows.is_empty() {
        bail!("{name}: no data rows after the header");
    }
    Ok(rows)
}
