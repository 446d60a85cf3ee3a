//! Solids: the containers, floors and walls of a scene. Each is a [`Shape`] in its own
//! frame, placed by a [`Pose`] and moved by a [`Motion`]; the engine asks a solid only
//! for its shape's answers in its own frame and for its pose and velocity at a time, so
//! a new shape or motion is added in [`shape`] or [`motion`] alone.

pub mod mesh;
pub mod motion;
pub mod shape;

pub use mesh::SolidMesh;
pub use motion::{AngleKey, Keyframe, Motion, Pose, RigidVelocity};
pub use shape::{CavityProfile, MeshSolid, Shape};

use crate::math::{Aabb, Real, Vec3};

/// A solid of the world.
#[derive(Clone, Debug)]
pub struct Solid {
    /// Its name (unique in a scene), as read-outs and files call it.
    pub name: String,
    /// Its shape (own frame).
    pub shape: Shape,
    /// Where it is at rest and where its motion starts from.
    pub placement: Pose,
    /// How it moves.
    pub motion: Motion,
    /// Whether read-outs count what it holds (every shape that can hold liquid).
    pub container: bool,
}

/// Where a solid is and how it moves at one moment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolidState {
    /// Its pose.
    pub pose: Pose,
    /// Its rigid velocity.
    pub velocity: RigidVelocity,
    /// Where its material is at this pose, for a quick test before the shape's distance
    /// (most particles are far from most solids: the domain's walls, say).
    pub bound: MaterialBound,
}

impl SolidState {
    /// The fastest any point of its material moves (m/s), for the time step's Courant
    /// condition: the rigid velocity's largest speed over the corners of the
    /// material's box (the speed |v + ω × (x − o)| is convex in x, so over a box it is
    /// largest at a corner). For a material without a box (a plane), its origin's
    /// speed.
    pub fn max_material_speed_m_s(&self) -> Real {
        if self.velocity.is_zero() {
            return 0.0;
        }
        match self.bound {
            MaterialBound::Box(b) => (0..8)
                .map(|k| {
                    let corner = Vec3::new(
                        if k & 1 == 0 { b.min.x } else { b.max.x },
                        if k & 2 == 0 { b.min.y } else { b.max.y },
                        if k & 4 == 0 { b.min.z } else { b.max.z },
                    );
                    self.velocity.at(&self.pose, corner).length()
                })
                .fold(0.0, Real::max),
            _ => self.velocity.linear_m_s.length(),
        }
    }

    /// The state of a solid of `shape` at `pose` moving at `velocity`.
    pub fn new(shape: &Shape, pose: Pose, velocity: RigidVelocity) -> Self {
        Self {
            pose,
            velocity,
            bound: MaterialBound::of(shape, &pose),
        }
    }
}

/// A region of the world (at one pose) that holds all of a solid's material.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum MaterialBound {
    /// Anywhere (no quick test).
    #[default]
    Everywhere,
    /// The half-space n·x < offset (a plane's material).
    HalfSpace {
        /// The outward unit normal (world).
        normal: Vec3,
        /// n·x on the surface (m).
        offset: Real,
    },
    /// A box (world).
    Box(Aabb),
}

impl MaterialBound {
    /// Rounding slack (m): a point is taken as surely out of reach only if it is this much
    /// beyond, so that the quick test never skips what the exact test in the solid's own
    /// frame (rounded differently) would find.
    pub const SLACK_M: Real = 1.0e-5;

    /// The bound of `shape`'s material at `pose`.
    pub fn of(shape: &Shape, pose: &Pose) -> Self {
        match shape.local_bounds() {
            None => {
                let normal = pose.rotate(Vec3::Z);
                MaterialBound::HalfSpace {
                    normal,
                    offset: normal.dot(pose.position_m),
                }
            }
            // The slack is in `beyond`, not in the box.
            Some(local) => MaterialBound::Box(
                local
                    .corners()
                    .into_iter()
                    .fold(Aabb::EMPTY, |b, c| b.grow(pose.to_world(c))),
            ),
        }
    }

