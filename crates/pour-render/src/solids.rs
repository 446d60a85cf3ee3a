//! What a frame shows besides the liquid: solids, each a closed triangle mesh already
//! posed in world coordinates (and, for the paper's vessels, their exact shape), drawn
//! as clear glass or as an opaque colour, standing above a floor plane.

pub use crate::exact_wall::ExactVessel;
use glam::Vec3;
use pour_sph::math::Aabb;
use pour_sph::solid::{Pose, Shape};
use pour_sph::surface::TriangleMesh;
use pour_sph::vessel::Vessel;
use std::borrow::Cow;

/// Segments around the axis of a round vessel's wall mesh: its silhouette then departs
/// from the true circle by 3·10⁻⁴ of the radius, under a tenth of a pixel at the
/// default framing.
pub const VESSEL_SEGMENTS: usize = 128;

/// Largest angle between two faces (degrees) that [`crease_normals`] smooths across:
/// a wall mesh's facets around the axis differ by under 3°, its rim and a box's
/// edges by 90°.
pub const DEFAULT_CREASE_DEG: f32 = 30.0;

/// How a solid is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SolidMaterial {
    /// Clear, slightly green soda-lime glass: reflections, Fresnel and absorption by
    /// the thickness the ray passes, as for a vessel's wall.
    Glass,
    /// Diffuse under the studio light, casting shadows.
    Opaque {
        /// Albedo, linear RGB in `[0, 1]`.
        colour_linear_rgb: [f32; 3],
    },
}

/// A solid to draw: a closed triangle mesh already posed in world coordinates (m), its
/// triangles wound counter-clockwise seen from outside, with outward vertex normals
/// that the shading interpolates (see [`crease_normals`] for meshes with sharp edges).
#[derive(Clone, Debug, PartialEq)]
pub struct SolidSurface<'a> {
    /// The surface, borrowed or owned.
    pub mesh: Cow<'a, TriangleMesh>,
    /// How it is drawn.
    pub material: SolidMaterial,
    /// The exact shape of a glass vessel's wall at its pose, which rays then meet instead
    /// of `mesh` (a query costs a fraction of one through the mesh's hierarchy, and the
    /// wall has no facets); `mesh` still gives the solid's extent. Ignored for opaque
    /// solids, and where `mesh`'s vertices do not lie on the exact wall (a mesh moved
    /// without it: see [`Self::posed`]).
    pub exact: Option<ExactVessel>,
}

impl SolidSurface<'static> {
    /// The wall of `vessel` as glass, drawn from its exact shape, with
    /// [`Vessel::wall_mesh`] of [`VESSEL_SEGMENTS`] (normals split at the rim and at a
    /// box's edges) for its extent.
    pub fn from_vessel(vessel: &Vessel) -> SolidSurface<'static> {
        Self::posed_vessel(vessel, Pose::IDENTITY)
    }

    /// [`Self::from_vessel`] at `pose` (`vessel` in the solid's own frame).
    pub fn posed_vessel(vessel: &Vessel, pose: Pose) -> SolidSurface<'static> {
        let mut mesh = crease_normals(&vessel.wall_mesh(VESSEL_SEGMENTS), DEFAULT_CREASE_DEG);
        pose.place_mesh(&mut mesh);
        SolidSurface {
            mesh: Cow::Owned(mesh),
            material: SolidMaterial::Glass,
            exact: Some(ExactVessel {
                vessel: *vessel,
                pose,
            }),
        }
    }

    /// A container of a simulation as glass at `pose`, from `mesh`, its surface in the
    /// solid's own frame (see [`crease_normals`]): a vessel is then drawn from its exact
    /// shape, `mesh` giving its extent.
    pub fn container(shape: &Shape, mesh: &TriangleMesh, pose: &Pose) -> SolidSurface<'static> {
        let mut posed = mesh.clone();
        pose.place_mesh(&mut posed);
        SolidSurface {
            mesh: Cow::Owned(posed),
            material: SolidMaterial::Glass,
            exact: match shape {
                Shape::Vessel(vessel) => Some(ExactVessel {
                    vessel: *vessel,
                    pose: *pose,
                }),
                _ => None,
            },
        }
    }
}

