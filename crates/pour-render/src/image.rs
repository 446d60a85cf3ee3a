//! 8-bit RGB images: pixels, resampling, text, and atomic PNG files.

use crate::error::{Error, Result};
use crate::font;
use std::path::Path;

/// An 8-bit sRGB image, rows top to bottom, 3 bytes per pixel.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// `width · height · 3` bytes, row-major, red-green-blue.
    pub rgb: Vec<u8>,
}

impl Image {
    /// An image filled with one colour.
    pub fn new(width: u32, height: u32, fill: [u8; 3]) -> Image {
        let n = width as usize * height as usize;
        let mut rgb = Vec::with_capacity(n * 3);
        for _ in 0..n {
            rgb.extend_from_slice(&fill);
        }
        Image { width, height, rgb }
    }

    /// The pixel at column `x`, row `y`; black outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        if x >= self.width || y >= self.height {
            return [0; 3];
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// Sets the pixel at column `x`, row `y`; ignored outside the image.
    pub fn set_pixel(&mut self, x: i64, y: i64, colour: [u8; 3]) {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return;
        }
        let i = (y as usize * self.width as usize + x as usize) * 3;
        self.rgb[i..i + 3].copy_from_slice(&colour);
    }

    /// Fills the rectangle with corner `(x, y)` and the given size, clipped to the image.
    pub fn fill_rect(&mut self, x: i64, y: i64, width: i64, height: i64, colour: [u8; 3]) {
        for yy in y.max(0)..(y + height).min(self.height as i64) {
            for xx in x.max(0)..(x + width).min(self.width as i64) {
                self.set_pixel(xx, yy, colour);
            }
        }
    }

    /// Copies `other` into this image with its top-left corner at `(x, y)`, clipped.
    pub fn blit(&mut self, other: &Image, x: i64, y: i64) {
        for yy in 0..other.height {
            for xx in 0..other.width {
                self.set_pixel(x + xx as i64, y + yy as i64, other.pixel(xx, yy));
            }
        }
    }

    /// Draws `text` in the built-in bitmap font with its top-left corner at `(x, y)`,
    /// each font pixel a `scale × scale` block. Returns the width drawn (pixels).
    pub fn draw_text(&mut self, text: &str, x: i64, y: i64, scale: u32, colour: [u8; 3]) -> i64 {
        let s = scale.max(1) as i64;
        let mut cx = x;
        for ch in text.chars() {
            let glyph = font::glyph(ch);
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..font::GLYPH_WIDTH {
                    if bits & (1 << (font::GLYPH_WIDTH - 1 - col)) != 0 {
                        self.fill_rect(cx + col as i64 * s, y + row as i64 * s, s, s, colour);
                    }
                }
            }
            cx += font::ADVANCE as i64 * s;
        }
        cx - x
    }

    /// This image resampled to `width × height` by area averaging (a box filter over
    /// the source pixels each target pixel covers), so that shrinking does not alias.
    pub fn resized(&self, width: u32, height: u32) -> Image {
        if width == self.width && height == self.height {
            return self.clone();
        }
        if self.width == 0 || self.height == 0 || width == 0 || height == 0 {
            return Image::new(width, height, [0; 3]);
        }
        if self.width.is_multiple_of(width) && self.height.is_multiple_of(height) {
            return self.box_reduced(self.width / width, self.height / height);
        }
        self.area_resized(width, height)
    }

    /// [`Self::resized`] by any factors: each output pixel the mean of the area it
    /// covers, partial pixels weighted by their share.
    fn area_resized(&self, width: u32, height: u32) -> Image {
        let mut out = Image::new(width, height, [0; 3]);
        let sx = self.width as f64 / width as f64;
        let sy = self.height as f64 / height as f64;
        for y in 0..height {
            let (y0, y1) = (y as f64 * sy, (y + 1) as f64 * sy);
            for x in 0..width {
                let (x0, x1) = (x as f64 * sx, (x + 1) as f64 * sx);
                let mut acc = [0.0f64; 3];
                let mut weight = 0.0;
                let mut yy = y0.floor() as u32;
                while (yy as f64) < y1 && yy < self.height {
                    let wy = (y1.min(yy as f64 + 1.0) - y0.max(yy as f64)).max(0.0);
                    let mut xx = x0.floor() as u32;
                    while (xx as f64) < x1 && xx < self.width {
                        let wx = (x1.min(xx as f64 + 1.0) - x0.max(xx as f64)).max(0.0);
                        let p = self.pixel(xx, yy);
                        for c in 0..3 {
                            acc[c] += wx * wy * p[c] as f64;
                        }
                        weight += wx * wy;
                        xx += 1;
                    }
                    yy += 1;
                }
                let w = weight.max(1e-12);
                let colour = acc.map(|a| (a / w).round().clamp(0.0, 255.0) as u8);
                out.set_pixel(x as i64, y as i64, colour);
            }
        }
        out
    }

    /// [`Self::resized`] by whole factors (`kx`, `ky` ≥ 1): each output pixel the mean
    /// of a `kx × ky` block, in integers. The same bytes as the general path, whose
    /// weights are then all 1 (a mean of n is a tie k + ½ only for even n, and then
    /// both round it up), and a tenth of its time: it shrinks every frame of a run
    /// for the GIF.
    fn box_reduced(&self, kx: u32, ky: u32) -> Image {
        let (width, height) = (self.width / kx, self.height / ky);
        let n = kx * ky;
        let row = self.width as usize * 3;
        let mut rgb = Vec::with_capacity(width as usize * height as usize * 3);
        // Sums in 64 bits: a block of more than 8 M pixels would overflow 32.
        let n = n as u64;
        let mut sums = vec![0u64; width as usize * 3];
        for y in 0..height as usize {
            sums.fill(0);
            for line in self.rgb[y * ky as usize * row..][..ky as usize * row].chunks_exact(row) {
                for (x, block) in line.chunks_exact(kx as usize * 3).enumerate() {
                    for p in block.chunks_exact(3) {
                        for c in 0..3 {
                            sums[x * 3 + c] += p[c] as u64;
                        }
                    }
                }
            }
            rgb.extend(sums.iter().map(|&s| ((2 * s + n) / (2 * n)) as u8));
        }
        Image { width, height, rgb }
    }

    /// The image encoded as PNG bytes.
    pub fn png_bytes(&self) -> Result<Vec<u8>> {
        self.png_bytes_with(png::Compression::Balanced, Path::new("<memory>"))
    }

    fn png_bytes_with(&self, compression: png::Compression, path: &Path) -> Result<Vec<u8>> {
        let err = |e: png::EncodingError| Error::Png {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let mut bytes = Vec::new();
        let mut encoder = png::Encoder::new(&mut bytes, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(compression);
        let mut writer = encoder.write_header().map_err(err)?;
        writer.write_image_data(&self.rgb).map_err(err)?;
        writer.finish().map_err(err)?;
        Ok(bytes)
    }

    /// Writes the image as a PNG file atomically: into a temporary file beside `path`,
    /// then renamed over it, so that a reader never sees half a picture.
    pub fn write_png(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        write_atomically(
            path,
            &self.png_bytes_with(png::Compression::Balanced, path)?,
        )
    }

    /// [`Self::write_png`] with the fast deflate, for the frames of an animation: a
    /// 960×720 frame of the default run in 4.0 ms instead of 36.9 ms, for 16 % more bytes
    /// (184 against 159 kB). Serial per frame, the default level was most of a run's
    /// encoding stage. A picture written once (a contact sheet, a plot) keeps the default:
    /// with its flat areas the fast deflate makes it 2.4 times larger.
    pub fn write_png_fast(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        write_atomically(path, &self.png_bytes_with(png::Compression::Fast, path)?)
    }
}

impl Image {
    /// Reads an 8-bit RGB or RGBA PNG (as [`Self::write_png`] writes), e.g. to rebuild an
    /// animation from a run's frames.
    pub fn read_png(path: impl AsRef<Path>) -> Result<Image> {
        let path = path.as_ref();
        let bad = |message: String| Error::Png {
            path: path.to_path_buf(),
            message,
        };
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        let mut decoder = png::Decoder::new(std::io::Cursor::new(bytes));
        decoder.set_transformations(png::Transformations::EXPAND);
        let mut reader = decoder.read_info().map_err(|e| bad(e.to_string()))?;
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| bad("the image is too large".into()))?;
        let mut buf = vec![0u8; size];
        let info = reader
            .next_frame(&mut buf)
            .map_err(|e| bad(e.to_string()))?;
        let channels = match (info.color_type, info.bit_depth) {
            (png::ColorType::Rgb, png::BitDepth::Eight) => 3,
            (png::ColorType::Rgba, png::BitDepth::Eight) => 4,
            other => return Err(bad(format!("{other:?}: expected 8-bit RGB or RGBA"))),
        };
        let rgb = buf[..info.buffer_size()]
            .chunks_exact(channels)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        Ok(Image {
            width: info.width,
            height: info.height,
            rgb,
        })
    }
}

