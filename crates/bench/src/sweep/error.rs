//! Why a sweep, a merge, the regression gate, a gain comparison or the report could not be
//! done. (A cell that fails is not one of these: it is recorded in the summary.)

use std::path::{Path, PathBuf};

/// A sweep-level error; each names the file (and the field) it is about.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// A spec file (sweep, suite, tolerances, comparison) is unreadable or holds a wrong
    /// field or value; the message names the field.
    #[error("{}: {message}", file.display())]
    Spec {
        /// The spec file.
        file: PathBuf,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A file or folder could not be read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What failed: the I/O, CSV or drawing error itself.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The shard summaries to merge are missing or do not fit together.
    #[error("{0}")]
    Shards(String),
    /// A command-line argument is malformed (`--shard`).
    #[error("{0}")]
    Argument(String),
    /// A scenario could not be loaded or run (a cell's error, recorded in its summary row).
    #[error(transparent)]
    Run(#[from] crate::error::Error),
    /// A table could not be encoded as CSV in memory.
    #[error("CSV: {0}")]
    Csv(#[source] Box<dyn std::error::Error + Send + Sync>),
    /// The baseline was not rewritten because some of the suite's cells failed.
    #[error("{}: not updating: cells fail:\n  {}", baseline.display(), failed.join("\n  "))]
    NotUpdated {
        /// The baseline's summary file.
        baseline: PathBuf,
        /// Each failed cell, `ID: why`.
        failed: Vec<String>,
    },
    /// The worker pool could not be started.
    #[error("thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
}

impl SweepError {
    /// A spec error in `file`.
    pub fn spec(file: &Path, message: impl Into<String>) -> SweepError {
        SweepError::Spec {
            file: file.to_path_buf(),
            message: message.into(),
        }
    }

    /// An I/O (or CSV, or plotting) error at `path`.
    pub fn io(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> SweepError {
        SweepError::Io {
            path: path.to_path_buf(),
            source: e.into(),
        }
    }

    /// A CSV error while encoding or decoding a table in memory.
    pub fn csv(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> SweepError {
        SweepError::Csv(e.into())
    }
}
