//! The 256-case marching-cubes table (Lorensen & Cline 1987, "Marching cubes: a high
//! resolution 3D surface construction algorithm", SIGGRAPH '87), in the corner and edge
//! numbering of the widely used table of P. Bourke (1994).
//!
//! The table is not typed in but derived from one rule, so that it is consistent by
//! construction: on a face whose four corners alternate inside/outside (the ambiguous
//! face of Dürst 1988), the inside corners are always kept *separate*. Because the choice
//! depends only on the face's own four corners, the two cubes sharing a face always cut
//! it the same way, and the surface has no cracks (the "modified look-up table" of
//! Montani, Scateni & Scopigno 1994, "A modified look-up table for implicit
//! disambiguation of marching cubes"). Each case's surface is a set of closed loops of
//! edge crossings on the cube's faces, each loop triangulated as a fan.
//!
//! Corners: 0 (0,0,0), 1 (1,0,0), 2 (1,1,0), 3 (0,1,0), 4 (0,0,1), 5 (1,0,1), 6 (1,1,1),
//! 7 (0,1,1).
//! A case index has bit `n` set when corner `n` is inside the liquid.

use std::sync::LazyLock;

/// Corner offsets `(x, y, z)` within a cube, in Bourke's numbering.
pub const CORNERS: [[u8; 3]; 8] = [
    [0, 0, 0],
    [1, 0, 0],
    [1, 1, 0],
    [0, 1, 0],
    [0, 0, 1],
    [1, 0, 1],
    [1, 1, 1],
    [0, 1, 1],
];

/// The twelve cube edges as pairs of corners, in Bourke's numbering.
pub const EDGE_CORNERS: [[u8; 2]; 12] = [
    [0, 1],
    [1, 2],
    [2, 3],
    [3, 0],
    [4, 5],
    [5, 6],
    [6, 7],
    [7, 4],
    [0, 4],
    [1, 5],
    [2, 6],
    [3, 7],
];

/// Each edge as its lower corner's offset and its axis (0 = x, 1 = y, 2 = z): the grid
/// edge it is, relative to the cube's lowest corner.
pub const EDGE_GRID: [([u8; 3], u8); 12] = {
    let mut out = [([0u8; 3], 0u8); 12];
    let mut e = 0;
    while e < 12 {
        let a = CORNERS[EDGE_CORNERS[e][0] as usize];
        let b = CORNERS[EDGE_CORNERS[e][1] as usize];
        let lower = [min(a[0], b[0]), min(a[1], b[1]), min(a[2], b[2])];
        let axis = if a[0] != b[0] {
            0
        } else if a[1] != b[1] {
            1
        } else {
            2
        };
        out[e] = (lower, axis);
        e += 1;
    }
    out
};

const fn min(a: u8, b: u8) -> u8 {
    if a < b { a } else { b }
}

/// The six faces, each as its four corners counter-clockwise seen from outside the cube.
const FACES: [[u8; 4]; 6] = [
    [0, 4, 7, 3], // x = 0
    [1, 2, 6, 5], // x = 1
    [0, 1, 5, 4], // y = 0
    [3, 7, 6, 2], // y = 1
    [0, 3, 2, 1], // z = 0
    [4, 5, 6, 7], // z = 1
];

/// Most triangles any case has (a single loop through all twelve edges would give ten).
pub const MAX_TRIANGLES: usize = 10;

/// The triangles of one case: cube edges (Bourke numbering), counter-clockwise seen from
/// outside the liquid.
#[derive(Clone, Copy, Debug, Default)]
pub struct McCase {
    /// Number of triangles used in `triangles`.
    pub count: u8,
    /// Triangles as cube-edge indices; only the first `count` are used.
    pub triangles: [[u8; 3]; MAX_TRIANGLES],
}

impl McCase {
    /// The used triangles.
    pub fn triangles(&self) -> &[[u8; 3]] {
        &self.triangles[..self.count as usize]
    }
}

