//! Dotted field paths: `--set FIELD=VALUE` overrides, and the schema's known fields,
//! against which every path (and every key of a scenario file) is checked before anything
//! decodes, so a typo is an [`PathError::Unknown`] by type, not a message to match.

use controllers::wiping::WipingConfig;
use controllers::PressConfig;
use serde::de::{self, Deserialize, Visitor};
use world_model::sensors::{EncoderModel, PerceptionModel, WristSensorModel};
use world_model::SensingConfig;

use super::tables::{ImpedanceConfig, SceneConfig, SurfaceConfig, WristConfig};
use crate::invalid::PathError;
use crate::randomize::RandomizeConfig;

/// A value to set in a scenario before it is parsed: a dotted field path
/// (`press.force_target_n`, `surface.tilt_deg`) and its TOML value.
pub type Override = (String, toml::Value);

/// Why a `--set` argument was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetError {
    /// No `=`.
    #[error("--set {arg}: expected FIELD=VALUE, e.g. wiping.k_c=0.05")]
    NoValue {
        /// The argument.
        arg: String,
    },
    /// A path with an empty part.
    #[error("--set {arg}: {source}")]
    Path {
        /// The argument.
        arg: String,
        /// What is wrong with its path.
        #[source]
        source: PathError,
    },
    /// A value that is not TOML and not a bare word.
    #[error("--set {arg}: `{value}` is not a TOML value")]
    NotToml {
        /// The argument.
        arg: String,
        /// Its value part.
        value: String,
    },
}

/// Parses a command-line `--set FIELD=VALUE`: VALUE is a TOML value (`0.05`, `true`,
/// `[0.5, 0.0, 0.5]`, `"text"`), or a bare word taken as a string (`phase_ilc`).
pub fn parse_set(arg: &str) -> Result<Override, SetError> {
    let (key, value) = arg.split_once('=').ok_or_else(|| SetError::NoValue {
        arg: arg.to_string(),
    })?;
    let key = key.trim();
    if key.is_empty() || key.split('.').any(|part| part.trim().is_empty()) {
        return Err(SetError::Path {
            arg: arg.to_string(),
            source: PathError::Empty {
                path: key.to_string(),
            },
        });
    }
    let value = value.trim();
    let parsed = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .and_then(|mut t| t.remove("v"));
    let value = match parsed {
        Some(v) => v,
        None if !value.is_empty()
            && value
                .chars()
                .all(|c| c.is_alphanumeric() || "_-./".contains(c)) =>
        {
            toml::Value::String(value.to_string())
        }
        None => {
            return Err(SetError::NotToml {
                arg: arg.to_string(),
                value: value.to_string(),
            })
        }
    };
    Ok((key.to_string(), value))
}

