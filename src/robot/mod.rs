//! The arm: its immutable model (from URDF), kinematics, dynamics terms and
//! inverse kinematics. nalgebra only.

mod ik;
mod model;
pub(crate) mod urdf;

pub use ik::{IkFailure, IkOptions, ToolTarget, rotation_between, solve_tool_target};
pub use model::*;
pub use urdf::{UrdfKey, UrdfProblem, load_robot, robot_from_urdf, rotation_from_rpy};
