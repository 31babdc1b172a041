//! Sweep spec files (`scenarios/sweeps/*.toml`) and their expansion into cells.
//!
//! ```toml
//! description = "..."
//! scenarios = ["press_10N_0deg", { name = "press_10N_90deg", label = "wall", overrides = { duration_s = 4.0 } }]
//! [overrides]            # optional: set in every cell (not part of the cell id)
//! duration_s = 4.0
//! [grid]                 # dotted scenario field path -> list of values; cartesian product
//! "press.force_target_n" = [5.0, 10.0, 20.0]
//! "press.ki" = [2.5e-3, 5.0e-3]
//! ```
//!
//! Every table rejects unknown fields. A field path no scenario knows is refused here,
//! before anything runs; a value that makes one cell's scenario invalid is that cell's
//! failure, recorded while the other cells run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde::Deserialize;

use super::{Cell, Plan, StudyError};
use scenario::{self, Override};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    #[serde(default)]
    description: String,
    #[serde(default)]
    name: Option<String>,
    scenarios: Vec<toml::Value>,
    #[serde(default)]
    overrides: toml::Table,
    #[serde(default)]
    grid: toml::Table,
}

/// A `scenarios` entry written as a table.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ScenarioEntry {
    /// Name under `scenarios/` or a path relative to the spec file.
    pub name: String,
    /// The name used in cell ids and the `scenario` column (default: the file stem).
    #[serde(default)]
    pub label: Option<String>,
    /// Overrides for this scenario only.
    #[serde(default)]
    pub overrides: toml::Table,
}

/// Flattens nested tables into dotted paths (`[grid.press] ki = ...` is `"press.ki"`).
pub(crate) fn flatten(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in table {
        let path = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(t) => flatten(t, &path, out),
            _ => out.push((path, v.clone())),
        }
    }
}

/// Resolves a scenario named in a spec: a path (relative to the spec's folder) when it
/// looks like one, else `scenarios/NAME.toml`.
pub(crate) fn resolve_scenario(spec_dir: &Path, arg: &str) -> PathBuf {
    if arg.ends_with(".toml") || arg.contains('/') {
        spec_dir.join(arg)
    } else {
        scenario::project_root()
            .join("scenarios")
            .join(format!("{arg}.toml"))
    }
}

/// Resolves a sweep spec argument: an existing path, or a name under `scenarios/sweeps/`.
pub fn resolve(arg: &str) -> PathBuf {
    let p = PathBuf::from(arg);
    if p.is_file() || arg.ends_with(".toml") || arg.contains('/') {
        p
    } else {
        scenario::project_root()
            .join("scenarios")
            .join("sweeps")
            .join(format!("{arg}.toml"))
    }
}

/// Formats a TOML value for a CSV column (floats in their shortest exact form).
pub fn format_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn id_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Array(a) => a.iter().map(id_value).collect::<Vec<_>>().join("_"),
        other => format_value(other),
    }
}

/// Makes `raw` safe as a folder name: letters, digits and `._=+-` kept, the rest `_`,
/// no leading dot; very long ids are shortened and given a hash of the full id.
pub fn sanitize_id(raw: &str) -> String {
    let mut s: String = raw
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.starts_with('.') {
        s.replace_range(0..1, "_");
    }
    if s.len() > 150 {
        // A hash of the full id keeps shortened ids distinct.
        let h = harness::provenance::fnv1a(raw.as_bytes());
        s.truncate(120);
        s = format!("{s}~{h:016x}");
    }
    s
}

/// Checks that each override path exists in the scenario `file` (loading it with that
/// override alone); `field` names where the path was written, for the error.
pub(crate) fn check_paths(
    spec: &Path,
    file: &Path,
    paths: &[(String, toml::Value, String)],
) -> Result<(), StudyError> {
    if let Err(e) = scenario::load(file) {
        if e.is_field_path() {
            return Err(StudyError::spec(spec, e.to_string()));
        }
    }
    for (path, value, field) in paths {
        if let Err(e) = scenario::load_with_overrides(file, &[(path.clone(), value.clone())]) {
            if e.is_field_path() {
                return Err(StudyError::spec(
                    spec,
                    format!(
                        "field `{field}`: `{path}` is not a field of scenario {}: {e}",
                        file.display()
                    ),
                ));
            }
        }
    }
    Ok(())
}

/// Parses the `scenarios` list: each a name/path string or a table.
pub(crate) fn parse_scenarios(
    spec: &Path,
    values: &[toml::Value],
) -> Result<Vec<(PathBuf, String, Vec<Override>)>, StudyError> {
    let dir = spec.parent().unwrap_or(Path::new("."));
    let mut out = Vec::new();
    for (i, v) in values.iter().enumerate() {
        let entry = match v {
            toml::Value::String(s) => ScenarioEntry {
                name: s.clone(),
                label: None,
                overrides: toml::Table::new(),
            },
            toml::Value::Table(_) => v.clone().try_into().map_err(|e: toml::de::Error| {
                StudyError::spec(
                    spec,
                    format!("field `scenarios[{i}]`: {}", e.to_string().trim_end()),
                )
            })?,
            other => {
                return Err(StudyError::spec(
                    spec,
                    format!(
                        "field `scenarios[{i}]`: expected a scenario name or a table, got {other}"
                    ),
                ))
            }
        };
        let file = resolve_scenario(dir, &entry.name);
        if !file.is_file() {
            return Err(StudyError::spec(
                spec,
                format!(
                    "field `scenarios[{i}]`: scenario `{}` not found ({})",
                    entry.name,
                    file.display()
                ),
            ));
        }
        let label = entry.label.unwrap_or_else(|| {
            file.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| entry.name.clone())
        });
        let mut ov = Vec::new();
        flatten(&entry.overrides, "", &mut ov);
        out.push((file, label, ov));
    }
    Ok(out)
}

