//! Joining the summaries of a sharded sweep (`summary.shard-I-of-N.csv`) into one
//! `summary.csv`, as the unsharded sweep would have written it.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::{StudyError, Table, TAIL_COLUMNS};

/// Parses `summary.shard-I-of-N.csv` into (I, N).
pub fn parse_shard_name(name: &str) -> Option<(usize, usize)> {
    let rest = name.strip_prefix("summary.shard-")?.strip_suffix(".csv")?;
    let (i, n) = rest.split_once("-of-")?;
    Some((i.parse().ok()?, n.parse().ok()?))
}

/// The shard files of `inputs`: each a shard summary file, or a folder whose
/// `summary.shard-*.csv` files are taken.
pub fn shard_files(inputs: &[PathBuf]) -> Result<Vec<PathBuf>, StudyError> {
    let mut files = Vec::new();
    for p in inputs {
        if p.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(p)
                .map_err(|e| StudyError::io(p, e))?
                .flatten()
                .map(|e| e.path())
                .filter(|f| {
                    f.file_name()
                        .and_then(|n| n.to_str())
                        .is_some_and(|n| parse_shard_name(n).is_some())
                })
                .collect();
            if found.is_empty() {
                return Err(StudyError::io(
                    p,
                    "no summary.shard-I-of-N.csv files in this folder",
                ));
            }
            found.sort();
            files.extend(found);
        } else if p.is_file() {
            files.push(p.clone());
        } else {
            return Err(StudyError::io(p, "no such file or folder"));
        }
    }
    Ok(files)
}

/// Merges shard summaries: checks that the shards are all there (each I of one N, once),
/// that no cell appears twice, and returns the rows in cell order with the columns'
/// union (the runner's columns in the order first seen, `status`/`error` last).
pub fn merge(files: &[PathBuf]) -> Result<Table, StudyError> {
    if files.is_empty() {
        return Err(StudyError::Shards("nothing to merge".into()));
    }
    let mut shards: BTreeMap<usize, &Path> = BTreeMap::new();
    let mut count = None;
    for f in files {
        let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let (i, n) = parse_shard_name(name).ok_or_else(|| {
            StudyError::io(f, "not a shard summary (expected summary.shard-I-of-N.csv)")
        })?;
        if *count.get_or_insert(n) != n {
            return Err(StudyError::io(
                f,
                format!(
                    "shard of {n}, but other files are shards of {}",
                    count.unwrap_or(0)
                ),
            ));
        }
        if let Some(prev) = shards.insert(i, f) {
            return Err(StudyError::Shards(format!(
                "shard {i} given twice: {} and {}",
                prev.display(),
                f.display()
            )));
        }
    }
    let n = count.unwrap_or(0);
    let missing: Vec<String> = (0..n)
        .filter(|i| !shards.contains_key(i))
        .map(|i| i.to_string())
        .collect();
    if !missing.is_empty() {
        return Err(StudyError::Shards(format!(
            "missing shard(s) {} of {n}",
            missing.join(", ")
        )));
    }
    let tables: Vec<(PathBuf, Table)> = shards
        .values()
        .map(|f| Table::read(f).map(|t| (f.to_path_buf(), t)))
        .collect::<Result<_, _>>()?;
    let mut header: Vec<String> = Vec::new();
    for (f, t) in &tables {
        if t.column("cell_index").is_none() || t.column("cell").is_none() {
            return Err(StudyError::io(f, "no `cell_index`/`cell` column"));
        }
        for h in &t.header {
            if !TAIL_COLUMNS.contains(&h.as_str()) && !header.contains(h) {
                header.push(h.clone());
            }
        }
    }
    header.extend(TAIL_COLUMNS.iter().map(std::string::ToString::to_string));
    let mut rows: BTreeMap<usize, (String, Vec<String>)> = BTreeMap::new();
    for (f, t) in &tables {
        for (r, _) in t.rows.iter().enumerate() {
            let idx: usize = t
                .get(r, "cell_index")
                .and_then(|s| s.parse().ok())
                .ok_or_else(|| StudyError::io(f, format!("row {}: bad cell_index", r + 1)))?;
            let row: Vec<String> = header
                .iter()
                .map(|h| t.get(r, h).unwrap_or("").to_string())
                .collect();
            let id = t.get(r, "cell").unwrap_or("").to_string();
            if let Some((other, _)) = rows.insert(idx, (id.clone(), row)) {
                return Err(StudyError::io(f, format!("cell {idx} ({id}) also in another shard ({other}): shards of different sweeps?")));
            }
        }
    }
    Ok(Table {
        header,
        rows: rows.into_values().map(|(_, r)| r).collect(),
    })
}

/// Merges the shard summaries of `inputs` (files, or folders of `summary.shard-*.csv`) into
/// `out`, atomically. Into a sweep's own folder only while no shard (or the whole sweep)
/// still writes it (its lock is held meanwhile); an existing `out` is replaced only when it
/// is a sweep summary (the file a typo names may be anything). Returns the number of shard
/// files and the merged table.
pub fn merge_into(inputs: &[PathBuf], out: &Path) -> Result<(usize, Table), StudyError> {
    use harness::output::folder;
    let sweep_folder = out.parent().filter(|p| folder::is_marked(p));
    let _lock = sweep_folder
        .map(|f| folder::lock(&f.join(folder::LOCK), f))
        .transpose()?;
    if out.exists() {
        let is_summary = Table::read(out)
            .is_ok_and(|t| t.header.starts_with(&super::LEAD_COLUMNS.map(String::from)));
        if !is_summary {
            return Err(StudyError::NotASummary {
                file: out.to_path_buf(),
                lead: super::LEAD_COLUMNS.join(","),
            });
        }
    }
    let files = shard_files(inputs)?;
    let table = merge(&files)?;
    table.write_atomic(out)?;
    Ok((files.len(), table))
}
