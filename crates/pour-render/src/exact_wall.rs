//! Exact ray crossings of the four vessels' walls, at any pose.
//!
//! A vessel drawn from its wall mesh costs a hierarchy traversal per query, and a ray
//! inside a thin shell opens many of its boxes (about 2 000 instructions a query,
//! a third of a frame of the default run). The paper's vessels have a simple exact
//! form: every wall is `outer solid ∖ cavity`, where the outer solid (the cavity grown
//! by the wall thickness, cut flat at the rim) and the cavity (extended upwards without
//! end) are both convex: a half-infinite capsule for the glass and the bowl, a box for
//! the cube and an inverted square frustum for the trapezoid. A ray meets a convex
//! solid in one interval, so it meets a wall in at most two intervals, each one pass
//! through the glass, with the surface normals where it enters and leaves.

use glam::Vec3;
use pour_sph::solid::Pose;
use pour_sph::surface::TriangleMesh;
use pour_sph::vessel::{Vessel, VesselShape};

/// Where a ray is inside a solid: from `t0` to `t1` (m along a unit direction), with
/// the solid's outward unit normals at both ends.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Span {
    /// Ray parameter where the ray enters (m).
    pub(crate) t0: f32,
    /// Outward normal at the entry.
    pub(crate) n0: Vec3,
    /// Ray parameter where the ray leaves (m).
    pub(crate) t1: f32,
    /// Outward normal at the exit.
    pub(crate) n1: Vec3,
}

impl Span {
    const ALL: Span = Span {
        t0: f32::NEG_INFINITY,
        n0: Vec3::ZERO,
        t1: f32::INFINITY,
        n1: Vec3::ZERO,
    };

    fn is_empty(&self) -> bool {
        self.t0.is_nan() || self.t1.is_nan() || self.t0 > self.t1
    }

    /// Clips to the half-space `n · p ≤ offset` (`n` unit).
    fn clip_plane(mut self, o: Vec3, d: Vec3, n: Vec3, offset: f32) -> Span {
        let denom = n.dot(d);
        let inside = offset - n.dot(o);
        if denom.abs() < 1e-12 {
            if inside < 0.0 {
                self.t0 = f32::INFINITY;
                self.t1 = f32::NEG_INFINITY;
            }
            return self;
        }
        let t = inside / denom;
        if denom > 0.0 {
            if t < self.t1 {
                self.t1 = t;
                self.n1 = n;
            }
        } else if t > self.t0 {
            self.t0 = t;
            self.n0 = n;
        }
        self
    }

    fn intersect(self, other: Span) -> Span {
        let (t0, n0) = if other.t0 > self.t0 {
            (other.t0, other.n0)
        } else {
            (self.t0, self.n0)
        };
        let (t1, n1) = if other.t1 < self.t1 {
            (other.t1, other.n1)
        } else {
            (self.t1, self.n1)
        };
        Span { t0, n0, t1, n1 }
    }

    /// The smallest span holding both (callers know their union is one interval).
    fn hull(self, other: Span) -> Span {
        if self.is_empty() {
            return other;
        }
        if other.is_empty() {
            return self;
        }
        let (t0, n0) = if other.t0 < self.t0 {
            (other.t0, other.n0)
        } else {
            (self.t0, self.n0)
        };
        let (t1, n1) = if other.t1 > self.t1 {
            (other.t1, other.n1)
        } else {
            (self.t1, self.n1)
        };
        Span { t0, n0, t1, n1 }
    }
}

const EMPTY: Span = Span {
    t0: f32::INFINITY,
    n0: Vec3::ZERO,
    t1: f32::NEG_INFINITY,
    n1: Vec3::ZERO,
};

/// The span of the infinite vertical cylinder `x² + y² ≤ r²`.
fn cylinder(o: Vec3, d: Vec3, r: f32) -> Span {
    let a = d.x * d.x + d.y * d.y;
    let b = o.x * d.x + o.y * d.y;
    let c = o.x * o.x + o.y * o.y - r * r;
    if a < 1e-12 {
        return if c <= 0.0 { Span::ALL } else { EMPTY };
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return EMPTY;
    }
    let s = disc.sqrt();
    let (t0, t1) = ((-b - s) / a, (-b + s) / a);
    let normal = |t: f32| {
        let p = o + d * t;
        Vec3::new(p.x, p.y, 0.0) / r
    };
    Span {
        t0,
        n0: normal(t0),
        t1,
        n1: normal(t1),
    }
}

