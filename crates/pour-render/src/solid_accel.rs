//! Every solid of a frame in one bounding volume hierarchy: each solid's tree is built
//! on its own (in parallel), then joined under a small top tree; glass vessels with an
//! exact shape are met exactly instead ([`crate::exact_wall`]). Queries give the
//! nearest hit with its side (entering or leaving the solid), the crossings along a
//! shadow ray, and the distance to the nearest surface.

use crate::accel::Tri;
use crate::bvh::Bvh;
use crate::exact_wall::PosedWall;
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
    /// The glass walls met exactly (not in `bvh`).
    walls: Vec<PosedWall>,
}

/// Marks a [`Candidate`] on an exact wall (always glass): `k` is then this bit and the
/// entering side in bit 0, and `(u, v)` the outward normal in
/// octahedral coordinates (Meyer et al. 2010, "On floating-point normal vectors"),
/// since a wall has no triangle to interpolate one from.
const WALL_HIT: u32 = 1 << 31;

/// A unit vector in octahedral coordinates, two numbers in `[-1, 1]`.
fn octahedral(n: Vec3) -> (f32, f32) {
    let l1 = n.x.abs() + n.y.abs() + n.z.abs();
    let (x, y) = (n.x / l1, n.y / l1);
    if n.z >= 0.0 {
        (x, y)
    } else {
        (
            (1.0 - y.abs()) * if x >= 0.0 { 1.0 } else { -1.0 },
            (1.0 - x.abs()) * if y >= 0.0 { 1.0 } else { -1.0 },
        )
    }
}

