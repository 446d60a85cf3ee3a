//! Checks for scenes built in code: a [`Scene`] is written back as the scene file it
//! stands for and checked by the same code as a file, so that every value gets the same
//! bounds and the same messages (`<scene built in code>: field `vessel.radius_m`: …`).

use super::raw::{RawColour, RawDomain, RawLiquid, RawScene, RawSource, RawVessel};
use super::{Overrides, Scene, Source};
use crate::vessel::VesselShape;
use crate::{Error, Result};

/// The name errors give to a scene that was not read from a file.
pub const BUILT_IN_CODE: &str = "<scene built in code>";

/// The scene file `scene` stands for; an error for what a file cannot say.
fn raw_of(scene: &Scene) -> Result<RawScene> {
    let err = |field: &str, message: &str| Error::invalid(BUILT_IN_CODE, field, message);
    let params = toml::Table::try_from(scene.liquid.params)
        .map_err(|e| err("liquid.params", &format!("cannot be written as TOML: {e}")))?;
    let same_kind = std::mem::discriminant(&scene.liquid.params)
        == std::mem::discriminant(&scene.liquid.preset.defaults());
    if !same_kind {
        return Err(err(
            "liquid.params",
            &format!(
                "the parameters are not those of the `{}` preset's model",
                scene.liquid.preset.name()
            ),
        ));
    }
    let colour = match scene.liquid.colour_name.as_str() {
        "water" | "red-wine" => RawColour::Named(scene.liquid.colour_name.clone()),
        _ => RawColour::Rgb(scene.liquid.colour_rgb),
    };
    let v = &scene.vessel;
    let mut vessel = RawVessel {
        shape: Some(v.shape.name().to_string()),
        wall_thickness_m: Some(v.wall_thickness_m),
        position_m: Some(v.position_m.to_array()),
        fixed_particle_spacing_m: Some(scene.fixed_particles.spacing_m),
        fixed_particle_radius_m: Some(scene.fixed_particles.radius_m),
        ..Default::default()
    };
    match v.shape {
        VesselShape::Glass { radius_m, height_m } => {
            vessel.radius_m = Some(radius_m);
            vessel.height_m = Some(height_m);
        }
        VesselShape::Bowl { radius_m } => vessel.radius_m = Some(radius_m),
        VesselShape::Cube { width_m, height_m } => {
            vessel.width_m = Some(width_m);
            vessel.height_m = Some(height_m);
        }
        VesselShape::Trapezoid {
            bottom_width_m,
            top_width_m,
            height_m,
        } => {
            vessel.bottom_width_m = Some(bottom_width_m);
            vessel.top_width_m = Some(top_width_m);
            vessel.height_m = Some(height_m);
        }
    }
    let source = scene
        .sources
        .iter()
        .map(|s| match *s {
            Source::Block {
                center_m,
                count,
                spacing_m,
                velocity_m_s,
            } => RawSource::Block {
                center_m: center_m.to_array(),
                count: Some(count),
                spacing_m: Some(spacing_m),
                velocity_m_s: Some(velocity_m_s.to_array()),
            },
            Source::Stream(spec) => RawSource::Stream {
                position_m: spec.position_m.to_array(),
                direction: Some(spec.direction.to_array()),
                speed_m_s: spec.speed_m_s,
                radius_m: spec.radius_m,
                rate_per_s: spec.rate_per_s,
                start_s: Some(spec.start_s),
                count: Some(spec.count),
            },
        })
        .collect();
    // A file's domain is centred on the vessel's axis and stands on its floor.
    let b = scene.domain.bounds;
    let axis = v.position_m;
    let half = b.max.x - axis.x;
    let tol = 1e-4 * half.abs().max(1.0);
    let centred = [axis.x - b.min.x, b.max.y - axis.y, axis.y - b.min.y]
        .iter()
        .all(|h| (h - half).abs() <= tol);
    if !(centred && (b.min.z - v.outer_bottom_z()).abs() <= tol) {
        return Err(err(
            "domain",
            "expected a box centred on the vessel's axis (equal half-widths in x and y) with its floor where the vessel stands",
        ));
    }
    Ok(RawScene {
        name: Some(scene.name.clone()),
        description: Some(scene.description.clone()),
        duration_s: Some(scene.duration_s),
        fps: Some(scene.fps),
        neighbors: Some(scene.neighbors),
        time_step_s: scene.time_step_s,
        liquid: RawLiquid {
            preset: Some(scene.liquid.preset),
            colour: Some(colour),
            params: Some(params),
        },
        vessel: Some(vessel),
        source,
        domain: RawDomain {
            half_width_m: Some(half),
            height_m: Some(b.max.z - b.min.z),
        },
        camera: scene.camera,
    })
}

