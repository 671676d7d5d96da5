//! Every key a scene file may set, with the kinds it belongs to and its default:
//! the list `docs/scene-format.md` documents, and what an unknown key is told.

use super::{TAGGINGS, values};
use crate::defaults::*;
use mechlab_input::names::edit_distance;

/// The default of a key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KeyDefault {
    /// The key must be given (where it applies).
    Required,
    Number(f64),
    Vector([f64; 3]),
    /// A word, as the file writes it.
    Word(&'static str),
    /// Absent, or derived from other keys: the documentation says how.
    Described,
}

/// One key of a scene file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KeyDoc {
    /// The dotted key.
    pub key: &'static str,
    /// The kinds of its table it applies to (`kind`, or `object` for a mechanism from
    /// URDF); empty: every kind.
    pub kinds: &'static [&'static str],
    pub default: KeyDefault,
}

const fn key(key: &'static str, default: KeyDefault) -> KeyDoc {
    KeyDoc {
        key,
        kinds: &[],
        default,
    }
}

const fn kinded(key: &'static str, kinds: &'static [&'static str], default: KeyDefault) -> KeyDoc {
    KeyDoc { key, kinds, default }
}

use KeyDefault::{Described, Number, Required, Vector, Word};

const GIVEN: &[&str] = &["prismatic", "revolute"];
const OBJECT: &[&str] = &["object"];
const SLIDING: &[&str] = &["prismatic", "object"];
const REVOLUTE: &[&str] = &["revolute"];
const TURNING: &[&str] = &["revolute", "object"];
const COMPLIANT: &[&str] = &["compliant"];
const FILTER: &[&str] = &[values::VELOCITY_FILTER_ESTIMATOR];

/// The keys of a scene file, in the order of the documentation.
pub const KEYS: &[KeyDoc] = &[
    key("name", Required),
    key("class", Described),
    key("description", Described),
    key("sweep", Described),
    key("sim.dt", Number(DEFAULT_DT)),
    key("sim.duration", Required),
    key("sim.gravity", Vector(DEFAULT_GRAVITY)),
    key("sim.solver_iterations", Number(DEFAULT_SOLVER_ITERATIONS as f64)),
    key("robot.urdf", Described),
    key("robot.package_path", Described),
    key("robot.base_position", Vector(DEFAULT_BASE_POSITION)),
    key("robot.base_rpy", Vector(DEFAULT_BASE_RPY)),
    key("robot.initial_q", Described),
    key("robot.stiffness", Required),
    key("robot.damping_ratio", Number(DEFAULT_DAMPING_RATIO)),
    key("robot.tcp_link", Word(DEFAULT_TCP_LINK)),
    key("robot.base_link", Described),
    key("robot.locked_joints", Described),
    key("robot.tcp_offset", Vector(DEFAULT_TCP_OFFSET)),
    key("robot.tcp_rpy", Vector(DEFAULT_TCP_RPY)),
    key("robot.armature", Number(DEFAULT_ARMATURE)),
    key("robot.joint_friction", Number(DEFAULT_JOINT_FRICTION)),
    key("robot.self_collision", Word("true")),
    kinded("mechanism.kind", GIVEN, Required),
    kinded("mechanism.axis", GIVEN, Required),
    kinded("mechanism.hinge", REVOLUTE, Required),
    kinded("mechanism.hinge_side", REVOLUTE, Described),
    kinded("mechanism.hinge_distance", REVOLUTE, Required),
    key("mechanism.handle", Required),
    kinded("mechanism.mass", GIVEN, Required),
    kinded("mechanism.inertia", REVOLUTE, Described),
    key("mechanism.range", Required),
    kinded("mechanism.range_deg", TURNING, Described),
    key("mechanism.friction", Number(DEFAULT_FRICTION)),
    key("mechanism.damping", Number(DEFAULT_DAMPING)),
    key("mechanism.spring", Number(DEFAULT_SPRING)),
    kinded("mechanism.urdf", OBJECT, Described),
    kinded("mechanism.joint", OBJECT, Required),
    kinded("mechanism.base_position", OBJECT, Vector(DEFAULT_OBJECT_POSITION)),
    kinded("mechanism.base_rpy", OBJECT, Vector(DEFAULT_OBJECT_RPY)),
    kinded("mechanism.handle_link", OBJECT, Described),
    key("mechanism.latch", Described),
    key("mechanism.latch.release", Required),
    key("mechanism.latch.engage", Required),
    kinded("mechanism.play", SLIDING, Number(DEFAULT_PLAY)),
    kinded("mechanism.frame", GIVEN, Word("true")),
    kinded("mechanism.front_size", GIVEN, Described),
    kinded("mechanism.frame_depth", GIVEN, Described),
    key("grasp.kind", Word("rigid")),
    key("grasp.approach", Described),
    kinded("grasp.linear_stiffness", COMPLIANT, Required),
    kinded("grasp.angular_stiffness", COMPLIANT, Required),
    kinded("grasp.linear_damping", COMPLIANT, Number(DEFAULT_GRASP_DAMPING_TIME)),
    kinded("grasp.angular_damping", COMPLIANT, Number(DEFAULT_GRASP_DAMPING_TIME)),
    key("grasp.misalignment", Number(0.0)),
    key("grasp.misalignment_axis", Vector(DEFAULT_MISALIGNMENT_AXIS)),
    key("grasp.slip", Described),
    key("grasp.slip.normal_force", Number(DEFAULT_NORMAL_FORCE)),
    key("grasp.slip.friction", Number(DEFAULT_SLIP_FRICTION)),
    key("grasp.slip.axis", Described),
    key("controller.strategy", Word(values::STRATEGIES[0].0)),
    key("controller.kappa", Number(DEFAULT_KAPPA)),
    key("controller.orientation", Word("comply")),
    key("controller.orientation_gain", Number(DEFAULT_ORIENTATION_GAIN)),
    key("controller.nullspace", Word("joint_centering")),
    key("controller.nullspace_gain", Number(DEFAULT_NULLSPACE_GAIN)),
    key("controller.joint_limit_margin", Number(DEFAULT_JOINT_LIMIT_MARGIN)),
    key("controller.blocked_travel", Number(DEFAULT_BLOCKED_TRAVEL)),
    key("controller.blocked_pull", Number(DEFAULT_BLOCKED_PULL)),
    key("controller.blocked_lift_mass", Number(DEFAULT_BLOCKED_LIFT_MASS)),
    key("controller.min_speed", Number(DEFAULT_EXPLORATION_SPEED)),
    key("controller.collision_avoidance", Word("true")),
    key("controller.safety_distance", Number(DEFAULT_SAFETY_DISTANCE)),
    key("controller.estimator", Described),
    key("controller.estimator.kind", Word(values::VELOCITY_FILTER_ESTIMATOR)),
    key("controller.estimator.direction", Described),
    kinded(
        "controller.estimator.time_constant",
        FILTER,
        Number(DEFAULT_TIME_CONSTANT),
    ),
    kinded("controller.estimator.min_speed", FILTER, Number(DEFAULT_MIN_SPEED)),
    key("stop.opening", Described),
    key("stop.opening_deg", Described),
    key("stop.max_force", Number(DEFAULT_MAX_FORCE)),
    key("stop.max_contact_force", Number(DEFAULT_MAX_CONTACT_FORCE)),
    key("sensing.encoder_noise", Number(DEFAULT_ENCODER_NOISE)),
    key("sensing.encoder_resolution", Number(DEFAULT_ENCODER_RESOLUTION)),
    key("sensing.delay", Number(DEFAULT_SENSING_DELAY as f64)),
    key("sensing.seed", Number(DEFAULT_SEED as f64)),
    key("environment", Described),
    key("environment.name", Required),
    key("environment.shape", Required),
    key("environment.size", Described),
    key("environment.radius", Described),
    key("environment.length", Described),
    key("environment.path", Described),
    key("environment.scale", Vector([1.0; 3])),
    key("environment.position", Vector([0.0; 3])),
    key("environment.rpy", Vector([0.0; 3])),
    key("environment.friction", Number(DEFAULT_ENVIRONMENT_FRICTION)),
];

/// What a key of another kind is told, by the table and the kind it belongs to.
const SCOPES: [(&str, &str, &str); 5] = [
    ("mechanism", "revolute", "applies to revolute mechanisms only"),
    ("mechanism", "prismatic", "applies to prismatic mechanisms only"),
    (
        "mechanism",
        "object",
        "applies only to a mechanism from URDF (mechanism.urdf)",
    ),
    ("grasp", "compliant", "applies to compliant grasps only"),
    (
        "controller.estimator",
        "velocity_filter",
        "applies to the velocity_filter estimator only",
    ),
];

/// What a mechanism from URDF says to a key of the other kinds.
const FROM_URDF: &str = "comes from the URDF when mechanism.urdf is given; remove it";

/// What a key of the kind `kind` of the table `section` is told on another kind.
pub fn scope(section: &str, kind: &str) -> &'static str {
    SCOPES
        .iter()
        .find(|(s, k, _)| *s == section && *k == kind)
        .map(|(_, _, reason)| *reason)
        .expect("every kind with keys of its own has a scope")
}

