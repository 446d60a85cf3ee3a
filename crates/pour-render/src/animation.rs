//! Animations and figures from rendered frames: a streaming looping GIF, a contact
//! sheet of six frames with their times, and an MP4 through `ffmpeg` when installed.
//! Frames are written as they come, so memory does not grow with the run's length.

use crate::error::{Error, Result};
use crate::font;
use crate::image::{Image, write_atomically};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

/// NeuQuant sampling factor for each GIF frame's palette: 1 is best, 30 fastest.
const GIF_QUANTISER_SPEED: i32 = 10;

/// A looping GIF written one frame at a time. It is written to a temporary file that
/// [`GifWriter::finish`] renames into place.
pub struct GifWriter {
    encoder: Option<gif::Encoder<BufWriter<File>>>,
    path: PathBuf,
    temporary: PathBuf,
    width_px: u16,
    height_px: u16,
    delay_cs: u16,
    frames: usize,
}

fn gif_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Gif {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl GifWriter {
    /// Starts a GIF of `width_px × height_px` at `fps` frames per second (frames of
    /// other sizes are resampled to it); GIF delays are whole hundredths of a second.
    pub fn create(
        path: impl AsRef<Path>,
        width_px: u32,
        height_px: u32,
        fps: f32,
    ) -> Result<GifWriter> {
        let path = path.as_ref().to_path_buf();
        let (w, h) = (
            u16::try_from(width_px).unwrap_or(0),
            u16::try_from(height_px).unwrap_or(0),
        );
        if w == 0 || h == 0 {
            return Err(Error::InvalidArgument {
                what: format!("GIF size {width_px}×{height_px}"),
                message: "each side must be 1 to 65535 pixels".into(),
            });
        }
        let mut name = path
            .file_name()
            .map(|n| n.to_os_string())
            .unwrap_or_default();
        name.push(".partial");
        let temporary = path.with_file_name(name);
        let file = File::create(&temporary).map_err(|e| Error::io(&temporary, e))?;
        let mut encoder =
            gif::Encoder::new(BufWriter::new(file), w, h, &[]).map_err(|e| gif_error(&path, e))?;
        encoder
            .set_repeat(gif::Repeat::Infinite)
            .map_err(|e| gif_error(&path, e))?;
        let fps = if fps.is_finite() && fps > 0.0 {
            fps
        } else {
            10.0
        };
        let delay_cs = (100.0 / fps).round().clamp(2.0, 65535.0) as u16;
        Ok(GifWriter {
            encoder: Some(encoder),
            path,
            temporary,
            width_px: w,
            height_px: h,
            delay_cs,
            frames: 0,
        })
    }

    /// Appends a frame (with its own palette).
    pub fn add(&mut self, image: &Image) -> Result<()> {
        let frame = self.prepare(image);
        self.add_prepared(frame)
    }

    /// The GIF frame of `image` (resampled, quantised): the slow part of [`Self::add`],
    /// which needs no access to the file, so it can run beside other work.
    pub fn prepare(&self, image: &Image) -> gif::Frame<'static> {
        let (w, h) = (self.width_px, self.height_px);
        let resized;
        let img = if image.width == w as u32 && image.height == h as u32 {
            image
        } else {
            resized = image.resized(w as u32, h as u32);
            &resized
        };
        let mut frame = quantised(w, h, &img.rgb, GIF_QUANTISER_SPEED);
        frame.delay = self.delay_cs;
        frame
    }

    /// Appends a frame made by [`Self::prepare`].
    pub fn add_prepared(&mut self, frame: gif::Frame<'static>) -> Result<()> {
        let encoder = self
            .encoder
            .as_mut()
            .ok_or_else(|| gif_error(&self.path, "already finished"))?;
        encoder
            .write_frame(&frame)
            .map_err(|e| gif_error(&self.path, e))?;
        self.frames += 1;
        Ok(())
    }

    /// Frames added so far.
    pub fn frame_count(&self) -> usize {
        self.frames
    }

    /// Writes the trailer and moves the file into place.
    pub fn finish(mut self) -> Result<PathBuf> {
        let encoder = self
            .encoder
            .take()
            .ok_or_else(|| gif_error(&self.path, "already finished"))?;
        let writer = encoder.into_inner().map_err(|e| gif_error(&self.path, e))?;
        writer
            .into_inner()
            .map_err(|e| Error::io(&self.temporary, e.into_error()))?;
        std::fs::rename(&self.temporary, &self.path).map_err(|e| Error::io(&self.path, e))?;
        Ok(self.path.clone())
    }
}