impl<'a> SolidSurface<'a> {
    /// A glass solid (`Cow::Borrowed(&mesh)` or `Cow::Owned(mesh)`), drawn from its mesh.
    pub fn glass(mesh: Cow<'a, TriangleMesh>) -> SolidSurface<'a> {
        SolidSurface {
            mesh,
            material: SolidMaterial::Glass,
            exact: None,
        }
    }

    /// An opaque solid of linear albedo `colour_linear_rgb`.
    pub fn opaque(mesh: Cow<'a, TriangleMesh>, colour_linear_rgb: [f32; 3]) -> SolidSurface<'a> {
        SolidSurface {
            mesh,
            material: SolidMaterial::Opaque { colour_linear_rgb },
            exact: None,
        }
    }

    /// This solid moved by `pose` (applied after wherever it stands): its mesh and its
    /// exact shape together. Move a solid this way rather than by editing `mesh`, which
    /// would leave `exact` behind (the renderer then falls back to the mesh, see
    /// [`Self::exact`]).
    pub fn posed(mut self, pose: Pose) -> SolidSurface<'a> {
        pose.place_mesh(self.mesh.to_mut());
        if let Some(e) = &mut self.exact {
            e.pose = Pose {
                position_m: pose.to_world(e.pose.position_m),
                orientation: (pose.orientation * e.pose.orientation).normalize(),
            };
        }
        self
    }

    /// The box around the vertices the triangles use, ignoring non-finite ones.
    pub fn bounds(&self) -> Aabb {
        let m = &*self.mesh;
        m.triangles
            .iter()
            .flatten()
            .filter_map(|&k| m.vertices.get(k as usize))
            .filter(|p| p.is_finite())
            .fold(Aabb::EMPTY, |b, &p| b.grow(p))
    }
}

/// The box around all `solids` ([`Aabb::EMPTY`] for none).
pub fn bounds_of(solids: &[SolidSurface<'_>]) -> Aabb {
    solids.iter().fold(Aabb::EMPTY, |b, s| b.union(s.bounds()))
}

/// The solids of a frame and the floor they stand above.
#[derive(Clone, Debug, PartialEq)]
pub struct Stage<'a> {
    /// The solids at their poses in this frame.
    pub solids: Vec<SolidSurface<'a>>,
    /// Height of the floor plane (m); a non-finite value draws no floor.
    pub floor_z_m: f32,
}

impl<'a> Stage<'a> {
    /// `solids` on a floor at their lowest point (at `z = 0` without any).
    pub fn new(solids: Vec<SolidSurface<'a>>) -> Stage<'a> {
        let b = bounds_of(&solids);
        let floor_z_m = if b.is_empty() { 0.0 } else { b.min.z };
        Stage { solids, floor_z_m }
    }

    /// The box around all solids.
    pub fn bounds(&self) -> Aabb {
        bounds_of(&self.solids)
    }
}

impl Stage<'static> {
    /// One vessel as glass, standing on the floor: what [`crate::render_surface`] draws.
    pub fn from_vessel(vessel: &Vessel) -> Stage<'static> {
        Stage {
            solids: vec![SolidSurface::from_vessel(vessel)],
            floor_z_m: vessel.outer_bottom_z(),
        }
    }
}

/// `mesh` with normals smoothed only between faces less than `crease_deg` apart: each
/// triangle corner gets the area-weighted normal of the faces around its vertex within
/// that angle of its own face, and a vertex is split where its corners' normals differ.
/// Sharp edges (a rim, a box's edges) then shade sharp and curved parts smooth.
/// Triangles with bad indices are dropped.
pub fn crease_normals(mesh: &TriangleMesh, crease_deg: f32) -> TriangleMesh {
    let n_vertices = mesh.vertices.len();
    let tris: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|&k| (k as usize) < n_vertices))
        .collect();
    let area_normals: Vec<Vec3> = tris
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|k| mesh.vertices[k as usize]);
            (b - a).cross(c - a)
        })
        .collect();
    let unit: Vec<Vec3> = area_normals.iter().map(|n| n.normalize_or_zero()).collect();
    // The corners around each vertex, as (triangle, corner), in triangle order.
    let mut start = vec![0usize; n_vertices + 1];
    for t in &tris {
        for &k in t {
            start[k as usize + 1] += 1;
        }
    }
    for i in 0..n_vertices {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut corners = vec![(0u32, 0u8); start[n_vertices]];
    for (ti, t) in tris.iter().enumerate() {
        for (ci, &k) in t.iter().enumerate() {
            corners[fill[k as usize]] = (ti as u32, ci as u8);
            fill[k as usize] += 1;
        }
    }
    let cos_crease = crease_deg.to_radians().cos();
    let mut out = TriangleMesh {
        vertices: Vec::with_capacity(n_vertices),
        normals: Vec::with_capacity(n_vertices),
        triangles: tris.clone(),
    };
    let mut made: Vec<(Vec3, u32)> = Vec::new();
    for v in 0..n_vertices {
        let around = &corners[start[v]..start[v + 1]];
        made.clear();
        for &(ti, ci) in around {
            let own = unit[ti as usize];
            let sum: Vec3 = around
                .iter()
                .filter(|(tj, _)| unit[*tj as usize].dot(own) >= cos_crease)
                .map(|(tj, _)| area_normals[*tj as usize])
                .sum();
            let n = sum.normalize_or(own);
            // Corners of one smooth region sum the same faces in the same order, so
            // their normals are equal to the bit.
            let index = match made.iter().find(|(m, _)| *m == n) {
                Some(&(_, i)) => i,
                None => {
                    let i = out.vertices.len() as u32;
                    out.vertices.push(mesh.vertices[v]);
                    out.normals.push(n);
                    made.push((n, i));
                    i
                }
            };
            out.triangles[ti as usize][ci as usize] = index;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use pour_sph::vessel::VesselShape;

    #[test]
    fn a_cube_wall_is_split_at_its_edges_and_a_glass_stays_smooth() {
        let cube = Vessel {
            shape: VesselShape::Cube {
                width_m: 0.4,
                height_m: 0.3,
            },
            position_m: Vec3::ZERO,
            wall_thickness_m: 0.02,
        };
        let raw = cube.wall_mesh(8);
        let split = crease_normals(&raw, DEFAULT_CREASE_DEG);
        assert_eq!(split.triangles.len(), raw.triangles.len());
        assert!((split.volume() - raw.volume()).abs() < 1e-9);
        // Every corner's normal is its face's: the cube has no curved part.
        for t in &split.triangles {
            let [a, b, c] = t.map(|k| split.vertices[k as usize]);
            let face = (b - a).cross(c - a).normalize();
            for &k in t {
                assert!(split.normals[k as usize].dot(face) > 0.999);
            }
        }
        let glass = Vessel {
            shape: VesselShape::Glass {
                radius_m: 0.2,
                height_m: 0.5,
            },
            ..cube
        };
        let raw = glass.wall_mesh(64);
        let split = crease_normals(&raw, DEFAULT_CREASE_DEG);
        // Only the two rim edges are split: the rings there get one more copy each.
        assert_eq!(split.vertices.len(), raw.vertices.len() + 2 * 64);
    }
}
