//! How a solid moves: its pose (where its own frame is) and its rigid velocity at any
//! time, both from the motion's formula, so that velocities are exact derivatives of the
//! poses, never finite differences.
//!
//! - [`Motion::Static`]: the placement, at rest.
//! - [`Motion::Keyframes`]: world poses at given times. Positions follow a cubic Hermite
//!   curve, each coordinate with the monotone tangents of Fritsch & Carlson 1980 (C¹;
//!   zero velocity at the first and last key and wherever a coordinate stops or turns,
//!   so a held pose holds: Catmull–Rom tangents swung a cup held between two moves by
//!   centimetres);
//!   orientations a slerp per segment with the eased parameter s(u) = 3u² − 2u³, so
//!   the angular velocity ω = θ s'(u)/Δt · axis is zero at every key (a robot's
//!   stop-and-turn). Before the first key and after the last the pose holds still.
//! - [`Motion::Tilt`]: the placement turned about a pivot point and an axis by an angle
//!   θ(t) interpolated between keys by a monotone cubic (Fritsch & Carlson 1980), so it
//!   never overshoots a key (a bottle tilted to 95° does not swing to 97°); ω = θ'(t) axis.
//! - [`Motion::Controlled`] and [`Motion::ControlledTilt`]: a pose and a velocity (or a
//!   tilt angle and its rate about a pivot) set from outside (a controller), held
//!   constant until the next change.

use crate::math::{Real, Vec3};
use glam::Quat;
use serde::{Deserialize, Serialize};

/// Where a solid's own frame is: x_world = orientation · x_local + position.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// The local origin in the world (m).
    pub position_m: Vec3,
    /// The rotation from the local frame to the world (unit quaternion).
    pub orientation: Quat,
}

impl Default for Pose {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Pose {
    /// The world frame itself.
    pub const IDENTITY: Pose = Pose {
        position_m: Vec3::ZERO,
        orientation: Quat::IDENTITY,
    };

    /// A pose at `position_m` with no rotation.
    pub fn at(position_m: Vec3) -> Self {
        Pose {
            position_m,
            orientation: Quat::IDENTITY,
        }
    }

    /// A local point in the world.
    #[inline]
    pub fn to_world(&self, local: Vec3) -> Vec3 {
        self.orientation * local + self.position_m
    }

    /// A world point in the local frame.
    #[inline]
    pub fn to_local(&self, world: Vec3) -> Vec3 {
        self.orientation.conjugate() * (world - self.position_m)
    }

    /// A local direction in the world.
    #[inline]
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        self.orientation * v
    }

    /// A world direction in the local frame.
    #[inline]
    pub fn unrotate(&self, v: Vec3) -> Vec3 {
        self.orientation.conjugate() * v
    }

    /// Moves `mesh` (vertices and normals) from the local frame into the world.
    pub fn place_mesh(&self, mesh: &mut crate::surface::TriangleMesh) {
        for v in &mut mesh.vertices {
            *v = self.to_world(*v);
        }
        for n in &mut mesh.normals {
            *n = self.rotate(*n);
        }
    }

    /// Whether this is the identity (exactly).
    pub fn is_identity(&self) -> bool {
        self.position_m == Vec3::ZERO && self.orientation == Quat::IDENTITY
    }
}

/// A rigid body's velocity: that of its local origin and its angular velocity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct RigidVelocity {
    /// Velocity of the local origin (m/s).
    pub linear_m_s: Vec3,
    /// Angular velocity in the world frame (rad/s).
    pub angular_rad_s: Vec3,
}

impl RigidVelocity {
    /// At rest.
    pub const ZERO: RigidVelocity = RigidVelocity {
        linear_m_s: Vec3::ZERO,
        angular_rad_s: Vec3::ZERO,
    };

    /// The velocity of the body's material point at world position `x` when the body is
    /// at `pose`: v + ω × (x − origin).
    #[inline]
    pub fn at(&self, pose: &Pose, x: Vec3) -> Vec3 {
        self.linear_m_s + self.angular_rad_s.cross(x - pose.position_m)
    }

    /// Whether it is at rest.
    pub fn is_zero(&self) -> bool {
        self.linear_m_s == Vec3::ZERO && self.angular_rad_s == Vec3::ZERO
    }
}

/// A world pose at a time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Keyframe {
    /// Time (s).
    pub time_s: f64,
    /// The pose then.
    pub pose: Pose,
}

