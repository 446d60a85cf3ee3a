//! The liquid's surface mesh and the particle spheres prepared for ray queries on a
//! [`Bvh`], and the ray–triangle test all meshes share.

use crate::bvh::Bvh;
use glam::Vec3;
use pour_sph::surface::TriangleMesh;
use rayon::prelude::*;

/// A triangle in the form Möller & Trumbore (1997) intersect fastest.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tri {
    pub v0: Vec3,
    pub e1: Vec3,
    pub e2: Vec3,
}

impl Tri {
    /// Möller–Trumbore: the ray parameter and barycentric `(u, v)` of a hit after
    /// `t_min` and before `t_max`.
    #[inline]
    pub(crate) fn hit(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
        self.hit_within(o, d, t_min, t_max, 0.0)
    }

    /// As [`Tri::hit`], with the edges moved out by [`EDGE_MARGIN`] of the barycentric
    /// range, so that a ray through a shared edge of a closed mesh meets at least one of
    /// its two triangles (rounding could otherwise let it slip between them, through a
    /// glass wall without entering it). The barycentrics returned are clamped to the
    /// triangle.
    #[inline]
    pub(crate) fn hit_closed(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> Option<(f32, f32, f32)> {
        let (t, u, v) = self.hit_within(o, d, t_min, t_max, EDGE_MARGIN)?;
        let u = u.clamp(0.0, 1.0);
        Some((t, u, v.clamp(0.0, 1.0 - u)))
    }

    /// Möller–Trumbore with the barycentric range grown by `margin`. The tests compare
    /// values scaled by the determinant, dividing only for a hit: most triangles tested
    /// are missed, and the division was their slowest step.
    #[inline(always)]
    fn hit_within(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
        margin: f32,
    ) -> Option<(f32, f32, f32)> {
        let pv = d.cross(self.e2);
        let det = self.e1.dot(pv);
        if det.abs() < 1e-14 {
            return None;
        }
        // With |det| the scaled ranges keep their direction.
        let (sign, scale) = if det > 0.0 { (1.0, det) } else { (-1.0, -det) };
        let (lo, hi) = (-margin * scale, (1.0 + margin) * scale);
        let tv = o - self.v0;
        let u = sign * tv.dot(pv);
        if !(lo..=hi).contains(&u) {
            return None;
        }
        let qv = tv.cross(self.e1);
        let v = sign * d.dot(qv);
        if v < lo || u + v > hi {
            return None;
        }
        let t = sign * self.e2.dot(qv);
        if !(t > t_min * scale && t < t_max * scale) {
            return None;
        }
        let inv = 1.0 / scale;
        Some((t * inv, u * inv, v * inv))
    }

    /// The squared distance from `p` to the triangle (Ericson 2005, §5.1.5).
    pub(crate) fn distance_squared(&self, p: Vec3) -> f32 {
        let (a, ab, ac) = (self.v0, self.e1, self.e2);
        let ap = p - a;
        let (d1, d2) = (ab.dot(ap), ac.dot(ap));
        if d1 <= 0.0 && d2 <= 0.0 {
            return ap.length_squared();
        }
        let bp = ap - ab;
        let (d3, d4) = (ab.dot(bp), ac.dot(bp));
        if d3 >= 0.0 && d4 <= d3 {
            return bp.length_squared();
        }
        let vc = d1 * d4 - d3 * d2;
        if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
            let v = d1 / (d1 - d3);
            return (ap - v * ab).length_squared();
        }
        let cp = ap - ac;
        let (d5, d6) = (ab.dot(cp), ac.dot(cp));
        if d6 >= 0.0 && d5 <= d6 {
            return cp.length_squared();
        }
        let vb = d5 * d2 - d1 * d6;
        if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
            let w = d2 / (d2 - d6);
            return (ap - w * ac).length_squared();
        }
        let va = d3 * d6 - d5 * d4;
        if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
            let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
            return (bp - w * (ac - ab)).length_squared();
        }
        let denom = va + vb + vc;
        if denom.abs() <= 0.0 || denom.is_nan() {
            // Degenerate: the nearest of its vertices will do.
            return ap
                .length_squared()
                .min(bp.length_squared())
                .min(cp.length_squared());
        }
        let (v, w) = (vb / denom, vc / denom);
        (ap - ab * v - ac * w).length_squared()
    }
}

