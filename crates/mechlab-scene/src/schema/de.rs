//! A serde deserializer over a parsed scene table. Its errors say what is wrong in
//! a structured way (an unknown key, a missing one, a reason), `serde_path_to_error`
//! carries the dotted key, and [`from_table`] words them as `file: key: reason`.
//!
//! A kinded table is presented to its enum with `kind` as the variant and the other
//! keys as the variant's table. Serde's own internally tagged enums buffer the table
//! first, which loses the path of every key below the tag.

use std::fmt;
use std::path::Path;

use serde::de::value::{MapDeserializer, SeqDeserializer, StrDeserializer};
use serde::de::{self, DeserializeOwned, DeserializeSeed, IntoDeserializer, Visitor};
use serde::forward_to_deserialize_any;
use serde_path_to_error::Segment;
use toml::{Table, Value};
use toml_datetime::de::DatetimeDeserializer;

use super::values::{not_one_of, type_name};
use super::{TAGGINGS, keys};
use mechlab_input::InputError;

/// What is wrong at a key.
#[derive(Debug)]
enum Problem {
    Reason(String),
    /// A key the table's type does not have; `expected` are the ones it has.
    Unknown {
        key: String,
        expected: &'static [&'static str],
    },
    /// A required key the table lacks.
    Missing(&'static str),
}

/// An error at the key the path names, or at `below` under it.
#[derive(Debug)]
pub struct SchemaError {
    below: Option<&'static str>,
    problem: Problem,
}

impl SchemaError {
    fn at(below: &'static str, reason: String) -> Self {
        SchemaError {
            below: Some(below),
            problem: Problem::Reason(reason),
        }
    }
}

impl fmt::Display for SchemaError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.problem)
    }
}

impl std::error::Error for SchemaError {}

impl de::Error for SchemaError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        SchemaError {
            below: None,
            problem: Problem::Reason(msg.to_string()),
        }
    }

    fn unknown_field(field: &str, expected: &'static [&'static str]) -> Self {
        SchemaError {
            below: None,
            problem: Problem::Unknown {
                key: field.to_string(),
                expected,
            },
        }
    }

    fn missing_field(field: &'static str) -> Self {
        SchemaError {
            below: None,
            problem: Problem::Missing(field),
        }
    }

    fn unknown_variant(variant: &str, expected: &'static [&'static str]) -> Self {
        Self::custom(not_one_of(variant, expected))
    }
}

/// Deserializes a scene table into `T`.
pub fn from_table<T: DeserializeOwned>(path: &Path, table: Table) -> Result<T, InputError> {
    serde_path_to_error::deserialize(Node(Value::Table(table))).map_err(|e| {
        let mut parts: Vec<String> = Vec::new();
        let mut variant = None;
        for segment in e.path() {
            match segment {
                Segment::Map { key } => parts.push(key.clone()),
                Segment::Enum { variant: v } => variant = Some((parts.len(), v.clone())),
                Segment::Seq { index } => {
                    if let Some(last) = parts.last_mut() {
                        last.push_str(&format!("[{index}]"));
                    }
                }
                Segment::Unknown => {}
            }
        }
        let error = e.into_inner();
        let key = parts.join(".");
        let (key, reason) = match error.problem {
            Problem::Reason(reason) => (joined(key, error.below), reason),
            Problem::Missing(field) => (joined(key, Some(field)), "missing required key".into()),
            Problem::Unknown { key: field, expected } => {
                // An entry of an array of tables is looked up as its array.
                let section = parts[..parts.len().saturating_sub(1)].join(".");
                let section = section.split('[').next().unwrap_or_default().to_string();
                // The variant of the table the key is in, if it is kinded.
                let kind = variant.filter(|(at, _)| *at + 1 == parts.len()).map(|(_, v)| v);
                (key, keys::refusal(&section, kind.as_deref(), &field, expected))
            }
        };
        InputError::new(path, key, reason)
    })
}

