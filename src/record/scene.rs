//! The 3D scene under `/world`: the arm's link shapes and the mechanism, logged
//! once (static) in their own frames, then moved by transforms at the 3D rate,
//! with arrows at the tool point and the handle's path.

use nalgebra::{Isometry3, Matrix3, Rotation3, UnitQuaternion, Vector3};
use rerun::components::FillMode;
use rerun::{
    Arrows3D, Boxes3D, Capsules3D, Color, Cylinders3D, Ellipsoids3D, EntityPath, LineStrips3D, Mesh3D, Quaternion,
    RecordingStream, RecordingStreamResult, Transform3D, ViewCoordinates,
};

use super::{ESTIMATED_COLOR, MEASURED_COLOR, TimeIndex, rgb};
use crate::robot::{Geometry, RobotModel, Shape};
use crate::run::StepSample;
use crate::scene::{Mechanism, MechanismKind};
use crate::sim::World;
use crate::sim::shapes::{ArmShapes, PlacedShape, surface};

/// Arrow length per newton of force [m/N].
const FORCE_SCALE: f64 = 0.02;
/// Length of the unit-direction arrows d and the true tangent [m].
const DIRECTION_LENGTH: f64 = 0.25;
/// The handle's path gets a new point once the handle has moved this far [m].
const PATH_SPACING: f64 = 0.002;

const FORCE_ARROW_RADIUS: f32 = 0.005;
const DIRECTION_ARROW_RADIUS: f32 = 0.0025;
const PATH_RADIUS: f32 = 0.0015;
const LINE_RADIUS: f32 = 0.003;
const DEFAULT_LINK_COLOR: Color = rgb(140, 140, 150);
/// The collision view: the edges of each collision shape's triangles.
const COLLISION_COLOR: Color = rgb(0, 200, 220);
const COLLISION_LINE_RADIUS: f32 = 0.0006;
const D_COLOR: Color = rgb(50, 205, 50);
const TANGENT_COLOR: Color = rgb(255, 215, 0);
const PATH_COLOR: Color = rgb(220, 80, 220);
const MOVING_PART_COLOR: Color = rgb(190, 140, 90);
const HANDLE_COLOR: Color = rgb(235, 235, 240);
const FIXED_FRAME_COLOR: Color = rgb(150, 150, 160);

/// Drawn size of the mechanism [m]: the handle stands off the moving part's face by
/// `HANDLE_STANDOFF`; a drawer is `DRAWER_DEPTH` deep along its axis and
/// `DRAWER_WIDTH` x `DRAWER_HEIGHT` across; a door is `PANEL_THICKNESS` thick,
/// `DOOR_HEIGHT` high and reaches `DOOR_MARGIN` beyond the handle; the cabinet
/// behind a door is `CABINET_DEPTH` deep.
const HANDLE_STANDOFF: f64 = 0.03;
const HANDLE_RADIUS: f64 = 0.015;
const DRAWER_DEPTH: f64 = 0.2;
const DRAWER_WIDTH: f64 = 0.35;
const DRAWER_HEIGHT: f64 = 0.15;
const PANEL_THICKNESS: f64 = 0.02;
const DOOR_HEIGHT: f64 = 0.6;
const DOOR_MARGIN: f64 = 0.06;
const CABINET_DEPTH: f64 = 0.35;
/// The cabinet's outline clears the moving part by this on every side [m].
const CABINET_CLEARANCE: f64 = 0.01;

const WORLD: &str = "/world";
const ROBOT: &str = "/world/robot";
const MECHANISM_FRAME: &str = "/world/mechanism/frame";
const MECHANISM_AXIS: &str = "/world/mechanism/axis";
const MECHANISM_MOVING: &str = "/world/mechanism/moving";
const MECHANISM_PART: &str = "/world/mechanism/moving/part";
const HANDLE: &str = "/world/mechanism/moving/handle";
const HANDLE_PATH: &str = "/world/handle_path";
const FORCE_ESTIMATED: &str = "/world/forces/estimated";
const FORCE_MEASURED: &str = "/world/forces/measured";
const TANGENT_ESTIMATED: &str = "/world/tangent/estimated";
const TANGENT_TRUE: &str = "/world/tangent/true";

