//! The convex hull of the mesh's vertices by 3D quickhull (Barber, Dobkin & Huhdanpaa
//! 1996, "The quickhull algorithm for convex hulls"), kept as outward planes `n·x = d`.
//!
//! Each face keeps the points outside it (`n·p − d > ε`); the farthest of them is added
//! by removing every face it sees (found by walking from that face across edges) and
//! joining it to the horizon, the edges between seen and unseen faces. In `f64` with
//! `ε` = 10⁻¹⁰ of the size, faces need no merging: only the planes are kept.

use crate::math::{Aabb, Vec3};
use glam::DVec3;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Multiply–rotate hashing of edge keys (the Fx hash of rustc): the default SipHash is
/// most of the build time on large hulls, and the keys are not adversarial.
#[derive(Default)]
struct EdgeHasher(u64);

impl Hasher for EdgeHasher {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u64(b as u64);
        }
    }

    fn write_u32(&mut self, x: u32) {
        self.write_u64(x as u64);
    }

    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95);
    }
}

/// Face of each directed edge.
type EdgeMap = HashMap<(u32, u32), usize, BuildHasherDefault<EdgeHasher>>;

/// A convex polyhedron as the intersection of half-spaces `n·x ≤ d`.
#[derive(Clone, Debug)]
pub(super) struct Hull {
    /// Unit outward normals and offsets.
    pub planes: Vec<(DVec3, f64)>,
    /// How far outside a plane a point may be and still count as inside (m).
    tolerance: f64,
    /// Centre and squared radius of a ball inside the hull.
    centre: DVec3,
    ball2: f64,
}

impl Hull {
    /// The hull of `points`; a flat or degenerate set gets its bounding box instead
    /// (a superset, so that `contains` errs on the side of inside).
    pub fn new(points: &[Vec3]) -> Hull {
        let bounds = Aabb::from_points(points);
        let size = if bounds.is_empty() {
            0.0
        } else {
            bounds.size().as_dvec3().length()
        };
        let pts: Vec<DVec3> = points.iter().map(|p| p.as_dvec3()).collect();
        let planes = quickhull(&pts, 1e-10 * size).unwrap_or_else(|| box_planes(bounds));
        // The largest ball about the box centre inside every plane: points in it need
        // no plane test.
        let centre = if bounds.is_empty() {
            DVec3::ZERO
        } else {
            bounds.center().as_dvec3()
        };
        let ball = planes
            .iter()
            .map(|&(n, d)| d - n.dot(centre))
            .fold(f64::INFINITY, f64::min)
            .max(0.0);
        Hull {
            planes,
            tolerance: 1e-6 * size,
            centre,
            ball2: ball * ball,
        }
    }

    /// Where the vertical line through (`x`, `y`) meets the hull, for z within
    /// `z_range`: each plane n·p ≤ d + tolerance bounds z from one side, except a plane
    /// so nearly vertical that it changes by less than `band` over the range, which
    /// either holds along the whole line, holds nowhere, or leaves the line
    /// [`Column::Unsure`]. `band` (m) is the rounding margin the answer keeps.
    pub fn column(&self, x: f64, y: f64, z_range: (f64, f64), band: f64) -> Column {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let (z_mid, z_half) = (0.5 * (z_range.0 + z_range.1), 0.5 * (z_range.1 - z_range.0));
        for &(n, d) in &self.planes {
            let slack = d + self.tolerance - n.x * x - n.y * y;
            if n.z.abs() * z_half <= band {
                // Nearly vertical: n.z z − slack over the range lies within band of its
                // middle value.
                let c = n.z * z_mid - slack;
                if c < -2.0 * band {
                    continue;
                }
                if c > 2.0 * band {
                    return Column::Outside;
                }
                return Column::Unsure;
            }
            let bound = slack / n.z;
            if n.z > 0.0 {
                hi = hi.min(bound);
            } else {
                lo = lo.max(bound);
            }
        }
        if lo > hi + band {
            Column::Outside
        } else {
            Column::Between { lo, hi }
        }
    }

