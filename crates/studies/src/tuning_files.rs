//! A tuning's files, whichever tuner wrote them (`tune`, `tune_handover`): its evaluations,
//! its `tuning.md` and the tuned file the report applies.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::sweep::{self, StudyError, Table};

/// Writes a tuning's files: `OUT/evaluations.csv` (one row an evaluation), `OUT/tuning.md`
/// (`markdown`) and the tuned file (its comment `header`, then the result as TOML), each
/// atomically; their paths, the tuned file first.
pub(crate) fn write<E: Serialize, T: Serialize>(
    out: &Path,
    evaluations: &[E],
    markdown: &str,
    (file, header, tuned): (&Path, &str, &T),
) -> Result<Vec<PathBuf>, StudyError> {
    let csv = out.join("evaluations.csv");
    Table::from_serialize(evaluations)?.write_atomic(&csv)?;
    let md = out.join("tuning.md");
    sweep::table::write_atomic(&md, markdown.as_bytes())?;
    if let Some(dir) = file.parent() {
        std::fs::create_dir_all(dir).map_err(|e| StudyError::io(dir, e))?;
    }
    let body = toml::to_string(tuned).map_err(|e| StudyError::io(file, e))?;
    sweep::table::write_atomic(file, format!("{header}{body}").as_bytes())?;
    Ok(vec![file.to_path_buf(), md, csv])
}
