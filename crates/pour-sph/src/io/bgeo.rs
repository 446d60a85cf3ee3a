//! Houdini's classic binary geometry (`.bgeo`, version 5), for point clouds, as Houdini,
//! partio and splashsurf read and write it.
//!
//! Big-endian throughout. A 41-byte header (`Bgeo`, `V`, version 5, then the counts of
//! points, primitives, point groups, primitive groups, point, vertex, primitive and
//! detail attributes), the point attribute definitions (u16 name length, name, u16
//! components, i32 type: 0 float, 1 int, 5 vector; then default values), the points
//! (x y z w as f32, then each attribute's values) and the end bytes `00 FF`. Written
//! without primitives (as splashsurf and current partio write particles); read from
//! plain or gzip-compressed files (splashsurf writes gzip by default), ignoring what
//! follows the points.

use super::vtu::NamedArray;
use crate::error::{Error, Result};
use crate::math::Vec3;
use std::io::{Read, Write};
use std::path::Path;

/// One point attribute to write.
pub enum BgeoAttribute<'a> {
    /// A float attribute (`type` 0 for 1 component, 5 "vector" for 3).
    Float {
        /// Name.
        name: &'a str,
        /// Components (1 or 3).
        components: usize,
        /// `components × n` values.
        values: &'a [f32],
    },
    /// An integer attribute of one component (`type` 1).
    Int {
        /// Name.
        name: &'a str,
        /// `n` values.
        values: &'a [i32],
    },
}

impl BgeoAttribute<'_> {
    fn components(&self) -> usize {
        match self {
            BgeoAttribute::Float { components, .. } => *components,
            BgeoAttribute::Int { .. } => 1,
        }
    }
}

/// Writes `points` and `attributes` as classic BGEO to `w`.
pub fn write_bgeo(
    w: &mut impl Write,
    points: &[Vec3],
    attributes: &[BgeoAttribute],
) -> std::io::Result<()> {
    let n = i32::try_from(points.len()).map_err(std::io::Error::other)?;
    w.write_all(b"BgeoV")?;
    for v in [5, n, 0, 0, 0, attributes.len() as i32, 0, 0, 0] {
        w.write_all(&v.to_be_bytes())?;
    }
    for a in attributes {
        let (name, ty) = match a {
            BgeoAttribute::Float {
                name,
                components: 3,
                ..
            } => (*name, 5i32),
            BgeoAttribute::Float { name, .. } => (*name, 0),
            BgeoAttribute::Int { name, .. } => (*name, 1),
        };
        w.write_all(&(name.len() as u16).to_be_bytes())?;
        w.write_all(name.as_bytes())?;
        w.write_all(&(a.components() as u16).to_be_bytes())?;
        w.write_all(&ty.to_be_bytes())?;
        for _ in 0..a.components() {
            w.write_all(&0i32.to_be_bytes())?;
        }
    }
    for (i, p) in points.iter().enumerate() {
        for c in [p.x, p.y, p.z, 1.0] {
            w.write_all(&c.to_be_bytes())?;
        }
        for a in attributes {
            match a {
                BgeoAttribute::Float {
                    components, values, ..
                } => {
                    for v in &values[i * components..(i + 1) * components] {
                        w.write_all(&v.to_be_bytes())?;
                    }
                }
                BgeoAttribute::Int { values, .. } => w.write_all(&values[i].to_be_bytes())?,
            }
        }
    }
    w.write_all(&[0x00, 0xff])
}

/// Points and their attributes read from a BGEO file; integer attributes as f64 too.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BgeoPoints {
    /// Positions (m).
    pub points: Vec<Vec3>,
    /// Point attributes: (name, components, values).
    pub attributes: Vec<NamedArray>,
}

impl BgeoPoints {
    /// The attribute `name` with `components` components, if present.
    pub fn attribute(&self, name: &str, components: usize) -> Option<&[f64]> {
        self.attributes
            .iter()
            .find(|(n, c, _)| n == name && *c == components)
            .map(|(_, _, v)| v.as_slice())
    }
}

/// Reads a BGEO file (plain or gzip).
pub fn read_bgeo(path: &Path) -> Result<BgeoPoints> {
    let bytes = super::read_limited(path)?;
    parse_bgeo(&bytes).map_err(|message| Error::Parse {
        file: path.display().to_string(),
        message,
    })
}

/// Parses the bytes of a BGEO file, gzip-compressed or not.
pub fn parse_bgeo(bytes: &[u8]) -> std::result::Result<BgeoPoints, String> {
    if bytes.starts_with(&[0x1f, 0x8b]) {
        let mut plain = Vec::new();
        flate2::read::GzDecoder::new(bytes)
            .take(super::MAX_INPUT_BYTES)
            .read_to_end(&mut plain)
            .map_err(|e| format!("gzip data is damaged: {e}"))?;
        return parse_plain(&plain);
    }
    parse_plain(bytes)
}