/// The span of the ball of radius `r` around `c`.
fn ball(o: Vec3, d: Vec3, c: Vec3, r: f32) -> Span {
    let oc = o - c;
    let b = oc.dot(d);
    let disc = b * b - (oc.length_squared() - r * r);
    if disc < 0.0 {
        return EMPTY;
    }
    let s = disc.sqrt();
    let (t0, t1) = (-b - s, -b + s);
    Span {
        t0,
        n0: (o + d * t0 - c) / r,
        t1,
        n1: (o + d * t1 - c) / r,
    }
}

/// The half-infinite capsule: radius `r`, hemisphere centred at height `zc` below,
/// cylinder above (the glass's and the bowl's cavity, and grown by the wall, their
/// outer solid). It is convex, so (cylinder ∩ ball) ∪ (cylinder ∩ {z ≥ zc}) is one span.
fn capsule(o: Vec3, d: Vec3, r: f32, zc: f32) -> Span {
    let cyl = cylinder(o, d, r);
    if cyl.is_empty() {
        return EMPTY;
    }
    let lower = cyl.intersect(ball(o, d, Vec3::new(0.0, 0.0, zc), r));
    let upper = cyl.intersect(Span::ALL.clip_plane(o, d, -Vec3::Z, -zc));
    lower.hull(upper)
}

/// The square frustum `|x|, |y| ≤ w0 + k z` (face planes moved out by `grow`),
/// `z ≥ −grow`: the cube (`k = 0`) and the trapezoid.
fn frustum(o: Vec3, d: Vec3, half_bottom: f32, k: f32, grow: f32) -> Span {
    let inv = 1.0 / (1.0 + k * k).sqrt();
    let offset = half_bottom * inv + grow;
    let mut s = Span::ALL.clip_plane(o, d, -Vec3::Z, grow);
    for n in [
        Vec3::new(1.0, 0.0, -k),
        Vec3::new(-1.0, 0.0, -k),
        Vec3::new(0.0, 1.0, -k),
        Vec3::new(0.0, -1.0, -k),
    ] {
        s = s.clip_plane(o, d, n * inv, offset);
        if s.is_empty() {
            return EMPTY;
        }
    }
    s
}

/// A vessel's wall, ready for ray queries in the vessel's local frame (origin on the
/// axis at the inner bottom).
#[derive(Clone, Copy, Debug)]
pub(crate) struct WallGeometry {
    origin: Vec3,
    shape: VesselShape,
    thickness_m: f32,
    rim_local_z: f32,
    /// The wall's bounding box (local frame), a cheap first test for every ray.
    bounds_min: Vec3,
    bounds_max: Vec3,
}

impl WallGeometry {
    /// The wall of `vessel`.
    pub(crate) fn new(vessel: &Vessel) -> WallGeometry {
        let e = vessel.outer_half_extent() + 1e-4;
        let t = vessel.wall_thickness_m.max(0.0);
        WallGeometry {
            bounds_min: Vec3::new(-e, -e, -t - 1e-4),
            bounds_max: Vec3::new(e, e, vessel.shape.inner_depth() + 1e-4),
            origin: Vec3::new(
                vessel.position_m.x,
                vessel.position_m.y,
                vessel.inner_bottom_z(),
            ),
            shape: vessel.shape,
            thickness_m: vessel.wall_thickness_m.max(0.0),
            rim_local_z: vessel.shape.inner_depth(),
        }
    }

    /// The span of the cavity grown by `grow` (0 for the cavity itself).
    fn solid(&self, o: Vec3, d: Vec3, grow: f32) -> Span {
        match self.shape {
            VesselShape::Glass { radius_m, .. } | VesselShape::Bowl { radius_m } => {
                capsule(o, d, radius_m + grow, radius_m)
            }
            VesselShape::Cube { width_m, .. } => frustum(o, d, 0.5 * width_m, 0.0, grow),
            VesselShape::Trapezoid {
                bottom_width_m,
                top_width_m,
                height_m,
            } => {
                let k = 0.5 * (top_width_m - bottom_width_m) / height_m.max(1e-9);
                frustum(o, d, 0.5 * bottom_width_m, k, grow)
            }
        }
    }

