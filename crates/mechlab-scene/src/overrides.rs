//! `--set KEY=VALUE` overrides: dotted keys as TOML reads them, set in a scene table
//! before it is read.

use std::path::Path;

use toml::{Table, Value};

use mechlab_input::InputError;

/// One `--set KEY=VALUE` (or one sweep coordinate).
#[derive(Clone, Debug, PartialEq)]
pub struct Override {
    pub key: String,
    pub value: Value,
}

impl Override {
    /// Parses `KEY=VALUE`; VALUE is a TOML value, or else taken as a string.
    pub fn parse(text: &str) -> Result<Self, String> {
        let (key, value) = text
            .split_once('=')
            .ok_or_else(|| format!("`{text}` is not KEY=VALUE"))?;
        let key = key.trim();
        key_parts(key)?;
        Ok(Override {
            key: key.to_string(),
            value: parse_value(value.trim()),
        })
    }
}

/// Exactly one TOML value, or else the text itself as a string (so that
/// `5\n[other]\nx = 1` is a string, not 5 with the rest dropped).
pub fn parse_value(text: &str) -> Value {
    match format!("v = {text}").parse::<Table>() {
        Ok(mut table) if table.len() == 1 => table.remove("v").expect("the one key"),
        _ => Value::String(text.to_string()),
    }
}

/// The parts of a dotted key as TOML reads them: `a.b`, `"a".b`, and `a."b.c"`
/// (two parts, the second with a dot in it).
pub fn key_parts(key: &str) -> Result<Vec<String>, String> {
    let not_a_key = || format!("`{key}` is not a dotted key");
    let table: Table = format!("{key} = 0").parse().map_err(|_| not_a_key())?;
    let mut parts = Vec::new();
    let mut current = &table;
    loop {
        let mut entries = current.iter();
        let (Some((part, value)), None) = (entries.next(), entries.next()) else {
            return Err(not_a_key());
        };
        parts.push(part.clone());
        match value {
            Value::Table(inner) => current = inner,
            Value::Integer(0) => return Ok(parts),
            _ => return Err(not_a_key()),
        }
    }
}

/// Sets `key` (dotted, as TOML reads it) in `table`, creating tables on the way.
pub fn set_key(table: &mut Table, key: &str, value: Value) -> Result<(), String> {
    let parts = key_parts(key)?;
    let mut parts = parts.iter().peekable();
    let mut current = table;
    let mut path = String::new();
    while let Some(part) = parts.next() {
        path = if path.is_empty() {
            part.clone()
        } else {
            format!("{path}.{part}")
        };
        if parts.peek().is_none() {
            current.insert(part.clone(), value);
            return Ok(());
        }
        let entry = current
            .entry(part.clone())
            .or_insert_with(|| Value::Table(Table::new()));
        current = match entry {
            Value::Table(t) => t,
            _ => return Err(format!("`{path}` is a value, not a table")),
        };
    }
    Ok(())
}

/// Applies `--set` overrides (or one sweep run's values) to a scene table.
pub fn apply_overrides(path: &Path, table: &mut Table, overrides: &[Override]) -> Result<(), InputError> {
    for o in overrides {
        set_key(table, &o.key, o.value.clone()).map_err(|reason| InputError::new(path, &o.key, reason))?;
    }
    Ok(())
}
