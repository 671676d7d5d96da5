//! Input errors: what a user wrote that mechlab cannot use.

use std::path::Path;

/// A problem with user input, reported as `<file>: <key>: <reason>`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{file}: {key}: {reason}")]
pub struct InputError {
    /// The file the input came from (as the user named it).
    pub file: String,
    /// The key at fault, dotted (`mechanism.axis`), or where in the file.
    pub key: String,
    pub reason: String,
}

impl InputError {
    pub fn new(file: &Path, key: impl Into<String>, reason: impl Into<String>) -> Self {
        InputError {
            file: file.display().to_string(),
            key: key.into(),
            reason: reason.into(),
        }
    }
}