    /// The passes of the ray `origin + t·dir` (unit `dir`) through the wall, nearest
    /// first, with the wall's outward normals; only those ending after `t_min`.
    pub(crate) fn spans(&self, origin: Vec3, dir: Vec3, t_min: f32) -> [Option<Span>; 2] {
        let o = origin - self.origin;
        let inv = dir.recip();
        let (a, b) = ((self.bounds_min - o) * inv, (self.bounds_max - o) * inv);
        let (near, far) = (a.min(b).max_element(), a.max(b).min_element());
        if near > far || far <= t_min {
            return [None, None];
        }
        let outer =
            self.solid(o, dir, self.thickness_m)
                .clip_plane(o, dir, Vec3::Z, self.rim_local_z);
        if outer.is_empty() || outer.t1 <= t_min {
            return [None, None];
        }
        let inner = self.solid(o, dir, 0.0);
        let keep = |s: Span| (!s.is_empty() && s.t1 > t_min && s.t1 > s.t0).then_some(s);
        if inner.is_empty() || inner.t1 <= outer.t0 || inner.t0 >= outer.t1 {
            return [keep(outer), None];
        }
        // Leaving the wall into the cavity, the wall's outward normal is the cavity's
        // inward one.
        let before = Span {
            t0: outer.t0,
            n0: outer.n0,
            t1: inner.t0,
            n1: -inner.n0,
        };
        let after = Span {
            t0: inner.t1,
            n0: -inner.n1,
            t1: outer.t1,
            n1: outer.n1,
        };
        let first = if inner.t0 > outer.t0 {
            keep(before)
        } else {
            None
        };
        let second = if inner.t1 < outer.t1 {
            keep(after)
        } else {
            None
        };
        match (first, second) {
            (None, s) => [s, None],
            (f, s) => [f, s],
        }
    }
}

/// A vessel's wall drawn from its exact shape ([`crate::SolidSurface::exact`]): the
/// vessel in its own frame and the pose that places it in the world,
/// `x_world = pose.orientation · x + pose.position_m`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExactVessel {
    /// The vessel, in the solid's own frame.
    pub vessel: Vessel,
    /// Where that frame is in the world.
    pub pose: Pose,
}

/// One crossing of a wall's surface: ray parameter (m), the material's outward unit
/// normal (world), and whether the ray enters the material there.
pub(crate) type WallCrossing = (f32, Vec3, bool);

/// An [`ExactVessel`] ready for world-space rays.
#[derive(Clone, Copy, Debug)]
pub(crate) struct PosedWall {
    geometry: WallGeometry,
    vessel: Vessel,
    pose: Pose,
}

impl PosedWall {
    pub(crate) fn new(exact: &ExactVessel) -> PosedWall {
        PosedWall {
            geometry: WallGeometry::new(&exact.vessel),
            vessel: exact.vessel,
            pose: exact.pose,
        }
    }

    /// The crossings of the world ray `o + t·d` (unit `d`) with the wall's surface after
    /// `t_min` and before `t_max`, nearest first: at most four (two passes).
    pub(crate) fn crossings(
        &self,
        o: Vec3,
        d: Vec3,
        t_min: f32,
        t_max: f32,
    ) -> ([WallCrossing; 4], usize) {
        let mut out = [(0.0, Vec3::ZERO, false); 4];
        let mut n = 0;
        // A vessel standing where its own frame puts it (most scenes) needs no turning.
        let identity = self.pose.is_identity();
        let (lo, ld) = if identity {
            (o, d)
        } else {
            (self.pose.to_local(o), self.pose.unrotate(d))
        };
        for s in self.geometry.spans(lo, ld, t_min).into_iter().flatten() {
            for (t, normal, entering) in [(s.t0, s.n0, true), (s.t1, s.n1, false)] {
                if t > t_min && t < t_max {
                    let normal = if identity {
                        normal
                    } else {
                        self.pose.rotate(normal)
                    };
                    out[n] = (t, normal, entering);
                    n += 1;
                }
            }
        }
        (out, n)
    }

