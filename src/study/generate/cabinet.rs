//! A generated cabinet URDF for the scenes whose mechanism is an object URDF: a
//! carcass (the root link) around an opening, the moving part (a drawer or a
//! side-hinged door) on a prismatic or revolute joint with the drawn range,
//! friction and damping, and a handle link fixed to it.
//!
//! Frame: the origin at the handle's grasp point when closed, x out of the front
//! (towards the arm), z up, y to the arm's right. The front of the moving part lies
//! [`HANDLE_STANDOFF`] behind the handle.

use std::fmt::Write as _;

use nalgebra::{Rotation3, Vector3};

use super::draw::{Geometry, Hinge, Mechanism, PRISMATIC_RANGE_ROOM, REVOLUTE_RANGE_ROOM};

/// The handle stands this far out of the moving part's front [m].
pub(super) const HANDLE_STANDOFF: f64 = 0.04;
/// The carcass is this deep behind the front [m] ...
const DEPTH: f64 = 0.4;
/// ... of board this thick [m]; fronts and door panels are as thick.
const BOARD: f64 = 0.02;
/// A drawer front's width and height [m].
const DRAWER_FRONT: (f64, f64) = (0.45, 0.2);
/// A door panel reaches this far past the handle, away from the hinge [m] ...
const DOOR_OVERHANG: f64 = 0.05;
/// ... and is this tall [m].
const DOOR_HEIGHT: f64 = 0.6;
/// Gap between the moving part and the carcass [m].
const GAP: f64 = 0.005;

/// The joint the scene opens.
pub(super) fn joint_name(m: &Mechanism) -> &'static str {
    if m.revolute() { "door_hinge" } else { "drawer_slide" }
}

/// The hinge line's offset across the front from the handle [m]: the handle stands
/// [`HANDLE_STANDOFF`] out of the front and `radius` from the hinge line.
fn hinge_offset(m: &Mechanism) -> f64 {
    (m.radius * m.radius - HANDLE_STANDOFF * HANDLE_STANDOFF).sqrt()
}

/// How far the handle's opening direction is turned about z from the cabinet's x
/// (a door's handle stands off the hinge plane) [rad].
fn tangent_turn(m: &Mechanism) -> f64 {
    match (m.revolute(), m.hinge) {
        (false, _) => 0.0,
        (true, Hinge::Left) => -(HANDLE_STANDOFF / m.radius).asin(),
        (true, _) => (HANDLE_STANDOFF / m.radius).asin(),
    }
}

/// `base_rpy` of the cabinet: the handle's opening direction along the drawn handle
/// normal (the cabinet's x, turned for a door by [`tangent_turn`]), y to the arm's right.
pub(super) fn base_rpy(g: &Geometry, m: &Mechanism) -> Vector3<f64> {
    let x = g.normal.into_inner();
    let y = Vector3::z().cross(&x).normalize();
    let z = x.cross(&y);
    let rotation =
        Rotation3::from_basis_unchecked(&[x, y, z]) * Rotation3::from_axis_angle(&Vector3::z_axis(), -tangent_turn(m));
    let (roll, pitch, yaw) = rotation.euler_angles();
    Vector3::new(roll, pitch, yaw)
}

/// An axis-aligned box, as a `<visual>` and a `<collision>` element.
fn boxed(t: &mut String, centre: Vector3<f64>, size: Vector3<f64>) {
    for element in ["visual", "collision"] {
        let _ = writeln!(
            t,
            "    <{element}><origin xyz=\"{:.4} {:.4} {:.4}\"/><geometry><box size=\"{:.4} {:.4} {:.4}\"/></geometry></{element}>",
            centre.x, centre.y, centre.z, size.x, size.y, size.z
        );
    }
}

/// `<inertial>` of a solid box of `mass` about its centre.
fn inertial(t: &mut String, mass: f64, centre: Vector3<f64>, size: Vector3<f64>) {
    let i = |a: f64, b: f64| mass * (a * a + b * b) / 12.0;
    let _ = writeln!(
        t,
        "    <inertial><origin xyz=\"{:.4} {:.4} {:.4}\"/><mass value=\"{mass:.4}\"/><inertia ixx=\"{:.6}\" ixy=\"0\" ixz=\"0\" iyy=\"{:.6}\" iyz=\"0\" izz=\"{:.6}\"/></inertial>",
        centre.x,
        centre.y,
        centre.z,
        i(size.y, size.z),
        i(size.x, size.z),
        i(size.x, size.y)
    );
}