/// A tilt angle at a time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngleKey {
    /// Time (s).
    pub time_s: f64,
    /// Angle (degrees), positive by the right-hand rule about the axis.
    pub angle_deg: f64,
}

/// How a solid moves.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Motion {
    /// At its placement, at rest.
    #[default]
    Static,
    /// World poses at increasing times (at least one).
    Keyframes {
        /// The keys, by time.
        keys: Vec<Keyframe>,
    },
    /// The placement turned about `pivot_m` and `axis` by an angle between keys.
    Tilt {
        /// A point on the axis (m, world).
        pivot_m: Vec3,
        /// Unit axis (world).
        axis: Vec3,
        /// The angles, by time (at least one).
        angles: Vec<AngleKey>,
    },
    /// Set from outside: `pose` at `from_s`, then constant `velocity` (the origin moves
    /// with the linear velocity, the body turns about its origin).
    Controlled {
        /// When the pose was set (s).
        from_s: f64,
        /// The pose then.
        pose: Pose,
        /// The velocity from then on.
        velocity: RigidVelocity,
    },
    /// Set from outside: `base` turned about a pivot and an axis by
    /// `angle_rad + rate_rad_s (t − from_s)`.
    ControlledTilt {
        /// The pose at angle zero.
        base: Pose,
        /// A point on the axis (m, world).
        pivot_m: Vec3,
        /// Unit axis (world).
        axis: Vec3,
        /// When the angle was set (s).
        from_s: f64,
        /// The angle then (rad).
        angle_rad: f64,
        /// Its rate from then on (rad/s).
        rate_rad_s: f64,
    },
}

impl Motion {
    /// Whether the solid never moves.
    pub fn is_static(&self) -> bool {
        matches!(self, Motion::Static)
    }

    /// The pose at time `t` (s) of a solid placed at `placement`.
    pub fn pose_at(&self, placement: &Pose, t: f64) -> Pose {
        self.state_at(placement, t).0
    }

    /// The rigid velocity at time `t` (s) of a solid placed at `placement`.
    pub fn velocity_at(&self, placement: &Pose, t: f64) -> RigidVelocity {
        self.state_at(placement, t).1
    }

    /// The tilt angle (rad) and its rate (rad/s) at `t`, for tilting motions.
    pub fn tilt_at(&self, t: f64) -> Option<(f64, f64)> {
        match self {
            Motion::Tilt { angles, .. } => Some(angle_at(angles, t)),
            Motion::ControlledTilt {
                from_s,
                angle_rad,
                rate_rad_s,
                ..
            } => Some((angle_rad + rate_rad_s * (t - from_s), *rate_rad_s)),
            _ => None,
        }
    }

    /// Pose and velocity at `t`.
    pub fn state_at(&self, placement: &Pose, t: f64) -> (Pose, RigidVelocity) {
        match self {
            Motion::Static => (*placement, RigidVelocity::ZERO),
            Motion::Keyframes { keys } => keyframe_state(keys, t),
            Motion::Tilt {
                pivot_m,
                axis,
                angles,
            } => {
                let (theta, rate) = angle_at(angles, t);
                tilt_state(placement, *pivot_m, *axis, theta, rate)
            }
            Motion::Controlled {
                from_s,
                pose,
                velocity,
            } => {
                let dt = (t - from_s) as Real;
                let turn = Quat::from_scaled_axis(velocity.angular_rad_s * dt);
                let posed = Pose {
                    position_m: pose.position_m + velocity.linear_m_s * dt,
                    orientation: (turn * pose.orientation).normalize(),
                };
                (posed, *velocity)
            }
            Motion::ControlledTilt {
                base,
                pivot_m,
                axis,
                from_s,
                angle_rad,
                rate_rad_s,
            } => {
                let theta = angle_rad + rate_rad_s * (t - from_s);
                tilt_state(base, *pivot_m, *axis, theta, *rate_rad_s)
            }
        }
    }
}

/// The placement turned by `theta` (rad) about `pivot` and `axis`, turning at `rate`.
fn tilt_state(
    placement: &Pose,
    pivot: Vec3,
    axis: Vec3,
    theta: f64,
    rate: f64,
) -> (Pose, RigidVelocity) {
    let turn = Quat::from_axis_angle(axis, theta as Real);
    let position_m = pivot + turn * (placement.position_m - pivot);
    let angular = axis * rate as Real;
    let pose = Pose {
        position_m,
        orientation: (turn * placement.orientation).normalize(),
    };
    let velocity = RigidVelocity {
        linear_m_s: angular.cross(position_m - pivot),
        angular_rad_s: angular,
    };
    (pose, velocity)
}

