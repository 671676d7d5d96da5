//! What users give mechlab, and what it says when it cannot use it: files read
//! up to a stated size, and input errors in the form `<file>: <key>: <reason>`.
//! The lowest layer: std and libc only.

pub mod bounds;
mod error;
pub mod names;
mod read;

pub use error::{InputError, escaped, rounded, shown};
pub use read::{MAX_SCENE_BYTES, read_capped, read_capped_bytes, regular_file_problem};
