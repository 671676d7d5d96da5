//! mechlab: a simulated KUKA LWR 4+ under joint-impedance control opening
//! unknown constrained mechanisms (Lutscher & Cheng, hierarchical task
//! specification for indirect-force-controlled robots).

pub mod commands;
pub use mechlab_control as control;
pub use mechlab_input as error;
pub mod exit;
pub mod files;
pub mod interrupt;
pub use mechlab_random as random;
pub mod record;
pub use mechlab_robot as robot;
pub mod run;
pub use mechlab_scene as scene;
pub use mechlab_scene::{reach, setup, with_setup};
pub use mechlab_sim as sim;
pub mod study;
pub mod trace;
