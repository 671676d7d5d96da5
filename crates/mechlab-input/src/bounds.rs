//! The bounds every number a user gives must keep, wherever it is given
//! (scene file, robot URDF, object URDF, mesh file).

/// Positions (handle, hinge, robot base, range ends) lie within this of the origin
/// [m]: there f32, in which the physics engine computes, still resolves 8 um.
pub const MAX_POSITION: f64 = 100.0;
/// Angles (`robot.base_rpy`, `robot.initial_q`) lie within one turn of zero [rad].
pub const MAX_ANGLE: f64 = std::f64::consts::TAU;
/// `mechanism.mass` [kg]: below 1 g or above 10 t the engine's f32 mass ratios lose meaning.
pub const MASS_RANGE: (f64, f64) = (1e-3, 1e4);
/// `mechanism.inertia` at most [kg m^2].
pub const MAX_INERTIA: f64 = 1e9;
/// Friction, damping, spring, latch release, grasp stiffness and damping at most
/// (in their units): far beyond any household mechanism, well inside f32.
pub const MAX_MAGNITUDE: f64 = 1e6;