/// The GIF frame of `rgb` (`w × h`) with its own palette: the same frame as
/// `gif::Frame::from_rgb_speed` (the exact colours when there are at most 256, else
/// NeuQuant's 256), with each run of equal pixels looked up in the palette once. A
/// rendered frame is 78 % such runs (sky and floor), and the lookups were a third of
/// the quantiser's time.
fn quantised(w: u16, h: u16, rgb: &[u8], speed: i32) -> gif::Frame<'static> {
    let mut seen = std::collections::HashSet::with_capacity(257);
    let few = rgb.chunks_exact(3).all(|p| {
        seen.insert([p[0], p[1], p[2]]);
        seen.len() <= 256
    });
    if few {
        return gif::Frame::from_rgb_speed(w, h, rgb, speed);
    }
    let rgba: Vec<u8> = rgb
        .chunks_exact(3)
        .flat_map(|p| [p[0], p[1], p[2], 0xFF])
        .collect();
    let nq = color_quant::NeuQuant::new(speed, 256, &rgba);
    let mut last: Option<(&[u8], u8)> = None;
    let buffer = rgba
        .chunks_exact(4)
        .map(|px| match last {
            Some((l, i)) if l == px => i,
            _ => {
                let i = nq.index_of(px) as u8;
                last = Some((px, i));
                i
            }
        })
        .collect();
    gif::Frame {
        width: w,
        height: h,
        buffer: std::borrow::Cow::Owned(buffer),
        palette: Some(nq.color_map_rgb()),
        ..gif::Frame::default()
    }
}

impl Drop for GifWriter {
    /// A GIF that was never finished (the run failed) leaves no partial file behind.
    fn drop(&mut self) {
        if self.encoder.take().is_some() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// Panels in a contact sheet.
pub const CONTACT_SHEET_PANELS: usize = 6;
const SHEET_MARGIN_PX: u32 = 8;
const LABEL_SCALE: u32 = 2;

/// A row of six frames with a label (e.g. the time) under each, like a figure in a
/// paper, filled one panel at a time.
pub struct ContactSheet {
    sheet: Image,
    panel_w: u32,
    panel_h: u32,
    added: usize,
}

impl ContactSheet {
    /// An empty sheet of six `panel_w × panel_h` panels (each at least 8 pixels).
    pub fn new(panel_w: u32, panel_h: u32) -> ContactSheet {
        let (pw, ph) = (panel_w.clamp(8, 4096), panel_h.clamp(8, 4096));
        let label_h = font::GLYPH_HEIGHT as u32 * LABEL_SCALE + 2 * SHEET_MARGIN_PX;
        let w = CONTACT_SHEET_PANELS as u32 * (pw + SHEET_MARGIN_PX) + SHEET_MARGIN_PX;
        let h = SHEET_MARGIN_PX + ph + label_h;
        ContactSheet {
            sheet: Image::new(w, h, [255; 3]),
            panel_w: pw,
            panel_h: ph,
            added: 0,
        }
    }

    /// The top-left corner of panel `i` (pixels).
    pub fn panel_origin(&self, i: usize) -> (u32, u32) {
        (
            SHEET_MARGIN_PX + i as u32 * (self.panel_w + SHEET_MARGIN_PX),
            SHEET_MARGIN_PX,
        )
    }

    /// Puts `image` (resampled to the panel size) into the next free panel with
    /// `label` centred under it.
    pub fn add(&mut self, image: &Image, label: &str) -> Result<()> {
        if self.added >= CONTACT_SHEET_PANELS {
            return Err(Error::InvalidArgument {
                what: "contact sheet".into(),
                message: format!("holds {CONTACT_SHEET_PANELS} panels, all used"),
            });
        }
        let (x, y) = self.panel_origin(self.added);
        self.sheet.blit(
            &image.resized(self.panel_w, self.panel_h),
            x as i64,
            y as i64,
        );
        let text_w = font::text_width_px(label, LABEL_SCALE) as i64;
        let tx = x as i64 + (self.panel_w as i64 - text_w) / 2;
        let ty = (y + self.panel_h + SHEET_MARGIN_PX) as i64;
        self.sheet
            .draw_text(label, tx, ty, LABEL_SCALE, [20, 20, 20]);
        self.added += 1;
        Ok(())
    }

    /// Panels filled so far.
    pub fn panels_filled(&self) -> usize {
        self.added
    }

    /// The sheet as it is now.
    pub fn image(&self) -> &Image {
        &self.sheet
    }

    /// Writes the sheet as a PNG (atomically).
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        self.sheet.write_png(path)
    }
}

/// The indices of `panels` frames out of `frame_count`, evenly spread from the first
/// to the last; fewer when there are fewer frames.
pub fn contact_sheet_frames(frame_count: usize, panels: usize) -> Vec<usize> {
    match (frame_count, panels) {
        (0, _) | (_, 0) => Vec::new(),
        (n, p) if n <= p => (0..n).collect(),
        (_, 1) => vec![0],
        (n, p) => (0..p)
            .map(|i| (i * (n - 1) + (p - 1) / 2) / (p - 1))
            .collect(),
    }
}

/// What [`encode_mp4`] did.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Mp4Outcome {
    /// The video was written to this file.
    Written(PathBuf),
    /// `ffmpeg` is not on `PATH`; nothing was written.
    FfmpegNotFound,
}