/// How far [`Tri::hit_closed`] grows a triangle past its edges, as a fraction of its
/// barycentric range: rounding in the barycentrics is about 10⁻⁵ for rays from a few
/// metres to centimetre triangles.
const EDGE_MARGIN: f32 = 1e-4;

/// How far [`MeshAccel::may_meet`] grows the leaves' boxes (m): a hundred times the
/// rounding of a slab test a few metres from the origin, and of where the tracer's
/// origins lie on a camera ray after its passes through glass.
const MAY_MEET_PAD_M: f32 = 1e-4;

/// A hit on the liquid mesh.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MeshHit {
    /// Ray parameter (m).
    pub t: f32,
    /// Smooth (interpolated) unit normal, pointing out of the liquid.
    pub normal: Vec3,
    /// Whether the ray enters the liquid here (it meets the triangle's front side).
    pub entering: bool,
    /// For a facet lying on a wall (see [`MeshAccel::mark_walls`]), how far it stands
    /// off the wall (m), estimated from a few points on it.
    pub wall_standoff_m: Option<f32>,
}

/// How near a wall (m) a vertex of the liquid's mesh counts as on it. The
/// reconstruction clips the liquid at the simulation's walls, which the renderer draws
/// where the simulation has them: measured within 0.07 mm at the 95th percentile of the
/// vertices near the glass (frame 125 of the default run). A gap drawn on purpose, as
/// the 1 mm of [`crate::rest::liquid_at_rest`], stays a gap.
pub(crate) const WALL_TOUCH_M: f32 = 2.5e-4;

/// The liquid surface prepared for ray queries.
pub(crate) struct MeshAccel<'a> {
    mesh: &'a TriangleMesh,
    bvh: Bvh,
    tris: Vec<Tri>,
    /// Original triangle index of each entry of `tris`.
    ids: Vec<u32>,
    /// For each entry of `tris` whose corners all lie on a wall, how far it stands off
    /// it (empty until [`MeshAccel::mark_walls`]).
    standoff_m: Vec<Option<f32>>,
}

impl<'a> MeshAccel<'a> {
    /// Builds the hierarchy, skipping triangles with bad indices or non-finite vertices.
    pub(crate) fn new(mesh: &'a TriangleMesh) -> MeshAccel<'a> {
        let mut tris = Vec::with_capacity(mesh.triangles.len());
        let mut ids = Vec::with_capacity(mesh.triangles.len());
        let mut boxes = Vec::with_capacity(mesh.triangles.len());
        for (i, t) in mesh.triangles.iter().enumerate() {
            let Some([a, b, c]) = t
                .map(|k| mesh.vertices.get(k as usize).copied())
                .into_iter()
                .collect::<Option<Vec<_>>>()
                .map(|v| [v[0], v[1], v[2]])
            else {
                continue;
            };
            if !(a.is_finite() && b.is_finite() && c.is_finite()) {
                continue;
            }
            tris.push(Tri {
                v0: a,
                e1: b - a,
                e2: c - a,
            });
            ids.push(i as u32);
            boxes.push((a.min(b).min(c), a.max(b).max(c)));
        }
        let mut bvh = Bvh::build(&boxes);
        // Leaves then index the reordered arrays directly.
        let order = bvh.take_leaf_order();
        MeshAccel {
            mesh,
            bvh,
            tris: order.iter().map(|&k| tris[k as usize]).collect(),
            ids: order.iter().map(|&k| ids[k as usize]).collect(),
            standoff_m: Vec::new(),
        }
    }

    /// Marks the facets that lie on a wall, given the distance `wall(p, limit)` from
    /// `p` to the nearest solid surface (or `limit` if that is nearer): those whose
    /// three corners are each within [`WALL_TOUCH_M`] of one (not necessarily the same
    /// one, where a facet bridges a corner). Between its corners a flat facet stands off
    /// a curved wall, by up to `c²/(8R)` for an edge `c` on a wall of radius `R`: that
    /// much, estimated as the largest distance at its edges' midpoints and its centre
    /// (at least [`WALL_TOUCH_M`]), is how far the liquid there is still on the wall.
    pub(crate) fn mark_walls(&mut self, wall: impl Fn(Vec3, f32) -> f32 + Sync) {
        let touching: Vec<bool> = self
            .mesh
            .vertices
            .par_iter()
            .map(|&v| v.is_finite() && wall(v, 2.0 * WALL_TOUCH_M) <= WALL_TOUCH_M)
            .collect();
        let (mesh, tris) = (self.mesh, &self.tris);
        self.standoff_m = self
            .ids
            .par_iter()
            .zip(tris)
            .map(|(&id, tri)| {
                let on = mesh.triangles[id as usize]
                    .iter()
                    .all(|&k| touching[k as usize]);
                if !on {
                    return None;
                }
                let (a, b, c) = (tri.v0, tri.v0 + tri.e1, tri.v0 + tri.e2);
                let longest = tri.e1.length().max(tri.e2.length()).max((c - b).length());
                let points = [
                    (a + b) * 0.5,
                    (b + c) * 0.5,
                    (c + a) * 0.5,
                    (a + b + c) / 3.0,
                ];
                Some(
                    points
                        .iter()
                        .fold(WALL_TOUCH_M, |m, &p| m.max(wall(p, longest))),
                )
            })
            .collect();
    }

    /// The nearest hit after `t_min` and before `t_max`.
    pub(crate) fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<MeshHit> {
        let mut uv = (0.0, 0.0);
        let tris = &self.tris;
        let (k, t) = self.bvh.nearest(o, d, t_max, |p, t_max| {
            let (t, u, v) = tris[p as usize].hit(o, d, t_min, t_max)?;
            uv = (u, v);
            Some(t)
        })?;
        let tri = &self.tris[k as usize];
        let geometric = tri.e1.cross(tri.e2).normalize_or_zero();
        let entering = geometric.dot(d) < 0.0;
        let tri_id = self.ids[k as usize] as usize;
        let normal = self.smooth_normal(tri_id, uv, geometric);
        Some(MeshHit {
            t,
            normal,
            entering,
            wall_standoff_m: self.standoff_m.get(k as usize).copied().flatten(),
        })
    }

    /// The box around the surface (`None` if it has no triangles).
    pub(crate) fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bvh.bounds()
    }

