//! What `generate` draws: the mechanism (once per scene) and its placement
//! (until reachable), and the world geometry they give.

use nalgebra::{Unit, UnitQuaternion, Vector3};

use super::{Class, SHOULDER_HEIGHT};
use crate::random::{Random, SplitMix64};

/// Where a door's hinge line runs, seen from the arm facing the front.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Hinge {
    Left,
    Right,
    /// A lid or flap opening upwards: the hinge line horizontal above the handle.
    Top,
    /// A flap opening downwards (an oven door): the hinge line horizontal below the handle.
    Bottom,
}

impl Hinge {
    pub(super) fn name(self) -> &'static str {
        match self {
            Hinge::Left => "left",
            Hinge::Right => "right",
            Hinge::Top => "top",
            Hinge::Bottom => "bottom",
        }
    }
}

/// What the mechanism is: drawn once per scene, never re-drawn.
#[derive(Clone, Debug)]
pub(super) struct Mechanism {
    pub(super) class: Class,
    pub(super) mass: f64,
    pub(super) friction: f64,
    pub(super) damping: f64,
    pub(super) spring: f64,
    /// `stop.opening` [m or rad].
    pub(super) opening: f64,
    /// Doors: handle distance from the hinge line [m].
    pub(super) radius: f64,
    pub(super) hinge: Hinge,
    /// Sliding doors: slides to the arm's right (else left).
    pub(super) slides_right: bool,
    /// Latched doors: (release [N m], engage [rad]).
    pub(super) latch: Option<(f64, f64)>,
    /// A user-style `robot.initial_q`, in some scenes.
    pub(super) initial_q: Option<[f64; 7]>,
    /// Drawers and side-hinged doors: described by a generated cabinet URDF
    /// (carcass, moving part, handle) instead of the scene's mechanism keys.
    pub(super) cabinet: bool,
}

/// The seed a user copies from the docs' example, which generated seeds scatter about.
const USER_SEED: [f64; 7] = [0.0, 0.6, 0.0, -1.3, 0.0, 0.9, 0.0];
/// A generated seed lies this far from [`USER_SEED`] in each joint, at most [rad].
const USER_SEED_SPREAD: f64 = 0.5;
/// The share of scenes with a seed.
const SEEDED_SHARE: f64 = 0.25;
/// The share of drawers and side-hinged doors described by a generated cabinet URDF.
const CABINET_SHARE: f64 = 0.3;
/// A drawer's weight along its opening direction is at most this [N]: the tilt is
/// drawn within the angle that keeps it so (45 deg at most).
pub(super) const MAX_WEIGHT_ALONG: f64 = 10.0;
/// A drawer tilted up (its weight against the opening) resists with its friction and
/// weight together at most this [N]: through an approach 30 deg off the opening the
/// pull that moves it stays below the default blocked budget (25 N).
pub(super) const MAX_RESISTING: f64 = 20.0;
/// A latch lets go at a pull on the handle of at least this [N] ...
const LATCH_LEAST_PULL: f64 = 4.0;
/// ... and at most this less the hinge's friction at the handle (at least 1 N above
/// the least), within the 25 N the default blocked budget spends without motion.
const LATCH_MOST_PULL: f64 = 20.0;
/// Gravity's magnitude in the generated scenes [m/s^2].
const GRAVITY: f64 = 9.81;

/// Beyond `stop.opening` the range leaves this much room before the end stop [m], [rad].
pub(super) const PRISMATIC_RANGE_ROOM: f64 = 0.05;
pub(super) const REVOLUTE_RANGE_ROOM: f64 = 0.2;

impl Mechanism {
    pub(super) fn draw(class: Class, rng: &mut SplitMix64) -> Mechanism {
        let base = Mechanism {
            class,
            mass: rng.uniform(0.2, if class == Class::Drawer { 10.0 } else { 5.0 }),
            friction: 0.0,
            damping: 0.0,
            spring: 0.0,
            opening: 0.0,
            radius: 0.0,
            hinge: Hinge::Left,
            slides_right: false,
            latch: None,
            initial_q: rng.chance(SEEDED_SHARE).then(|| {
                USER_SEED.map(|q| (10.0 * (q + rng.uniform(-USER_SEED_SPREAD, USER_SEED_SPREAD))).round() / 10.0)
            }),
            cabinet: false,
        };
        let prismatic = |rng: &mut SplitMix64, most_friction: f64| Mechanism {
            friction: rng.uniform(0.0, most_friction),
            damping: rng.uniform(0.0, 5.0),
            opening: rng.uniform(0.15, 0.35),
            ..base.clone()
        };
        let door = |rng: &mut SplitMix64, hinges: &[Hinge]| Mechanism {
            friction: rng.uniform(0.0, 3.0),
            damping: rng.uniform(0.0, 1.0),
            radius: rng.uniform(0.2, 0.6),
            hinge: hinges[rng.index(hinges.len())],
            opening: rng.uniform(50f64.to_radians(), 90f64.to_radians()),
            ..base.clone()
        };
        let drawn = match class {
            Class::Drawer => {
                let drawer = prismatic(rng, 15.0);
                let spring = if rng.chance(1.0 / 3.0) {
                    rng.uniform(5.0, 40.0)
                } else {
                    0.0
                };
                Mechanism { spring, ..drawer }
            }
            Class::SlidingDoor => Mechanism {
                slides_right: rng.chance(0.5),
                ..prismatic(rng, 10.0)
            },
            Class::Door => door(rng, &[Hinge::Left, Hinge::Right, Hinge::Top, Hinge::Bottom]),
            Class::LatchedDoor => {
                let door = door(rng, &[Hinge::Left, Hinge::Right]);
                let most = (LATCH_MOST_PULL - door.friction / door.radius).max(LATCH_LEAST_PULL + 1.0);
                let release = rng.uniform(LATCH_LEAST_PULL, most) * door.radius;
                Mechanism {
                    latch: Some((release, rng.uniform(0.02, 0.05))),
                    ..door
                }
            }
        };
        let may_be_cabinet = match class {
            Class::Drawer => true,
            Class::Door => matches!(drawn.hinge, Hinge::Left | Hinge::Right),
            Class::SlidingDoor | Class::LatchedDoor => false,
        };
        Mechanism {
            cabinet: may_be_cabinet && rng.chance(CABINET_SHARE),
            ..drawn
        }
    }