/// Writes `bytes` to `path` through a temporary file and a rename (the engine's
/// [`pour_sph::io::write_atomic`]), so no reader sees half a file.
pub(crate) fn write_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    use std::io::Write;
    pour_sph::io::write_atomic(path, |w| w.write_all(bytes)).map_err(|e| match e {
        pour_sph::Error::Io { path, error } => Error::io(path, error),
        other => Error::io(path, std::io::Error::other(other.to_string())),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resize_averages_areas() {
        let mut img = Image::new(4, 2, [0; 3]);
        img.fill_rect(0, 0, 2, 2, [200, 100, 0]);
        let small = img.resized(2, 1);
        assert_eq!(small.pixel(0, 0), [200, 100, 0]);
        assert_eq!(small.pixel(1, 0), [0, 0, 0]);
        let half = img.resized(1, 1);
        assert_eq!(half.pixel(0, 0), [100, 50, 0]);
    }

    /// The whole-factor path gives the same bytes as the general area average.
    #[test]
    fn whole_factor_shrink_matches_the_area_average() {
        let mut img = Image::new(12, 8, [0; 3]);
        let mut state = 12345u32;
        for y in 0..8 {
            for x in 0..12 {
                state = state.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                let b = state.to_le_bytes();
                img.set_pixel(x, y, [b[1], b[2], b[3]]);
            }
        }
        for (w, h) in [(6, 4), (4, 2), (3, 8), (12, 1), (1, 1)] {
            let fast = img.resized(w, h);
            assert_eq!(fast.rgb, img.area_resized(w, h).rgb, "{w}×{h}");
        }
        // Ties: a mean of 2 with a half rounds up, as f64's round does.
        let mut tie = Image::new(2, 1, [0; 3]);
        tie.set_pixel(1, 0, [1, 3, 255]);
        assert_eq!(tie.resized(1, 1).pixel(0, 0), [1, 2, 128]);
    }

    #[test]
    fn png_round_trip_writes_atomically() {
        let dir = std::env::temp_dir().join(format!("pour-render-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("a.png");
        let img = Image::new(3, 2, [1, 2, 3]);
        img.write_png(&path).unwrap();
        // Nothing but the picture is left: no temporary file.
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("a.png")]);
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(bytes, img.png_bytes().unwrap());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn write_into_missing_folder_names_the_file() {
        let err = Image::new(1, 1, [0; 3])
            .write_png("/nonexistent-folder-xyz/a.png")
            .unwrap_err();
        assert!(err.to_string().contains("nonexistent-folder-xyz"));
    }
}
