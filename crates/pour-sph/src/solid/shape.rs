//! The shapes a solid can have, each in its own frame. Everything the engine asks of a
//! shape is here (one `match` per question): to add a shape, add a variant and answer
//! these questions for it (in its own file if it is long, as `crate::vessel` and
//! [`super::mesh`] are).

use super::mesh::SolidMesh;
use crate::math::{Aabb, Real, Vec3};
use crate::surface::TriangleMesh;
use crate::vessel::{FixedParticle, Vessel};
use std::sync::Arc;

/// A solid's shape in its own frame.
#[derive(Clone, Debug)]
pub enum Shape {
    /// One of the paper's vessels, standing on the local origin (the centre of its
    /// outside bottom), its axis along local z.
    Vessel(Vessel),
    /// The half-space z < 0 (local): a floor, or a wall when turned.
    Plane,
    /// A closed triangle mesh; its material is the mesh's inside.
    Mesh(Arc<MeshSolid>),
}

/// A mesh solid: the mesh and, measured when first asked for, its cavity.
#[derive(Debug)]
pub struct MeshSolid {
    /// The mesh (own frame).
    pub mesh: SolidMesh,
    cavity: std::sync::OnceLock<CavityProfile>,
    coarse: std::sync::OnceLock<CoarseDistance>,
}

/// The mesh's signed distance at the nodes of a coarse grid, for a quick answer far from
/// the surface: the distance is 1-Lipschitz, so |φ(x)| ≥ |φ(node)| − |x − node|.
#[derive(Debug)]
struct CoarseDistance {
    origin: Vec3,
    cell: Real,
    dims: [usize; 3],
    phi: Vec<Real>,
}

impl CoarseDistance {
    fn new(mesh: &SolidMesh) -> Self {
        let b = mesh.bounds();
        let cell = (b.size().max_element() / 40.0).max(1.0e-4);
        let origin = b.min - Vec3::splat(cell);
        let dims = [0, 1, 2].map(|a| ((b.size()[a] + 2.0 * cell) / cell).ceil() as usize + 1);
        let [nx, ny, _] = dims;
        use rayon::prelude::*;
        let phi = (0..dims.iter().product::<usize>())
            .into_par_iter()
            .map(|n| {
                let (i, j, k) = (n % nx, (n / nx) % ny, n / (nx * ny));
                mesh.signed_distance(origin + Vec3::new(i as Real, j as Real, k as Real) * cell)
            })
            .collect();
        Self {
            origin,
            cell,
            dims,
            phi,
        }
    }

    /// A lower bound of the distance to the material if `p` is surely outside it.
    #[inline]
    fn surely_outside(&self, p: Vec3) -> bool {
        let f = (p - self.origin) / self.cell;
        let r = f.round();
        if r.min_element() < 0.0 {
            return true; // outside the padded box: outside the material
        }
        let (i, j, k) = (r.x as usize, r.y as usize, r.z as usize);
        let [nx, ny, nz] = self.dims;
        if i >= nx || j >= ny || k >= nz {
            return true;
        }
        let node_phi = self.phi[i + nx * (j + ny * k)];
        node_phi - (f - r).length() * self.cell > 0.0
    }
}

impl MeshSolid {
    /// A mesh solid of `mesh`.
    pub fn new(mesh: SolidMesh) -> Self {
        Self {
            mesh,
            cavity: std::sync::OnceLock::new(),
            coarse: std::sync::OnceLock::new(),
        }
    }

    /// Whether `p` is surely outside the material (farther from it than a coarse
    /// grid's resolution); `false` means "ask the exact distance".
    #[inline]
    pub fn surely_outside(&self, p: Vec3) -> bool {
        self.coarse
            .get_or_init(|| CoarseDistance::new(&self.mesh))
            .surely_outside(p)
    }

    /// Liquid is held inside the convex hull, out of the material.
    #[inline]
    pub fn holds(&self, p: Vec3) -> bool {
        self.mesh.hull_contains(p) && self.mesh.signed_distance(p) > 0.0
    }

