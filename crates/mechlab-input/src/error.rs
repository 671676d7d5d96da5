//! Input errors: what a user wrote that mechlab cannot use.

use std::fmt;
use std::path::Path;

/// A problem with user input, reported as `<file>: <key>: <reason>` on one line.
#[derive(Clone, Debug, PartialEq, Eq)]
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

/// A number for a message: as written for ordinary magnitudes, in exponent form
/// for tiny and huge ones (`1e308`, not 309 digits).
pub fn shown(x: f64) -> String {
    if x == 0.0 || (1e-5..1e16).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// A measured number for a message with `digits` decimals, in exponent form when huge.
pub fn rounded(x: f64, digits: usize) -> String {
    if x.abs() < 1e6 {
        format!("{x:.digits$}")
    } else {
        format!("{x:.digits$e}")
    }
}

/// Text with its control characters escaped (`\n`, `\u{1b}`), so that what a user
/// wrote cannot break a message's line or drive the terminal.
pub fn escaped(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_control() {
                c.escape_debug().to_string()
            } else {
                c.to_string()
            }
        })
        .collect()
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}: {}: {}",
            escaped(&self.file),
            escaped(&self.key),
            escaped(&self.reason)
        )
    }
}

impl std::error::Error for InputError {}
