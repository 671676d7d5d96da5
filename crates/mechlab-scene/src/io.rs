//! Scene files as text and as parsed TOML tables.

use std::path::Path;

use toml::Table;

use mechlab_input::InputError;
use mechlab_input::{MAX_SCENE_BYTES, read_capped};

/// Reads and parses a scene file without validating it.
pub fn read_table(path: &Path) -> Result<Table, InputError> {
    parse_toml(path, &read_text(path)?)
}

/// Reads a scene file's text (at most [`MAX_SCENE_BYTES`]).
pub fn read_text(path: &Path) -> Result<String, InputError> {
    read_capped(path, MAX_SCENE_BYTES).map_err(|e| InputError::new(path, "file", format!("cannot read: {e}")))
}

/// Parses TOML text; a syntax error names the line and column.
pub fn parse_toml(path: &Path, text: &str) -> Result<Table, InputError> {
    text.parse::<Table>().map_err(|e| {
        let place = e
            .span()
            .map(|span| {
                let before = &text[..span.start.min(text.len())];
                let line = before.matches('\n').count() + 1;
                let column = before.len() - before.rfind('\n').map_or(0, |i| i + 1) + 1;
                format!("line {line}, column {column}")
            })
            .unwrap_or_else(|| "toml".to_string());
        InputError::new(path, place, format!("invalid TOML: {}", e.message().trim()))
    })
}
