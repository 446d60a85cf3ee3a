//! A frame's pictures written on their own thread, and the animation they join.

use pour_render::{ContactSheet, GifWriter};

/// The animation (if the run makes one) and the contact sheet, which every frame's
/// picture joins in order.
pub(super) struct Animation {
    pub(super) gif: Option<GifWriter>,
    pub(super) sheet: ContactSheet,
}

impl Animation {
    /// Adds a frame's picture: to the GIF, and to the contact sheet with `label`.
    pub(super) fn add(
        &mut self,
        image: &pour_render::Image,
        label: Option<&str>,
    ) -> pour_render::Result<()> {
        if let Some(gif) = &mut self.gif {
            gif.add(image)?;
        }
        if let Some(label) = label {
            self.sheet.add(image, label)?;
        }
        Ok(())
    }
}

/// A frame's pictures being written on their own thread: the animation comes back
/// with the outcome and the seconds it took.
pub(super) struct Encoding {
    pub(super) index: usize,
    pub(super) handle: Option<std::thread::JoinHandle<EncodeOutcome>>,
}

pub(super) type EncodeOutcome = (Animation, pour_render::Result<()>, f64);

impl Encoding {
    /// Waits for the pictures; `None` if the thread panicked.
    pub(super) fn wait(&mut self) -> Option<EncodeOutcome> {
        self.handle.take()?.join().ok()
    }
}

impl Drop for Encoding {
    /// A run that fails mid-frame still lets the last pictures finish (or fail) before
    /// its folder is closed.
    fn drop(&mut self) {
        let _ = self.wait();
    }
}
