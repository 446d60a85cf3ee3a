//! Reading and writing files: particle frames (VTU, PLY, BGEO), meshes (VTU, PLY, OBJ),
//! time collections (PVD, `.series`), point files of other programs, atomic writes and
//! index files that grow by a frame's entries.

pub mod atomic;
pub mod bgeo;
pub mod frame;
pub mod growing;
pub mod mesh_io;
pub mod ply;
pub mod points_in;
mod scalar;
pub mod vtu;

pub use atomic::write_atomic;
pub use frame::{ParticleFormat, ParticleFrame, read_particle_frame, write_particle_frame};
pub use growing::GrowingFile;

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;

/// The largest input file read (bytes): 4 GiB, far above any particle file this
/// program writes (10⁷ particles are 0.4 GB of PLY), so that a device such as
/// `/dev/zero` or a runaway file is refused instead of filling the memory.
pub const MAX_INPUT_BYTES: u64 = 4 << 30;

/// Reads `path` whole, refusing files larger than [`MAX_INPUT_BYTES`] (checked while
/// reading, so devices and growing files are caught too).
pub fn read_limited(path: &Path) -> Result<Vec<u8>> {
    read_limited_to(path, MAX_INPUT_BYTES)
}

/// Reads `path` whole, refusing more than `limit` bytes, and anything that is not a
/// regular file (a device such as `/dev/zero` never ends; a folder is not an input).
pub fn read_limited_to(path: &Path, limit: u64) -> Result<Vec<u8>> {
    // What the path names is checked before it is opened: opening a pipe (a FIFO) for
    // reading waits for a writer, possibly for ever.
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    let refuse = |message: String| Error::Parse {
        file: path.display().to_string(),
        message,
    };
    if !meta.is_file() {
        return Err(refuse(if meta.is_dir() {
            "is a folder, not a file".into()
        } else {
            "is not a regular file (a device or a pipe): not read".into()
        }));
    }
    if meta.len() > limit {
        return Err(refuse(format!(
            "{} bytes, more than the {limit} read at most: not read",
            meta.len()
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    file.take(limit + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(Error::Parse {
            file: path.display().to_string(),
            message: format!("larger than {limit} bytes: not read (is it a particle file?)"),
        });
    }
    Ok(bytes)
}

/// A FIFO named `name` made in `dir` for a test, or `None` where `mkfifo` is missing.
#[cfg(all(test, unix))]
pub(crate) fn test_fifo(dir: &Path, name: &str) -> Option<std::path::PathBuf> {
    let fifo = dir.join(name);
    let made = std::process::Command::new("mkfifo").arg(&fifo).status();
    if made.is_ok_and(|s| s.success()) {
        Some(fifo)
    } else {
        eprintln!("no mkfifo here: skipped");
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A pipe is refused at once: opened, it would wait for a writer for ever.
    #[cfg(unix)]
    #[test]
    fn a_pipe_is_refused_without_waiting_for_it() {
        let dir = tempfile::tempdir().unwrap();
        let Some(fifo) = test_fifo(dir.path(), "scene.toml") else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(read_limited(&fifo).map(|_| ()).map_err(|e| e.to_string()));
        });
        let outcome = rx
            .recv_timeout(std::time::Duration::from_secs(10))
            .expect("reading a pipe returned within 10 s");
        let e = outcome.unwrap_err();
        assert!(e.contains("not a regular file"), "{e}");
    }

    #[test]
    fn devices_folders_and_oversized_files_are_refused_without_reading_them() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_limited(dir.path()).unwrap_err().to_string();
        assert!(e.contains("folder"), "{e}");
        if Path::new("/dev/zero").exists() {
            let e = read_limited(Path::new("/dev/zero"))
                .unwrap_err()
                .to_string();
            assert!(e.contains("/dev/zero") && e.contains("regular"), "{e}");
        }
        let big = dir.path().join("big.ply");
        std::fs::write(&big, vec![b'x'; 100]).unwrap();
        let e = read_limited_to(&big, 99).unwrap_err().to_string();
        assert!(e.contains("big.ply") && e.contains("100 bytes"), "{e}");
        assert_eq!(read_limited_to(&big, 100).unwrap().len(), 100);
    }
}
