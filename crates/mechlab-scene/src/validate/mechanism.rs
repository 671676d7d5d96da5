//! The mechanism (given by its keys, or an articulated object from URDF) and the grasp
//! on its handle.

use std::path::Path;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, Vector3};

use super::{At, or};
use crate::defaults::*;
use crate::furniture::{FrameSize, frame_links};
use crate::schema::keys::scope;
use crate::schema::values::{Choice, Flag, HingeSide, Number, Pair, Required, Text, Vec3};
use crate::schema::{GraspFile, LatchFile, MechanismFile, ObjectFile, PrismaticFile, RevoluteFile, SlipFile};
use crate::{Grasp, GraspKind, GraspSlip, Latch, Mechanism, MechanismKind, ObjectLink};
use mechlab_input::{InputError, shown};
use mechlab_robot::object::{Object, ObjectKey, ObjectRequest, read_object};
use mechlab_robot::{plain_path, rotation_from_rpy};

/// What a door given by `mechanism.hinge_side` is seen from: the grasp's approach
/// (unchecked, as the file gives it) and the robot's base position.
pub(super) struct Facing {
    pub approach: Option<Vec3>,
    pub robot_base: Vector3<f64>,
}

/// The `[mechanism]` table of the scene file `path`.
pub(super) fn mechanism(path: &Path, s: &At, f: MechanismFile, facing: &Facing) -> Result<Mechanism, InputError> {
    let (latch, play, frame, mut mechanism) = match f {
        MechanismFile::Prismatic(mut p) => {
            let frame = FrameKeys::take(&mut p.frame, &mut p.front_size, &mut p.frame_depth);
            (p.latch.take(), p.play, Some(frame), prismatic(s, p)?)
        }
        MechanismFile::Revolute(mut r) => {
            let frame = FrameKeys::take(&mut r.frame, &mut r.front_size, &mut r.frame_depth);
            (r.latch.take(), None, Some(frame), revolute(s, r, facing)?)
        }
        MechanismFile::Object(mut o) => (o.latch.take(), o.play, None, object(path, s, o)?),
    };
    if let Some(frame) = frame {
        mechanism.links = frame.links(s, &mechanism)?;
    }
    let at_latch = At::new(s.file, "mechanism.latch");
    mechanism.latch = latch.map(|l| read_latch(&at_latch, l, mechanism.range)).transpose()?;
    // A hinge with lateral play in Rapier (free linear axes beside the angular one of
    // one multibody joint) stuck the door at its closed position: prismatic guides only.
    if play.is_some() && mechanism.kind != MechanismKind::Prismatic {
        return Err(s.error("play", scope("mechanism", "prismatic")));
    }
    mechanism.play = or(play, DEFAULT_PLAY, |x| s.within("play", x, (0.0, MAX_PLAY), " m"))?;
    Ok(mechanism)
}

/// `mechanism.frame`, `front_size` and `frame_depth` of a mechanism given by its keys.
struct FrameKeys {
    frame: Option<Flag>,
    front_size: Option<Pair>,
    depth: Option<Number>,
}

impl FrameKeys {
    fn take(frame: &mut Option<Flag>, front_size: &mut Option<Pair>, depth: &mut Option<Number>) -> Self {
        FrameKeys {
            frame: frame.take(),
            front_size: front_size.take(),
            depth: depth.take(),
        }
    }

    /// The frame and moving part of `m` ([`frame_links`]), none with `frame = false`.
    fn links(self, s: &At, m: &Mechanism) -> Result<Vec<ObjectLink>, InputError> {
        let mut size = FrameSize::default_for(m);
        let range = (MIN_FRONT_SIZE, MAX_OBJECT_SIZE);
        if let Some(Pair(front)) = self.front_size {
            for x in front {
                s.within("front_size", Number(x), range, " m")?;
            }
            size.front = front;
        }
        if let Some(depth) = self.depth {
            size.depth = s.within("frame_depth", depth, range, " m")?;
        }
        if let MechanismKind::Revolute { .. } = m.kind
            && size.front[0] <= m.handle_radius()
        {
            return Err(s.error(
                "front_size",
                format!(
                    "a door {} m wide does not reach its handle, {} m from the hinge",
                    shown(size.front[0]),
                    shown(m.handle_radius())
                ),
            ));
        }
        if self.frame.is_some_and(|f| !f.0) {
            return Ok(Vec::new());
        }
        Ok(frame_links(m, &size))
    }
}