/// The segment of `times` holding `t` and the parameter u ∈ [0, 1] in it, or `None`
/// before the first or after the last time.
fn segment(times: impl Fn(usize) -> f64, n: usize, t: f64) -> Option<(usize, f64, f64)> {
    if n < 2 || t <= times(0) || t >= times(n - 1) {
        return None;
    }
    // Keys are few: a linear scan is as fast as a search.
    let k = (0..n - 1).find(|&k| t < times(k + 1)).unwrap_or(n - 2);
    let span = times(k + 1) - times(k);
    Some((k, (t - times(k)) / span, span))
}

/// The angle (rad) and rate (rad/s) at `t` by the monotone cubic through `keys`.
fn angle_at(keys: &[AngleKey], t: f64) -> (f64, f64) {
    let n = keys.len();
    let Some(first) = keys.first() else {
        return (0.0, 0.0);
    };
    let Some((k, u, span)) = segment(|i| keys[i].time_s, n, t) else {
        let key = if t <= first.time_s {
            first
        } else {
            &keys[n - 1]
        };
        return (key.angle_deg.to_radians(), 0.0);
    };
    let slope = |i: usize| {
        (keys[i + 1].angle_deg - keys[i].angle_deg) / (keys[i + 1].time_s - keys[i].time_s)
    };
    let tangent = |i: usize| {
        if i == 0 || i == n - 1 {
            0.0
        } else {
            monotone_tangent(slope(i - 1), slope(i))
        }
    };
    let (y0, y1) = (keys[k].angle_deg, keys[k + 1].angle_deg);
    let (m0, m1) = (tangent(k) * span, tangent(k + 1) * span);
    let (value, derivative) = hermite(y0, y1, m0, m1, u);
    (value.to_radians(), (derivative / span).to_radians())
}

/// Fritsch–Carlson's tangent at a key between slopes `a` and `b` (per second): their
/// harmonic mean where they agree in sign, zero where the curve stops or turns, so
/// that no segment overshoots its keys.
fn monotone_tangent(a: f64, b: f64) -> f64 {
    if a * b <= 0.0 {
        0.0
    } else {
        2.0 * a * b / (a + b)
    }
}

/// The cubic Hermite through (0, y0) and (1, y1) with tangents m0, m1 (per unit u):
/// its value and derivative d/du at u.
fn hermite(y0: f64, y1: f64, m0: f64, m1: f64, u: f64) -> (f64, f64) {
    let (u2, u3) = (u * u, u * u * u);
    let value = (2.0 * u3 - 3.0 * u2 + 1.0) * y0
        + (u3 - 2.0 * u2 + u) * m0
        + (-2.0 * u3 + 3.0 * u2) * y1
        + (u3 - u2) * m1;
    let derivative = (6.0 * u2 - 6.0 * u) * y0
        + (3.0 * u2 - 4.0 * u + 1.0) * m0
        + (-6.0 * u2 + 6.0 * u) * y1
        + (3.0 * u2 - 2.0 * u) * m1;
    (value, derivative)
}

