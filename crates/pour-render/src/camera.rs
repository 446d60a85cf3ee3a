//! A pinhole camera: framing the solids and the pour by default, primary rays, and
//! projection of world points to pixels.

use glam::Vec3;
use pour_sph::math::Aabb;
use pour_sph::scene::CameraConfig;

/// Default image width (pixels).
pub const DEFAULT_WIDTH_PX: u32 = 960;
/// Default image height (pixels).
pub const DEFAULT_HEIGHT_PX: u32 = 720;
/// Default vertical field of view (degrees).
pub const DEFAULT_FOV_DEG: f32 = 32.0;
/// Azimuth of the default view direction, from the target towards the eye (degrees
/// from +x, counter-clockwise seen from above): a three-quarter view.
const DEFAULT_AZIMUTH_DEG: f32 = -62.0;
/// Elevation of the default eye above the target (degrees): high enough to look into
/// the vessel and see the liquid's free surface.
const DEFAULT_ELEVATION_DEG: f32 = 24.0;
/// Largest image side accepted (pixels); larger requests are clamped.
pub const MAX_SIDE_PX: u32 = 8192;

/// A pinhole camera with a vertical field of view.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Eye position (m).
    pub eye_m: Vec3,
    /// Unit viewing direction.
    pub forward: Vec3,
    /// Unit vector to the right of the image.
    pub right: Vec3,
    /// Unit vector to the top of the image.
    pub up: Vec3,
    /// `tan(fov/2)` of the vertical field of view.
    pub tan_half_fov: f32,
    /// Image width (pixels).
    pub width_px: u32,
    /// Image height (pixels).
    pub height_px: u32,
}

impl Camera {
    /// A camera looking from `eye_m` at `target_m`, `z` up.
    pub fn look_at(
        eye_m: Vec3,
        target_m: Vec3,
        fov_deg: f32,
        width_px: u32,
        height_px: u32,
    ) -> Camera {
        let forward = (target_m - eye_m).try_normalize().unwrap_or(Vec3::Y);
        let right = forward
            .cross(Vec3::Z)
            .try_normalize()
            .unwrap_or_else(|| forward.cross(Vec3::Y).normalize_or(Vec3::X));
        let up = right.cross(forward);
        let fov = if fov_deg.is_finite() {
            fov_deg.clamp(1.0, 170.0)
        } else {
            DEFAULT_FOV_DEG
        };
        Camera {
            eye_m,
            forward,
            right,
            up,
            tan_half_fov: (0.5 * fov.to_radians()).tan(),
            width_px: width_px.clamp(1, MAX_SIDE_PX),
            height_px: height_px.clamp(1, MAX_SIDE_PX),
        }
    }

    /// The camera of `config`, filling in what it leaves out so that `subject` (the
    /// solids' bounds, grown by where the liquid goes) fills the picture in a
    /// three-quarter view from slightly above.
    pub fn from_config(config: &CameraConfig, subject: Aabb) -> Camera {
        let width = config.width_px.unwrap_or(DEFAULT_WIDTH_PX);
        let height = config.height_px.unwrap_or(DEFAULT_HEIGHT_PX);
        let fov = config
            .fov_deg
            .filter(|f| f.is_finite() && *f > 0.0)
            .unwrap_or(DEFAULT_FOV_DEG);
        let subject = if subject.is_empty() || !subject.min.is_finite() || !subject.max.is_finite()
        {
            Aabb {
                min: Vec3::splat(-0.5),
                max: Vec3::splat(0.5),
            }
        } else {
            subject
        };
        let default_target = subject.center();
        let target = config
            .target_m
            .filter(|t| t.is_finite())
            .unwrap_or(default_target);
        let eye = match config.position_m.filter(|p| p.is_finite()) {
            Some(p) => p,
            None => {
                let radius = (0.5 * subject.size().length()).max(1e-3);
                let aspect = width.max(1) as f32 / height.max(1) as f32;
                let half_v = 0.5 * fov.clamp(1.0, 170.0).to_radians();
                let half_h = (half_v.tan() * aspect).atan();
                let half = half_v.min(half_h);
                // Far enough for the bounding sphere to fit.
                let distance = radius / half.sin();
                let (az, el) = (
                    DEFAULT_AZIMUTH_DEG.to_radians(),
                    DEFAULT_ELEVATION_DEG.to_radians(),
                );
                let dir = Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                target + dir * distance
            }
        };
        Camera::look_at(eye, target, fov, width, height)
    }

