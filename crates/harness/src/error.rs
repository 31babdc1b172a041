//! The runner's errors. Each names the file (and the field) it is about.

use std::path::PathBuf;

/// Why a scenario could not be run or its results written.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scenario could not be loaded or its task built.
    #[error(transparent)]
    Scenario(#[from] scenario::Error),
    /// The scene could not be loaded at the scenario's rates.
    #[error("{}: {source}", scenario.display())]
    Simulation {
        /// The scenario file.
        scenario: PathBuf,
        /// The simulator's error.
        #[source]
        source: control_loop::LoadError,
    },
    /// The controller refused to start or to learn.
    #[error("{}: {source}", scenario.display())]
    Controller {
        /// The scenario file.
        scenario: PathBuf,
        /// The controller's error.
        #[source]
        source: controllers::ControllerError,
    },
    /// An output folder that must not be written: a folder this project did not write
    /// (without `--force`), the working folder, a folder above it, a root, a file.
    #[error("{}: refusing to write results here: {reason}", path.display())]
    OutputRefused {
        /// The folder named.
        path: PathBuf,
        /// Why it is refused, and what to do instead.
        reason: String,
    },
    /// Another process is writing the output folder (it holds the folder's lock).
    #[error(
        "{}: another run{} is writing this folder (lock {}); wait for it to end or name another folder",
        folder.display(),
        holder.map(|p| format!(" (pid {p})")).unwrap_or_default(),
        lock_file.display()
    )]
    Locked {
        /// The folder.
        folder: PathBuf,
        /// Its lock file.
        lock_file: PathBuf,
        /// The pid the lock file names, when it names one.
        holder: Option<u32>,
    },
    /// A results file or folder could not be written.
    #[error("{}: {source}", path.display())]
    Output {
        /// The file or folder.
        path: PathBuf,
        /// What failed: the I/O, CSV or drawing error itself.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

impl Error {
    /// Whether the error says a field path is wrong (a field the scenario does not know),
    /// rather than a value.
    pub fn is_field_path(&self) -> bool {
        matches!(self, Error::Scenario(e) if e.is_field_path())
    }

    /// An output folder refused for `reason`.
    pub fn refused(path: impl Into<PathBuf>, reason: impl Into<String>) -> Error {
        Error::OutputRefused {
            path: path.into(),
            reason: reason.into(),
        }
    }

    /// An output error at `path`, keeping its source (an `io::Error`, a `csv::Error`, or
    /// a message where the library's error is not `'static`, as plotters' is not).
    pub fn output(
        path: impl Into<PathBuf>,
        source: impl Into<Box<dyn std::error::Error + Send + Sync>>,
    ) -> Error {
        Error::Output {
            path: path.into(),
            source: source.into(),
        }
    }
}

/// The runner's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