fn joined(key: String, below: Option<&str>) -> String {
    match below {
        Some(below) if key.is_empty() => below.to_string(),
        Some(below) => format!("{key}.{below}"),
        None => key,
    }
}

/// One value of the table, as a deserializer.
struct Node(Value);

impl<'de> IntoDeserializer<'de, SchemaError> for Node {
    type Deserializer = Node;

    fn into_deserializer(self) -> Node {
        self
    }
}

fn expected_table(value: &Value) -> SchemaError {
    de::Error::custom(format!("expected a table, found {}", type_name(value)))
}

impl<'de> de::Deserializer<'de> for Node {
    type Error = SchemaError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        match self.0 {
            Value::Table(t) => visitor.visit_map(MapDeserializer::new(t.into_iter().map(|(k, v)| (k, Node(v))))),
            Value::Array(a) => visitor.visit_seq(SeqDeserializer::new(a.into_iter().map(Node))),
            Value::Datetime(d) => visitor.visit_map(DatetimeDeserializer::new(d)),
            leaf => leaf
                .deserialize_any(visitor)
                .map_err(|e| de::Error::custom(e.message())),
        }
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, SchemaError> {
        visitor.visit_some(self)
    }

    fn deserialize_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        match self.0 {
            Value::Table(_) => self.deserialize_any(visitor),
            other => Err(expected_table(&other)),
        }
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        let Value::Table(mut table) = self.0 else {
            return Err(expected_table(&self.0));
        };
        let variant = variant_of(name, &mut table)?;
        visitor.visit_enum(Tagged { variant, rest: table })
    }

    forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct newtype_struct seq tuple tuple_struct map identifier ignored_any
    }
}

/// The variant a kinded table takes (see [`super::Tagging`]); `kind`, when it names
/// it, is taken out of the table.
fn variant_of(name: &str, table: &mut Table) -> Result<&'static str, SchemaError> {
    let tagging = TAGGINGS
        .iter()
        .find(|t| t.name == name)
        .expect("every enum of the schema is tagged");
    if let Some((key, variant)) = tagging.chosen_by
        && table.contains_key(key)
    {
        return Ok(variant);
    }
    match table.remove("kind") {
        None => tagging
            .default
            .ok_or_else(|| SchemaError::at("kind", "missing required key".into())),
        Some(Value::String(word)) => tagging
            .kinds
            .iter()
            .find(|k| **k == word)
            .copied()
            .ok_or_else(|| SchemaError::at("kind", not_one_of(&word, tagging.kinds))),
        Some(other) => Err(SchemaError::at(
            "kind",
            format!("expected a string, found {}", type_name(&other)),
        )),
    }
}

/// A kinded table: its variant and the rest of its keys.
struct Tagged {
    variant: &'static str,
    rest: Table,
}

impl<'de> de::EnumAccess<'de> for Tagged {
    type Error = SchemaError;
    type Variant = Node;

    fn variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<(S::Value, Node), SchemaError> {
        let deserializer: StrDeserializer<SchemaError> = self.variant.into_deserializer();
        Ok((seed.deserialize(deserializer)?, Node(Value::Table(self.rest))))
    }
}

impl<'de> de::VariantAccess<'de> for Node {
    type Error = SchemaError;

    fn unit_variant(self) -> Result<(), SchemaError> {
        Err(de::Error::custom("a kind without keys"))
    }

    fn newtype_variant_seed<S: DeserializeSeed<'de>>(self, seed: S) -> Result<S::Value, SchemaError> {
        seed.deserialize(self)
    }

    fn tuple_variant<V: Visitor<'de>>(self, _len: usize, visitor: V) -> Result<V::Value, SchemaError> {
        de::Deserializer::deserialize_any(self, visitor)
    }

    fn struct_variant<V: Visitor<'de>>(
        self,
        fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, SchemaError> {
        de::Deserializer::deserialize_struct(self, "", fields, visitor)
    }
}
