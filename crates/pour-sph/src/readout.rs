//! Read-outs of a pour: how much liquid each container holds, how high it stands, and
//! how much was spilled, from the particles at one moment.
//!
//! A particle is *held* by a container when the container's shape holds it, in the
//! container's own frame at its pose ([`crate::solid::Shape::holds`]): for one of the
//! paper's vessels, in the cavity below the rim; for a mesh container, inside the convex
//! hull of its mesh and outside its material (so a bottle holds what is in its body and
//! neck, and a cup what is below the plane of its rim, however they are turned). A
//! particle in more than one (a cup standing in a bowl) is held by the smallest. One
//! held by none is *in the air* while it is above the rim of the highest container at
//! rest (a stream on its way from a bottle into a glass, a splash), and *spilled* once
//! it is at or below it (on the floor, on the outside of a wall); with no container at
//! rest, every container counts. Volumes are N·m/ρ0: the volume the particles fill at
//! rest density, so they add up exactly (held + in the air + spilled = total, in
//! particles and in m³). The fill height is the level that volume reaches in the cavity
//! upright and at rest, from the cavity's geometry, above the container's inner bottom:
//! a measure that does not depend on how the surface sloshes or the container turns.

use crate::math::Vec3;
use crate::solid::{Solid, SolidState};
use serde::{Deserialize, Serialize};

/// One container's read-out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ContainerReadout {
    /// The container's name.
    pub name: String,
    /// Particles held.
    pub held_particles: usize,
    /// Volume held (m³), N·m/ρ0.
    pub held_m3: f64,
    /// Volume held (mL).
    pub held_ml: f64,
    /// Level of that volume at rest above the inner bottom (m).
    pub fill_height_m: f64,
}

/// The read-outs of one moment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Readout {
    /// Simulated time (s).
    pub time_s: f64,
    /// Each container, in the scene's order.
    pub containers: Vec<ContainerReadout>,
    /// Particles held by no container and above every rim.
    pub airborne_particles: usize,
    /// Their volume (m³).
    pub airborne_m3: f64,
    /// Particles held by no container, at or below the highest rim.
    pub spilled_particles: usize,
    /// Their volume (m³).
    pub spilled_m3: f64,
    /// Their volume (mL).
    pub spilled_ml: f64,
    /// Particles present.
    pub total_particles: usize,
    /// Their volume (m³).
    pub total_m3: f64,
}

/// The read-outs of `solids` at `states` with particles of volume `volume_each` (m³,
/// m/ρ0) at `positions`, at `time_s`.
pub fn readout(
    solids: &[Solid],
    states: &[SolidState],
    volume_each: f64,
    positions: &[Vec3],
    time_s: f64,
) -> Readout {
    let containers: Vec<(&Solid, &SolidState)> = solids
        .iter()
        .zip(states)
        .filter(|(s, _)| s.container)
        .collect();
    let resting = containers.iter().any(|(s, _)| s.motion.is_static());
    // The rim height above which liquid held by none is in the air.
    let rim = containers
        .iter()
        .filter(|(s, _)| s.motion.is_static() || !resting)
        .map(|(s, st)| st.pose.to_world(Vec3::new(0.0, 0.0, s.rim_z())).z)
        .fold(f32::NEG_INFINITY, f32::max);
    // The smallest first, so that a particle in a cup that stands in a bowl is the
    // cup's, not the bowl's (a box of the shape in its own frame for its size).
    let mut order: Vec<usize> = (0..containers.len()).collect();
    let size = |k: usize| {
        containers[k]
            .0
            .shape
            .local_bounds()
            .map_or(f32::INFINITY, |b| b.size().x * b.size().y * b.size().z)
    };
    order.sort_by(|&a, &b| size(a).total_cmp(&size(b)));
    let mut held = vec![0usize; containers.len()];
    let mut airborne = 0;
    for &x in positions {
        match order
            .iter()
            .find(|&&k| containers[k].0.holds(containers[k].1, x))
        {
            Some(&k) => held[k] += 1,
            None => airborne += (x.z > rim) as usize,
        }
    }
    let total = positions.len();
    let held_total: usize = held.iter().sum();
    let spilled = total - held_total - airborne;
    Readout {
        time_s,
        containers: containers
            .iter()
            .zip(&held)
            .map(|((s, _), &n)| {
                let held_m3 = n as f64 * volume_each;
                ContainerReadout {
                    name: s.name.clone(),
                    held_particles: n,
                    held_m3,
                    held_ml: held_m3 * 1.0e6,
                    fill_height_m: if n == 0 {
                        0.0
                    } else {
                        (s.fill_height(held_m3) - s.inner_bottom_z()) as f64
                    },
                }
            })
            .collect(),
        airborne_particles: airborne,
        airborne_m3: airborne as f64 * volume_each,
        spilled_particles: spilled,
        spilled_m3: spilled as f64 * volume_each,
        spilled_ml: spilled as f64 * volume_each * 1.0e6,
        total_particles: total,
        total_m3: total as f64 * volume_each,
    }
}

