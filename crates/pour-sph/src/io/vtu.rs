//! VTK XML unstructured grids (`.vtu`) and their time collections (`.pvd`, `.series`),
//! as ParaView, VTK/PyVista and meshio read them.
//!
//! Written: little-endian, `header_type="UInt64"`, every array in one raw appended block
//! (the smallest and fastest form VTK reads), Int32 cell indices where they fit, a
//! `TimeValue` field with the simulated time, and cells (one vertex per particle, or the
//! mesh's triangles) so that every reader shows the points without a filter.
//!
//! Read ([`parse_vtu`]): one piece's `Points` and named point arrays, stored `ascii`,
//! `binary` (base64, UInt32 or UInt64 headers) or `appended` (raw or base64), Float32 or
//! Float64 (and integer types for point arrays), little- or big-endian. Compressed
//! arrays are refused with a message that says so.

use super::GrowingFile;
use super::scalar::Scalar;
use crate::error::{Error, Result};
use crate::math::Vec3;
use std::io::Write;
use std::path::Path;

/// One point array to write: a name, and its values with their component count.
pub enum PointArray<'a> {
    /// Float32 values, `components` per point.
    F32 {
        /// Array name.
        name: &'a str,
        /// Components per point (1 or 3).
        components: usize,
        /// `components × n` values.
        values: &'a [f32],
    },
    /// UInt32 values, one per point.
    U32 {
        /// Array name.
        name: &'a str,
        /// `n` values.
        values: &'a [u32],
    },
}

/// The cells of a grid to write.
pub enum Cells<'a> {
    /// One `VTK_VERTEX` per point, so point clouds show as they are.
    Vertices,
    /// Triangles (`VTK_TRIANGLE`), counter-clockwise from outside.
    Triangles(&'a [[u32; 3]]),
}