    /// Whether the ray `o + t·d` (`t ≥ 0`) may meet the surface: `false` only where no
    /// query along that line can hit it ([`Bvh::meets_leaf`] with [`MAY_MEET_PAD_M`]).
    pub(crate) fn may_meet(&self, o: Vec3, d: Vec3) -> bool {
        self.bvh.meets_leaf(o, d, MAY_MEET_PAD_M)
    }

    /// Every crossing of the surface after `t_min` and before `t_max` in one traversal,
    /// as `(t, entering)`: the `out.len()` nearest, sorted by `t`. Returns how many.
    pub(crate) fn crossings(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
        out: &mut [(f32, bool)],
    ) -> usize {
        if out.is_empty() {
            return 0;
        }
        let mut n = 0;
        let tris = &self.tris;
        self.bvh.each(o, d, t_max, |p| {
            let tri = &tris[p as usize];
            let Some((t, _, _)) = tri.hit(o, d, t_min, t_max) else {
                return true;
            };
            let entering = tri.e1.cross(tri.e2).normalize_or_zero().dot(d) < 0.0;
            n = insert_crossing(out, n, t, entering);
            true
        });
        n
    }

    /// The interpolated vertex normal, or the face normal where vertex normals are
    /// missing or disagree with the face (which would shade the wrong side).
    fn smooth_normal(&self, tri: usize, (u, v): (f32, f32), geometric: Vec3) -> Vec3 {
        let idx = self.mesh.triangles[tri];
        let normals = &self.mesh.normals;
        let get = |k: u32| normals.get(k as usize).copied().filter(|n| n.is_finite());
        match (get(idx[0]), get(idx[1]), get(idx[2])) {
            (Some(a), Some(b), Some(c)) => {
                let n = (a * (1.0 - u - v) + b * u + c * v).normalize_or_zero();
                if n.dot(geometric) > 0.0 { n } else { geometric }
            }
            _ => geometric,
        }
    }
}

/// The particle spheres prepared for ray queries.
pub(crate) struct SphereAccel {
    bvh: Bvh,
    centres: Vec<Vec3>,
    colours: Vec<Vec3>,
    radius_m: f32,
}

