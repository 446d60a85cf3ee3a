//! A run's output folder, owned by one process at a time, with a manifest that says
//! what the run wrote and how far it got, so that nothing is lost or mixed.
//!
//! - **Lock.** `.pour.lock` in the folder is locked (an OS file lock, released when the
//!   process ends, even by `kill -9`) by every command that writes there; a second one
//!   is refused with a message.
//! - **Manifest.** `pour-run.json` is written before the first frame (state `running`),
//!   after every frame (the files written so far, the frames done, the last
//!   checkpoint), and last (state `complete`, `interrupted` or `failed`, with the
//!   message). A manifest that says `running` in a folder nobody holds the lock of is a
//!   run that was killed: `pour render` and the next run treat it as interrupted.
//! - **Only our files are removed.** A new run removes the files the previous run's
//!   manifest lists, and nothing else; leftover partial files of a killed writer
//!   (`.NAME.partial-PID`, `NAME.partial`, `.pour-render-PID/`) are cleaned.

use anyhow::{Context, Result, bail};
use pour_sph::scene::Scene;
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fs::File;
use std::path::{Component, Path, PathBuf};

/// The manifest's file name.
pub const MANIFEST: &str = "pour-run.json";
/// The checkpoint's file name.
pub const CHECKPOINT: &str = "checkpoint.bin";
const LOCK: &str = ".pour.lock";

/// How far a run got.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunState {
    /// Writing (or killed while writing, if nobody holds the lock).
    Running,
    /// Every frame and the summary are written.
    Complete,
    /// Stopped by Ctrl-C or killed; `pour run --resume` continues it.
    Interrupted,
    /// Stopped by an error (the message says which).
    Failed,
}

/// What a run folder holds: `pour-run.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// The program and its version.
    pub program: String,
    /// How far the run got.
    pub state: RunState,
    /// Why it stopped, if it did not complete.
    pub message: Option<String>,
    /// The scene as run.
    pub scene: Scene,
    /// `--formats` of the run.
    pub formats: Vec<String>,
    /// Whether the run reconstructs surfaces (not `--no-surface`).
    #[serde(default = "yes")]
    pub surface: bool,
    /// Whether the run renders pictures (not `--no-render`).
    #[serde(default = "yes")]
    pub render: bool,
    /// What its pictures show (`--view`).
    #[serde(default)]
    pub view: String,
    /// Frames the run is to write (frame 0 included).
    pub frames_planned: usize,
    /// Frames written completely (frames `0..frames_written`).
    pub frames_written: usize,
    /// The frame of the last checkpoint (`checkpoint.bin`), if any.
    pub checkpoint_frame: Option<usize>,
    /// Every file the run wrote, relative to the folder.
    pub files: BTreeSet<String>,
}

fn yes() -> bool {
    true
}

/// What a run writes besides its particles: `--no-surface`, `--no-render`, `--view`.
#[derive(Clone, Debug)]
pub struct Outputs {
    /// Surfaces on.
    pub surface: bool,
    /// Pictures on.
    pub render: bool,
    /// The view's name.
    pub view: String,
}

/// A run folder, locked by this process.
pub struct RunFolder {
    dir: PathBuf,
    _lock: File,
    /// The manifest as it stands.
    pub manifest: Manifest,
}

/// Locks `dir` (made if missing) through its `.pour.lock`; also says whether this call
/// made the lock file, so that a run refused before it writes can take it away again.
fn lock(dir: &Path) -> Result<(File, bool)> {
    std::fs::create_dir_all(dir)
        .with_context(|| format!("cannot create the output folder {}", dir.display()))?;
    let path = dir.join(LOCK);
    let made = !path.exists();
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .with_context(|| format!("cannot create {}", path.display()))?;
    match file.try_lock() {
        Ok(()) => Ok((file, made)),
        Err(std::fs::TryLockError::WouldBlock) => bail!(
            "{}: another pour command is writing into this folder; wait for it, or choose another --out",
            dir.display()
        ),
        Err(std::fs::TryLockError::Error(e)) => {
            Err(e).with_context(|| format!("cannot lock {}", path.display()))
        }
    }
}