/// Pose and velocity between keyframes.
fn keyframe_state(keys: &[Keyframe], t: f64) -> (Pose, RigidVelocity) {
    let n = keys.len();
    let Some(first) = keys.first() else {
        return (Pose::IDENTITY, RigidVelocity::ZERO);
    };
    let Some((k, u, span)) = segment(|i| keys[i].time_s, n, t) else {
        let key = if t <= first.time_s {
            first
        } else {
            &keys[n - 1]
        };
        return (key.pose, RigidVelocity::ZERO);
    };
    let p = |i: usize| keys[i].pose.position_m.as_dvec3();
    let time = |i: usize| keys[i].time_s;
    // Monotone tangents per coordinate (per second), zero at the ends.
    let tangent = |i: usize| {
        if i == 0 || i == n - 1 {
            return glam::DVec3::ZERO;
        }
        let before = (p(i) - p(i - 1)) / (time(i) - time(i - 1));
        let after = (p(i + 1) - p(i)) / (time(i + 1) - time(i));
        glam::DVec3::new(
            monotone_tangent(before.x, after.x),
            monotone_tangent(before.y, after.y),
            monotone_tangent(before.z, after.z),
        )
    };
    let (m0, m1) = (tangent(k) * span, tangent(k + 1) * span);
    let mut position = glam::DVec3::ZERO;
    let mut velocity = glam::DVec3::ZERO;
    for axis in 0..3 {
        let (v, d) = hermite(p(k)[axis], p(k + 1)[axis], m0[axis], m1[axis], u);
        position[axis] = v;
        velocity[axis] = d / span;
    }
    // Orientation: slerp with the eased parameter; q(s) = q0 · exp(s log(q0⁻¹ q1)).
    let (q0, mut q1) = (keys[k].pose.orientation, keys[k + 1].pose.orientation);
    if q0.dot(q1) < 0.0 {
        q1 = -q1; // the short way round
    }
    let relative = (q0.conjugate() * q1).normalize();
    let (axis_local, angle) = relative.to_axis_angle();
    let s = u * u * (3.0 - 2.0 * u);
    let ds_dt = 6.0 * u * (1.0 - u) / span;
    let orientation = (q0 * Quat::from_axis_angle(axis_local, angle * s as Real)).normalize();
    // The rotation axis is fixed in the body along the segment: ω = q0 · axis · θ ṡ.
    let angular = if angle.abs() > 0.0 {
        q0 * axis_local * (angle as f64 * ds_dt) as Real
    } else {
        Vec3::ZERO
    };
    (
        Pose {
            position_m: position.as_vec3(),
            orientation,
        },
        RigidVelocity {
            linear_m_s: velocity.as_vec3(),
            angular_rad_s: angular,
        },
    )
}