    /// Whether `p` is inside or on the hull (within 10⁻⁶ of the size).
    pub fn contains(&self, p: Vec3) -> bool {
        let p = p.as_dvec3();
        p.distance_squared(self.centre) <= self.ball2
            || self
                .planes
                .iter()
                .all(|&(n, d)| n.dot(p) - d <= self.tolerance)
    }
}

/// Where a vertical line meets a hull, as [`Hull::column`] finds it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Column {
    /// No point of the line is in the hull.
    Outside,
    /// The points with `lo < z < hi` are in it and those outside `[lo, hi]` are not,
    /// as [`Hull::contains`] answers; at `lo` and `hi` themselves (within rounding)
    /// ask it.
    Between { lo: f64, hi: f64 },
    /// A plane runs along the line (within rounding): ask [`Hull::contains`] point
    /// by point.
    Unsure,
}

/// The six planes of a box.
fn box_planes(b: Aabb) -> Vec<(DVec3, f64)> {
    if b.is_empty() {
        return Vec::new();
    }
    let (lo, hi) = (b.min.as_dvec3(), b.max.as_dvec3());
    vec![
        (DVec3::X, hi.x),
        (DVec3::Y, hi.y),
        (DVec3::Z, hi.z),
        (-DVec3::X, -lo.x),
        (-DVec3::Y, -lo.y),
        (-DVec3::Z, -lo.z),
    ]
}

struct Face {
    v: [u32; 3],
    n: DVec3,
    d: f64,
    outside: Vec<u32>,
    alive: bool,
}

impl Face {
    fn new(pts: &[DVec3], v: [u32; 3]) -> Face {
        let [a, b, c] = v.map(|i| pts[i as usize]);
        let n = (b - a).cross(c - a).normalize_or_zero();
        Face {
            v,
            n,
            d: n.dot(a),
            outside: Vec::new(),
            alive: true,
        }
    }

    fn height(&self, p: DVec3) -> f64 {
        self.n.dot(p) - self.d
    }
}

/// The faces' planes, or `None` when the points span no volume or the topology broke
/// (the caller then falls back to the bounding box).
fn quickhull(pts: &[DVec3], eps: f64) -> Option<Vec<(DVec3, f64)>> {
    let simplex = initial_simplex(pts, eps)?;
    let mut faces: Vec<Face> = Vec::new();
    let mut edges = EdgeMap::default();
    let centre = simplex.iter().map(|&i| pts[i as usize]).sum::<DVec3>() / 4.0;
    for skip in 0..4 {
        let mut v = [0u32; 3];
        let mut k = 0;
        for (j, &i) in simplex.iter().enumerate() {
            if j != skip {
                v[k] = i;
                k += 1;
            }
        }
        if Face::new(pts, v).height(centre) > 0.0 {
            v.swap(1, 2);
        }
        add_face(&mut faces, &mut edges, Face::new(pts, v))?;
    }
    for i in 0..pts.len() as u32 {
        if !simplex.contains(&i) {
            assign(&mut faces, 0..4, pts, i, eps);
        }
    }
    let mut work: Vec<usize> = (0..4).collect();
    // Visit stamps per face: 2·round + 1 seen, 2·round + 2 not seen.
    let mut mark: Vec<u64> = vec![0; 4];
    let mut round: u64 = 0;
    while let Some(f) = work.pop() {
        if !faces[f].alive || faces[f].outside.is_empty() {
            continue;
        }
        round += 1;
        let (seen, unseen) = (2 * round + 1, 2 * round + 2);
        let face = &faces[f];
        let eye = *face.outside.iter().max_by(|&&a, &&b| {
            face.height(pts[a as usize])
                .total_cmp(&face.height(pts[b as usize]))
        })?;
        let p = pts[eye as usize];
        let mut visible = vec![f];
        mark[f] = seen;
        let mut horizon = Vec::new();
        let mut k = 0;
        while k < visible.len() {
            let g = visible[k];
            k += 1;
            let v = faces[g].v;
            for e in 0..3 {
                let (a, b) = (v[e], v[(e + 1) % 3]);
                let h = *edges.get(&(b, a))?;
                if mark[h] == seen {
                    continue;
                }
                if mark[h] != unseen && faces[h].height(p) > eps {
                    mark[h] = seen;
                    visible.push(h);
                } else {
                    mark[h] = unseen;
                    horizon.push((a, b));
                }
            }
        }
        let mut orphans = Vec::new();
        for &g in &visible {
            faces[g].alive = false;
            orphans.append(&mut faces[g].outside);
            let v = faces[g].v;
            for e in 0..3 {
                edges.remove(&(v[e], v[(e + 1) % 3]));
            }
        }
        let first_new = faces.len();
        for (a, b) in horizon {
            add_face(&mut faces, &mut edges, Face::new(pts, [a, b, eye]))?;
        }
        mark.resize(faces.len(), 0);
        let end = faces.len();
        for q in orphans {
            if q != eye {
                assign(&mut faces, first_new..end, pts, q, eps);
            }
        }
        work.extend((first_new..faces.len()).filter(|&g| !faces[g].outside.is_empty()));
    }
    Some(
        faces
            .iter()
            .filter(|f| f.alive && f.n != DVec3::ZERO)
            .map(|f| (f.n, f.d))
            .collect(),
    )
}

