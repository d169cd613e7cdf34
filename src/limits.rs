//! Limits that protect the machine: an input whose loading would need more
//! host memory than the machine has available fails before it is read,
//! with the figures, instead of the OS killing the process part-way.

use std::path::Path;

use crate::error::{Error, Result};

/// Host bytes a render needs per byte of a mesh or scene file, a lower
/// bound: the 871k-triangle dragon's 33 MB OBJ peaks at 629 MB (19x) in
/// `caustica bench-rays` (parsed vertices and indices, placed triangles,
/// the BVH build's records, the device's copies on lavapipe), so a file
/// refused by this bound could not have rendered.
pub const BYTES_PER_FILE_BYTE: u64 = 16;

/// Bytes of memory available to new allocations (Linux's MemAvailable);
/// `None` where it cannot be read (no check then).
pub fn available_memory() -> Option<u64> {
    let info = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kib: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024)
}

/// Fails when loading `path` would need more memory than is available
/// (its size times [`BYTES_PER_FILE_BYTE`]).
pub fn check_file(path: &Path) -> Result<()> {
    let Ok(meta) = std::fs::metadata(path) else {
        // The loader reports a missing or unreadable file itself.
        return Ok(());
    };
    check_available(path, "the file is", meta.len())
}

/// The same for `len` bytes of mesh data that a compressed file holds (a
/// Mitsuba `serialized` shape), before they are unpacked.
pub fn check_unpacked(path: &Path, len: u64) -> Result<()> {
    check_available(path, "its mesh data unpacks to", len)
}

/// [`check_size`] against the memory available now (no check where it
/// cannot be read).
fn check_available(path: &Path, what: &str, len: u64) -> Result<()> {
    match available_memory() {
        Some(available) => check_size(path, what, len, available),
        None => Ok(()),
    }
}

fn check_size(path: &Path, what: &str, len: u64, available: u64) -> Result<()> {
    let needed = len.saturating_mul(BYTES_PER_FILE_BYTE);
    if needed > available {
        return Err(Error::Parse {
            path: path.to_owned(),
            message: format!(
                "{what} {len} bytes; rendering it needs at least {needed} bytes of memory ({BYTES_PER_FILE_BYTE} per byte of file), more than the {available} bytes this machine has available"
            ),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_too_large_for_the_memory_is_refused_with_the_figures() {
        let p = Path::new("huge.obj");
        let e = check_size(p, "the file is", 100 << 30, 24 << 30)
            .unwrap_err()
            .to_string();
        assert!(e.contains("huge.obj") && e.contains("107374182400 bytes"), "{e}");
        assert!(check_size(p, "the file is", 1 << 20, 24 << 30).is_ok());
        assert!(available_memory().is_some_and(|m| m > 0));
    }
}