/// A hit on a particle sphere.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SphereHit {
    pub t: f32,
    pub normal: Vec3,
    pub colour: Vec3,
}

impl SphereAccel {
    /// The box around all spheres (`None` without any).
    pub(crate) fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bvh.bounds()
    }

    /// Whether the ray `o + t·d` (`t ≥ 0`) may meet a sphere, as [`MeshAccel::may_meet`].
    pub(crate) fn may_meet(&self, o: Vec3, d: Vec3) -> bool {
        self.bvh.meets_leaf(o, d, MAY_MEET_PAD_M)
    }

    /// Spheres of radius `radius_m` at the finite `centres`, each with a linear colour.
    pub(crate) fn new(centres: &[Vec3], colours: &[Vec3], radius_m: f32) -> SphereAccel {
        let r = if radius_m.is_finite() && radius_m > 0.0 {
            radius_m
        } else {
            0.01
        };
        let keep: Vec<usize> = (0..centres.len().min(colours.len()))
            .filter(|&i| centres[i].is_finite())
            .collect();
        let boxes: Vec<(Vec3, Vec3)> = keep
            .iter()
            .map(|&i| (centres[i] - Vec3::splat(r), centres[i] + Vec3::splat(r)))
            .collect();
        let mut bvh = Bvh::build(&boxes);
        let order = bvh.take_leaf_order();
        SphereAccel {
            bvh,
            centres: order.iter().map(|&k| centres[keep[k as usize]]).collect(),
            colours: order.iter().map(|&k| colours[keep[k as usize]]).collect(),
            radius_m: r,
        }
    }

    pub(crate) fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<SphereHit> {
        let r2 = self.radius_m * self.radius_m;
        let centres = &self.centres;
        let (k, t) = self.bvh.nearest(o, d, t_max, |p, t_max| {
            let oc = o - centres[p as usize];
            let b = oc.dot(d);
            let disc = b * b - (oc.length_squared() - r2);
            if disc < 0.0 {
                return None;
            }
            let t = -b - disc.sqrt();
            (t > t_min && t < t_max).then_some(t)
        })?;
        let normal = ((o + d * t - self.centres[k as usize]) / self.radius_m).normalize_or_zero();
        Some(SphereHit {
            t,
            normal,
            colour: self.colours[k as usize],
        })
    }
}

