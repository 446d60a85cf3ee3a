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
        for i in 0..particles.len() {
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
