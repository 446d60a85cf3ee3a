//! Checks for scenes built in code: a [`Scene`] is written back as the scene file it
//! stands for and checked by the same code as a file, so that every value gets the same
//! bounds and the same messages (`<scene built in code>: field `vessel.radius_m`: …`).

use super::raw::{RawColour, RawDomain, RawLiquid, RawScene, RawSource, RawVessel};
use super::solids::{DOMAIN_NAMES, RawKey, RawMotion, RawSolid};
use super::{Overrides, Scene, ShapeSpec, SolidSpec, Source};
use crate::solid::Motion;
use crate::vessel::VesselShape;
use crate::{Error, Result};

/// The name errors give to a scene that was not read from a file.
pub const BUILT_IN_CODE: &str = "<scene built in code>";

/// The scene file `scene` stands for; an error for what a file cannot say.
type Preloaded = Vec<(String, std::sync::Arc<crate::solid::MeshSolid>)>;

fn raw_of(scene: &Scene) -> Result<(RawScene, Preloaded)> {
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
    let mut solid = Vec::new();
    let mut vessel = None;
    let mut preloaded = Vec::new();
    for spec in &scene.solids {
        if DOMAIN_NAMES.contains(&spec.name.as_str()) && spec.shape == ShapeSpec::Plane {
            continue; // made again from the domain
        }
        // The paper's vessel goes back into its `[vessel]` table.
        let upright =
            spec.motion == Motion::Static && spec.placement.orientation == glam::Quat::IDENTITY;
        if let (ShapeSpec::Vessel(v), "vessel", true, None) =
            (&spec.shape, spec.name.as_str(), upright, &vessel)
        {
            let r = raw_solid(spec, &mut preloaded)?;
            vessel = Some(RawVessel {
                shape: r.shape,
                radius_m: r.radius_m,
                height_m: r.height_m,
                width_m: r.width_m,
                bottom_width_m: r.bottom_width_m,
                top_width_m: r.top_width_m,
                wall_thickness_m: Some(v.wall_thickness_m),
                position_m: Some(spec.placement.position_m.to_array()),
                fixed_particle_spacing_m: Some(scene.fixed_particles.spacing_m),
                fixed_particle_radius_m: Some(scene.fixed_particles.radius_m),
            });
            continue;
        }
        solid.push(raw_solid(spec, &mut preloaded)?);
    }
    // Without a `[vessel]` table the scene's lining is the scaled default; one set in
    // code goes to each lined solid that has none of its own.
    let scaled = super::FixedParticles::scaled_to(scene.liquid.params.particle_radius_m());
    if vessel.is_none() && scene.fixed_particles != scaled {
        for r in solid
            .iter_mut()
            .filter(|r| r.shape.as_deref() != Some("plane"))
        {
            r.fixed_particle_spacing_m
                .get_or_insert(scene.fixed_particles.spacing_m);
            r.fixed_particle_radius_m
                .get_or_insert(scene.fixed_particles.radius_m);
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
            Source::Fill { ref solid, count } => RawSource::Fill {
                solid: solid.clone(),
                volume_m3: Some(
                    count as f64 * (scene.liquid.params.rest_spacing_m() as f64).powi(3),
                ),
                volume_ml: None,
                level_m: None,
            },
        })
        .collect();
    // A file's domain is centred on the solids and stands on the lowest one.
    let mut around = crate::math::Aabb::EMPTY;
    for spec in &scene.solids {
        if let Ok(built) = spec.build()
            && let Some(b) = super::solids::swept_bounds(&built, scene.duration_s)
            && built.container
        {
            around = around.union(b);
        }
    }
    let b = scene.domain.bounds;
    let axis = around.center();
    let half = b.max.x - axis.x;
    let tol = 1e-4 * half.abs().max(1.0);
    let centred = [axis.x - b.min.x, b.max.y - axis.y, axis.y - b.min.y]
        .iter()
        .all(|h| (h - half).abs() <= tol);
    if !(centred && (b.min.z - around.min.z).abs() <= tol) {
        return Err(err(
            "domain",
            "expected a box centred on the containers (equal half-widths in x and y) with its floor where the lowest stands",
        ));
    }
    Ok((
        RawScene {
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
            vessel,
            solid,
            source,
            domain: RawDomain {
                half_width_m: Some(half),
                height_m: Some(b.max.z - b.min.z),
            },
            camera: scene.camera,
        },
        preloaded,
    ))
}

