//! The solids of a scene: `[[solid]]` tables (and the `[vessel]` table, a solid named
//! `vessel`), checked, and the floor and side walls of the domain as plane solids.

use super::FixedParticles;
use super::de::{axis_angle_opt, exact3_opt, time_angles_opt};
use super::raw::RawVessel;
use super::validate::{Checker, resolve_lining, resolve_vessel};
use crate::boundary::Domain;
use crate::math::{Aabb, Real, Vec3};
use crate::preset::LiquidModel;
use crate::solid::motion::euler_deg;
use crate::solid::{AngleKey, Keyframe, MeshSolid, Motion, Pose, Shape, Solid, SolidMesh};
use crate::vessel::Vessel;
use crate::{Error, Result};
use glam::Quat;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The meshes built into the program, by the path the built-in scenes give.
pub const BUILT_IN_MESHES: [(&str, &[u8]); 2] = [
    (
        "meshes/bottle.obj",
        include_bytes!("../../scenes/meshes/bottle.obj"),
    ),
    (
        "meshes/cup.obj",
        include_bytes!("../../scenes/meshes/cup.obj"),
    ),
];

/// A solid as a scene holds it: everything needed to build it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolidSpec {
    /// Unique name.
    pub name: String,
    /// The shape and its dimensions.
    pub shape: ShapeSpec,
    /// Where it stands at rest.
    pub placement: Pose,
    /// How it moves.
    pub motion: Motion,
    /// Whether read-outs count what it holds.
    pub container: bool,
    /// Its own fixed-particle lining (`paper`), if it sets one; otherwise the scene's
    /// ([`crate::scene::Scene::fixed_particles`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lining: Option<FixedParticles>,
}

/// A shape with its dimensions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShapeSpec {
    /// One of the paper's vessels (its `position_m` is the local origin: zero).
    Vessel(Vessel),
    /// The half-space below the local xy-plane.
    Plane,
    /// A closed triangle mesh from a file.
    Mesh(MeshSpec),
}

/// A mesh file and how it is scaled and moved into the solid's frame.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct MeshSpec {
    /// The file (as given; relative paths are from the scene file's folder).
    pub file: String,
    /// Where it was found (absolute or built in).
    pub resolved: String,
    /// x ↦ scale·x + offset.
    pub scale: Real,
    /// x ↦ scale·x + offset (m).
    pub offset_m: Vec3,
    /// The mesh, read when the scene was.
    #[serde(skip)]
    pub mesh: Option<Arc<MeshSolid>>,
}

impl PartialEq for MeshSpec {
    fn eq(&self, other: &Self) -> bool {
        self.file == other.file && self.scale == other.scale && self.offset_m == other.offset_m
    }
}

impl SolidSpec {
    /// The shape, reading a mesh that is not loaded yet (a scene read back from JSON).
    pub fn shape(&self) -> Result<Shape> {
        Ok(match &self.shape {
            ShapeSpec::Vessel(v) => Shape::Vessel(*v),
            ShapeSpec::Plane => Shape::Plane,
            ShapeSpec::Mesh(m) => Shape::Mesh(match &m.mesh {
                Some(mesh) => mesh.clone(),
                None => Arc::new(MeshSolid::new(load_mesh(
                    &m.resolved,
                    m.scale,
                    m.offset_m,
                    "solid.file",
                )?)),
            }),
        })
    }

    /// The solid.
    pub fn build(&self) -> Result<Solid> {
        let mut solid = Solid::new(
            self.name.clone(),
            self.shape()?,
            self.placement,
            self.motion.clone(),
        );
        solid.container = self.container;
        Ok(solid)
    }
}

