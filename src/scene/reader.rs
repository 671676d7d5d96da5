//! Typed, key-aware reading of a TOML table: every error names the dotted key.

use std::path::Path;

use nalgebra::Vector3;
use toml::{Table, Value};

use crate::error::InputError;
pub use crate::error::shown;

/// One table of a scene file, read key by key.
pub(super) struct Section<'a> {
    file: &'a Path,
    prefix: String,
    table: &'a Table,
}

fn type_name(value: &Value) -> &'static str {
    match value {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// Levenshtein distance, for "did you mean" hints.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let substitution = diagonal + usize::from(ca != *cb);
            diagonal = row[j + 1];
            row[j + 1] = substitution.min(row[j] + 1).min(row[j + 1] + 1);
        }
    }
    row[b.len()]
}

/// Joins a table prefix and a key into a dotted key.
pub(super) fn dotted(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

impl<'a> Section<'a> {
    /// A section that accepts exactly the keys in `allowed`; any other key is an error.
    pub fn new(file: &'a Path, prefix: &str, table: &'a Table, allowed: &[&str]) -> Result<Self, InputError> {
        for key in table.keys() {
            if !allowed.contains(&key.as_str()) {
                let hint = allowed
                    .iter()
                    .map(|k| (edit_distance(key, k), k))
                    .filter(|(d, _)| *d <= 2)
                    .min()
                    .map(|(_, k)| format!(" (did you mean `{k}`?)"))
                    .unwrap_or_default();
                return Err(InputError::new(
                    file,
                    dotted(prefix, key),
                    format!("unknown key{hint}; allowed here: {}", allowed.join(", ")),
                ));
            }
        }
        Ok(Section {
            file,
            prefix: prefix.to_string(),
            table,
        })
    }

    pub fn error(&self, key: &str, reason: impl Into<String>) -> InputError {
        InputError::new(self.file, dotted(&self.prefix, key), reason)
    }

    /// A required value: `Ok(v)` or "missing required key".
    pub fn required<T>(&self, key: &str, value: Option<T>) -> Result<T, InputError> {
        value.ok_or_else(|| self.error(key, "missing required key"))
    }

    /// A sub-table, if present.
    pub fn section(&self, key: &str, allowed: &[&str]) -> Result<Option<Section<'a>>, InputError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Section::new(self.file, &dotted(&self.prefix, key), t, allowed).map(Some),
            Some(other) => Err(self.error(key, format!("expected a table, found {}", type_name(other)))),
        }
    }

    fn as_number(&self, key: &str, value: &Value) -> Result<f64, InputError> {
        let x = match value {
            Value::Float(x) => *x,
            Value::Integer(i) => *i as f64,
            other => return Err(self.error(key, format!("expected a number, found {}", type_name(other)))),
        };
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.error(key, format!("must be a finite number, not {}", shown(x))))
        }
    }

    /// A finite number (integers are accepted).
    pub fn number(&self, key: &str) -> Result<Option<f64>, InputError> {
        self.table.get(key).map(|v| self.as_number(key, v)).transpose()
    }

    /// A number > 0.
    pub fn positive(&self, key: &str) -> Result<Option<f64>, InputError> {
        match self.number(key)? {
            Some(x) if x <= 0.0 => Err(self.error(key, format!("must be positive, not {}", shown(x)))),
            other => Ok(other),
        }
    }

    /// A number >= 0.
    pub fn non_negative(&self, key: &str) -> Result<Option<f64>, InputError> {
        match self.number(key)? {
            Some(x) if x < 0.0 => Err(self.error(key, format!("must not be negative, not {}", shown(x)))),
            other => Ok(other),
        }
    }

    /// A number from `lower` to `upper` (`unit` for the message).
    pub fn within(&self, key: &str, lower: f64, upper: f64, unit: &str) -> Result<Option<f64>, InputError> {
        match self.number(key)? {
            Some(x) if !(lower..=upper).contains(&x) => Err(self.out_of_range(key, x, lower, upper, unit)),
            other => Ok(other),
        }
    }

    /// "`x` is outside [lower, upper] unit".
    pub fn out_of_range(&self, key: &str, x: f64, lower: f64, upper: f64, unit: &str) -> InputError {
        self.error(
            key,
            format!("{} is outside [{}, {}]{unit}", shown(x), shown(lower), shown(upper)),
        )
    }

    /// A 3-vector whose elements lie within `limit` of zero (positions in the world).
    pub fn bounded_vector3(&self, key: &str, limit: f64, unit: &str) -> Result<Option<Vector3<f64>>, InputError> {
        let v = self.vector3(key)?;
        if let Some(x) = v.iter().flat_map(|v| v.iter()).find(|x| x.abs() > limit) {
            return Err(self.out_of_range(key, *x, -limit, limit, unit));
        }
        Ok(v)
    }

    /// Refuses the `keys` present when they do not apply (`applies` false): a key
    /// for one kind of mechanism, grasp or estimator is an error on another, never ignored.
    pub fn only_where(&self, applies: bool, keys: &[&str], scope: &str) -> Result<(), InputError> {
        match keys.iter().find(|k| !applies && self.table.contains_key(**k)) {
            Some(key) => Err(self.error(key, format!("applies to {scope} only"))),
            None => Ok(()),
        }
    }

    /// An array of finite numbers.
    pub fn numbers(&self, key: &str) -> Result<Option<Vec<f64>>, InputError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    self.as_number(key, v)
                        .map_err(|e| self.error(key, format!("element {i}: {}", e.reason)))
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(other) => Err(self.error(key, format!("expected an array of numbers, found {}", type_name(other)))),
        }
    }

    /// One number or an array of numbers (a value for every joint, or one per joint).
    pub fn one_or_many(&self, key: &str) -> Result<Option<Vec<f64>>, InputError> {
        match self.table.get(key) {
            Some(Value::Array(_)) => self.numbers(key),
            _ => Ok(self.number(key)?.map(|x| vec![x])),
        }
    }

    /// A whole number from 0 to `upper`: an integer, read exactly, or a number without
    /// a fraction.
    pub fn whole(&self, key: &str, upper: u64) -> Result<Option<u64>, InputError> {
        let refused = |x: String| self.error(key, format!("must be a whole number from 0 to {upper}, not {x}"));
        match self.table.get(key) {
            Some(Value::Integer(i)) => match u64::try_from(*i) {
                Ok(n) if n <= upper => Ok(Some(n)),
                _ => Err(refused(i.to_string())),
            },
            _ => match self.number(key)? {
                Some(x) if x.fract() != 0.0 || !(0.0..=upper as f64).contains(&x) => Err(refused(shown(x))),
                other => Ok(other.map(|x| x as u64)),
            },
        }
    }

    /// An array of exactly `n` finite numbers.
    pub fn fixed_numbers(&self, key: &str, n: usize) -> Result<Option<Vec<f64>>, InputError> {
        match self.numbers(key)? {
            Some(v) if v.len() != n => Err(self.error(key, format!("expected {n} numbers, found {}", v.len()))),
            other => Ok(other),
        }
    }

    /// A 3-vector.
    pub fn vector3(&self, key: &str) -> Result<Option<Vector3<f64>>, InputError> {
        Ok(self.fixed_numbers(key, 3)?.map(|v| Vector3::new(v[0], v[1], v[2])))
    }

    /// A non-zero 3-vector, normalised. It is scaled by its largest element first,
    /// so that neither huge nor tiny elements overflow or vanish in the norm.
    pub fn direction(&self, key: &str) -> Result<Option<nalgebra::Unit<Vector3<f64>>>, InputError> {
        match self.vector3(key)? {
            None => Ok(None),
            Some(v) if v.amax() == 0.0 => Err(self.error(key, "must be a non-zero direction")),
            Some(v) => Ok(Some(nalgebra::Unit::new_normalize(v / v.amax()))),
        }
    }

    pub fn string(&self, key: &str) -> Result<Option<String>, InputError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(other) => Err(self.error(key, format!("expected a string, found {}", type_name(other)))),
        }
    }

    /// An array of non-empty strings.
    pub fn strings(&self, key: &str) -> Result<Option<Vec<String>>, InputError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::String(s) if !s.trim().is_empty() => Ok(s.clone()),
                    Value::String(_) => Err(self.error(key, format!("element {i}: must not be empty"))),
                    other => Err(self.error(
                        key,
                        format!("element {i}: expected a string, found {}", type_name(other)),
                    )),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(other) => Err(self.error(key, format!("expected an array of strings, found {}", type_name(other)))),
        }
    }

    /// One of a fixed set of words.
    pub fn choice<T: Copy>(&self, key: &str, options: &[(&str, T)]) -> Result<Option<T>, InputError> {
        let Some(word) = self.string(key)? else {
            return Ok(None);
        };
        options
            .iter()
            .find(|(name, _)| *name == word)
            .map(|(_, value)| Some(*value))
            .ok_or_else(|| {
                let names: Vec<String> = options.iter().map(|(n, _)| format!("\"{n}\"")).collect();
                self.error(key, format!("\"{word}\" is not one of {}", names.join(", ")))
            })
    }

    /// The raw table, for keys whose values are free-form (the `[sweep]` table).
    pub fn table(&self) -> &'a Table {
        self.table
    }
}
