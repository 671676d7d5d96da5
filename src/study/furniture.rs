//! The furniture `mechlab generate` places around a mechanism beyond its own frame
//! (`mechanism.frame`, on by default, gives every drawer, sliding door and door its
//! carcass): a wall beside half the doors hinged at a side. Drawn from a stream of
//! its own, so that the mechanism and its placements are those drawn without it.
//!
//! The wall's law: with probability [`WALL_CHANCE`], a board [`WALL_THICKNESS`]
//! thick, square to the door's front, on its hinge side, its face U(0.05, 0.3) m
//! beyond the hinge line; it reaches from the back of the carcass
//! ([`DOOR_DEPTH`] behind the front) to U(0.2, 0.6) m in front of it, and
//! [`WALL_HEIGHT`] high, centred on the handle's height.

use std::fmt::Write as _;

use nalgebra::Vector3;

use crate::random::{Random, SplitMix64};
use crate::scene::furniture::DOOR_DEPTH;

/// Share of side-hinged doors that get a wall.
pub const WALL_CHANCE: f64 = 0.5;
pub const WALL_THICKNESS: f64 = 0.05;
pub const WALL_HEIGHT: f64 = 1.0;

/// The furniture's own random stream for scene `index` of `seed`.
pub fn stream(seed: u64, index: usize) -> SplitMix64 {
    SplitMix64::stream(!seed, index as u64)
}

/// The `[[environment]]` text of a door hinged at `hinge` with its handle at `handle`,
/// its front facing `normal` (horizontal, towards the arm) and its hinge side `side`
/// (horizontal, from the handle towards the hinge); empty when it draws no wall.
pub fn side_wall(
    rng: &mut SplitMix64,
    handle: &Vector3<f64>,
    hinge: &Vector3<f64>,
    normal: &Vector3<f64>,
    side: &Vector3<f64>,
) -> String {
    if !rng.chance(WALL_CHANCE) {
        return String::new();
    }
    let gap = rng.uniform(0.05, 0.3);
    let reach = rng.uniform(0.2, 0.6);
    let beside = side.dot(&(hinge - handle)) + gap + 0.5 * WALL_THICKNESS;
    let along = 0.5 * (reach - DOOR_DEPTH);
    let mut center = handle + side * beside + normal * along;
    center.z = handle.z;
    let yaw = normal.y.atan2(normal.x);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "\n# A wall beside the hinge, {gap:.3} m beyond it, reaching {reach:.3} m in front of the door.\n\
         [[environment]]\nname = \"wall\"\nshape = \"box\"\nsize = [{:.4}, {WALL_THICKNESS:.3}, {WALL_HEIGHT:.3}]\n\
         position = [{:.4}, {:.4}, {:.4}]\nrpy = [0.0, 0.0, {yaw:.6}]",
        reach + DOOR_DEPTH,
        center.x,
        center.y,
        center.z
    );
    t
}
