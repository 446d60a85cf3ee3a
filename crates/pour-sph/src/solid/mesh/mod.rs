//! Closed triangle meshes as solids: read from OBJ or STL, made by revolving a profile,
//! or given as triangles; checked to be closed and consistently oriented; with an exact
//! signed distance, the convex hull, and surface samples for boundary particles.
//!
//! ```
//! use pour_sph::math::Vec3;
//! use pour_sph::solid::mesh::SolidMesh;
//!
//! // A cylinder of radius 0.05 m and height 0.1 m: bottom, side, top, axis.
//! let profile = [(0.0, 0.0), (0.05, 0.0), (0.05, 0.1), (0.0, 0.1)];
//! let solid = SolidMesh::revolve(&profile, 64, "cylinder")?;
//! assert!((solid.volume_m3() - std::f64::consts::PI * 0.05 * 0.05 * 0.1).abs() < 1e-5);
//! assert!(solid.signed_distance(Vec3::new(0.0, 0.0, 0.05)) < 0.0); // inside
//! assert!((solid.signed_distance(Vec3::new(0.0, 0.0, 0.3)) - 0.2).abs() < 1e-6);
//! # Ok::<(), pour_sph::Error>(())
//! ```

mod check;
mod hull;
mod read;
mod revolve;
mod samples;
mod sdf;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_io;

pub use read::MAX_MESH_BYTES;
pub use revolve::{BUILT_IN_SEGMENTS, bottle, bottle_profile, cup, cup_profile};

use crate::error::{Error, Result};
use crate::io::read_limited_to;
use crate::math::{Aabb, Real, Vec3};
use crate::surface::TriangleMesh;
use std::fmt::Write as _;
use std::path::Path;

/// A closed, consistently oriented triangle mesh (outward normals), in its own frame,
/// with a bounding volume hierarchy for distance queries and its convex hull.
///
/// Every undirected edge belongs to exactly two triangles, which run it in opposite
/// directions; the enclosed volume is positive. The mesh may have several components
/// (a shell inside another makes a hollow), but its vertices are assumed manifold (no
/// two cones of triangles meeting at a point), as the sign rule needs.
#[derive(Clone)]
pub struct SolidMesh {
    name: String,
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    bounds: Aabb,
    volume_m3: f64,
    distance: sdf::Distance,
    hull: hull::Hull,
}

impl std::fmt::Debug for SolidMesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SolidMesh")
            .field("name", &self.name)
            .field("vertices", &self.vertices.len())
            .field("triangles", &self.triangles.len())
            .field("bounds", &self.bounds)
            .field("volume_m3", &self.volume_m3)
            .finish()
    }
}

/// The surface point closest to a query point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The closest point of the surface (m).
    pub point: Vec3,
    /// Signed distance to it (m), negative inside the material.
    pub signed_distance: Real,
    /// Unit outward normal there: the gradient of the signed distance.
    pub normal: Vec3,
}

impl SolidMesh {
    /// Reads OBJ (v/f lines; polygons fanned; `f a/b/c` forms; negative indices) or STL
    /// (ASCII and binary, vertices welded by exact position) by extension (.obj/.stl,
    /// case-insensitive), then x ↦ scale·x + offset_m. `field` is the scene field that
    /// named the file (e.g. `solid[2].file`), used in errors. Files over
    /// [`MAX_MESH_BYTES`] are refused. A negative scale mirrors the mesh (which is then
    /// turned the right way out).
    pub fn from_file(path: &Path, scale: Real, offset_m: Vec3, field: &str) -> Result<Self> {
        let name = path.display().to_string();
        let extension = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        let format = format_of(extension, &name, field)?;
        let bytes = read_limited_to(path, MAX_MESH_BYTES)?;
        Self::parse(&bytes, &name, format, scale, offset_m, field)
    }

