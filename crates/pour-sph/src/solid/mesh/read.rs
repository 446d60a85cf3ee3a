//! Reading Wavefront OBJ and STL (ASCII and binary) into vertices and triangles.
//!
//! Only geometry is read: OBJ `v` and `f` lines (texture and normal indices, groups,
//! materials and the rest are skipped), STL facets' vertices. STL facet normals are
//! ignored: the orientation comes from the vertex order, which the checks verify, and
//! many writers leave the normals zero or wrong.

use crate::error::{Error, Result};
use crate::math::Vec3;
use std::collections::HashMap;

/// The largest mesh file read (bytes): 1 GiB, a binary STL of 20 million triangles.
pub const MAX_MESH_BYTES: u64 = 1 << 30;

/// Vertices and triangles as read.
pub(super) type Soup = (Vec<Vec3>, Vec<[u32; 3]>);

/// The mesh file formats read.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Format {
    /// Wavefront OBJ.
    Obj,
    /// STL, ASCII or binary.
    Stl,
}

impl Format {
    /// The format for a file extension (`obj`, `.STL`, …), case-insensitive.
    pub fn from_extension(extension: &str) -> Option<Format> {
        let e = extension.strip_prefix('.').unwrap_or(extension);
        if e.eq_ignore_ascii_case("obj") {
            Some(Format::Obj)
        } else if e.eq_ignore_ascii_case("stl") {
            Some(Format::Stl)
        } else {
            None
        }
    }
}

/// Parses `bytes` (the file `name`) in `format`.
pub(super) fn read(bytes: &[u8], name: &str, format: Format) -> Result<Soup> {
    if bytes.iter().all(u8::is_ascii_whitespace) {
        return Err(parse(name, "the file is empty".into()));
    }
    match format {
        Format::Obj => obj(bytes, name),
        Format::Stl if looks_ascii(bytes) => ascii_stl(bytes, name),
        Format::Stl => binary_stl(bytes, name),
    }
}

fn parse(name: &str, message: String) -> Error {
    Error::Parse {
        file: name.to_string(),
        message,
    }
}

/// The next three tokens of a text line as a point; `err` makes the line's error.
fn three_coordinates<'a>(
    tokens: &mut impl Iterator<Item = &'a str>,
    err: impl Fn(String) -> Error,
) -> Result<Vec3> {
    let mut xyz = [0.0f32; 3];
    for x in &mut xyz {
        let token = tokens
            .next()
            .ok_or_else(|| err("a vertex needs 3 coordinates".into()))?;
        *x = token
            .parse()
            .map_err(|_| err(format!("cannot read coordinate `{token}`")))?;
    }
    Ok(Vec3::from_array(xyz))
}

/// OBJ: `v x y z [w]` and `f i j k …` lines, `i` as `i`, `i/t`, `i//n` or `i/t/n`,
/// 1-based or negative (counted back from the last vertex so far); polygons are fanned
/// from their first corner. Indices may refer to vertices further down the file.
fn obj(bytes: &[u8], name: &str) -> Result<Soup> {
    let text = String::from_utf8_lossy(bytes);
    let mut vertices: Vec<Vec3> = Vec::new();
    // Corners as 0-based indices, with their line, checked once all vertices are known.
    let mut faces: Vec<([i64; 3], usize)> = Vec::new();
    let mut corners: Vec<i64> = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line_no = number + 1;
        let err = |m: String| parse(name, format!("line {line_no}: {m}"));
        let mut tokens = line.split_whitespace();
        match tokens.next() {
            Some("v") => {
                vertices.push(three_coordinates(&mut tokens, err)?);
            }
            Some("f") => {
                corners.clear();
                for token in tokens {
                    let index = token.split('/').next().unwrap_or(token);
                    let i: i64 = index
                        .parse()
                        .map_err(|_| err(format!("cannot read vertex index `{token}`")))?;
                    corners.push(match i {
                        0 => return Err(err("vertex index 0 (OBJ counts from 1)".into())),
                        i if i > 0 => i - 1,
                        i => {
                            let resolved = vertices.len() as i64 + i;
                            if resolved < 0 {
                                return Err(err(format!(
                                    "vertex index {i} reaches before the first vertex \
                                     ({} vertices so far)",
                                    vertices.len()
                                )));
                            }
                            resolved
                        }
                    });
                }
                if corners.len() < 3 {
                    return Err(err(format!(
                        "a face needs at least 3 vertices, this one has {}",
                        corners.len()
                    )));
                }
                for k in 1..corners.len() - 1 {
                    faces.push(([corners[0], corners[k], corners[k + 1]], line_no));
                }
            }
            _ => {}
        }
    }
    let n = vertices.len() as i64;
    let triangles = faces
        .into_iter()
        .map(|(t, line_no)| {
            if let Some(&i) = t.iter().find(|&&i| i >= n || i > u32::MAX as i64) {
                return Err(parse(
                    name,
                    format!(
                        "line {line_no}: vertex index {} is out of range: the file has \
                         {n} vertices",
                        i + 1
                    ),
                ));
            }
            Ok(t.map(|i| i as u32))
        })
        .collect::<Result<Vec<_>>>()?;
    Ok((vertices, triangles))
}

