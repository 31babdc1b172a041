//! Why a scenario is refused: the problem, typed, that [`crate::error::Error::Scenario`]
//! carries with the file's name. A leaf module, so that the error type and the scenario
//! loader need not import each other.

use controllers::field::FieldError;

use crate::randomize::PresetTableError;

/// Why a scenario is refused.
#[derive(Debug, thiserror::Error)]
pub enum Invalid {
    /// The text is not TOML, or a value has the wrong type (toml's message, with the line
    /// and column where the file was parsed directly).
    #[error("{}", .0.to_string().trim_end())]
    Decode(#[source] toml::de::Error),
    /// A key or an override's path that the schema does not have.
    #[error(transparent)]
    Path(#[from] PathError),
    /// Neither or both of `[press]` and `[wiping]`.
    #[error("{0}")]
    Task(&'static str),
    /// The `[sensing]` or `[randomize]` table.
    #[error(transparent)]
    Preset(#[from] PresetTableError),
    /// A value out of its range, or at odds with another.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// A run too large for one machine.
    #[error("the run {what} ({fields}), more than the limit of {limit:.0e} ({why})")]
    TooLarge {
        /// How large it is.
        what: String,
        /// What it is made of.
        fields: &'static str,
        /// The limit.
        limit: f64,
        /// Why the limit.
        why: &'static str,
    },
    /// An override the schema refuses.
    #[error("field `{path}` (set to {value}): {source}")]
    Override {
        /// The override's path.
        path: String,
        /// Its value.
        value: toml::Value,
        /// Why.
        #[source]
        source: Box<Invalid>,
    },
    /// The overrides together are refused, and no single one is to blame (the file itself
    /// does not decode).
    #[error("with overrides: {0}")]
    WithOverrides(#[source] Box<Invalid>),
}

/// A dotted field path that leads to no field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// An empty path or an empty part.
    #[error("the field path `{path}` is empty or has an empty part")]
    Empty {
        /// The path.
        path: String,
    },
    /// A part that is a value, not a table.
    #[error("field path `{path}`: `{part}` is not a table")]
    NotATable {
        /// The path.
        path: String,
        /// The part that is not a table.
        part: String,
    },
    /// A field the schema does not have.
    #[error("unknown field `{path}`; the fields of {} are: {}", table_name(table), known.join(", "))]
    Unknown {
        /// The path.
        path: String,
        /// The table it would be in (empty: the top level).
        table: String,
        /// The fields that table has.
        known: Vec<String>,
    },
}

fn table_name(table: &str) -> String {
    if table.is_empty() {
        "a scenario".into()
    } else {
        format!("`[{table}]`")
    }
}
