//! Every solid of a frame in one bounding volume hierarchy: each solid's tree is built
//! on its own (in parallel), then joined under a small top tree. Queries give the
//! nearest hit with its side (entering or leaving the solid), the crossings along a
//! shadow ray, and the distance to the nearest surface.

use crate::accel::Tri;
use crate::bvh::Bvh;
use crate::solids::{SolidMaterial, SolidSurface};
use glam::Vec3;
use rayon::prelude::*;

/// How a hit surface is drawn, ready for shading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Material {
    Glass,
    /// Linear albedo.
    Opaque(Vec3),
}

/// A hit on a solid.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SolidHit {
    /// Ray parameter (m).
    pub t: f32,
    /// Smooth (interpolated) outward unit normal.
    pub normal: Vec3,
    /// Whether the ray enters the solid here (it meets the triangle's front side).
    pub entering: bool,
    pub material: Material,
}

/// All solids of a frame prepared for ray queries.
pub(crate) struct SolidAccel {
    bvh: Bvh,
    tris: Vec<Tri>,
    /// Outward vertex normals of each triangle's corners; zero where a mesh has none.
    normals: Vec<[Vec3; 3]>,
    /// The solid of each triangle, an index into `materials`.
    solid: Vec<u32>,
    materials: Vec<Material>,
    /// The box around the opaque solids, whose shadows may have fine detail.
    opaque_bounds: Option<(Vec3, Vec3)>,
    /// The box around each solid (`None` for one without valid triangles).
    solid_bounds: Vec<Option<(Vec3, Vec3)>>,
}

/// Same-side crossings closer than this (m) are one crossing of a shared edge, which
/// [`Tri::hit_closed`] reports on both of its triangles.
const SAME_CROSSING_M: f32 = 1e-5;

/// A hit found during a traversal: ray parameter, triangle, barycentrics.
type Candidate = (f32, u32, f32, f32);

/// A hit and the next one behind it: a pass's entry and exit.
type GlassPair = (SolidHit, Option<SolidHit>);

/// Most hits [`SolidAccel::line_crossings`] keeps: the two walls of a glass crossed
/// twice, with room for a shared edge's second hit at each.
pub(crate) const LINE_CROSSINGS: usize = 8;

/// The solid hits along one straight line from its origin, nearest first: the
/// entries and exits of the glass passes a ray makes before it turns.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LineCrossings {
    hits: [Candidate; LINE_CROSSINGS],
    n: usize,
    /// Whether the list is full: hits at or beyond the last kept may be missing.
    full: bool,
}

impl LineCrossings {
    /// No hits, known to be complete.
    pub(crate) const EMPTY: LineCrossings = LineCrossings {
        hits: [(0.0, 0, 0.0, 0.0); LINE_CROSSINGS],
        n: 0,
        full: false,
    };

    fn insert(&mut self, c: Candidate) {
        let n = self.n;
        if n == LINE_CROSSINGS && c.0 >= self.hits[n - 1].0 {
            return;
        }
        let mut i = n.min(LINE_CROSSINGS - 1);
        while i > 0 && self.hits[i - 1].0 > c.0 {
            if i < LINE_CROSSINGS {
                self.hits[i] = self.hits[i - 1];
            }
            i -= 1;
        }
        self.hits[i] = c;
        self.n = (n + 1).min(LINE_CROSSINGS);
        self.full |= n + 1 >= LINE_CROSSINGS;
    }

