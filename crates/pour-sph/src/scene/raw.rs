//! The scene file as written: every field that has a default is optional.

use super::CameraConfig;
use crate::neighbors::NeighborMethod;
use crate::preset::Preset;
use serde::Deserialize;

/// A scene file before defaults and checks.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScene {
    /// Short name.
    pub name: Option<String>,
    /// One line on what it shows.
    pub description: Option<String>,
    /// Simulated time (s); default 5.
    pub duration_s: Option<f64>,
    /// Frames per second; default 25.
    pub fps: Option<f64>,
    /// `exact` (default) or `paper-block`.
    pub neighbors: Option<NeighborMethod>,
    /// A fixed time step (s); default adaptive.
    pub time_step_s: Option<f32>,
    /// The liquid.
    #[serde(default)]
    pub liquid: RawLiquid,
    /// The vessel (a solid named `vessel`).
    pub vessel: Option<RawVessel>,
    /// More solids.
    #[serde(default)]
    pub solid: Vec<super::solids::RawSolid>,
    /// The sources (at least one).
    #[serde(default)]
    pub source: Vec<RawSource>,
    /// The domain.
    #[serde(default)]
    pub domain: RawDomain,
    /// The camera.
    #[serde(default)]
    pub camera: CameraConfig,
}

/// `[liquid]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLiquid {
    /// Preset name; default `paper`.
    pub preset: Option<Preset>,
    /// `red-wine`, `water` or `[r, g, b]` (linear, 0..1); default `water`.
    pub colour: Option<RawColour>,
    /// `[liquid.params]`: overrides of the preset's parameters, checked against the
    /// chosen preset's fields.
    pub params: Option<toml::Table>,
}

pub use super::de::RawColour;

/// `[vessel]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawVessel {
    /// `glass`, `bowl`, `cube` or `trapezoid`.
    pub shape: Option<String>,
    /// Inner radius (glass, bowl).
    pub radius_m: Option<f32>,
    /// Inner depth (glass, cube, trapezoid).
    pub height_m: Option<f32>,
    /// Inner width (cube).
    pub width_m: Option<f32>,
    /// Inner bottom width (trapezoid).
    pub bottom_width_m: Option<f32>,
    /// Inner top width (trapezoid).
    pub top_width_m: Option<f32>,
    /// Wall thickness; default 0.03 m.
    pub wall_thickness_m: Option<f32>,
    /// Centre of the outside bottom; default the origin.
    #[serde(default, deserialize_with = "super::de::exact3_opt")]
    pub position_m: Option<[f32; 3]>,
    /// Fixed-particle spacing (`paper`); default 0.012 m for the paper's particles,
    /// scaled with the particle size.
    pub fixed_particle_spacing_m: Option<f32>,
    /// Fixed-particle radius (`paper`); default 0.015 m for the paper's particles,
    /// scaled with the particle size.
    pub fixed_particle_radius_m: Option<f32>,
}

/// `[[source]]`: a block or a stream, by `kind`.
#[derive(Clone, Debug)]
pub enum RawSource {
    /// A block at rest.
    Block {
        /// Centre (m).
        center_m: [f32; 3],
        /// Particle count; default 2000.
        count: Option<usize>,
        /// Spacing; default the rest spacing.
        spacing_m: Option<f32>,
        /// Initial velocity; default zero.
        velocity_m_s: Option<[f32; 3]>,
    },
    /// A stream.
    Stream {
        /// Nozzle centre (m).
        position_m: [f32; 3],
        /// Jet direction; default straight down.
        direction: Option<[f32; 3]>,
        /// Jet speed (m/s).
        speed_m_s: f32,
        /// Jet radius (m).
        radius_m: f32,
        /// Particles per second; default the natural rate.
        rate_per_s: Option<f32>,
        /// Opening time (s); default 0.
        start_s: Option<f32>,
        /// Particles in all; default 2000.
        count: Option<usize>,
    },
    /// Liquid at rest in a solid's cavity.
    Fill {
        /// The solid's name.
        solid: String,
        /// Volume (m³).
        volume_m3: Option<f64>,
        /// Volume (mL).
        volume_ml: Option<f64>,
        /// Level above the cavity's bottom (m).
        level_m: Option<f32>,
    },
}

/// Every field a `[[source]]` table may have, read as one flat table so that a wrong
/// value is reported with its own path (`source[0].count`), then sorted by `kind`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SourceFields {
    kind: Option<String>,
    #[serde(default, deserialize_with = "super::de::exact3_opt")]
    center_m: Option<[f32; 3]>,
    count: Option<usize>,
    spacing_m: Option<f32>,
    #[serde(default, deserialize_with = "super::de::exact3_opt")]
    velocity_m_s: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "super::de::exact3_opt")]
    position_m: Option<[f32; 3]>,
    #[serde(default, deserialize_with = "super::de::exact3_opt")]
    direction: Option<[f32; 3]>,
    speed_m_s: Option<f32>,
    radius_m: Option<f32>,
    rate_per_s: Option<f32>,
    start_s: Option<f32>,
    solid: Option<String>,
    volume_m3: Option<f64>,
    volume_ml: Option<f64>,
    level_m: Option<f32>,
}