fn f32x3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn quaternion(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

fn transform(pose: &Isometry3<f64>) -> Transform3D {
    Transform3D::from_translation_rotation(f32x3(&pose.translation.vector), quaternion(&pose.rotation))
}

/// A box given by its pose (centre and axes) and full size.
struct OrientedBox {
    pose: Isometry3<f64>,
    size: Vector3<f64>,
}

impl OrientedBox {
    /// A box centred at `center` whose edges run along the columns of the right-handed `axes`.
    fn new(center: Vector3<f64>, axes: Matrix3<f64>, size: Vector3<f64>) -> Self {
        let rotation = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(axes));
        OrientedBox {
            pose: Isometry3::from_parts(center.into(), rotation),
            size,
        }
    }

    /// The same box expressed in `frame`.
    fn in_frame(&self, frame: &Isometry3<f64>) -> Self {
        OrientedBox {
            pose: frame.inverse() * self.pose,
            size: self.size,
        }
    }

    /// The box grown by `margin` on every side.
    fn grown(&self, margin: f64) -> Self {
        OrientedBox {
            pose: self.pose,
            size: self.size.add_scalar(2.0 * margin),
        }
    }

    fn archetype(&self, color: Color, fill: FillMode) -> Boxes3D {
        Boxes3D::from_centers_and_sizes([f32x3(&self.pose.translation.vector)], [f32x3(&self.size)])
            .with_quaternions([quaternion(&self.pose.rotation)])
            .with_colors([color])
            .with_fill_mode(fill)
    }
}

/// Logs the static parts of the scene: coordinates, link shapes (visual, and the
/// collision view from `collision`), mechanism, arrow styles. `world` is the world
/// at the start (mechanism closed).
pub fn log_static<const N: usize>(
    stream: &RecordingStream,
    robot: &RobotModel<N>,
    collision: &ArmShapes,
    mechanism: &Mechanism,
    world: &World<N>,
) -> RecordingStreamResult<()> {
    stream.log_static(WORLD, &ViewCoordinates::RIGHT_HAND_Z_UP())?;
    for (link, collision) in robot.links().iter().zip(&collision.links) {
        for (k, shape) in link.visuals.iter().enumerate() {
            log_shape(stream, &shape_path(&link.name, VISUAL, k), shape)?;
        }
        for (k, shape) in collision.iter().enumerate() {
            log_collision(stream, &shape_path(&link.name, COLLISION, k), shape)?;
        }
    }
    let base = world.link_poses(&robot.tcp_offset).base;
    stream.log_static(link_path(&robot.links()[0].name), &transform(&base))?;
    log_mechanism(stream, mechanism, world)?;
    for (path, color, radius) in ARROWS {
        stream.log_static(
            path,
            &Arrows3D::update_fields().with_colors([color]).with_radii([radius]),
        )?;
    }
    stream.log_static(
        HANDLE_PATH,
        &LineStrips3D::update_fields()
            .with_colors([PATH_COLOR])
            .with_radii([PATH_RADIUS]),
    )
}

fn link_path(name: &str) -> EntityPath {
    EntityPath::from(ROBOT).join(&EntityPath::from_single_string(name))
}

const VISUAL: &str = "visual";
const COLLISION: &str = "collision";

/// The entity of a link's `k`-th visual or collision shape.
fn shape_path(link: &str, kind: &str, k: usize) -> EntityPath {
    link_path(link).join(&EntityPath::from(format!("{kind}_{k}").as_str()))
}

