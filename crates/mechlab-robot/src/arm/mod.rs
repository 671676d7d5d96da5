//! Building a robot model ([`AnyRobot`]) from a URDF file with urdf-rs.
//!
//! The serial chain runs from the base link (by default the root) to the
//! tool-point link. Links joined by fixed joints, and joints the scene holds at a
//! value, are merged into one rigid body (mass properties combined), so the model
//! has exactly the moving revolute and continuous joints of the chain. Side
//! branches (fingers, the other arm) are locked and merged into the body they hang
//! from; the links above the base link join the fixed base. Mesh files are found by
//! [`crate::package`] and read by [`crate::mesh`].

mod bodies;
mod chain;
mod lock;

use std::path::Path;

use nalgebra::Isometry3;

use crate::problems::Problems;
use crate::shapes::MeshSource;
use crate::tree::{Tree, parse_urdf, read_urdf};
use crate::values::check_robot_values;
use mechlab_kinematics::{AnyRobot, RobotParts};

/// Which scene key a URDF problem belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UrdfKey {
    /// The file itself (`robot.urdf`).
    File,
    /// The tool-point link name (`robot.tcp_link`).
    TcpLink,
    /// The link the arm starts at (`robot.base_link`).
    BaseLink,
    /// The joints held at a value (`robot.locked_joints`).
    LockedJoints,
}

/// Why a URDF cannot be used.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct UrdfProblem {
    pub key: UrdfKey,
    pub reason: String,
}

fn problem(key: UrdfKey, reason: impl Into<String>) -> UrdfProblem {
    UrdfProblem {
        key,
        reason: reason.into(),
    }
}

/// A problem of the file itself.
fn in_file(reason: String) -> UrdfProblem {
    problem(UrdfKey::File, reason)
}

/// The largest URDF file mechlab reads [bytes] (16 MiB).
pub const MAX_URDF_BYTES: u64 = 16 << 20;

/// Which arm to cut out of a URDF, and where it stands.
#[derive(Clone, Copy, Debug)]
pub struct ArmRequest<'a> {
    /// The link of the tool point (`robot.tcp_link`).
    pub tcp_link: &'a str,
    /// The link the arm starts at (`robot.base_link`); `None`: the root above `tcp_link`.
    pub base_link: Option<&'a str>,
    /// Joints held at a value [rad or m] (`robot.locked_joints`).
    pub locked_joints: &'a [(String, f64)],
    /// The tool frame in the frame of `tcp_link` (`robot.tcp_offset`, `robot.tcp_rpy`);
    /// `None`: the link's own frame.
    pub tool: Option<Isometry3<f64>>,
    /// Pose of the base link's frame in the world.
    pub base: Isometry3<f64>,
}

impl<'a> ArmRequest<'a> {
    /// The chain from the root to `tcp_link` at `base`, nothing held, the tool at the link's origin.
    pub fn to_link(tcp_link: &'a str, base: Isometry3<f64>) -> Self {
        ArmRequest {
            tcp_link,
            base_link: None,
            locked_joints: &[],
            tool: None,
            base,
        }
    }
}

/// A robot model and what was changed to make it usable (each naming its link).
#[derive(Clone, Debug)]
pub struct LoadedArm {
    pub robot: AnyRobot,
    pub warnings: Vec<String>,
}

/// Reads `path` and extracts the arm `request` asks for; `package://` meshes are
/// looked for in `packages`, then in the folders above `path`.
pub fn load_arm(path: &Path, request: &ArmRequest, packages: &crate::PackagePath) -> Result<LoadedArm, UrdfProblem> {
    let urdf = read_urdf(path, MAX_URDF_BYTES).map_err(in_file)?;
    let meshes = MeshSource { urdf: path, packages };
    let named = |text: String| format!("{}: {text}", path.display());
    let loaded = build(&urdf, request, Some(&meshes)).map_err(|p| UrdfProblem {
        key: p.key,
        reason: named(p.reason),
    })?;
    Ok(LoadedArm {
        warnings: loaded.warnings.into_iter().map(named).collect(),
        ..loaded
    })
}

/// Extracts the arm `request` asks for from the text of a URDF (which may not use
/// meshes: without a file there is nowhere to look for them).
pub fn arm_from_urdf(text: &str, request: &ArmRequest) -> Result<LoadedArm, UrdfProblem> {
    let urdf = parse_urdf(Path::new("the URDF text"), text).map_err(in_file)?;
    build(&urdf, request, None)
}

/// The chain from the root of a URDF text to `tcp_link`, placed at `base`.
pub fn robot_from_urdf(text: &str, tcp_link: &str, base: Isometry3<f64>) -> Result<AnyRobot, UrdfProblem> {
    arm_from_urdf(text, &ArmRequest::to_link(tcp_link, base)).map(|loaded| loaded.robot)
}

fn build(urdf: &urdf_rs::Robot, request: &ArmRequest, meshes: Option<&MeshSource>) -> Result<LoadedArm, UrdfProblem> {
    check_robot_values(urdf).map_err(in_file)?;
    let tree = Tree::new(urdf).map_err(in_file)?;
    let chain = chain::select(&tree, request)?;
    let locks = lock::Locks::new(&tree, request.locked_joints)?;
    chain.check(&locks)?;
    let mut problems = Problems::default();
    let (mut placement, joints) = chain.place(&locks, &mut problems);
    let mut mimics = lock::Mimics::new(&tree, &chain, &locks);
    lock::place_above(&tree, &chain, &mut placement, &mut mimics, &mut problems);
    lock::place_branches(&tree, &mut placement, &mut mimics, &mut problems);
    let (links, warnings) = bodies::bodies(urdf, &placement, &chain.body_names(&locks), meshes, &mut problems);
    problems.into_result().map_err(in_file)?;
    let frame = placement.frame_of[chain.tcp];
    Ok(LoadedArm {
        robot: AnyRobot::new(RobotParts {
            name: urdf.name.clone(),
            base: request.base,
            links,
            joints,
            tcp_link: request.tcp_link.to_string(),
            tcp_offset: request.tool.map_or(frame, |tool| frame * tool),
        })
        .expect("Chain::check allows only supported joint counts"),
        warnings,
    })
}
