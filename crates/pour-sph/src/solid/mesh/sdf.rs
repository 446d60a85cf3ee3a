//! Exact signed distance to a closed triangle mesh.
//!
//! The closest triangle is found in a binary bounding volume hierarchy over the triangle
//! boxes (split by the surface area heuristic, flattened into an array), visiting the nearer child first and skipping boxes farther than the best distance so
//! far. The closest point on a triangle is Ericson's (*Real-Time Collision Detection*,
//! 2005, §5.1.5), which also says whether it lies inside the face, on an edge or at a
//! vertex. The sign is that of `(p − q)·n` with `n` the angle-weighted pseudo-normal of
//! that feature (Bærentzen & Aanæs 2005, "Signed distance computation using the angle
//! weighted pseudonormal"): the face normal for a face, `n₁ + n₂` of the two faces at an
//! edge, and `Σ αᵢ nᵢ` over the faces at a vertex with `αᵢ` their angles there.

use crate::math::{Aabb, Real, Vec3};

/// Triangles per leaf at most.
const LEAF: usize = 4;

/// The part of a triangle its closest point lies on: the face, edge `k` (from corner
/// `k` to corner `k + 1`), or corner `k`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Feature {
    /// Inside the face.
    Face,
    /// On edge `k`, from corner `k` to corner `(k + 1) % 3`.
    Edge(u8),
    /// At corner `k`.
    Vertex(u8),
}

/// Per-feature pseudo-normals, indexed by the mesh's triangles and vertices.
#[derive(Clone, Debug)]
pub(super) struct PseudoNormals {
    /// Unit face normals.
    pub face: Vec<Vec3>,
    /// `n₁ + n₂` of the two faces at edge `k` of each triangle (not normalised).
    pub edge: Vec<[Vec3; 3]>,
    /// `Σ αᵢ nᵢ` at each vertex (not normalised).
    pub vertex: Vec<Vec3>,
}

impl PseudoNormals {
    /// For a closed, consistently oriented mesh (every directed edge has its reverse).
    pub fn new(vertices: &[Vec3], triangles: &[[u32; 3]]) -> PseudoNormals {
        let face: Vec<Vec3> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| vertices[i as usize].as_dvec3());
                (b - a).cross(c - a).normalize_or_zero().as_vec3()
            })
            .collect();
        let mut vertex = vec![glam::DVec3::ZERO; vertices.len()];
        for (t, n) in triangles.iter().zip(&face) {
            let p = t.map(|i| vertices[i as usize].as_dvec3());
            for k in 0..3 {
                let u = (p[(k + 1) % 3] - p[k]).normalize_or_zero();
                let v = (p[(k + 2) % 3] - p[k]).normalize_or_zero();
                let angle = u.dot(v).clamp(-1.0, 1.0).acos();
                vertex[t[k] as usize] += angle * n.as_dvec3();
            }
        }
        // Pair each directed edge with its reverse by sorting on the undirected key.
        let mut keys: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * triangles.len());
        for (i, t) in triangles.iter().enumerate() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                keys.push((a.min(b), a.max(b), (3 * i + k) as u32));
            }
        }
        keys.sort_unstable();
        let mut edge = vec![[Vec3::ZERO; 3]; triangles.len()];
        for pair in keys.chunks(2) {
            let sum: Vec3 = pair.iter().map(|e| face[e.2 as usize / 3]).sum();
            for e in pair {
                edge[e.2 as usize / 3][e.2 as usize % 3] = sum;
            }
        }
        PseudoNormals {
            face,
            edge,
            vertex: vertex.into_iter().map(|v| v.as_vec3()).collect(),
        }
    }
}

/// A node of the flattened hierarchy: a leaf holds `count > 0` triangles from `first`;
/// an inner node (`count == 0`) has its children at `first` and `first + 1`.
#[derive(Clone, Copy, Debug)]
struct Node {
    min: Vec3,
    max: Vec3,
    first: u32,
    count: u32,
}

impl Node {
    /// Squared distance from `p` to the box (0 inside).
    #[inline]
    fn distance2(&self, p: Vec3) -> Real {
        let d = (self.min - p).max(p - self.max).max(Vec3::ZERO);
        d.length_squared()
    }
}

/// The closest point of the surface to a query point.
#[derive(Clone, Copy, Debug)]
pub(super) struct Nearest {
    /// The closest point.
    pub point: Vec3,
    /// Squared distance to it.
    pub distance2: Real,
    /// Index of its triangle in the mesh.
    pub triangle: u32,
    /// The part of the triangle it lies on.
    pub feature: Feature,
}