fn load_mesh(resolved: &str, scale: Real, offset: Vec3, field: &str) -> Result<SolidMesh> {
    if let Some(name) = resolved.strip_prefix("<built-in>/")
        && let Some((_, bytes)) = BUILT_IN_MESHES.iter().find(|(n, _)| *n == name)
    {
        let ext = name.rsplit('.').next().unwrap_or("");
        return SolidMesh::from_bytes(bytes, name, ext, scale, offset, field);
    }
    SolidMesh::from_file(Path::new(resolved), scale, offset, field)
}

/// `[[solid]]` as written.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSolid {
    /// Unique name; default `solid-K`.
    pub name: Option<String>,
    /// `glass`, `bowl`, `cube`, `trapezoid`, `plane` or `mesh`.
    pub shape: Option<String>,
    /// Vessel dimensions, as in `[vessel]`.
    pub radius_m: Option<f32>,
    /// Vessel dimensions, as in `[vessel]`.
    pub height_m: Option<f32>,
    /// Vessel dimensions, as in `[vessel]`.
    pub width_m: Option<f32>,
    /// Vessel dimensions, as in `[vessel]`.
    pub bottom_width_m: Option<f32>,
    /// Vessel dimensions, as in `[vessel]`.
    pub top_width_m: Option<f32>,
    /// Vessel wall thickness; default 0.03 m.
    pub wall_thickness_m: Option<f32>,
    /// A mesh's file (OBJ or STL), relative to the scene file.
    pub file: Option<String>,
    /// A mesh's scale; default 1.
    pub scale: Option<f32>,
    /// A mesh's offset in its frame (m); default zero.
    #[serde(default, deserialize_with = "exact3_opt")]
    pub offset_m: Option<[f32; 3]>,
    /// Where the local origin is (m); default the world origin.
    #[serde(default, deserialize_with = "exact3_opt")]
    pub position_m: Option<[f32; 3]>,
    /// Orientation as rotations about the world x, y and z axes (degrees).
    #[serde(default, deserialize_with = "exact3_opt")]
    pub euler_deg: Option<[f32; 3]>,
    /// Orientation as an axis and an angle: `[x, y, z, degrees]`.
    #[serde(default, deserialize_with = "axis_angle_opt")]
    pub axis_angle_deg: Option<[f32; 4]>,
    /// Whether read-outs count what it holds; default true except for planes.
    pub container: Option<bool>,
    /// Fixed-particle spacing of its lining (`paper`); default the scene's.
    pub fixed_particle_spacing_m: Option<f32>,
    /// Fixed-particle radius of its lining (`paper`); default the scene's.
    pub fixed_particle_radius_m: Option<f32>,
    /// How it moves; default static.
    pub motion: Option<RawMotion>,
}

/// `[solid.motion]` as written.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMotion {
    /// `static`, `keyframes` or `tilt`.
    pub kind: Option<String>,
    /// Tilt: a point on the axis (m).
    #[serde(default, deserialize_with = "exact3_opt")]
    pub pivot_m: Option<[f32; 3]>,
    /// Tilt: the axis.
    #[serde(default, deserialize_with = "exact3_opt")]
    pub axis: Option<[f32; 3]>,
    /// Tilt: `[[time_s, angle_deg], …]`.
    #[serde(default, deserialize_with = "time_angles_opt")]
    pub angles_deg: Option<Vec<[f64; 2]>>,
    /// Keyframes.
    pub keys: Option<Vec<RawKey>>,
}

/// A keyframe as written.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawKey {
    /// Time (s).
    pub time_s: Option<f64>,
    /// Position (m).
    #[serde(default, deserialize_with = "exact3_opt")]
    pub position_m: Option<[f32; 3]>,
    /// Orientation, as for a solid.
    #[serde(default, deserialize_with = "exact3_opt")]
    pub euler_deg: Option<[f32; 3]>,
    /// Orientation, as for a solid.
    #[serde(default, deserialize_with = "axis_angle_opt")]
    pub axis_angle_deg: Option<[f32; 4]>,
}

