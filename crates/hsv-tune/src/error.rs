//! The one error enum of this crate.

use std::path::PathBuf;

use thiserror::Error;

/// Why a search, a sweep or writing its results could not be done.
///
/// A candidate that fails to validate or diverges is *not* an error: it is recorded with the failure
/// cost (see [`crate::cost`]). These variants stop the whole study before or after the evaluations.
#[derive(Debug, Error)]
pub enum TuneError {
    /// A `KEY=lo:hi[:log]` search-box spec could not be parsed.
    #[error("invalid parameter spec `{spec}`: {reason}")]
    ParamSpec {
        /// The spec string as given.
        spec: String,
        /// What is wrong.
        reason: String,
    },
    /// A `KEY=a:b:n` grid spec could not be parsed.
    #[error("invalid grid spec `{spec}`: {reason}")]
    GridSpec {
        /// The spec string as given.
        spec: String,
        /// What is wrong.
        reason: String,
    },
    /// The study itself is ill-posed (empty search box, zero budget, duplicate keys, …).
    #[error("invalid study: {0}")]
    Study(String),
    /// The scenario cannot be used at all (unreadable; an unknown key or kind, a wrong type or a
    /// missing key; or a problem the fixed `--set` overrides or the file itself cause that the
    /// study's values do not touch): no candidate could ever run. The problems are the scenario's
    /// own, as `hsv sim` reports them.
    #[error(transparent)]
    Scenario(#[from] hsv_scenario::LoadError),
    /// The thread pool could not be built.
    #[error("cannot build a thread pool of {jobs} threads: {reason}")]
    ThreadPool {
        /// Threads asked for.
        jobs: usize,
        /// The cause.
        reason: String,
    },
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A scenario file's TOML could not be read or written back.
    #[error("{}: {message}", path.display())]
    Toml {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl TuneError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        TuneError::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias of this crate.
pub type Result<T, E = TuneError> = std::result::Result<T, E>;