/// The 256 cases, indexed by the inside-corner bit mask.
pub static CASES: LazyLock<[McCase; 256]> = LazyLock::new(|| {
    let mut cases = [McCase::default(); 256];
    for (index, case) in cases.iter_mut().enumerate() {
        *case = derive_case(index as u8);
    }
    cases
});

fn edge_between(a: u8, b: u8) -> u8 {
    EDGE_CORNERS
        .iter()
        .position(|&[p, q]| (p == a && q == b) || (p == b && q == a))
        .map(|e| e as u8)
        .unwrap_or(u8::MAX)
}

/// Whether cube edges `a` and `b` both lie on one face of the cube.
fn on_one_face(a: u8, b: u8) -> bool {
    let has = |face: &[u8; 4], e: u8| {
        let [p, q] = EDGE_CORNERS[e as usize];
        face.contains(&p) && face.contains(&q)
    };
    FACES.iter().any(|f| has(f, a) && has(f, b))
}

/// Builds one case: on every face, each run of inside corners (walking the face
/// counter-clockwise from outside) gives a directed segment from the edge where the walk
/// enters the run to the edge where it leaves it. Every crossed edge then has exactly one
/// outgoing segment, the segments form closed loops, and each loop is fanned from its
/// first crossing (starting at its lowest edge) whose fan has no diagonal between two
/// crossings on one face.
///
/// That last condition keeps the surface manifold. A loop that passes twice through an
/// ambiguous face (its inside corners kept apart on the face but joined through the
/// cube) has all four of that face's edges among its crossings; a fan from one of them
/// may then hold a triangle whose three corners lie on that face, i.e. flat in the grid
/// plane. The cube on the other side of the face can make the same triangle, wound the
/// other way, when its own loop also passes twice through the face: the mesh then holds
/// the pair, and the edges of the pair are shared by four triangles. Only diagonals
/// between crossings on one face can be shared with a neighbouring cube (segments on a
/// face are the loop's own edges, which each neighbour uses once), so a triangulation
/// without them can meet its neighbours only along the segments. In 20 of the 256
/// cases the lowest edge is a bad apex; another crossing of the same loop always serves.
fn derive_case(index: u8) -> McCase {
    let inside = |c: u8| index & (1 << c) != 0;
    let mut next = [u8::MAX; 12];
    for face in FACES {
        for i in 0..4 {
            let c = face[i];
            let prev = face[(i + 3) % 4];
            if !inside(c) || inside(prev) {
                continue;
            }
            // `c` starts a run of inside corners; find where it ends.
            let mut last = i;
            while inside(face[(last + 1) % 4]) {
                last = (last + 1) % 4;
            }
            let enter = edge_between(prev, c);
            let leave = edge_between(face[last], face[(last + 1) % 4]);
            next[enter as usize] = leave;
        }
    }
    let mut case = McCase::default();
    let mut visited = [false; 12];
    for start in 0..12u8 {
        if next[start as usize] == u8::MAX || visited[start as usize] {
            continue;
        }
        let mut loop_edges = Vec::with_capacity(12);
        let mut e = start;
        while !visited[e as usize] {
            visited[e as usize] = true;
            loop_edges.push(e);
            e = next[e as usize];
        }
        // Fan from the first crossing whose fan puts no diagonal in a cube face.
        let len = loop_edges.len();
        let apex = (0..len)
            .find(|&a| {
                (2..len.saturating_sub(1))
                    .all(|k| !on_one_face(loop_edges[a], loop_edges[(a + k) % len]))
            })
            .expect("every loop has a fan apex with no diagonal in a face");
        for k in 1..len.saturating_sub(1) {
            let n = case.count as usize;
            let at = |k: usize| loop_edges[(apex + k) % len];
            case.triangles[n] = [at(0), at(k), at(k + 1)];
            case.count += 1;
        }
    }
    case
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corner(c: u8) -> [f32; 3] {
        CORNERS[c as usize].map(f32::from)
    }

    fn edge_midpoint(e: u8) -> [f32; 3] {
        let [a, b] = EDGE_CORNERS[e as usize];
        let (a, b) = (corner(a), corner(b));
        [
            0.5 * (a[0] + b[0]),
            0.5 * (a[1] + b[1]),
            0.5 * (a[2] + b[2]),
        ]
    }

    #[test]
    fn faces_are_counter_clockwise_from_outside() {
        for face in FACES {
            let p: Vec<[f32; 3]> = face.iter().map(|&c| corner(c)).collect();
            let u = [p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]];
            let v = [p[2][0] - p[1][0], p[2][1] - p[1][1], p[2][2] - p[1][2]];
            let n = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let centre: Vec<f32> = (0..3)
                .map(|k| p.iter().map(|q| q[k]).sum::<f32>() / 4.0)
                .collect();
            let out: f32 = (0..3).map(|k| n[k] * (centre[k] - 0.5)).sum();
            assert!(out > 0.0, "face {face:?}");
        }
    }

    #[test]
    fn every_case_uses_exactly_the_crossed_edges_and_closes() {
        for index in 0..=255u8 {
            let case = &CASES[index as usize];
            let inside = |c: u8| index & (1 << c) != 0;
            let crossed: Vec<u8> = (0..12u8)
                .filter(|&e| {
                    let [a, b] = EDGE_CORNERS[e as usize];
                    inside(a) != inside(b)
                })
                .collect();
            let mut used: Vec<u8> = case.triangles().iter().flatten().copied().collect();
            used.sort_unstable();
            used.dedup();
            assert_eq!(used, crossed, "case {index}");
            // Triangle-edge multiset: interior edges come in opposite pairs.
            let mut directed = Vec::new();
            for t in case.triangles() {
                for k in 0..3 {
                    directed.push((t[k], t[(k + 1) % 3]));
                }
            }
            for &(a, b) in &directed {
                let twin = directed.contains(&(b, a));
                // An edge without twin lies on a cube face: both its crossings on one face.
                if !twin {
                    let on_one_face = FACES.iter().any(|f| {
                        let has = |e: u8| {
                            let [p, q] = EDGE_CORNERS[e as usize];
                            f.contains(&p) && f.contains(&q)
                        };
                        has(a) && has(b)
                    });
                    assert!(on_one_face, "case {index}: dangling edge {a}-{b}");
                }
            }
        }
    }

    /// No case has a triangle edge between two crossings on one face other than the
    /// face's own segments (the edges without a twin in the case), so no triangle lies
    /// flat in a face and two cubes sharing a face share only its segments. 20 cases
    /// need a fan apex other than the loop's lowest edge for that.
    #[test]
    fn no_diagonal_lies_in_a_face() {
        let mut moved_apex = 0;
        for index in 0..=255u8 {
            let tris = CASES[index as usize].triangles();
            let mut directed = Vec::new();
            for t in tris {
                let flat = FACES.iter().any(|f| {
                    t.iter().all(|&e| {
                        let [p, q] = EDGE_CORNERS[e as usize];
                        f.contains(&p) && f.contains(&q)
                    })
                });
                assert!(!flat, "case {index}: triangle {t:?} lies in a face");
                directed.extend((0..3).map(|k| (t[k], t[(k + 1) % 3])));
            }
            for &(a, b) in &directed {
                if directed.contains(&(b, a)) {
                    assert!(
                        !on_one_face(a, b),
                        "case {index}: diagonal {a}-{b} in a face"
                    );
                }
            }
            // Loops share no crossing, so a loop's triangles are those with its apex.
            moved_apex += usize::from(tris.iter().any(|t| {
                let lowest = tris.iter().filter(|u| u[0] == t[0]).flatten().min();
                lowest != Some(&t[0])
            }));
        }
        assert_eq!(moved_apex, 20);
    }

    #[test]
    fn single_corner_triangle_faces_away_from_the_corner() {
        // Corner 0 inside: the triangle's normal must point towards +x+y+z.
        let t = CASES[1].triangles()[0];
        let [a, b, c] = t.map(edge_midpoint);
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        assert!(n[0] > 0.0 && n[1] > 0.0 && n[2] > 0.0, "{n:?}");
        assert_eq!(CASES[0].count, 0);
        assert_eq!(CASES[255].count, 0);
    }
}
