//! The rules of a `[sweep]` table (and `--over`): which keys an entry sets, and
//! which entries are linked.

use toml::Value;

use super::overrides::{Override, key_parts};
use super::schema::{SECTIONS, keys};

/// Whether `part` is a top-level key of a scene file.
fn is_top_key(part: &str) -> bool {
    SECTIONS.contains(&part) || keys::children("").any(|k| k == part)
}

/// Whether a `[sweep]` (or `--over`) entry is linked: its name is no scene key
/// (its first part is not a top-level key), and each of its values is a table of
/// scene keys set together in one run, e.g.
/// `strategy = [{ "controller.strategy" = "hierarchical" }, { "controller.strategy" = "conflicting", "controller.kappa" = 2.0 }]`.
pub fn is_linked_sweep_key(key: &str) -> bool {
    key_parts(key).map_or(true, |parts| !is_top_key(&parts[0]))
}

/// The scene keys one value of a sweep entry sets: the entry's key itself, or
/// for a linked entry the keys of the value's table, in table order.
pub fn sweep_overrides(key: &str, value: &Value) -> Vec<Override> {
    match value {
        Value::Table(linked) if is_linked_sweep_key(key) => linked
            .iter()
            .map(|(key, value)| Override {
                key: key.clone(),
                value: value.clone(),
            })
            .collect(),
        _ => vec![Override {
            key: key.to_string(),
            value: value.clone(),
        }],
    }
}

/// The scene keys a sweep entry sets in every run (those of its first value).
pub fn sweep_entry_keys(key: &str, values: &[Value]) -> Vec<String> {
    values
        .first()
        .map(|value| sweep_overrides(key, value).into_iter().map(|o| o.key).collect())
        .unwrap_or_default()
}

/// A scene key that two sweep entries set, if any.
pub fn repeated_sweep_key<'a>(entries: impl IntoIterator<Item = (&'a str, &'a [Value])>) -> Option<String> {
    let mut seen: Vec<String> = Vec::new();
    for (key, values) in entries {
        for set in sweep_entry_keys(key, values) {
            if seen.contains(&set) {
                return Some(set);
            }
            seen.push(set);
        }
    }
    None
}

/// What is wrong with a sweep entry's shape, if anything: the sweep table itself
/// swept, or a linked entry whose values are not tables of the same scene keys.
pub fn check_sweep_entry(key: &str, values: &[Value]) -> Result<(), String> {
    if key_parts(key).is_ok_and(|parts| parts[0] == "sweep") {
        return Err("cannot sweep over the sweep table".to_string());
    }
    if !is_linked_sweep_key(key) {
        return Ok(());
    }
    let keys = sweep_entry_keys(key, values);
    for (i, value) in values.iter().enumerate() {
        let Value::Table(linked) = value else {
            return Err(format!(
                "`{key}` is not a scene key, so it is a linked entry: each value must be a table of scene keys set \
                 together, e.g. {{ \"controller.kappa\" = 5.0, \"controller.strategy\" = \"conflicting\" }}; value {} is {value}",
                i + 1
            ));
        };
        if linked.is_empty() {
            return Err(format!("value {} sets no key", i + 1));
        }
        for set in linked.keys() {
            if is_linked_sweep_key(set) || key_parts(set).is_ok_and(|parts| parts[0] == "sweep") {
                return Err(format!("value {}: `{set}` is not a scene key", i + 1));
            }
        }
        if !linked.keys().eq(keys.iter()) {
            return Err(format!(
                "value {} sets {}, value 1 sets {}: every value of a linked entry sets the same keys in the same order \
                 (they are the columns of results.csv)",
                i + 1,
                linked.keys().map(String::as_str).collect::<Vec<_>>().join(", "),
                keys.join(", ")
            ));
        }
    }
    Ok(())
}
