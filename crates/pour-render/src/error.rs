//! The renderer's error type: every failure names the file it concerns.

use std::path::PathBuf;

/// Everything that can go wrong while rendering or writing pictures.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a file failed.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        error: std::io::Error,
    },
    /// Encoding a PNG failed.
    #[error("{path}: PNG encoding failed: {message}")]
    Png {
        /// The file being written.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
    /// Encoding or decoding a GIF failed.
    #[error("{path}: GIF encoding failed: {message}")]
    Gif {
        /// The file being written.
        path: PathBuf,
        /// What the encoder said.
        message: String,
    },
    /// `ffmpeg` ran but did not succeed.
    #[error("{path}: ffmpeg failed: {message}")]
    Ffmpeg {
        /// The video being written.
        path: PathBuf,
        /// Exit status and the tail of its error output.
        message: String,
    },
    /// An argument is outside what the renderer can do (e.g. an image too large for GIF).
    #[error("{what}: {message}")]
    InvalidArgument {
        /// The argument.
        what: String,
        /// What is wrong and what is expected.
        message: String,
    },
}

/// `Result` with the renderer's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// An [`Error::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            path: path.into(),
            error: source,
        }
    }
}