    pub(super) fn revolute(&self) -> bool {
        self.radius > 0.0
    }
}

/// Where the mechanism stands and how the arm grasps it: re-drawn until reachable.
#[derive(Clone, Debug)]
pub(super) struct Placement {
    /// Handle: azimuth about the base axis [rad], distance from the shoulder [m],
    /// elevation seen from the shoulder [rad].
    pub(super) azimuth: f64,
    pub(super) distance: f64,
    pub(super) elevation: f64,
    /// The front's normal turned this far from facing the base axis, about z [rad].
    pub(super) yaw: f64,
    /// Drawers: the opening direction raised this far above horizontal [rad].
    pub(super) tilt: f64,
    /// The approach this far off minus the handle normal [rad], towards `approach_turn`.
    pub(super) approach_off: f64,
    pub(super) approach_turn: f64,
}

impl Placement {
    pub(super) fn draw(mechanism: &Mechanism, rng: &mut SplitMix64) -> Placement {
        Placement {
            azimuth: rng.uniform(-180f64.to_radians(), 180f64.to_radians()),
            distance: rng.uniform(0.3, 1.0),
            elevation: rng.uniform(-30f64.to_radians(), 45f64.to_radians()),
            yaw: rng.uniform(-60f64.to_radians(), 60f64.to_radians()),
            tilt: if mechanism.class == Class::Drawer {
                let angle = |along: f64| {
                    (along.max(0.0) / (mechanism.mass * GRAVITY))
                        .min(1.0)
                        .asin()
                        .min(45f64.to_radians())
                };
                let up = MAX_WEIGHT_ALONG.min(MAX_RESISTING - mechanism.friction);
                rng.uniform(-angle(MAX_WEIGHT_ALONG), angle(up))
            } else {
                0.0
            },
            approach_off: rng.uniform(0.0, 30f64.to_radians()),
            approach_turn: rng.uniform(0.0, std::f64::consts::TAU),
        }
    }
}

/// The geometry a mechanism and its placement give, in world coordinates.
pub(super) struct Geometry {
    pub(super) handle: Vector3<f64>,
    /// Opening direction (prismatic) or hinge axis (revolute).
    pub(super) axis: Unit<Vector3<f64>>,
    pub(super) hinge: Option<Vector3<f64>>,
    pub(super) approach: Unit<Vector3<f64>>,
    /// The handle normal: out of the front, towards the arm.
    pub(super) normal: Unit<Vector3<f64>>,
}

pub(super) fn geometry(m: &Mechanism, p: &Placement) -> Geometry {
    let z = Vector3::z();
    let horizontal = p.distance * p.elevation.cos();
    let handle = Vector3::new(
        horizontal * p.azimuth.cos(),
        horizontal * p.azimuth.sin(),
        SHOULDER_HEIGHT + p.distance * p.elevation.sin(),
    );
    let facing = Vector3::new(-p.azimuth.cos(), -p.azimuth.sin(), 0.0);
    let front = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), p.yaw) * facing;
    // The arm's right, looking at the front.
    let right = z.cross(&front).normalize();
    let normal = Unit::new_normalize(front * p.tilt.cos() + z * p.tilt.sin());
    let (axis, hinge) = if m.revolute() {
        let (hinge, line) = match m.hinge {
            Hinge::Left => (handle - right * m.radius, z),
            Hinge::Right => (handle + right * m.radius, z),
            Hinge::Top => (handle + z * m.radius, right),
            Hinge::Bottom => (handle - z * m.radius, right),
        };
        // Opening (positive rotation) moves the handle out along the normal.
        let sign = line.cross(&(handle - hinge)).dot(&normal).signum();
        (Unit::new_normalize(line * sign), Some(hinge))
    } else if m.class == Class::SlidingDoor {
        (Unit::new_normalize(if m.slides_right { right } else { -right }), None)
    } else {
        (normal, None)
    };
    // The handle's normal: out of the front, or for a sliding door gripped at its edge,
    // the sliding direction. The approach leans off it towards `approach_turn`.
    let (grip, across) = if m.class == Class::SlidingDoor {
        (axis.into_inner(), normal.into_inner())
    } else {
        (normal.into_inner(), right)
    };
    let off = across * p.approach_turn.cos() + grip.cross(&across) * p.approach_turn.sin();
    let approach = Unit::new_normalize(-grip * p.approach_off.cos() + off * p.approach_off.sin());
    Geometry {
        handle,
        axis,
        hinge,
        approach,
        normal,
    }
}
