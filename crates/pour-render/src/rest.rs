//! Liquid at rest: a closed mesh of a vessel's cavity below the fill height of a given
//! volume. It stands in for a reconstructed surface in tests and sample pictures.

use glam::Vec3;
use pour_sph::surface::TriangleMesh;
use pour_sph::vessel::{Vessel, VesselShape};
use std::f32::consts::{FRAC_PI_2, TAU};

/// Gap between the liquid and the wall (m), so that the two surfaces do not coincide.
const INSET_M: f32 = 0.001;
/// Segments around the axis of round vessels.
const SEGMENTS: usize = 128;

/// A closed mesh of `volume_m3` of liquid at rest in `vessel`: the cavity below
/// [`Vessel::fill_height`], a little inside the wall, with a flat top. Empty for a
/// volume that is not positive.
pub fn liquid_at_rest(vessel: &Vessel, volume_m3: f64) -> TriangleMesh {
    if volume_m3.is_nan() || volume_m3 <= 0.0 {
        return TriangleMesh::default();
    }
    let fill = vessel.fill_height(volume_m3) - vessel.inner_bottom_z();
    let origin = Vec3::new(
        vessel.position_m.x,
        vessel.position_m.y,
        vessel.inner_bottom_z(),
    );
    let mut mesh = match vessel.shape {
        VesselShape::Glass { radius_m, .. } | VesselShape::Bowl { radius_m } => {
            round(radius_m, fill)
        }
        VesselShape::Cube { width_m, .. } => frustum(0.5 * width_m, 0.0, fill),
        VesselShape::Trapezoid {
            bottom_width_m,
            top_width_m,
            height_m,
        } => frustum(
            0.5 * bottom_width_m,
            0.5 * (top_width_m - bottom_width_m) / height_m.max(1e-9),
            fill,
        ),
    };
    for v in &mut mesh.vertices {
        *v += origin;
    }
    orient(&mut mesh);
    mesh
}

/// Winds every triangle counter-clockwise seen from outside: the side its vertex
/// normals point to.
fn orient(mesh: &mut TriangleMesh) {
    for t in &mut mesh.triangles {
        let [a, b, c] = t.map(|k| mesh.vertices[k as usize]);
        let n: Vec3 = t.iter().map(|&k| mesh.normals[k as usize]).sum();
        if (b - a).cross(c - a).dot(n) < 0.0 {
            t.swap(1, 2);
        }
    }
}

/// The glass's and the bowl's liquid: a surface of revolution of the hemisphere (and
/// cylinder) profile up to depth `fill`, closed by a flat disc.
fn round(r: f32, fill: f32) -> TriangleMesh {
    let ri = (r - INSET_M).max(0.5 * r);
    let top = fill.max(INSET_M * 2.0);
    // Profile points (radius, height, normal) from the bottom pole upwards.
    let mut profile = Vec::new();
    let theta_max = if top < r {
        ((r - top) / ri).clamp(-1.0, 1.0).acos()
    } else {
        FRAC_PI_2
    };
    let rings = 48;
    for k in 1..=rings {
        let th = theta_max * k as f32 / rings as f32;
        let n = Vec3::new(th.sin(), 0.0, -th.cos());
        profile.push((ri * th.sin(), r - ri * th.cos(), n));
    }
    if top > r {
        let steps = (((top - r) / (0.05 * r)).ceil() as usize).max(1);
        for k in 1..=steps {
            profile.push((ri, r + (top - r) * k as f32 / steps as f32, Vec3::X));
        }
    }
    let mut m = TriangleMesh::default();
    m.vertices.push(Vec3::new(0.0, 0.0, r - ri));
    m.normals.push(-Vec3::Z);
    let ring = |k: usize, j: usize| (1 + k * SEGMENTS + j % SEGMENTS) as u32;
    for &(rho, z, n) in &profile {
        for j in 0..SEGMENTS {
            let phi = TAU * j as f32 / SEGMENTS as f32;
            let (s, c) = phi.sin_cos();
            m.vertices.push(Vec3::new(rho * c, rho * s, z));
            m.normals.push(Vec3::new(n.x * c, n.x * s, n.z));
        }
    }
    for j in 0..SEGMENTS {
        let (a, b) = (ring(0, j), ring(0, j + 1));
        m.triangles.push([0, a, b]);
    }
    for k in 0..profile.len() - 1 {
        for j in 0..SEGMENTS {
            let (a, b) = (ring(k, j), ring(k, j + 1));
            let (c, d) = (ring(k + 1, j), ring(k + 1, j + 1));
            m.triangles.push([a, b, d]);
            m.triangles.push([a, d, c]);
        }
    }
    // The flat top: its own vertices, so that its normal is sharp against the side.
    let (rho, z, _) = *profile.last().unwrap_or(&(ri, top, Vec3::X));
    let centre = m.vertices.len() as u32;
    m.vertices.push(Vec3::new(0.0, 0.0, z));
    m.normals.push(Vec3::Z);
    for j in 0..SEGMENTS {
        let (s, c) = (TAU * j as f32 / SEGMENTS as f32).sin_cos();
        m.vertices.push(Vec3::new(rho * c, rho * s, z));
        m.normals.push(Vec3::Z);
    }
    for j in 0..SEGMENTS as u32 {
        m.triangles.push([
            centre,
            centre + 1 + j,
            centre + 1 + (j + 1) % SEGMENTS as u32,
        ]);
    }
    m
}