/// Writes `points` with `arrays` and `cells` as binary VTU to `w`; `time_s`, when given,
/// goes into the `TimeValue` field.
pub fn write_vtu(
    w: &mut impl Write,
    points: &[Vec3],
    arrays: &[PointArray],
    cells: Cells,
    time_s: Option<f64>,
) -> std::io::Result<()> {
    let n = points.len();
    let (n_cells, cell_len) = match cells {
        Cells::Vertices => (n, 1usize),
        Cells::Triangles(t) => (t.len(), 3usize),
    };
    // Byte sizes of the appended arrays, in the order they are written.
    let mut sizes: Vec<usize> = arrays
        .iter()
        .map(|a| match a {
            PointArray::F32 { values, .. } => 4 * values.len(),
            PointArray::U32 { values, .. } => 4 * values.len(),
        })
        .collect();
    // Int32 indices where they fit (half the bytes of Int64; VTK reads either).
    let wide = n_cells.saturating_mul(cell_len) > i32::MAX as usize;
    let index_bytes = if wide { 8 } else { 4 };
    let index_type = if wide { "Int64" } else { "Int32" };
    sizes.push(12 * n);
    sizes.push(index_bytes * n_cells * cell_len);
    sizes.push(index_bytes * n_cells);
    sizes.push(n_cells);
    let mut offsets = Vec::with_capacity(sizes.len());
    let mut at = 0usize;
    for s in &sizes {
        offsets.push(at);
        at += 8 + s;
    }
    writeln!(w, "<?xml version=\"1.0\"?>")?;
    writeln!(
        w,
        "<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">"
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    if let Some(t) = time_s {
        writeln!(
            w,
            "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" NumberOfTuples=\"1\" format=\"ascii\">{t}</DataArray>\n    </FieldData>"
        )?;
    }
    writeln!(
        w,
        "    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n_cells}\">"
    )?;
    let scalars = arrays.iter().find_map(|a| match a {
        PointArray::F32 {
            name,
            components: 1,
            ..
        } => Some(*name),
        _ => None,
    });
    let vectors = arrays.iter().find_map(|a| match a {
        PointArray::F32 {
            name,
            components: 3,
            ..
        } => Some(*name),
        _ => None,
    });
    write!(w, "      <PointData")?;
    if let Some(s) = scalars {
        write!(w, " Scalars=\"{s}\"")?;
    }
    if let Some(v) = vectors {
        write!(w, " Vectors=\"{v}\"")?;
    }
    writeln!(w, ">")?;
    for (a, off) in arrays.iter().zip(&offsets) {
        let (ty, name, comps) = match a {
            PointArray::F32 {
                name, components, ..
            } => ("Float32", *name, *components),
            PointArray::U32 { name, .. } => ("UInt32", *name, 1),
        };
        writeln!(
            w,
            "        <DataArray type=\"{ty}\" Name=\"{name}\" NumberOfComponents=\"{comps}\" format=\"appended\" offset=\"{off}\"/>"
        )?;
    }
    writeln!(w, "      </PointData>")?;
    let k = arrays.len();
    writeln!(
        w,
        "      <Points>\n        <DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\"/>\n      </Points>",
        offsets[k]
    )?;
    writeln!(
        w,
        "      <Cells>\n        <DataArray type=\"{index_type}\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>\n        <DataArray type=\"{index_type}\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>\n        <DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/>\n      </Cells>",
        offsets[k + 1],
        offsets[k + 2],
        offsets[k + 3]
    )?;
    writeln!(w, "    </Piece>\n  </UnstructuredGrid>")?;
    write!(w, "  <AppendedData encoding=\"raw\">\n   _")?;
    for (a, size) in arrays.iter().zip(&sizes) {
        w.write_all(&(*size as u64).to_le_bytes())?;
        match a {
            PointArray::F32 { values, .. } => {
                for v in *values {
                    w.write_all(&v.to_le_bytes())?;
                }
            }
            PointArray::U32 { values, .. } => {
                for v in *values {
                    w.write_all(&v.to_le_bytes())?;
                }
            }
        }
    }
    w.write_all(&(sizes[k] as u64).to_le_bytes())?;
    for p in points {
        for c in p.to_array() {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    w.write_all(&(sizes[k + 1] as u64).to_le_bytes())?;
    let mut index = |i: i64| {
        if wide {
            w.write_all(&i.to_le_bytes())
        } else {
            w.write_all(&(i as i32).to_le_bytes())
        }
    };
    match cells {
        Cells::Vertices => {
            for i in 0..n as i64 {
                index(i)?;
            }
        }
        Cells::Triangles(t) => {
            for tri in t {
                for &i in tri {
                    index(i as i64)?;
                }
            }
        }
    }
    w.write_all(&(sizes[k + 2] as u64).to_le_bytes())?;
    let mut index = |i: i64| {
        if wide {
            w.write_all(&i.to_le_bytes())
        } else {
            w.write_all(&(i as i32).to_le_bytes())
        }
    };
    for c in 1..=n_cells as i64 {
        index(c * cell_len as i64)?;
    }
    w.write_all(&(sizes[k + 3] as u64).to_le_bytes())?;
    let cell_type: u8 = match cells {
        Cells::Vertices => 1,
        Cells::Triangles(_) => 5,
    };
    for _ in 0..n_cells {
        w.write_all(&[cell_type])?;
    }
    writeln!(w, "\n  </AppendedData>\n</VTKFile>")
}

/// One dataset of a time collection: the file (relative to the collection) and its time.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeStep {
    /// Path relative to the collection file, `/`-separated.
    pub file: String,
    /// Simulated time (s).
    pub time_s: f64,
    /// The part (several data sets at one time: one per solid).
    pub part: u32,
}

/// A ParaView collection (`.pvd`) of `steps`, created atomically and kept open to grow
/// by [`pvd_entry`]s.
pub fn create_pvd(path: &Path, steps: &[TimeStep]) -> Result<GrowingFile> {
    let entries: Vec<String> = steps.iter().map(pvd_entry).collect();
    GrowingFile::create(
        path,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
        &entries,
        "",
        "  </Collection>\n</VTKFile>\n",
    )
}

/// One data set of a `.pvd` collection, a line.
pub fn pvd_entry(s: &TimeStep) -> String {
    format!(
        "    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>\n",
        s.time_s,
        s.part,
        xml_escape(&s.file)
    )
}

/// Writes a ParaView collection (`.pvd`) of `steps`, atomically.
pub fn write_pvd(path: &Path, steps: &[TimeStep]) -> Result<()> {
    create_pvd(path, steps).map(drop)
}

/// A ParaView file series (`NAME.vtu.series`, JSON) of `steps`, created atomically and
/// kept open to grow by [`series_entry`]s.
pub fn create_series(path: &Path, steps: &[TimeStep]) -> Result<GrowingFile> {
    let entries: Vec<String> = steps.iter().map(series_entry).collect();
    GrowingFile::create(
        path,
        "{\n  \"file-series-version\": \"1.0\",\n  \"files\": [\n",
        &entries,
        ",\n",
        "\n  ]\n}\n",
    )
}

/// One file of a `.series`, a JSON object.
pub fn series_entry(s: &TimeStep) -> String {
    format!(
        "    {}",
        serde_json::json!({ "name": s.file, "time": s.time_s })
    )
}

/// Writes a ParaView file series (`NAME.vtu.series`, JSON) of `steps`, atomically.
pub fn write_series(path: &Path, steps: &[TimeStep]) -> Result<()> {
    create_series(path, steps).map(drop)
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// A named per-point array read from a file: (name, components, values).
pub type NamedArray = (String, usize, Vec<f64>);

/// What [`parse_vtu`] found: the points and every point array it could decode
/// (name, components, values as f64).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct VtuPoints {
    /// Positions (m).
    pub points: Vec<Vec3>,
    /// Point arrays: (name, components, values).
    pub arrays: Vec<NamedArray>,
    /// The `TimeValue` field, if present.
    pub time_s: Option<f64>,
}

impl VtuPoints {
    /// The point array `name` with `components` components, if present and complete.
    pub fn array(&self, name: &str, components: usize) -> Option<&[f64]> {
        self.arrays
            .iter()
            .find(|(n, c, v)| {
                n == name && *c == components && v.len() == components * self.points.len()
            })
            .map(|(_, _, v)| v.as_slice())
    }
}

/// Reads a VTU file's points and point arrays.
pub fn read_vtu(path: &Path) -> Result<VtuPoints> {
    let bytes = super::read_limited(path)?;
    parse_vtu(&bytes).map_err(|message| Error::Parse {
        file: path.display().to_string(),
        message,
    })
}

/// A tag's attributes.
fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let mut rest = tag;
    while let Some(at) = rest.find(name) {
        let before_ok = at == 0 || rest.as_bytes()[at - 1].is_ascii_whitespace();
        let after = &rest[at + name.len()..];
        let after_trim = after.trim_start();
        if before_ok && after_trim.starts_with('=') {
            let value = after_trim[1..].trim_start();
            let quote = value.chars().next()?;
            if quote == '"' || quote == '\'' {
                let end = value[1..].find(quote)?;
                return Some(&value[1..1 + end]);
            }
            return None;
        }
        rest = &rest[at + name.len()..];
    }
    None
}

/// A `<DataArray>` tag and its inline text.
struct ArrayTag<'a> {
    tag: &'a str,
    text: &'a str,
}

