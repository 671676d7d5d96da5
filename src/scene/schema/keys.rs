//! Every key a scene file may set, with the kinds it belongs to and its default:
//! the list `docs/scene-format.md` documents, and what an unknown key is told.

use super::{TAGGINGS, values};
use crate::scene::defaults::*;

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
    key("robot.armature", Number(DEFAULT_ARMATURE)),
    key("robot.joint_friction", Number(DEFAULT_JOINT_FRICTION)),
    kinded("mechanism.kind", GIVEN, Required),
    kinded("mechanism.axis", GIVEN, Required),
    kinded("mechanism.hinge", REVOLUTE, Required),
    key("mechanism.handle", Required),
    kinded("mechanism.mass", GIVEN, Required),
    kinded("mechanism.inertia", REVOLUTE, Described),
    key("mechanism.range", Required),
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
    key("grasp.kind", Word("rigid")),
    key("grasp.approach", Described),
    kinded("grasp.linear_stiffness", COMPLIANT, Required),
    kinded("grasp.angular_stiffness", COMPLIANT, Required),
    kinded("grasp.linear_damping", COMPLIANT, Number(DEFAULT_GRASP_DAMPING_TIME)),
    kinded("grasp.angular_damping", COMPLIANT, Number(DEFAULT_GRASP_DAMPING_TIME)),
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
    key("controller.estimator", Described),
    key("controller.estimator.kind", Word(values::FIXED_ESTIMATOR)),
    key("controller.estimator.direction", Described),
    kinded(
        "controller.estimator.time_constant",
        FILTER,
        Number(DEFAULT_TIME_CONSTANT),
    ),
    kinded("controller.estimator.min_speed", FILTER, Number(DEFAULT_MIN_SPEED)),
    key("stop.opening", Described),
    key("stop.max_force", Number(DEFAULT_MAX_FORCE)),
    key("sensing.encoder_noise", Number(DEFAULT_ENCODER_NOISE)),
    key("sensing.encoder_resolution", Number(DEFAULT_ENCODER_RESOLUTION)),
    key("sensing.delay", Number(DEFAULT_SENSING_DELAY as f64)),
    key("sensing.seed", Number(DEFAULT_SEED as f64)),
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
