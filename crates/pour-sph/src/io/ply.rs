//! Particle frames as binary little-endian PLY: one `vertex` element with float32
//! properties `x y z vx vy vz density pressure` and uint32 `id`, which Blender and
//! Python's plyfile/meshio/trimesh read as point clouds with attributes.

use super::atomic::write_atomic;
use super::frame::ParticleFrame;
use crate::Result;
use crate::math::Vec3;
use std::io::Write;
use std::path::Path;

const COMMENT: &str = "comment pour particle frame: SI units (m, m/s, kg/m^3, Pa), z up\n";
const FLOATS: &str = "property float x\nproperty float y\nproperty float z\nproperty float vx\nproperty float vy\nproperty float vz\nproperty float density\nproperty float pressure\n";

/// The PLY header of a frame of `n` particles.
pub fn particle_header(n: usize) -> String {
    format!(
        "ply\nformat binary_little_endian 1.0\n{COMMENT}element vertex {n}\n{FLOATS}property uint id\nend_header\n"
    )
}

/// The header of frames written before the `id` column (read, never written).
fn header_without_id(n: usize) -> String {
    format!(
        "ply\nformat binary_little_endian 1.0\n{COMMENT}element vertex {n}\n{FLOATS}end_header\n"
    )
}

/// Writes `frame` to `path`, atomically.
pub fn write_frame(path: &Path, frame: &ParticleFrame) -> Result<()> {
    write_atomic(path, |w| {
        w.write_all(particle_header(frame.len()).as_bytes())?;
        let mut record = [0u8; 36];
        for i in 0..frame.len() {
            let (x, v) = (frame.position[i], frame.velocity[i]);
            let values = [
                x.x,
                x.y,
                x.z,
                v.x,
                v.y,
                v.z,
                frame.density[i],
                frame.pressure[i],
            ];
            for (k, value) in values.iter().enumerate() {
                record[4 * k..4 * k + 4].copy_from_slice(&value.to_le_bytes());
            }
            record[32..].copy_from_slice(&frame.id[i].to_le_bytes());
            w.write_all(&record)?;
        }
        Ok(())
    })
}

/// Parses a frame written by [`write_frame`] (or by versions before the `id` column).
pub fn parse_frame(bytes: &[u8]) -> std::result::Result<ParticleFrame, String> {
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .ok_or("not a PLY file: no `end_header`")?
        + 11;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| "header is not text")?;
    let n: usize = header
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .and_then(|v| v.trim().parse().ok())
        .ok_or("no `element vertex N` line")?;
    let record = if header == particle_header(n) {
        36
    } else if header == header_without_id(n) {
        32
    } else {
        return Err("not a pour particle frame (expected binary little-endian float x y z vx vy vz density pressure, uint id)".into());
    };
    let body = &bytes[end..];
    if n.checked_mul(record) != Some(body.len()) {
        return Err(format!(
            "{} bytes of data for {n} particles: expected {} (truncated file?)",
            body.len(),
            n.saturating_mul(record)
        ));
    }
    let mut frame = ParticleFrame::default();
    for (row, r) in body.chunks_exact(record).enumerate() {
        let f = |k: usize| f32::from_le_bytes([r[4 * k], r[4 * k + 1], r[4 * k + 2], r[4 * k + 3]]);
        frame.position.push(Vec3::new(f(0), f(1), f(2)));
        frame.velocity.push(Vec3::new(f(3), f(4), f(5)));
        frame.density.push(f(6));
        frame.pressure.push(f(7));
        frame.id.push(if record == 36 {
            u32::from_le_bytes([r[32], r[33], r[34], r[35]])
        } else {
            row as u32
        });
    }
    Ok(frame)
}
