//! A CSV table with columns known only at run time (a sweep's `summary.csv`), read and
//! written without naming the runner's summary fields.

use super::StudyError;
use std::path::Path;

/// A CSV table: one header, rows of strings of the same length.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

impl Table {
    /// Reads a CSV file with a header. Errors name the file.
    pub fn read(path: &Path) -> Result<Table, StudyError> {
        let mut r = csv::Reader::from_path(path).map_err(|e| StudyError::io(path, e))?;
        let header: Vec<String> = r
            .headers()
            .map_err(|e| StudyError::io(path, e))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut rows = Vec::new();
        for rec in r.records() {
            let rec = rec.map_err(|e| StudyError::io(path, e))?;
            rows.push(rec.iter().map(str::to_string).collect());
        }
        Ok(Table { header, rows })
    }

    /// The table of `rows` serialized through serde (one column per field).
    pub fn from_serialize<T: serde::Serialize>(rows: &[T]) -> Result<Table, StudyError> {
        let mut w = csv::Writer::from_writer(Vec::new());
        for r in rows {
            w.serialize(r).map_err(StudyError::csv)?;
        }
        let bytes = w.into_inner().map_err(StudyError::csv)?;
        let mut r = csv::Reader::from_reader(bytes.as_slice());
        let header = r
            .headers()
            .map_err(StudyError::csv)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut out = Vec::new();
        for rec in r.records() {
            out.push(
                rec.map_err(StudyError::csv)?
                    .iter()
                    .map(str::to_string)
                    .collect(),
            );
        }
        Ok(Table { header, rows: out })
    }

    /// The `status` of row `row` (a sweep summary's); [`super::CellStatus::Missing`] when
    /// the column or the row is absent or holds an unknown word.
    pub fn status(&self, row: usize) -> super::CellStatus {
        self.get(row, "status")
            .and_then(super::CellStatus::parse)
            .unwrap_or(super::CellStatus::Missing)
    }

    /// Index of column `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }

    /// The value of column `name` in row `row` (None when the column is absent).
    pub fn get(&self, row: usize, name: &str) -> Option<&str> {
        self.column(name)
            .and_then(|c| self.rows.get(row).and_then(|r| r.get(c)))
            .map(String::as_str)
    }

    /// The table as CSV text.
    pub fn to_csv(&self) -> Result<Vec<u8>, StudyError> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(&self.header).map_err(StudyError::csv)?;
        for r in &self.rows {
            w.write_record(r).map_err(StudyError::csv)?;
        }
        w.into_inner().map_err(StudyError::csv)
    }

    /// Writes the table to `path` atomically: a temporary file beside it, renamed into
    /// place, so `path` is either the old file or the complete new one.
    pub fn write_atomic(&self, path: &Path) -> Result<(), StudyError> {
        write_atomic(path, &self.to_csv()?)
    }

    /// The table without the columns for which `drop` is true.
    pub fn without_columns(&self, drop: impl Fn(&str) -> bool) -> Table {
        let keep: Vec<usize> = (0..self.header.len())
            .filter(|&i| !drop(&self.header[i]))
            .collect();
        Table {
            header: keep.iter().map(|&i| self.header[i].clone()).collect(),
            rows: self
                .rows
                .iter()
                .map(|r| {
                    keep.iter()
                        .map(|&i| r.get(i).cloned().unwrap_or_default())
                        .collect()
                })
                .collect(),
        }
    }
}

/// True for columns that hold wall-clock measurements (`wall_time_s`, ...), which differ
/// from run to run and are left out of comparisons.
pub fn is_wall_clock(column: &str) -> bool {
    column.contains("wall")
}

/// Writes `bytes` to `path` atomically ([`harness::output::write_atomic`]), the error
/// naming `path`.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), StudyError> {
    harness::output::write_atomic(path, bytes).map_err(|e| StudyError::io(path, e))
}

/// The header and separator rows of a Markdown table whose first columns are `keys` and
/// whose other columns are `columns`, each row ending in a newline.
pub fn markdown_header(keys: &[&str], columns: &[String]) -> String {
    let mut s = String::from("|");
    for k in keys
        .iter()
        .map(std::string::ToString::to_string)
        .chain(columns.iter().cloned())
    {
        s.push(' ');
        s.push_str(&k);
        s.push_str(" |");
    }
    s.push_str("\n|");
    s.push_str(&"---|".repeat(keys.len() + columns.len()));
    s.push('\n');
    s
}

/// The distinct items, in the order they first appear.
pub fn distinct<T: PartialEq>(items: impl IntoIterator<Item = T>) -> Vec<T> {
    let mut v: Vec<T> = Vec::new();
    for x in items {
        if !v.contains(&x) {
            v.push(x);
        }
    }
    v
}

impl Table {
    /// The distinct values of `column` (empty where absent), in row order.
    pub fn distinct(&self, column: &str) -> Vec<String> {
        distinct((0..self.rows.len()).map(|r| self.get(r, column).unwrap_or("").to_string()))
    }
}