/// Parses the points and point arrays of the first piece of a VTU file's bytes.
pub fn parse_vtu(bytes: &[u8]) -> std::result::Result<VtuPoints, String> {
    // The XML part ends where raw appended data begins (binary bytes follow `_`).
    let appended_at = find(bytes, b"<AppendedData");
    let xml_end = appended_at.unwrap_or(bytes.len());
    let xml = std::str::from_utf8(&bytes[..xml_end])
        .map_err(|_| "the XML part is not UTF-8 text".to_owned())?;
    let file_tag = tag_at(xml, "<VTKFile").ok_or("not a VTK XML file: no <VTKFile> element")?;
    if let Some(kind) = attribute(file_tag, "type")
        && kind != "UnstructuredGrid"
        && kind != "PolyData"
    {
        return Err(format!(
            "VTKFile type `{kind}` is not supported (UnstructuredGrid or PolyData)"
        ));
    }
    if let Some(c) = attribute(file_tag, "compressor") {
        return Err(format!(
            "compressed arrays ({c}) are not supported; write the file uncompressed"
        ));
    }
    let big = attribute(file_tag, "byte_order") == Some("BigEndian");
    let header64 = attribute(file_tag, "header_type") == Some("UInt64");
    // The appended block: raw bytes after `_`, or base64 text.
    let appended: Option<(Vec<u8>, bool)> = match appended_at {
        None => None,
        Some(at) => {
            let rest = &bytes[at..];
            let close = rest
                .iter()
                .position(|&b| b == b'>')
                .ok_or("<AppendedData> is not closed")?;
            let tag = std::str::from_utf8(&rest[..close]).map_err(|_| "bad <AppendedData>")?;
            let raw = attribute(tag, "encoding") != Some("base64");
            let under = rest[close..]
                .iter()
                .position(|&b| b == b'_')
                .ok_or("<AppendedData> has no `_` marker")?;
            let data = &rest[close + under + 1..];
            if raw {
                Some((data.to_vec(), true))
            } else {
                let end = find(data, b"</AppendedData>").unwrap_or(data.len());
                let text = std::str::from_utf8(&data[..end]).map_err(|_| "bad base64")?;
                Some((text.trim().as_bytes().to_vec(), false))
            }
        }
    };
    let piece_at = xml.find("<Piece").ok_or("no <Piece> element")?;
    let piece_tag = tag_at(&xml[piece_at..], "<Piece").ok_or("bad <Piece>")?;
    let n: usize = attribute(piece_tag, "NumberOfPoints")
        .ok_or("<Piece> has no NumberOfPoints")?
        .trim()
        .parse()
        .map_err(|_| "NumberOfPoints is not a count".to_owned())?;
    let piece = &xml[piece_at..];
    let decode = |a: &ArrayTag, what: &str| -> std::result::Result<(usize, Vec<f64>), String> {
        let ty_name = attribute(a.tag, "type").ok_or(format!("{what}: no type"))?;
        let ty = Scalar::from_vtk_xml(ty_name)
            .ok_or(format!("{what}: type `{ty_name}` is not supported"))?;
        let comps: usize = attribute(a.tag, "NumberOfComponents")
            .map(|c| {
                c.trim()
                    .parse()
                    .map_err(|_| format!("{what}: bad NumberOfComponents"))
            })
            .transpose()?
            .unwrap_or(1);
        let count = n
            .checked_mul(comps)
            .ok_or(format!("{what}: too many values"))?;
        let format = attribute(a.tag, "format").unwrap_or("ascii");
        let values = match format {
            "ascii" => {
                let mut out = Vec::with_capacity(count.min(1 << 24));
                for t in a.text.split_ascii_whitespace().take(count) {
                    out.push(
                        t.parse::<f64>()
                            .map_err(|_| format!("{what}: `{t}` is not a number"))?,
                    );
                }
                out
            }
            "binary" => {
                let raw = base64_decode(a.text.trim())
                    .ok_or(format!("{what}: the base64 data is malformed"))?;
                let h = if header64 { 8 } else { 4 };
                if raw.len() < h {
                    return Err(format!("{what}: data ends before its size header"));
                }
                decode_values(&raw[h..], ty, count, big, what)?
            }
            "appended" => {
                let (data, raw) = appended
                    .as_ref()
                    .ok_or(format!("{what}: format appended but no <AppendedData>"))?;
                let off: usize = attribute(a.tag, "offset")
                    .ok_or(format!("{what}: appended without an offset"))?
                    .trim()
                    .parse()
                    .map_err(|_| format!("{what}: bad offset"))?;
                let h = if header64 { 8 } else { 4 };
                if *raw {
                    if off.checked_add(h).is_none_or(|e| e > data.len()) {
                        return Err(format!("{what}: offset {off} is past the data"));
                    }
                    decode_values(&data[off + h..], ty, count, big, what)?
                } else {
                    // base64 appended: each array is its own base64 run from `offset`.
                    let text = data
                        .get(off..)
                        .ok_or(format!("{what}: offset past the data"))?;
                    let need = (h + count * ty.size()).div_ceil(3) * 4;
                    let run = &text[..need.min(text.len())];
                    let raw = base64_decode(std::str::from_utf8(run).map_err(|_| "bad base64")?)
                        .ok_or(format!("{what}: the base64 data is malformed"))?;
                    decode_values(raw.get(h..).unwrap_or(&[]), ty, count, big, what)?
                }
            }
            other => return Err(format!("{what}: format `{other}` is not supported")),
        };
        if values.len() != count {
            return Err(format!(
                "{what}: {} values for {n} points of {comps} components (truncated file?)",
                values.len()
            ));
        }
        Ok((comps, values))
    };
    let points_at = piece.find("<Points").ok_or("the piece has no <Points>")?;
    let points_arr = data_arrays(&piece[points_at..])
        .into_iter()
        .next()
        .ok_or("<Points> has no <DataArray>")?;
    let (comps, coords) = decode(&points_arr, "Points")?;
    if comps != 3 {
        return Err(format!("Points have {comps} components, expected 3"));
    }
    let mut out = VtuPoints {
        points: coords
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
            .collect(),
        ..Default::default()
    };
    if let Some(pd_at) = piece.find("<PointData") {
        let pd = &piece[pd_at..];
        let pd = &pd[..pd.find("</PointData>").unwrap_or(0)];
        for a in data_arrays(pd) {
            let name = attribute(a.tag, "Name").unwrap_or("").to_owned();
            if let Ok((c, v)) = decode(&a, &format!("point array `{name}`")) {
                out.arrays.push((name, c, v));
            }
        }
    }
    if let Some(fd_at) = xml.find("<FieldData") {
        let fd = &xml[fd_at..];
        let fd = &fd[..fd.find("</FieldData>").unwrap_or(0)];
        out.time_s = data_arrays(fd)
            .into_iter()
            .find(|a| attribute(a.tag, "Name") == Some("TimeValue"))
            .and_then(|a| a.text.split_ascii_whitespace().next()?.parse().ok());
    }
    Ok(out)
}

