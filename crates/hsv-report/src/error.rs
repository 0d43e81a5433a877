//! The crate's one error type.

use std::path::PathBuf;

/// Everything that can go wrong while reading traces, building figures or rendering them.
///
/// No variant is fatal to the caller's process: each one concerns one file or one figure, and the
/// caller may go on with the next.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A file could not be opened, read, created or written.
    #[error("cannot {action} {}: {source}", path.display())]
    Io {
        /// What was attempted ("read", "create directory for", …).
        action: &'static str,
        /// The file concerned.
        path: PathBuf,
        /// The operating system's error.
        source: std::io::Error,
    },

    /// The CSV text itself is malformed (ragged rows, invalid UTF-8, …).
    #[error("{}: line {line}: {message}", path.display())]
    Csv {
        /// The file concerned.
        path: PathBuf,
        /// The 1-based line number (0 when the reader could not tell).
        line: u64,
        /// What the CSV reader reported.
        message: String,
    },

    /// A cell that should hold a number does not.
    #[error(
        "{}: line {line}, column {column_index} (`{column}`): cannot parse {value:?} as a number",
        path.display()
    )]
    NonNumeric {
        /// The file concerned.
        path: PathBuf,
        /// The 1-based line number of the offending row.
        line: u64,
        /// The header of the offending column.
        column: String,
        /// The 1-based index of the offending column.
        column_index: usize,
        /// The cell's text.
        value: String,
    },

    /// A file has a header row but it is empty, or no header at all.
    #[error("{}: no header row", path.display())]
    NoHeader {
        /// The file concerned.
        path: PathBuf,
    },

    /// A column asked for is not in the table.
    #[error("column `{column}` not found in {origin}")]
    MissingColumn {
        /// The column name asked for.
        column: String,
        /// Where the table came from (its file, or "in-memory table").
        origin: String,
    },

    /// Two columns of one table share a name.
    #[error("duplicate column `{column}` in {origin}")]
    DuplicateColumn {
        /// The repeated name.
        column: String,
        /// Where the table came from.
        origin: String,
    },

    /// Columns of one table (or the two coordinates of one series) differ in length.
    #[error("length mismatch in {origin}: `{name}` has {found} values, expected {expected}")]
    LengthMismatch {
        /// Where the data came from (a table or a series).
        origin: String,
        /// The offending column or coordinate.
        name: String,
        /// The length expected.
        expected: usize,
        /// The length found.
        found: usize,
    },

    /// A figure builder was given no run.
    #[error("figure `{figure}` needs at least one run")]
    NoRuns {
        /// The builder's figure name.
        figure: &'static str,
    },

    /// A figure cannot be drawn as specified (no panels, …).
    #[error("invalid figure `{figure}`: {message}")]
    InvalidFigure {
        /// The figure's title.
        figure: String,
        /// What is wrong with it.
        message: String,
    },

    /// The drawing backend failed.
    #[error("cannot render {}: {message}", path.display())]
    Render {
        /// The output file concerned.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },

    /// The embedded font could not be registered with the renderer.
    #[error("the embedded font could not be loaded")]
    Font,
}