/// Friction, damping and spring: non-negative, at most [`MAX_MAGNITUDE`].
struct Forces {
    friction: Option<f64>,
    damping: Option<f64>,
    spring: Option<f64>,
}

fn forces(
    s: &At,
    friction: Option<Number>,
    damping: Option<Number>,
    spring: Option<Number>,
) -> Result<Forces, InputError> {
    let magnitude = |key: &str, x: Option<Number>| x.map(|x| s.within(key, x, (0.0, MAX_MAGNITUDE), "")).transpose();
    Ok(Forces {
        friction: magnitude("friction", friction)?,
        damping: magnitude("damping", damping)?,
        spring: magnitude("spring", spring)?,
    })
}

/// A mechanism given by its keys, before its kind's own: the drawer's mass sits at the
/// handle with a small spherical inertia.
fn given(kind: MechanismKind, axis: Unit<Vector3<f64>>, handle: Vector3<f64>, mass: f64, range: [f64; 2]) -> Mechanism {
    Mechanism {
        kind,
        axis,
        handle,
        mass,
        inertia: 0.0,
        com: handle,
        inertia_tensor: Matrix3::identity() * (mass * DRAWER_INERTIA_PER_KG),
        range,
        friction: DEFAULT_FRICTION,
        damping: DEFAULT_DAMPING,
        spring: DEFAULT_SPRING,
        latch: None,
        play: DEFAULT_PLAY,
        links: Vec::new(),
        urdf: None,
    }
}

fn prismatic(s: &At, p: PrismaticFile) -> Result<Mechanism, InputError> {
    let axis = s.direction("axis", s.required("axis", p.axis)?)?;
    let handle = s.bounded("handle", s.required("handle", p.handle)?, MAX_POSITION, " m")?;
    let mass = s.within("mass", s.required("mass", p.mass)?, MASS_RANGE, " kg")?;
    let range = read_range(s, s.required("range", p.range)?, false)?;
    let mut mechanism = given(MechanismKind::Prismatic, axis, handle, mass, range);
    set_forces(&mut mechanism, forces(s, p.friction, p.damping, p.spring)?);
    Ok(mechanism)
}

fn set_forces(mechanism: &mut Mechanism, f: Forces) {
    mechanism.friction = f.friction.unwrap_or(mechanism.friction);
    mechanism.damping = f.damping.unwrap_or(mechanism.damping);
    mechanism.spring = f.spring.unwrap_or(mechanism.spring);
}