/// Inserts the crossing `(t, entering)` into the first `n` of `out`, kept sorted by `t`
/// and at most `out.len()` long (a crossing beyond a full list is dropped); returns the
/// new count. `out` is not empty.
pub(crate) fn insert_crossing(out: &mut [(f32, bool)], n: usize, t: f32, entering: bool) -> usize {
    if n == out.len() && t >= out[n - 1].0 {
        return n;
    }
    let mut i = n.min(out.len() - 1);
    while i > 0 && out[i - 1].0 > t {
        if i < out.len() {
            out[i] = out[i - 1];
        }
        i -= 1;
    }
    out[i] = (t, entering);
    (n + 1).min(out.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Facets on a curved wall are marked with their sagitta; facets off it are not; and
    /// a ray meets each with its own mark, in whatever order the hierarchy keeps them.
    #[test]
    fn facets_on_a_wall_are_marked_with_how_far_they_stand_off_it() {
        // The inside of a sphere of radius 50 mm: facets of circumradius 8 mm on its
        // lower part, every other one with its corners on it, the others 1 mm inside.
        let radius = 0.05_f32;
        let wall = |p: Vec3, limit: f32| (radius - p.length()).abs().min(limit);
        let mut mesh = TriangleMesh::default();
        let mut centres = Vec::new();
        // Two rings, eight facets and four, none over another.
        for i in 0..12u32 {
            let (polar, azimuth): (f32, f32) = if i < 8 {
                (2.3, i as f32 * std::f32::consts::FRAC_PI_4)
            } else {
                (2.75, (i - 8) as f32 * std::f32::consts::FRAC_PI_2 + 0.3)
            };
            let axis = Vec3::new(
                polar.sin() * azimuth.cos(),
                polar.sin() * azimuth.sin(),
                polar.cos(),
            );
            let (u, v) = axis.any_orthonormal_pair();
            let inset = if i % 2 == 0 { 0.0 } else { 1e-3 };
            let first = mesh.vertices.len() as u32;
            for k in 0..3 {
                let a = k as f32 * std::f32::consts::TAU / 3.0;
                let on = (axis * radius + (u * a.cos() + v * a.sin()) * 0.008).normalize();
                mesh.vertices.push(on * (radius - inset));
                mesh.normals.push(-on);
            }
            mesh.triangles.push([first, first + 1, first + 2]);
            centres.push(axis);
        }
        let mut accel = MeshAccel::new(&mesh);
        assert_ne!(
            accel.ids,
            (0..12).collect::<Vec<u32>>(),
            "the hierarchy keeps the facets in another order"
        );
        accel.mark_walls(wall);
        for (i, axis) in centres.iter().enumerate() {
            let hit = accel
                .intersect(Vec3::ZERO, *axis, 0.0, 1.0)
                .expect("a ray out meets its facet");
            if i % 2 == 0 {
                // The centre of a facet of circumradius r stands r²/(2R) = 0.64 mm off.
                let gap = hit
                    .wall_standoff_m
                    .expect("the facet on the wall is marked");
                assert!((gap - 0.64e-3).abs() < 0.03e-3, "facet {i}: {gap}");
            } else {
                assert_eq!(hit.wall_standoff_m, None, "facet {i}, 1 mm off the wall");
            }
        }
    }

    /// The hierarchy finds the same nearest triangle as testing them all.
    #[test]
    fn bvh_matches_brute_force() {
        let mut mesh = TriangleMesh::default();
        let mut s = 12345u32;
        let mut rnd = || {
            s = s.wrapping_mul(1664525).wrapping_add(1013904223);
            (s >> 8) as f32 / (1u32 << 24) as f32
        };
        for i in 0..300 {
            let c = Vec3::new(rnd(), rnd(), rnd());
            for _ in 0..3 {
                mesh.vertices
                    .push(c + 0.1 * Vec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5));
                mesh.normals.push(Vec3::Z);
            }
            mesh.triangles.push([3 * i, 3 * i + 1, 3 * i + 2]);
        }
        mesh.vertices.push(Vec3::NAN);
        mesh.triangles.push([900, 1, 2]);
        mesh.triangles.push([0, 1, 99999]);
        let accel = MeshAccel::new(&mesh);
        let mut may = 0;
        for _ in 0..500 {
            let o = Vec3::new(rnd(), rnd(), -1.0);
            let d = (Vec3::new(rnd(), rnd(), rnd()) - o).normalize();
            let fast = accel.intersect(o, d, 0.0, f32::INFINITY).map(|h| h.t);
            let slow = accel
                .tris
                .iter()
                .filter_map(|t| t.hit(o, d, 0.0, f32::INFINITY).map(|h| h.0))
                .fold(None, |m: Option<f32>, t| Some(m.map_or(t, |m| m.min(t))));
            assert_eq!(fast, slow);
            // Every crossing, in one traversal, as testing them all finds them.
            let mut out = [(0.0, false); 400];
            let n = accel.crossings(o, d, 0.0, f32::INFINITY, &mut out);
            let mut all: Vec<f32> = accel
                .tris
                .iter()
                .filter_map(|t| t.hit(o, d, 0.0, f32::INFINITY).map(|h| h.0))
                .collect();
            all.sort_by(f32::total_cmp);
            assert_eq!(out[..n].iter().map(|c| c.0).collect::<Vec<_>>(), all);
            // A line that cannot meet the surface meets no triangle, from any origin
            // along it.
            if !accel.may_meet(o, d) {
                assert!(all.is_empty());
                let ahead = o + 0.37 * d;
                assert!(accel.intersect(ahead, d, 0.0, f32::INFINITY).is_none());
            } else {
                may += 1;
            }
        }
        assert!(
            may > 100 && may < 500,
            "{may} of 500 rays may meet the mesh"
        );
    }

    #[test]
    fn empty_inputs_never_hit() {
        let mesh = TriangleMesh::default();
        assert!(
            MeshAccel::new(&mesh)
                .intersect(Vec3::ZERO, Vec3::X, 0.0, 1e9)
                .is_none()
        );
        let s = SphereAccel::new(&[], &[], 0.1);
        assert!(s.intersect(Vec3::ZERO, Vec3::X, 0.0, 1e9).is_none());
    }
}