/// The keys directly in the table `section`.
pub fn children(section: &str) -> impl Iterator<Item = &'static str> + '_ {
    KEYS.iter().filter_map(move |doc| {
        let rest = match section {
            "" => Some(doc.key),
            _ => doc.key.strip_prefix(section).and_then(|r| r.strip_prefix('.')),
        };
        rest.filter(|r| !r.contains('.'))
    })
}

/// Why `key` is refused in the table `section` (of the kind `kind`, for a kinded
/// table) whose type has the keys `expected`: a key of another kind, or unknown.
pub fn refusal(section: &str, kind: Option<&str>, key: &str, expected: &[&str]) -> String {
    let full = if section.is_empty() {
        key.to_string()
    } else {
        format!("{section}.{key}")
    };
    if let (Some(doc), Some(kind)) = (KEYS.iter().find(|d| d.key == full), kind) {
        if section == "mechanism" && kind == "object" {
            return FROM_URDF.to_string();
        }
        if let Some(other) = doc.kinds.iter().find(|k| **k != kind) {
            return scope(section, other).to_string();
        }
    }
    let kinded = TAGGINGS.iter().any(|t| t.section == section);
    let allowed: Vec<&str> = if kinded {
        children(section).collect()
    } else {
        expected.to_vec()
    };
    let hint = allowed
        .iter()
        .map(|k| (edit_distance(key, k), k))
        .filter(|(d, _)| *d <= 2)
        .min()
        .map(|(_, k)| format!(" (did you mean `{k}`?)"))
        .unwrap_or_default();
    format!("unknown key{hint}; allowed here: {}", allowed.join(", "))
}