fn orientation(
    c: &Checker,
    field: &str,
    euler: Option<[f32; 3]>,
    axis_angle: Option<[f32; 4]>,
) -> Result<Quat> {
    match (euler, axis_angle) {
        (Some(_), Some(_)) => Err(c.err(
            &format!("{field}.axis_angle_deg"),
            "give the orientation once: euler_deg or axis_angle_deg, not both",
        )),
        (Some(e), None) => {
            for (k, a) in e.iter().enumerate() {
                c.range(
                    &format!("{field}.euler_deg[{k}]"),
                    *a,
                    -3600.0,
                    3600.0,
                    "degrees",
                )?;
            }
            Ok(euler_deg(e))
        }
        (None, Some([x, y, z, angle])) => {
            let axis = Vec3::new(x, y, z);
            if !axis.is_finite() || axis.length() < 1e-6 {
                return Err(c.err(
                    &format!("{field}.axis_angle_deg"),
                    "the axis [x, y, z] must be finite and not zero",
                ));
            }
            c.range(
                &format!("{field}.axis_angle_deg[3]"),
                angle,
                -3600.0,
                3600.0,
                "degrees",
            )?;
            Ok(Quat::from_axis_angle(axis.normalize(), angle.to_radians()))
        }
        (None, None) => Ok(Quat::IDENTITY),
    }
}

fn vector(c: &Checker, field: &str, v: [f32; 3]) -> Result<Vec3> {
    for (k, x) in v.iter().enumerate() {
        c.range(&format!("{field}[{k}]"), *x, -1.0e4, 1.0e4, "m")?;
    }
    Ok(Vec3::from(v))
}

fn resolve_motion(c: &Checker, field: &str, raw: Option<&RawMotion>) -> Result<Motion> {
    let Some(m) = raw else {
        return Ok(Motion::Static);
    };
    let kind = m.kind.as_deref().unwrap_or("static");
    let stray = |names: &[(&str, bool)]| -> Result<()> {
        match names.iter().find(|(_, set)| *set) {
            Some((name, _)) => Err(c.err(
                &format!("{field}.{name}"),
                format!("not a field of a {kind} motion"),
            )),
            None => Ok(()),
        }
    };
    match kind {
        "static" => {
            stray(&[
                ("pivot_m", m.pivot_m.is_some()),
                ("axis", m.axis.is_some()),
                ("angles_deg", m.angles_deg.is_some()),
                ("keys", m.keys.is_some()),
            ])?;
            Ok(Motion::Static)
        }
        "tilt" => {
            stray(&[("keys", m.keys.is_some())])?;
            let pivot = c.required(
                &format!("{field}.pivot_m"),
                m.pivot_m,
                "the pivot point [x, y, z] (m)",
            )?;
            let pivot_m = vector(c, &format!("{field}.pivot_m"), pivot)?;
            let axis = Vec3::from(m.axis.unwrap_or([0.0, 1.0, 0.0]));
            if !axis.is_finite() || axis.length() < 1e-6 {
                return Err(c.err(
                    &format!("{field}.axis"),
                    "the axis must be finite and not zero",
                ));
            }
            let raw_angles = c.required(
                &format!("{field}.angles_deg"),
                m.angles_deg.clone(),
                "[[time_s, angle_deg], …] with at least one pair",
            )?;
            let angles = keys_in_order(
                c,
                &format!("{field}.angles_deg"),
                &raw_angles,
                |k, [t, a]| {
                    c.range(
                        &format!("{field}.angles_deg[{k}][1]"),
                        *a,
                        -3600.0,
                        3600.0,
                        "degrees",
                    )?;
                    Ok((
                        *t,
                        AngleKey {
                            time_s: *t,
                            angle_deg: *a,
                        },
                    ))
                },
            )?;
            Ok(Motion::Tilt {
                pivot_m,
                axis: axis.normalize(),
                angles,
            })
        }
        "keyframes" => {
            stray(&[
                ("pivot_m", m.pivot_m.is_some()),
                ("axis", m.axis.is_some()),
                ("angles_deg", m.angles_deg.is_some()),
            ])?;
            let raw_keys = c.required(
                &format!("{field}.keys"),
                m.keys.clone(),
                "[{ time_s, position_m, euler_deg }, …] with at least one key",
            )?;
            let keys = keys_in_order(c, &format!("{field}.keys"), &raw_keys, |k, key| {
                let f = format!("{field}.keys[{k}]");
                let t = c.required(&format!("{f}.time_s"), key.time_s, "the key's time (s)")?;
                let p = c.required(
                    &format!("{f}.position_m"),
                    key.position_m,
                    "the key's position [x, y, z] (m)",
                )?;
                let pose = Pose {
                    position_m: vector(c, &format!("{f}.position_m"), p)?,
                    orientation: orientation(c, &f, key.euler_deg, key.axis_angle_deg)?,
                };
                Ok((t, Keyframe { time_s: t, pose }))
            })?;
            Ok(Motion::Keyframes { keys })
        }
        other => Err(c.err(
            &format!("{field}.kind"),
            format!("unknown motion `{other}`: expected \"static\", \"keyframes\" or \"tilt\""),
        )),
    }
}

