//! The measurements CSV: input of `looming estimate`.
//!
//! A header row, then one row per sample with columns `t` (s, strictly
//! increasing), `divergence` (1/s, < 0 approaching; an empty cell means no
//! measurement at that time) and `accel` (m/s², > 0 up, gravity
//! compensated, commanded from `t` until the next row). Extra columns are
//! ignored; column order is free. Every error names the file and the line.

use std::path::Path;

use anyhow::{Result, bail};

use super::csv_table::CsvTable;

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
    let table = CsvTable::read(path, &["t", "divergence", "accel"])?;
    let (t_column, divergence_column, accel_column) = (
        table.required_column("t")?,
        table.required_column("divergence")?,
        table.required_column("accel")?,
    );
    let mut rows: Vec<MeasurementRow> = Vec::with_capacity(table.rows().len());
    for row in table.rows() {
        let t_s = table.required_number(row, t_column, "t")?;
        table.check_increasing(row, rows.last().map(|previous| previous.t_s), t_s)?;
        rows.push(MeasurementRow {
            line: row.line,
            t_s,
            divergence_per_s: table.number(row, divergence_column, "divergence")?,
            accel_mps2: table.required_number(row, accel_column, "accel")?,
        });
    }
    if rows.is_empty() {
        bail!("{}: no data rows after the header", table.name());
    }
    Ok(rows)
}
