//! The arm: its immutable model (from URDF, with its mesh files), kinematics,
//! dynamics terms and inverse kinematics. nalgebra only (and mesh-loader, a parser).

mod ik;
mod mesh;
mod model;
mod package;
mod start;
pub(crate) mod urdf;

pub use ik::{IkFailure, IkOptions, ToolTarget, rotation_between, solve_tool_target};
pub use mesh::{MAX_MESH_BYTES, TriangleMesh, load_mesh, mesh_files, shape_files};
pub use model::*;
pub use package::{PackagePath, Unresolved, plain_path, resolve};
pub use start::{StartCriteria, StartFailure, StartQuality, start_candidates, start_quality};
pub use urdf::{MAX_URDF_BYTES, UrdfKey, UrdfProblem, load_robot, robot_from_urdf, rotation_from_rpy};