fn decode_values(
    data: &[u8],
    ty: Scalar,
    count: usize,
    big: bool,
    what: &str,
) -> std::result::Result<Vec<f64>, String> {
    let need = count.saturating_mul(ty.size());
    if data.len() < need {
        return Err(format!(
            "{what}: data ends early (truncated file?): {count} values need {need} bytes, {} present",
            data.len()
        ));
    }
    Ok(data[..need]
        .chunks_exact(ty.size())
        .map(|b| ty.decode(b, big))
        .collect())
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}

/// The text of the opening tag starting with `open` (`<Name`) up to its `>`.
fn tag_at<'a>(xml: &'a str, open: &str) -> Option<&'a str> {
    let at = xml.find(open)?;
    let end = xml[at..].find('>')?;
    Some(&xml[at..at + end])
}

/// The `<DataArray>` elements in `xml`, in order.
fn data_arrays(xml: &str) -> Vec<ArrayTag<'_>> {
    let mut out = Vec::new();
    let mut rest = xml;
    while let Some(at) = rest.find("<DataArray") {
        let Some(end) = rest[at..].find('>') else {
            break;
        };
        let tag = &rest[at..at + end];
        let after = &rest[at + end + 1..];
        if tag.ends_with('/') {
            out.push(ArrayTag { tag, text: "" });
            rest = after;
        } else {
            let close = after.find("</DataArray>").unwrap_or(after.len());
            out.push(ArrayTag {
                tag,
                text: &after[..close],
            });
            rest = &after[close..];
        }
    }
    out
}