impl<'de> Deserialize<'de> for RawSource {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::Error;
        let f = SourceFields::deserialize(d)?;
        let stray = |names: &[(&str, bool)], kind: &str| -> Result<(), D::Error> {
            match names.iter().find(|(_, set)| *set) {
                Some((name, _)) => Err(D::Error::custom(format!(
                    "`{name}` is not a field of a {kind} source"
                ))),
                None => Ok(()),
            }
        };
        let need = |v: Option<f32>, name: &str| {
            v.ok_or_else(|| D::Error::custom(format!("missing field `{name}` (a stream needs it)")))
        };
        match f.kind.as_deref() {
            Some("block") => {
                stray(
                    &[
                        ("position_m", f.position_m.is_some()),
                        ("direction", f.direction.is_some()),
                        ("speed_m_s", f.speed_m_s.is_some()),
                        ("radius_m", f.radius_m.is_some()),
                        ("rate_per_s", f.rate_per_s.is_some()),
                        ("start_s", f.start_s.is_some()),
                        ("solid", f.solid.is_some()),
                        ("volume_m3", f.volume_m3.is_some()),
                        ("volume_ml", f.volume_ml.is_some()),
                        ("level_m", f.level_m.is_some()),
                    ],
                    "block",
                )?;
                Ok(RawSource::Block {
                    center_m: f.center_m.ok_or_else(|| {
                        D::Error::custom("missing field `center_m` (a block needs it)")
                    })?,
                    count: f.count,
                    spacing_m: f.spacing_m,
                    velocity_m_s: f.velocity_m_s,
                })
            }
            Some("stream") => {
                stray(
                    &[
                        ("center_m", f.center_m.is_some()),
                        ("spacing_m", f.spacing_m.is_some()),
                        ("velocity_m_s", f.velocity_m_s.is_some()),
                        ("solid", f.solid.is_some()),
                        ("volume_m3", f.volume_m3.is_some()),
                        ("volume_ml", f.volume_ml.is_some()),
                        ("level_m", f.level_m.is_some()),
                    ],
                    "stream",
                )?;
                Ok(RawSource::Stream {
                    position_m: f.position_m.ok_or_else(|| {
                        D::Error::custom("missing field `position_m` (a stream needs it)")
                    })?,
                    direction: f.direction,
                    speed_m_s: need(f.speed_m_s, "speed_m_s")?,
                    radius_m: need(f.radius_m, "radius_m")?,
                    rate_per_s: f.rate_per_s,
                    start_s: f.start_s,
                    count: f.count,
                })
            }
            Some("fill") => {
                stray(
                    &[
                        ("center_m", f.center_m.is_some()),
                        ("count", f.count.is_some()),
                        ("spacing_m", f.spacing_m.is_some()),
                        ("velocity_m_s", f.velocity_m_s.is_some()),
                        ("position_m", f.position_m.is_some()),
                        ("direction", f.direction.is_some()),
                        ("speed_m_s", f.speed_m_s.is_some()),
                        ("radius_m", f.radius_m.is_some()),
                        ("rate_per_s", f.rate_per_s.is_some()),
                        ("start_s", f.start_s.is_some()),
                    ],
                    "fill",
                )?;
                let given = [
                    f.volume_m3.is_some(),
                    f.volume_ml.is_some(),
                    f.level_m.is_some(),
                ];
                if given.iter().filter(|&&g| g).count() != 1 {
                    return Err(D::Error::custom(
                        "a fill source needs exactly one of `volume_ml`, `volume_m3` or `level_m`",
                    ));
                }
                Ok(RawSource::Fill {
                    solid: f.solid.ok_or_else(|| {
                        D::Error::custom("missing field `solid` (the name of the solid to fill)")
                    })?,
                    volume_m3: f.volume_m3,
                    volume_ml: f.volume_ml,
                    level_m: f.level_m,
                })
            }
            Some(other) => Err(D::Error::custom(format!(
                "unknown kind `{other}`: expected \"block\", \"stream\" or \"fill\""
            ))),
            None => Err(D::Error::custom(
                "missing field `kind`: expected \"block\", \"stream\" or \"fill\"",
            )),
        }
    }
}

/// `[domain]`.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawDomain {
    /// Horizontal distance from the vessel's axis to the domain's side walls (m);
    /// default 2.5× the vessel's outer half-width, at least 0.5 m.
    pub half_width_m: Option<f32>,
    /// Height of the domain's top above the floor (m); default above every source.
    pub height_m: Option<f32>,
}