    /// Same from bytes already in memory (built-in meshes embedded in the binary);
    /// `name` is used as the file in errors, `extension` is `obj` or `stl` (a leading
    /// dot and any case are accepted).
    pub fn from_bytes(
        bytes: &[u8],
        name: &str,
        extension: &str,
        scale: Real,
        offset_m: Vec3,
        field: &str,
    ) -> Result<Self> {
        let format = format_of(extension, name, field)?;
        Self::parse(bytes, name, format, scale, offset_m, field)
    }

    fn parse(
        bytes: &[u8],
        name: &str,
        format: read::Format,
        scale: Real,
        offset_m: Vec3,
        field: &str,
    ) -> Result<Self> {
        if !(scale.is_finite() && scale != 0.0 && offset_m.is_finite()) {
            return Err(Error::invalid(
                name,
                field,
                format!(
                    "the mesh's scale ({scale}) must be finite and nonzero and its offset \
                     ({}) finite",
                    check::point(offset_m)
                ),
            ));
        }
        let (mut vertices, triangles) = read::read(bytes, name, format)?;
        for v in &mut vertices {
            *v = scale * *v + offset_m;
        }
        Self::from_triangles(vertices, triangles, name, field)
    }

    /// From vertices and triangles, checked: at least one triangle, indices in range,
    /// finite vertices, closed (every undirected edge used by exactly two triangles)
    /// and consistently oriented (once in each direction). Errors name `name` as the
    /// file, `field`, and the first bad triangle or edge with its vertices (1-based, as
    /// in OBJ) and their positions.
    ///
    /// Zero-area triangles (repeated indices, collinear corners) are dropped before
    /// the edge check; a mesh that they were needed to close is refused as not closed.
    /// Vertices no triangle uses are dropped (the others keep their order). A mesh
    /// whose signed volume is negative is inside out: all its triangles are flipped,
    /// silently. One that encloses no volume is refused.
    pub fn from_triangles(
        vertices: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
        name: &str,
        field: &str,
    ) -> Result<Self> {
        let triangles = check::closed_and_oriented(&vertices, triangles, name, field)?;
        let (vertices, mut triangles) = compact(vertices, triangles);
        let bounds = Aabb::from_points(&vertices);
        let volume = signed_volume(&vertices, &triangles, bounds.center());
        let size = bounds.size().as_dvec3().length();
        // Relative to the box, so that rounding on a flat, two-sided mesh is refused.
        if volume.is_nan() || volume.abs() <= 1e-12 * size * size * size {
            return Err(Error::invalid(
                name,
                field,
                format!(
                    "the mesh encloses no volume (signed volume {volume:e} m³): it is flat \
                     or its parts cancel"
                ),
            ));
        }
        if volume < 0.0 {
            for t in &mut triangles {
                t.swap(1, 2);
            }
        }
        let distance = sdf::Distance::new(&vertices, &triangles);
        let hull = hull::Hull::new(&vertices);
        Ok(SolidMesh {
            name: name.to_string(),
            vertices,
            triangles,
            bounds,
            volume_m3: volume.abs(),
            distance,
            hull,
        })
    }

    /// The name given when it was made (the file, for a mesh read from one).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Vertex positions (m), in the mesh's own frame.
    pub fn vertices(&self) -> &[Vec3] {
        &self.vertices
    }

    /// Vertex indices of each triangle, counter-clockwise seen from outside.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// The box holding every vertex.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// Enclosed volume (m³), > 0.
    pub fn volume_m3(&self) -> f64 {
        self.volume_m3
    }

    /// Signed distance (m) to the surface, NEGATIVE INSIDE the material (the mesh's
    /// interior), exact (closest triangle via the BVH; sign from angle-weighted
    /// pseudo-normals, Bærentzen & Aanæs 2005: `sign((p − q)·n)` with `q` the closest
    /// point and `n` the pseudo-normal of the face, edge or vertex it lies on). NaN for
    /// a non-finite `p`.
    pub fn signed_distance(&self, p: Vec3) -> Real {
        self.distance.signed_distance(p)
    }

