//! Scenes: what to simulate, read from TOML files and checked field by field.
//!
//! A scene file has top-level run settings, a `[liquid]` table, a `[vessel]` table, one
//! or more `[[source]]` tables and optional `[domain]` and `[camera]` tables; the format,
//! with every default, is in the README. Unknown fields are errors. [`Scene::from_toml`]
//! returns a [`Scene`] in which every default is filled in and every value checked, so a
//! scene that loads can run.

mod check_built;
mod counts;
mod de;
mod liquid;
mod raw;
pub mod solids;
mod validate;

use crate::boundary::Domain;
use crate::emitter::StreamSpec;
use crate::math::{Real, Vec3};
use crate::neighbors::NeighborMethod;
use crate::preset::{LiquidModel, Preset};
use crate::vessel::Vessel;
use serde::{Deserialize, Serialize};

pub use raw::RawScene;
pub use solids::{MeshSpec, ShapeSpec, SolidSpec};
pub use validate::{rounded, user_number};

/// The camera of rendered pictures; every field is optional and the renderer frames the
/// vessel and the pour when a field is not given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Eye position (m).
    #[serde(default, deserialize_with = "de::vec3_opt")]
    pub position_m: Option<Vec3>,
    /// Point looked at (m).
    #[serde(default, deserialize_with = "de::vec3_opt")]
    pub target_m: Option<Vec3>,
    /// Vertical field of view (degrees).
    pub fov_deg: Option<f32>,
    /// Image width (pixels), default 960.
    pub width_px: Option<u32>,
    /// Image height (pixels), default 720.
    pub height_px: Option<u32>,
}

/// The liquid: its model and its look.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Liquid {
    /// The preset the parameters come from.
    pub preset: Preset,
    /// Colour name (`red-wine`, `water`, or `custom`).
    pub colour_name: String,
    /// Colour as linear RGB in 0..1.
    pub colour_rgb: [f32; 3],
    /// The model and every one of its parameters, overrides applied: the `paper`
    /// preset's [`crate::preset::PaperParams`] or the DFSPH presets'
    /// [`crate::preset::DfsphParams`].
    pub params: LiquidModel,
}

pub use crate::boundary::FixedParticles;

impl FixedParticles {
    /// The paper's lining, 12 mm apart with a 15 mm radius for its liquid particles of
    /// radius 13.6 mm (0.02 kg at 1000 kg/m³), scaled to liquid particles of radius
    /// `particle_radius_m` (m): the same lining relative to the particles. Not scaled,
    /// a lining of 15 mm reaches a third of the way across a drinking cup lined for
    /// particles of 4 mm.
    pub fn scaled_to(particle_radius_m: Real) -> Self {
        let k = particle_radius_m / crate::preset::PaperParams::default().particle_radius_m();
        Self {
            spacing_m: 0.012 * k,
            radius_m: 0.015 * k,
        }
    }
}

/// Where the liquid comes from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Source {
    /// A block of particles on a cubic lattice, present from the start.
    Block {
        /// Centre of the block (m).
        center_m: Vec3,
        /// Number of particles.
        count: usize,
        /// Lattice spacing (m).
        spacing_m: Real,
        /// Initial velocity (m/s).
        velocity_m_s: Vec3,
    },
    /// A pouring stream: the emitter's specification, fields inline.
    Stream(StreamSpec),
    /// Liquid at rest in a solid's cavity, filled from the bottom at rest spacing.
    Fill {
        /// The solid's name.
        solid: String,
        /// Number of particles (the volume over the rest spacing cubed).
        count: usize,
    },
}

impl Source {
    /// Number of particles this source brings.
    pub fn count(&self) -> usize {
        match self {
            Source::Block { count, .. }
            | Source::Stream(StreamSpec { count, .. })
            | Source::Fill { count, .. } => *count,
        }
    }

