//! Atomic file writes: a file is written under a temporary name in its folder and renamed
//! into place, so a reader never sees half a file and a failed run leaves none.

use crate::{Error, Result};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes `path` through `write`, atomically.
///
/// What is already at `path` decides how:
/// - nothing, or a regular file: a temporary file in the same folder, renamed over it;
/// - a symbolic link: the same, at the file it points to (made if it does not exist), so
///   the link stays a link;
/// - a device, a pipe or a socket (`/dev/null`, a FIFO), or any path under `/dev` or
///   `/proc` (`/dev/stdout`, which may be a redirected file): written in place, since a
///   rename would replace the device, or the file behind it, with a new one;
/// - a folder: refused.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    // A device path such as `/dev/stdout` may name a regular file (stdout redirected
    // to one): renamed over, that file would lose what else goes to it.
    if path.starts_with("/dev") || path.starts_with("/proc") {
        return write_in_place(path, write);
    }
    let target = match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => {
            return Err(Error::io(
                path,
                std::io::Error::other("is a folder, expected a file path"),
            ));
        }
        Ok(m) if !m.is_file() => return write_in_place(path, write),
        // Where the rename lands: through a link, at the file it names.
        Ok(_) => resolved(path),
        // Nothing there, or a link to nothing yet: the link's target is made.
        Err(_) => match std::fs::read_link(path) {
            Ok(to) => path.parent().map_or(to.clone(), |dir| dir.join(&to)),
            Err(_) => path.to_path_buf(),
        },
    };
    let name = target
        .file_name()
        .ok_or_else(|| Error::io(path, std::io::Error::other("not a file path")))?;
    // Hidden, in the same folder (so the rename stays on one file system), one per process.
    let tmp = target.with_file_name(format!(
        ".{}.partial-{}",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| {
        let file = std::fs::File::create(&tmp)?;
        let mut w = BufWriter::with_capacity(1 << 20, file);
        write(&mut w)?;
        w.flush()?;
        w.into_inner().map_err(|e| e.into_error())?.sync_data()?;
        std::fs::rename(&tmp, &target)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        Error::io(path, e)
    })
}

/// The file a path names, through symbolic links; the path itself when it is no link.
fn resolved(path: &Path) -> PathBuf {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => {
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        }
        _ => path.to_path_buf(),
    }
}

/// Writes to a file that is not a regular one (a device or a pipe) as it is.
fn write_in_place(
    path: &Path,
    write: impl FnOnce(&mut BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> Result<()> {
    (|| {
        let file = std::fs::OpenOptions::new().write(true).open(path)?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        write(&mut w)?;
        w.flush()
    })()
    .map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write_text(path: &Path, text: &str) -> Result<()> {
        write_atomic(path, |w| w.write_all(text.as_bytes()))
    }

    #[test]
    fn a_file_is_replaced_whole_and_no_temporary_is_left() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.txt");
        write_text(&path, "first").unwrap();
        write_text(&path, "second").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "second");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_folder_is_refused_and_kept() {
        let dir = tempfile::tempdir().unwrap();
        let err = write_text(dir.path(), "x").unwrap_err().to_string();
        assert!(err.contains("folder"), "{err}");
        assert!(dir.path().is_dir());
    }

    /// Written through a link, the link stays and the file it names gets the bytes.
    #[cfg(unix)]
    #[test]
    fn a_link_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("real.txt");
        let link = dir.path().join("link.txt");
        std::fs::write(&file, "old").unwrap();
        std::os::unix::fs::symlink(&file, &link).unwrap();
        write_text(&link, "new").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(std::fs::read_to_string(&file).unwrap(), "new");
    }

    /// A link to a file not made yet stays a link, and the file is made.
    #[cfg(unix)]
    #[test]
    fn a_link_to_nothing_yet_stays_a_link() {
        let dir = tempfile::tempdir().unwrap();
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink("later.txt", &link).unwrap();
        write_text(&link, "made").unwrap();
        assert!(
            std::fs::symlink_metadata(&link)
                .unwrap()
                .file_type()
                .is_symlink()
        );
        assert_eq!(
            std::fs::read_to_string(dir.path().join("later.txt")).unwrap(),
            "made"
        );
    }

    /// A pipe (as `/dev/null` or `/dev/stdout`, a file that is not a regular one) is
    /// written in place: renamed over, it would become a regular file and its reader
    /// would never hear a byte. The pipe is made in a temporary folder, not a device
    /// of the machine's, so a failure harms nothing.
    #[cfg(unix)]
    #[test]
    fn a_pipe_is_written_in_place() {
        use std::os::unix::fs::FileTypeExt;
        let dir = tempfile::tempdir().unwrap();
        let Some(fifo) = super::super::test_fifo(dir.path(), "pipe") else {
            return;
        };
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read_to_string(fifo).unwrap())
        };
        write_text(&fifo, "through the pipe").unwrap();
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
        assert_eq!(reader.join().unwrap(), "through the pipe");
    }
}