    /// What [`SolidAccel::intersect_pair`] answers for the same line from `ahead`
    /// metres past its origin (parameters counted from there), read from the list;
    /// `None` where the list cannot tell (it is full and the answer may lie past it).
    pub(crate) fn pair(
        &self,
        accel: &SolidAccel,
        d: Vec3,
        ahead: f32,
        t_min: f32,
        t_max: f32,
        gap: f32,
    ) -> Option<Option<GlassPair>> {
        let hits = &self.hits[..self.n];
        let Some(i) = hits.iter().position(|c| c.0 - ahead > t_min) else {
            return (!self.full).then_some(None);
        };
        let first = hits[i];
        if first.0 - ahead >= t_max {
            return Some(None);
        }
        let second = match hits[i + 1..].iter().find(|c| c.0 >= first.0 + gap) {
            Some(s) => (s.0 - ahead < t_max).then_some(*s),
            None if self.full => return None,
            None => None,
        };
        let at = |c: Candidate| {
            let h = accel.hit(c, d);
            SolidHit {
                t: c.0 - ahead,
                ..h
            }
        };
        Some(Some((at(first), second.map(at))))
    }
}

/// One solid's triangles in its tree's leaf order.
struct Part {
    bvh: Bvh,
    tris: Vec<Tri>,
    normals: Vec<[Vec3; 3]>,
}

fn build_part(solid: &SolidSurface<'_>) -> Part {
    let mesh = &*solid.mesh;
    let mut tris = Vec::with_capacity(mesh.triangles.len());
    let mut normals = Vec::with_capacity(mesh.triangles.len());
    let mut boxes = Vec::with_capacity(mesh.triangles.len());
    for t in &mesh.triangles {
        let Some([a, b, c]) = vertices(&mesh.vertices, *t) else {
            continue;
        };
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            continue;
        }
        let e1 = b - a;
        let e2 = c - a;
        let face = e1.cross(e2).normalize_or_zero();
        let corner = |k: u32| {
            mesh.normals
                .get(k as usize)
                .copied()
                .filter(|n| n.is_finite() && n.dot(face) > 0.0)
                .map_or(Vec3::ZERO, |n| n.normalize_or_zero())
        };
        tris.push(Tri { v0: a, e1, e2 });
        normals.push(t.map(corner));
        boxes.push((a.min(b).min(c), a.max(b).max(c)));
    }
    let mut bvh = Bvh::build(&boxes);
    let order = bvh.take_leaf_order();
    Part {
        bvh,
        tris: order.iter().map(|&k| tris[k as usize]).collect(),
        normals: order.iter().map(|&k| normals[k as usize]).collect(),
    }
}

fn vertices(v: &[Vec3], t: [u32; 3]) -> Option<[Vec3; 3]> {
    Some([
        *v.get(t[0] as usize)?,
        *v.get(t[1] as usize)?,
        *v.get(t[2] as usize)?,
    ])
}

