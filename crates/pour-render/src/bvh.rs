//! A bounding volume hierarchy over boxes (binned surface-area heuristic, Wald 2007),
//! with the triangle mesh and the particle spheres built on it.

use glam::Vec3;
use pour_sph::surface::TriangleMesh;

/// Most primitives in a leaf.
const LEAF_SIZE: usize = 4;
/// Candidate split planes per axis and node.
const BINS: usize = 12;

#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    /// Leaf: first primitive in `order`; interior: index of the left child (the right
    /// child follows it).
    first: u32,
    /// Primitives in a leaf; 0 for an interior node.
    count: u32,
}

/// A BVH over primitives given by their boxes; `order` lists primitives leaf by leaf.
#[derive(Clone, Debug, Default)]
pub(crate) struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

fn area(min: Vec3, max: Vec3) -> f32 {
    let e = (max - min).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl Bvh {
    /// Builds over the boxes `(min, max)`; the caller has dropped non-finite ones.
    pub(crate) fn build(boxes: &[(Vec3, Vec3)]) -> Bvh {
        let mut bvh = Bvh {
            nodes: Vec::with_capacity(2 * boxes.len() / LEAF_SIZE + 1),
            order: (0..boxes.len() as u32).collect(),
        };
        if boxes.is_empty() {
            return bvh;
        }
        let centres: Vec<Vec3> = boxes.iter().map(|(a, b)| 0.5 * (*a + *b)).collect();
        bvh.nodes.push(Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            first: 0,
            count: 0,
        });
        // An explicit stack rather than recursion: degenerate inputs cannot overflow it.
        let mut stack = vec![(0usize, 0usize, boxes.len())];
        while let Some((node, start, end)) = stack.pop() {
            let (mut min, mut max) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            let (mut cmin, mut cmax) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
            for &i in &bvh.order[start..end] {
                let (a, b) = boxes[i as usize];
                min = min.min(a);
                max = max.max(b);
                cmin = cmin.min(centres[i as usize]);
                cmax = cmax.max(centres[i as usize]);
            }
            let n = end - start;
            let leaf = Node {
                min,
                max,
                first: start as u32,
                count: n as u32,
            };
            let split = if n <= LEAF_SIZE {
                None
            } else {
                best_split(&bvh.order[start..end], boxes, &centres, cmin, cmax)
            };
            let Some((axis, plane)) = split else {
                bvh.nodes[node] = leaf;
                continue;
            };
            let slice = &mut bvh.order[start..end];
            let mut mid = 0;
            for j in 0..slice.len() {
                if centres[slice[j] as usize][axis] < plane {
                    slice.swap(j, mid);
                    mid += 1;
                }
            }
            if mid == 0 || mid == n {
                bvh.nodes[node] = leaf;
                continue;
            }
            let left = bvh.nodes.len();
            bvh.nodes.push(leaf);
            bvh.nodes.push(leaf);
            bvh.nodes[node] = Node {
                min,
                max,
                first: left as u32,
                count: 0,
            };
            stack.push((left + 1, start + mid, end));
            stack.push((left, start, start + mid));
        }
        bvh
    }

    /// The nearest primitive hit before `t_max` along `o + t·d`: `hit(primitive,
    /// t_max)` tests one primitive and returns its ray parameter if it is hit nearer
    /// than `t_max`. Returns the primitive and its parameter.
    pub(crate) fn nearest(
        &self,
        o: Vec3,
        d: Vec3,
        mut t_max: f32,
        mut hit: impl FnMut(u32, f32) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        if self.nodes.is_empty() {
            return None;
        }
        let inv = d.recip();
        // Most rays miss the whole mesh: one box test, before the stack is set up.
        slab(&self.nodes[0], o, inv, t_max)?;
        let mut best = None;
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = self.nodes[stack[top] as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for &p in &self.order[first..first + node.count as usize] {
                    if let Some(t) = hit(p, t_max) {
                        t_max = t;
                        best = Some((p, t));
                    }
                }
                continue;
            }
            let (l, r) = (node.first as usize, node.first as usize + 1);
            let tl = slab(&self.nodes[l], o, inv, t_max);
            let tr = slab(&self.nodes[r], o, inv, t_max);
            // Visit the nearer child first so that the farther is usually culled.
            let mut push = |i: usize| {
                if top < stack.len() {
                    stack[top] = i as u32;
                    top += 1;
                }
            };
            match (tl, tr) {
                (Some(a), Some(b)) if a <= b => {
                    push(r);
                    push(l);
                }
                (Some(_), Some(_)) => {
                    push(l);
                    push(r);
                }
                (Some(_), None) => push(l),
                (None, Some(_)) => push(r),
                (None, None) => {}
            }
        }
        best
    }

    /// The box around all primitives (`None` without any).
    pub(crate) fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.nodes.first().map(|n| (n.min, n.max))
    }

    /// Calls `visit(primitive)` for every primitive in a leaf whose box the ray meets
    /// before `t_max`, in no particular order.
    pub(crate) fn each(&self, o: Vec3, d: Vec3, t_max: f32, mut visit: impl FnMut(u32)) {
        if self.nodes.is_empty() {
            return;
        }
        let inv = d.recip();
        if slab(&self.nodes[0], o, inv, t_max).is_none() {
            return;
        }
        let mut stack = [0u32; 64];
        let mut top = 1usize;
        while top > 0 {
            top -= 1;
            let node = self.nodes[stack[top] as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for &p in &self.order[first..first + node.count as usize] {
                    visit(p);
                }
                continue;
            }
            for i in [node.first, node.first + 1] {
                if top < stack.len() && slab(&self.nodes[i as usize], o, inv, t_max).is_some() {
                    stack[top] = i;
                    top += 1;
                }
            }
        }
    }
}

