//! Particle frames as binary little-endian PLY: one `vertex` element with float32
//! properties `x y z vx vy vz density pressure`, which ParaView, Blender and Python's
//! plyfile/meshio/trimesh read as point clouds with attributes.

use super::atomic::write_atomic;
use crate::Result;
use crate::particles::Particles;
use std::io::Write;
use std::path::Path;

/// The PLY header of a frame of `n` particles.
pub fn particle_header(n: usize) -> String {
    format!(
        "ply\nformat binary_little_endian 1.0\ncomment pour particle frame: SI units (m, m/s, kg/m^3, Pa), z up\nelement vertex {n}\nproperty float x\nproperty float y\nproperty float z\nproperty float vx\nproperty float vy\nproperty float vz\nproperty float density\nproperty float pressure\nend_header\n"
    )
}

/// Writes the particles to `path`, atomically.
pub fn write_particle_frame(path: &Path, particles: &Particles) -> Result<()> {
    write_atomic(path, |w| {
        w.write_all(particle_header(particles.len()).as_bytes())?;
        let mut record = [0u8; 32];
        // In creation order, whatever order the simulation keeps them in.
        for i in particles.slots_by_id() {
            let i = i as usize;
            let (x, v) = (particles.position[i], particles.velocity[i]);
            let values = [
                x.x,
                x.y,
                x.z,
                v.x,
                v.y,
                v.z,
                particles.density[i],
                particles.pressure[i],
            ];
            for (k, value) in values.iter().enumerate() {
                record[4 * k..4 * k + 4].copy_from_slice(&value.to_le_bytes());
            }
            w.write_all(&record)?;
        }
        Ok(())
    })
}

/// A particle frame read back: the columns of [`write_particle_frame`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleFrame {
    /// Positions (m).
    pub position: Vec<crate::math::Vec3>,
    /// Velocities (m/s).
    pub velocity: Vec<crate::math::Vec3>,
    /// Densities (kg/m³).
    pub density: Vec<f32>,
    /// Pressures (Pa).
    pub pressure: Vec<f32>,
}

/// Reads a frame written by [`write_particle_frame`]; any other file is an error that
/// names it (use [`super::points_in::read_points`] for positions from other programs).
pub fn read_particle_frame(path: &Path) -> Result<ParticleFrame> {
    let bytes = std::fs::read(path).map_err(|e| crate::Error::io(path, e))?;
    let bad = |message: String| crate::Error::Parse {
        file: path.display().to_string(),
        message,
    };
    let end = bytes
        .windows(11)
        .position(|w| w == b"end_header\n")
        .ok_or_else(|| bad("not a PLY file: no `end_header`".into()))?
        + 11;
    let header =
        std::str::from_utf8(&bytes[..end]).map_err(|_| bad("header is not text".into()))?;
    let n: usize = header
        .lines()
        .find_map(|l| l.strip_prefix("element vertex "))
        .and_then(|v| v.trim().parse().ok())
        .ok_or_else(|| bad("no `element vertex N` line".into()))?;
    if header != particle_header(n) {
        return Err(bad("not a pour particle frame (expected binary little-endian float x y z vx vy vz density pressure)".into()));
    }
    let body = &bytes[end..];
    if n.checked_mul(32) != Some(body.len()) {
        return Err(bad(format!(
            "{} bytes of data for {n} particles: expected {}",
            body.len(),
            n * 32
        )));
    }
    let mut frame = ParticleFrame::default();
    for record in body.chunks_exact(32) {
        let f = |k: usize| {
            f32::from_le_bytes([
                record[4 * k],
                record[4 * k + 1],
                record[4 * k + 2],
                record[4 * k + 3],
            ])
        };
        frame
            .position
            .push(crate::math::Vec3::new(f(0), f(1), f(2)));
        frame
            .velocity
            .push(crate::math::Vec3::new(f(3), f(4), f(5)));
        frame.density.push(f(6));
        frame.pressure.push(f(7));
    }
    Ok(frame)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_round_trip_and_bad_files_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let mut p = Particles::new(0.02);
        p.push(
            crate::math::Vec3::new(1.0, 2.0, 3.0),
            crate::math::Vec3::new(-1.0, 0.5, 0.0),
            1000.0,
        );
        p.push(
            crate::math::Vec3::new(0.0, -2.0, 0.25),
            crate::math::Vec3::ZERO,
            998.0,
        );
        let path = dir.path().join("f.ply");
        write_particle_frame(&path, &p).unwrap();
        let back = read_particle_frame(&path).unwrap();
        assert_eq!(back.position, p.position);
        assert_eq!(back.velocity, p.velocity);
        assert_eq!(back.density, p.density);
        let bytes = std::fs::read(&path).unwrap();
        std::fs::write(&path, &bytes[..bytes.len() - 3]).unwrap();
        let e = read_particle_frame(&path).unwrap_err().to_string();
        assert!(e.contains("f.ply") && e.contains("bytes"), "{e}");
        std::fs::write(&path, b"junk").unwrap();
        assert!(read_particle_frame(&path).is_err());
    }
}
