//! Triangle meshes: the output of surface reconstruction and the input of the renderer.

use crate::math::{Aabb, Vec3};

/// An indexed triangle mesh with per-vertex normals.
///
/// Triangles are wound counter-clockwise seen from outside (their right-hand normal
/// points out of the liquid).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleMesh {
    /// Vertex positions (m).
    pub vertices: Vec<Vec3>,
    /// Unit vertex normals, pointing out of the liquid; same length as `vertices`.
    pub normals: Vec<Vec3>,
    /// Vertex indices of each triangle.
    pub triangles: Vec<[u32; 3]>,
}

impl TriangleMesh {
    /// Whether the mesh has no triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// The box holding every vertex.
    pub fn bounds(&self) -> Aabb {
        Aabb::from_points(&self.vertices)
    }
}

impl TriangleMesh {
    /// Recomputes `normals` as the normalised sum of the areas-weighted normals of the
    /// triangles around each vertex (summed in triangle order, so deterministic).
    pub fn compute_normals(&mut self) {
        let mut sums = vec![Vec3::ZERO; self.vertices.len()];
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            let n = (b - a).cross(c - a);
            for &i in t {
                sums[i as usize] += n;
            }
        }
        self.normals = sums.into_iter().map(|n| n.normalize_or(Vec3::Z)).collect();
    }

    /// Enclosed volume (m³) by the divergence theorem, in `f64`; positive when the
    /// triangles face outwards.
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    /// Total triangle area (m²), in `f64`.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize].as_dvec3());
                0.5 * (b - a).cross(c - a).length()
            })
            .sum()
    }

    /// Counts of undirected edges used by one triangle (boundary), by more than two
    /// (non-manifold), and of directed edges used twice in the same direction (a sign
    /// of inconsistent orientation).
    pub fn edge_defects(&self) -> EdgeDefects {
        let mut directed: Vec<(u32, u32)> = self
            .triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .collect();
        directed.sort_unstable();
        let same_direction = directed.windows(2).filter(|w| w[0] == w[1]).count();
        let mut undirected: Vec<(u32, u32)> = directed
            .iter()
            .map(|&(a, b)| (a.min(b), a.max(b)))
            .collect();
        undirected.sort_unstable();
        let mut defects = EdgeDefects {
            same_direction,
            ..EdgeDefects::default()
        };
        let mut i = 0;
        while i < undirected.len() {
            let mut j = i + 1;
            while j < undirected.len() && undirected[j] == undirected[i] {
                j += 1;
            }
            match j - i {
                1 => defects.boundary += 1,
                2 => {}
                _ => defects.non_manifold += 1,
            }
            i = j;
        }
        defects
    }

    /// Whether every edge is shared by exactly two triangles, in opposite directions.
    pub fn is_closed_manifold(&self) -> bool {
        self.edge_defects() == EdgeDefects::default()
    }

    /// Number of connected components (triangles joined by shared vertices).
    pub fn connected_components(&self) -> usize {
        let mut parent: Vec<u32> = (0..self.vertices.len() as u32).collect();
        fn find(parent: &mut [u32], mut x: u32) -> u32 {
            while parent[x as usize] != x {
                parent[x as usize] = parent[parent[x as usize] as usize];
                x = parent[x as usize];
            }
            x
        }
        for t in &self.triangles {
            let a = find(&mut parent, t[0]);
            for &v in &t[1..] {
                let b = find(&mut parent, v);
                if a != b {
                    parent[b as usize] = a;
                }
            }
        }
        let mut used = vec![false; self.vertices.len()];
        for t in &self.triangles {
            for &v in t {
                used[v as usize] = true;
            }
        }
        (0..self.vertices.len() as u32)
            .filter(|&v| used[v as usize] && find(&mut parent, v) == v)
            .count()
    }
}

/// Edge counts that a closed, consistently oriented 2-manifold has none of.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EdgeDefects {
    /// Edges used by one triangle only (holes, cracks).
    pub boundary: usize,
    /// Edges used by more than two triangles.
    pub non_manifold: usize,
    /// Directed edges used twice in the same direction (flipped neighbours).
    pub same_direction: usize,
}
