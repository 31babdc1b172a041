//! Why a scenario could not be loaded or its task built. Each names the file (and the
//! field) it is about.

use std::path::PathBuf;

/// Why a scenario could not be read, decoded, validated or built into its task.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The scenario file cannot be read.
    #[error("{}: {source}", file.display())]
    Read {
        /// The scenario file.
        file: PathBuf,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The scenario does not parse, or holds a value out of range; the problem names the
    /// field (and the line where the file was parsed directly). A problem an override
    /// causes is blamed on the override first, the file named after it.
    #[error("{}", scenario_text(file, problem))]
    Invalid {
        /// The scenario file.
        file: PathBuf,
        /// What is wrong, naming the field.
        #[source]
        problem: Box<crate::invalid::Invalid>,
    },
    /// An override's dotted path that does not lead to a field: blamed on `--set`.
    #[error("--set {set}: {} (in the scenario {})", source.without_path(), file.display())]
    FieldPath {
        /// The scenario file.
        file: PathBuf,
        /// The override as given (`wiping.kc=0.004`).
        set: String,
        /// What is wrong with the path.
        #[source]
        source: Box<crate::invalid::PathError>,
    },
    /// A file a scenario field names is missing or unusable.
    #[error("{}: field `{field}`: {}: {source}", scenario.display(), path.display())]
    Input {
        /// The scenario file.
        scenario: PathBuf,
        /// The field that names the file (`wiping.demonstration`, ...).
        field: &'static str,
        /// The file.
        path: PathBuf,
        /// What is wrong with it: the I/O, demonstration or controller error itself, or a
        /// message where nothing failed but the file does not fit.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

fn scenario_text(file: &std::path::Path, problem: &crate::invalid::Invalid) -> String {
    match problem {
        crate::invalid::Invalid::Override { .. } => {
            format!("{problem} (in the scenario {})", file.display())
        }
        _ => format!("{}: {problem}", file.display()),
    }
}

impl Error {
    /// Whether the error says a field path is wrong (a field the scenario does not know),
    /// rather than a value.
    pub fn is_field_path(&self) -> bool {
        matches!(self, Error::FieldPath { .. })
            || matches!(self, Error::Invalid { problem, .. }
                if matches!(**problem, crate::invalid::Invalid::Path(_)))
    }
}

/// The schema's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