/// The grid's axes: each path with its non-empty list of values.
fn grid_axes(
    spec: &Path,
    grid: &BTreeMap<String, toml::Value>,
) -> Result<Vec<(String, Vec<toml::Value>)>, StudyError> {
    let mut axes = Vec::new();
    for (path, v) in grid {
        match v {
            toml::Value::Array(a) if !a.is_empty() => axes.push((path.clone(), a.clone())),
            toml::Value::Array(_) => {
                return Err(StudyError::spec(
                    spec,
                    format!("field `grid.\"{path}\"`: the list of values is empty"),
                ))
            }
            other => {
                return Err(StudyError::spec(
                    spec,
                    format!("field `grid.\"{path}\"`: expected a list of values, got {other}"),
                ))
            }
        }
    }
    Ok(axes)
}

/// Refuses two cells with one id (their folders would be one).
fn distinct_ids(spec: &Path, cells: &[Cell]) -> Result<(), StudyError> {
    let mut seen = BTreeMap::new();
    for c in cells {
        if let Some(prev) = seen.insert(c.id.clone(), c.index) {
            return Err(StudyError::spec(
                spec,
                format!(
                    "cells {prev} and {} have the same id `{}` (a scenario listed twice? give one a `label`)",
                    c.index, c.id
                ),
            ));
        }
    }
    Ok(())
}

/// Reads a sweep spec and expands it into its cells (in a fixed order: scenarios in the
/// order written, then the grid's cartesian product with paths sorted, the last fastest).
/// Errors name the file and the field; nothing is written.
pub fn load(spec: &Path) -> Result<Plan, StudyError> {
    let text = std::fs::read_to_string(spec).map_err(|e| StudyError::io(spec, e))?;
    let sf: SpecFile =
        toml::from_str(&text).map_err(|e| StudyError::spec(spec, e.to_string().trim_end()))?;
    if sf.scenarios.is_empty() {
        return Err(StudyError::spec(
            spec,
            "field `scenarios`: the list is empty",
        ));
    }
    let scenarios = parse_scenarios(spec, &sf.scenarios)?;
    let mut common = Vec::new();
    flatten(&sf.overrides, "", &mut common);
    let mut grid = Vec::new();
    flatten(&sf.grid, "", &mut grid);
    // Sorted by path, whatever map the TOML parser uses.
    let grid: BTreeMap<String, toml::Value> = grid.into_iter().collect();
    let axes = grid_axes(spec, &grid)?;
    for (file, _, own) in &scenarios {
        let mut paths: Vec<(String, toml::Value, String)> = common
            .iter()
            .map(|(p, v)| (p.clone(), v.clone(), format!("overrides.\"{p}\"")))
            .collect();
        paths.extend(own.iter().map(|(p, v)| {
            (
                p.clone(),
                v.clone(),
                format!("scenarios[..].overrides.\"{p}\""),
            )
        }));
        paths.extend(
            axes.iter()
                .map(|(p, vs)| (p.clone(), vs[0].clone(), format!("grid.\"{p}\""))),
        );
        check_paths(spec, file, &paths)?;
    }

    let name = sf.name.clone().unwrap_or_else(|| {
        spec.file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into())
    });
    let mut cells = Vec::new();
    let combos: usize = axes.iter().map(|(_, v)| v.len()).product();
    for (file, label, own) in &scenarios {
        for k in 0..combos {
            // Mixed-radix digits of k, the last axis fastest.
            let mut rest = k;
            let mut picks = vec![0usize; axes.len()];
            for (a, (_, vals)) in axes.iter().enumerate().rev() {
                picks[a] = rest % vals.len();
                rest /= vals.len();
            }
            let mut raw_id = label.clone();
            let mut params = Vec::new();
            let mut overrides: Vec<Override> = common.clone();
            overrides.extend(own.iter().cloned());
            for (a, (path, vals)) in axes.iter().enumerate() {
                let v = &vals[picks[a]];
                raw_id.push_str(&format!("__{path}={}", id_value(v)));
                params.push((path.clone(), format_value(v)));
                overrides.push((path.clone(), v.clone()));
            }
            cells.push(Cell {
                index: cells.len(),
                id: sanitize_id(&raw_id),
                scenario: label.clone(),
                file: file.clone(),
                params,
                overrides,
            });
        }
    }
    distinct_ids(spec, &cells)?;
    Ok(Plan {
        name,
        description: sf.description,
        param_columns: axes.iter().map(|(p, _)| p.clone()).collect(),
        cells,
        shard_by: None,
    })
}
