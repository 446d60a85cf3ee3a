//! Reading particle positions from the files of other programs: what splashsurf reads.
//!
//! - VTU (VTK XML unstructured grid or poly data; see [`super::vtu`]).
//! - BGEO, Houdini's classic binary geometry, plain or gzip (see [`super::bgeo`]).
//! - XYZ: raw little-endian float32 triplets `x y z`, no header (splashsurf's `.xyz`),
//!   recognised by the `.xyz` extension since it has no magic bytes.
//! - JSON: an array of `[x, y, z]` arrays.
//! - PLY (ascii, binary little- or big-endian): the `x y z` properties of the `vertex`
//!   element, of any scalar type, wherever they sit among the other properties. Our own
//!   particle frames (`x y z vx vy vz density pressure`, float) are one such file.
//! - Legacy VTK (ASCII, or BINARY big-endian), `DATASET POLYDATA` or
//!   `UNSTRUCTURED_GRID`: the `POINTS` section.
//!
//! Every format but XYZ is recognised by the file's first bytes, not its name. A
//! malformed file gives an [`Error::Parse`] naming the file and what is wrong; nothing
//! here panics. Files larger than [`super::MAX_INPUT_BYTES`] are refused.

use super::scalar::Scalar;
use crate::error::{Error, Result};
use crate::math::Vec3;
use std::path::Path;

/// The extensions of the point files [`read_points`] reads (lower case).
pub const POINT_EXTENSIONS: [&str; 6] = ["ply", "vtk", "vtu", "bgeo", "xyz", "json"];

/// Reads the particle positions (m) stored in a PLY, legacy VTK, VTU, BGEO, XYZ or JSON
/// file.
pub fn read_points(path: &Path) -> Result<Vec<Vec3>> {
    let bytes = super::read_limited(path)?;
    let xyz = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("xyz"));
    let parsed = if xyz {
        parse_xyz(&bytes)
    } else {
        parse_points(&bytes)
    };
    parsed.map_err(|message| Error::Parse {
        file: path.display().to_string(),
        message,
    })
}

/// Parses positions from the bytes of a PLY, legacy VTK, VTU, BGEO or JSON file.
pub fn parse_points(bytes: &[u8]) -> std::result::Result<Vec<Vec3>, String> {
    let first = bytes.iter().find(|b| !b.is_ascii_whitespace()).copied();
    if bytes.starts_with(b"ply") {
        parse_ply(bytes)
    } else if bytes.starts_with(b"# vtk DataFile") {
        parse_vtk(bytes)
    } else if super::frame::looks_like_xml(bytes) {
        super::vtu::parse_vtu(bytes).map(|v| v.points)
    } else if bytes.starts_with(b"Bgeo")
        || bytes.starts_with(b"\x7fNSJ")
        || bytes.starts_with(&[0x1f, 0x8b])
    {
        super::bgeo::parse_bgeo(bytes).map(|b| b.points)
    } else if first == Some(b'[') {
        parse_json(bytes)
    } else {
        Err("not a point file this program reads (PLY, legacy VTK, VTU, BGEO, JSON; XYZ files must end in .xyz)".to_owned())
    }
}

/// Raw little-endian float32 triplets.
pub fn parse_xyz(bytes: &[u8]) -> std::result::Result<Vec<Vec3>, String> {
    if !bytes.len().is_multiple_of(12) {
        return Err(format!(
            "{} bytes is not a whole number of x y z float32 triplets (12 bytes each)",
            bytes.len()
        ));
    }
    Ok(bytes
        .chunks_exact(12)
        .map(|c| {
            let f = |k: usize| f32::from_le_bytes([c[k], c[k + 1], c[k + 2], c[k + 3]]);
            Vec3::new(f(0), f(4), f(8))
        })
        .collect())
}

/// A JSON array of `[x, y, z]` arrays.
fn parse_json(bytes: &[u8]) -> std::result::Result<Vec<Vec3>, String> {
    let points: Vec<[f64; 3]> = serde_json::from_slice(bytes)
        .map_err(|e| format!("expected a JSON array of [x, y, z] arrays of numbers: {e}"))?;
    Ok(points
        .into_iter()
        .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect())
}