/// Whether an STL file is ASCII: it starts with `solid`, its size is not that of a
/// binary file with the triangle count in its header (binary headers may start with
/// `solid` too), and its first kilobyte is text.
fn looks_ascii(bytes: &[u8]) -> bool {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(0);
    let head = &bytes[start..];
    if head.len() < 5 || !head[..5].eq_ignore_ascii_case(b"solid") {
        return false;
    }
    if bytes.len() >= 84 && binary_size(bytes) == Some(bytes.len() as u64) {
        return false;
    }
    bytes
        .iter()
        .take(1024)
        .all(|&b| b.is_ascii_graphic() || b.is_ascii_whitespace())
}

/// The size a binary STL with the header's triangle count has.
fn binary_size(bytes: &[u8]) -> Option<u64> {
    let count: [u8; 4] = bytes.get(80..84)?.try_into().ok()?;
    Some(84 + 50 * u32::from_le_bytes(count) as u64)
}

/// Merges vertices at exactly the same position (−0 and +0 alike).
#[derive(Default)]
struct Welder {
    index: HashMap<[u32; 3], u32>,
    vertices: Vec<Vec3>,
}

impl Welder {
    fn add(&mut self, p: Vec3) -> u32 {
        let key = p.to_array().map(|x| if x == 0.0 { 0 } else { x.to_bits() });
        let next = self.vertices.len() as u32;
        let vertices = &mut self.vertices;
        *self.index.entry(key).or_insert_with(|| {
            vertices.push(p);
            next
        })
    }
}

/// Binary STL: an 80-byte header, a little-endian `u32` triangle count, and 50 bytes
/// per triangle (normal, three corners as 3 `f32` each, a 2-byte attribute).
fn binary_stl(bytes: &[u8], name: &str) -> Result<Soup> {
    let Some(need) = binary_size(bytes) else {
        return Err(parse(
            name,
            format!(
                "not an STL file: {} bytes, shorter than a binary STL's 84-byte header, \
                 and no ASCII `solid` at the start",
                bytes.len()
            ),
        ));
    };
    let count = (need - 84) / 50;
    if (bytes.len() as u64) < need {
        return Err(parse(
            name,
            format!(
                "truncated binary STL: its header announces {count} triangles ({need} \
                 bytes), the file has {} bytes",
                bytes.len()
            ),
        ));
    }
    let mut welder = Welder::default();
    let mut triangles = Vec::with_capacity(count as usize);
    for record in bytes[84..need as usize].chunks_exact(50) {
        let f = |k: usize| {
            let at = 12 + 4 * k;
            f32::from_le_bytes([record[at], record[at + 1], record[at + 2], record[at + 3]])
        };
        let mut t = [0u32; 3];
        for (c, index) in t.iter_mut().enumerate() {
            *index = welder.add(Vec3::new(f(3 * c), f(3 * c + 1), f(3 * c + 2)));
        }
        triangles.push(t);
    }
    Ok((welder.vertices, triangles))
}

/// ASCII STL: `facet … outer loop`, `vertex x y z` lines, `endloop`; a loop of more than
/// three vertices is fanned.
fn ascii_stl(bytes: &[u8], name: &str) -> Result<Soup> {
    let text = String::from_utf8_lossy(bytes);
    let mut welder = Welder::default();
    let mut triangles = Vec::new();
    let mut corners: Vec<u32> = Vec::new();
    let mut loop_line = 0;
    for (number, line) in text.lines().enumerate() {
        let line_no = number + 1;
        let err = |m: String| parse(name, format!("line {line_no}: {m}"));
        let mut tokens = line.split_whitespace();
        match tokens.next() {
            Some("vertex") => {
                let xyz = three_coordinates(&mut tokens, err)?;
                if corners.is_empty() {
                    loop_line = line_no;
                }
                corners.push(welder.add(xyz));
            }
            Some("endloop") => {
                if corners.len() < 3 {
                    return Err(err(format!(
                        "a facet needs at least 3 vertices, this one has {}",
                        corners.len()
                    )));
                }
                for k in 1..corners.len() - 1 {
                    triangles.push([corners[0], corners[k], corners[k + 1]]);
                }
                corners.clear();
            }
            _ => {}
        }
    }
    if !corners.is_empty() {
        return Err(parse(
            name,
            format!("the facet whose vertices start at line {loop_line} has no `endloop`"),
        ));
    }
    if triangles.is_empty() {
        return Err(parse(
            name,
            "no facets: an ASCII STL file needs `vertex` lines in `outer loop … endloop`".into(),
        ));
    }
    Ok((welder.vertices, triangles))
}