    /// [`SolidMesh::signed_distance`] of many points, in parallel.
    pub fn signed_distances(&self, points: &[Vec3]) -> Vec<Real> {
        use rayon::prelude::*;
        points
            .par_iter()
            .with_min_len(1024)
            .map(|&p| self.signed_distance(p))
            .collect()
    }

    /// The closest surface point, the signed distance and the outward normal in one
    /// query; `None` for a non-finite `p`.
    pub fn closest(&self, p: Vec3) -> Option<SurfacePoint> {
        let hit = self.distance.nearest(p)?;
        let pseudo = self.distance.pseudo_normal(&hit);
        let d = hit.distance2.sqrt();
        let outside = (p - hit.point).dot(pseudo) >= 0.0;
        // On the surface (to rounding) the direction to it is noise: use the feature's.
        let on_surface = d <= 1e-6 * self.bounds.size().length();
        let normal = if on_surface {
            pseudo.normalize_or_zero()
        } else if outside {
            (p - hit.point) / d
        } else {
            (hit.point - p) / d
        };
        Some(SurfacePoint {
            point: hit.point,
            signed_distance: if outside { d } else { -d },
            normal,
        })
    }

    /// Unit outward normal at the closest surface point (gradient of the distance:
    /// `±(p − q)/|p − q|`, or the pseudo-normal there for `p` on the surface). Zero
    /// for a non-finite `p`.
    pub fn outward_normal(&self, p: Vec3) -> Vec3 {
        self.closest(p).map_or(Vec3::ZERO, |c| c.normal)
    }

    /// Whether p is in the convex hull of the vertices (3D quickhull, Barber, Dobkin &
    /// Huhdanpaa 1996, computed once, stored as planes), within 10⁻⁶ of the mesh's
    /// size. A cavity open to the outside (a cup's) is in the hull but outside the mesh.
    pub fn hull_contains(&self, p: Vec3) -> bool {
        self.bounds
            .padded(1e-6 * self.bounds.size().length())
            .contains(p)
            && self.hull.contains(p)
    }

    /// [`Self::hull_contains`] `&&` [`Self::signed_distance`]` > 0` (in the hull and
    /// out of the material, what a mesh container holds) at the points (`x`, `y`,
    /// `zs[k]`) of one vertical line, `zs` rising, into `out[k]`: the same answers as
    /// asking point by point, for a fraction of the cost. The hull is clipped against
    /// the line once (points near its ends are asked exactly), and a point's distance
    /// to the surface, exact and 1-Lipschitz, answers for the points after it that lie
    /// closer than that distance (less a rounding margin).
    pub fn held_on_column(&self, x: Real, y: Real, zs: &[Real], out: &mut [bool]) {
        assert_eq!(zs.len(), out.len());
        let size = self.bounds.size().length();
        // Rounding margins: the hull's planes are in f64 (tiny); the distance is in f32.
        let band = 1e-9 * size.max(1e-3) as f64;
        let margin = 1e-5 * size;
        let (Some(&z_first), Some(&z_last)) = (zs.first(), zs.last()) else {
            return;
        };
        let column = self
            .hull
            .column(x as f64, y as f64, (z_first as f64, z_last as f64), band);
        if column == hull::Column::Outside {
            out.fill(false);
            return;
        }
        // Up to this height the verdict `known` of the material holds.
        let mut known: Option<(Real, bool)> = None;
        for (&z, held) in zs.iter().zip(out.iter_mut()) {
            let p = Vec3::new(x, y, z);
            let in_hull = match column {
                hull::Column::Between { lo, hi } => {
                    let zd = z as f64;
                    if zd > lo + band && zd < hi - band {
                        self.bounds
                            .padded(1e-6 * self.bounds.size().length())
                            .contains(p)
                    } else if zd < lo - band || zd > hi + band {
                        false
                    } else {
                        self.hull_contains(p)
                    }
                }
                _ => self.hull_contains(p),
            };
            if !in_hull {
                *held = false;
                continue;
            }
            *held = match known {
                Some((until, outside)) if z < until => outside,
                _ => {
                    let d = self.signed_distance(p);
                    let reach = d.abs() - margin;
                    known = (reach > 0.0).then_some((z + reach, d > 0.0));
                    d > 0.0
                }
            };
        }
    }