    /// The cavity's volume against height, measured on first use on cells of 1/60 of
    /// the mesh's smallest extent.
    pub fn cavity(&self) -> &CavityProfile {
        self.cavity.get_or_init(|| {
            let b = self.mesh.bounds();
            let size = b.size();
            let cell = (size.x.min(size.y).min(size.z) / 60.0).max(1.0e-4);
            CavityProfile::measure_by_columns(b, cell, |x, y, zs, out| {
                self.mesh.held_on_column(x, y, zs, out)
            })
        })
    }
}

/// The cavity a mesh container holds, measured once: the volume below each height.
#[derive(Clone, Debug, Default)]
pub struct CavityProfile {
    /// Height of the first slice (m, local z).
    pub z0: Real,
    /// Slice thickness (m).
    pub dz: Real,
    /// Cavity volume below z0 + k dz (m³), k = 0..=slices.
    pub volume_below: Vec<f64>,
}

impl CavityProfile {
    /// The profile of the cavity in box `b` from samples about `cell` (m) apart, asked a
    /// vertical line at a time: `column(x, y, zs, out)` sets `out[k]` where (x, y,
    /// `zs[k]`) is in the cavity (`zs` rising), so that a shape can answer a line faster
    /// than its points one by one.
    pub fn measure_by_columns(
        b: Aabb,
        cell: Real,
        column: impl Fn(Real, Real, &[Real], &mut [bool]) + Sync,
    ) -> Self {
        let size = b.size();
        let n = |len: Real| ((len / cell).ceil() as usize).clamp(1, 400);
        let (nx, ny, nz) = (n(size.x), n(size.y), n(size.z));
        let d = Vec3::new(
            size.x / nx as Real,
            size.y / ny as Real,
            size.z / nz as Real,
        );
        let cell_volume = (d.x * d.y * d.z) as f64;
        let zs: Vec<Real> = (0..nz).map(|k| b.min.z + (k as Real + 0.5) * d.z).collect();
        use rayon::prelude::*;
        // Counts per slice, one row of lines per task; integer sums, so the order of
        // the rows does not matter.
        let counts = (0..ny)
            .into_par_iter()
            .map(|j| {
                let mut counts = vec![0usize; nz];
                let mut held = vec![false; nz];
                let y = b.min.y + (j as Real + 0.5) * d.y;
                for i in 0..nx {
                    column(b.min.x + (i as Real + 0.5) * d.x, y, &zs, &mut held);
                    for (c, &h) in counts.iter_mut().zip(&held) {
                        *c += h as usize;
                    }
                }
                counts
            })
            .reduce(
                || vec![0usize; nz],
                |mut a, b| {
                    a.iter_mut().zip(&b).for_each(|(a, b)| *a += b);
                    a
                },
            );
        let per_slice = counts.into_iter().map(|c| c as f64 * cell_volume);
        let mut volume_below = Vec::with_capacity(nz + 1);
        let mut sum = 0.0;
        volume_below.push(0.0);
        for v in per_slice {
            sum += v;
            volume_below.push(sum);
        }
        Self {
            z0: b.min.z,
            dz: d.z,
            volume_below,
        }
    }

    /// Cavity volume below local height `z` (m³), linear within a slice.
    pub fn volume_below(&self, z: Real) -> f64 {
        let Some(&last) = self.volume_below.last() else {
            return 0.0;
        };
        let f = ((z - self.z0) / self.dz).max(0.0) as f64;
        let k = f.floor() as usize;
        if k + 1 >= self.volume_below.len() {
            return last;
        }
        let t = f - k as f64;
        self.volume_below[k] * (1.0 - t) + self.volume_below[k + 1] * t
    }

    /// The lowest height with cavity below it (m, local): the inner bottom.
    pub fn bottom_z(&self) -> Real {
        let k = self.volume_below.iter().position(|&v| v > 0.0).unwrap_or(1);
        self.z0 + (k.saturating_sub(1)) as Real * self.dz
    }

    /// The cavity's whole volume (m³).
    pub fn capacity(&self) -> f64 {
        self.volume_below.last().copied().unwrap_or(0.0)
    }