/// The hierarchy and the normals that give the sign.
#[derive(Clone, Debug)]
pub(super) struct Distance {
    nodes: Vec<Node>,
    /// Corners of each triangle, in hierarchy order.
    corners: Vec<[Vec3; 3]>,
    /// Mesh triangle of each entry of `corners`.
    order: Vec<u32>,
    /// Vertex indices of the mesh's triangles.
    triangles: Vec<[u32; 3]>,
    /// The pseudo-normals, by mesh triangle and vertex.
    pub normals: PseudoNormals,
}

impl Distance {
    /// Builds the hierarchy over a closed, consistently oriented mesh.
    pub fn new(vertices: &[Vec3], triangles: &[[u32; 3]]) -> Distance {
        let n = triangles.len();
        let boxes: Vec<Aabb> = triangles
            .iter()
            .map(|t| Aabb::from_points(&t.map(|i| vertices[i as usize])))
            .collect();
        let centroids: Vec<Vec3> = boxes.iter().map(Aabb::center).collect();
        let mut order: Vec<u32> = (0..n as u32).collect();
        let mut nodes = vec![Node {
            min: Vec3::ZERO,
            max: Vec3::ZERO,
            first: 0,
            count: 0,
        }];
        // (node, start, end) still to fill.
        let mut todo = vec![(0usize, 0usize, n)];
        while let Some((node, start, end)) = todo.pop() {
            let span = &mut order[start..end];
            let bounds = span
                .iter()
                .fold(Aabb::EMPTY, |b, &t| b.union(boxes[t as usize]));
            nodes[node].min = bounds.min;
            nodes[node].max = bounds.max;
            if end - start <= LEAF {
                nodes[node].first = start as u32;
                nodes[node].count = (end - start) as u32;
                continue;
            }
            let mid = sah_split(span, &boxes, &centroids);
            let left = nodes.len();
            nodes.push(nodes[node]);
            nodes.push(nodes[node]);
            nodes[node].first = left as u32;
            nodes[node].count = 0;
            todo.push((left, start, start + mid));
            todo.push((left + 1, start + mid, end));
        }
        let corners = order
            .iter()
            .map(|&t| triangles[t as usize].map(|i| vertices[i as usize]))
            .collect();
        Distance {
            nodes,
            corners,
            order,
            triangles: triangles.to_vec(),
            normals: PseudoNormals::new(vertices, triangles),
        }
    }

    /// The closest surface point to `p`; `None` for a non-finite `p`.
    pub fn nearest(&self, p: Vec3) -> Option<Nearest> {
        if !p.is_finite() {
            return None;
        }
        let mut best: Option<Nearest> = None;
        let mut best_d2 = Real::INFINITY;
        // Depth ≤ log₄⸝₃(n) < 80 for any u32 count (see `sah_split`).
        let mut stack = [(0u32, 0.0 as Real); 128];
        stack[0] = (0, self.nodes[0].distance2(p));
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let (index, d2) = stack[top];
            if d2 >= best_d2 {
                continue;
            }
            let node = &self.nodes[index as usize];
            if node.count > 0 {
                let first = node.first as usize;
                for i in first..first + node.count as usize {
                    let [a, b, c] = self.corners[i];
                    let (q, feature) = closest_on_triangle(p, a, b, c);
                    let dq = (p - q).length_squared();
                    if dq < best_d2 {
                        best_d2 = dq;
                        best = Some(Nearest {
                            point: q,
                            distance2: dq,
                            triangle: self.order[i],
                            feature,
                        });
                    }
                }
            } else {
                let (l, r) = (node.first, node.first + 1);
                let dl = self.nodes[l as usize].distance2(p);
                let dr = self.nodes[r as usize].distance2(p);
                // Nearer child on top, so it is searched first.
                let (near, far) = if dl <= dr {
                    ((l, dl), (r, dr))
                } else {
                    ((r, dr), (l, dl))
                };
                for (child, d) in [far, near] {
                    if d < best_d2 {
                        stack[top] = (child, d);
                        top += 1;
                    }
                }
            }
        }
        best
    }

    /// The (not normalised) pseudo-normal of the feature `hit` lies on.
    pub fn pseudo_normal(&self, hit: &Nearest) -> Vec3 {
        let t = hit.triangle as usize;
        match hit.feature {
            Feature::Face => self.normals.face[t],
            Feature::Edge(k) => self.normals.edge[t][k as usize],
            Feature::Vertex(k) => self.normals.vertex[self.triangles[t][k as usize] as usize],
        }
    }

    /// Signed distance, negative inside; NaN for a non-finite `p`.
    pub fn signed_distance(&self, p: Vec3) -> Real {
        match self.nearest(p) {
            Some(hit) => {
                let d = hit.distance2.sqrt();
                if (p - hit.point).dot(self.pseudo_normal(&hit)) < 0.0 {
                    -d
                } else {
                    d
                }
            }
            None => Real::NAN,
        }
    }
}