fn revolute(s: &At, r: RevoluteFile, facing: &Facing) -> Result<Mechanism, InputError> {
    let (axis, hinge, handle) = match r.hinge_side {
        Some(Choice(side)) => {
            for (key, given) in [("axis", r.axis.0.is_some()), ("hinge", r.hinge.0.is_some())] {
                if given {
                    return Err(s.error(
                        key,
                        "give mechanism.axis and mechanism.hinge, or mechanism.hinge_side and \
                         mechanism.hinge_distance, not both",
                    ));
                }
            }
            let handle = s.bounded("handle", s.required("handle", r.handle)?, MAX_POSITION, " m")?;
            let distance = s.required("hinge_distance", Required(r.hinge_distance))?;
            let distance = s.within("hinge_distance", distance, (MIN_HANDLE_RADIUS, MAX_POSITION), " m")?;
            let (axis, hinge) = side_hinge(s, side, distance, handle, facing)?;
            (axis, Some(hinge), handle)
        }
        None => {
            if r.hinge_distance.is_some() {
                return Err(s.error("hinge_distance", "applies with mechanism.hinge_side only"));
            }
            let axis = s.direction("axis", s.required("axis", r.axis)?)?;
            let hinge = r
                .hinge
                .0
                .map(|h| s.bounded("hinge", h, MAX_POSITION, " m"))
                .transpose()?;
            let handle = s.bounded("handle", s.required("handle", r.handle)?, MAX_POSITION, " m")?;
            (axis, hinge, handle)
        }
    };
    let mass = s.within("mass", s.required("mass", r.mass)?, MASS_RANGE, " kg")?;
    let hinge = s.required("hinge", Required(hinge))?;
    let range = match r.range_deg {
        Some(_) if r.range.0.is_some() => return Err(both(s, "range")),
        Some(degrees) => degrees_range(s, degrees)?,
        None => read_range(s, s.required("range", r.range)?, true)?,
    };
    let mut mechanism = given(MechanismKind::Revolute { hinge }, axis, handle, mass, range);
    set_forces(&mut mechanism, forces(s, r.friction, r.damping, r.spring)?);
    let inertia = r
        .inertia
        .map(|x| s.within("inertia", x, (0.0, MAX_INERTIA), " kg m^2"))
        .transpose()?;
    let radius = check_handle_radius(s, &mechanism)?;
    // The door's centre of mass lies halfway between hinge and handle; without an
    // inertia (or with 0) the door is a uniform slab.
    let minimum = mass * radius * radius / 4.0;
    mechanism.inertia = match inertia {
        Some(given) if given != 0.0 => given,
        _ => mass * radius * radius / 3.0,
    };
    if mechanism.inertia < minimum {
        return Err(s.error(
            "inertia",
            format!(
                "{} kg m^2 is less than mass * r^2 / 4 = {minimum:.4}, impossible with the centre of mass halfway to the handle",
                shown(mechanism.inertia)
            ),
        ));
    }
    if mechanism.inertia > MAX_INERTIA {
        return Err(s.out_of_range("inertia", mechanism.inertia, (minimum, MAX_INERTIA), " kg m^2"));
    }
    let pivot = mechanism.body_origin();
    let lever = (handle - pivot) * 0.5;
    mechanism.com = pivot + lever;
    mechanism.inertia_tensor = Matrix3::identity() * (mechanism.inertia - mass * lever.norm_squared()).max(1e-6);
    Ok(mechanism)
}

/// The axis and a point of the hinge along the edge `side` of the panel, as seen
/// from the robot facing the handle, `distance` from it. The panel faces minus
/// `grasp.approach`, and opening (positive rotation) moves the handle towards the
/// robot, along minus the approach. The view's up is world z across the approach; for
/// an approach within [`MAX_HINGE_VIEW_TILT_DEG`] of vertical it is the horizontal
/// direction from the robot's base to the handle (world x when that is vertical too).
fn side_hinge(
    s: &At,
    side: HingeSide,
    distance: f64,
    handle: Vector3<f64>,
    facing: &Facing,
) -> Result<(Unit<Vector3<f64>>, Vector3<f64>), InputError> {
    let grasp = At::new(s.file, "grasp");
    let approach = facing.approach.ok_or_else(|| {
        grasp.error(
            "approach",
            "required with mechanism.hinge_side: the panel faces minus it",
        )
    })?;
    let a = grasp.direction("approach", approach)?.into_inner();
    let across = |v: Vector3<f64>| v - a * a.dot(&v);
    let min_norm = MAX_HINGE_VIEW_TILT_DEG.to_radians().sin();
    let mut outward = handle - facing.robot_base;
    outward.z = 0.0;
    let up = [Vector3::z(), outward.normalize(), Vector3::x()]
        .into_iter()
        .map(across)
        .find(|v| v.norm() >= min_norm)
        .expect("world z or x lies across any direction");
    let up = up.normalize();
    let right = a.cross(&up);
    let (axis, hinge) = match side {
        HingeSide::Left => (-up, handle - right * distance),
        HingeSide::Right => (up, handle + right * distance),
        HingeSide::Top => (-right, handle + up * distance),
        HingeSide::Bottom => (right, handle - up * distance),
    };
    Ok((Unit::new_normalize(axis), hinge))
}

