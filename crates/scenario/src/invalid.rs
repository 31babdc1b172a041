//! Why a scenario is refused: the problem, typed, that [`crate::error::Error::Invalid`]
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
    /// An override the schema refuses: blamed on `--set`, the field named once.
    #[error("--set {path}={value}: {}", override_problem(path, source))]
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
    /// A field the schema does not have: the nearest known name where one is near
    /// (edit distance, [`did_you_mean`]), else the table's fields.
    #[error("{}", unknown_text(path, table, known, &format!("unknown field `{path}`")))]
    Unknown {
        /// The path.
        path: String,
        /// The table it would be in (empty: the top level).
        table: String,
        /// The fields that table has.
        known: Vec<String>,
    },
}

/// What is wrong with an override's value, without naming its field a second time.
fn override_problem(path: &str, problem: &Invalid) -> String {
    let field = match problem {
        Invalid::Field(e) | Invalid::Preset(PresetTableError::Field(e)) => Some(e),
        _ => None,
    };
    match (field, problem) {
        (Some(e), _) if e.field == path => e.problem.to_string(),
        // toml names the field on a line of its own (`in `wiping.periods``): once is enough.
        (_, Invalid::Decode(e)) => {
            let text = e.to_string();
            let text = text.trim_end();
            text.strip_suffix(&format!("in `{path}`"))
                .unwrap_or(text)
                .trim_end()
                .to_string()
        }
        _ => problem.to_string(),
    }
}

/// The known name nearest to `name` where it is near enough to be the one meant: at most
/// 2 edits (Damerau-Levenshtein: a swap of two neighbours is one), and fewer than half of
/// the longer name's length (`kc` → `k_c`, `forse_target_n` → `force_target_n`; `x`
/// suggests nothing). The one "did you mean" of the workspace: scenario fields, override
/// paths, the gate's tolerances, a comparison's metrics.
pub fn did_you_mean<'a, K>(name: &str, known: impl IntoIterator<Item = &'a K>) -> Option<&'a str>
where
    K: AsRef<str> + ?Sized + 'a,
{
    known
        .into_iter()
        .map(|k| {
            let k = k.as_ref();
            (strsim::damerau_levenshtein(name, k), k)
        })
        .filter(|&(d, k)| d <= 2 && 2 * d < name.chars().count().max(k.chars().count()))
        .min_by_key(|&(d, _)| d)
        .map(|(_, k)| k)
}

impl PathError {
    /// The problem without the path, for a message that has named it (`--set PATH=…`).
    pub fn without_path(&self) -> String {
        match self {
            PathError::Empty { .. } => "the path is empty or has an empty part".into(),
            PathError::NotATable { part, .. } => format!("`{part}` is not a table"),
            PathError::Unknown { path, table, known } => {
                unknown_text(path, table, known, "no such field")
            }
        }
    }
}

/// `head`, then the known name nearest to `path`'s last part or the table's fields.
fn unknown_text(path: &str, table: &str, known: &[String], head: &str) -> String {
    let leaf = path.rsplit('.').next().unwrap_or(path);
    match did_you_mean(leaf, known) {
        Some(near) => {
            let full = if table.is_empty() {
                near.to_string()
            } else {
                format!("{table}.{near}")
            };
            format!("{head}; did you mean `{full}`?")
        }
        None => format!(
            "{head}; the fields of {} are: {}",
            table_name(table),
            known.join(", ")
        ),
    }
}

fn table_name(table: &str) -> String {
    if table.is_empty() {
        "a scenario".into()
    } else {
        format!("`[{table}]`")
    }
}