/// Entry parameter of the ray into the node's box, if it meets it before `t_max`.
#[inline]
fn slab(n: &Node, o: Vec3, inv: Vec3, t_max: f32) -> Option<f32> {
    let a = (n.min - o) * inv;
    let b = (n.max - o) * inv;
    let t0 = a.min(b).max_element().max(0.0);
    let t1 = a.max(b).min_element().min(t_max);
    (t0 <= t1).then_some(t0)
}

/// The binned-SAH split `(axis, plane)` of these primitives, if one beats a leaf.
fn best_split(
    prims: &[u32],
    boxes: &[(Vec3, Vec3)],
    centres: &[Vec3],
    cmin: Vec3,
    cmax: Vec3,
) -> Option<(usize, f32)> {
    let mut best: Option<(f32, usize, f32)> = None;
    for axis in 0..3 {
        let (lo, hi) = (cmin[axis], cmax[axis]);
        if (hi - lo).is_nan() || hi - lo <= 1e-9 {
            continue;
        }
        let scale = BINS as f32 / (hi - lo);
        let mut count = [0usize; BINS];
        let mut bmin = [Vec3::INFINITY; BINS];
        let mut bmax = [Vec3::NEG_INFINITY; BINS];
        for &p in prims {
            let b = (((centres[p as usize][axis] - lo) * scale) as usize).min(BINS - 1);
            count[b] += 1;
            bmin[b] = bmin[b].min(boxes[p as usize].0);
            bmax[b] = bmax[b].max(boxes[p as usize].1);
        }
        // Sweep from the right, then from the left, for the cost of each plane.
        let mut right_cost = [0.0f32; BINS];
        let (mut mn, mut mx, mut c) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0usize);
        for b in (1..BINS).rev() {
            mn = mn.min(bmin[b]);
            mx = mx.max(bmax[b]);
            c += count[b];
            right_cost[b] = if c > 0 { area(mn, mx) * c as f32 } else { 0.0 };
        }
        let (mut mn, mut mx, mut c) = (Vec3::INFINITY, Vec3::NEG_INFINITY, 0usize);
        for b in 0..BINS - 1 {
            mn = mn.min(bmin[b]);
            mx = mx.max(bmax[b]);
            c += count[b];
            if c == 0 || c == prims.len() {
                continue;
            }
            let cost = area(mn, mx) * c as f32 + right_cost[b + 1];
            if best.is_none_or(|(bc, _, _)| cost < bc) {
                best = Some((cost, axis, lo + (b + 1) as f32 / scale));
            }
        }
    }
    best.map(|(_, axis, plane)| (axis, plane))
}

/// A triangle in the form Möller & Trumbore (1997) intersect fastest.
#[derive(Clone, Copy, Debug)]
struct Tri {
    v0: Vec3,
    e1: Vec3,
    e2: Vec3,
}

