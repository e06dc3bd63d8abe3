//! A CSV table with a header row, read whole, where every error names the
//! file and the line: the common ground of the measurements log and a
//! sequence's `frames.csv`.

use std::path::Path;

use anyhow::{Context, Result, anyhow, bail};

/// A cell for an optional value: its text, or empty when there is none.
pub fn optional_cell<T: std::fmt::Display>(value: Option<T>) -> String {
    value.map(|v| v.to_string()).unwrap_or_default()
}

/// One data row and its line in the file (1 = the header).
#[derive(Debug, Clone)]
pub struct CsvRow {
    /// Line number in the file.
    pub line: u64,
    record: csv::ByteRecord,
}

/// A parsed CSV file: header and rows, cells trimmed. Cells are bytes until
/// a column is read: only the columns a reader uses must be UTF-8 text, so
/// an ignored column may hold anything (a Latin-1 comment, binary junk).
#[derive(Debug, Clone)]
pub struct CsvTable {
    name: String,
    headers: Vec<String>,
    rows: Vec<CsvRow>,
}

impl CsvTable {
    /// Reads `path`, whose header must have the `required` columns (checked
    /// before any row is read, so that a wrong file is reported as such);
    /// a missing or empty file, a broken header, a missing column or a
    /// ragged row is an error naming the file (and the line).
    pub fn read(path: &Path, required: &[&str]) -> Result<Self> {
        let name = path.display().to_string();
        if std::fs::metadata(path).is_ok_and(|metadata| metadata.is_dir()) {
            bail!("{name} is a folder, not a CSV file");
        }
        let bytes = std::fs::read(path).with_context(|| format!("cannot read {name}"))?;
        if bytes.iter().all(u8::is_ascii_whitespace) {
            bail!(
                "{name} is empty: expected a header row with the columns {}",
                required.join(",")
            );
        }
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(bytes.as_slice());
        let headers = reader
            .byte_headers()
            .with_context(|| format!("{name}: cannot read the header row"))?
            .iter()
            .map(|header| String::from_utf8_lossy(header).into_owned())
            .collect();
        let mut table = Self {
            name,
            headers,
            rows: Vec::new(),
        };
        for column in required {
            table.required_column(column)?;
        }
        let name = &table.name;
        table.rows = reader
            .byte_records()
            .map(|record| {
                let record = record.map_err(|error| {
                    let line = error.position().map_or(0, csv::Position::line);
                    anyhow!("{name} line {line}: {error}")
                })?;
                let line = record.position().map_or(0, csv::Position::line);
                Ok(CsvRow { line, record })
            })
            .collect::<Result<_>>()?;
        Ok(table)
    }

    /// The file's name as given.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The data rows.
    pub fn rows(&self) -> &[CsvRow] {
        &self.rows
    }

    /// Index of the column named `wanted`, if any.
    pub fn column(&self, wanted: &str) -> Option<usize> {
        self.headers.iter().position(|header| header == wanted)
    }

    /// Index of the column named `wanted`, or an error listing the header.
    pub fn required_column(&self, wanted: &str) -> Result<usize> {
        self.column(wanted).ok_or_else(|| {
            anyhow!(
                "{}: missing column `{wanted}` (the header has: {})",
                self.name,
                self.headers.join(", ")
            )
        })
    }

    /// `"<file> line <n>"`, the prefix of every message about `row`.
    pub fn at(&self, row: &CsvRow) -> String {
        format!("{} line {}", self.name, row.line)
    }

    /// The text of a cell ("" when the row is short), or an error naming
    /// the line and column when it is not UTF-8.
    pub fn text<'a>(&self, row: &'a CsvRow, index: usize) -> Result<&'a str> {
        let bytes = row.record.get(index).unwrap_or(b"");
        std::str::from_utf8(bytes).map_err(|_| {
            let column = self.headers.get(index).map_or("?", String::as_str);
            anyhow!(
                "{}: column `{column}` is not UTF-8 text ({})",
                self.at(row),
                String::from_utf8_lossy(bytes)
            )
        })
    }

    /// A numeric cell: `None` when empty, an error when it is not a finite
    /// number.
    pub fn number(&self, row: &CsvRow, index: usize, column: &str) -> Result<Option<f64>> {
        let text = self.text(row, index)?;
        if text.is_empty() {
            return Ok(None);
        }
        let value: f64 = text.parse().map_err(|_| {
            anyhow!(
                "{}: column `{column}`: {text:?} is not a number",
                self.at(row)
            )
        })?;
        if !value.is_finite() {
            bail!(
                "{}: column `{column}`: {text:?} is not a finite number",
                self.at(row)
            );
        }
        Ok(Some(value))
    }

    /// A numeric cell that must not be empty.
    pub fn required_number(&self, row: &CsvRow, index: usize, column: &str) -> Result<f64> {
        self.number(row, index, column)?
            .ok_or_else(|| anyhow!("{}: column `{column}` is empty", self.at(row)))
    }

    /// Refuses a time `t_s` that is not after the previous row's.
    pub fn check_increasing(
        &self,
        row: &CsvRow,
        previous_t_s: Option<f64>,
        t_s: f64,
    ) -> Result<()> {
        match previous_t_s {
            Some(previous_t_s) if t_s <= previous_t_s => bail!(
                "{}: t = {t_s} s does not increase (previous row has t = {previous_t_s} s)",
                self.at(row)
            ),
            _ => Ok(()),
        }
    }
}
