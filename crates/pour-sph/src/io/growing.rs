//! Index files that grow by entries as frames come (`.pvd`, `.series`, CSV): a head, the
//! entries so far with a separator between them, and a closing tail.
//!
//! Rewriting a whole index at every frame writes O(n²) bytes over a run of n frames
//! (10⁴ frames of a `.pvd`: about 5 GB). Here the file is created once, atomically
//! ([`super::write_atomic`]), and each append writes the new entries followed by the
//! tail over the old tail, in one write at its end, then syncs as the atomic writes do:
//! the bytes before the old tail never change, and after each append the file is a
//! whole document (the old one if the process dies before the write).

use crate::{Error, Result};
use std::fs::File;
use std::io::{Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// An open index file; see the module documentation.
#[derive(Debug)]
pub struct GrowingFile {
    path: PathBuf,
    file: File,
    /// Where the tail starts (bytes).
    tail_at: u64,
    tail: String,
    separator: String,
    entries: usize,
}

impl GrowingFile {
    /// Creates `path` holding `head`, `entries` (with `separator` between them) and
    /// `tail`, atomically, and keeps it open for [`Self::append`].
    pub fn create(
        path: &Path,
        head: &str,
        entries: &[String],
        separator: &str,
        tail: &str,
    ) -> Result<Self> {
        let body = entries.join(separator);
        super::write_atomic(path, |w| {
            w.write_all(head.as_bytes())?;
            w.write_all(body.as_bytes())?;
            w.write_all(tail.as_bytes())
        })?;
        let file = File::options()
            .write(true)
            .open(path)
            .map_err(|e| Error::io(path, e))?;
        Ok(Self {
            path: path.to_path_buf(),
            file,
            tail_at: (head.len() + body.len()) as u64,
            tail: tail.to_string(),
            separator: separator.to_string(),
            entries: entries.len(),
        })
    }

    /// Appends `entries` (one frame's) before the tail, in one write.
    pub fn append(&mut self, entries: &[String]) -> Result<()> {
        if entries.is_empty() {
            return Ok(());
        }
        let mut text = String::new();
        for e in entries {
            if self.entries > 0 {
                text += &self.separator;
            }
            text += e;
            self.entries += 1;
        }
        let grown = text.len() as u64;
        text += &self.tail;
        // Longer than the old tail, so nothing of it is left behind.
        let result = (|| {
            self.file.seek(SeekFrom::Start(self.tail_at))?;
            self.file.write_all(text.as_bytes())?;
            self.file.sync_data()
        })();
        result.map_err(|e| Error::io(&self.path, e))?;
        self.tail_at += grown;
        Ok(())
    }

    /// Entries in the file.
    pub fn len(&self) -> usize {
        self.entries
    }

    /// Whether it holds no entry.
    pub fn is_empty(&self) -> bool {
        self.entries == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_append_leaves_the_whole_document() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.json");
        let mut f = GrowingFile::create(&path, "[", &["1".into()], ", ", "]\n").unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[1]\n");
        f.append(&["2".into(), "3".into()]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[1, 2, 3]\n");
        f.append(&[]).unwrap();
        f.append(&["4".into()]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[1, 2, 3, 4]\n");
        assert_eq!(f.len(), 4);
        // An append writes only past the old tail: what is before it is not written
        // again (a byte changed there stays changed), so n frames cost O(n) bytes.
        let mut bytes = std::fs::read(&path).unwrap();
        bytes[1] = b'9';
        std::fs::write(&path, &bytes).unwrap();
        f.append(&["5".into()]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[9, 2, 3, 4, 5]\n");
        // Created empty: no separator before the first entry.
        let mut g = GrowingFile::create(&path, "[", &[], ", ", "]").unwrap();
        assert!(g.is_empty());
        g.append(&["7".into()]).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "[7]");
    }
}