/// The point of triangle `abc` closest to `p`, and the feature it lies on (Ericson 2005,
/// *Real-Time Collision Detection* §5.1.5): the Voronoi regions of the corners, then of
/// the edges, are tested with the dot products `d₁…d₆` of `p` against the edge vectors;
/// otherwise the point is inside the face, at barycentric `(va, vb, vc)/(va + vb + vc)`.
pub(super) fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> (Vec3, Feature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), Feature::Edge(1));
    }
    let sum = va + vb + vc;
    if sum > 0.0 {
        let v = vb / sum;
        let w = vc / sum;
        (a + ab * v + ac * w, Feature::Face)
    } else {
        // A sliver whose area rounds to nothing in f32: its nearest edge.
        nearest_edge(p, [a, b, c])
    }
}

/// The closest point of the three edges of a (degenerate) triangle.
fn nearest_edge(p: Vec3, corners: [Vec3; 3]) -> (Vec3, Feature) {
    let mut best = (corners[0], Feature::Vertex(0));
    let mut best_d2 = Real::INFINITY;
    for k in 0..3 {
        let (a, b) = (corners[k], corners[(k + 1) % 3]);
        let ab = b - a;
        let len2 = ab.length_squared();
        let t = if len2 > 0.0 {
            ((p - a).dot(ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let q = a + t * ab;
        let d2 = (p - q).length_squared();
        if d2 < best_d2 {
            best_d2 = d2;
            best = (q, Feature::Edge(k as u8));
        }
    }
    best
}

/// Bins per axis of the split search.
const BINS: usize = 16;

/// Reorders `span` into two parts by the centroids and returns the size of the first:
/// the binned surface area heuristic (Wald 2007, "On fast construction of SAH-based
/// bounding volume hierarchies"), least `A_left·n_left + A_right·n_right` over 16 bins
/// per axis, among the splits that leave each side at least a quarter (so the depth
/// stays below log₄⸝₃ n); the median of the longest axis if none does.
fn sah_split(span: &mut [u32], boxes: &[Aabb], centroids: &[Vec3]) -> usize {
    let n = span.len();
    let area = |b: Aabb| {
        let s = b.size();
        s.x * s.y + s.y * s.z + s.z * s.x
    };
    let spread = Aabb::from_points(
        &span
            .iter()
            .map(|&t| centroids[t as usize])
            .collect::<Vec<_>>(),
    );
    let extent = spread.size();
    let bin_of = |axis: usize, t: u32| {
        let f = (centroids[t as usize][axis] - spread.min[axis]) / extent[axis];
        ((f * BINS as Real) as usize).min(BINS - 1)
    };
    let (lo, hi) = (n.div_ceil(4), 3 * n / 4);
    // (cost, axis, first-part size)
    let mut best: Option<(Real, usize, usize)> = None;
    for axis in 0..3 {
        if extent[axis] <= 0.0 {
            continue;
        }
        let mut count = [0usize; BINS];
        let mut bounds = [Aabb::EMPTY; BINS];
        for &t in span.iter() {
            let b = bin_of(axis, t);
            count[b] += 1;
            bounds[b] = bounds[b].union(boxes[t as usize]);
        }
        let mut right = [0.0 as Real; BINS];
        let mut acc = Aabb::EMPTY;
        for k in (1..BINS).rev() {
            acc = acc.union(bounds[k]);
            right[k] = area(acc);
        }
        let (mut acc, mut left_n) = (Aabb::EMPTY, 0);
        for k in 1..BINS {
            acc = acc.union(bounds[k - 1]);
            left_n += count[k - 1];
            if (lo..=hi).contains(&left_n) {
                let cost = area(acc) * left_n as Real + right[k] * (n - left_n) as Real;
                if best.is_none_or(|b| cost < b.0) {
                    best = Some((cost, axis, left_n));
                }
            }
        }
    }
    let (axis, mid) = match best {
        Some((_, axis, mid)) => (axis, mid),
        None => (extent.max_position(), n / 2),
    };
    // The `mid` smallest centroids along `axis` are exactly the chosen bins' (binning
    // is monotone in the centroid).
    span.select_nth_unstable_by(mid, |&a, &b| {
        centroids[a as usize][axis].total_cmp(&centroids[b as usize][axis])
    });
    mid
}