/// A key given both in radians and in degrees, refused on the degree key.
fn both(s: &At, key: &str) -> InputError {
    s.error(
        &format!("{key}_deg"),
        format!("give mechanism.{key} [rad] or mechanism.{key}_deg [deg], not both"),
    )
}

/// `mechanism.range_deg`: the travel from closed in degrees, as radians.
fn degrees_range(s: &At, Pair(degrees): Pair) -> Result<[f64; 2], InputError> {
    let radians = Pair(degrees.map(f64::to_radians));
    read_range(s, radians, true).map_err(|e| {
        InputError::new(
            Path::new(&e.file),
            format!("{}_deg", e.key),
            format!("{} (in rad)", e.reason),
        )
    })
}

/// A mechanism from an object URDF (`mechanism.urdf`).
fn object(path: &Path, s: &At, o: ObjectFile) -> Result<Mechanism, InputError> {
    let Text(file) = s.required("urdf", o.urdf)?;
    if file.trim().is_empty() {
        return Err(s.error("urdf", "must name a file"));
    }
    let urdf = plain_path(&file, path.parent().unwrap_or(Path::new(""))).map_err(|u| s.error("urdf", u.to_string()))?;
    let Text(joint) = s.required("joint", o.joint)?;
    let handle = s.required("handle", o.handle)?;
    let forces = forces(s, o.friction, o.damping, o.spring)?;
    let rpy = o.base_rpy.map_or(Vector3::from(DEFAULT_OBJECT_RPY), |v| v.0);
    let request = ObjectRequest {
        urdf: &urdf,
        joint: &joint,
        base: Isometry3::from_parts(
            Translation3::from(o.base_position.map_or(Vector3::from(DEFAULT_OBJECT_POSITION), |v| v.0)),
            rotation_from_rpy([rpy.x, rpy.y, rpy.z]),
        ),
        handle_link: o.handle_link.as_ref().map(|t| t.0.as_str()),
    };
    let object = read_object(&request).map_err(|p| {
        let key = match p.key {
            ObjectKey::Urdf => "urdf",
            ObjectKey::Joint => "joint",
            ObjectKey::HandleLink => "handle_link",
        };
        s.error(key, p.reason)
    })?;
    let revolute = object.hinge.is_some();
    let range = match (o.range, o.range_deg) {
        (_, Some(_)) if !revolute => return Err(s.error("range_deg", scope("mechanism", "revolute"))),
        (Some(_), Some(_)) => return Err(both(s, "range")),
        (None, Some(degrees)) => degrees_range(s, degrees)?,
        (Some(range), None) => read_range(s, range, revolute)?,
        (None, None) => limits_range(s, &object, revolute)?,
    };
    let mut mechanism = Mechanism {
        kind: object
            .hinge
            .map_or(MechanismKind::Prismatic, |hinge| MechanismKind::Revolute { hinge }),
        axis: object.axis,
        handle: object.handle_frame.transform_point(&handle.0.into()).coords,
        mass: object.inertial.mass,
        inertia: 0.0,
        com: object.inertial.com,
        inertia_tensor: object.inertial.inertia,
        range,
        friction: object.friction,
        damping: object.damping,
        spring: DEFAULT_SPRING,
        latch: None,
        play: DEFAULT_PLAY,
        links: object.links,
        urdf: Some(urdf),
    };
    set_forces(&mut mechanism, forces);
    if revolute {
        check_handle_radius(s, &mechanism)?;
        let inertial = &object.inertial;
        let r = inertial.com - mechanism.body_origin();
        let about_pivot =
            inertial.inertia + inertial.mass * (Matrix3::identity() * r.norm_squared() - r * r.transpose());
        mechanism.inertia = mechanism.axis.dot(&(about_pivot * mechanism.axis.into_inner()));
    }
    Ok(mechanism)
}

