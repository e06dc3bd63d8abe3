//! The measurements CSV: input of `looming estimate`.
//!
//! A header row, then one row per sample with columns `t` (s, strictly
//! increasing), `divergence` (1/s, < 0 approaching; an empty cell means no
//! measurement at that time) and `accel` (m/s², > 0 up, gravity
//! compensated, commanded from `t` until the next row). Extra columns are
//! ignored; column order is free. Every error names the file and the line.
//!
//! Values beyond physical sense are refused with the limit in the message:
//! `|divergence|` above [`MAX_DIVERGENCE_PER_S`], `|accel|` above
//! [`MAX_ACCEL_MPS2`], and rows more than [`MAX_TIME_GAP_S`] apart (the
//! filter's prediction over such a gap says nothing).

use std::path::Path;

use anyhow::{Result, bail};

use super::csv_table::CsvTable;
use crate::args::number;

/// Largest divergence magnitude accepted (1/s): at 1000 1/s the distance
/// to the ground halves in 0.7 ms.
pub const MAX_DIVERGENCE_PER_S: f64 = 1000.0;

/// Largest acceleration magnitude accepted (m/s², about 100 g).
pub const MAX_ACCEL_MPS2: f64 = 1000.0;

/// Largest time between two rows (s).
pub const MAX_TIME_GAP_S: f64 = 3600.0;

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
        let previous_t_s = rows.last().map(|previous| previous.t_s);
        table.check_increasing(row, previous_t_s, t_s)?;
        if let Some(previous_t_s) = previous_t_s
            && t_s - previous_t_s > MAX_TIME_GAP_S
        {
            bail!(
                "{}: t = {} s is {} s after the previous row, more than the limit of {MAX_TIME_GAP_S} s between rows",
                table.at(row),
                number(t_s),
                number(t_s - previous_t_s)
            );
        }
        let divergence_per_s = table.number(row, divergence_column, "divergence")?;
        if let Some(divergence_per_s) = divergence_per_s
            && divergence_per_s.abs() > MAX_DIVERGENCE_PER_S
        {
            bail!(
                "{}: column `divergence`: {} 1/s is beyond the limit of ±{MAX_DIVERGENCE_PER_S} 1/s",
                table.at(row),
                number(divergence_per_s)
            );
        }
        let accel_mps2 = table.required_number(row, accel_column, "accel")?;
        if accel_mps2.abs() > MAX_ACCEL_MPS2 {
            bail!(
                "{}: column `accel`: {} m/s² is beyond the limit of ±{MAX_ACCEL_MPS2} m/s²",
                table.at(row),
                number(accel_mps2)
            );
        }
        rows.push(MeasurementRow {
            line: row.line,
            t_s,
            divergence_per_s,
            accel_mps2,
        });
    }
    if rows.is_empty() {
        bail!("{}: no data rows after the header", table.name());
    }
    Ok(rows)
}
