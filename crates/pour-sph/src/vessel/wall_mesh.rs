//! The wall of a vessel as a closed triangle mesh, for export (ParaView, Blender) and
//! checks: the solid shell `0 ≤ φ ≤ t` below the rim that [`Vessel::wall_sdf`] bounds.
//!
//! Every vessel is a loft: a profile of (half-width, height) points in the vessel's own
//! frame, from the centre of the outside bottom up the outer wall, across the rim and
//! down the inner wall to the centre of the inner bottom, swept around the axis as
//! circles (glass, bowl) or squares (cube, trapezoid). A profile that starts and ends on
//! the axis sweeps to a closed surface of genus 0, so the mesh is watertight and
//! 2-manifold by construction; its triangles face out of the material.

use super::{Vessel, VesselShape};
use crate::math::{Real, Vec3};
use crate::surface::TriangleMesh;

/// How the profile is swept around the axis.
#[derive(Clone, Copy)]
enum Section {
    /// A circle of `n` segments.
    Circle(usize),
    /// A square, axis-aligned, its corners at (±s, ±s).
    Square,
}

impl Section {
    fn ring(self, s: Real, z: Real) -> Vec<Vec3> {
        match self {
            Section::Circle(n) => (0..n)
                .map(|k| {
                    let a = std::f32::consts::TAU * k as Real / n as Real;
                    Vec3::new(s * a.cos(), s * a.sin(), z)
                })
                .collect(),
            Section::Square => [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)]
                .iter()
                .map(|&(x, y)| Vec3::new(s * x, s * y, z))
                .collect(),
        }
    }
}

/// Points of a quarter arc of radius `r` about (0, `zc`), from angle `from` to `to`
/// (radians from the horizontal), `steps` intervals, as (half-width, height).
fn arc(
    r: Real,
    zc: Real,
    from: Real,
    to: Real,
    steps: usize,
) -> impl Iterator<Item = (Real, Real)> {
    (0..=steps).map(move |k| {
        let a = from + (to - from) * k as Real / steps as Real;
        ((r * a.cos()).max(0.0), zc + r * a.sin())
    })
}