fn parse_plain(b: &[u8]) -> std::result::Result<BgeoPoints, String> {
    if b.starts_with(b"\x7fNSJ") {
        return Err("this is the newer JSON-based bgeo; save as classic bgeo (version 5)".into());
    }
    if !b.starts_with(b"Bgeo") {
        return Err("not a BGEO file (no `Bgeo` magic)".into());
    }
    let mut pos = 5usize;
    let take = |pos: &mut usize, n: usize, what: &str| -> std::result::Result<usize, String> {
        if b.len() < *pos + n {
            return Err(format!("file ends early (truncated?), in {what}"));
        }
        *pos += n;
        Ok(*pos - n)
    };
    let i32_at = |at: usize| i32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
    let mut header = [0i32; 9];
    for h in &mut header {
        *h = i32_at(take(&mut pos, 4, "the header")?);
    }
    if header[0] != 5 {
        return Err(format!(
            "version {} is not supported (classic bgeo version 5)",
            header[0]
        ));
    }
    let count = |v: i32, what: &str| {
        usize::try_from(v).map_err(|_| format!("negative {what} count {v} in the header"))
    };
    let n = count(header[1], "point")?;
    let n_attr = count(header[5], "point attribute")?;
    // (name, components, is_int)
    let mut defs: Vec<(String, usize, bool)> = Vec::with_capacity(n_attr.min(1024));
    for k in 0..n_attr {
        let what = format!("point attribute definition {k}");
        let at = take(&mut pos, 2, &what)?;
        let len = u16::from_be_bytes([b[at], b[at + 1]]) as usize;
        let at = take(&mut pos, len, &what)?;
        let name = String::from_utf8_lossy(&b[at..at + len]).into_owned();
        let at = take(&mut pos, 2, &what)?;
        let comps = u16::from_be_bytes([b[at], b[at + 1]]) as usize;
        let ty = i32_at(take(&mut pos, 4, &what)?);
        match ty {
            0 | 1 | 5 => {
                take(&mut pos, 4 * comps, &what)?;
            }
            4 => {
                return Err(format!(
                    "attribute `{name}`: indexed-string attributes are not supported"
                ));
            }
            other => return Err(format!("attribute `{name}`: type {other} is not supported")),
        }
        defs.push((name, comps, ty == 1));
    }
    let stride = 16 + 4 * defs.iter().map(|d| d.1).sum::<usize>();
    let need = stride.saturating_mul(n);
    if b.len() - pos < need {
        return Err(format!(
            "file ends early (truncated?): {n} points of {stride} bytes need {need} bytes, {} present",
            b.len() - pos
        ));
    }
    let f32_at = |at: usize| f32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]]);
    let mut out = BgeoPoints {
        points: Vec::with_capacity(n),
        attributes: defs
            .iter()
            .map(|(name, c, _)| (name.clone(), *c, Vec::with_capacity(n * c)))
            .collect(),
    };
    for i in 0..n {
        let at = pos + i * stride;
        out.points
            .push(Vec3::new(f32_at(at), f32_at(at + 4), f32_at(at + 8)));
        let mut off = at + 16;
        for (k, (_, comps, is_int)) in defs.iter().enumerate() {
            for _ in 0..*comps {
                let v = if *is_int {
                    i32_at(off) as f64
                } else {
                    f32_at(off) as f64
                };
                out.attributes[k].2.push(v);
                off += 4;
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_byte_layout_of_houdini_classic_bgeo() {
        // Two points with one float attribute `density`: a 41-byte header, a 19-byte
        // definition, two 20-byte points and the end bytes, as splashsurf writes it.
        let points = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-0.5, 0.25, 4.5)];
        let mut bytes = Vec::new();
        write_bgeo(
            &mut bytes,
            &points,
            &[BgeoAttribute::Float {
                name: "density",
                components: 1,
                values: &[1000.0, 998.5],
            }],
        )
        .unwrap();
        assert_eq!(bytes.len(), 102);
        assert_eq!(&bytes[..9], b"BgeoV\0\0\0\x05");
        assert_eq!(&bytes[41..50], b"\0\x07density");
        assert_eq!(&bytes[bytes.len() - 2..], &[0x00, 0xff]);
        let back = parse_bgeo(&bytes).unwrap();
        assert_eq!(back.points, points);
        assert_eq!(back.attribute("density", 1).unwrap(), &[1000.0, 998.5]);
        // gzip, as splashsurf writes it.
        let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        gz.write_all(&bytes).unwrap();
        let back = parse_bgeo(&gz.finish().unwrap()).unwrap();
        assert_eq!(back.points, points);
        for cut in [3, 20, 60, 90] {
            assert!(parse_bgeo(&bytes[..cut]).is_err(), "cut at {cut}");
        }
    }
}