impl Tri {
    /// Möller–Trumbore: the ray parameter and barycentric `(u, v)` of a hit after
    /// `t_min` and before `t_max`.
    #[inline]
    fn hit(&self, o: Vec3, d: Vec3, t_min: f32, t_max: f32) -> Option<(f32, f32, f32)> {
        let pv = d.cross(self.e2);
        let det = self.e1.dot(pv);
        if det.abs() < 1e-14 {
            return None;
        }
        let inv_det = 1.0 / det;
        let tv = o - self.v0;
        let u = tv.dot(pv) * inv_det;
        if !(0.0..=1.0).contains(&u) {
            return None;
        }
        let qv = tv.cross(self.e1);
        let v = d.dot(qv) * inv_det;
        if v < 0.0 || u + v > 1.0 {
            return None;
        }
        let t = self.e2.dot(qv) * inv_det;
        (t > t_min && t < t_max).then_some((t, u, v))
    }
}

/// A hit on the liquid mesh.
#[derive(Clone, Copy, Debug)]
pub(crate) struct MeshHit {
    /// Ray parameter (m).
    pub t: f32,
    /// Smooth (interpolated) unit normal, pointing out of the liquid.
    pub normal: Vec3,
    /// Whether the ray enters the liquid here (it meets the triangle's front side).
    pub entering: bool,
}

/// The liquid surface prepared for ray queries.
pub(crate) struct MeshAccel<'a> {
    mesh: &'a TriangleMesh,
    bvh: Bvh,
    tris: Vec<Tri>,
    /// Original triangle index of each entry of `tris`.
    ids: Vec<u32>,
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
        let bvh = Bvh::build(&boxes);
        let tris_in_order = bvh.order.iter().map(|&k| tris[k as usize]).collect();
        let ids_in_order = bvh.order.iter().map(|&k| ids[k as usize]).collect();
        let mut bvh = bvh;
        // Leaves now index the reordered arrays directly.
        for (k, o) in bvh.order.iter_mut().enumerate() {
            *o = k as u32;
        }
        MeshAccel {
            mesh,
            bvh,
            tris: tris_in_order,
            ids: ids_in_order,
        }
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
        })
    }

    /// The box around the surface (`None` if it has no triangles).
    pub(crate) fn bounds(&self) -> Option<(Vec3, Vec3)> {
        self.bvh.bounds()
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
                return;
            };
            if n == out.len() && t >= out[n - 1].0 {
                return;
            }
            let entering = tri.e1.cross(tri.e2).normalize_or_zero().dot(d) < 0.0;
            let mut i = n.min(out.len() - 1);
            while i > 0 && out[i - 1].0 > t {
                if i < out.len() {
                    out[i] = out[i - 1];
                }
                i -= 1;
            }
            out[i] = (t, entering);
            n = (n + 1).min(out.len());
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
        let c = bvh
            .order
            .iter()
            .map(|&k| centres[keep[k as usize]])
            .collect();
        let col = bvh
            .order
            .iter()
            .map(|&k| colours[keep[k as usize]])
            .collect();
        for (k, o) in bvh.order.iter_mut().enumerate() {
            *o = k as u32;
        }
        SphereAccel {
            bvh,
            centres: c,
            colours: col,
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

#[cfg(test)]
mod tests {
    use super::*;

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
        for _ in 0..500 {
            let o = Vec3::new(rnd(), rnd(), -1.0);
            let d = (Vec3::new(rnd(), rnd(), rnd()) - o).normalize();
            let fast = accel.intersect(o, d, 0.0, f32::INFINITY).map(|h| h.t);
            let slow = (0..accel.tris.len())
                .filter_map(|k| {
                    let single = Bvh {
                        nodes: vec![Node {
                            min: Vec3::splat(-9.0),
                            max: Vec3::splat(9.0),
                            first: 0,
                            count: 1,
                        }],
                        order: vec![k as u32],
                    };
                    let a = MeshAccel {
                        mesh: &mesh,
                        bvh: single,
                        tris: accel.tris.clone(),
                        ids: accel.ids.clone(),
                    };
                    a.intersect(o, d, 0.0, f32::INFINITY).map(|h| h.t)
                })
                .fold(None, |m: Option<f32>, t| Some(m.map_or(t, |m| m.min(t))));
            assert_eq!(fast, slow);
        }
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
