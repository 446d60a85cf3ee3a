//! Particle frames in every format a run writes: VTU (ParaView, VTK, PyVista, meshio),
//! PLY (Blender, trimesh, plyfile, meshio) and classic BGEO (Houdini, partio,
//! splashsurf), each with the same columns: position, `velocity`, `density`,
//! `pressure` and `id` (the particle's number in order of creation, stable across
//! frames). Rows are in id order in every format.

use super::bgeo::{self, BgeoAttribute};
use super::vtu::{self, Cells, NamedArray, PointArray};
use super::{ply, write_atomic};
use crate::error::{Error, Result};
use crate::math::Vec3;
use crate::particles::Particles;
use std::path::Path;

/// A particle file format.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParticleFormat {
    /// VTK XML unstructured grid, binary appended.
    Vtu,
    /// Binary little-endian PLY.
    Ply,
    /// Houdini classic binary geometry.
    Bgeo,
}

impl ParticleFormat {
    /// Every format.
    pub const ALL: [ParticleFormat; 3] = [Self::Vtu, Self::Ply, Self::Bgeo];

    /// The file extension (no dot).
    pub fn extension(self) -> &'static str {
        match self {
            Self::Vtu => "vtu",
            Self::Ply => "ply",
            Self::Bgeo => "bgeo",
        }
    }

    /// The format of a file name's extension (any case), if it is one.
    pub fn from_path(path: &Path) -> Option<Self> {
        let ext = path.extension()?.to_string_lossy().to_ascii_lowercase();
        Self::ALL.into_iter().find(|f| f.extension() == ext)
    }
}

/// One frame's particles, in id order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParticleFrame {
    /// Positions (m).
    pub position: Vec<Vec3>,
    /// Velocities (m/s).
    pub velocity: Vec<Vec3>,
    /// Densities (kg/m³).
    pub density: Vec<f32>,
    /// Pressures (Pa).
    pub pressure: Vec<f32>,
    /// Particle numbers in order of creation.
    pub id: Vec<u32>,
}

