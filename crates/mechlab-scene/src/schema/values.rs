//! The values of scene keys as a file writes them: each type reads one TOML value and
//! says in today's words why another will not do. Ranges are checked later, by
//! [`crate::validate`].

use nalgebra::Vector3;
use serde::de::{Deserialize, Deserializer, Error as _};
use toml::Value;

use mechlab_control::estimator::EstimatorKind;
use mechlab_control::strategy::{NullspaceMode, OrientationMode, StrategyKind};
use mechlab_input::shown;

/// "a string", "an integer", ...: what a value is, for messages.
pub fn type_name(value: &Value) -> &'static str {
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

/// `"word" is not one of "a", "b"`.
pub fn not_one_of(word: &str, names: &[&str]) -> String {
    let names: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    format!("\"{word}\" is not one of {}", names.join(", "))
}

fn number(value: &Value) -> Result<f64, String> {
    let x = match value {
        Value::Float(x) => *x,
        Value::Integer(i) => *i as f64,
        other => return Err(format!("expected a number, found {}", type_name(other))),
    };
    if x.is_finite() {
        Ok(x)
    } else {
        Err(format!("must be a finite number, not {}", shown(x)))
    }
}

fn numbers(value: &Value) -> Result<Vec<f64>, String> {
    let Value::Array(items) = value else {
        return Err(format!("expected an array of numbers, found {}", type_name(value)));
    };
    items
        .iter()
        .enumerate()
        .map(|(i, v)| number(v).map_err(|reason| format!("element {i}: {reason}")))
        .collect()
}

fn exactly<const N: usize>(value: &Value) -> Result<[f64; N], String> {
    let v = numbers(value)?;
    v.as_slice()
        .try_into()
        .map_err(|_| format!("expected {N} numbers, found {}", v.len()))
}

fn text(value: &Value) -> Result<String, String> {
    match value {
        Value::String(s) => Ok(s.clone()),
        other => Err(format!("expected a string, found {}", type_name(other))),
    }
}

/// Implements `Deserialize` for a value type by reading one TOML value with `$read`.
macro_rules! read_with {
    ($($t:ty => $read:expr),* $(,)?) => {$(
        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let value = Value::deserialize(d)?;
                ($read)(&value).map_err(D::Error::custom)
            }
        }
    )*};
}

/// A finite number; integers are accepted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Number(pub f64);

/// An array of finite numbers.
#[derive(Clone, Debug, PartialEq)]
pub struct Numbers(pub Vec<f64>);

/// Exactly 3 finite numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Vec3(pub Vector3<f64>);

/// Exactly 2 finite numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pair(pub [f64; 2]);

/// One number for every joint, or an array of one per joint.
#[derive(Clone, Debug, PartialEq)]
pub struct PerJoint(pub Vec<f64>);

/// A whole number as written: an integer, read exactly, or a number (its range and
/// fraction are checked with the key's bounds).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Whole {
    Integer(i64),
    Number(f64),
}

/// A string.
#[derive(Clone, Debug, PartialEq)]
pub struct Text(pub String);

/// An array of non-empty strings.
#[derive(Clone, Debug, PartialEq)]
pub struct Texts(pub Vec<String>);

/// A table of finite numbers by name (`robot.locked_joints`), in file order.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedNumbers(pub Vec<(String, f64)>);

/// A free-form value (the `[sweep]` table, checked as a whole).
#[derive(Clone, Debug, PartialEq)]
pub struct Raw(pub Value);

/// `true` or `false`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Flag(pub bool);

