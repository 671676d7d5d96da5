//! The arm as an immutable model and the algorithms that read it, as free
//! functions of (model, configuration): forward kinematics, the tool Jacobian,
//! gravity torques, the joint-space inertia's diagonal, inverse kinematics and
//! the choice of a start configuration. nalgebra only; the joint count is a const generic.

mod ik;
mod mesh;
mod model;
mod posture;
mod start;

pub use ik::{
    IkFailure, IkOptions, PoseIkFailure, PoseIkOptions, ToolTarget, rotation_between, solve_tool_pose,
    solve_tool_target,
};
pub use mesh::TriangleMesh;
pub use model::*;
pub use posture::{POSTURE_ZONE, PostureZone, manipulability, posture_direction};
pub use start::{StartCriteria, StartFailure, StartQuality, start_candidates, start_quality};
