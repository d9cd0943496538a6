//! One error type for the library. Every variant that concerns a file names it, so the CLI
//! can print a single line that says which file and what is wrong with it.

use std::path::PathBuf;

/// Everything that can go wrong in lightwarp.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be opened, read or written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        source: std::io::Error,
    },
    /// A file was read but its content is unusable.
    #[error("{}: {message}", path.display())]
    Input {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// An argument or parameter is out of range or inconsistent.
    #[error("{0}")]
    Invalid(String),
    /// No GPU adapter could be found, or a device could not be created.
    #[error("{0}")]
    Gpu(String),
    /// A batch ran, and some of its jobs failed (each was reported).
    #[error("{failed} of {total} jobs failed")]
    JobsFailed {
        /// How many failed.
        failed: usize,
        /// How many ran.
        total: usize,
    },
}

impl Error {
    /// An [`Error::Input`] for `path`.
    pub fn input(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Input { path: path.into(), message: message.into() }
    }

    /// The process exit code for this error: 1 when a batch lost jobs, 2 for usage, input
    /// and device errors.
    pub fn exit_code(&self) -> u8 {
        match self {
            Error::JobsFailed { .. } => 1,
            _ => 2,
        }
    }

    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io { path: path.into(), source }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
