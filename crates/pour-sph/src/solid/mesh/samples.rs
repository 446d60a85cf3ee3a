//! Points on the surface about a given spacing apart, for boundary particles.

use super::SolidMesh;
use crate::math::{Real, Vec3};
use glam::IVec3;
use std::collections::HashMap;

/// Candidates closer than this fraction of the spacing to a point already kept are
/// dropped: the regular rows and edge points are at least about 0.75 apart, while mesh
/// vertices may be much closer (fine rings at a lip or a fillet).
const THIN: Real = 0.7;

/// Each vertex once, each edge's inner points once (from the triangle that runs it
/// from the lower to the higher index, which is exactly one of its two), and each
/// triangle's inner points on rows parallel to its longest edge, about `spacing` apart
/// across and along the rows, so that slender triangles are not oversampled.
///
/// Normals: vertices and edges take their normalised pseudo-normals, inner points
/// the face normal. Then, in that order (so corners and creases are kept first), a
/// candidate within 0.7 spacing of a kept point is dropped, so that a mesh finer than
/// the spacing is not oversampled.
pub(super) fn surface_samples(mesh: &SolidMesh, spacing: Real) -> Vec<(Vec3, Vec3)> {
    if !(spacing.is_finite() && spacing > 0.0) {
        return Vec::new();
    }
    let v = &mesh.vertices;
    let normals = &mesh.distance.normals;
    let steps = |length: Real| ((length / spacing).round() as usize).max(1);
    let mut out: Vec<(Vec3, Vec3)> = v
        .iter()
        .zip(&normals.vertex)
        .map(|(&p, n)| (p, n.normalize_or_zero()))
        .collect();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            if a < b {
                let (pa, pb) = (v[a as usize], v[b as usize]);
                let n = normals.edge[t][k].normalize_or_zero();
                let s = steps(pa.distance(pb));
                out.extend((1..s).map(|i| (pa.lerp(pb, i as Real / s as Real), n)));
            }
        }
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let c = tri.map(|i| v[i as usize]);
        let k = (0..3)
            .max_by(|&i, &j| {
                let li = c[i].distance_squared(c[(i + 1) % 3]);
                let lj = c[j].distance_squared(c[(j + 1) % 3]);
                li.total_cmp(&lj)
            })
            .unwrap_or(0);
        // P–Q the longest edge, R the opposite corner, h the height over P–Q.
        let (p, q, r) = (c[k], c[(k + 1) % 3], c[(k + 2) % 3]);
        let length = p.distance(q);
        let height = (q - p).cross(r - p).length() / length.max(Real::MIN_POSITIVE);
        let rows = steps(height);
        let n = normals.face[t];
        for j in 1..rows {
            let f = j as Real / rows as Real;
            let (start, end) = (p.lerp(r, f), q.lerp(r, f));
            let s = steps((1.0 - f) * length);
            out.extend((1..s).map(|i| (start.lerp(end, i as Real / s as Real), n)));
        }
    }
    thin(out, THIN * spacing)
}

/// The points of `candidates`, in order, that are at least `radius` from every point
/// kept before them (a hash grid of cells `radius` wide finds the neighbours).
fn thin(candidates: Vec<(Vec3, Vec3)>, radius: Real) -> Vec<(Vec3, Vec3)> {
    let cell = |p: Vec3| (p / radius).floor().as_ivec3();
    let mut grid: HashMap<IVec3, Vec<u32>> = HashMap::new();
    let mut kept: Vec<(Vec3, Vec3)> = Vec::with_capacity(candidates.len());
    let r2 = radius * radius;
    for (p, n) in candidates {
        let c = cell(p);
        let crowded = (-1..=1).any(|x| {
            (-1..=1).any(|y| {
                (-1..=1).any(|z| {
                    grid.get(&(c + IVec3::new(x, y, z))).is_some_and(|list| {
                        list.iter()
                            .any(|&i| kept[i as usize].0.distance_squared(p) < r2)
                    })
                })
            })
        });
        if !crowded {
            grid.entry(c).or_default().push(kept.len() as u32);
            kept.push((p, n));
        }
    }
    kept
}