/// Adds `face` and its directed edges; `None` if an edge is already taken (broken
/// topology from rounding).
fn add_face(faces: &mut Vec<Face>, edges: &mut EdgeMap, face: Face) -> Option<()> {
    let index = faces.len();
    for e in 0..3 {
        if edges
            .insert((face.v[e], face.v[(e + 1) % 3]), index)
            .is_some()
        {
            return None;
        }
    }
    faces.push(face);
    Some(())
}

/// Gives point `i` to the first face of `range` it lies outside of (dropped if none:
/// it is inside the hull).
fn assign(faces: &mut [Face], range: std::ops::Range<usize>, pts: &[DVec3], i: u32, eps: f64) {
    let p = pts[i as usize];
    if let Some(f) = faces[range].iter_mut().find(|f| f.height(p) > eps) {
        f.outside.push(i);
    }
}

/// Four points spanning a tetrahedron of more than `eps` in every direction: the
/// farthest pair of the six axis extremes, the point farthest from their line, and the
/// point farthest from the plane of those three.
fn initial_simplex(pts: &[DVec3], eps: f64) -> Option<[u32; 4]> {
    if pts.len() < 4 {
        return None;
    }
    let mut extremes = [0usize; 6];
    for (i, p) in pts.iter().enumerate() {
        for axis in 0..3 {
            if p[axis] < pts[extremes[2 * axis]][axis] {
                extremes[2 * axis] = i;
            }
            if p[axis] > pts[extremes[2 * axis + 1]][axis] {
                extremes[2 * axis + 1] = i;
            }
        }
    }
    let mut pair = (0, 0, -1.0);
    for &i in &extremes {
        for &j in &extremes {
            let d = pts[i].distance_squared(pts[j]);
            if d > pair.2 {
                pair = (i, j, d);
            }
        }
    }
    let (i0, i1) = (pair.0, pair.1);
    if pair.2.sqrt() <= eps {
        return None;
    }
    let dir = (pts[i1] - pts[i0]).normalize();
    let farthest = |f: &dyn Fn(DVec3) -> f64| {
        (0..pts.len())
            .map(|i| (i, f(pts[i])))
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let (i2, d2) = farthest(&|p| (p - pts[i0]).cross(dir).length())?;
    if d2 <= eps {
        return None;
    }
    let n = (pts[i1] - pts[i0])
        .cross(pts[i2] - pts[i0])
        .normalize_or_zero();
    let (i3, d3) = farthest(&|p| n.dot(p - pts[i0]).abs())?;
    if d3 <= eps {
        return None;
    }
    Some([i0, i1, i2, i3].map(|i| i as u32))
}
