//! Surfaces of revolution, and the generators of the built-in bottle and cup meshes
//! (`scenes/meshes/bottle.obj`, `scenes/meshes/cup.obj`).

use super::SolidMesh;
use crate::error::{Error, Result};
use crate::math::{Real, Vec3};
use std::f64::consts::PI;

/// Angular steps of the built-in bottle and cup.
pub const BUILT_IN_SEGMENTS: usize = 48;

/// Steps per quarter turn of the rounded heels and lips of the built-in meshes.
const ROUND_STEPS: usize = 4;

impl SolidMesh {
    /// A closed surface of revolution about the local z axis: `profile` is a closed
    /// polygon in the (r, z) half-plane (r ≥ 0; points ON the axis r = 0 become poles,
    /// and an edge along the axis makes no triangles), listed counter-clockwise as seen
    /// with r to the right and z up (so that the result's normals point outward; a
    /// clockwise profile gives an inside-out mesh, which is turned the right way out as
    /// [`SolidMesh::from_triangles`] does), revolved in `segments` steps (3 to 65536).
    /// Used to make cups and bottles.
    ///
    /// Point `i` at angle θⱼ = 2πj/segments is `(rᵢ cos θⱼ, rᵢ sin θⱼ, zᵢ)`; each
    /// profile edge gives a band of quads, each split into two triangles (one at a pole).
    /// The profile must be a simple polygon of at most 10⁴ points: no repeated points,
    /// no crossing or touching edges (checked; errors name `name` and the field
    /// `profile`).
    pub fn revolve(profile: &[(Real, Real)], segments: usize, name: &str) -> Result<Self> {
        let refuse = |m: String| Error::invalid(name, "profile", m);
        if !(3..=1 << 16).contains(&segments) {
            return Err(refuse(format!(
                "{segments} segments: a surface of revolution needs 3 to 65536"
            )));
        }
        // The simplicity check is quadratic in the points: 10⁴ at most.
        if profile.len() > 10_000 {
            return Err(refuse(format!(
                "{} profile points: at most 10000 are revolved",
                profile.len()
            )));
        }
        if profile.len() * segments > 1 << 26 {
            return Err(refuse(format!(
                "{} profile points × {segments} segments: more than 2²⁶ vertices",
                profile.len()
            )));
        }
        check_profile(profile).map_err(refuse)?;
        let n = profile.len();
        // First vertex of each profile point: one at a pole, `segments` on a ring.
        let mut vertices = Vec::new();
        let mut first = Vec::with_capacity(n);
        for &(r, z) in profile {
            first.push(vertices.len() as u32);
            if r == 0.0 {
                vertices.push(Vec3::new(0.0, 0.0, z));
            } else {
                for j in 0..segments {
                    let theta = 2.0 * PI * j as f64 / segments as f64;
                    let (s, c) = theta.sin_cos();
                    let r = r as f64;
                    vertices.push(Vec3::new((r * c) as Real, (r * s) as Real, z));
                }
            }
        }
        let at = |i: usize, j: usize| {
            if profile[i].0 == 0.0 {
                first[i]
            } else {
                first[i] + (j % segments) as u32
            }
        };
        let mut triangles = Vec::new();
        for i in 0..n {
            let i1 = (i + 1) % n;
            let (pole0, pole1) = (profile[i].0 == 0.0, profile[i1].0 == 0.0);
            if pole0 && pole1 {
                continue;
            }
            for j in 0..segments {
                let (a, b, c, d) = (at(i, j), at(i1, j), at(i1, j + 1), at(i, j + 1));
                // (a, c, b) faces along (dz, −dr): out of a counter-clockwise profile.
                if !pole1 {
                    triangles.push([a, c, b]);
                }
                if !pole0 {
                    triangles.push([a, d, c]);
                }
            }
        }
        SolidMesh::from_triangles(vertices, triangles, name, "profile")
    }
}

/// Why `profile` is not a simple polygon in r ≥ 0, if it is not.
fn check_profile(profile: &[(Real, Real)]) -> std::result::Result<(), String> {
    let n = profile.len();
    if n < 3 {
        return Err(format!(
            "a profile needs at least 3 points, this one has {n}"
        ));
    }
    for (i, &(r, z)) in profile.iter().enumerate() {
        if !(r.is_finite() && z.is_finite() && r >= 0.0) {
            return Err(format!(
                "point {} ({r}, {z}): profile points need a finite r ≥ 0 and z",
                i + 1
            ));
        }
    }
    let p = |i: usize| {
        let (r, z) = profile[i % n];
        [r as f64, z as f64]
    };
    for i in 0..n {
        if p(i) == p(i + 1) {
            return Err(format!("points {} and {} coincide", i + 1, (i + 1) % n + 1));
        }
    }
    for i in 0..n {
        for j in i + 1..n {
            let adjacent = j == i + 1 || (i == 0 && j == n - 1);
            let (a, b, c, d) = (p(i), p(i + 1), p(j), p(j + 1));
            let bad = if adjacent {
                // Sharing a corner; bad only if one doubles back along the other.
                let (shared, u, v) = if j == i + 1 { (b, a, d) } else { (a, b, c) };
                let (e, f) = (
                    [u[0] - shared[0], u[1] - shared[1]],
                    [v[0] - shared[0], v[1] - shared[1]],
                );
                e[0] * f[1] - e[1] * f[0] == 0.0 && e[0] * f[0] + e[1] * f[1] > 0.0
            } else {
                segments_touch(a, b, c, d)
            };
            if bad {
                return Err(format!(
                    "profile edges {}–{} and {}–{} cross or overlap: the profile must be \
                     a simple polygon",
                    i + 1,
                    (i + 1) % n + 1,
                    j + 1,
                    (j + 1) % n + 1
                ));
            }
        }
    }
    Ok(())
}

