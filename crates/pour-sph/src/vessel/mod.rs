//! The four open-top vessels of the paper (§3.2): a glass with a hemispherical bottom, a
//! hemispherical bowl, an open cube and an inverted square frustum ("trapezoid").
//!
//! Every vessel is an axis-aligned shell standing on the plane `z = position.z`, its axis
//! vertical through `position`. Its *cavity* is the region the liquid may fill, extended
//! upwards without end; [`Vessel::cavity_sdf`] is the signed distance to the cavity's
//! surface (negative inside). The *wall* is the solid shell `0 ≤ φ ≤ t` below the rim,
//! `t` the wall thickness. Liquid can spill over the rim, but the wall is solid.
//!
//! Walls are lined with fixed particles (the paper's "固定粒子", §3.3): see
//! [`Vessel::lining`].

mod bowl;
mod cube;
mod glass;
mod trapezoid;
mod wall_mesh;

use crate::math::{Aabb, Real, Vec3};
use serde::{Deserialize, Serialize};

/// A vessel's shape and inner dimensions (the liquid side of the wall).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "shape", rename_all = "kebab-case")]
pub enum VesselShape {
    /// A vertical cylinder of inner radius `radius_m` with a hemispherical bottom of the
    /// same radius; `height_m` is the inner depth from the lowest point to the rim
    /// (at least `radius_m`).
    Glass {
        /// Inner radius (m).
        radius_m: Real,
        /// Inner depth, bottom to rim (m).
        height_m: Real,
    },
    /// A hemispherical bowl of inner radius `radius_m`; the rim is at the sphere's centre.
    Bowl {
        /// Inner radius (m).
        radius_m: Real,
    },
    /// An open-top box of inner width `width_m` (in x and y) and inner depth `height_m`.
    Cube {
        /// Inner width in x and y (m).
        width_m: Real,
        /// Inner depth (m).
        height_m: Real,
    },
    /// An open-top inverted square frustum: inner width `bottom_width_m` at the bottom,
    /// `top_width_m` at the rim, inner depth `height_m`.
    Trapezoid {
        /// Inner width at the bottom (m).
        bottom_width_m: Real,
        /// Inner width at the rim (m).
        top_width_m: Real,
        /// Inner depth (m).
        height_m: Real,
    },
}

impl VesselShape {
    /// The shape's name as used in scene files.
    pub fn name(&self) -> &'static str {
        match self {
            VesselShape::Glass { .. } => "glass",
            VesselShape::Bowl { .. } => "bowl",
            VesselShape::Cube { .. } => "cube",
            VesselShape::Trapezoid { .. } => "trapezoid",
        }
    }

    /// Inner depth from the lowest inner point to the rim (m).
    pub fn inner_depth(&self) -> Real {
        match *self {
            VesselShape::Glass { height_m, .. } => height_m,
            VesselShape::Bowl { radius_m } => radius_m,
            VesselShape::Cube { height_m, .. } => height_m,
            VesselShape::Trapezoid { height_m, .. } => height_m,
        }
    }

    /// Half the largest horizontal inner extent (m): the radius of a circle that holds
    /// the rim.
    pub fn inner_half_extent(&self) -> Real {
        match *self {
            VesselShape::Glass { radius_m, .. } | VesselShape::Bowl { radius_m } => radius_m,
            VesselShape::Cube { width_m, .. } => 0.5 * width_m,
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                ..
            } => 0.5 * bottom_width_m.max(top_width_m),
        }
    }
}

/// A fixed particle lining a wall: where it sits and the wall normal it carries,
/// pointing from the wall into the side it guards.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FixedParticle {
    /// Centre (m).
    pub position: Vec3,
    /// Unit normal from the wall into the liquid side.
    pub normal: Vec3,
}

/// A surface sample: a point on the cavity surface and the cavity's outward normal there.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SurfaceSample {
    pub point: Vec3,
    pub outward: Vec3,
}

/// A vessel placed in the world.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Vessel {
    /// Shape and inner dimensions.
    #[serde(flatten)]
    pub shape: VesselShape,
    /// Centre of the outside bottom (m): the point where the vessel stands.
    pub position_m: Vec3,
    /// Wall thickness (m).
    pub wall_thickness_m: Real,
}

impl Vessel {
    /// Height of the lowest point of the cavity (m).
    pub fn inner_bottom_z(&self) -> Real {
        self.position_m.z + self.wall_thickness_m
    }

    /// Height of the rim (m).
    pub fn rim_z(&self) -> Real {
        self.inner_bottom_z() + self.shape.inner_depth()
    }

    /// Height of the outside bottom, where the vessel stands (m).
    pub fn outer_bottom_z(&self) -> Real {
        self.position_m.z
    }

