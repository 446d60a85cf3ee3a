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
    /// The vessel (required).
    pub vessel: Option<RawVessel>,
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

/// A colour by name or by value.
#[derive(Clone, Debug, Deserialize)]
#[serde(untagged)]
pub enum RawColour {
    /// `red-wine` or `water`.
    Named(String),
    /// Linear RGB, each in 0..1.
    Rgb([f32; 3]),
}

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
    pub position_m: Option<[f32; 3]>,
    /// Fixed-particle spacing; default 0.012 m.
    pub fixed_particle_spacing_m: Option<f32>,
    /// Fixed-particle radius; default 0.015 m.
    pub fixed_particle_radius_m: Option<f32>,
}

/// `[[source]]`.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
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
