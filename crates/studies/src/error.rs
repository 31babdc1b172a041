//! Why a study (a sweep, a merge, the regression gate, a gain comparison, the tuner, the
//! report, a figure) could not be done. (A cell that fails is not one of these: it is
//! recorded in the summary.)

use std::path::{Path, PathBuf};

/// A sweep-level error; each names the file (and the field) it is about.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// A spec file (sweep, suite, tolerances, comparison) is unreadable or holds a wrong
    /// field or value; the message names the field.
    #[error("{}: {message}", file.display())]
    Spec {
        /// The spec file.
        file: PathBuf,
        /// What is wrong, naming the field.
        message: String,
    },
    /// The regression gate's `tolerances.toml` holds a wrong field or value.
    #[error("{}: {source}", file.display())]
    Tolerances {
        /// The tolerances file.
        file: PathBuf,
        /// What is wrong, naming the field.
        #[source]
        source: Box<ToleranceError>,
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
    Run(#[from] harness::error::Error),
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
    /// A merge's output exists and is not a sweep summary: it is not replaced.
    #[error(
        "{}: refusing to replace it: it exists and is not a sweep summary (its header does not start with {lead}); name another --out",
        file.display()
    )]
    NotASummary {
        /// The file named as the output.
        file: PathBuf,
        /// The columns a sweep summary starts with, comma-separated.
        lead: String,
    },
    /// The worker pool could not be started.
    #[error("thread pool: {0}")]
    Pool(#[from] rayon::ThreadPoolBuildError),
}

impl From<scenario::Error> for StudyError {
    fn from(e: scenario::Error) -> StudyError {
        StudyError::Run(e.into())
    }
}

impl StudyError {
    /// A spec error in `file`.
    pub fn spec(file: &Path, message: impl Into<String>) -> StudyError {
        StudyError::Spec {
            file: file.to_path_buf(),
            message: message.into(),
        }
    }

    /// An I/O (or CSV, or plotting) error at `path`.
    pub fn io(path: &Path, e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> StudyError {
        StudyError::Io {
            path: path.to_path_buf(),
            source: e.into(),
        }
    }

    /// A CSV error while encoding or decoding a table in memory.
    pub fn csv(e: impl Into<Box<dyn std::error::Error + Send + Sync>>) -> StudyError {
        StudyError::Csv(e.into())
    }
}

/// Why a cell's `summary.csv` cannot be trusted (the cell runs again).
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// The file does not parse as CSV.
    #[error("summary.csv does not parse: {0}")]
    Parse(#[source] Box<StudyError>),
    /// Its header is not the runner's columns.
    #[error(
        "summary.csv does not have the runner's columns (missing: {}; unknown: {})",
        or_none(missing),
        or_none(unknown)
    )]
    Columns {
        /// The runner's columns it lacks.
        missing: Vec<String>,
        /// Its columns the runner does not write.
        unknown: Vec<String>,
    },
    /// It holds another number of rows than 1.
    #[error("summary.csv has {0} rows, not 1")]
    Rows(usize),
    /// A column (other than the stop reason) is empty.
    #[error("summary.csv: column `{column}` is empty")]
    Empty {
        /// The column.
        column: String,
    },
    /// A numeric column holds something else than a number.
    #[error("summary.csv: column `{column}` holds `{value}`, not a number")]
    NotANumber {
        /// The column.
        column: String,
        /// What it holds.
        value: String,
    },
}

/// The names, comma-separated, or `none`.
fn or_none(names: &[String]) -> String {
    if names.is_empty() {
        "none".into()
    } else {
        names.join(", ")
    }
}

/// What is wrong with a `tolerances.toml` (`regress::load_tolerances`); each names the field.
#[derive(Debug, thiserror::Error)]
pub enum ToleranceError {
    /// The text is not TOML.
    #[error("{}", .0.to_string().trim_end())]
    Toml(#[source] toml::de::Error),
    /// `seeds` is not a whole number within 1..=100.
    #[error("field `seeds` must be a whole number within 1..=100 (got {0})")]
    Seeds(toml::Value),
    /// `not_gated` is not a list of names.
    #[error("field `not_gated`: {0} (a list of metric names)")]
    NotGated(#[source] toml::de::Error),
    /// A table, or a `not_gated` entry, that names no metric of the runner's summary.
    #[error(
        "{} `{name}` is not a metric of the runner's summary{} (metrics: {})",
        if *in_not_gated { "`not_gated` entry" } else { "table" },
        closest
            .as_ref()
            .map(|k| format!("; did you mean `{k}`?"))
            .unwrap_or_default(),
        known.join(", ")
    )]
    NotAMetric {
        /// The name.
        name: String,
        /// Whether it is a `not_gated` entry (else a table).
        in_not_gated: bool,
        /// The metric closest to it, if one is near enough to be meant.
        closest: Option<String>,
        /// The metrics of the runner's summary.
        known: Vec<String>,
    },
    /// A metric's table holds an unknown field or a wrong value.
    #[error("table `[{metric}]`: {}", source.to_string().trim_end())]
    Table {
        /// The metric.
        metric: String,
        /// What is wrong.
        #[source]
        source: toml::de::Error,
    },
    /// A negative or non-finite `sigmas`, `abs` or `rel`.
    #[error("field `{metric}.{field}` must be zero or positive")]
    Negative {
        /// The metric.
        metric: String,
        /// `sigmas`, `abs` or `rel`.
        field: &'static str,
    },
    /// A metric with a table that is also listed in `not_gated`.
    #[error("`{0}` has a table and is listed in `not_gated`")]
    GatedAndNot(String),
    /// Metrics with neither a table nor a place in `not_gated`.
    #[error(
        "metric(s) {} have no tolerance table and are not listed in `not_gated`: gate them or \
         say they are not gated",
        .0.join(", ")
    )]
    Silent(Vec<String>),
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Why a cell's summary is not trusted reads as the sweep has always printed it.
    #[test]
    fn summary_errors_read_as_before() {
        let columns = SummaryError::Columns {
            missing: vec!["force_rmse".into(), "steps".into()],
            unknown: Vec::new(),
        };
        assert_eq!(
            columns.to_string(),
            "summary.csv does not have the runner's columns (missing: force_rmse, steps; \
             unknown: none)"
        );
        let value = SummaryError::NotANumber {
            column: "steps".into(),
            value: "five".into(),
        };
        assert_eq!(
            value.to_string(),
            "summary.csv: column `steps` holds `five`, not a number"
        );
        assert_eq!(
            SummaryError::Rows(0).to_string(),
            "summary.csv has 0 rows, not 1"
        );
    }
}
