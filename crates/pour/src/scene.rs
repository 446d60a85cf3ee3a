//! Scenes: what to simulate, read from TOML files with precise errors.

use crate::math::Vec3;
use serde::{Deserialize, Serialize};

/// The camera of rendered pictures; every field is optional and the renderer frames the
/// vessel and the pour when a field is not given.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CameraConfig {
    /// Eye position (m).
    pub position_m: Option<Vec3>,
    /// Point looked at (m).
    pub target_m: Option<Vec3>,
    /// Vertical field of view (degrees).
    pub fov_deg: Option<f32>,
    /// Image width (pixels), default 960.
    pub width_px: Option<u32>,
    /// Image height (pixels), default 720.
    pub height_px: Option<u32>,
}
