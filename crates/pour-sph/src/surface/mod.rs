//! Surface reconstruction: from plain particle positions to a closed triangle mesh
//! (the paper's marching cubes, §4 step ⑦).
//!
//! The pipeline, one module each: [`field`] bins the particles into a sparse grid of
//! blocks and samples the SPH colour field on it (splatting each particle's kernel onto
//! a block's points in runs of fixed length, `splat`) → [`marching_cubes`] polygonises each
//! block with the consistent 256-case table of [`tables`] and stitches the pieces into
//! one welded [`TriangleMesh`] ([`mesh`]). Blocks are processed in parallel and joined
//! in a fixed order, so the mesh is the same, byte for byte, for any number of threads.
//!
//! The single entry point is [`reconstruct_surface`].

pub mod field;
pub mod marching_cubes;
pub mod mesh;
mod splat;
pub mod tables;

pub use mesh::TriangleMesh;

use crate::error::{Error, Result};
use crate::math::Vec3;
use field::{BLOCK_CELLS, BLOCK_LEN, BinnedParticles, MAX_CELL_COORD, block_coords, solid_colour};
use marching_cubes::{OWNED_EDGES, polygonise_block};
use rayon::prelude::*;
pub use splat::SampleScratch;

/// The signed distance (m) to solid obstacles, negative inside the solid. It must be
/// 1-Lipschitz (a true distance, or a lower bound of one, as unions and intersections of
/// distances are), and is called from several threads.
pub type Obstacle<'a> = &'a (dyn Fn(Vec3) -> f32 + Sync);

/// Parameters of [`reconstruct_surface`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceParams {
    /// Particle radius r (m): half the particle spacing.
    pub particle_radius_m: f32,
    /// Support radius h of the smoothing kernel (m); [`SurfaceParams::new`] takes 4 r,
    /// two particle spacings.
    pub support_radius_m: f32,
    /// Edge length of a marching-cubes cell (m); [`SurfaceParams::new`] takes r, half
    /// the particle spacing.
    pub cell_size_m: f32,
    /// Iso value of the colour field (dimensionless; 1 in the bulk of the liquid, 0 far
    /// from it); the surface separates values above it (liquid) from those below.
    pub iso_value: f32,
}

impl SurfaceParams {
    /// The default iso value.
    pub const DEFAULT_ISO_VALUE: f32 = 0.65;

    /// Defaults for particles of radius `particle_radius_m` (m): support 4 r, cell r,
    /// iso value [`Self::DEFAULT_ISO_VALUE`].
    pub fn new(particle_radius_m: f32) -> Self {
        Self {
            particle_radius_m,
            support_radius_m: 4.0 * particle_radius_m,
            cell_size_m: particle_radius_m,
            iso_value: Self::DEFAULT_ISO_VALUE,
        }
    }

    /// Checks that every value is finite and positive, the iso value below 1, the support
    /// at least twice the radius and the cell at most the support.
    pub fn validate(&self) -> Result<()> {
        let bad = |field: &str, message: &str| {
            Err(Error::invalid("<surface parameters>", field, message))
        };
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !positive(self.particle_radius_m) {
            return bad("particle_radius_m", "must be a positive length");
        }
        if !positive(self.support_radius_m) {
            return bad("support_radius_m", "must be a positive length");
        }
        if !positive(self.cell_size_m) {
            return bad("cell_size_m", "must be a positive length");
        }
        // Kernels that do not reach a neighbour at twice the radius (the spacing) leave
        // each particle a blob of its own; cells wider than the support step over it.
        if self.support_radius_m < 2.0 * self.particle_radius_m {
            return bad(
                "support_radius_m",
                "must be at least twice the particle radius (the spacing), so that neighbours' kernels overlap",
            );
        }
        if self.cell_size_m > self.support_radius_m {
            return bad(
                "cell_size_m",
                "must be at most the support radius, or the cells step over the particles",
            );
        }
        if self.support_radius_m / self.cell_size_m > 64.0 {
            return bad("cell_size_m", "must be at least 1/64 of the support radius");
        }
        if !(self.iso_value.is_finite() && self.iso_value > 0.0 && self.iso_value < 1.0) {
            return bad("iso_value", "must lie strictly between 0 and 1");
        }
        Ok(())
    }
}