    /// Whether `mesh` (world) is a mesh of this wall: up to 64 of its vertices, spread
    /// over it, lie on the wall's surface within 0.1 % of the vessel's size. A solid
    /// whose mesh was moved without its exact shape fails, and is drawn from its mesh.
    pub(crate) fn fits(&self, mesh: &TriangleMesh) -> bool {
        let size = self.vessel.bounds().size().max_element();
        let tolerance = 1e-3 * size + 1e-5;
        let step = mesh.vertices.len().div_ceil(64).max(1);
        !mesh.vertices.is_empty()
            && mesh
                .vertices
                .iter()
                .step_by(step)
                .all(|&v| self.distance(v) <= tolerance)
    }

    /// The distance from the world point `p` to the wall's surface (m): the wall's
    /// signed distance, exact near its faces and a lower bound at its rim.
    pub(crate) fn distance(&self, p: Vec3) -> f32 {
        self.vessel.wall_sdf(self.pose.to_local(p)).abs()
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// One vessel of each shape, 3 cm walls, standing off the origin.
    pub(crate) fn vessels() -> Vec<Vessel> {
        let at = Vec3::new(0.1, -0.2, 0.05);
        [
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
        ]
        .into_iter()
        .map(|shape| Vessel {
            shape,
            position_m: at,
            wall_thickness_m: 0.03,
        })
        .collect()
    }

    /// Every span's ends lie on the wall's surface, its middle inside the wall, and
    /// points between spans outside it, for a fan of rays.
    #[test]
    fn spans_agree_with_the_signed_distance() {
        for v in vessels() {
            let wall = WallGeometry::new(&v);
            let c = v.bounds().center();
            let mut hits = 0;
            for i in 0..400 {
                let a = i as f32 * 0.7;
                let b = (i as f32 * 0.37).sin() * 1.4;
                let o = c + Vec3::new(a.cos() * b.cos(), a.sin() * b.cos(), b.sin()) * 2.0;
                let target = c + Vec3::new(
                    (i as f32 * 1.3).sin(),
                    (i as f32 * 2.1).cos(),
                    (i as f32 * 0.9).sin(),
                ) * 0.3;
                let d = (target - o).normalize();
                let spans = wall.spans(o, d, 0.0);
                let mut last = 0.0f32;
                for s in spans.into_iter().flatten() {
                    hits += 1;
                    for (t, n) in [(s.t0, s.n0), (s.t1, s.n1)] {
                        let p = o + d * t;
                        assert!(
                            v.wall_sdf(p).abs() < 2e-3,
                            "{:?} t={t} sdf={}",
                            v.shape,
                            v.wall_sdf(p)
                        );
                        assert!((n.length() - 1.0).abs() < 1e-3);
                    }
                    let mid = o + d * (0.5 * (s.t0 + s.t1));
                    assert!(v.wall_sdf(mid) < 1e-4, "{:?} mid outside", v.shape);
                    let gap = o + d * (0.5 * (last + s.t0));
                    if s.t0 - last > 1e-3 {
                        assert!(v.wall_sdf(gap) > -1e-4, "{:?} gap inside", v.shape);
                    }
                    last = s.t1;
                }
                let after = o + d * (last + 0.5);
                assert!(!v.in_wall(after));
            }
            assert!(hits > 100, "{:?}: {hits}", v.shape);
        }
    }

    #[test]
    fn vertical_ray_down_the_axis_meets_the_bottom_once() {
        for v in vessels() {
            let wall = WallGeometry::new(&v);
            let top = Vec3::new(v.position_m.x, v.position_m.y, 2.0);
            let spans = wall.spans(top, -Vec3::Z, 0.0);
            let s = spans[0].expect("the bottom");
            assert!(spans[1].is_none());
            assert!((s.t1 - s.t0 - v.wall_thickness_m).abs() < 1e-4);
            assert!((s.n0 - Vec3::Z).length() < 1e-4);
        }
    }
}