/// The travel of an object's joint from its `<limit>`, where the scene gives no `range`.
fn limits_range(s: &At, object: &Object, revolute: bool) -> Result<[f64; 2], InputError> {
    let Some(limits) = object.limits else {
        return Err(s.error(
            "range",
            format!(
                "{} is continuous, without limits: give the travel to open",
                object.element
            ),
        ));
    };
    let range = limits.travel;
    match range_problem(range, revolute) {
        Some(reason) => Err(s.error(
            "joint",
            format!(
                "{}: <limit lower=\"{}\" upper=\"{}\">, as travel from the closed position 0 (opening positive) [{}, {}]: \
                 {reason}; or set mechanism.range",
                object.element,
                shown(limits.lower),
                shown(limits.upper),
                shown(range[0]),
                shown(range[1])
            ),
        )),
        None => Ok(range),
    }
}

/// The `range` key: the travel from closed.
fn read_range(s: &At, Pair(range): Pair, revolute: bool) -> Result<[f64; 2], InputError> {
    if let Some(x) = range.iter().find(|x| x.abs() > MAX_POSITION) {
        return Err(s.out_of_range("range", *x, (-MAX_POSITION, MAX_POSITION), ""));
    }
    match range_problem(range, revolute) {
        Some(reason) => Err(s.error("range", reason)),
        None => Ok(range),
    }
}

/// Why `range` cannot be a mechanism's travel from closed, if it cannot.
fn range_problem(range: [f64; 2], revolute: bool) -> Option<String> {
    if range[0] >= range[1] {
        Some(format!(
            "[{}, {}] is reversed or empty",
            shown(range[0]),
            shown(range[1])
        ))
    } else if range[0] > 0.0 || range[1] <= 0.0 {
        Some("must contain the closed position 0 with room to open (lower <= 0 < upper)".into())
    } else if range[1] < MIN_TRAVEL {
        Some(format!(
            "opens by {} only; the least travel is {MIN_TRAVEL}",
            shown(range[1])
        ))
    } else if revolute && range[1] - range[0] > std::f64::consts::TAU {
        Some("a revolute range may span at most one turn (2 pi rad)".into())
    } else {
        None
    }
}

/// The handle's distance from the hinge axis of a revolute mechanism, refused below
/// [`MIN_HANDLE_RADIUS`].
fn check_handle_radius(s: &At, mechanism: &Mechanism) -> Result<f64, InputError> {
    let r = mechanism.handle_radius();
    if r < MIN_HANDLE_RADIUS {
        return Err(s.error(
            "handle",
            format!("lies {r:.3} m from the hinge axis; it must be at least {MIN_HANDLE_RADIUS} m away"),
        ));
    }
    Ok(r)
}

/// The `[mechanism.latch]` table.
fn read_latch(s: &At, f: LatchFile, range: [f64; 2]) -> Result<Latch, InputError> {
    let release = s.positive("release", s.required("release", f.release)?)?;
    if release > MAX_MAGNITUDE {
        return Err(s.out_of_range("release", release, (0.0, MAX_MAGNITUDE), ""));
    }
    let engage = s.positive("engage", s.required("engage", f.engage)?)?;
    if engage >= range[1] {
        return Err(s.error(
            "engage",
            format!("{} must be less than the range end {}", shown(engage), shown(range[1])),
        ));
    }
    Ok(Latch { release, engage })
}

