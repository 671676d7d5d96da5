//! Inputs read up to a stated size; what is not a regular file is named as what it is.

use std::fs::File;
use std::io::{self, Read};
use std::path::Path;

/// The largest scene file mechlab reads [bytes] (the bundled ones have about 2 kB).
pub const MAX_SCENE_BYTES: u64 = 1 << 20;

/// `n` bytes as the README states limits: "1 MiB".
fn mebibytes(n: u64) -> String {
    format!("{} MiB", n >> 20)
}

/// Reads a UTF-8 text file of at most `limit` bytes. A longer one, or one without
/// end (`/dev/zero`), is an error after reading `limit + 1` bytes.
pub fn read_capped(path: &Path, limit: u64) -> io::Result<String> {
    String::from_utf8(read_capped_bytes(path, limit)?)
        .map_err(|_| io::Error::new(io::ErrorKind::InvalidData, "not UTF-8 text"))
}

/// Reads a file of at most `limit` bytes, as [`read_capped`] does, without decoding it.
/// A named pipe or a socket is refused before it is opened (opening one waits for a writer).
pub fn read_capped_bytes(path: &Path, limit: u64) -> io::Result<Vec<u8>> {
    use std::os::unix::fs::FileTypeExt;
    if let Ok(kind) = std::fs::metadata(path).map(|m| m.file_type())
        && (kind.is_fifo() || kind.is_socket())
    {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, kind_name(kind)));
    }
    let mut bytes = Vec::new();
    File::open(path)?.take(limit + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > limit {
        return Err(io::Error::new(
            io::ErrorKind::InvalidData,
            format!("larger than the {} mechlab reads", mebibytes(limit)),
        ));
    }
    Ok(bytes)
}

/// What a file that is not a regular one is, for a message.
fn kind_name(kind: std::fs::FileType) -> &'static str {
    use std::os::unix::fs::FileTypeExt;
    if kind.is_dir() {
        "is a directory, not a file"
    } else if kind.is_fifo() {
        "is a named pipe (FIFO), not a regular file"
    } else if kind.is_socket() {
        "is a socket, not a regular file"
    } else if kind.is_char_device() {
        "is a character device, not a regular file"
    } else if kind.is_block_device() {
        "is a block device, not a regular file"
    } else {
        "is not a regular file"
    }
}

/// Why `path` is not a regular file that can be read (following symbolic links), if it is not:
/// missing, a dangling link, a link loop, a directory, a device, a pipe.
pub fn regular_file_problem(path: &Path) -> Option<String> {
    match std::fs::metadata(path) {
        Ok(m) if m.is_file() => None,
        Ok(m) => Some(kind_name(m.file_type()).to_string()),
        Err(e) => Some(match std::fs::symlink_metadata(path) {
            Ok(link) if link.file_type().is_symlink() => match std::fs::read_link(path) {
                Ok(to) if e.kind() == io::ErrorKind::NotFound => {
                    format!(
                        "is a dangling symbolic link (to {}, which does not exist)",
                        to.display()
                    )
                }
                _ if e.raw_os_error() == Some(libc::ELOOP) => "is a loop of symbolic links".to_string(),
                _ => format!("cannot be followed: {e}"),
            },
            _ if e.kind() == io::ErrorKind::NotFound => "no such file".to_string(),
            _ => format!("cannot be read: {e}"),
        }),
    }
}
