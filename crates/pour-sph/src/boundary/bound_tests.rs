//! The quick test of [`crate::solid::MaterialBound`] changes nothing: the penalty
//! response, the guard and the density maps give the same bits with each solid's
//! bound as with none, for solids of every shape in any pose and points near and far.

use super::koschier2017::DensityMaps;
use super::{FluidBoundary, PenaltyBoundary, confine};
use crate::kernel::CubicSpline;
use crate::math::{Real, Vec3};
use crate::scene::Scene;
use crate::solid::{MaterialBound, Pose, RigidVelocity, Solid, SolidState};
use glam::Quat;
use proptest::prelude::*;
use std::sync::OnceLock;

/// A glass, a bowl, a cube, a trapezoid, the mesh cup and a floor, with the domain's
/// planes, and their linings.
fn world() -> &'static (Scene, Vec<Solid>) {
    static WORLD: OnceLock<(Scene, Vec<Solid>)> = OnceLock::new();
    WORLD.get_or_init(|| {
        let text = r#"
name = "bounds"
duration_s = 0.1
[liquid]
preset = "water"
[[solid]]
name = "glass"
shape = "glass"
radius_m = 0.04
height_m = 0.1
wall_thickness_m = 0.005
[[solid]]
name = "bowl"
shape = "bowl"
radius_m = 0.05
wall_thickness_m = 0.005
position_m = [0.15, 0.0, 0.0]
[[solid]]
name = "cube"
shape = "cube"
width_m = 0.08
height_m = 0.06
wall_thickness_m = 0.005
position_m = [-0.15, 0.0, 0.0]
[[solid]]
name = "trapezoid"
shape = "trapezoid"
bottom_width_m = 0.05
top_width_m = 0.09
height_m = 0.07
wall_thickness_m = 0.005
position_m = [0.0, 0.15, 0.0]
[[solid]]
name = "cup"
shape = "mesh"
file = "meshes/cup.obj"
position_m = [0.0, -0.15, 0.0]
[[source]]
kind = "fill"
solid = "glass"
volume_ml = 50
[domain]
half_width_m = 0.3
height_m = 0.3
"#;
        let scene = Scene::from_toml(text, "<bounds>", &Default::default()).expect("scene");
        let solids = scene.build_solids().expect("solids");
        (scene, solids)
    })
}

/// Each solid's state at a pose turned by `turn` about its placement and moved by
/// `shift`, moving at `velocity`; with their bounds or with none.
fn states(
    solids: &[Solid],
    turn: Quat,
    shift: Vec3,
    velocity: RigidVelocity,
) -> [Vec<SolidState>; 2] {
    let with: Vec<SolidState> = solids
        .iter()
        .map(|s| {
            let pose = Pose {
                position_m: s.placement.position_m + shift,
                orientation: turn * s.placement.orientation,
            };
            SolidState::new(&s.shape, pose, velocity)
        })
        .collect();
    let without = with
        .iter()
        .map(|s| SolidState {
            bound: MaterialBound::Everywhere,
            ..*s
        })
        .collect();
    [with, without]
}

fn bits(v: Vec3) -> [u32; 3] {
    v.to_array().map(Real::to_bits)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]

    #[test]
    fn the_quick_test_changes_no_wall_response(
        axis in (-1.0f32..1.0, -1.0f32..1.0, 0.2f32..1.0),
        angle in -1.6f32..1.6,
        shift in (-0.02f32..0.02, -0.02f32..0.02, 0.0f32..0.05),
        spin in -2.0f32..2.0,
        points in prop::collection::vec((-0.25f32..0.25, -0.25f32..0.25, -0.05f32..0.2), 200),
    ) {
        let (scene, solids) = world();
        let turn = Quat::from_axis_angle(Vec3::from(axis).normalize(), angle);
        let velocity = RigidVelocity {
            linear_m_s: Vec3::new(0.1, -0.2, 0.05),
            angular_rad_s: Vec3::new(0.0, spin, 0.0),
        };
        let [with, without] = states(solids, turn, Vec3::from(shift), velocity);
        let spacing = scene.liquid.params.rest_spacing_m();
        let walls = PenaltyBoundary::new(solids, &scene.linings(), 0.5 * spacing, 3.0e4, 10.0);
        let kernel = CubicSpline::new(2.0 * spacing);
        let gravity = Vec3::new(0.0, 0.0, -9.81);
        let mut maps_with = DensityMaps::new(solids, &with, &kernel, spacing, gravity);
        let mut maps_without = maps_with.clone();
        maps_with.set_states(&with);
        maps_without.set_states(&without);
        let v = Vec3::new(0.3, -0.1, -0.4);
        for &(x, y, z) in &points {
            let x = Vec3::new(x, y, z);
            let a = walls.acceleration(solids, &with, x, v);
            let b = walls.acceleration(solids, &without, x, v);
            prop_assert_eq!(bits(a), bits(b), "penalty at {:?}", x);
            prop_assert_eq!(maps_with.sample(x), maps_without.sample(x), "maps at {:?}", x);
            let x_prev = x + Vec3::new(0.0, 0.0, 0.004);
            let (mut x1, mut v1, mut x2, mut v2) = (x, v, x, v);
            let acted1 = confine(solids, &with, x_prev, &mut x1, &mut v1);
            let acted2 = confine(solids, &without, x_prev, &mut x2, &mut v2);
            prop_assert_eq!(acted1, acted2);
            prop_assert_eq!((bits(x1), bits(v1)), (bits(x2), bits(v2)), "guard at {:?}", x);
        }
    }
}