/// A PLY property: a scalar, or a list with a count type and an item type.
#[derive(Clone, Debug)]
struct Property {
    name: String,
    kind: Scalar,
    list_count: Option<Scalar>,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum PlyFormat {
    Ascii,
    BinaryLittle,
    BinaryBig,
}

/// Splits off the header: its lines, and the offset of the first byte after it.
fn ply_header(bytes: &[u8]) -> std::result::Result<(Vec<String>, usize), String> {
    let mut lines = Vec::new();
    let mut pos = 0;
    loop {
        let Some(len) = bytes[pos..].iter().position(|&b| b == b'\n') else {
            return Err("header ends before `end_header`".to_owned());
        };
        let line = String::from_utf8_lossy(&bytes[pos..pos + len])
            .trim()
            .to_owned();
        pos += len + 1;
        if line == "end_header" {
            return Ok((lines, pos));
        }
        lines.push(line);
    }
}

fn parse_ply(bytes: &[u8]) -> std::result::Result<Vec<Vec3>, String> {
    let (lines, body) = ply_header(bytes)?;
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in lines.iter().enumerate().skip(1) {
        let words: Vec<&str> = line.split_whitespace().collect();
        let at = || format!("header line {}: `{line}`", n + 1);
        match words.as_slice() {
            [] | ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _] => {
                format = Some(match *f {
                    "ascii" => PlyFormat::Ascii,
                    "binary_little_endian" => PlyFormat::BinaryLittle,
                    "binary_big_endian" => PlyFormat::BinaryBig,
                    _ => return Err(format!("{}: unknown format", at())),
                })
            }
            ["element", name, count] => elements.push(Element {
                name: (*name).to_owned(),
                count: count
                    .parse()
                    .map_err(|_| format!("{}: bad element count", at()))?,
                properties: Vec::new(),
            }),
            ["property", "list", count, item, name] => {
                let (Some(count), Some(kind)) = (Scalar::from_ply(count), Scalar::from_ply(item))
                else {
                    return Err(format!("{}: unknown type", at()));
                };
                let element = elements
                    .last_mut()
                    .ok_or_else(|| format!("{}: property before any element", at()))?;
                element.properties.push(Property {
                    name: (*name).to_owned(),
                    kind,
                    list_count: Some(count),
                });
            }
            ["property", kind, name] => {
                let kind =
                    Scalar::from_ply(kind).ok_or_else(|| format!("{}: unknown type", at()))?;
                let element = elements
                    .last_mut()
                    .ok_or_else(|| format!("{}: property before any element", at()))?;
                element.properties.push(Property {
                    name: (*name).to_owned(),
                    kind,
                    list_count: None,
                });
            }
            _ => return Err(format!("{}: not understood", at())),
        }
    }
    let format = format.ok_or("header has no `format` line")?;
    let vertex_at = elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or("no `vertex` element")?;
    let vertex = &elements[vertex_at];
    let mut xyz = [0usize; 3];
    for (slot, axis) in xyz.iter_mut().zip(["x", "y", "z"]) {
        *slot = vertex
            .properties
            .iter()
            .position(|p| p.name == axis && p.list_count.is_none())
            .ok_or_else(|| format!("the vertex element has no scalar `{axis}` property"))?;
    }
    match format {
        PlyFormat::Ascii => ply_ascii(&bytes[body..], &elements, vertex_at, xyz),
        PlyFormat::BinaryLittle => ply_binary(&bytes[body..], &elements, vertex_at, xyz, false),
        PlyFormat::BinaryBig => ply_binary(&bytes[body..], &elements, vertex_at, xyz, true),
    }
}

fn ply_ascii(
    body: &[u8],
    elements: &[Element],
    vertex_at: usize,
    xyz: [usize; 3],
) -> std::result::Result<Vec<Vec3>, String> {
    let text = String::from_utf8_lossy(body);
    let mut tokens = text.split_ascii_whitespace();
    let mut next = |what: &str| -> std::result::Result<f64, String> {
        let t = tokens
            .next()
            .ok_or_else(|| format!("data ends early, in {what}"))?;
        t.parse::<f64>()
            .map_err(|_| format!("`{t}` in {what} is not a number"))
    };
    for e in &elements[..vertex_at] {
        for _ in 0..e.count {
            for p in &e.properties {
                let n = if p.list_count.is_some() {
                    next(&e.name)? as usize
                } else {
                    1
                };
                for _ in 0..n {
                    next(&e.name)?;
                }
            }
        }
    }
    let vertex = &elements[vertex_at];
    let mut out = Vec::with_capacity(vertex.count.min(1 << 24));
    let mut values = vec![0.0f64; vertex.properties.len()];
    for v in 0..vertex.count {
        for (k, p) in vertex.properties.iter().enumerate() {
            if p.list_count.is_some() {
                let n = next("vertex list")? as usize;
                for _ in 0..n {
                    next("vertex list")?;
                }
            } else {
                values[k] = next(&format!("vertex {v}"))?;
            }
        }
        out.push(Vec3::new(
            values[xyz[0]] as f32,
            values[xyz[1]] as f32,
            values[xyz[2]] as f32,
        ));
    }
    Ok(out)
}