impl SolidAccel {
    /// Builds over every solid's valid triangles (bad indices and non-finite vertices
    /// are skipped); `None` if there are none.
    pub(crate) fn new(solids: &[SolidSurface<'_>]) -> Option<SolidAccel> {
        let parts: Vec<Part> = solids.par_iter().map(build_part).collect();
        let bvh = Bvh::combine(&parts.iter().map(|p| &p.bvh).collect::<Vec<_>>());
        bvh.bounds()?;
        let mut opaque_bounds: Option<(Vec3, Vec3)> = None;
        let materials = solids
            .iter()
            .zip(&parts)
            .map(|(s, p)| match s.material {
                SolidMaterial::Glass => Material::Glass,
                SolidMaterial::Opaque { colour_linear_rgb } => {
                    if let Some((a, b)) = p.bvh.bounds() {
                        opaque_bounds =
                            Some(opaque_bounds.map_or((a, b), |(c, d)| (a.min(c), b.max(d))));
                    }
                    Material::Opaque(Vec3::from(colour_linear_rgb.map(|c| {
                        if c.is_finite() {
                            c.clamp(0.0, 1.0)
                        } else {
                            0.5
                        }
                    })))
                }
            })
            .collect();
        let solid_bounds = parts.iter().map(|p| p.bvh.bounds()).collect();
        let n: usize = parts.iter().map(|p| p.tris.len()).sum();
        let (mut tris, mut normals, mut solid) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for (i, p) in parts.into_iter().enumerate() {
            solid.extend(std::iter::repeat_n(i as u32, p.tris.len()));
            tris.extend(p.tris);
            normals.extend(p.normals);
        }
        Some(SolidAccel {
            bvh,
            tris,
            normals,
            solid,
            materials,
            opaque_bounds,
            solid_bounds,
        })
    }

    /// The box around the opaque solids (`None` without any).
    pub(crate) fn opaque_bounds(&self) -> Option<(Vec3, Vec3)> {
        self.opaque_bounds
    }

    /// The nearest hit after `t_min` and before `t_max`.
    pub(crate) fn intersect(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<SolidHit> {
        let tris = &self.tris;
        let mut best = None;
        self.bvh.traverse(o, d, t_max, |p, t_max| {
            match tris[p as usize].hit_closed(o, d, t_min, t_max) {
                Some((t, u, v)) => {
                    best = Some((t, p, u, v));
                    t
                }
                None => t_max,
            }
        });
        best.map(|h| self.hit(h, d))
    }

    /// The nearest hit after `t_min` and before `t_max`, and the nearest at least `gap`
    /// behind it (nearer ones are the same crossing, seen on both triangles of an
    /// edge), also before `t_max`: a glass pass's entry and exit in one traversal.
    pub(crate) fn intersect_pair(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
        gap: f32,
    ) -> Option<GlassPair> {
        let tris = &self.tris;
        let mut first: Option<Candidate> = None;
        let mut second: Option<Candidate> = None;
        self.bvh.traverse(o, d, t_max, |p, bound| {
            let Some((t, u, v)) = tris[p as usize].hit_closed(o, d, t_min, bound) else {
                return bound;
            };
            let h = (t, p, u, v);
            match first {
                None => first = Some(h),
                Some(f) if t < f.0 => {
                    if t <= f.0 - gap {
                        second = Some(f);
                    }
                    first = Some(h);
                }
                Some(f) if t >= f.0 + gap => second = Some(h),
                Some(_) => {}
            }
            // Only hits before the second can change either.
            second.map_or(t_max, |s| s.0)
        });
        first.map(|f| (self.hit(f, d), second.map(|s| self.hit(s, d))))
    }

    /// The nearest [`LINE_CROSSINGS`] hits after `t_min` and before `t_max`, sorted,
    /// in one traversal: every glass pass along a straight line read from one query
    /// instead of one query from each pass's exit.
    pub(crate) fn line_crossings(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> LineCrossings {
        let tris = &self.tris;
        let mut line = LineCrossings::EMPTY;
        self.bvh.traverse(o, d, t_max, |p, bound| {
            if let Some((t, u, v)) = tris[p as usize].hit_closed(o, d, t_min, bound) {
                line.insert((t, p, u, v));
            }
            // Once full, only hits before the last kept can change the list.
            if line.full {
                line.hits[LINE_CROSSINGS - 1].0
            } else {
                t_max
            }
        });
        line
    }

    /// The hit of a candidate: its smooth normal, side and material.
    fn hit(&self, (t, k, u, v): Candidate, d: Vec3) -> SolidHit {
        let k = k as usize;
        let tri = &self.tris[k];
        let face = tri.e1.cross(tri.e2).normalize_or_zero();
        let [a, b, c] = self.normals[k];
        // Corners without a usable normal fall back to the face's.
        let pick = |n: Vec3| if n == Vec3::ZERO { face } else { n };
        let smooth = (pick(a) * (1.0 - u - v) + pick(b) * u + pick(c) * v).normalize_or_zero();
        let normal = if smooth.dot(face) > 0.0 { smooth } else { face };
        SolidHit {
            t,
            normal,
            entering: face.dot(d) < 0.0,
            material: self.materials[self.solid[k] as usize],
        }
    }

    /// Every crossing of a glass surface after `t_min` and before `t_max` in one
    /// traversal, as `(t, entering)`: the `out.len()` nearest, sorted by `t`, a shared
    /// edge's two hits counted once. `None` if an opaque solid is in the way.
    pub(crate) fn crossings(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
        out: &mut [(f32, bool)],
    ) -> Option<usize> {
        if out.is_empty() {
            return Some(0);
        }
        let mut n = 0;
        let mut blocked = false;
        let (tris, solid, materials) = (&self.tris, &self.solid, &self.materials);
        self.bvh.each(o, d, t_max, |p| {
            let tri = &tris[p as usize];
            let Some((t, _, _)) = tri.hit_closed(o, d, t_min, t_max) else {
                return true;
            };
            if materials[solid[p as usize] as usize] != Material::Glass {
                blocked = true;
                return false;
            }
            let entering = tri.e1.cross(tri.e2).dot(d) < 0.0;
            n = crate::accel::insert_crossing(out, n, t, entering);
            true
        });
        if blocked {
            return None;
        }
        // Drop the second hit of a shared edge (same side, nearly the same place).
        let mut kept = 0;
        for i in 0..n {
            let c = out[i];
            if kept > 0 {
                let last = out[kept - 1];
                if last.1 == c.1 && c.0 - last.0 < SAME_CROSSING_M {
                    continue;
                }
            }
            out[kept] = c;
            kept += 1;
        }
        Some(kept)
    }

    /// The distance from `p` to the nearest solid surface, or `limit` if that is nearer;
    /// within a factor `1 + tolerance` above the true one.
    pub(crate) fn distance(&self, p: Vec3, limit: f32, tolerance: f32) -> f32 {
        let tris = &self.tris;
        let slack = (1.0 + tolerance.max(0.0)).powi(2);
        self.bvh
            .nearest_point(p, limit * limit, slack, |k| {
                tris[k as usize].distance_squared(p)
            })
            .sqrt()
    }

    /// The box around each solid's triangles (`None` for a solid without any).
    pub(crate) fn solid_bounds(&self) -> &[Option<(Vec3, Vec3)>] {
        &self.solid_bounds
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use pour_sph::surface::TriangleMesh;
    use std::borrow::Cow;

    /// A closed box of outward triangles, normals split at its edges.
    fn cube(centre: Vec3, half: f32) -> TriangleMesh {
        let mut m = TriangleMesh::default();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let n =
                    Vec3::from_array(std::array::from_fn(|i| if i == axis { sign } else { 0.0 }));
                let u =
                    Vec3::from_array(std::array::from_fn(|i| (i == (axis + 1) % 3) as u8 as f32));
                let v = n.cross(u);
                let base = m.vertices.len() as u32;
                for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                    m.vertices.push(centre + half * (n + a * u + b * v));
                    m.normals.push(n);
                }
                m.triangles.push([base, base + 1, base + 2]);
                m.triangles.push([base, base + 2, base + 3]);
            }
        }
        m
    }

    #[test]
    fn hits_crossings_and_distances_of_two_boxes() {
        let a = cube(Vec3::ZERO, 0.5);
        let b = cube(Vec3::new(3.0, 0.0, 0.0), 0.5);
        let solids = [
            SolidSurface::glass(Cow::Borrowed(&a)),
            SolidSurface::opaque(Cow::Borrowed(&b), [0.8, 0.1, 0.1]),
        ];
        assert!(a.volume() > 0.0, "outward triangles");
        let accel = SolidAccel::new(&solids).unwrap();
        let o = Vec3::new(-2.0, 0.1, 0.2);
        let h = accel.intersect(o, Vec3::X, 0.0, f32::INFINITY).unwrap();
        assert!((h.t - 1.5).abs() < 1e-5 && h.entering && h.material == Material::Glass);
        assert!((h.normal + Vec3::X).length() < 1e-5);
        let exit = accel
            .intersect(o, Vec3::X, h.t + 1e-4, f32::INFINITY)
            .unwrap();
        assert!((exit.t - 2.5).abs() < 1e-5 && !exit.entering);
        let (entry, pair_exit) = accel.intersect_pair(o, Vec3::X, 0.0, 3.0, 1e-4).unwrap();
        assert_eq!((entry.t, pair_exit.map(|e| e.t)), (h.t, Some(exit.t)));
        // Through a shared edge of the near face: the exit is still found behind it.
        let to_edge = (Vec3::new(-0.5, 0.0, 0.0) - o).normalize();
        let (entry, pair_exit) = accel.intersect_pair(o, to_edge, 0.0, 3.0, 1e-4).unwrap();
        assert!(entry.entering && !pair_exit.unwrap().entering);
        let far = accel
            .intersect(o, Vec3::X, exit.t + 1e-4, f32::INFINITY)
            .unwrap();
        assert_eq!(far.material, Material::Opaque(Vec3::new(0.8, 0.1, 0.1)));
        let mut out = [(0.0, false); 8];
        assert_eq!(
            accel.crossings(o, Vec3::X, 0.0, f32::INFINITY, &mut out),
            None
        );
        let n = accel.crossings(o, Vec3::X, 0.0, 3.0, &mut out).unwrap();
        assert_eq!(&out[..n], &[(1.5, true), (2.5, false)]);
        // Through an edge and a corner: still one entry and one exit.
        for target in [Vec3::new(0.0, 0.5, 0.0), Vec3::splat(0.5)] {
            let o = Vec3::new(-2.0, -1.3, -0.7);
            let d = (target - o).normalize();
            let n = accel.crossings(o, d, 0.0, 3.5, &mut out).unwrap();
            assert_eq!(n, 2, "{:?}", &out[..n]);
            assert!(out[0].1 && !out[1].1);
        }
        // One traversal of the line answers each pass as a query from there would.
        let line = accel.line_crossings(o, Vec3::X, 0.0, 6.0);
        for ahead in [0.0, 1.0, 2.0, 2.6, 3.0, 4.0] {
            let from = o + Vec3::X * ahead;
            let read = line.pair(&accel, Vec3::X, ahead, 1e-4, 6.0 - ahead, 1e-4);
            let queried = accel.intersect_pair(from, Vec3::X, 1e-4, 6.0 - ahead, 1e-4);
            let key = |p: Option<GlassPair>| {
                p.map(|(h, e)| (h.t, h.entering, e.map(|e| (e.t, e.entering))))
            };
            let (read, queried) = (key(read.expect("few hits")), key(queried));
            let close = |a: f32, b: f32| (a - b).abs() < 1e-5;
            match (read, queried) {
                (None, None) => {}
                (Some((t, en, e)), Some((u, eu, f))) => {
                    assert!(close(t, u) && en == eu, "{ahead}: {read:?} {queried:?}");
                    assert_eq!(e.is_some(), f.is_some());
                    if let (Some((a, x)), Some((b, y))) = (e, f) {
                        assert!(close(a, b) && x == y);
                    }
                }
                _ => panic!("{ahead}: {read:?} {queried:?}"),
            }
        }
        assert!((accel.distance(Vec3::new(1.5, 0.0, 0.0), 9.0, 0.0) - 1.0).abs() < 1e-5);
        assert!((accel.distance(Vec3::new(0.0, 0.0, 0.0), 9.0, 0.0) - 0.5).abs() < 1e-5);
        assert_eq!(accel.distance(Vec3::new(0.0, 0.0, 5.0), 2.0, 0.0), 2.0);
        let loose = accel.distance(Vec3::new(0.7, 0.9, 0.1), 9.0, 0.1);
        let exact = accel.distance(Vec3::new(0.7, 0.9, 0.1), 9.0, 0.0);
        assert!(
            loose >= exact && loose <= 1.1 * exact + 1e-6,
            "{loose} {exact}"
        );
    }
}