/// The entities of the arm's visual shapes and of its collision shapes (one per `<collision>` shape).
pub fn shape_entities<const N: usize>(robot: &RobotModel<N>) -> (Vec<EntityPath>, Vec<EntityPath>) {
    let entities = |kind: &str, count: fn(&crate::robot::Link) -> usize| {
        robot
            .links()
            .iter()
            .flat_map(|link| (0..count(link)).map(move |k| shape_path(&link.name, kind, k)))
            .collect()
    };
    (
        entities(VISUAL, |link| link.visuals.len()),
        entities(COLLISION, |link| link.collisions.len()),
    )
}

/// One visual shape, placed by a static transform in its link's frame.
pub(super) fn log_shape(stream: &RecordingStream, path: &EntityPath, shape: &Shape) -> RecordingStreamResult<()> {
    stream.log_static(path.clone(), &transform(&shape.origin))?;
    let color = shape.color.map_or(DEFAULT_LINK_COLOR, rgba);
    let solid = FillMode::Solid;
    match shape.geometry {
        Geometry::Box { size } => stream.log_static(
            path.clone(),
            &Boxes3D::from_sizes([f32x3(&size)])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        Geometry::Cylinder { radius, length } => stream.log_static(
            path.clone(),
            &Cylinders3D::from_lengths_and_radii([length as f32], [radius as f32])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        // Rerun's capsules start at the origin; URDF's are centred on it.
        Geometry::Capsule { radius, length } => stream.log_static(
            path.clone(),
            &Capsules3D::from_lengths_and_radii([length as f32], [radius as f32])
                .with_translations([[0.0, 0.0, -0.5 * length as f32]])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        Geometry::Sphere { radius } => stream.log_static(
            path.clone(),
            &Ellipsoids3D::from_radii([radius as f32])
                .with_colors([color])
                .with_fill_mode(solid),
        ),
        // The mesh file's own colour, else the URDF material's.
        Geometry::Mesh(ref mesh) => stream.log_static(
            path.clone(),
            &Mesh3D::new(mesh.vertices.iter().copied())
                .with_triangle_indices(mesh.triangles.iter().copied())
                .with_vertex_normals(vertex_normals(&mesh.vertices, &mesh.triangles))
                .with_albedo_factor(mesh.color.map_or(color, rgba).0),
        ),
    }
}

fn rgba([r, g, b, a]: [f32; 4]) -> Color {
    let byte = |x: f32| (x.clamp(0.0, 1.0) * 255.0).round() as u8;
    Color::from_unmultiplied_rgba(byte(r), byte(g), byte(b), byte(a))
}

/// Smooth normals: at each vertex the area-weighted mean of its triangles' normals.
fn vertex_normals(vertices: &[[f32; 3]], triangles: &[[u32; 3]]) -> Vec<[f32; 3]> {
    let point = |i: u32| Vector3::from(vertices[i as usize]);
    let mut normals = vec![Vector3::<f32>::zeros(); vertices.len()];
    for &[a, b, c] in triangles {
        let area_normal = (point(b) - point(a)).cross(&(point(c) - point(a)));
        for i in [a, b, c] {
            normals[i as usize] += area_normal;
        }
    }
    normals
        .iter()
        .map(|n| n.try_normalize(1e-20).unwrap_or_else(Vector3::z).into())
        .collect()
}

/// One collision shape as the edges of its triangles, in its link's frame.
pub(super) fn log_collision(
    stream: &RecordingStream,
    path: &EntityPath,
    shape: &PlacedShape,
) -> RecordingStreamResult<()> {
    let (vertices, triangles) = surface(shape);
    let mut edges: Vec<[u32; 2]> = triangles
        .iter()
        .flat_map(|&[a, b, c]| [[a, b], [b, c], [c, a]])
        .map(|[a, b]| [a.min(b), a.max(b)])
        .collect();
    edges.sort_unstable();
    edges.dedup();
    stream.log_static(path.clone(), &transform(&shape.pose))?;
    stream.log_static(
        path.clone(),
        &LineStrips3D::new(edges.iter().map(|e| e.map(|i| vertices[i as usize])))
            .with_colors([COLLISION_COLOR])
            .with_radii([COLLISION_LINE_RADIUS]),
    )
}

/// The mechanism: its moving part and handle in the moving body's frame, the cabinet
/// outline and the guide (prismatic) or hinge line (revolute) fixed in the world.
fn log_mechanism<const N: usize>(
    stream: &RecordingStream,
    mechanism: &Mechanism,
    world: &World<N>,
) -> RecordingStreamResult<()> {
    let body = world.mechanism_pose();
    let handle = mechanism.handle;
    let axis = mechanism.axis.into_inner();
    let (part, cabinet, line) = match mechanism.kind {
        MechanismKind::Prismatic => {
            // Box axes: along the opening direction, then two across it.
            let across = axis.cross(&Vector3::z()).try_normalize(1e-9).unwrap_or_else(Vector3::y);
            let axes = Matrix3::from_columns(&[axis, across, axis.cross(&across)]);
            let center = handle - axis * (HANDLE_STANDOFF + 0.5 * DRAWER_DEPTH);
            let part = OrientedBox::new(center, axes, Vector3::new(DRAWER_DEPTH, DRAWER_WIDTH, DRAWER_HEIGHT));
            let cabinet = part.grown(CABINET_CLEARANCE);
            let travel = mechanism.range.map(|x| handle + axis * x);
            (part, cabinet, travel)
        }
        MechanismKind::Revolute { .. } => {
            // Door axes: from the hinge to the handle, the handle's opening direction, the hinge axis.
            let hinge = body.translation.vector;
            let lever = handle - hinge - axis * axis.dot(&(handle - hinge));
            let radius = lever.norm();
            let outward = lever / radius;
            let opening = axis.cross(&outward);
            let axes = Matrix3::from_columns(&[outward, opening, axis]);
            let width = radius + DOOR_MARGIN;
            let face = hinge + outward * (0.5 * width) - opening * HANDLE_STANDOFF;
            let part = OrientedBox::new(
                face - opening * (0.5 * PANEL_THICKNESS),
                axes,
                Vector3::new(width, PANEL_THICKNESS, DOOR_HEIGHT),
            );
            let cabinet = OrientedBox::new(
                face - opening * (PANEL_THICKNESS + CABINET_CLEARANCE + 0.5 * CABINET_DEPTH),
                axes,
                Vector3::new(width, CABINET_DEPTH, DOOR_HEIGHT),
            );
            let hinge_line = [hinge - axis * (0.5 * DOOR_HEIGHT), hinge + axis * (0.5 * DOOR_HEIGHT)];
            (part, cabinet, hinge_line)
        }
    };
    stream.log_static(
        MECHANISM_AXIS,
        &LineStrips3D::new([line.map(|p| f32x3(&p))])
            .with_colors([FIXED_FRAME_COLOR])
            .with_radii([LINE_RADIUS]),
    )?;
    if mechanism.urdf.is_none() && !mechanism.links.is_empty() {
        log_frame_boxes(stream, mechanism, &body)?;
    } else if mechanism.links.is_empty() {
        stream.log_static(
            MECHANISM_FRAME,
            &cabinet.archetype(FIXED_FRAME_COLOR, FillMode::MajorWireframe),
        )?;
        stream.log_static(
            MECHANISM_PART,
            &part
                .in_frame(&body)
                .archetype(MOVING_PART_COLOR, FillMode::TransparentFillMajorWireframe),
        )?;
    } else {
        log_object_links(stream, mechanism, &body)?;
    }
    let handle_in_body = body.inverse_transform_point(&handle.into()).coords;
    stream.log_static(
        HANDLE,
        &Ellipsoids3D::from_centers_and_radii([f32x3(&handle_in_body)], [HANDLE_RADIUS as f32])
            .with_colors([HANDLE_COLOR])
            .with_fill_mode(FillMode::Solid),
    )
}

/// The frame and moving part of a mechanism given by its keys (`mechanism.frame`), each
/// one set of boxes: the carcass under the fixed frame, the moving part under the
/// moving body (in its frame `body` when closed).
fn log_frame_boxes(
    stream: &RecordingStream,
    mechanism: &Mechanism,
    body: &Isometry3<f64>,
) -> RecordingStreamResult<()> {
    for link in &mechanism.links {
        let (path, frame) = if link.moving {
            (MECHANISM_PART, body.inverse())
        } else {
            (MECHANISM_FRAME, Isometry3::identity())
        };
        let boxes: Vec<(Isometry3<f64>, Vector3<f64>, Color)> = link
            .visuals
            .iter()
            .filter_map(|s| match s.geometry {
                Geometry::Box { size } => Some((frame * s.origin, size, s.color.map_or(DEFAULT_LINK_COLOR, rgba))),
                _ => None,
            })
            .collect();
        stream.log_static(
            path,
            &Boxes3D::from_centers_and_sizes(
                boxes.iter().map(|(p, ..)| f32x3(&p.translation.vector)),
                boxes.iter().map(|(_, s, _)| f32x3(s)),
            )
            .with_quaternions(boxes.iter().map(|(p, ..)| quaternion(&p.rotation)))
            .with_colors(boxes.iter().map(|(.., c)| *c))
            .with_fill_mode(FillMode::Solid),
        )?;
    }
    Ok(())
}

/// The links of an object from URDF: the moving ones under the moving part (in the
/// frame `body` of the moving part when closed), the others under the fixed frame.
fn log_object_links(
    stream: &RecordingStream,
    mechanism: &Mechanism,
    body: &Isometry3<f64>,
) -> RecordingStreamResult<()> {
    for link in &mechanism.links {
        let (parent, frame) = if link.moving {
            (MECHANISM_PART, body.inverse())
        } else {
            (MECHANISM_FRAME, Isometry3::identity())
        };
        let link_path = EntityPath::from(parent).join(&EntityPath::from_single_string(link.name.as_str()));
        for (k, shape) in link.visuals.iter().enumerate() {
            let placed = Shape {
                origin: frame * shape.origin,
                ..shape.clone()
            };
            log_shape(
                stream,
                &link_path.join(&EntityPath::from(format!("visual_{k}").as_str())),
                &placed,
            )?;
        }
    }
    Ok(())
}

/// The arrows at the tool point: entity, colour and radius (in the order of [`Frame::arrows`]).
const ARROWS: [(&str, Color, f32); 4] = [
    (FORCE_ESTIMATED, ESTIMATED_COLOR, FORCE_ARROW_RADIUS),
    (FORCE_MEASURED, MEASURED_COLOR, FORCE_ARROW_RADIUS),
    (TANGENT_ESTIMATED, D_COLOR, DIRECTION_ARROW_RADIUS),
    (TANGENT_TRUE, TANGENT_COLOR, DIRECTION_ARROW_RADIUS),
];

/// The entities moved by transforms, in the order of [`Frame::poses`]: the arm's
/// links (not its base) and the mechanism's moving part.
pub fn moving_entities<const N: usize>(robot: &RobotModel<N>) -> Vec<EntityPath> {
    let links = robot.links()[1..].iter().map(|link| link_path(&link.name));
    links.chain([EntityPath::from(MECHANISM_MOVING)]).collect()
}

/// An arrow as drawn: its tail and its vector.
type Arrow = (Vector3<f64>, Vector3<f64>);

/// The moving state of the scene at one instant.
#[derive(Clone, Debug)]
pub struct Frame {
    /// World poses of the [`moving_entities`].
    poses: Vec<Isometry3<f64>>,
    /// The [`ARROWS`], to scale; none before the first step.
    arrows: Option<[Arrow; 4]>,
    /// The arm's contact points and the forces on it there.
    pub contacts: Vec<(Vector3<f64>, Vector3<f64>)>,
}

impl Frame {
    /// The world as simulated (after the step of `sample`, with that step's forces and directions).
    pub fn capture<const N: usize>(world: &World<N>, robot: &RobotModel<N>, sample: Option<&StepSample<N>>) -> Self {
        let links = world.link_poses(&robot.tcp_offset);
        let tcp = links.tcp.translation.vector;
        // Drawn ending on the handle's surface: beyond the tool point lies the tool itself.
        let ending_at_handle = |vector: Vector3<f64>| {
            let end = tcp - vector.try_normalize(1e-12).unwrap_or_default() * HANDLE_RADIUS;
            (end - vector, vector)
        };
        Frame {
            poses: links.moving.iter().copied().chain([world.mechanism_pose()]).collect(),
            arrows: sample.map(|s| {
                [
                    s.f_est * FORCE_SCALE,
                    s.f_meas * FORCE_SCALE,
                    s.d * DIRECTION_LENGTH,
                    s.tangent * DIRECTION_LENGTH,
                ]
                .map(ending_at_handle)
            }),
            contacts: world.contact_points(),
        }
    }
}

/// The 3D frames not yet sent, column by column.
#[derive(Default)]
pub struct FrameBuffer {
    pose_times: TimeIndex,
    poses: Vec<Vec<Isometry3<f64>>>,
    arrow_times: TimeIndex,
    arrows: Vec<[Arrow; 4]>,
}

impl FrameBuffer {
    pub fn push(&mut self, t: f64, step: u64, frame: &Frame) {
        self.pose_times.push(t, step);
        self.poses.push(frame.poses.clone());
        if let Some(arrows) = frame.arrows {
            self.arrow_times.push(t, step);
            self.arrows.push(arrows);
        }
    }

    pub fn len(&self) -> usize {
        self.poses.len()
    }

    /// Sends the buffered frames; `moving` are the [`moving_entities`].
    pub fn send(&mut self, stream: &RecordingStream, moving: &[EntityPath]) -> RecordingStreamResult<()> {
        if !self.poses.is_empty() {
            let times = self.pose_times.take_columns();
            for (i, path) in moving.iter().enumerate() {
                let transforms = Transform3D::update_fields()
                    .with_many_translation(self.poses.iter().map(|p| f32x3(&p[i].translation.vector)))
                    .with_many_quaternion(self.poses.iter().map(|p| quaternion(&p[i].rotation)));
                stream.send_columns(path.clone(), times.clone(), transforms.columns_of_unit_batches()?)?;
            }
            self.poses.clear();
        }
        if !self.arrows.is_empty() {
            let times = self.arrow_times.take_columns();
            for (k, (path, ..)) in ARROWS.iter().enumerate() {
                let arrows = Arrows3D::update_fields()
                    .with_origins(self.arrows.iter().map(|a| f32x3(&a[k].0)))
                    .with_vectors(self.arrows.iter().map(|a| f32x3(&a[k].1)));
                stream.send_columns(*path, times.clone(), arrows.columns_of_unit_batches()?)?;
            }
            self.arrows.clear();
        }
        Ok(())
    }
}

/// The handle's path so far, thinned to points `PATH_SPACING` apart.
#[derive(Default)]
pub struct HandlePath {
    points: Vec<[f32; 3]>,
    last: Option<Vector3<f64>>,
    /// Whether points were added since it was last logged.
    grown: bool,
}

impl HandlePath {
    pub fn extend(&mut self, handle: Vector3<f64>) {
        if self.last.is_none_or(|last| (handle - last).norm() >= PATH_SPACING) {
            self.points.push(f32x3(&handle));
            self.last = Some(handle);
            self.grown = true;
        }
    }

    /// The newest point of the path.
    pub fn last(&self) -> Option<Vector3<f64>> {
        self.last
    }

    /// Logs the path at the stream's current time if it grew.
    pub fn log(&mut self, stream: &RecordingStream) -> RecordingStreamResult<()> {
        if !self.grown {
            return Ok(());
        }
        self.grown = false;
        stream.log(HANDLE_PATH, &LineStrips3D::new([self.points.as_slice()]))
    }
}