impl Vessel {
    /// The wall as a closed, outward-facing triangle mesh in world coordinates, with
    /// `segments` around the axis for round vessels (at least 8) and smooth normals.
    pub fn wall_mesh(&self, segments: usize) -> TriangleMesh {
        use std::f32::consts::FRAC_PI_2;
        let t = self.wall_thickness_m;
        let arc_steps = (segments / 4).max(4);
        let (section, mut profile): (Section, Vec<(Real, Real)>) = match self.shape {
            VesselShape::Glass { radius_m, .. } | VesselShape::Bowl { radius_m } => {
                let (r, h) = (radius_m, self.shape.inner_depth());
                let mut p: Vec<(Real, Real)> = arc(r + t, r, -FRAC_PI_2, 0.0, arc_steps).collect();
                p.push((r + t, h));
                p.push((r, h));
                p.extend(arc(r, r, 0.0, -FRAC_PI_2, arc_steps));
                (Section::Circle(segments.max(8)), p)
            }
            VesselShape::Cube { .. } | VesselShape::Trapezoid { .. } => {
                let (b, a, h) = match self.shape {
                    VesselShape::Cube { width_m, height_m } => (width_m, width_m, height_m),
                    VesselShape::Trapezoid {
                        bottom_width_m,
                        top_width_m,
                        height_m,
                    } => (bottom_width_m, top_width_m, height_m),
                    _ => unreachable!("matched above"),
                };
                let k = 0.5 * (a - b) / h;
                let inner = |z: Real| 0.5 * b + k * z;
                let outer = |z: Real| inner(z) + t * (1.0 + k * k).sqrt();
                let p = vec![
                    (0.0, -t),
                    (outer(-t), -t),
                    (outer(h), h),
                    (inner(h), h),
                    (inner(0.0), 0.0),
                    (0.0, 0.0),
                ];
                (Section::Square, p)
            }
        };
        profile.dedup_by(|p, q| (p.0 - q.0).abs() < 1e-7 && (p.1 - q.1).abs() < 1e-7);
        let origin = Vec3::new(self.position_m.x, self.position_m.y, self.inner_bottom_z());
        let mut mesh = TriangleMesh::default();
        // Rings between the two axis points.
        let first = mesh.vertices.len() as u32;
        mesh.vertices
            .push(origin + Vec3::new(0.0, 0.0, profile[0].1));
        let mut rings: Vec<u32> = Vec::new();
        let inner_profile = &profile[1..profile.len() - 1];
        let ring_len = section.ring(1.0, 0.0).len() as u32;
        for &(s, z) in inner_profile {
            rings.push(mesh.vertices.len() as u32);
            mesh.vertices
                .extend(section.ring(s, z).into_iter().map(|v| origin + v));
        }
        let last = mesh.vertices.len() as u32;
        mesh.vertices
            .push(origin + Vec3::new(0.0, 0.0, profile[profile.len() - 1].1));
        let m = ring_len;
        for k in 0..m {
            let k1 = (k + 1) % m;
            mesh.triangles.push([first, rings[0] + k1, rings[0] + k]);
        }
        for w in rings.windows(2) {
            let (a, b) = (w[0], w[1]);
            for k in 0..m {
                let k1 = (k + 1) % m;
                mesh.triangles.push([a + k, a + k1, b + k1]);
                mesh.triangles.push([a + k, b + k1, b + k]);
            }
        }
        let top = *rings.last().unwrap_or(&first);
        for k in 0..m {
            let k1 = (k + 1) % m;
            mesh.triangles.push([last, top + k, top + k1]);
        }
        // The material lies inside the shell: its volume must come out positive.
        if mesh.volume() < 0.0 {
            for tri in &mut mesh.triangles {
                tri.swap(1, 2);
            }
        }
        mesh.compute_normals();
        mesh
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn vessels() -> Vec<Vessel> {
        let at = |shape| Vessel {
            shape,
            position_m: Vec3::new(0.1, -0.2, 0.03),
            wall_thickness_m: 0.02,
        };
        vec![
            at(VesselShape::Glass {
                radius_m: 0.1,
                height_m: 0.25,
            }),
            at(VesselShape::Bowl { radius_m: 0.15 }),
            at(VesselShape::Cube {
                width_m: 0.3,
                height_m: 0.2,
            }),
            at(VesselShape::Trapezoid {
                bottom_width_m: 0.2,
                top_width_m: 0.35,
                height_m: 0.2,
            }),
        ]
    }

    #[test]
    fn wall_meshes_are_closed_outward_and_hold_the_wall_volume() {
        for v in vessels() {
            let mesh = v.wall_mesh(96);
            // Every edge is shared by exactly two triangles, in opposite directions.
            let mut edges: HashMap<(u32, u32), i32> = HashMap::new();
            for t in &mesh.triangles {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    *edges.entry((a.min(b), a.max(b))).or_default() += if a < b { 1 } else { -1 };
                }
            }
            let mut count: HashMap<(u32, u32), usize> = HashMap::new();
            for t in &mesh.triangles {
                for k in 0..3 {
                    let (a, b) = (t[k], t[(k + 1) % 3]);
                    *count.entry((a.min(b), a.max(b))).or_default() += 1;
                }
            }
            assert!(
                count.values().all(|&c| c == 2),
                "{}: open or non-manifold",
                v.shape.name()
            );
            assert!(
                edges.values().all(|&d| d == 0),
                "{}: inconsistent winding",
                v.shape.name()
            );
            // Its volume is the wall material's: analytic for the round vessels.
            let expected = match v.shape {
                VesselShape::Glass { radius_m, height_m } => {
                    let (r, t, h) = (radius_m as f64, v.wall_thickness_m as f64, height_m as f64);
                    let cup = |r: f64| 2.0 / 3.0 * std::f64::consts::PI * r.powi(3);
                    let tube = |r: f64| std::f64::consts::PI * r * r * (h - radius_m as f64);
                    cup(r + t) + tube(r + t) - cup(r) - tube(r)
                }
                VesselShape::Bowl { radius_m } => {
                    let (r, t) = (radius_m as f64, v.wall_thickness_m as f64);
                    2.0 / 3.0 * std::f64::consts::PI * ((r + t).powi(3) - r.powi(3))
                }
                _ => {
                    // Material: points with 0 < φ < t below the rim, by sampling.
                    let b = v.bounds();
                    let n = 120;
                    let d = (b.max - b.min) / n as f32;
                    let mut inside = 0usize;
                    for i in 0..n {
                        for j in 0..n {
                            for k in 0..n {
                                let p = b.min
                                    + Vec3::new(i as f32 + 0.5, j as f32 + 0.5, k as f32 + 0.5) * d;
                                inside += v.in_wall(p) as usize;
                            }
                        }
                    }
                    inside as f64 * (d.x * d.y * d.z) as f64
                }
            };
            let volume = mesh.volume();
            assert!(
                (volume - expected).abs() < 0.03 * expected,
                "{}: mesh volume {volume}, wall {expected}",
                v.shape.name()
            );
            // Its vertices lie on the wall's surface.
            for p in &mesh.vertices {
                assert!(
                    v.wall_sdf(*p).abs() < 2e-3,
                    "{}: {p} off the wall",
                    v.shape.name()
                );
            }
        }
    }
}