/// Whether `rel` is a plain relative path inside the folder (no `..`, not absolute).
fn inside(rel: &str) -> bool {
    let p = Path::new(rel);
    !rel.is_empty() && p.components().all(|c| matches!(c, Component::Normal(_)))
}

/// Removes leftovers of writers that were killed: hidden `.NAME.partial-PID` files,
/// `NAME.partial` files and `.pour-render-PID` staging folders, in the folder and its
/// output subfolders. Safe because the caller holds the lock.
fn clean_partials(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    for sub in [".", "particles", "surface", "solids", "render"] {
        let folder = dir.join(sub);
        let Ok(entries) = std::fs::read_dir(&folder) else {
            continue;
        };
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let path = entry.path();
            let partial =
                (name.starts_with('.') && name.contains(".partial-")) || name.ends_with(".partial");
            if partial && path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("cannot remove {}", path.display()))?;
                removed += 1;
            } else if sub == "." && name.starts_with(".pour-render-") && path.is_dir() {
                std::fs::remove_dir_all(&path)
                    .with_context(|| format!("cannot remove {}", path.display()))?;
                removed += 1;
            }
        }
    }
    Ok(removed)
}

/// The manifest in `dir`, if there is one.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>> {
    let path = dir.join(MANIFEST);
    if !path.is_file() {
        return Ok(None);
    }
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let m = serde_json::from_str(&text)
        .with_context(|| format!("{}: not a pour run manifest", path.display()))?;
    Ok(Some(m))
}

impl RunFolder {
    /// Takes `dir` for a new run of `scene`: locks it, removes the files of the run
    /// that was there before (those its manifest lists) and leftovers of killed
    /// writers, and writes the manifest of the new run. Returns a note for the user
    /// when the folder holds files no run wrote.
    pub fn start_run(
        dir: &Path,
        scene: &Scene,
        formats: Vec<String>,
        outputs: Outputs,
    ) -> Result<(Self, Option<String>)> {
        let (lock, made_lock) = lock(dir)?;
        // Only the files listed by an earlier manifest are ours to remove.
        let previous: BTreeSet<String> = std::fs::read_to_string(dir.join(MANIFEST))
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .and_then(|m| {
                m.get("files").and_then(|f| f.as_array()).map(|files| {
                    files
                        .iter()
                        .filter_map(|f| f.as_str())
                        .filter(|r| inside(r))
                        .map(str::to_owned)
                        .collect()
                })
            })
            .unwrap_or_default();
        // A file no run wrote where this run writes is the user's: refused, not replaced,
        // before anything is removed, so that the folder is left as it was found.
        if let Some(clash) = first_clash(dir, &outputs, &previous) {
            // Unlinked while still held, so that no other run locks it in between.
            if made_lock {
                let _ = std::fs::remove_file(dir.join(LOCK));
            }
            drop(lock);
            anyhow::bail!(
                "{}: was not written by a pour run, and this run writes a file of that name there; move it, or choose another --out",
                clash.display()
            );
        }
        clean_partials(dir)?;
        for rel in &previous {
            let path = dir.join(rel);
            if path.is_file() {
                std::fs::remove_file(&path)
                    .with_context(|| format!("cannot remove {}", path.display()))?;
            }
        }
        let _ = std::fs::remove_file(dir.join(CHECKPOINT));
        let foreign = count_files(dir);
        let note = (foreign > 0).then(|| {
            format!(
                "{}: {foreign} file(s) there were not written by a pour run; they are left as they are",
                dir.display()
            )
        });
        let mut folder = RunFolder {
            dir: dir.to_path_buf(),
            _lock: lock,
            manifest: Manifest {
                program: format!("pour {}", env!("CARGO_PKG_VERSION")),
                state: RunState::Running,
                message: None,
                scene: scene.clone(),
                formats,
                surface: outputs.surface,
                render: outputs.render,
                view: outputs.view,
                frames_planned: scene.frame_count() + 1,
                frames_written: 0,
                checkpoint_frame: None,
                files: BTreeSet::new(),
            },
        };
        folder.save()?;
        Ok((folder, note))
    }

