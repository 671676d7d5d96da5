//! The arm: its model and algorithms ([`mechlab_kinematics`]) and its description
//! files ([`mechlab_robot`]), under one name.

pub use mechlab_kinematics::*;
pub use mechlab_robot::*;