/// Decodes standard base64 (with or without padding, whitespace ignored).
fn base64_decode(text: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(text.len() / 4 * 3);
    let (mut acc, mut bits) = (0u32, 0u32);
    for c in text.bytes() {
        let v = match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' => break,
            c if c.is_ascii_whitespace() => continue,
            _ => return None,
        };
        acc = (acc << 6) | v as u32;
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
            acc &= (1 << bits) - 1;
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn written_grids_read_back_with_their_arrays_and_time() {
        let points = [Vec3::new(1.0, 2.0, 3.0), Vec3::new(-0.5, 0.25, 4.5)];
        let density = [1000.0f32, 998.5];
        let velocity = [0.0f32, 0.0, -1.0, 0.5, 0.0, 0.0];
        let id = [7u32, 3];
        let mut bytes = Vec::new();
        write_vtu(
            &mut bytes,
            &points,
            &[
                PointArray::F32 {
                    name: "velocity",
                    components: 3,
                    values: &velocity,
                },
                PointArray::F32 {
                    name: "density",
                    components: 1,
                    values: &density,
                },
                PointArray::U32 {
                    name: "id",
                    values: &id,
                },
            ],
            Cells::Vertices,
            Some(0.04),
        )
        .unwrap();
        let back = parse_vtu(&bytes).unwrap();
        assert_eq!(back.points, points);
        assert_eq!(back.time_s, Some(0.04));
        assert_eq!(back.array("density", 1).unwrap(), &[1000.0, 998.5]);
        assert_eq!(back.array("id", 1).unwrap(), &[7.0, 3.0]);
        assert_eq!(back.array("velocity", 3).unwrap()[2], -1.0);
        // Truncated: an error that says so, no panic.
        let e = parse_vtu(&bytes[..bytes.len() - 120]).unwrap_err();
        assert!(e.contains("truncated") || e.contains("past"), "{e}");
    }

    #[test]
    fn ascii_and_base64_arrays_of_other_writers_are_read() {
        // Two points, Float64 ascii; then the same as inline base64 with UInt32 headers.
        let ascii = r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="0.1" byte_order="LittleEndian">
<UnstructuredGrid><Piece NumberOfPoints="2" NumberOfCells="0">
<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">
0 1 2 3 4 5
</DataArray></Points></Piece></UnstructuredGrid></VTKFile>"#;
        let p = parse_vtu(ascii.as_bytes()).unwrap();
        assert_eq!(p.points[1], Vec3::new(3.0, 4.0, 5.0));
        let mut raw = 24u32.to_le_bytes().to_vec();
        for v in [0.0f32, 1.0, 2.0, 3.0, 4.0, 5.0] {
            raw.extend(v.to_le_bytes());
        }
        let b64 = base64_encode(&raw);
        let inline = ascii.replace("Float64", "Float32").replace(
            "format=\"ascii\">\n0 1 2 3 4 5\n",
            &format!("format=\"binary\">{b64}"),
        );
        let p = parse_vtu(inline.as_bytes()).unwrap();
        assert_eq!(p.points[1], Vec3::new(3.0, 4.0, 5.0));
        let zipped = inline.replace(
            "byte_order=",
            "compressor=\"vtkZLibDataCompressor\" byte_order=",
        );
        assert!(
            parse_vtu(zipped.as_bytes())
                .unwrap_err()
                .contains("compress")
        );
    }

    fn base64_encode(bytes: &[u8]) -> String {
        const A: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
        let mut s = String::new();
        for c in bytes.chunks(3) {
            let b = [c[0], *c.get(1).unwrap_or(&0), *c.get(2).unwrap_or(&0)];
            let v = (b[0] as u32) << 16 | (b[1] as u32) << 8 | b[2] as u32;
            for k in 0..4 {
                if k <= c.len() {
                    s.push(A[(v >> (18 - 6 * k) & 63) as usize] as char);
                } else {
                    s.push('=');
                }
            }
        }
        s
    }
}