/// Keys with finite, strictly increasing times from 0 to a day.
fn keys_in_order<R, K>(
    c: &Checker,
    field: &str,
    raw: &[R],
    mut key: impl FnMut(usize, &R) -> Result<(f64, K)>,
) -> Result<Vec<K>> {
    if raw.is_empty() {
        return Err(c.err(field, "empty: expected at least one key"));
    }
    let mut out = Vec::with_capacity(raw.len());
    let mut last = f64::NEG_INFINITY;
    for (k, r) in raw.iter().enumerate() {
        let (t, value) = key(k, r)?;
        if !t.is_finite() || !(0.0..=86_400.0).contains(&t) {
            return Err(c.err(
                &format!("{field}[{k}]"),
                format!(
                    "time {} s: expected a time from 0 to 86400 s",
                    super::user_number(t)
                ),
            ));
        }
        if t <= last {
            return Err(c.err(&format!("{field}[{k}]"), format!("time {} s is not after the previous key's {} s: keys must be in increasing time", super::user_number(t), super::user_number(last))));
        }
        last = t;
        out.push(value);
    }
    Ok(out)
}

/// The solids of `raw_solids` (and `vessel`, first, if given); `dir` is the scene file's
/// folder for relative mesh paths, `None` for built-in scenes.
pub(super) fn resolve_solids(
    c: &Checker,
    raw_solids: &[RawSolid],
    vessel: Option<&(Vessel, Pose)>,
    (params, scene_lining): (&LiquidModel, FixedParticles),
    dir: Option<&Path>,
    preloaded: &[(String, Arc<MeshSolid>)],
) -> Result<Vec<SolidSpec>> {
    let mut out = Vec::new();
    if let Some((v, placement)) = vessel {
        out.push(SolidSpec {
            name: "vessel".into(),
            shape: ShapeSpec::Vessel(*v),
            placement: *placement,
            motion: Motion::Static,
            container: true,
            lining: None,
        });
    }
    for (k, raw) in raw_solids.iter().enumerate() {
        let field = format!("solid[{k}]");
        let name = raw.name.clone().unwrap_or_else(|| format!("solid-{k}"));
        let name_ok = !name.is_empty()
            && name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || "-_".contains(ch));
        if !name_ok {
            return Err(c.err(&format!("{field}.name"), format!("`{name}`: expected letters, digits, `-` and `_` (it names files and read-out columns)")));
        }
        if out.iter().any(|s: &SolidSpec| s.name == name) || DOMAIN_NAMES.contains(&name.as_str()) {
            return Err(c.err(&format!("{field}.name"), format!("`{name}` is already the name of a solid (`vessel` and the domain's {} are taken)", DOMAIN_NAMES.join(", "))));
        }
        let kind = c.required(
            &format!("{field}.shape"),
            raw.shape.as_deref(),
            "`glass`, `bowl`, `cube`, `trapezoid`, `plane` or `mesh`",
        )?;
        let mesh_fields = [
            ("file", raw.file.is_some()),
            ("scale", raw.scale.is_some()),
            ("offset_m", raw.offset_m.is_some()),
        ];
        let vessel_fields = [
            ("radius_m", raw.radius_m.is_some()),
            ("height_m", raw.height_m.is_some()),
            ("width_m", raw.width_m.is_some()),
            ("bottom_width_m", raw.bottom_width_m.is_some()),
            ("top_width_m", raw.top_width_m.is_some()),
            ("wall_thickness_m", raw.wall_thickness_m.is_some()),
        ];
        let stray = |fields: &[(&str, bool)]| -> Result<()> {
            match fields.iter().find(|(_, set)| *set) {
                Some((n, _)) => Err(c.err(
                    &format!("{field}.{n}"),
                    format!("not a field of a {kind} solid"),
                )),
                None => Ok(()),
            }
        };
        let lining_given = (raw.fixed_particle_spacing_m, raw.fixed_particle_radius_m);
        let mut lining = None;
        let shape = match kind {
            "plane" => {
                stray(&mesh_fields)?;
                stray(&vessel_fields)?;
                // A plane responds as a plane, unlined.
                stray(&[
                    ("fixed_particle_spacing_m", lining_given.0.is_some()),
                    ("fixed_particle_radius_m", lining_given.1.is_some()),
                ])?;
                ShapeSpec::Plane
            }
            "mesh" => {
                stray(&vessel_fields)?;
                if lining_given != (None, None) {
                    lining = Some(resolve_lining(
                        c,
                        &field,
                        lining_given,
                        scene_lining,
                        params,
                    )?);
                }
                let file = c.required(
                    &format!("{field}.file"),
                    raw.file.clone(),
                    "an OBJ or STL file",
                )?;
                let scale = c.positive(
                    &format!("{field}.scale"),
                    raw.scale.unwrap_or(1.0),
                    1.0e4,
                    "",
                )?;
                let offset_m = vector(
                    c,
                    &format!("{field}.offset_m"),
                    raw.offset_m.unwrap_or([0.0; 3]),
                )?;
                let resolved = if file.starts_with("<built-in>/") {
                    file.clone()
                } else {
                    match dir {
                        // A path resolved before (a scene checked again): itself.
                        None if Path::new(&file).is_absolute() => file.clone(),
                        None => format!("<built-in>/{file}"),
                        Some(d) => {
                            let p = PathBuf::from(&file);
                            let p = if p.is_absolute() { p } else { d.join(p) };
                            let built_in = BUILT_IN_MESHES.iter().any(|(n, _)| *n == file);
                            if !p.exists() && built_in {
                                // Not beside the scene: the built-in mesh of that name.
                                format!("<built-in>/{file}")
                            } else {
                                std::fs::canonicalize(&p).unwrap_or(p).display().to_string()
                            }
                        }
                    }
                };
                let mesh = match preloaded.iter().find(|(r, _)| *r == resolved) {
                    Some((_, m)) => m.clone(),
                    None => {
                        let file_field = format!("{field}.file");
                        let mesh = load_mesh(&resolved, scale, offset_m, &file_field).map_err(
                            |e| match e {
                                // Reading and parsing errors name the mesh file alone:
                                // the scene and its field are said too.
                                Error::Io { .. } | Error::Parse { .. } => {
                                    c.err(&file_field, e.to_string())
                                }
                                other => other,
                            },
                        )?;
                        Arc::new(MeshSolid::new(mesh))
                    }
                };
                ShapeSpec::Mesh(MeshSpec {
                    file,
                    resolved,
                    scale,
                    offset_m,
                    mesh: Some(mesh),
                })
            }
            _ => {
                stray(&mesh_fields)?;
                let rv = RawVessel {
                    shape: Some(kind.to_string()),
                    radius_m: raw.radius_m,
                    height_m: raw.height_m,
                    width_m: raw.width_m,
                    bottom_width_m: raw.bottom_width_m,
                    top_width_m: raw.top_width_m,
                    wall_thickness_m: raw.wall_thickness_m,
                    fixed_particle_spacing_m: lining_given.0,
                    fixed_particle_radius_m: lining_given.1,
                    ..Default::default()
                };
                let (v, own) = resolve_vessel(c, &field, &rv, params, scene_lining)?;
                lining = (lining_given != (None, None)).then_some(own);
                ShapeSpec::Vessel(v)
            }
        };
        let placement = Pose {
            position_m: vector(
                c,
                &format!("{field}.position_m"),
                raw.position_m.unwrap_or([0.0; 3]),
            )?,
            orientation: orientation(c, &field, raw.euler_deg, raw.axis_angle_deg)?,
        };
        let motion = resolve_motion(c, &format!("{field}.motion"), raw.motion.as_ref())?;
        if let (Motion::Keyframes { .. }, true) = (
            &motion,
            raw.position_m.is_some() || raw.euler_deg.is_some() || raw.axis_angle_deg.is_some(),
        ) {
            return Err(c.err(&format!("{field}.position_m"), "a solid moved by keyframes is placed by its keys: leave out position_m and the orientation"));
        }
        out.push(SolidSpec {
            container: raw.container.unwrap_or(!matches!(shape, ShapeSpec::Plane)),
            name,
            shape,
            placement,
            motion,
            lining,
        });
    }
    Ok(out)
}