    /// The unit direction of the ray through image point `(x, y)` (pixels from the
    /// top-left corner; pixel centres at half-integers).
    pub fn ray_direction(&self, x: f32, y: f32) -> Vec3 {
        let aspect = self.width_px as f32 / self.height_px as f32;
        let u = (2.0 * x / self.width_px as f32 - 1.0) * self.tan_half_fov * aspect;
        let v = (1.0 - 2.0 * y / self.height_px as f32) * self.tan_half_fov;
        (self.forward + u * self.right + v * self.up).normalize()
    }

    /// The image point `(x, y)` (pixels) of world point `p` and its depth along the
    /// view direction (m); `None` behind the camera.
    pub fn project(&self, p: Vec3) -> Option<(f32, f32, f32)> {
        let d = p - self.eye_m;
        let depth = d.dot(self.forward);
        if depth.is_nan() || depth <= 1e-6 {
            return None;
        }
        let aspect = self.width_px as f32 / self.height_px as f32;
        let u = d.dot(self.right) / (depth * self.tan_half_fov * aspect);
        let v = d.dot(self.up) / (depth * self.tan_half_fov);
        let x = 0.5 * (u + 1.0) * self.width_px as f32;
        let y = 0.5 * (1.0 - v) * self.height_px as f32;
        Some((x, y, depth))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_inverts_ray_direction() {
        let cam = Camera::look_at(Vec3::new(2.0, -3.0, 1.0), Vec3::ZERO, 40.0, 320, 200);
        let d = cam.ray_direction(100.5, 50.5);
        let (x, y, _) = cam.project(cam.eye_m + 2.0 * d).unwrap();
        assert!((x - 100.5).abs() < 1e-3 && (y - 50.5).abs() < 1e-3);
        assert!(cam.project(cam.eye_m - cam.forward).is_none());
    }

    #[test]
    fn default_camera_sees_the_whole_subject() {
        let subject = Aabb {
            min: Vec3::new(-0.3, -0.3, 0.0),
            max: Vec3::new(0.3, 0.3, 0.7),
        };
        let cam = Camera::from_config(&CameraConfig::default(), subject);
        assert_eq!((cam.width_px, cam.height_px), (960, 720));
        for i in 0..8 {
            let c = Vec3::new(
                if i & 1 == 0 {
                    subject.min.x
                } else {
                    subject.max.x
                },
                if i & 2 == 0 {
                    subject.min.y
                } else {
                    subject.max.y
                },
                if i & 4 == 0 {
                    subject.min.z
                } else {
                    subject.max.z
                },
            );
            let (x, y, _) = cam.project(c).unwrap();
            assert!(
                (0.0..960.0).contains(&x) && (0.0..720.0).contains(&y),
                "{c}"
            );
        }
        assert!(cam.eye_m.z > subject.center().z, "looks from above");
    }

    #[test]
    fn degenerate_configs_do_not_break() {
        let cfg = CameraConfig {
            position_m: Some(Vec3::new(0.0, 0.0, 5.0)),
            target_m: Some(Vec3::ZERO),
            fov_deg: Some(f32::NAN),
            width_px: Some(0),
            height_px: Some(100_000),
        };
        let cam = Camera::from_config(&cfg, Aabb::EMPTY);
        assert!(cam.right.is_finite() && cam.up.is_finite());
        assert_eq!((cam.width_px, cam.height_px), (1, MAX_SIDE_PX));
    }
}