read_with! {
    Number => |v: &Value| number(v).map(Number),
    Numbers => |v: &Value| numbers(v).map(Numbers),
    Vec3 => |v: &Value| exactly::<3>(v).map(|a| Vec3(Vector3::from(a))),
    Pair => |v: &Value| exactly::<2>(v).map(Pair),
    PerJoint => |v: &Value| match v {
        Value::Array(_) => numbers(v).map(PerJoint),
        _ => number(v).map(|x| PerJoint(vec![x])),
    },
    Whole => |v: &Value| match v {
        Value::Integer(i) => Ok(Whole::Integer(*i)),
        _ => number(v).map(Whole::Number),
    },
    Text => |v: &Value| text(v).map(Text),
    Texts => |v: &Value| match v {
        Value::Array(items) => items
            .iter()
            .enumerate()
            .map(|(i, item)| match item {
                Value::String(s) if !s.trim().is_empty() => Ok(s.clone()),
                Value::String(_) => Err(format!("element {i}: must not be empty")),
                other => Err(format!("element {i}: expected a string, found {}", type_name(other))),
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Texts),
        other => Err(format!("expected an array of strings, found {}", type_name(other))),
    },
    NamedNumbers => |v: &Value| match v {
        Value::Table(table) => table
            .iter()
            .map(|(name, x)| number(x).map(|x| (name.clone(), x)).map_err(|reason| format!("`{name}`: {reason}")))
            .collect::<Result<Vec<_>, _>>()
            .map(NamedNumbers),
        other => Err(format!("expected a table of numbers by name, found {}", type_name(other))),
    },
    Raw => |v: &Value| Ok::<_, String>(Raw(v.clone())),
    Flag => |v: &Value| match v {
        Value::Boolean(b) => Ok(Flag(*b)),
        other => Err(format!("expected true or false, found {}", type_name(other))),
    },
}

/// A key the file must give where its table applies: read as an `Option`, refused
/// as missing by the validation pass.
#[derive(Clone, Debug, PartialEq)]
pub struct Required<T>(pub Option<T>);

impl<'de, T: Deserialize<'de>> Deserialize<'de> for Required<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Option::<T>::deserialize(d).map(Required)
    }
}

/// A type whose values a scene names by word.
pub trait Named: Copy + PartialEq + 'static {
    const NAMES: &'static [(&'static str, Self)];

    /// The word a scene writes for `value`.
    fn name(value: Self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(_, v)| *v == value)
            .map(|(n, _)| *n)
            .expect("every value is named")
    }
}

/// One of the words of `T`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice<T>(pub T);

impl<'de, T: Named> Deserialize<'de> for Choice<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let word = text(&Value::deserialize(d)?).map_err(D::Error::custom)?;
        match T::NAMES.iter().find(|(name, _)| *name == word) {
            Some((_, value)) => Ok(Choice(*value)),
            None => {
                let names: Vec<&str> = T::NAMES.iter().map(|(n, _)| *n).collect();
                Err(D::Error::custom(not_one_of(&word, &names)))
            }
        }
    }
}

/// Names of the strategies, as written in scene files.
pub const STRATEGIES: [(&str, StrategyKind); 4] = [
    ("hierarchical", StrategyKind::Hierarchical),
    ("conflicting", StrategyKind::Conflicting),
    ("hold", StrategyKind::Hold),
    ("external", StrategyKind::External),
];

impl Named for StrategyKind {
    const NAMES: &'static [(&'static str, Self)] = &STRATEGIES;
}

impl Named for OrientationMode {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("align", OrientationMode::Align),
        ("hold", OrientationMode::Hold),
        ("caging", OrientationMode::Caging),
        ("comply", OrientationMode::Comply),
    ];
}

impl Named for NullspaceMode {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("joint_centering", NullspaceMode::JointCentering),
        ("torque_minimization", NullspaceMode::TorqueMinimization),
        ("none", NullspaceMode::None),
    ];
}

/// The edge of a door's panel its hinge runs along, as seen from the robot facing
/// the handle (`mechanism.hinge_side`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HingeSide {
    Left,
    Right,
    Top,
    Bottom,
}

impl Named for HingeSide {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("left", HingeSide::Left),
        ("right", HingeSide::Right),
        ("top", HingeSide::Top),
        ("bottom", HingeSide::Bottom),
    ];
}

/// The shape of an `[[environment]]` entry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EnvironmentShape {
    Box,
    Cylinder,
    Sphere,
    Mesh,
}

impl Named for EnvironmentShape {
    const NAMES: &'static [(&'static str, Self)] = &[
        ("box", EnvironmentShape::Box),
        ("cylinder", EnvironmentShape::Cylinder),
        ("sphere", EnvironmentShape::Sphere),
        ("mesh", EnvironmentShape::Mesh),
    ];
}

/// The scene name of a strategy.
pub fn strategy_name(kind: StrategyKind) -> &'static str {
    StrategyKind::name(kind)
}

/// Names of the tangent estimators, as written in scene files.
pub const FIXED_ESTIMATOR: &str = "fixed";
pub const VELOCITY_FILTER_ESTIMATOR: &str = "velocity_filter";

/// The scene name of an estimator kind.
pub fn estimator_name(kind: &EstimatorKind) -> &'static str {
    match kind {
        EstimatorKind::Fixed => FIXED_ESTIMATOR,
        EstimatorKind::VelocityFilter { .. } => VELOCITY_FILTER_ESTIMATOR,
    }
}