    /// Points on the surface about `spacing` apart with outward normals (for boundary
    /// particles). Candidates: each vertex, the inner points of each edge (once per
    /// edge), and inside each triangle rows parallel to its longest edge, all about
    /// `spacing` apart (so slender triangles are not oversampled); then, in that order
    /// (corners and creases first), any candidate within 0.7·spacing of one already kept
    /// is dropped (so fine rings of vertices are not either). No duplicates; every
    /// surface point is within about `spacing` of a sample, and the count is close to
    /// `area/spacing²` (0.93 to 1.05 times it on the tests' cube, cup, bottle and
    /// sphere). Vertex and edge samples carry their normalised pseudo-normals, the
    /// others the face normal. None for a spacing that is not positive and finite.
    pub fn surface_samples(&self, spacing: Real) -> Vec<(Vec3, Vec3)> {
        samples::surface_samples(self, spacing)
    }

    /// The mesh for rendering and output, with per-vertex normals (area-weighted).
    pub fn to_triangle_mesh(&self) -> TriangleMesh {
        let mut mesh = TriangleMesh {
            vertices: self.vertices.clone(),
            normals: Vec::new(),
            triangles: self.triangles.clone(),
        };
        mesh.compute_normals();
        mesh
    }

    /// Writes the mesh as OBJ text (for shipping generated meshes): `v x y z` lines
    /// with the shortest decimals that read back to the same `f32`, then `f a b c`.
    pub fn to_obj(&self) -> String {
        let mut out = String::with_capacity(40 * (self.vertices.len() + self.triangles.len()));
        // Writing to a String cannot fail.
        let _ = writeln!(
            out,
            "# {}: closed solid mesh, metres, z up\n# {} vertices, {} triangles",
            self.name.replace(['\n', '\r'], " "),
            self.vertices.len(),
            self.triangles.len()
        );
        for v in &self.vertices {
            let _ = writeln!(out, "v {} {} {}", v.x, v.y, v.z);
        }
        for t in &self.triangles {
            let _ = writeln!(out, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        out
    }
}

fn format_of(extension: &str, name: &str, field: &str) -> Result<read::Format> {
    read::Format::from_extension(extension).ok_or_else(|| {
        Error::invalid(
            name,
            field,
            format!("mesh files must end in .obj or .stl, not {extension:?}"),
        )
    })
}

/// Drops the vertices no triangle uses, renumbering the rest in order.
fn compact(vertices: Vec<Vec3>, mut triangles: Vec<[u32; 3]>) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut new_index = vec![u32::MAX; vertices.len()];
    for t in &triangles {
        for &i in t {
            new_index[i as usize] = 0;
        }
    }
    if new_index.iter().all(|&i| i == 0) {
        return (vertices, triangles);
    }
    let mut kept = Vec::new();
    for (i, v) in vertices.into_iter().enumerate() {
        if new_index[i] == 0 {
            new_index[i] = kept.len() as u32;
            kept.push(v);
        }
    }
    for t in &mut triangles {
        *t = t.map(|i| new_index[i as usize]);
    }
    (kept, triangles)
}

/// Signed volume (m³) by the divergence theorem, `Σ a·(b × c)/6` with the corners taken
/// relative to `origin` (for precision), in `f64`.
fn signed_volume(vertices: &[Vec3], triangles: &[[u32; 3]], origin: Vec3) -> f64 {
    let o = origin.as_dvec3();
    triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| vertices[i as usize].as_dvec3() - o);
            a.dot(b.cross(c))
        })
        .sum::<f64>()
        / 6.0
}