#[cfg(test)]
mod tests {
    use serde::de::{self, Deserialize, Visitor};
    use serde::forward_to_deserialize_any;

    use super::super::*;
    use super::*;
    use crate::schema::values::Named;

    /// The field or variant names serde's derive gives a type.
    #[derive(Debug)]
    struct Names(&'static [&'static str]);

    impl std::fmt::Display for Names {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            write!(f, "{:?}", self.0)
        }
    }

    impl std::error::Error for Names {}

    impl de::Error for Names {
        fn custom<T: std::fmt::Display>(_: T) -> Self {
            Names(&[])
        }
    }

    /// A deserializer that only asks a type for its names.
    struct Introspect;

    impl<'de> de::Deserializer<'de> for Introspect {
        type Error = Names;

        fn deserialize_any<V: Visitor<'de>>(self, _: V) -> Result<V::Value, Names> {
            Err(Names(&[]))
        }

        fn deserialize_struct<V: Visitor<'de>>(
            self,
            _: &'static str,
            fields: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Names> {
            Err(Names(fields))
        }

        fn deserialize_enum<V: Visitor<'de>>(
            self,
            _: &'static str,
            variants: &'static [&'static str],
            _: V,
        ) -> Result<V::Value, Names> {
            Err(Names(variants))
        }

        forward_to_deserialize_any! {
            bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string bytes byte_buf option
            unit unit_struct newtype_struct seq tuple tuple_struct map identifier ignored_any
        }
    }

    fn names<T: for<'de> Deserialize<'de>>() -> Vec<&'static str> {
        match T::deserialize(Introspect) {
            Err(Names(names)) => names.to_vec(),
            Ok(_) => unreachable!("introspection never deserializes"),
        }
    }

    /// The keys KEYS lists directly in `section` for the kind `kind`, the tag aside.
    fn listed(section: &str, kind: Option<&str>) -> Vec<&'static str> {
        let prefix = if section.is_empty() {
            String::new()
        } else {
            format!("{section}.")
        };
        KEYS.iter()
            .filter(|d| kind.is_none_or(|k| d.kinds.is_empty() || d.kinds.contains(&k)))
            .filter_map(|d| d.key.strip_prefix(prefix.as_str()))
            .filter(|k| !k.contains('.'))
            .filter(|k| kind.is_none() || *k != "kind")
            .collect()
    }

    #[test]
    fn the_key_table_lists_exactly_the_keys_of_the_schema_types() {
        let tables: [(&str, Option<&str>, Vec<&str>); 16] = [
            ("", None, names::<SceneFile>()),
            ("sim", None, names::<SimFile>()),
            ("robot", None, names::<RobotFile>()),
            ("mechanism", Some("prismatic"), names::<PrismaticFile>()),
            ("mechanism", Some("revolute"), names::<RevoluteFile>()),
            ("mechanism", Some("object"), names::<ObjectFile>()),
            ("mechanism.latch", None, names::<LatchFile>()),
            ("grasp", Some("rigid"), names::<RigidGrasp>()),
            ("grasp", Some("compliant"), names::<CompliantGrasp>()),
            ("grasp.slip", None, names::<SlipFile>()),
            ("controller", None, names::<ControllerFile>()),
            ("controller.estimator", Some("fixed"), names::<FixedEstimator>()),
            (
                "controller.estimator",
                Some("velocity_filter"),
                names::<VelocityFilterEstimator>(),
            ),
            ("stop", None, names::<StopFile>()),
            ("sensing", None, names::<SensingFile>()),
            ("environment", None, names::<EnvironmentFile>()),
        ];
        assert!(
            SECTIONS.iter().all(|t| tables[0].2.contains(t)),
            "a section the scene type lacks"
        );
        let mut schema: Vec<String> = TAGGINGS.iter().map(|t| format!("{}.kind", t.section)).collect();
        for (section, kind, fields) in &tables {
            let mut fields: Vec<&str> = fields.iter().copied().filter(|f| !SECTIONS.contains(f)).collect();
            let mut keys = listed(section, *kind);
            fields.sort_unstable();
            keys.sort_unstable();
            assert_eq!(fields, keys, "[{section}] {kind:?}");
            schema.extend(fields.iter().map(|f| {
                if section.is_empty() {
                    f.to_string()
                } else {
                    format!("{section}.{f}")
                }
            }));
        }
        schema.sort_unstable();
        schema.dedup();
        let mut listed: Vec<&str> = KEYS.iter().map(|d| d.key).collect();
        listed.sort_unstable();
        assert_eq!(schema, listed, "KEYS and the schema types");
    }

    #[test]
    fn the_kinded_enums_have_the_variants_their_tagging_names() {
        let enums = [names::<MechanismFile>(), names::<GraspFile>(), names::<EstimatorFile>()];
        for (t, variants) in TAGGINGS.iter().zip(enums) {
            let mut named: Vec<&str> = t.kinds.to_vec();
            named.extend(t.chosen_by.map(|(_, v)| v));
            assert_eq!(variants, named, "{}", t.name);
            assert!(t.default.is_none_or(|d| t.kinds.contains(&d)));
            if let Some(default) = t.default {
                let doc = KEYS.iter().find(|d| d.key == format!("{}.kind", t.section)).unwrap();
                assert_eq!(doc.default, KeyDefault::Word(default));
            }
        }
    }

    #[test]
    fn word_defaults_name_the_default_constants() {
        let word = |key: &str| match KEYS.iter().find(|d| d.key == key).unwrap().default {
            KeyDefault::Word(w) => w,
            other => panic!("{key}: {other:?}"),
        };
        assert_eq!(word("controller.strategy"), StrategyKind::name(DEFAULT_STRATEGY));
        assert_eq!(
            word("controller.orientation"),
            OrientationMode::name(DEFAULT_ORIENTATION)
        );
        assert_eq!(word("controller.nullspace"), NullspaceMode::name(DEFAULT_NULLSPACE));
        assert_eq!(word("robot.tcp_link"), DEFAULT_TCP_LINK);
    }

    /// The rows `| `key` | type | default | meaning |` of docs/scene-format.md: (key, default).
    fn documented() -> Vec<(String, String)> {
        include_str!("../../../../docs/scene-format.md")
            .lines()
            .filter(|l| l.starts_with("| `"))
            .map(|l| {
                let cells: Vec<&str> = l.split('|').map(str::trim).collect();
                (cells[1].trim_matches('`').to_string(), cells[3].to_string())
            })
            .collect()
    }

    fn number(text: &str) -> f64 {
        text.trim_matches(|c: char| c == ',' || c == ';')
            .parse()
            .unwrap_or_else(|_| panic!("`{text}` is not a number"))
    }

    #[test]
    fn the_scene_format_documents_every_key_with_its_default() {
        let rows = documented();
        let keys: Vec<&str> = rows.iter().map(|(k, _)| k.as_str()).collect();
        let schema: Vec<&str> = KEYS.iter().map(|d| d.key).collect();
        assert_eq!(keys, schema, "docs/scene-format.md and KEYS list different keys");
        for (doc, (key, default)) in KEYS.iter().zip(&rows) {
            match doc.default {
                KeyDefault::Required => assert!(default.starts_with("required"), "{key}: {default}"),
                KeyDefault::Number(x) => {
                    let first = default.split_whitespace().next().unwrap_or_default();
                    assert_eq!(number(first), x, "{key}: {default}");
                }
                KeyDefault::Vector(v) => {
                    let documented: Vec<f64> = match default.strip_prefix('[') {
                        Some(list) => list
                            .split(']')
                            .next()
                            .unwrap()
                            .split(',')
                            .map(|x| number(x.trim()))
                            .collect(),
                        None => vec![number(default); 3],
                    };
                    assert_eq!(documented, v, "{key}: {default}");
                }
                KeyDefault::Word(w) => assert!(default.starts_with(&format!("`{w}`")), "{key}: {default}"),
                KeyDefault::Described => assert!(!default.starts_with("required"), "{key}: {default}"),
            }
        }
    }
}