    /// The height (m, local) that `volume` (m³) fills, by bisection.
    pub fn fill_height(&self, volume: f64) -> Real {
        let top = self.z0 + self.dz * (self.volume_below.len().saturating_sub(1)) as Real;
        let (mut lo, mut hi) = (self.bottom_z(), top);
        for _ in 0..50 {
            let mid = 0.5 * (lo + hi);
            if self.volume_below(mid) < volume {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
}

impl Shape {
    /// The shape's kind as scene files name it.
    pub fn kind(&self) -> &'static str {
        match self {
            Shape::Vessel(v) => v.shape.name(),
            Shape::Plane => "plane",
            Shape::Mesh(_) => "mesh",
        }
    }

    /// Signed distance to the material (m), negative inside it. A lower bound of the
    /// true distance away from the surface, exact near it.
    #[inline]
    pub fn material_sdf(&self, p: Vec3) -> Real {
        match self {
            Shape::Vessel(v) => v.wall_sdf(p),
            Shape::Plane => p.z,
            Shape::Mesh(m) => m.mesh.signed_distance(p),
        }
    }

    /// Whether `p` may be in the material: `false` only where it surely is not (a
    /// quick test before [`Self::material_sdf`] for shapes whose distance is costly).
    #[inline]
    pub fn may_touch_material(&self, p: Vec3) -> bool {
        match self {
            Shape::Mesh(m) => !m.surely_outside(p),
            _ => true,
        }
    }

    /// Unit normal out of the material at the surface point nearest `p`.
    pub fn material_normal(&self, p: Vec3) -> Vec3 {
        match self {
            Shape::Plane => Vec3::Z,
            Shape::Mesh(m) => m.mesh.outward_normal(p),
            Shape::Vessel(_) => {
                // Central differences of the distance: the wall's distance is a max of
                // pieces, whose gradient is the active piece's.
                let e = 1.0e-4;
                let d = |o: Vec3| self.material_sdf(p + o) - self.material_sdf(p - o);
                Vec3::new(d(Vec3::X * e), d(Vec3::Y * e), d(Vec3::Z * e)).normalize_or(Vec3::Z)
            }
        }
    }

    /// Whether liquid at `p` is held by this shape as a container: in a vessel's cavity
    /// below its rim; for a mesh, inside its convex hull and not in its material.
    /// Planes hold nothing.
    #[inline]
    pub fn holds(&self, p: Vec3) -> bool {
        match self {
            Shape::Vessel(v) => v.holds(p),
            Shape::Plane => false,
            Shape::Mesh(m) => m.holds(p),
        }
    }

    /// Whether the shape is a container (it can hold liquid).
    pub fn is_container(&self) -> bool {
        !matches!(self, Shape::Plane)
    }

    /// The box holding the material (local), `None` for unbounded shapes.
    pub fn local_bounds(&self) -> Option<Aabb> {
        match self {
            Shape::Vessel(v) => Some(v.bounds()),
            Shape::Plane => None,
            Shape::Mesh(m) => Some(m.mesh.bounds()),
        }
    }

    /// The mesh of the material's surface (local) for pictures and files; `None` for
    /// planes (the renderer draws the floor itself).
    pub fn render_mesh(&self) -> Option<TriangleMesh> {
        match self {
            Shape::Vessel(v) => Some(v.wall_mesh(96)),
            Shape::Plane => None,
            Shape::Mesh(m) => Some(m.mesh.to_triangle_mesh()),
        }
    }

    /// Fixed particles lining the material's surface (the paper's §3.3), about
    /// `spacing` apart, of radius `radius`, tangent to the surface from inside the
    /// material, with normals out of it. Planes respond as planes and need none.
    pub fn lining(&self, spacing: Real, radius: Real) -> Vec<FixedParticle> {
        match self {
            Shape::Vessel(v) => v.lining(spacing, radius),
            Shape::Plane => Vec::new(),
            Shape::Mesh(m) => m
                .mesh
                .surface_samples(spacing)
                .into_iter()
                .map(|(point, normal)| FixedParticle {
                    position: point - normal * radius,
                    normal,
                })
                .collect(),
        }
    }
}
