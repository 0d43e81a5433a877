//! [`Table`]: a column-major numeric table, read from a CSV trace by column name.
//!
//! The runner (`hsv-scenario`) writes one CSV per run with a header row and one row per recorded
//! step; the column names are listed in [`crate::figures`]. This crate never depends on the crate
//! that writes them: it reads columns by name and reports a missing one as an error.

use std::collections::HashMap;
use std::fs::File;
use std::io::{BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::ReportError;

/// What [`Table::origin`] says for a table that was not read from a file.
const IN_MEMORY: &str = "in-memory table";

/// A column-major table of `f64` values with named columns.
///
/// Every column has the same length ([`Table::n_rows`]). Cells that read "NaN" hold NaN; plots
/// skip them.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    names: Vec<String>,
    columns: Vec<Vec<f64>>,
    index: HashMap<String, usize>,
    origin: String,
}

impl Table {
    /// Builds a table from column names and their values, in the same order.
    ///
    /// Errors if the numbers of names and columns differ, if the columns differ in length, or if
    /// a name repeats.
    pub fn from_columns<I>(names: I, columns: Vec<Vec<f64>>) -> Result<Self, ReportError>
    where
        I: IntoIterator,
        I::Item: Into<String>,
    {
        let names: Vec<String> = names.into_iter().map(Into::into).collect();
        if names.len() != columns.len() {
            return Err(ReportError::LengthMismatch {
                origin: IN_MEMORY.to_string(),
                name: "number of columns".to_string(),
                expected: names.len(),
                found: columns.len(),
            });
        }
        if let Some(first) = columns.first() {
            for (name, col) in names.iter().zip(&columns) {
                if col.len() != first.len() {
                    return Err(ReportError::LengthMismatch {
                        origin: IN_MEMORY.to_string(),
                        name: name.clone(),
                        expected: first.len(),
                        found: col.len(),
                    });
                }
            }
        }
        Self::assemble(names, columns, IN_MEMORY.to_string())
    }

    fn assemble(
        names: Vec<String>,
        columns: Vec<Vec<f64>>,
        origin: String,
    ) -> Result<Self, ReportError> {
        let mut index = HashMap::with_capacity(names.len());
        for (i, name) in names.iter().enumerate() {
            if index.insert(name.clone(), i).is_some() {
                return Err(ReportError::DuplicateColumn {
                    column: name.clone(),
                    origin,
                });
            }
        }
        Ok(Self {
            names,
            columns,
            index,
            origin,
        })
    }

    /// Reads a CSV file with a header row; every other cell must parse as an `f64`.
    ///
    /// Header names and cells are trimmed of surrounding whitespace. "NaN", "inf" and "-inf"
    /// (any case) are accepted. Errors name the file, and for a bad cell its line and column.
    pub fn read_csv(path: impl AsRef<Path>) -> Result<Self, ReportError> {
        let path = path.as_ref();
        let file = File::open(path).map_err(|source| ReportError::Io {
            action: "read",
            path: path.to_path_buf(),
            source,
        })?;
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .comment(None)
            .from_reader(BufReader::new(file));

        let csv_err = |e: csv::Error| csv_error(path, "read", e);
        let names: Vec<String> = reader
            .headers()
            .map_err(csv_err)?
            .iter()
            .map(str::to_string)
            .collect();
        if names.is_empty() || names.iter().all(String::is_empty) {
            return Err(ReportError::NoHeader {
                path: path.to_path_buf(),
            });
        }

        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
        let mut record = csv::StringRecord::new();
        while reader.read_record(&mut record).map_err(csv_err)? {
            let line = record.position().map_or(0, csv::Position::line);
            for (j, cell) in record.iter().enumerate() {
                let value = parse_cell(cell).ok_or_else(|| ReportError::NonNumeric {
                    path: path.to_path_buf(),
                    line,
                    column: names[j].clone(),
                    column_index: j + 1,
                    value: cell.to_string(),
                })?;
                columns[j].push(value);
            }
        }
        Self::assemble(names, columns, path.display().to_string())
    }

    /// Writes the table as CSV with a header row. Values are written with Rust's shortest
    /// round-trip formatting, so [`Table::read_csv`] reads back the same numbers (NaN as "NaN").
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<(), ReportError> {
        let path = path.as_ref();
        let io_err = |source| ReportError::Io {
            action: "write",
            path: path.to_path_buf(),
            source,
        };
        let file = File::create(path).map_err(io_err)?;
        let mut writer = csv::Writer::from_writer(BufWriter::new(file));
        let csv_err = |e: csv::Error| csv_error(path, "write", e);
        writer.write_record(&self.names).map_err(csv_err)?;
        let mut row = Vec::with_capacity(self.names.len());
        for i in 0..self.n_rows() {
            row.clear();
            row.extend(self.columns.iter().map(|c| c[i].to_string()));
            writer.write_record(&row).map_err(csv_err)?;
        }
        let mut inner = writer.into_inner().map_err(|e| ReportError::Io {
            action: "write",
            path: path.to_path_buf(),
            source: std::io::Error::other(e.to_string()),
        })?;
        inner.flush().map_err(io_err)
    }

    /// The values of the column `name`, or an error naming the column and the table's origin.
    pub fn column(&self, name: &str) -> Result<&[f64], ReportError> {
        self.index
            .get(name)
            .map(|&i| self.columns[i].as_slice())
            .ok_or_else(|| ReportError::MissingColumn {
                column: name.to_string(),
                origin: self.origin.clone(),
            })
    }

    /// Whether the table has a column `name`.
    pub fn has_column(&self, name: &str) -> bool {
        self.index.contains_key(name)
    }

    /// The column names, in file order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The number of rows (0 for a table without columns).
    pub fn n_rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The number of columns.
    pub fn n_columns(&self) -> usize {
        self.columns.len()
    }

    /// Where the table came from: its file path, or "in-memory table".
    pub fn origin(&self) -> &str {
        &self.origin
    }
}

/// Parses one cell. Rust's `f64` parser accepts "NaN", "inf", "infinity" in any case.
fn parse_cell(cell: &str) -> Option<f64> {
    cell.parse::<f64>().ok()
}

fn csv_error(path: &Path, action: &'static str, e: csv::Error) -> ReportError {
    let line = e.position().map_or(0, csv::Position::line);
    let display = e.to_string();
    let path: PathBuf = path.to_path_buf();
    match e.into_kind() {
        csv::ErrorKind::Io(source) => ReportError::Io {
            action,
            path,
            source,
        },
        csv::ErrorKind::UnequalLengths {
            pos,
            expected_len,
            len,
        } => ReportError::Csv {
            line: pos.map_or(line, |p| p.line()),
            path,
            message: format!("row has {len} fields, the header has {expected_len}"),
        },
        csv::ErrorKind::Utf8 { pos, err } => ReportError::Csv {
            line: pos.map_or(line, |p| p.line()),
            path,
            message: format!("invalid utf-8: {err}"),
        },
        _ => ReportError::Csv {
            line,
            path,
            message: display,
        },
    }
}