/// Twice the signed area of triangle `abc` (positive counter-clockwise).
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether segments `ab` and `cd` share a point.
fn segments_touch(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let within = |p: [f64; 2], q: [f64; 2], x: [f64; 2]| {
        x[0] >= p[0].min(q[0])
            && x[0] <= p[0].max(q[0])
            && x[1] >= p[1].min(q[1])
            && x[1] <= p[1].max(q[1])
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    if ((d1 > 0.0 && d2 < 0.0) || (d1 < 0.0 && d2 > 0.0))
        && ((d3 > 0.0 && d4 < 0.0) || (d3 < 0.0 && d4 > 0.0))
    {
        return true;
    }
    (d1 == 0.0 && within(c, d, a))
        || (d2 == 0.0 && within(c, d, b))
        || (d3 == 0.0 && within(a, b, c))
        || (d4 == 0.0 && within(a, b, d))
}

/// Points of the arc of radius `radius` about `centre` from angle `from` to `to`
/// (radians, counter-clockwise in (r, z) if `to > from`), `steps` segments, without
/// its first point.
fn arc(centre: (f64, f64), radius: f64, from: f64, to: f64, steps: usize) -> Vec<(f64, f64)> {
    (1..=steps)
        .map(|k| {
            let a = from + (to - from) * k as f64 / steps as f64;
            (centre.0 + radius * a.cos(), centre.1 + radius * a.sin())
        })
        .collect()
}

fn to_real(points: Vec<(f64, f64)>) -> Vec<(Real, Real)> {
    points
        .into_iter()
        .map(|(r, z)| (r as Real, z as Real))
        .collect()
}

/// Profile of the built-in wine bottle (m; origin at the centre of the outside bottom,
/// axis +z): outer radius 0.040 m to the body's top at 0.20 m, a shoulder
/// `r(s) = 0.015 + 0.025 (1 + cos πs)/2`, `z = 0.20 + 0.04 s` up to the neck (outer
/// radius 0.015 m) at 0.24 m, the neck to 0.30 m, a rounded lip, the inner neck (radius
/// 0.011 m), the inner shoulder (the outer one offset 0.004 m along its normal), the
/// inner wall (radius 0.036 m), and the inner floor at 0.006 m. The heel is rounded
/// with radius 0.003 m.
pub fn bottle_profile() -> Vec<(Real, Real)> {
    let (r_out, r_neck, wall, floor) = (0.040, 0.015, 0.004, 0.006);
    let (z_body, z_neck, z_top) = (0.20, 0.24, 0.30);
    let heel = 0.003;
    let shoulder_steps = 12;
    let shoulder = |s: f64| {
        let r = r_neck + (r_out - r_neck) * 0.5 * (1.0 + (PI * s).cos());
        let z = z_body + (z_neck - z_body) * s;
        // Right-hand normal of the upward tangent (dr/ds, dz/ds): outward.
        let (dr, dz) = (
            -(r_out - r_neck) * 0.5 * PI * (PI * s).sin(),
            z_neck - z_body,
        );
        let len = dr.hypot(dz);
        ((r, z), (dz / len, -dr / len))
    };
    let mut p = vec![(0.0, 0.0), (r_out - heel, 0.0)];
    p.extend(arc((r_out - heel, heel), heel, -PI / 2.0, 0.0, ROUND_STEPS));
    for k in 0..=shoulder_steps {
        p.push(shoulder(k as f64 / shoulder_steps as f64).0);
    }
    let lip = wall / 2.0;
    p.push((r_neck, z_top - lip));
    p.extend(arc(
        (r_neck - lip, z_top - lip),
        lip,
        0.0,
        PI,
        2 * ROUND_STEPS,
    ));
    for k in (0..=shoulder_steps).rev() {
        let ((r, z), (nr, nz)) = shoulder(k as f64 / shoulder_steps as f64);
        p.push((r - wall * nr, z - wall * nz));
    }
    p.push((r_out - wall, floor));
    p.push((0.0, floor));
    to_real(p)
}

/// Profile of the built-in drinking cup (m; origin at the centre of the outside bottom,
/// axis +z): outer radius 0.045 m, height 0.10 m, wall 0.004 m with a rounded lip,
/// floor 0.006 m thick, heel rounded with radius 0.003 m, open top.
pub fn cup_profile() -> Vec<(Real, Real)> {
    let (r_out, height, wall, floor) = (0.045, 0.10, 0.004, 0.006);
    let heel = 0.003;
    let lip = wall / 2.0;
    let mut p = vec![(0.0, 0.0), (r_out - heel, 0.0)];
    p.extend(arc((r_out - heel, heel), heel, -PI / 2.0, 0.0, ROUND_STEPS));
    p.push((r_out, height - lip));
    p.extend(arc(
        (r_out - lip, height - lip),
        lip,
        0.0,
        PI,
        2 * ROUND_STEPS,
    ));
    p.push((r_out - wall, floor));
    p.push((0.0, floor));
    to_real(p)
}

/// The built-in wine bottle: [`bottle_profile`] revolved in [`BUILT_IN_SEGMENTS`] steps
/// (the generator of `scenes/meshes/bottle.obj`).
pub fn bottle() -> Result<SolidMesh> {
    SolidMesh::revolve(&bottle_profile(), BUILT_IN_SEGMENTS, "<built-in bottle>")
}

/// The built-in drinking cup: [`cup_profile`] revolved in [`BUILT_IN_SEGMENTS`] steps
/// (the generator of `scenes/meshes/cup.obj`).
pub fn cup() -> Result<SolidMesh> {
    SolidMesh::revolve(&cup_profile(), BUILT_IN_SEGMENTS, "<built-in cup>")
}