    /// The emitter specification of a stream.
    pub fn stream_spec(&self) -> Option<StreamSpec> {
        match self {
            Source::Stream(spec) => Some(*spec),
            Source::Block { .. } | Source::Fill { .. } => None,
        }
    }
}

/// A checked scene with every default filled in.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Short name (used for the default output folder).
    pub name: String,
    /// One line on what it shows.
    pub description: String,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Output frames per second of simulated time.
    pub fps: f64,
    /// Neighbour search.
    pub neighbors: NeighborMethod,
    /// A fixed time step (s), or `None` for the adaptive one.
    pub time_step_s: Option<Real>,
    /// The liquid.
    pub liquid: Liquid,
    /// The solids: the vessel and other containers, then the domain's floor and side
    /// walls (plane solids).
    pub solids: Vec<SolidSpec>,
    /// How the `paper` preset lines solids with fixed particles.
    pub fixed_particles: FixedParticles,
    /// The region the liquid lives in (its floor and side walls are solids too).
    pub domain: Domain,
    /// The sources.
    pub sources: Vec<Source>,
    /// The camera.
    pub camera: CameraConfig,
}

/// Changes asked for on the command line, applied before the scene is checked.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Total particle count, shared among the sources in proportion to their counts.
    pub particles: Option<usize>,
    /// Simulated time (s).
    pub duration_s: Option<f64>,
    /// Frames per second.
    pub fps: Option<f64>,
    /// Neighbour search.
    pub neighbors: Option<NeighborMethod>,
    /// Liquid preset, replacing the scene's.
    pub preset: Option<Preset>,
}

/// The built-in scenes: name, TOML text. The first four are the paper's
/// ([`PAPER_SCENES`]).
pub const BUILT_IN: [(&str, &str); 6] = [
    ("glass", include_str!("../scenes/glass.toml")),
    ("bowl", include_str!("../scenes/bowl.toml")),
    ("cube", include_str!("../scenes/cube.toml")),
    ("trapezoid", include_str!("../scenes/trapezoid.toml")),
    ("wine-pour", include_str!("../scenes/wine-pour.toml")),
    ("cup-to-cup", include_str!("../scenes/cup-to-cup.toml")),
];

/// The paper's four scenes: liquid poured into each of its vessels.
pub const PAPER_SCENES: [&str; 4] = ["glass", "bowl", "cube", "trapezoid"];

impl Scene {
    /// Parses and checks the TOML text of a scene; `file` names it in errors. Mesh files
    /// are found from the current folder.
    pub fn from_toml(text: &str, file: &str, overrides: &Overrides) -> crate::Result<Scene> {
        Self::from_toml_in(text, file, Some(std::path::Path::new(".")), overrides)
    }

