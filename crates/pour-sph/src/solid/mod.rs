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

use crate::math::{Real, Vec3};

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
}

impl Solid {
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
        SolidState { pose, velocity }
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