    /// Whether every point of the material is farther than `reach` (m) from world point
    /// `x` (with [`Self::SLACK_M`] to spare); `false` when it may not be.
    #[inline]
    pub fn beyond(&self, x: Vec3, reach: Real) -> bool {
        match *self {
            MaterialBound::Everywhere => false,
            MaterialBound::HalfSpace { normal, offset } => {
                normal.dot(x) - offset > reach + Self::SLACK_M
            }
            MaterialBound::Box(b) => {
                let gap = (b.min - x).max(x - b.max).max(Vec3::ZERO);
                gap.length_squared() > (reach + Self::SLACK_M) * (reach + Self::SLACK_M)
            }
        }
    }
}

impl Solid {
    /// The fastest its material moves over `0..=duration_s` (m/s): the
    /// [`SolidState::max_material_speed_m_s`] of its states at 257 even times and at the
    /// quarters of every segment between two keys (a short move between two holds can
    /// fall between even samples). For the watchdog and for fixed time steps.
    pub fn max_speed_m_s(&self, duration_s: f64) -> Real {
        if self.motion.is_static() {
            return 0.0;
        }
        let key_times: Vec<f64> = match &self.motion {
            Motion::Keyframes { keys } => keys.iter().map(|k| k.time_s).collect(),
            Motion::Tilt { angles, .. } => angles.iter().map(|k| k.time_s).collect(),
            _ => Vec::new(),
        };
        let even = (0..=256).map(|k| duration_s * k as f64 / 256.0);
        let segments = key_times
            .windows(2)
            .flat_map(|w| (1..4).map(move |q| w[0] + (w[1] - w[0]) * q as f64 / 4.0));
        even.chain(segments.filter(|&t| (0.0..=duration_s).contains(&t)))
            .map(|t| self.state_at(t).max_material_speed_m_s())
            .fold(0.0, Real::max)
    }

    /// A solid.
    pub fn new(name: impl Into<String>, shape: Shape, placement: Pose, motion: Motion) -> Self {
        Self {
            name: name.into(),
            container: shape.is_container(),
            shape,
            placement,
            motion,
        }
    }

    /// Pose and velocity at time `t` (s).
    pub fn state_at(&self, t: f64) -> SolidState {
        let (pose, velocity) = self.motion.state_at(&self.placement, t);
        SolidState::new(&self.shape, pose, velocity)
    }

    /// Whether this container holds liquid at world point `x` when at `state`.
    #[inline]
    pub fn holds(&self, state: &SolidState, x: Vec3) -> bool {
        self.container && self.shape.holds(state.pose.to_local(x))
    }

    /// Lowest point of the cavity (m, local z).
    pub fn inner_bottom_z(&self) -> Real {
        match &self.shape {
            Shape::Vessel(v) => v.inner_bottom_z(),
            Shape::Mesh(m) => m.cavity().bottom_z(),
            Shape::Plane => 0.0,
        }
    }

    /// Cavity volume below local height `z` (m³).
    pub fn volume_below(&self, z: Real) -> f64 {
        match &self.shape {
            Shape::Vessel(v) => v.volume_below(z),
            Shape::Mesh(m) => m.cavity().volume_below(z),
            Shape::Plane => 0.0,
        }
    }

    /// The cavity's whole volume (m³).
    pub fn capacity(&self) -> f64 {
        match &self.shape {
            Shape::Vessel(v) => v.capacity(),
            Shape::Mesh(m) => m.cavity().capacity(),
            Shape::Plane => 0.0,
        }
    }

    /// The local height `volume` (m³) fills the cavity to, upright and at rest.
    pub fn fill_height(&self, volume: f64) -> Real {
        match &self.shape {
            Shape::Vessel(v) => v.fill_height(volume),
            Shape::Mesh(m) => m.cavity().fill_height(volume),
            Shape::Plane => 0.0,
        }
    }

    /// The rim's height (m, local): liquid above it is not held.
    pub fn rim_z(&self) -> Real {
        match &self.shape {
            Shape::Vessel(v) => v.rim_z(),
            Shape::Mesh(m) => m.mesh.bounds().max.z,
            Shape::Plane => 0.0,
        }
    }
}