impl crate::simulation::Simulation {
    /// The read-outs now.
    pub fn readout(&self) -> Readout {
        let model = &self.scene().liquid.params;
        let volume_each = model.particle_mass_kg() as f64 / model.rest_density_kg_m3() as f64;
        readout(
            self.solids(),
            self.solid_states(),
            volume_each,
            &self.particles().position,
            self.time_s(),
        )
    }
}

impl Readout {
    /// The CSV header for read-outs of `containers`.
    pub fn csv_header(containers: &[ContainerReadout]) -> String {
        let mut h = String::from("time_s");
        for c in containers {
            let n = &c.name;
            h += &format!(",{n}_held_particles,{n}_held_m3,{n}_held_ml,{n}_fill_height_m");
        }
        h + ",airborne_particles,airborne_m3,spilled_particles,spilled_m3,spilled_ml,total_particles,total_m3"
    }

    /// This read-out as a CSV row (the columns of [`Self::csv_header`]).
    pub fn csv_row(&self) -> String {
        let mut r = format!("{}", self.time_s);
        for c in &self.containers {
            r += &format!(
                ",{},{:e},{},{}",
                c.held_particles, c.held_m3, c.held_ml, c.fill_height_m
            );
        }
        r + &format!(
            ",{},{:e},{},{:e},{},{},{:e}",
            self.airborne_particles,
            self.airborne_m3,
            self.spilled_particles,
            self.spilled_m3,
            self.spilled_ml,
            self.total_particles,
            self.total_m3
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Overrides;

    #[test]
    fn held_and_spilled_add_up_and_the_height_matches_the_geometry() {
        let scene = crate::scene::Scene::built_in("cube", &Overrides::default()).unwrap();
        let v = scene.vessel().unwrap();
        let solids = scene.build_solids().unwrap();
        let states: Vec<SolidState> = solids.iter().map(|s| s.state_at(0.0)).collect();
        let bottom = v.inner_bottom_z();
        // Four particles in the cavity, two on the floor outside, one in the air.
        let mut x: Vec<Vec3> = (0..4)
            .map(|k| Vec3::new(0.01 * k as f32, 0.0, bottom + 0.02))
            .collect();
        x.push(Vec3::new(v.outer_half_extent() + 0.1, 0.0, 0.01));
        x.push(Vec3::new(-v.outer_half_extent() - 0.1, 0.0, 0.01));
        x.push(Vec3::new(0.0, 0.0, v.rim_z() + 0.3));
        let r = readout(&solids, &states, 1e-6, &x, 1.5);
        let c = &r.containers[0];
        assert_eq!(
            (
                c.held_particles,
                r.airborne_particles,
                r.spilled_particles,
                r.total_particles
            ),
            (4, 1, 2, 7)
        );
        assert!((c.held_m3 + r.airborne_m3 + r.spilled_m3 - r.total_m3).abs() < 1e-12);
        assert!((c.held_ml - 1e6 * c.held_m3).abs() < 1e-9);
        // The cube's cavity is a box: height = volume / width².
        if let crate::vessel::VesselShape::Cube { width_m, .. } = v.shape {
            let expected = c.held_m3 / (width_m as f64).powi(2);
            assert!(
                (c.fill_height_m - expected).abs() < 1e-5 * expected.max(1e-3),
                "{}",
                c.fill_height_m
            );
        }
        let header = Readout::csv_header(&r.containers);
        assert_eq!(header.split(',').count(), r.csv_row().split(',').count());
    }

    /// A cup that stands in a larger box holds what is in it, whichever is listed
    /// first; the box holds the rest of its own cavity.
    #[test]
    fn liquid_in_a_container_inside_another_is_the_inner_ones() {
        for inner_first in [false, true] {
            let big =
                "[[solid]]\nname = \"big\"\nshape = \"cube\"\nwidth_m = 0.5\nheight_m = 0.3\n";
            let small = "[[solid]]\nname = \"small\"\nshape = \"cube\"\nwidth_m = 0.1\nheight_m = 0.1\nwall_thickness_m = 0.01\nposition_m = [0.1, 0.0, 0.03]\n";
            let solids = if inner_first {
                format!("{small}{big}")
            } else {
                format!("{big}{small}")
            };
            let text = format!(
                "{solids}[[source]]\nkind = \"block\"\ncenter_m = [-0.1, 0.0, 0.1]\ncount = 8\n"
            );
            let scene =
                crate::scene::Scene::from_toml(&text, "t.toml", &Overrides::default()).unwrap();
            let solids = scene.build_solids().unwrap();
            let states: Vec<SolidState> = solids.iter().map(|s| s.state_at(0.0)).collect();
            // Three in the small cube's cavity, two in the big one's beside it.
            let x = [
                Vec3::new(0.1, 0.0, 0.06),
                Vec3::new(0.11, 0.01, 0.07),
                Vec3::new(0.09, -0.01, 0.08),
                Vec3::new(-0.1, 0.0, 0.1),
                Vec3::new(-0.15, 0.05, 0.1),
            ];
            let r = readout(&solids, &states, 1e-6, &x, 0.0);
            let held = |name: &str| {
                r.containers
                    .iter()
                    .find(|c| c.name == name)
                    .unwrap()
                    .held_particles
            };
            assert_eq!(
                (held("small"), held("big")),
                (3, 2),
                "inner first: {inner_first}"
            );
        }
    }
}