/// Sets `path` (dotted) in `table` to `value`, creating intermediate tables.
pub fn set_path(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<(), PathError> {
    let mut parts: Vec<&str> = path.split('.').collect();
    let leaf = parts
        .pop()
        .filter(|l| !l.is_empty())
        .ok_or_else(|| PathError::Empty {
            path: path.to_string(),
        })?;
    let mut cur = table;
    for part in parts {
        let entry = cur
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry.as_table_mut().ok_or_else(|| PathError::NotATable {
            path: path.to_string(),
            part: part.to_string(),
        })?;
    }
    cur.insert(leaf.to_string(), value);
    Ok(())
}

/// The fields of the table at `table` (dotted; empty for the top level), or `None` where
/// no such table exists.
pub fn known_fields(table: &str) -> Option<Vec<String>> {
    let names = |f: &[&str]| f.iter().map(ToString::to_string).collect::<Vec<_>>();
    let with_preset = |mut v: Vec<String>| {
        v.insert(0, "preset".into());
        v
    };
    Some(match table {
        "" => names(fields::<super::ScenarioFile>()),
        "scene" => names(fields::<SceneConfig>()),
        "surface" => names(fields::<SurfaceConfig>()),
        "press" => names(fields::<PressConfig>()),
        "wiping" => names(fields::<WipingConfig>()),
        "holder" => names(fields::<crate::holder::HolderConfig>()),
        "handover" => names(fields::<controllers::handover::HandoverConfig>()),
        "impedance" => names(fields::<ImpedanceConfig>()),
        "wrist" => names(fields::<WristConfig>()),
        "sensing" => with_preset(names(fields::<SensingConfig>())),
        "sensing.wrist" => names(fields::<WristSensorModel>()),
        "sensing.perception" => names(fields::<PerceptionModel>()),
        "sensing.encoders" => names(fields::<EncoderModel>()),
        "randomize" => with_preset(names(fields::<RandomizeConfig>())),
        _ => return None,
    })
}

/// Checks that `path` names a field of the schema.
pub fn check_path(path: &str) -> Result<(), PathError> {
    let parts: Vec<&str> = path.split('.').collect();
    let (leaf, tables) = parts.split_last().ok_or_else(|| PathError::Empty {
        path: path.to_string(),
    })?;
    let mut table = String::new();
    for part in tables.iter().chain(std::iter::once(leaf)) {
        let known = known_fields(&table).ok_or_else(|| PathError::NotATable {
            path: path.to_string(),
            part: table.clone(),
        })?;
        if !known.iter().any(|k| k == part) {
            return Err(PathError::Unknown {
                path: path.to_string(),
                table,
                known,
            });
        }
        if !table.is_empty() {
            table.push('.');
        }
        table.push_str(part);
    }
    Ok(())
}

/// Checks every key of a scenario document (tables key by key) against the schema.
pub fn check_keys(doc: &toml::Table) -> Result<(), PathError> {
    fn walk(t: &toml::Table, prefix: &str) -> Result<(), PathError> {
        for (k, v) in t {
            let path = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            check_path(&path)?;
            if let (toml::Value::Table(sub), Some(_)) = (v, known_fields(&path)) {
                walk(sub, &path)?;
            }
        }
        Ok(())
    }
    walk(doc, "")
}

/// The field names serde's derive gives a struct (`deserialize_struct`'s `fields`), read
/// by a deserializer that records them and decodes nothing.
fn fields<'de, T: Deserialize<'de>>() -> &'static [&'static str] {
    let mut found: &'static [&'static str] = &[];
    let _ = T::deserialize(FieldNames(&mut found));
    found
}

/// The deserializer [`fields`] uses.
struct FieldNames<'a>(&'a mut &'static [&'static str]);

/// [`FieldNames`]' answer to every request: it decodes nothing.
#[derive(Debug)]
struct Recorded;

impl std::fmt::Display for Recorded {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("field names recorded")
    }
}

impl std::error::Error for Recorded {}

impl de::Error for Recorded {
    fn custom<T: std::fmt::Display>(_: T) -> Self {
        Recorded
    }
}

impl<'de> de::Deserializer<'de> for FieldNames<'_> {
    type Error = Recorded;

    fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Recorded> {
        Err(Recorded)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        fields: &'static [&'static str],
        _: V,
    ) -> Result<V::Value, Recorded> {
        *self.0 = fields;
        Err(Recorded)
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf
        option unit unit_struct newtype_struct seq tuple tuple_struct map enum identifier
        ignored_any
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The schema's fields are read from the types themselves, and a typo is an
    /// `Unknown` naming its table's fields.
    #[test]
    fn a_path_is_checked_against_the_schemas_own_fields() {
        assert!(known_fields("wiping").unwrap().contains(&"k_c".to_string()));
        assert!(known_fields("")
            .unwrap()
            .contains(&"settle_time_s".to_string()));
        for ok in [
            "wiping.k_c",
            "sensing.wrist.noise_force_n",
            "randomize.preset",
            "duration_s",
        ] {
            check_path(ok).unwrap_or_else(|e| panic!("{ok}: {e}"));
        }
        let Err(PathError::Unknown { table, known, .. }) = check_path("wiping.kc") else {
            panic!("a typo is unknown");
        };
        assert_eq!(table, "wiping");
        assert!(known.contains(&"k_c".to_string()));
        assert!(matches!(
            check_path("wiping.k_c.x"),
            Err(PathError::NotATable { .. })
        ));
    }
}
