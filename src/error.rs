//! One error type for the library. Input errors (bad scene, bad option, bad
//! output path) are told apart from device and I/O failures so the CLI can map
//! them to exit code 2, and every message names the file, key or line at fault.

use std::path::PathBuf;

/// Everything that can go wrong between a scene file and an image on disk.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read (missing scene, unreadable OBJ, ...).
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The scene file is not valid TOML or does not match the schema
    /// (unknown key, wrong type). The message carries line and column.
    #[error("{}: {message}", path.display())]
    Parse { path: PathBuf, message: String },
    /// A value is well-typed but not allowed (negative radius, NaN, ...).
    #[error("{}{}: {key}: {message}", origin, line.map(|l| format!(":{l}")).unwrap_or_default())]
    Invalid {
        /// The file (or "command line") the value came from.
        origin: String,
        /// 1-based line of the table holding the value, when known.
        line: Option<usize>,
        /// Dotted key path, e.g. `sphere[2].radius`.
        key: String,
        message: String,
    },
    /// An output file could not be written; nothing is left at its path.
    #[error("{}: cannot write: {message}", path.display())]
    Write { path: PathBuf, message: String },
    /// A render state file (checkpoint, part of a split render) is
    /// unreadable, corrupt, of another format version, or does not belong
    /// with the scene, options or other parts it is used with.
    #[error("{}: {message}", path.display())]
    State { path: PathBuf, message: String },
    /// No usable GPU adapter (most often: no Vulkan driver installed).
    #[error("{0}")]
    NoAdapter(String),
    /// The scene does not fit the device (buffer size over a limit, ...).
    #[error("{0}")]
    DeviceLimit(String),
    /// The device failed while rendering (lost device, validation error).
    #[error("GPU error: {0}")]
    Gpu(String),
}

impl Error {
    /// True for errors caused by what the user gave us (exit code 2).
    pub fn is_input_error(&self) -> bool {
        matches!(
            self,
            Error::Read { .. }
                | Error::Parse { .. }
                | Error::Invalid { .. }
                | Error::Write { .. }
                | Error::State { .. }
        )
    }

    /// Shorthand for an [`Error::Invalid`] without a line number.
    pub fn invalid(origin: impl Into<String>, key: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            origin: origin.into(),
            line: None,
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Library-wide result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