    /// The cavity point in local coordinates: origin on the axis at the inner bottom.
    fn local(&self, p: Vec3) -> Vec3 {
        p - Vec3::new(self.position_m.x, self.position_m.y, self.inner_bottom_z())
    }

    fn world(&self, local: Vec3) -> Vec3 {
        local + Vec3::new(self.position_m.x, self.position_m.y, self.inner_bottom_z())
    }

    /// Signed distance from `p` to the cavity surface (m), negative inside the cavity.
    /// The cavity is extended upwards past the rim. Exact for the glass and the bowl;
    /// for the box and the frustum it is the largest face-plane distance, which is exact
    /// inside and near the faces and a lower bound elsewhere.
    pub fn cavity_sdf(&self, p: Vec3) -> Real {
        let l = self.local(p);
        match self.shape {
            VesselShape::Glass { radius_m, .. } | VesselShape::Bowl { radius_m } => {
                glass::cavity_sdf(radius_m, l)
            }
            VesselShape::Cube { width_m, .. } => cube::cavity_sdf(width_m, l),
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                height_m,
            } => trapezoid::cavity_sdf(bottom_width_m, top_width_m, height_m, l),
        }
    }

    /// Unit outward normal of the cavity surface nearest `p` (the gradient of
    /// [`Self::cavity_sdf`]); the wall normal into the liquid is its negative.
    pub fn cavity_normal(&self, p: Vec3) -> Vec3 {
        let l = self.local(p);
        match self.shape {
            VesselShape::Glass { radius_m, .. } | VesselShape::Bowl { radius_m } => {
                glass::cavity_normal(radius_m, l)
            }
            VesselShape::Cube { width_m, .. } => cube::cavity_normal(width_m, l),
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                height_m,
            } => trapezoid::cavity_normal(bottom_width_m, top_width_m, height_m, l),
        }
    }

    /// Signed distance to the solid wall (m), negative inside the wall material.
    /// A lower bound of the true distance, so it is safe for sphere tracing.
    pub fn wall_sdf(&self, p: Vec3) -> Real {
        let t = self.wall_thickness_m;
        let phi = self.cavity_sdf(p);
        ((phi - 0.5 * t).abs() - 0.5 * t).max(p.z - self.rim_z())
    }

    /// Whether `p` is inside the wall material.
    pub fn in_wall(&self, p: Vec3) -> bool {
        let phi = self.cavity_sdf(p);
        phi > 0.0 && phi < self.wall_thickness_m && p.z < self.rim_z()
    }

    /// Whether `p` is in the cavity below the rim: where liquid that has not spilled is.
    pub fn holds(&self, p: Vec3) -> bool {
        self.cavity_sdf(p) <= 0.0 && p.z <= self.rim_z()
    }

    /// The smallest box holding the vessel's wall.
    pub fn bounds(&self) -> Aabb {
        let e = self.outer_half_extent();
        Aabb {
            min: Vec3::new(
                self.position_m.x - e,
                self.position_m.y - e,
                self.outer_bottom_z(),
            ),
            max: Vec3::new(self.position_m.x + e, self.position_m.y + e, self.rim_z()),
        }
    }

    /// Half the largest horizontal outer extent (m).
    pub fn outer_half_extent(&self) -> Real {
        let t = self.wall_thickness_m;
        match self.shape {
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                height_m,
            } => trapezoid::outer_half_extent(bottom_width_m, top_width_m, height_m, t),
            VesselShape::Cube { .. } => self.shape.inner_half_extent() + t,
            _ => self.shape.inner_half_extent() + t,
        }
    }

    /// Cavity volume below height `z` (m³), for fill heights and volume checks.
    pub fn volume_below(&self, z: Real) -> f64 {
        let d = ((z - self.inner_bottom_z()) as f64).clamp(0.0, self.shape.inner_depth() as f64);
        match self.shape {
            VesselShape::Glass { radius_m, .. } | VesselShape::Bowl { radius_m } => {
                glass::volume_below(radius_m as f64, d)
            }
            VesselShape::Cube { width_m, .. } => (width_m as f64).powi(2) * d,
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                height_m,
            } => trapezoid::volume_below(
                bottom_width_m as f64,
                top_width_m as f64,
                height_m as f64,
                d,
            ),
        }
    }

    /// The cavity's whole volume up to the rim (m³).
    pub fn capacity(&self) -> f64 {
        self.volume_below(self.rim_z())
    }

    /// The height (m, world z) to which `volume` (m³) fills the vessel, by bisection;
    /// the rim height if it overflows.
    pub fn fill_height(&self, volume: f64) -> Real {
        let (mut lo, mut hi) = (self.inner_bottom_z(), self.rim_z());
        if volume >= self.capacity() {
            return hi;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.volume_below(mid) < volume {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }

    /// Samples of the cavity surface up to the rim, about `spacing` apart (local frame).
    fn cavity_samples(&self, spacing: Real) -> Vec<SurfaceSample> {
        match self.shape {
            VesselShape::Glass { radius_m, height_m } => {
                glass::surface_samples(radius_m, height_m, spacing)
            }
            VesselShape::Bowl { radius_m } => bowl::surface_samples(radius_m, spacing),
            VesselShape::Cube { width_m, height_m } => {
                cube::surface_samples(width_m, height_m, spacing)
            }
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                height_m,
            } => trapezoid::surface_samples(bottom_width_m, top_width_m, height_m, spacing),
        }
    }

    /// The fixed particles lining the wall, about `spacing` apart, each of radius
    /// `radius`: inside the wall material, tangent to its surfaces, so that a liquid
    /// particle touching one is at the wall surface. Three layers:
    /// the inner surface (normals into the cavity: the paper's Figs. 6–9), the outer
    /// surface (normals outwards, for liquid that spilled) and the rim (normals up).
    /// Requires `2·radius ≤ wall thickness`.
    pub fn lining(&self, spacing: Real, radius: Real) -> Vec<FixedParticle> {
        let t = self.wall_thickness_m;
        let samples = self.cavity_samples(spacing);
        let mut out = Vec::with_capacity(samples.len() * 2 + 64);
        let rim_local = self.shape.inner_depth();
        for s in &samples {
            out.push(FixedParticle {
                position: self.world(s.point + s.outward * radius),
                normal: -s.outward,
            });
        }
        for s in &samples {
            let p = s.point + s.outward * (t - radius);
            out.push(FixedParticle {
                position: self.world(p),
                normal: s.outward,
            });
        }
        // The rim: the top ring of samples, carried across the wall's thickness.
        let top: Vec<&SurfaceSample> = samples
            .iter()
            .filter(|s| (s.point.z - rim_local).abs() < 1e-5 * rim_local.max(1.0))
            .collect();
        let across = ((t - 2.0 * radius) / spacing).floor().max(0.0) as usize;
        for s in top {
            let h = Vec3::new(s.outward.x, s.outward.y, 0.0).normalize_or_zero();
            for k in 0..=across {
                let o = if across == 0 {
                    0.5 * t
                } else {
                    radius + (t - 2.0 * radius) * k as Real / across as Real
                };
                let p = Vec3::new(s.point.x, s.point.y, rim_local - radius) + h * o;
                out.push(FixedParticle {
                    position: self.world(p),
                    normal: Vec3::Z,
                });
            }
        }
        out
    }
}