    /// Takes the folder of an earlier run (for `pour render` and `--resume`): locks it
    /// and reads its manifest; a run left `running` by a process that no longer holds
    /// the lock is marked interrupted.
    pub fn open_existing(dir: &Path) -> Result<Self> {
        if !dir.join(MANIFEST).is_file() {
            bail!(
                "{}: no {MANIFEST}; is this the output folder of a pour run?",
                dir.display()
            );
        }
        let (lock, _) = lock(dir)?;
        clean_partials(dir)?;
        let mut manifest =
            read_manifest(dir)?.with_context(|| format!("{}: no {MANIFEST}", dir.display()))?;
        if manifest.state == RunState::Running {
            manifest.state = RunState::Interrupted;
            manifest.message = Some("the process ended before the run finished (killed?)".into());
        }
        let mut folder = RunFolder {
            dir: dir.to_path_buf(),
            _lock: lock,
            manifest,
        };
        folder.save()?;
        Ok(folder)
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Records that the run wrote `rel` (a path relative to the folder).
    pub fn add(&mut self, rel: &str) {
        self.manifest.files.insert(rel.to_string());
    }

    /// Records that `rel` is gone.
    pub fn forget(&mut self, rel: &str) {
        self.manifest.files.remove(rel);
    }

    /// Writes the manifest, atomically.
    pub fn save(&mut self) -> Result<()> {
        let text = serde_json::to_string_pretty(&self.manifest)?;
        pour_sph::io::write_atomic(&self.dir.join(MANIFEST), |w| {
            use std::io::Write;
            writeln!(w, "{text}")
        })?;
        Ok(())
    }

    /// Ends the run in `state`, with `message`.
    pub fn finish(&mut self, state: RunState, message: Option<String>) -> Result<()> {
        self.manifest.state = state;
        self.manifest.message = message;
        self.save()
    }
}

/// The subfolders a run writes its frames into.
const FRAME_FOLDERS: [&str; 4] = ["particles", "surface", "solids", "render"];

/// Whether a run with these outputs writes a file.
type WrittenWhen = fn(&Outputs) -> bool;

/// The files a run may write at the top of its folder, besides its manifest and lock,
/// and whether a run with `outputs` writes each.
const TOP_OUTPUTS: [(&str, WrittenWhen); 10] = [
    ("summary.json", |_| true),
    ("readouts.csv", |_| true),
    ("readouts.png", |_| true),
    ("particles.pvd", |_| true),
    ("particles.vtu.series", |_| true),
    ("solids.pvd", |_| true),
    ("surface.pvd", |o| o.surface),
    ("pour.gif", |o| o.render),
    ("pour.mp4", |o| o.render),
    ("contact_sheet.png", |o| o.render),
];

/// The first file at the top of the folder, not listed by the previous run (`ours`),
/// that a run with `outputs` would write over ([`TOP_OUTPUTS`]). The frame folders are
/// not looked into: a run killed within a frame leaves that frame's files unlisted, and
/// they are its own.
fn first_clash(
    dir: &Path,
    outputs: &Outputs,
    ours: &BTreeSet<String>,
) -> Option<std::path::PathBuf> {
    TOP_OUTPUTS
        .iter()
        .filter(|(name, writes)| writes(outputs) && !ours.contains(*name))
        .map(|(name, _)| dir.join(name))
        .find(|p| p.exists())
}

/// Files in the folder and its output subfolders that no run listed (after the
/// previous run's files were removed): the user's own.
fn count_files(dir: &Path) -> usize {
    let mut n = 0;
    for sub in FRAME_FOLDERS {
        if let Ok(entries) = std::fs::read_dir(dir.join(sub)) {
            n += entries.flatten().filter(|e| e.path().is_file()).count();
        }
    }
    if let Ok(entries) = std::fs::read_dir(dir) {
        n += entries
            .flatten()
            .filter(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                e.path().is_file() && name != LOCK && name != MANIFEST
            })
            .count();
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_outside_the_folder_are_never_ours() {
        assert!(inside("particles/frame_00000.ply"));
        for bad in ["", "/etc/passwd", "../x", "particles/../../x"] {
            assert!(!inside(bad), "{bad}");
        }
    }
}
