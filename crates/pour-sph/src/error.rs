//! The library's error type. The library never exits the process and never panics on
//! user input: every failure comes back as an [`Error`].

use std::path::PathBuf;

/// Everything that can go wrong in the library.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A scene or input value is wrong: which file, which field, what was expected.
    #[error("{file}: field `{field}`: {message}")]
    InvalidInput {
        /// The file (or `<built-in NAME>`, `<command line>`).
        file: String,
        /// The field's dotted path, e.g. `vessel.radius_m`.
        field: String,
        /// What is wrong and what is expected.
        message: String,
    },
    /// A file could not be parsed.
    #[error("{file}: {message}")]
    Parse {
        /// The file.
        file: String,
        /// What the parser said.
        message: String,
    },
    /// Reading or writing a file failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    /// The simulation's state became non-finite or left every bound.
    #[error("simulation stopped at step {step} (t = {time_s:.4} s): {message}")]
    Diverged {
        /// The step at which it was detected.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// What was found.
        message: String,
    },
}

/// `Result` with the library's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }

    /// An [`Error::InvalidInput`].
    pub fn invalid(
        file: impl Into<String>,
        field: impl Into<String>,
        message: impl Into<String>,
    ) -> Self {
        Error::InvalidInput {
            file: file.into(),
            field: field.into(),
            message: message.into(),
        }
    }
}
