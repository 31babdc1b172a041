//! A table with a preset (`[sensing]`, `[randomize]`): the preset's values, the table's
//! other fields laid over them (nested tables field by field, anything else replacing),
//! then checked. The one decoder both tables read through.

use controllers::field::FieldError;
use serde::{de::DeserializeOwned, Serialize};

/// Why a `[randomize]` (or `[sensing]`) table was refused.
#[derive(Debug, thiserror::Error)]
pub enum PresetTableError {
    /// A field out of range.
    #[error(transparent)]
    Field(#[from] FieldError),
    /// The table does not decode (a wrong type, an unknown field), or its preset is not
    /// one of the choices.
    #[error("{table}: {}", .source.to_string().trim_end())]
    Decode {
        /// `randomize` or `sensing` (or their `.preset`).
        table: &'static str,
        /// toml's error.
        #[source]
        source: toml::de::Error,
    },
    /// The preset could not be written as a table to lay the fields over (a bug).
    #[error("{table}: {source}")]
    Encode {
        /// `randomize` or `sensing`.
        table: &'static str,
        /// toml's error.
        #[source]
        source: toml::ser::Error,
    },
}

/// Decodes the table `name` (`preset_path`: its preset field's dotted path, for errors):
/// its `preset` field (absent: `base(None)`), the preset's values from `base`, the table's
/// other fields laid over them, then `validate`.
pub fn decode<P, C>(
    mut table: toml::Table,
    (name, preset_path): (&'static str, &'static str),
    base: impl FnOnce(Option<P>) -> C,
    validate: impl FnOnce(&C) -> Result<(), FieldError>,
) -> Result<C, PresetTableError>
where
    P: DeserializeOwned,
    C: Serialize + DeserializeOwned,
{
    let preset = match table.remove("preset") {
        None => None,
        Some(v) => Some(v.try_into().map_err(|source| PresetTableError::Decode {
            table: preset_path,
            source,
        })?),
    };
    let mut merged =
        toml::Table::try_from(base(preset)).map_err(|source| PresetTableError::Encode {
            table: name,
            source,
        })?;
    overlay(&mut merged, table);
    let config: C =
        toml::Value::Table(merged)
            .try_into()
            .map_err(|source| PresetTableError::Decode {
                table: name,
                source,
            })?;
    validate(&config)?;
    Ok(config)
}

/// Lays `top` over `base`: tables merge key by key, anything else replaces.
fn overlay(base: &mut toml::Table, top: toml::Table) {
    for (key, value) in top {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => overlay(b, t),
            (_, v) => {
                base.insert(key, v);
            }
        }
    }
}