/// The `[grasp]` table; its approach defaults to minus the handle's opening direction.
pub(super) fn grasp(s: &At, f: GraspFile, mechanism: &Mechanism) -> Result<Grasp, InputError> {
    let (kind, approach, slip, misalignment) = match f {
        GraspFile::Rigid(r) => (
            GraspKind::Rigid,
            r.approach,
            r.slip,
            (r.misalignment, r.misalignment_axis),
        ),
        GraspFile::Compliant(c) => {
            let stiffness = |key: &str, x: Required<Number>| {
                let k = x.0.map(|x| s.positive(key, x)).transpose()?;
                match k {
                    Some(k) if k > MAX_MAGNITUDE => Err(s.out_of_range(key, k, (0.0, MAX_MAGNITUDE), "")),
                    k => Ok(Required(k)),
                }
            };
            let linear = stiffness("linear_stiffness", c.linear_stiffness)?;
            let angular = stiffness("angular_stiffness", c.angular_stiffness)?;
            let damping =
                |key: &str, x: Option<Number>| x.map(|x| s.within(key, x, (0.0, MAX_MAGNITUDE), "")).transpose();
            let linear_damping = damping("linear_damping", c.linear_damping)?;
            let angular_damping = damping("angular_damping", c.angular_damping)?;
            let linear_stiffness = s.required("linear_stiffness", linear)?;
            let angular_stiffness = s.required("angular_stiffness", angular)?;
            let kind = GraspKind::Compliant {
                linear_stiffness,
                angular_stiffness,
                linear_damping: linear_damping.unwrap_or(DEFAULT_GRASP_DAMPING_TIME * linear_stiffness),
                angular_damping: angular_damping.unwrap_or(DEFAULT_GRASP_DAMPING_TIME * angular_stiffness),
            };
            (kind, c.approach, c.slip, (c.misalignment, c.misalignment_axis))
        }
    };
    let approach = or(approach, -mechanism.tangent_at(0.0), |a| s.direction("approach", a))?;
    let at_slip = At::new(s.file, "grasp.slip");
    let slip = slip.map(|f| read_slip(&at_slip, f, &approach)).transpose()?;
    let (angle, axis) = misalignment;
    let bound = (-MAX_MISALIGNMENT_DEG, MAX_MISALIGNMENT_DEG);
    let misalignment = or(angle, 0.0, |x| s.within("misalignment", x, bound, " deg"))?;
    let default_axis = Unit::new_normalize(Vector3::from(DEFAULT_MISALIGNMENT_AXIS));
    let misalignment_axis = or(axis, default_axis, |a| s.direction("misalignment_axis", a))?;
    Ok(Grasp {
        kind,
        approach,
        misalignment,
        misalignment_axis,
        slip,
    })
}

/// The `[grasp.slip]` table of a grasp whose tool z axis starts along `approach`.
fn read_slip(s: &At, f: SlipFile, approach: &Unit<Vector3<f64>>) -> Result<GraspSlip, InputError> {
    let normal_force = or(f.normal_force, DEFAULT_NORMAL_FORCE, |x| {
        s.within("normal_force", x, (0.0, MAX_MAGNITUDE), " N")
    })?;
    let friction = or(f.friction, DEFAULT_SLIP_FRICTION, |x| {
        s.within("friction", x, (0.0, MAX_SLIP_FRICTION), "")
    })?;
    // Default: a horizontal bar across the approach (world x when the approach is vertical).
    let across = |up: Vector3<f64>| Unit::new_normalize(approach.cross(&up));
    let axis = match f.axis {
        Some(axis) => s.direction("axis", axis)?,
        None if approach.cross(&Vector3::z()).norm() > 0.1 => across(Vector3::z()),
        None => across(Vector3::x()),
    };
    let off = axis.dot(approach).abs().asin().to_degrees();
    if off > MAX_SLIP_AXIS_TILT_DEG {
        return Err(s.error(
            "axis",
            format!("must lie across grasp.approach; it is {off:.1} deg off the plane across it"),
        ));
    }
    Ok(GraspSlip {
        normal_force,
        friction,
        axis,
    })
}
