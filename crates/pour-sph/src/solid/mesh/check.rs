//! Checks that a triangle list is a closed, consistently oriented surface, with messages
//! that name the first bad triangle or edge (1-based, as in OBJ).

use crate::error::{Error, Result};
use crate::math::Vec3;

/// The triangles of `triangles` that have a nonzero area, checked: indices in range,
/// vertices finite, every undirected edge used by exactly two of them, once in each
/// direction.
///
/// Zero-area triangles (a repeated index, or three collinear points) are dropped
/// first: they have no normal for the sign of the distance, and their points lie on
/// their neighbours' edges. If dropping them opens the surface, the edge check says so
/// and mentions how many were dropped.
pub(super) fn closed_and_oriented(
    vertices: &[Vec3],
    triangles: Vec<[u32; 3]>,
    name: &str,
    field: &str,
) -> Result<Vec<[u32; 3]>> {
    let refuse = |message: String| Error::invalid(name, field, message);
    if triangles.is_empty() {
        return Err(refuse("the mesh has no triangles".into()));
    }
    if let Some((i, v)) = vertices.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(refuse(format!(
            "vertex {} is not finite ({}, {}, {})",
            i + 1,
            v.x,
            v.y,
            v.z
        )));
    }
    let n = vertices.len();
    for (t, tri) in triangles.iter().enumerate() {
        if let Some(&i) = tri.iter().find(|&&i| i as usize >= n) {
            return Err(refuse(format!(
                "triangle {} uses vertex {}, but there are only {n} vertices",
                t + 1,
                i as u64 + 1
            )));
        }
    }
    // Original triangle numbers go with the kept triangles, for the messages.
    let total = triangles.len();
    let kept: Vec<(usize, [u32; 3])> = triangles
        .into_iter()
        .enumerate()
        .filter(|(_, t)| twice_area(vertices, *t) > 0.0)
        .collect();
    let dropped = total - kept.len();
    if kept.is_empty() {
        return Err(refuse("every triangle has zero area".into()));
    }
    let dropped_note = match dropped {
        0 => String::new(),
        1 => " (1 zero-area triangle was dropped before this check)".into(),
        n => format!(" ({n} zero-area triangles were dropped before this check)"),
    };
    let edge = |a: u32, b: u32| {
        let (p, q) = (vertices[a as usize], vertices[b as usize]);
        format!(
            "{}–{} ({} to {})",
            a as u64 + 1,
            b as u64 + 1,
            point(p),
            point(q)
        )
    };

    // Directed edges sorted by undirected key, then by position in the list, so that
    // each group starts with its first use.
    let mut edges: Vec<(u32, u32, u32)> = Vec::with_capacity(3 * kept.len());
    for (k, (_, t)) in kept.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            edges.push((a.min(b), a.max(b), (3 * k + e) as u32));
        }
    }
    edges.sort_unstable();
    let mut open: Option<(u32, usize)> = None; // (first slot, group start)
    let mut flipped: Option<(u32, u32)> = None; // (first slot, second slot)
    let mut i = 0;
    while i < edges.len() {
        let mut j = i + 1;
        while j < edges.len() && edges[j].0 == edges[i].0 && edges[j].1 == edges[i].1 {
            j += 1;
        }
        let first = edges[i].2;
        if j - i != 2 {
            if open.is_none_or(|(s, _)| first < s) {
                open = Some((first, i));
            }
        } else if directed(&kept, first) == directed(&kept, edges[i + 1].2)
            && flipped.is_none_or(|(s, _)| first < s)
        {
            flipped = Some((first, edges[i + 1].2));
        }
        i = j;
    }
    let triangle_of = |slot: u32| kept[slot as usize / 3].0 + 1;
    if let Some((slot, start)) = open {
        let (a, b) = directed(&kept, slot);
        let users: Vec<String> = edges[start..]
            .iter()
            .take_while(|e| (e.0, e.1) == (a.min(b), a.max(b)))
            .map(|e| triangle_of(e.2).to_string())
            .collect();
        let count = users.len();
        return Err(refuse(format!(
            "the mesh is not closed: edge {} belongs to {count} triangle{} ({}), a closed \
             mesh needs exactly 2{dropped_note}",
            edge(a, b),
            if count == 1 { "" } else { "s" },
            users.join(", ")
        )));
    }
    if let Some((s, t)) = flipped {
        let (a, b) = directed(&kept, s);
        return Err(refuse(format!(
            "triangles {} and {} both run edge {} in the same direction {}→{}: the mesh is \
             not consistently oriented (one of them is flipped){dropped_note}",
            triangle_of(s),
            triangle_of(t),
            edge(a, b),
            a as u64 + 1,
            b as u64 + 1
        )));
    }
    Ok(kept.into_iter().map(|(_, t)| t).collect())
}

/// Twice the area of triangle `t`, in `f64` (exact zero for a repeated index or for
/// exactly collinear points).
pub(super) fn twice_area(vertices: &[Vec3], t: [u32; 3]) -> f64 {
    let [a, b, c] = t.map(|i| vertices[i as usize].as_dvec3());
    (b - a).cross(c - a).length()
}

/// The directed edge `slot % 3` of kept triangle `slot / 3`.
fn directed(kept: &[(usize, [u32; 3])], slot: u32) -> (u32, u32) {
    let t = kept[slot as usize / 3].1;
    let e = slot as usize % 3;
    (t[e], t[(e + 1) % 3])
}

/// A position as `(x, y, z)`, shortest exact decimal.
pub(super) fn point(p: Vec3) -> String {
    format!("({}, {}, {})", p.x, p.y, p.z)
}