/// The names of the domain's plane solids.
pub const DOMAIN_NAMES: [&str; 5] = [
    "floor",
    "wall-x-min",
    "wall-x-max",
    "wall-y-min",
    "wall-y-max",
];

/// The domain's floor and four side walls as plane solids (their material outside the
/// domain).
pub fn domain_solids(domain: &Domain) -> Vec<SolidSpec> {
    let (lo, hi) = (domain.bounds.min, domain.bounds.max);
    let plane = |name: &str, position_m: Vec3, inward: Vec3| SolidSpec {
        name: name.into(),
        shape: ShapeSpec::Plane,
        placement: Pose {
            position_m,
            orientation: Quat::from_rotation_arc(Vec3::Z, inward),
        },
        motion: Motion::Static,
        container: false,
        lining: None,
    };
    vec![
        plane(DOMAIN_NAMES[0], Vec3::new(0.0, 0.0, lo.z), Vec3::Z),
        plane(DOMAIN_NAMES[1], Vec3::new(lo.x, 0.0, 0.0), Vec3::X),
        plane(DOMAIN_NAMES[2], Vec3::new(hi.x, 0.0, 0.0), -Vec3::X),
        plane(DOMAIN_NAMES[3], Vec3::new(0.0, lo.y, 0.0), Vec3::Y),
        plane(DOMAIN_NAMES[4], Vec3::new(0.0, hi.y, 0.0), -Vec3::Y),
    ]
}

/// The box a solid sweeps over `duration_s` (sampled at 129 times), world.
pub fn swept_bounds(solid: &Solid, duration_s: f64) -> Option<Aabb> {
    let local = solid.shape.local_bounds()?;
    let mut out = Aabb::EMPTY;
    let corners = local.corners();
    let samples = if solid.motion.is_static() { 0 } else { 128 };
    for s in 0..=samples {
        let t = duration_s * s as f64 / samples.max(1) as f64;
        let pose = solid.state_at(t).pose;
        for &c in &corners {
            out = out.grow(pose.to_world(c));
        }
    }
    Some(out)
}
