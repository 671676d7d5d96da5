//! Robot and object descriptions as files: URDF (read with urdf-rs and checked element
//! by element), the mesh files it names (STL, OBJ, COLLADA via mesh-loader) and
//! `package://` paths. One walker of the URDF tree ([`tree`]) serves both the arm,
//! built into a [`mechlab_kinematics`] model, and articulated objects ([`object`]).

mod arm;
pub mod inertia;
mod mesh;
pub mod object;
mod package;
pub mod problems;
pub mod shapes;
pub mod tree;
mod values;

pub use arm::{ArmRequest, LoadedArm, MAX_URDF_BYTES, UrdfKey, UrdfProblem, arm_from_urdf, load_arm, robot_from_urdf};
/// The model and its algorithms, so that users of the arm need one crate.
pub use mechlab_kinematics::*;
pub use mesh::{MAX_MESH_BYTES, load_mesh, mesh_files, shape_files};
pub use package::{PackagePath, Unresolved, plain_path, resolve};
pub use tree::rotation_from_rpy;