/// The cube's and the trapezoid's liquid: a square frustum of half-width
/// `half_bottom + slope·z`, bottom to `fill`, each face with its own flat normal.
fn frustum(half_bottom: f32, slope: f32, fill: f32) -> TriangleMesh {
    let inset = INSET_M * (1.0 + slope * slope).sqrt();
    let (z0, z1) = (INSET_M, fill.max(2.0 * INSET_M));
    let w0 = (half_bottom + slope * z0 - inset).max(0.5 * half_bottom);
    let w1 = (half_bottom + slope * z1 - inset).max(0.5 * half_bottom);
    let corner = |w: f32, z: f32, i: usize| {
        let (sx, sy) = [(1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (1.0, -1.0)][i];
        Vec3::new(sx * w, sy * w, z)
    };
    let mut m = TriangleMesh::default();
    let quad = |m: &mut TriangleMesh, q: [Vec3; 4], n: Vec3| {
        let base = m.vertices.len() as u32;
        m.vertices.extend_from_slice(&q);
        m.normals.extend_from_slice(&[n; 4]);
        m.triangles.push([base, base + 1, base + 2]);
        m.triangles.push([base, base + 2, base + 3]);
    };
    quad(&mut m, [0, 1, 2, 3].map(|i| corner(w1, z1, i)), Vec3::Z);
    quad(&mut m, [0, 1, 2, 3].map(|i| corner(w0, z0, i)), -Vec3::Z);
    for i in 0..4 {
        let j = (i + 1) % 4;
        let q = [
            corner(w0, z0, i),
            corner(w0, z0, j),
            corner(w1, z1, j),
            corner(w1, z1, i),
        ];
        let mid = 0.5 * (q[0] + q[1]);
        let n = Vec3::new(
            mid.x.signum() * (mid.x.abs() > 1e-6) as i32 as f32,
            mid.y.signum() * (mid.y.abs() > 1e-6) as i32 as f32,
            -slope,
        )
        .normalize();
        quad(&mut m, q, n);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The enclosed volume of a closed, outward-wound mesh (divergence theorem).
    fn enclosed_volume(m: &TriangleMesh) -> f64 {
        m.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| m.vertices[k as usize].as_dvec3());
                a.dot(b.cross(c)) / 6.0
            })
            .sum()
    }

    #[test]
    fn meshes_hold_the_requested_volume_below_the_fill_height() {
        let at = Vec3::new(0.2, 0.1, 0.0);
        for shape in [
            VesselShape::Glass {
                radius_m: 0.25,
                height_m: 0.6,
            },
            VesselShape::Bowl { radius_m: 0.3 },
            VesselShape::Cube {
                width_m: 0.5,
                height_m: 0.4,
            },
            VesselShape::Trapezoid {
                bottom_width_m: 0.3,
                top_width_m: 0.5,
                height_m: 0.4,
            },
        ] {
            let v = Vessel {
                shape,
                position_m: at,
                wall_thickness_m: 0.03,
            };
            for fraction in [0.1, 0.5, 0.9] {
                let volume = v.capacity() * fraction;
                let m = liquid_at_rest(&v, volume);
                let got = enclosed_volume(&m);
                assert!(
                    (got / volume - 1.0).abs() < 0.04,
                    "{shape:?} {fraction}: {got} vs {volume}"
                );
                let top = v.fill_height(volume);
                assert!(
                    m.vertices
                        .iter()
                        .all(|p| p.z <= top + 1e-5 && v.cavity_sdf(*p) < 1e-4)
                );
            }
        }
        let v = Vessel {
            shape: VesselShape::Bowl { radius_m: 0.3 },
            position_m: at,
            wall_thickness_m: 0.03,
        };
        assert!(liquid_at_rest(&v, 0.0).is_empty());
        assert!(liquid_at_rest(&v, f64::NAN).is_empty());
    }
}