impl Scene {
    /// Checks every value of a scene built (or changed) in code with the checks a scene
    /// file gets, naming the field that is wrong; [`crate::simulation::Simulation::new`]
    /// calls it, so no unchecked scene runs.
    ///
    /// ```
    /// use pour_sph::scene::{Overrides, Scene};
    /// use pour_sph::vessel::VesselShape;
    ///
    /// let mut scene = Scene::built_in("cube", &Overrides::default())?;
    /// assert!(scene.validate().is_ok());
    /// scene.vessel.shape = VesselShape::Cube { width_m: -0.5, height_m: 0.3 };
    /// let e = scene.validate().unwrap_err().to_string();
    /// assert!(e.contains("vessel.width_m"), "{e}");
    /// # Ok::<(), pour_sph::Error>(())
    /// ```
    pub fn validate(&self) -> Result<()> {
        let raw = raw_of(self)?;
        super::validate::resolve(raw, BUILT_IN_CODE, &Overrides::default()).map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;
    use crate::scene::BUILT_IN;

    #[test]
    fn every_built_in_scene_passes_and_round_trips_unchanged() {
        for preset in crate::preset::Preset::ALL {
            for (name, _) in BUILT_IN {
                let o = Overrides {
                    preset: Some(preset),
                    ..Default::default()
                };
                let scene = Scene::built_in(name, &o).unwrap();
                scene.validate().unwrap();
                let back = super::super::validate::resolve(
                    raw_of(&scene).unwrap(),
                    "x",
                    &Overrides::default(),
                )
                .unwrap();
                assert_eq!(back, scene, "{name} {preset:?}");
            }
        }
    }

    #[test]
    fn values_changed_in_code_are_checked_and_named() {
        let base = Scene::built_in("glass", &Overrides::default()).unwrap();
        type Change = Box<dyn Fn(&mut Scene)>;
        let cases: Vec<(&str, Change)> = vec![
            ("duration_s", Box::new(|s| s.duration_s = -1.0)),
            ("fps", Box::new(|s| s.fps = f64::NAN)),
            (
                "vessel.wall_thickness_m",
                Box::new(|s| s.vessel.wall_thickness_m = 0.0),
            ),
            (
                "source[0].speed_m_s",
                Box::new(|s| {
                    if let Source::Stream(spec) = &mut s.sources[0] {
                        spec.speed_m_s = 0.0;
                    }
                }),
            ),
            ("domain", Box::new(|s| s.domain.bounds.min.x -= 0.3)),
            ("name", Box::new(|s| s.name = "../x".into())),
            (
                "liquid.params",
                Box::new(|s| {
                    s.liquid.params = crate::preset::Preset::Water.defaults();
                }),
            ),
            (
                "source[0].position_m",
                Box::new(|s| {
                    if let Source::Stream(spec) = &mut s.sources[0] {
                        spec.position_m = Vec3::new(f32::INFINITY, 0.0, 0.0);
                    }
                }),
            ),
        ];
        for (field, change) in cases {
            let mut s = base.clone();
            change(&mut s);
            let e = s.validate().expect_err(field).to_string();
            assert!(
                e.contains(BUILT_IN_CODE) && e.contains(field),
                "{field}: {e}"
            );
        }
    }
}