/// A rotation from Euler angles in degrees: about the world's x, then y, then z axes.
pub fn euler_deg(angles: [Real; 3]) -> Quat {
    let [x, y, z] = angles.map(Real::to_radians);
    Quat::from_rotation_z(z) * Quat::from_rotation_y(y) * Quat::from_rotation_x(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The velocity a motion reports against central differences of its poses.
    fn check_velocities(motion: &Motion, placement: &Pose, times: &[f64]) {
        let h = 1e-4;
        for &t in times {
            let (a, b) = (
                motion.pose_at(placement, t - h),
                motion.pose_at(placement, t + h),
            );
            let v = motion.velocity_at(placement, t);
            let fd = (b.position_m - a.position_m) / (2.0 * h) as Real;
            assert!(
                (fd - v.linear_m_s).length() < 2e-3,
                "t = {t}: linear {} vs differences {fd}",
                v.linear_m_s
            );
            let dq = (b.orientation * a.orientation.conjugate()).normalize();
            let w_fd = dq.to_scaled_axis() / (2.0 * h) as Real;
            assert!(
                (w_fd - v.angular_rad_s).length() < 2e-3,
                "t = {t}: angular {} vs differences {w_fd}",
                v.angular_rad_s
            );
            // The material point velocity of a point off the origin, too.
            let local = Vec3::new(0.1, -0.05, 0.2);
            let pa = a.to_world(local);
            let pb = b.to_world(local);
            let here = motion.pose_at(placement, t).to_world(local);
            let fd = (pb - pa) / (2.0 * h) as Real;
            let v_point = v.at(&motion.pose_at(placement, t), here);
            assert!(
                (fd - v_point).length() < 2e-3,
                "t = {t}: point {v_point} vs {fd}"
            );
        }
    }

    #[test]
    fn tilt_velocities_are_the_derivatives_of_its_poses() {
        let motion = Motion::Tilt {
            pivot_m: Vec3::new(0.1, 0.0, 0.3),
            axis: Vec3::Y,
            angles: vec![
                AngleKey {
                    time_s: 0.0,
                    angle_deg: 0.0,
                },
                AngleKey {
                    time_s: 1.0,
                    angle_deg: 60.0,
                },
                AngleKey {
                    time_s: 1.5,
                    angle_deg: 95.0,
                },
                AngleKey {
                    time_s: 3.0,
                    angle_deg: 0.0,
                },
            ],
        };
        let placement = Pose::at(Vec3::new(0.3, 0.0, 0.1));
        check_velocities(&motion, &placement, &[0.3, 0.99, 1.2, 2.0, 2.9]);
        // Keys are met and not overshot.
        let (theta, _) = motion.tilt_at(1.5).unwrap();
        assert!((theta.to_degrees() - 95.0).abs() < 1e-9);
        for k in 0..300 {
            let (theta, _) = motion.tilt_at(k as f64 * 0.01).unwrap();
            assert!(theta.to_degrees() <= 95.0 + 1e-9 && theta >= -1e-12);
        }
        // The pivot does not move.
        let pose = motion.pose_at(&placement, 1.2);
        let pivot_local = placement.to_local(Vec3::new(0.1, 0.0, 0.3));
        assert!((pose.to_world(pivot_local) - Vec3::new(0.1, 0.0, 0.3)).length() < 1e-6);
    }

    #[test]
    fn keyframe_velocities_are_the_derivatives_of_their_poses() {
        let key = |t: f64, p: [Real; 3], e: [Real; 3]| Keyframe {
            time_s: t,
            pose: Pose {
                position_m: Vec3::from(p),
                orientation: euler_deg(e),
            },
        };
        let motion = Motion::Keyframes {
            keys: vec![
                key(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
                key(1.0, [0.2, 0.0, 0.1], [0.0, 30.0, 0.0]),
                key(2.0, [0.3, 0.1, 0.1], [10.0, 90.0, 20.0]),
            ],
        };
        check_velocities(&motion, &Pose::IDENTITY, &[0.2, 0.5, 1.0, 1.3, 1.8]);
        let end = motion.pose_at(&Pose::IDENTITY, 5.0);
        assert_eq!(end.position_m, Vec3::new(0.3, 0.1, 0.1));
        assert!(motion.velocity_at(&Pose::IDENTITY, 5.0).is_zero());
    }

    /// A pose held between two keys holds, and no coordinate passes its keys: found in
    /// review, a cup held at z = 0 from 0 to 1 s before a lift to 0.6 m sank to −7.4 cm
    /// with Catmull–Rom tangents.
    #[test]
    fn keyframes_hold_a_held_pose_and_never_overshoot() {
        let key = |t: f64, z: Real| Keyframe {
            time_s: t,
            pose: Pose::at(Vec3::new(0.0, 0.0, z)),
        };
        let motion = Motion::Keyframes {
            keys: vec![key(0.0, 0.0), key(1.0, 0.0), key(1.2, 0.6), key(2.0, 0.1)],
        };
        check_velocities(&motion, &Pose::IDENTITY, &[0.5, 1.1, 1.5, 1.9]);
        for k in 0..=200 {
            let t = k as f64 * 0.01;
            let z = motion.pose_at(&Pose::IDENTITY, t).position_m.z;
            if t <= 1.0 {
                assert_eq!(z, 0.0, "t = {t}: the hold moved to {z}");
            }
            assert!((0.0..=0.6).contains(&z), "t = {t}: z = {z} past the keys");
        }
    }

    #[test]
    fn controlled_motion_moves_with_the_velocity_it_was_given() {
        let motion = Motion::Controlled {
            from_s: 1.0,
            pose: Pose::at(Vec3::new(0.0, 0.0, 0.5)),
            velocity: RigidVelocity {
                linear_m_s: Vec3::new(0.1, 0.0, 0.0),
                angular_rad_s: Vec3::new(0.0, 0.5, 0.0),
            },
        };
        check_velocities(&motion, &Pose::IDENTITY, &[1.2, 2.0]);
        let p = motion.pose_at(&Pose::IDENTITY, 3.0);
        assert!((p.position_m - Vec3::new(0.2, 0.0, 0.5)).length() < 1e-6);
        let tilt = Motion::ControlledTilt {
            base: Pose::at(Vec3::new(0.0, 0.1, 0.2)),
            pivot_m: Vec3::ZERO,
            axis: Vec3::X,
            from_s: 0.0,
            angle_rad: 0.2,
            rate_rad_s: -0.4,
        };
        check_velocities(&tilt, &Pose::at(Vec3::new(0.0, 0.1, 0.2)), &[0.5, 1.0]);
    }

    #[test]
    fn euler_angles_turn_about_world_axes_in_order() {
        let q = euler_deg([90.0, 0.0, 90.0]);
        // x first: y → z; then z: x → y. So y ends on z, and x on y.
        assert!((q * Vec3::Y - Vec3::Z).length() < 1e-6);
        assert!((q * Vec3::X - Vec3::Y).length() < 1e-6);
    }
}