fn ply_binary(
    body: &[u8],
    elements: &[Element],
    vertex_at: usize,
    xyz: [usize; 3],
    big_endian: bool,
) -> std::result::Result<Vec<Vec3>, String> {
    let mut pos = 0usize;
    let take = |pos: &mut usize, n: usize, what: &str| -> std::result::Result<usize, String> {
        let start = *pos;
        if body.len() - start < n {
            return Err(format!(
                "data ends early (truncated file?), in {what}: {} bytes of data",
                body.len()
            ));
        }
        *pos += n;
        Ok(start)
    };
    let skip_list = |pos: &mut usize, p: &Property, what: &str| {
        let count_type = p.list_count.unwrap_or(Scalar::U8);
        let at = take(pos, count_type.size(), what)?;
        let n = count_type.decode(&body[at..], big_endian).max(0.0) as usize;
        take(pos, n.saturating_mul(p.kind.size()), what).map(|_| ())
    };
    for e in &elements[..vertex_at] {
        for _ in 0..e.count {
            for p in &e.properties {
                if p.list_count.is_some() {
                    skip_list(&mut pos, p, &e.name)?;
                } else {
                    take(&mut pos, p.kind.size(), &e.name)?;
                }
            }
        }
    }
    let vertex = &elements[vertex_at];
    let fixed = vertex.properties.iter().all(|p| p.list_count.is_none());
    if fixed {
        let stride: usize = vertex.properties.iter().map(|p| p.kind.size()).sum();
        let need = stride.saturating_mul(vertex.count);
        if body.len() - pos < need {
            return Err(format!(
                "data ends early (truncated file?): {} vertices of {stride} bytes need {need} \
                 bytes, {} present",
                vertex.count,
                body.len() - pos
            ));
        }
    }
    let mut out = Vec::with_capacity(vertex.count.min(1 << 24));
    let mut values = vec![0.0f64; vertex.properties.len()];
    for v in 0..vertex.count {
        for (k, p) in vertex.properties.iter().enumerate() {
            if p.list_count.is_some() {
                skip_list(&mut pos, p, "vertex")?;
            } else {
                let at = take(&mut pos, p.kind.size(), &format!("vertex {v}"))?;
                values[k] = p.kind.decode(&body[at..], big_endian);
            }
        }
        out.push(Vec3::new(
            values[xyz[0]] as f32,
            values[xyz[1]] as f32,
            values[xyz[2]] as f32,
        ));
    }
    Ok(out)
}

fn parse_vtk(bytes: &[u8]) -> std::result::Result<Vec<Vec3>, String> {
    // Header: version line, title line, ASCII|BINARY, then sections.
    let mut pos = 0usize;
    let mut line_no = 0usize;
    let mut next_line = |pos: &mut usize| -> Option<String> {
        if *pos >= bytes.len() {
            return None;
        }
        let len = bytes[*pos..]
            .iter()
            .position(|&b| b == b'\n')
            .unwrap_or(bytes.len() - *pos);
        let line = String::from_utf8_lossy(&bytes[*pos..*pos + len])
            .trim()
            .to_owned();
        *pos += len + 1;
        line_no += 1;
        Some(line)
    };
    next_line(&mut pos);
    next_line(&mut pos).ok_or("file ends after the version line")?;
    let format = next_line(&mut pos).ok_or("file ends before ASCII/BINARY")?;
    let binary = match format.to_ascii_uppercase().as_str() {
        "ASCII" => false,
        "BINARY" => true,
        other => return Err(format!("line 3: expected ASCII or BINARY, found `{other}`")),
    };
    let mut dataset = None;
    loop {
        let line = next_line(&mut pos).ok_or("no POINTS section")?;
        let words: Vec<&str> = line.split_whitespace().collect();
        match words.as_slice() {
            [] => {}
            ["DATASET", kind] => {
                let kind = kind.to_ascii_uppercase();
                if kind != "POLYDATA" && kind != "UNSTRUCTURED_GRID" {
                    return Err(format!(
                        "DATASET {kind} is not supported (POLYDATA or UNSTRUCTURED_GRID)"
                    ));
                }
                dataset = Some(kind);
            }
            ["POINTS", count, kind] => {
                if dataset.is_none() {
                    return Err("POINTS before DATASET".to_owned());
                }
                let n: usize = count
                    .parse()
                    .map_err(|_| format!("bad POINTS count `{count}`"))?;
                let kind = Scalar::from_vtk_legacy(kind)
                    .ok_or_else(|| format!("POINTS type `{kind}` is not supported"))?;
                return if binary {
                    vtk_binary(&bytes[pos.min(bytes.len())..], n, kind)
                } else {
                    vtk_ascii(&bytes[pos.min(bytes.len())..], n)
                };
            }
            _ => {}
        }
    }
}

fn vtk_binary(data: &[u8], n: usize, kind: Scalar) -> std::result::Result<Vec<Vec3>, String> {
    let size = kind.size();
    let need = n.saturating_mul(3).saturating_mul(size);
    if data.len() < need {
        return Err(format!(
            "POINTS data ends early (truncated file?): {n} points need {need} bytes, {} present",
            data.len()
        ));
    }
    Ok((0..n)
        .map(|i| {
            let v = |k: usize| kind.decode(&data[(3 * i + k) * size..], true) as f32;
            Vec3::new(v(0), v(1), v(2))
        })
        .collect())
}

fn vtk_ascii(data: &[u8], n: usize) -> std::result::Result<Vec<Vec3>, String> {
    let text = String::from_utf8_lossy(data);
    let mut tokens = text.split_ascii_whitespace();
    let mut out = Vec::with_capacity(n.min(1 << 24));
    for i in 0..n {
        let mut c = [0.0f32; 3];
        for v in &mut c {
            let t = tokens
                .next()
                .ok_or_else(|| format!("POINTS data ends early, at point {i} of {n}"))?;
            *v = t
                .parse()
                .map_err(|_| format!("point {i}: `{t}` is not a number"))?;
        }
        out.push(Vec3::from_array(c));
    }
    Ok(out)
}
