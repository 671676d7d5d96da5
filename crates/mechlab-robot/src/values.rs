//! The numbers of a URDF (robot or object) within the ranges the scene keys have.

use crate::problems::Problems;
use mechlab_input::bounds::{MASS_RANGE, MAX_INERTIA, MAX_MAGNITUDE, MAX_POSITION};
use mechlab_input::shown;

/// "`what` = x is outside [lower, upper]unit".
fn outside(what: &str, x: f64, (lower, upper): (f64, f64), unit: &str) -> String {
    format!(
        "{what} = {} is outside [{}, {}]{unit}",
        shown(x),
        shown(lower),
        shown(upper)
    )
}

/// The first of `values` (named) outside `range`, as a reason, if any.
fn out_of(values: &[(&str, f64)], range: (f64, f64), unit: &str) -> Option<String> {
    values
        .iter()
        .find(|(_, x)| !(range.0..=range.1).contains(x))
        .map(|(what, x)| outside(what, *x, range, unit))
}

/// An `<origin>` lies within [`MAX_POSITION`] of its frame, its angles likewise.
fn origin_problem(origin: &urdf_rs::Pose) -> Option<String> {
    let [x, y, z] = *origin.xyz;
    let [r, p, yaw] = *origin.rpy;
    let bound = (-MAX_POSITION, MAX_POSITION);
    out_of(&[("x", x), ("y", y), ("z", z)], bound, " m")
        .or_else(|| out_of(&[("roll", r), ("pitch", p), ("yaw", yaw)], bound, " rad"))
        .map(|reason| format!("<origin>: {reason}"))
}

/// Every number of a URDF (robot or object) within the ranges the scene keys have,
/// so that none overflows or vanishes in the engine's f32: masses, inertias,
/// origins, `<limit>`, `<dynamics>` and `<mimic>` (shape sizes: see [`crate::shapes::shapes`]).
/// Every problem is reported, each naming its element.
pub fn check_values(urdf: &urdf_rs::Robot) -> Result<(), String> {
    checked(urdf, Lumped::No)
}

/// [`check_values`] for a robot, whose links are lumped into the bodies they are
/// fixed to: a link's own mass may lie below [`MASS_RANGE`] (the body's is checked
/// with the arm, as is its inertia).
pub fn check_robot_values(urdf: &urdf_rs::Robot) -> Result<(), String> {
    checked(urdf, Lumped::Yes)
}

/// Whether a URDF's links are lumped into bodies before the engine sees them.
#[derive(Clone, Copy, PartialEq)]
enum Lumped {
    Yes,
    No,
}

/// Every value problem of the URDF.
fn checked(urdf: &urdf_rs::Robot, lumped: Lumped) -> Result<(), String> {
    let mut problems = Problems::default();
    for link in &urdf.links {
        problems.extend(link_value_problems(link, lumped));
    }
    problems.extend(urdf.joints.iter().filter_map(joint_value_problem));
    problems.into_result()
}

/// The problems of a link's numbers: its mass (of a `lumped` link, from 0), its
/// inertia (or its `<inertial>` origin), and the origins of its shapes.
fn link_value_problems(link: &urdf_rs::Link, lumped: Lumped) -> Vec<String> {
    let mut problems = Vec::new();
    let i = &link.inertial;
    let m = i.mass.value;
    let mass_problem = match lumped {
        Lumped::No if m != 0.0 && !(MASS_RANGE.0..=MASS_RANGE.1).contains(&m) => Some(format!(
            "outside [{}, {}] kg (or 0 for a link without mass)",
            shown(MASS_RANGE.0),
            shown(MASS_RANGE.1)
        )),
        Lumped::Yes if !(0.0..=MASS_RANGE.1).contains(&m) => Some(format!("outside [0, {}] kg", shown(MASS_RANGE.1))),
        _ => None,
    };
    if let Some(reason) = mass_problem {
        problems.push(format!(
            "link '{}' <inertial> <mass value=\"{}\">: {reason}",
            link.name,
            shown(m)
        ));
    }
    let t = &i.inertia;
    let moments = [
        ("ixx", t.ixx),
        ("ixy", t.ixy),
        ("ixz", t.ixz),
        ("iyy", t.iyy),
        ("iyz", t.iyz),
        ("izz", t.izz),
    ];
    let problem = out_of(&moments, (-MAX_INERTIA, MAX_INERTIA), " kg m^2")
        .map(|reason| format!("<inertia>: {reason}"))
        .or_else(|| origin_problem(&i.origin));
    if let Some(reason) = problem {
        problems.push(format!("link '{}' <inertial> {reason}", link.name));
    }
    let origins = link
        .visual
        .iter()
        .map(|v| ("visual", &v.origin))
        .chain(link.collision.iter().map(|c| ("collision", &c.origin)));
    for (kind, origin) in origins {
        if let Some(reason) = origin_problem(origin) {
            problems.push(format!("link '{}' <{kind}> {reason}", link.name));
        }
    }
    problems
}

/// The first problem of a joint's numbers: its origin, `<limit>`, `<dynamics>`, `<mimic>`.
fn joint_value_problem(joint: &urdf_rs::Joint) -> Option<String> {
    let l = &joint.limit;
    let d = joint.dynamics.clone().unwrap_or_default();
    let bound = (-MAX_POSITION, MAX_POSITION);
    let problem = origin_problem(&joint.origin)
        .or_else(|| {
            out_of(&[("lower", l.lower), ("upper", l.upper)], bound, "")
                .or_else(|| {
                    out_of(
                        &[("effort", l.effort), ("velocity", l.velocity)],
                        (0.0, MAX_MAGNITUDE),
                        "",
                    )
                })
                .map(|reason| format!("<limit>: {reason}"))
        })
        .or_else(|| {
            out_of(
                &[("damping", d.damping), ("friction", d.friction)],
                (0.0, MAX_MAGNITUDE),
                "",
            )
            .map(|reason| format!("<dynamics>: {reason}"))
        })
        .or_else(|| {
            let mimic = joint.mimic.as_ref()?;
            let (m, o) = (mimic.multiplier.unwrap_or(1.0), mimic.offset.unwrap_or(0.0));
            out_of(&[("multiplier", m)], (-MAX_MAGNITUDE, MAX_MAGNITUDE), "")
                .or_else(|| out_of(&[("offset", o)], bound, ""))
                .map(|reason| format!("<mimic>: {reason}"))
        });
    problem.map(|reason| format!("joint '{}' {reason}", joint.name))
}
