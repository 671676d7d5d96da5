//! Robot descriptions as files: URDF (read with urdf-rs and checked element by
//! element), the mesh files it names (STL, OBJ, COLLADA via mesh-loader) and
//! `package://` paths. What it builds is a [`mechlab_kinematics`] model.

mod mesh;
mod package;
pub mod urdf;

pub use mesh::{MAX_MESH_BYTES, load_mesh, mesh_files, shape_files};
pub use package::{PackagePath, Unresolved, plain_path, resolve};
pub use urdf::{MAX_URDF_BYTES, UrdfKey, UrdfProblem, load_robot, robot_from_urdf, rotation_from_rpy};