impl ParticleFrame {
    /// The particles' columns in id order.
    pub fn of(particles: &Particles) -> Self {
        let slots = particles.slots_by_id();
        let ids_valid = particles.id.len() == particles.len();
        let pick = |s: &u32| s.to_owned() as usize;
        Self {
            position: slots.iter().map(|s| particles.position[pick(s)]).collect(),
            velocity: slots.iter().map(|s| particles.velocity[pick(s)]).collect(),
            density: slots.iter().map(|s| particles.density[pick(s)]).collect(),
            pressure: slots.iter().map(|s| particles.pressure[pick(s)]).collect(),
            id: if ids_valid {
                slots.iter().map(|s| particles.id[pick(s)]).collect()
            } else {
                (0..particles.len() as u32).collect()
            },
        }
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Writes the frame to `path` in the format of its extension (`.vtu`, `.ply`,
    /// `.bgeo`), atomically; `time_s` goes into the VTU's `TimeValue`.
    pub fn write(&self, path: &Path, time_s: f64) -> Result<()> {
        let format = ParticleFormat::from_path(path).ok_or_else(|| {
            Error::invalid(
                path.display().to_string(),
                "extension",
                "particle files end in .vtu, .ply or .bgeo",
            )
        })?;
        let velocity: Vec<f32> = self.velocity.iter().flat_map(|v| v.to_array()).collect();
        match format {
            ParticleFormat::Vtu => write_atomic(path, |w| {
                vtu::write_vtu(
                    w,
                    &self.position,
                    &[
                        PointArray::F32 {
                            name: "velocity",
                            components: 3,
                            values: &velocity,
                        },
                        PointArray::F32 {
                            name: "density",
                            components: 1,
                            values: &self.density,
                        },
                        PointArray::F32 {
                            name: "pressure",
                            components: 1,
                            values: &self.pressure,
                        },
                        PointArray::U32 {
                            name: "id",
                            values: &self.id,
                        },
                    ],
                    Cells::Vertices,
                    Some(time_s),
                )
            }),
            ParticleFormat::Ply => ply::write_frame(path, self),
            ParticleFormat::Bgeo => {
                let id: Vec<i32> = self.id.iter().map(|&i| i as i32).collect();
                write_atomic(path, |w| {
                    bgeo::write_bgeo(
                        w,
                        &self.position,
                        &[
                            BgeoAttribute::Float {
                                name: "v",
                                components: 3,
                                values: &velocity,
                            },
                            BgeoAttribute::Float {
                                name: "density",
                                components: 1,
                                values: &self.density,
                            },
                            BgeoAttribute::Float {
                                name: "pressure",
                                components: 1,
                                values: &self.pressure,
                            },
                            BgeoAttribute::Int {
                                name: "id",
                                values: &id,
                            },
                        ],
                    )
                })
            }
        }
    }
}

/// Writes `particles` to `path` in the format of its extension, atomically, in id order.
pub fn write_particle_frame(path: &Path, particles: &Particles, time_s: f64) -> Result<()> {
    ParticleFrame::of(particles).write(path, time_s)
}

/// Reads a particle frame written by this program, in any of its formats (recognised by
/// the file's first bytes). Velocity, density and pressure must be present; a missing
/// `id` (frames of older versions) is taken as the row number.
pub fn read_particle_frame(path: &Path) -> Result<ParticleFrame> {
    let bytes = super::read_limited(path)?;
    let bad = |message: String| Error::Parse {
        file: path.display().to_string(),
        message,
    };
    if bytes.starts_with(b"ply") {
        return ply::parse_frame(&bytes).map_err(bad);
    }
    let (position, columns): (Vec<Vec3>, Vec<NamedArray>) =
        if bytes.starts_with(b"Bgeo") || bytes.starts_with(&[0x1f, 0x8b]) {
            let b = bgeo::parse_bgeo(&bytes).map_err(bad)?;
            let mut attributes = b.attributes;
            for a in &mut attributes {
                if a.0 == "v" {
                    a.0 = "velocity".into();
                }
            }
            (b.points, attributes)
        } else if looks_like_xml(&bytes) {
            let v = vtu::parse_vtu(&bytes).map_err(bad)?;
            (v.points, v.arrays)
        } else {
            return Err(bad(
                "not a particle frame of this program (VTU, PLY or BGEO)".into(),
            ));
        };
    let n = position.len();
    let column = |name: &str, comps: usize| -> Result<&[f64]> {
        columns
            .iter()
            .find(|(c, k, v)| c == name && *k == comps && v.len() == n * comps)
            .map(|(_, _, v)| v.as_slice())
            .ok_or_else(|| {
                bad(format!(
                    "no `{name}` array of {comps} component(s) per point"
                ))
            })
    };
    let velocity = column("velocity", 3)?
        .chunks_exact(3)
        .map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32))
        .collect();
    let as_f32 = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
    Ok(ParticleFrame {
        velocity,
        density: as_f32(column("density", 1)?),
        pressure: as_f32(column("pressure", 1)?),
        id: match column("id", 1) {
            Ok(ids) => ids.iter().map(|&i| i as u32).collect(),
            Err(_) => (0..n as u32).collect(),
        },
        position,
    })
}

/// Whether the bytes start (after blanks) with an XML declaration or a `<VTKFile`.
pub(crate) fn looks_like_xml(bytes: &[u8]) -> bool {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(0);
    bytes[start..].starts_with(b"<?xml") || bytes[start..].starts_with(b"<VTKFile")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_format_round_trips_every_column_in_id_order() {
        let dir = tempfile::tempdir().unwrap();
        let mut p = Particles::new(0.02);
        p.push(Vec3::new(1.0, 2.0, 3.0), Vec3::new(-1.0, 0.5, 0.0), 1000.0);
        p.push(Vec3::new(0.0, -2.0, 0.25), Vec3::ZERO, 998.0);
        p.push(Vec3::new(0.5, 0.5, 0.5), Vec3::Z, 1001.0);
        p.pressure = vec![10.0, -5.0, 2.5];
        // Memory order differs from creation order: files are still in id order.
        let mut scratch = crate::particles::PermuteScratch::default();
        p.permute(&[2, 0, 1], &mut scratch);
        let expected = ParticleFrame::of(&p);
        assert_eq!(expected.id, vec![0, 1, 2]);
        for format in ParticleFormat::ALL {
            let path = dir.path().join(format!("f.{}", format.extension()));
            write_particle_frame(&path, &p, 0.5).unwrap();
            let back = read_particle_frame(&path).unwrap();
            assert_eq!(back, expected, "{format:?}");
            let bytes = std::fs::read(&path).unwrap();
            std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
            let e = read_particle_frame(&path).unwrap_err().to_string();
            assert!(e.contains("f."), "{format:?}: {e}");
        }
        let junk = dir.path().join("junk.ply");
        std::fs::write(&junk, b"junk").unwrap();
        assert!(read_particle_frame(&junk).is_err());
    }
}