    /// [`Self::from_toml`] with mesh files found from `dir`, or among the built-in
    /// meshes for `None`.
    pub fn from_toml_in(
        text: &str,
        file: &str,
        dir: Option<&std::path::Path>,
        overrides: &Overrides,
    ) -> crate::Result<Scene> {
        let syntax = |e: toml::de::Error| crate::Error::Parse {
            file: file.to_string(),
            message: clipped_lines(e.to_string().trim_end(), 160),
        };
        let document = toml::Deserializer::parse(text).map_err(syntax)?;
        // The path of the value that failed (`source[0].count`), in the user's words.
        let raw: RawScene = serde_path_to_error::deserialize(document).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let line = inner.span().map(|s| {
                1 + text.as_bytes()[..s.start.min(text.len())]
                    .iter()
                    .filter(|&&b| b == b'\n')
                    .count()
            });
            let message = de::humanise(inner.message().trim_end());
            let at = line.map(|l| format!(" (line {l})")).unwrap_or_default();
            if path.is_empty() || path == "." {
                crate::Error::Parse {
                    file: file.to_string(),
                    message: format!("{message}{at}"),
                }
            } else {
                crate::Error::invalid(file, path, format!("{message}{at}"))
            }
        })?;
        validate::resolve(raw, file, dir, overrides)
    }

    /// A built-in scene by name.
    pub fn built_in(name: &str, overrides: &Overrides) -> crate::Result<Scene> {
        let (_, text) = BUILT_IN.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            crate::Error::invalid(
                "<command line>",
                "scene",
                format!(
                    "no built-in scene `{name}`; the built-ins are {}",
                    BUILT_IN.map(|(n, _)| n).join(", ")
                ),
            )
        })?;
        Scene::from_toml_in(text, &format!("<built-in {name}>"), None, overrides)
    }

    /// Reads a scene file.
    pub fn from_file(path: &std::path::Path, overrides: &Overrides) -> crate::Result<Scene> {
        // A scene is a few kilobytes: 16 MiB is far beyond any, and stops `/dev/zero`.
        let bytes = crate::io::read_limited_to(path, 16 << 20)?;
        let text = String::from_utf8(bytes).map_err(|e| crate::Error::Parse {
            file: path.display().to_string(),
            message: format!("not UTF-8 text (byte {})", e.utf8_error().valid_up_to()),
        })?;
        let dir = path.parent().map(|d| {
            if d.as_os_str().is_empty() {
                std::path::Path::new(".")
            } else {
                d
            }
        });
        Scene::from_toml_in(&text, &path.display().to_string(), dir, overrides)
    }

    /// Total number of particles of all sources.
    pub fn particle_count(&self) -> usize {
        self.sources.iter().map(Source::count).sum()
    }

    /// The vessel of a scene of one static, upright vessel (the paper's scenes), in the
    /// world: the first solid that is a vessel, if it does not move or turn.
    pub fn vessel(&self) -> Option<Vessel> {
        self.solids.iter().find_map(|s| match &s.shape {
            ShapeSpec::Vessel(v)
                if s.motion.is_static() && s.placement.orientation == glam::Quat::IDENTITY =>
            {
                Some(Vessel {
                    position_m: v.position_m + s.placement.position_m,
                    ..*v
                })
            }
            _ => None,
        })
    }

    /// What pictures of the scene keep in view: the box the containers sweep over the
    /// run, and where the sources put liquid.
    pub fn subject_bounds(&self) -> crate::math::Aabb {
        let mut b = crate::math::Aabb::EMPTY;
        for solid in self.build_solids().unwrap_or_default() {
            if solid.container
                && let Some(swept) = solids::swept_bounds(&solid, self.duration_s)
            {
                b = b.union(swept);
            }
        }
        for s in &self.sources {
            match *s {
                Source::Block { center_m, .. } => b = b.grow(center_m),
                Source::Stream(spec) => b = b.grow(spec.position_m),
                Source::Fill { .. } => {}
            }
        }
        b
    }

    /// The solids, built (meshes shared, not read again).
    pub fn build_solids(&self) -> crate::Result<Vec<crate::solid::Solid>> {
        self.solids.iter().map(SolidSpec::build).collect()
    }

    /// Each solid's fixed-particle lining (`paper`), in the order of
    /// [`Self::build_solids`]: its own or the scene's.
    pub fn linings(&self) -> Vec<FixedParticles> {
        self.solids
            .iter()
            .map(|s| s.lining.unwrap_or(self.fixed_particles))
            .collect()
    }

    /// Number of output frames after the initial one.
    /// The run ends at the last whole frame: frame k is at k/fps ≤ `duration_s`.
    pub fn frame_count(&self) -> usize {
        (self.duration_s * self.fps + 1e-6).floor() as usize
    }
}

/// `text` with each line cut to `width` characters: the parser quotes the line it
/// stopped at, and a line of a megabyte made a message of one (found in review).
fn clipped_lines(text: &str, width: usize) -> String {
    text.lines()
        .map(|line| match line.char_indices().nth(width) {
            Some((cut, _)) => format!("{}…", &line[..cut]),
            None => line.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n")
}

#[cfg(test)]
mod tests;