/// The unit vector of octahedral coordinates `(u, v)` ([`octahedral`]).
fn from_octahedral(u: f32, v: f32) -> Vec3 {
    let z = 1.0 - u.abs() - v.abs();
    let (x, y) = if z >= 0.0 {
        (u, v)
    } else {
        (
            (1.0 - v.abs()) * if u >= 0.0 { 1.0 } else { -1.0 },
            (1.0 - u.abs()) * if v >= 0.0 { 1.0 } else { -1.0 },
        )
    };
    Vec3::new(x, y, z).normalize_or_zero()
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

/// `solid`'s triangles, or none where it is met exactly (`exact`).
fn build_part(solid: &SolidSurface<'_>, exact: bool) -> Part {
    if exact {
        return Part {
            bvh: Bvh::default(),
            tris: Vec::new(),
            normals: Vec::new(),
        };
    }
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

/// The exact wall rays meet instead of `solid`'s mesh: a glass solid's exact shape
/// where its mesh is a mesh of it ([`PosedWall::fits`]).
fn exact_glass(solid: &SolidSurface<'_>) -> Option<PosedWall> {
    let wall = PosedWall::new(solid.exact.as_ref()?);
    (solid.material == SolidMaterial::Glass && wall.fits(&solid.mesh)).then_some(wall)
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
        let exact: Vec<Option<PosedWall>> = solids.iter().map(exact_glass).collect();
        let parts: Vec<Part> = solids
            .par_iter()
            .zip(&exact)
            .map(|(s, e)| build_part(s, e.is_some()))
            .collect();
        let bvh = Bvh::combine(&parts.iter().map(|p| &p.bvh).collect::<Vec<_>>());
        let walls: Vec<PosedWall> = exact.iter().flatten().copied().collect();
        if bvh.bounds().is_none() && walls.is_empty() {
            return None;
        }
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
        let solid_bounds = solids
            .iter()
            .zip(&parts)
            .zip(&exact)
            .map(|((s, p), e)| {
                if e.is_some() {
                    let b = s.bounds();
                    (!b.is_empty()).then_some((b.min, b.max))
                } else {
                    p.bvh.bounds()
                }
            })
            .collect();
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
            walls,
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
        self.each_wall_hit(o, d, t_min, t_max, |c| {
            if best.is_none_or(|b| c.0 < b.0) {
                best = Some(c);
            }
        });
        best.map(|h| self.hit(h, d))
    }

    /// Calls `f` with every crossing of an exact wall after `t_min` and before `t_max`
    /// as a [`Candidate`] (see [`WALL_HIT`]).
    fn each_wall_hit(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
        mut f: impl FnMut(Candidate),
    ) {
        for wall in &self.walls {
            let (hits, n) = wall.crossings(o, d, t_min, t_max);
            for &(t, normal, entering) in &hits[..n] {
                let (u, v) = octahedral(normal);
                f((t, WALL_HIT | entering as u32, u, v));
            }
        }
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
        let mut offer = |h: Candidate| {
            let t = h.0;
            match first {
                None => first = Some(h),
                Some(f) if t < f.0 => {
                    if t <= f.0 - gap {
                        second = Some(f);
                    }
                    first = Some(h);
                }
                Some(f) if t >= f.0 + gap && second.is_none_or(|s| t < s.0) => second = Some(h),
                Some(_) => {}
            }
            // Only hits before the second can change either.
            second.map_or(t_max, |s| s.0)
        };
        self.bvh.traverse(o, d, t_max, |p, bound| {
            let Some((t, u, v)) = tris[p as usize].hit_closed(o, d, t_min, bound) else {
                return bound;
            };
            offer((t, p, u, v))
        });
        self.each_wall_hit(o, d, t_min, t_max, |c| {
            offer(c);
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
        self.each_wall_hit(o, d, t_min, t_max, |c| line.insert(c));
        line
    }

    /// The hit of a candidate: its smooth normal, side and material.
    fn hit(&self, (t, k, u, v): Candidate, d: Vec3) -> SolidHit {
        if k & WALL_HIT != 0 {
            return SolidHit {
                t,
                normal: from_octahedral(u, v),
                entering: k & 1 == 1,
                // Only glass is met exactly.
                material: Material::Glass,
            };
        }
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
        for wall in &self.walls {
            let (hits, k) = wall.crossings(o, d, t_min, t_max);
            for &(t, _, entering) in &hits[..k] {
                n = crate::accel::insert_crossing(out, n, t, entering);
            }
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
        let meshes = self
            .bvh
            .nearest_point(p, limit * limit, slack, |k| {
                tris[k as usize].distance_squared(p)
            })
            .sqrt();
        self.walls
            .iter()
            .fold(meshes, |m, wall| m.min(wall.distance(p)))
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

    /// The four vessels, tilted and moved, met exactly and through their meshes: the
    /// same hits (within the facets' sag), the same sides and the same crossings along
    /// a fan of rays; a mesh moved without its exact shape is met as a mesh.
    #[test]
    fn exact_walls_answer_as_their_meshes_do() {
        use pour_sph::solid::Pose;
        let pose = Pose {
            position_m: Vec3::new(0.3, -0.1, 0.2),
            orientation: glam::Quat::from_axis_angle(Vec3::new(1.0, 0.5, 0.2).normalize(), 0.7),
        };
        for v in crate::exact_wall::tests::vessels() {
            let shape = v.shape;
            let exact = SolidSurface::from_vessel(&v).posed(pose);
            let mesh = SolidSurface::glass(exact.mesh.clone());
            let (a, b) = (
                SolidAccel::new(std::slice::from_ref(&exact)).unwrap(),
                SolidAccel::new(std::slice::from_ref(&mesh)).unwrap(),
            );
            assert_eq!(
                (a.walls.len(), a.tris.len()),
                (1, 0),
                "{shape:?} met exactly"
            );
            assert_eq!(b.walls.len(), 0);
            assert_eq!(a.solid_bounds(), b.solid_bounds());
            let centre = pose.to_world(v.bounds().center());
            let (mut hits, mut same_count, mut far, mut grazing) = (0, 0, 0, 0);
            for i in 0..400 {
                let (s, t) = (i as f32 * 0.7, (i as f32 * 0.37).sin() * 1.4);
                let o = centre + Vec3::new(s.cos() * t.cos(), s.sin() * t.cos(), t.sin()) * 2.0;
                let aim = Vec3::new(
                    (i as f32 * 1.3).sin(),
                    (i as f32 * 2.1).cos(),
                    (i as f32 * 0.9).sin(),
                ) * 0.3;
                let d = (centre + aim - o).normalize();
                let (ha, hb) = (
                    a.intersect(o, d, 0.0, f32::INFINITY),
                    b.intersect(o, d, 0.0, f32::INFINITY),
                );
                // A ray grazing the wall may miss the facets or the exact wall alone.
                if ha.is_some() != hb.is_some() {
                    grazing += 1;
                    continue;
                }
                if let (Some(ha), Some(hb)) = (ha, hb) {
                    hits += 1;
                    // 128 facets around the axis sag by r (1 − cos(π/128)) ≈ 0.1 mm;
                    // grazing rays meet them farther apart.
                    assert!(
                        (ha.t - hb.t).abs() < 3e-3,
                        "{shape:?} ray {i}: {} {}",
                        ha.t,
                        hb.t
                    );
                    assert!(ha.entering && hb.entering);
                    assert!(ha.normal.dot(hb.normal) > 0.9, "{shape:?} ray {i}");
                    let (pa, pb) = (
                        a.intersect_pair(o, d, 0.0, f32::INFINITY, 1e-4).unwrap(),
                        b.intersect_pair(o, d, 0.0, f32::INFINITY, 1e-4).unwrap(),
                    );
                    assert_eq!(pa.0.t, ha.t);
                    assert_eq!(pa.1.map(|e| e.entering), pb.1.map(|e| e.entering));
                    let line = a.line_crossings(o, d, 0.0, f32::INFINITY);
                    let read = line.pair(&a, d, 0.0, 0.0, f32::INFINITY, 1e-4).unwrap();
                    assert_eq!(read.map(|p| p.0.t), Some(ha.t));
                    let p = o + d * (ha.t + 0.01);
                    assert!((a.distance(p, 1.0, 0.0) - b.distance(p, 1.0, 0.0)).abs() < 2e-3);
                }
                let (mut ca, mut cb) = ([(0.0, false); 8], [(0.0, false); 8]);
                let na = a.crossings(o, d, 0.0, f32::INFINITY, &mut ca).unwrap();
                let nb = b.crossings(o, d, 0.0, f32::INFINITY, &mut cb).unwrap();
                // A ray grazing a facet may cross it where the exact wall is missed, and
                // meets the facets of the wall's profile up to a few mm from the wall.
                if na == nb {
                    same_count += 1;
                    for (x, y) in ca[..na].iter().zip(&cb[..nb]) {
                        let off = (x.0 - y.0).abs();
                        assert!(off < 1e-2 && x.1 == y.1, "{shape:?} ray {i}: {ca:?} {cb:?}");
                        far += (off > 3e-3) as usize;
                    }
                }
            }
            assert!(hits > 100, "{shape:?}: {hits} hits");
            assert!(
                grazing <= 4,
                "{shape:?}: {grazing} of 400 rays met one way only"
            );
            assert!(same_count >= 392, "{shape:?}: {same_count} of 400 alike");
            assert!(far <= 8, "{shape:?}: {far} crossings more than 3 mm apart");
            // The mesh moved on without its exact shape: drawn as the mesh it now is.
            let mut moved = exact.clone();
            for p in &mut moved.mesh.to_mut().vertices {
                *p += Vec3::new(0.05, 0.0, 0.0);
            }
            let accel = SolidAccel::new(&[moved]).unwrap();
            assert!(
                accel.walls.is_empty() && !accel.tris.is_empty(),
                "{shape:?}"
            );
        }
    }

    /// Octahedral coordinates give back the unit vector.
    #[test]
    fn octahedral_normals_round_trip() {
        for i in 0..2000 {
            let (a, b) = (i as f32 * 0.61, (i as f32 * 0.013).sin() * 1.6);
            let n = Vec3::new(a.cos() * b.cos(), a.sin() * b.cos(), b.sin()).normalize();
            let (u, v) = octahedral(n);
            assert!((from_octahedral(u, v) - n).length() < 1e-5, "{n}");
        }
        for n in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
            let (u, v) = octahedral(n);
            assert!((from_octahedral(u, v) - n).length() < 1e-6, "{n}");
        }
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