/// Whether an executable `ffmpeg` is on `PATH`.
pub fn ffmpeg_available() -> bool {
    let Some(paths) = std::env::var_os("PATH") else {
        return false;
    };
    std::env::split_paths(&paths).any(|dir| {
        let candidate = dir.join(if cfg!(windows) {
            "ffmpeg.exe"
        } else {
            "ffmpeg"
        });
        std::fs::metadata(&candidate).is_ok_and(|m| m.is_file())
    })
}

/// Encodes the numbered PNG frames matching `frame_pattern` (an `ffmpeg` pattern such
/// as `render/frame_%05d.png`) at `fps` into an H.264 MP4 at `out`, if `ffmpeg` is on
/// `PATH`. The video is written beside `out` and renamed into place when complete.
pub fn encode_mp4(frame_pattern: &Path, fps: f32, out: &Path) -> Result<Mp4Outcome> {
    if !ffmpeg_available() {
        return Ok(Mp4Outcome::FfmpegNotFound);
    }
    let fps = if fps.is_finite() && fps > 0.0 {
        fps
    } else {
        25.0
    };
    let mut name = out
        .file_stem()
        .map(|n| n.to_os_string())
        .unwrap_or_default();
    name.push(".partial.mp4");
    let temporary = out.with_file_name(name);
    let output = std::process::Command::new("ffmpeg")
        .args(["-y", "-loglevel", "error", "-framerate"])
        .arg(format!("{fps}"))
        .arg("-i")
        .arg(frame_pattern)
        // H.264 in yuv420p needs even sides; this is what every player accepts.
        .args([
            "-vf",
            "scale=trunc(iw/2)*2:trunc(ih/2)*2",
            "-c:v",
            "libx264",
            "-pix_fmt",
            "yuv420p",
        ])
        .arg(&temporary)
        .output()
        .map_err(|e| Error::io(out, e))?;
    if !output.status.success() {
        let _ = std::fs::remove_file(&temporary);
        let err = String::from_utf8_lossy(&output.stderr);
        let tail: String = err
            .lines()
            .rev()
            .take(5)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect::<Vec<_>>()
            .join("; ");
        return Err(Error::Ffmpeg {
            path: out.to_path_buf(),
            message: format!("{}: {tail}", output.status),
        });
    }
    std::fs::rename(&temporary, out).map_err(|e| Error::io(out, e))?;
    Ok(Mp4Outcome::Written(out.to_path_buf()))
}

/// Writes `bytes` to `path` atomically (a temporary file beside it, then a rename).
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    write_atomically(path, bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The run-cached quantiser gives gif's own frame, byte for byte: with many colours
    /// (NeuQuant, runs of equal pixels and noise) and with few (the exact palette).
    #[test]
    fn quantised_frames_are_gifs_own() {
        let (w, h) = (64u16, 48u16);
        let mut state = 7u32;
        let mut many = Vec::new();
        for k in 0..w as usize * h as usize {
            state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let b = state.to_le_bytes();
            // Every other stretch of 8 pixels repeats one colour.
            let p = if (k / 8) % 2 == 0 {
                [200, 30, 40]
            } else {
                [b[1], b[2], b[3]]
            };
            many.extend_from_slice(&p);
        }
        let few: Vec<u8> = (0..w as usize * h as usize)
            .flat_map(|k| [(k % 7) as u8 * 30, 5, (k % 3) as u8])
            .collect();
        for rgb in [many, few] {
            let ours = quantised(w, h, &rgb, GIF_QUANTISER_SPEED);
            let gifs = gif::Frame::from_rgb_speed(w, h, &rgb, GIF_QUANTISER_SPEED);
            assert_eq!(ours.buffer, gifs.buffer);
            assert_eq!(ours.palette, gifs.palette);
            assert_eq!(ours.transparent, gifs.transparent);
        }
    }

    #[test]
    fn frames_are_spread_evenly() {
        assert_eq!(contact_sheet_frames(0, 6), Vec::<usize>::new());
        assert_eq!(contact_sheet_frames(4, 6), vec![0, 1, 2, 3]);
        assert_eq!(contact_sheet_frames(11, 6), vec![0, 2, 4, 6, 8, 10]);
        let f = contact_sheet_frames(100, 6);
        assert_eq!((f[0], f[5], f.len()), (0, 99, 6));
    }

    #[test]
    fn sheet_refuses_a_seventh_panel() {
        let mut s = ContactSheet::new(20, 10);
        let img = Image::new(40, 20, [200, 0, 0]);
        for i in 0..6 {
            s.add(&img, &format!("{i}")).unwrap();
        }
        assert!(s.add(&img, "7").is_err());
    }

    #[test]
    fn gif_rejects_bad_sizes_and_names_files() {
        assert!(GifWriter::create("/tmp/x.gif", 0, 10, 10.0).is_err());
        let e = GifWriter::create("/nonexistent-dir-q/x.gif", 10, 10, 10.0)
            .err()
            .unwrap();
        assert!(e.to_string().contains("nonexistent-dir-q"));
    }
}