/// The URDF text of the cabinet for `m` (a drawer or a side-hinged door).
pub(super) fn cabinet_urdf(name: &str, m: &Mechanism) -> String {
    let front = -HANDLE_STANDOFF;
    // The moving part: its link frame at the joint, its box and the opening it fills.
    let (joint, moving_centre, moving_size, opening_centre, opening_size) = if m.revolute() {
        let side = if m.hinge == Hinge::Left { -1.0 } else { 1.0 };
        let width = m.radius + DOOR_OVERHANG;
        // The hinge line on the front's plane, `radius` from the handle.
        let hinge = Vector3::new(front, side * hinge_offset(m), 0.0);
        // Opening turns the handle out of the front (+x).
        let axis = if m.hinge == Hinge::Left { -1.0 } else { 1.0 };
        let panel = Vector3::new(-BOARD / 2.0, -side * width / 2.0, 0.0);
        let joint = format!(
            "  <joint name=\"door_hinge\" type=\"revolute\">\n    <parent link=\"carcass\"/><child link=\"door\"/>\n    \
             <origin xyz=\"{:.4} {:.4} 0\"/><axis xyz=\"0 0 {axis}\"/>\n    \
             <limit lower=\"0\" upper=\"{:.4}\" effort=\"100\" velocity=\"2\"/>\n    \
             <dynamics damping=\"{:.4}\" friction=\"{:.4}\"/>\n  </joint>\n",
            hinge.x,
            hinge.y,
            m.opening + REVOLUTE_RANGE_ROOM,
            m.damping,
            m.friction
        );
        let size = Vector3::new(BOARD, width, DOOR_HEIGHT);
        (joint, panel, size, hinge + panel, size)
    } else {
        let (w, h) = DRAWER_FRONT;
        let joint = format!(
            "  <joint name=\"drawer_slide\" type=\"prismatic\">\n    <parent link=\"carcass\"/><child link=\"drawer\"/>\n    \
             <origin xyz=\"{front:.4} 0 0\"/><axis xyz=\"1 0 0\"/>\n    \
             <limit lower=\"0\" upper=\"{:.4}\" effort=\"100\" velocity=\"1\"/>\n    \
             <dynamics damping=\"{:.4}\" friction=\"{:.4}\"/>\n  </joint>\n",
            m.opening + PRISMATIC_RANGE_ROOM,
            m.damping,
            m.friction
        );
        // The drawer as one box: its front and its body behind it.
        let size = Vector3::new(DEPTH - BOARD, w, h);
        (
            joint,
            Vector3::new(-size.x / 2.0, 0.0, 0.0),
            size,
            Vector3::new(front - size.x / 2.0, 0.0, 0.0),
            size,
        )
    };
    let part = if m.revolute() { "door" } else { "drawer" };
    let mut t = String::new();
    let _ = writeln!(
        t,
        "<?xml version=\"1.0\"?>\n<!-- Generated by `mechlab generate` for {name}: a cabinet whose {part} is the mechanism. \
         Frame: origin at the closed handle, x out of the front, z up. -->\n<robot name=\"{name}\">"
    );
    // The carcass: top, bottom, sides and back around the opening, behind the front.
    let (w, h) = (opening_size.y + 2.0 * GAP, opening_size.z + 2.0 * GAP);
    let c = opening_centre;
    let x = front - DEPTH / 2.0;
    let _ = writeln!(t, "  <link name=\"carcass\">");
    inertial(
        &mut t,
        10.0,
        Vector3::new(x, c.y, c.z),
        Vector3::new(DEPTH, w + 2.0 * BOARD, h + 2.0 * BOARD),
    );
    for dz in [-1.0, 1.0] {
        boxed(
            &mut t,
            Vector3::new(x, c.y, c.z + dz * (h + BOARD) / 2.0),
            Vector3::new(DEPTH, w + 2.0 * BOARD, BOARD),
        );
    }
    for dy in [-1.0, 1.0] {
        boxed(
            &mut t,
            Vector3::new(x, c.y + dy * (w + BOARD) / 2.0, c.z),
            Vector3::new(DEPTH, BOARD, h),
        );
    }
    boxed(
        &mut t,
        Vector3::new(front - DEPTH - BOARD / 2.0, c.y, c.z),
        Vector3::new(BOARD, w, h),
    );
    let _ = writeln!(t, "  </link>\n  <link name=\"{part}\">");
    inertial(&mut t, m.mass, moving_centre, moving_size);
    boxed(&mut t, moving_centre, moving_size);
    let _ = writeln!(t, "  </link>");
    t.push_str(&joint);
    // The handle: a bar across the front, its grasp point at the frame's origin.
    let handle_at = if m.revolute() {
        let offset = hinge_offset(m);
        Vector3::new(
            HANDLE_STANDOFF,
            if m.hinge == Hinge::Left { offset } else { -offset },
            0.0,
        )
    } else {
        Vector3::new(HANDLE_STANDOFF, 0.0, 0.0)
    };
    let _ = writeln!(t, "  <link name=\"handle\">");
    inertial(&mut t, 0.05, Vector3::zeros(), Vector3::new(0.02, 0.02, 0.12));
    boxed(&mut t, Vector3::zeros(), Vector3::new(0.02, 0.02, 0.12));
    let _ = writeln!(
        t,
        "  </link>\n  <joint name=\"handle_mount\" type=\"fixed\">\n    <parent link=\"{part}\"/><child link=\"handle\"/>\n    \
         <origin xyz=\"{:.4} {:.4} {:.4}\"/>\n  </joint>\n</robot>",
        handle_at.x, handle_at.y, handle_at.z
    );
    t
}

/// The direction a unit vector of the cabinet frame has in the world.
#[cfg(test)]
fn world(rpy: &Vector3<f64>, v: Vector3<f64>) -> Vector3<f64> {
    Rotation3::from_euler_angles(rpy.x, rpy.y, rpy.z) * v
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::SplitMix64;
    use crate::study::generate::Class;
    use nalgebra::Unit;

    #[test]
    fn the_cabinet_frame_has_x_along_the_handle_normal_and_y_to_the_right() {
        let normal = Unit::new_normalize(Vector3::new(-0.6, 0.7, 0.2));
        let g = Geometry {
            handle: Vector3::zeros(),
            axis: normal,
            hinge: None,
            approach: -normal,
            normal,
        };
        let drawer = Mechanism::draw(Class::Drawer, &mut SplitMix64::stream(1, 0));
        let rpy = base_rpy(&g, &drawer);
        assert!((world(&rpy, Vector3::x()) - normal.into_inner()).norm() < 1e-12);
        let right = Vector3::z().cross(&normal).normalize();
        assert!((world(&rpy, Vector3::y()) - right).norm() < 1e-12);
    }
}