/// The `[[solid]]` table `spec` stands for; its mesh (if any) is kept in `preloaded`.
fn raw_solid(
    spec: &SolidSpec,
    preloaded: &mut Vec<(String, std::sync::Arc<crate::solid::MeshSolid>)>,
) -> Result<RawSolid> {
    let p = spec.placement;
    let (axis, angle) = p.orientation.to_axis_angle();
    let keyframed = matches!(spec.motion, Motion::Keyframes { .. });
    let mut raw = RawSolid {
        name: Some(spec.name.clone()),
        container: Some(spec.container),
        position_m: (!keyframed).then(|| p.position_m.to_array()),
        axis_angle_deg: (!keyframed && angle != 0.0)
            .then(|| [axis.x, axis.y, axis.z, angle.to_degrees()]),
        motion: Some(raw_motion(&spec.motion)?),
        fixed_particle_spacing_m: spec.lining.map(|l| l.spacing_m),
        fixed_particle_radius_m: spec.lining.map(|l| l.radius_m),
        ..Default::default()
    };
    match &spec.shape {
        ShapeSpec::Plane => raw.shape = Some("plane".into()),
        ShapeSpec::Mesh(m) => {
            raw.shape = Some("mesh".into());
            raw.file = Some(m.resolved.clone());
            raw.scale = Some(m.scale);
            raw.offset_m = Some(m.offset_m.to_array());
            if let Some(mesh) = &m.mesh {
                preloaded.push((m.resolved.clone(), mesh.clone()));
            }
        }
        ShapeSpec::Vessel(v) => {
            raw.shape = Some(v.shape.name().to_string());
            raw.wall_thickness_m = Some(v.wall_thickness_m);
            match v.shape {
                VesselShape::Glass { radius_m, height_m } => {
                    raw.radius_m = Some(radius_m);
                    raw.height_m = Some(height_m);
                }
                VesselShape::Bowl { radius_m } => raw.radius_m = Some(radius_m),
                VesselShape::Cube { width_m, height_m } => {
                    raw.width_m = Some(width_m);
                    raw.height_m = Some(height_m);
                }
                VesselShape::Trapezoid {
                    bottom_width_m,
                    top_width_m,
                    height_m,
                } => {
                    raw.bottom_width_m = Some(bottom_width_m);
                    raw.top_width_m = Some(top_width_m);
                    raw.height_m = Some(height_m);
                }
            }
        }
    }
    Ok(raw)
}

/// The `[solid.motion]` table `motion` stands for.
fn raw_motion(motion: &Motion) -> Result<RawMotion> {
    let err = |m: &str| Error::invalid(BUILT_IN_CODE, "solid.motion", m);
    Ok(match motion {
        Motion::Static => RawMotion {
            kind: Some("static".into()),
            ..Default::default()
        },
        Motion::Tilt {
            pivot_m,
            axis,
            angles,
        } => RawMotion {
            kind: Some("tilt".into()),
            pivot_m: Some(pivot_m.to_array()),
            axis: Some(axis.to_array()),
            angles_deg: Some(angles.iter().map(|a| [a.time_s, a.angle_deg]).collect()),
            ..Default::default()
        },
        Motion::Keyframes { keys } => RawMotion {
            kind: Some("keyframes".into()),
            keys: Some(
                keys.iter()
                    .map(|k| {
                        let (axis, angle) = k.pose.orientation.to_axis_angle();
                        RawKey {
                            time_s: Some(k.time_s),
                            position_m: Some(k.pose.position_m.to_array()),
                            euler_deg: None,
                            axis_angle_deg: (angle != 0.0)
                                .then(|| [axis.x, axis.y, axis.z, angle.to_degrees()]),
                        }
                    })
                    .collect(),
            ),
            ..Default::default()
        },
        Motion::Controlled { .. } | Motion::ControlledTilt { .. } => {
            return Err(err("a motion set by a controller is not part of a scene"));
        }
    })
}

impl Scene {
    /// Checks every value of a scene built (or changed) in code with the checks a scene
    /// file gets, naming the field that is wrong; [`crate::simulation::Simulation::new`]
    /// calls it, so no unchecked scene runs.
    ///
    /// ```
    /// use pour_sph::scene::{Overrides, Scene};
    /// use pour_sph::scene::ShapeSpec;
    /// use pour_sph::vessel::VesselShape;
    ///
    /// let mut scene = Scene::built_in("cube", &Overrides::default())?;
    /// assert!(scene.validate().is_ok());
    /// if let ShapeSpec::Vessel(v) = &mut scene.solids[0].shape {
    ///     v.shape = VesselShape::Cube { width_m: -0.5, height_m: 0.3 };
    /// }
    /// let e = scene.validate().unwrap_err().to_string();
    /// assert!(e.contains("vessel.width_m"), "{e}");
    /// # Ok::<(), pour_sph::Error>(())
    /// ```
    pub fn validate(&self) -> Result<()> {
        let (raw, preloaded) = raw_of(self)?;
        super::validate::resolve_with(raw, BUILT_IN_CODE, None, &preloaded, &Overrides::default())
            .map(|_| ())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn every_built_in_scene_passes_and_round_trips_unchanged() {
        for preset in crate::preset::Preset::ALL {
            for name in crate::scene::PAPER_SCENES {
                let o = Overrides {
                    preset: Some(preset),
                    ..Default::default()
                };
                let scene = Scene::built_in(name, &o).unwrap();
                scene.validate().unwrap();
                let (raw, preloaded) = raw_of(&scene).unwrap();
                let back = super::super::validate::resolve_with(
                    raw,
                    "x",
                    None,
                    &preloaded,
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
                Box::new(|s| {
                    if let crate::scene::ShapeSpec::Vessel(v) = &mut s.solids[0].shape {
                        v.wall_thickness_m = 0.0;
                    }
                }),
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