impl Vessel {
    /// Points on the wall's surfaces, about `spacing` apart, each moved `inset` (m) into
    /// the wall material, for boundary particles (Akinci et al. 2012): the inner
    /// (cavity) surface, the outer surface (the inner samples carried across the wall
    /// along their normals) and the rim's top between the two. The inset is limited to
    /// half the wall thickness.
    pub fn surface_points(&self, spacing: Real, inset: Real) -> Vec<Vec3> {
        let t = self.wall_thickness_m;
        let d = inset.clamp(0.0, 0.5 * t);
        let samples = self.cavity_samples(spacing);
        let rim_local = self.shape.inner_depth();
        let mut out = Vec::with_capacity(samples.len() * 2 + 64);
        out.extend(samples.iter().map(|s| self.world(s.point + s.outward * d)));
        out.extend(
            samples
                .iter()
                .map(|s| self.world(s.point + s.outward * (t - d))),
        );
        let across = intervals(t, spacing);
        for s in samples
            .iter()
            .filter(|s| (s.point.z - rim_local).abs() < 1e-5 * rim_local.max(1.0))
        {
            let h = Vec3::new(s.outward.x, s.outward.y, 0.0).normalize_or_zero();
            for k in 0..=across {
                let o = t * k as Real / across as Real;
                out.push(self.world(Vec3::new(s.point.x, s.point.y, rim_local - d) + h * o));
            }
        }
        out
    }
}

/// `n` evenly spaced values from `a` to `b` inclusive (`n ≥ 2`), or `[a]` for `n ≤ 1`.
pub(crate) fn linspace(a: Real, b: Real, n: usize) -> impl Iterator<Item = Real> {
    let n = n.max(1);
    (0..n).map(move |i| {
        if n == 1 {
            a
        } else {
            a + (b - a) * i as Real / (n - 1) as Real
        }
    })
}

/// How many intervals of about `spacing` fit into `length` (at least 1).
pub(crate) fn intervals(length: Real, spacing: Real) -> usize {
    ((length / spacing).round() as usize).max(1)
}

#[cfg(test)]
mod tests;
