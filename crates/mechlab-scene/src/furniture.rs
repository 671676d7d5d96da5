//! The body of a mechanism given by its keys (`mechanism.frame`): a moving part (a
//! drawer's front and box, or a door's panel) and a fixed carcass around it, all
//! boxes, placed from the handle, the axis and the range by the laws below.

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};

use crate::{Mechanism, MechanismKind, ObjectLink};
use mechlab_robot::{Geometry, Shape};

/// The handle stands this far in front of the moving part's face [m].
pub const HANDLE_STANDOFF: f64 = 0.04;
/// Thickness of a drawer front or door panel [m].
pub const FRONT_THICKNESS: f64 = 0.02;
/// Thickness of the carcass boards [m].
pub const BOARD: f64 = 0.018;
/// A drawer's box is this much smaller than its front on every side, and this much
/// shorter than the carcass is deep [m].
pub const DRAWER_INSET: f64 = 0.02;
/// Default drawer front, width and height [m].
pub const DRAWER_FRONT: [f64; 2] = [0.4, 0.2];
/// Least default carcass depth of a drawer, and how much deeper than its travel it is [m].
pub const DRAWER_DEPTH: f64 = 0.3;
pub const DRAWER_DEPTH_BEYOND_TRAVEL: f64 = 0.1;
/// A default door panel reaches this far beyond the handle; its default height [m].
pub const DOOR_MARGIN: f64 = 0.05;
pub const DOOR_HEIGHT: f64 = 0.6;
/// Default carcass depth behind a door [m].
pub const DOOR_DEPTH: f64 = 0.35;

/// Name of the fixed carcass among a mechanism's links.
pub const FRAME_LINK: &str = "frame";
/// Name of the moving part among a mechanism's links.
pub const PART_LINK: &str = "part";

const FRAME_COLOR: [f32; 4] = [0.85, 0.85, 0.82, 1.0];
const PART_COLOR: [f32; 4] = [0.76, 0.6, 0.42, 1.0];

/// The size of a mechanism's body, as given or by default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameSize {
    /// Width and height of the front [m].
    pub front: [f64; 2],
    /// Inner depth of the carcass [m].
    pub depth: f64,
}

impl FrameSize {
    /// The default size for `m`: see the constants above.
    pub fn default_for(m: &Mechanism) -> FrameSize {
        match m.kind {
            MechanismKind::Prismatic => FrameSize {
                front: DRAWER_FRONT,
                depth: DRAWER_DEPTH.max(m.range[1] + DRAWER_DEPTH_BEYOND_TRAVEL),
            },
            MechanismKind::Revolute { .. } => FrameSize {
                front: [m.handle_radius() + DOOR_MARGIN, DOOR_HEIGHT],
                depth: DOOR_DEPTH,
            },
        }
    }
}

/// Where the front lies: the centre of its back face, and its axes (out of the
/// face, across it along the width, across it along the height).
fn front_placement(m: &Mechanism, size: &FrameSize) -> (Vector3<f64>, Matrix3<f64>) {
    let (normal, across, center) = match m.kind {
        MechanismKind::Prismatic => {
            let n = m.axis.into_inner();
            let across = n.cross(&Vector3::z()).try_normalize(1e-9).unwrap_or_else(Vector3::y);
            (n, across, m.handle)
        }
        MechanismKind::Revolute { .. } => {
            let origin = m.body_origin();
            let outward = (m.handle - origin) / m.handle_radius();
            let n = m.axis.cross(&outward);
            (n, outward, origin + outward * (0.5 * size.front[0]))
        }
    };
    let up = normal.cross(&across);
    let center = center - normal * (HANDLE_STANDOFF + FRONT_THICKNESS);
    (center, Matrix3::from_columns(&[normal, across, up]))
}

fn placed_box(center: Vector3<f64>, axes: &Matrix3<f64>, size: Vector3<f64>, color: [f32; 4]) -> Shape {
    let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*axes));
    Shape {
        geometry: Geometry::Box { size },
        origin: Isometry3::from_parts(Translation3::from(center), rotation),
        color: Some(color),
    }
}

/// The carcass: five boards around an opening of the front's size whose rim lies at
/// `center` (the front's back face), `depth` deep behind it.
fn carcass(center: Vector3<f64>, axes: &Matrix3<f64>, size: &FrameSize) -> Vec<Shape> {
    let (n, u, v) = (axes.column(0).into_owned(), axes.column(1), axes.column(2));
    let [w, h] = size.front;
    let d = size.depth;
    let middle = center - n * (0.5 * d);
    let boards = [
        (
            center - n * (d + 0.5 * BOARD),
            Vector3::new(BOARD, w + 2.0 * BOARD, h + 2.0 * BOARD),
        ),
        (
            middle + u * (0.5 * (w + BOARD)),
            Vector3::new(d, BOARD, h + 2.0 * BOARD),
        ),
        (
            middle - u * (0.5 * (w + BOARD)),
            Vector3::new(d, BOARD, h + 2.0 * BOARD),
        ),
        (middle + v * (0.5 * (h + BOARD)), Vector3::new(d, w, BOARD)),
        (middle - v * (0.5 * (h + BOARD)), Vector3::new(d, w, BOARD)),
    ];
    boards
        .into_iter()
        .map(|(c, s)| placed_box(c, axes, s, FRAME_COLOR))
        .collect()
}

/// The moving part and the carcass of `m` (world frame, closed) as two links with the
/// same shapes to draw and to collide.
pub fn frame_links(m: &Mechanism, size: &FrameSize) -> Vec<ObjectLink> {
    let (center, axes) = front_placement(m, size);
    let n = axes.column(0).into_owned();
    let [w, h] = size.front;
    let mut part = vec![placed_box(
        center + n * (0.5 * FRONT_THICKNESS),
        &axes,
        Vector3::new(FRONT_THICKNESS, w, h),
        PART_COLOR,
    )];
    if m.kind == MechanismKind::Prismatic {
        let depth = size.depth - DRAWER_INSET;
        part.push(placed_box(
            center - n * (0.5 * depth),
            &axes,
            Vector3::new(depth, w - 2.0 * DRAWER_INSET, h - 2.0 * DRAWER_INSET),
            PART_COLOR,
        ));
    }
    let frame = carcass(center, &axes, size);
    vec![
        ObjectLink {
            name: FRAME_LINK.into(),
            moving: false,
            visuals: frame.clone(),
            collisions: frame,
        },
        ObjectLink {
            name: PART_LINK.into(),
            moving: true,
            visuals: part.clone(),
            collisions: part,
        },
    ]
}