/// Reconstructs the liquid's surface from particle positions (m).
///
/// Where `obstacle` is given, the solid is clipped away, and near the solid the liquid's
/// colour field is raised by the solid's own colour (the part of the kernel inside the
/// solid, [`field::solid_colour`]) in proportion to the liquid present, much as boundary
/// particles count towards the fluid's kernel sums in Akinci et al. 2012 ("Versatile
/// rigid-fluid coupling for incompressible SPH"). Liquid resting on a wall then meets it
/// flush (to within [`marching_cubes::EDGE_T_MIN`] of a cell), without the bumps of the
/// particles nearest the wall, and never enters it.
///
/// The mesh is closed: every edge is shared by exactly two triangles running along it in
/// opposite directions, no two vertices share a position and no triangle has zero area,
/// with or without an obstacle.
///
/// No particles give an empty mesh. Fails if a parameter is invalid, a position is not
/// finite, or the particles lie too far from the origin for the grid's integer keys.
///
/// ```
/// use pour_sph::math::Vec3;
/// use pour_sph::surface::{SurfaceParams, reconstruct_surface};
///
/// // A ball of particles 2 cm apart, 10 cm across, from any program.
/// let s = 0.02;
/// let mut points = Vec::new();
/// for i in -3..=3 {
///     for j in -3..=3 {
///         for k in -3..=3 {
///             let p = Vec3::new(i as f32, j as f32, k as f32) * s;
///             if p.length() <= 0.05 {
///                 points.push(p);
///             }
///         }
///     }
/// }
/// let mesh = reconstruct_surface(&points, &SurfaceParams::new(0.5 * s), None)?;
/// // Closed, facing out, about as big as the particles' volume.
/// let volume = points.len() as f64 * (s as f64).powi(3);
/// assert!((mesh.volume() - volume).abs() < 0.3 * volume, "{} vs {volume}", mesh.volume());
/// # Ok::<(), pour_sph::Error>(())
/// ```
pub fn reconstruct_surface(
    positions: &[Vec3],
    params: &SurfaceParams,
    obstacle: Option<Obstacle<'_>>,
) -> Result<TriangleMesh> {
    params.validate()?;
    if positions.is_empty() {
        return Ok(TriangleMesh::default());
    }
    let c = params.cell_size_m;
    let h = params.support_radius_m;
    let limit = MAX_CELL_COORD * c - h;
    if let Some(i) = positions
        .iter()
        .position(|p| !p.is_finite() || p.abs().max_element() > limit)
    {
        return Err(Error::invalid(
            "<particles>",
            format!("positions[{i}]"),
            format!(
                "{:?} is not finite or lies more than {limit} m from the origin",
                positions[i]
            ),
        ));
    }
    let binned = BinnedParticles::new(positions, c, h);
    let blocks = binned.active_blocks();
    let iso = params.iso_value;
    let pieces: Vec<_> = blocks
        .par_iter()
        .map_init(
            || {
                (
                    SampleScratch::new(c, h),
                    vec![0.0f32; BLOCK_LEN],
                    vec![0u32; OWNED_EDGES],
                )
            },
            |(scratch, values, edge_map), &key| {
                binned.sample_block(key, scratch, values);
                match obstacle {
                    None => values.iter_mut().for_each(|v| *v -= iso),
                    Some(sdf) => clip_by_obstacle(key, values, c, h, iso, sdf),
                }
                polygonise_block(key, values, c, edge_map)
            },
        )
        .collect();
    let (vertices, triangles) = marching_cubes::stitch(pieces);
    let mut mesh = TriangleMesh {
        normals: Vec::new(),
        vertices,
        triangles,
    };
    mesh.compute_normals();
    Ok(mesh)
}

/// Turns colour values into signed values (`> 0` liquid) clipped by the obstacle:
/// `min(min(c (1 + C_s / iso) − iso, 1), sdf / h)`, `C_s` the solid's colour. The value
/// depends only on the point, never on the block, so blocks agree on shared faces; a
/// block farther than `h` from the solid everywhere skips the distance calls, which
/// there would not change the value.
fn clip_by_obstacle(key: u64, values: &mut [f32], c: f32, h: f32, iso: f32, sdf: Obstacle<'_>) {
    let n = BLOCK_CELLS as usize + 1;
    let base = block_coords(key).map(|v| v * BLOCK_CELLS);
    let half = 0.5 * BLOCK_CELLS as f32 * c;
    let centre = Vec3::new(base[0] as f32, base[1] as f32, base[2] as f32) * c + Vec3::splat(half);
    let far = sdf(centre) >= half * 3f32.sqrt() + h;
    for (idx, v) in values.iter_mut().enumerate() {
        let colour = *v;
        if far {
            *v = (colour - iso).min(1.0);
            continue;
        }
        // Even fully boosted (C_s = 1) this point stays outside: no need to ask.
        if colour * (1.0 + 1.0 / iso) <= iso {
            *v = colour - iso;
            continue;
        }
        let (i, j, k) = (idx % n, (idx / n) % n, idx / (n * n));
        let p = Vec3::new(
            (base[0] + i as i32) as f32,
            (base[1] + j as i32) as f32,
            (base[2] + k as i32) as f32,
        ) * c;
        let d = sdf(p);
        let boosted = colour * (1.0 + solid_colour(d, h) / iso) - iso;
        *v = boosted.min(1.0).min(d / h);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Found in review: a support below the radius gave 8 triangles for 300 particles
    /// and a cell of 10 m an empty mesh, both without a word.
    #[test]
    fn parameters_that_cannot_make_a_surface_are_refused() {
        let r = 0.0136;
        assert!(SurfaceParams::new(r).validate().is_ok());
        for (params, field) in [
            (
                SurfaceParams {
                    support_radius_m: 0.001,
                    ..SurfaceParams::new(r)
                },
                "support_radius_m",
            ),
            (
                SurfaceParams {
                    cell_size_m: 10.0,
                    ..SurfaceParams::new(r)
                },
                "cell_size_m",
            ),
            (
                SurfaceParams {
                    iso_value: 1.0,
                    ..SurfaceParams::new(r)
                },
                "iso_value",
            ),
        ] {
            let e = params.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
    }
}
