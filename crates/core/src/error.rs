//! One error type for everything a user can hand the program: files, scene files and
//! settings. Every message names the file (where there is one) and the offending field.

use std::path::{Path, PathBuf};

/// A user-facing error. `Display` gives a complete sentence naming the file and field.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be read at all (missing, permissions, I/O).
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The file was read but its contents are wrong: `field` says where, `message` what.
    #[error("{}: {field}: {message}", path.display())]
    Format {
        path: PathBuf,
        field: String,
        message: String,
    },
    /// A value that is not tied to a file (a command-line option, a built-in scene).
    #[error("{field}: {message}")]
    Invalid { field: String, message: String },
}

/// Result with the crate's error.
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// A format error for `path` at `field`.
    pub fn format(path: &Path, field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Format {
            path: path.to_path_buf(),
            field: field.into(),
            message: message.into(),
        }
    }

    /// An I/O error while reading `path`.
    pub fn io(path: &Path, source: std::io::Error) -> Self {
        Error::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    /// An invalid value that is not tied to a file.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }

    /// Re-attributes an `Invalid` error to a file, prefixing its field with `prefix`.
    pub fn in_file(self, path: &Path, prefix: &str) -> Self {
        match self {
            Error::Invalid { field, message } => Error::Format {
                path: path.to_path_buf(),
                field: if prefix.is_empty() {
                    field
                } else {
                    format!("{prefix}.{field}")
                },
                message,
            },
            other => other,
        }
    }
}
